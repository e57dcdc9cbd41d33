"""The compiler's checks, run by `pfc check` and before every compile.

Graph checks run only on a spec without semantic errors: a machine whose names do not
resolve has no meaningful graph, and its errors are already reported.
"""

from __future__ import annotations

from .. import model as m
from ..diagnostics import Diagnostic
from .graph import check as graph
from .semantic import check as semantic


def check_spec(spec: m.Spec) -> list[Diagnostic]:
    """Every diagnostic for a loaded spec, errors and warnings, in source order."""
    found = semantic(spec)
    if not any(d.is_error for d in found):
        found += graph(spec)
    return sorted(found, key=Diagnostic.sort_key)
