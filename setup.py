"""The simulator's hot modules, compiled by Cython where a C compiler is at hand.

`pfc/sim/geometry.py` and `pfc/sim/engine.py` are plain Python, and stay the source: Cython
compiles those very files (their `float` annotations become C doubles), so there is one
implementation of the physics, run interpreted or compiled. Where Cython or a compiler is
missing, or the build fails, pfc installs without them and runs the same code interpreted;
`pfc.sim.COMPILED` says which. The build records each source's SHA-256 beside the extensions
(`pfc/sim/compiled.json`), and `pfc.sim` imports the source instead of an extension whose
source has changed since it was built, so an edit is never hidden by a stale build.
`PFC_PURE_PYTHON=1` at install builds nothing.
"""

import importlib.util
import json
import os
import sys

from setuptools import setup
from setuptools.command.build_ext import build_ext

COMPILED = ["pfc/sim/geometry.py", "pfc/sim/engine.py"]
ROOT = os.path.dirname(os.path.abspath(__file__))


def source_digest(path: str) -> str:
    """pfc/sim/digest.py's, loaded by its path: pfc cannot be imported before it is built."""
    spec = importlib.util.spec_from_file_location("pfc_sim_digest", os.path.join(ROOT, "pfc", "sim", "digest.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.source_digest(path)


class optional_build_ext(build_ext):
    """Build the extensions if this machine can, and say so either way; never fail the install."""

    def run(self):
        try:
            super().run()
        except Exception as e:          # no compiler, no headers: the interpreted simulator
            self._skip(e)
            return
        self._record()

    def _skip(self, error):
        print(f"pfc: the simulator is not compiled ({error}); it runs interpreted", file=sys.stderr)

    def _record(self):
        digests = {os.path.basename(p)[:-3]: source_digest(os.path.join(ROOT, p)) for p in COMPILED}
        for folder in {os.path.dirname(self.get_ext_fullpath(e.name)) for e in self.extensions}:
            with open(os.path.join(folder, "compiled.json"), "w") as f:
                json.dump(digests, f, indent=1, sort_keys=True)


def extensions():
    if os.environ.get("PFC_PURE_PYTHON"):
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:
        print("pfc: Cython is not installed; the simulator runs interpreted", file=sys.stderr)
        return []
    from setuptools import Extension
    # -ffp-contract=off: no fused multiply-adds, so the compiled arithmetic rounds as Python's does
    modules = [Extension(p[:-3].replace("/", "."), [p], extra_compile_args=["-O2", "-ffp-contract=off"])
               for p in COMPILED]
    try:
        return cythonize(modules, language_level=3, quiet=True,
                         compiler_directives={"binding": True, "embedsignature": True})
    except Exception as e:              # a Cython that cannot compile them: the sources still run
        print(f"pfc: the simulator is not compiled (Cython: {e}); it runs interpreted", file=sys.stderr)
        return []


setup(ext_modules=extensions(), cmdclass={"build_ext": optional_build_ext})
