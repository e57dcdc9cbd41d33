"""The compiler's checks, run by `pfc check` and before every compile."""

from __future__ import annotations

from .. import model as m
from ..diagnostics import Diagnostic
from .semantic import check as semantic


def check_spec(spec: m.Spec) -> list[Diagnostic]:
    """Every diagnostic for a loaded spec, errors and warnings, in source order."""
    return sorted(semantic(spec), key=Diagnostic.sort_key)
