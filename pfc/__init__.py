"""pfc: a compiler and toolchain for Potential Function behaviour-based robot controllers."""

__version__ = "0.1.0"
