"""The compiler's checks, run by `pfc check` and before every compile.

Each stage runs only on a spec the earlier ones passed: a machine whose names do not
resolve has no meaningful graph, and a spec with errors cannot be compiled to be verified.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import model as m
from ..diagnostics import Diagnostic


@dataclass
class Report:
    """What a check established, for `pfc check`'s summary of a clean spec."""
    machines: int = 0                  # state machines (and the mode machine) found sound
    asserts: list = field(default_factory=list)      # `assert S only -> ...` that held, as declared
    exhaustive: bool = False           # the exhaustive checks ran to the end
    exclusive: bool = False            # ... and found no two transitions of one priority that both fire
    situations: int = 0                # (state, reading) pairs the guard checks covered
    configurations: int = 0            # reachable (mode, module states, ...) configurations
    per_module: bool = False
    properties: list = field(default_factory=list)   # spec properties proved, as declared
    body: bool = False                 # every direction's path is seen by an element forbidding it


def check_spec(spec: m.Spec, exhaustive: bool = True) -> list[Diagnostic]:
    """Every diagnostic for a loaded spec, errors and warnings, in source order."""
    return check_report(spec, exhaustive)[0]


def check_report(spec: m.Spec, exhaustive: bool, sources: dict[str, str] | None = None
                 ) -> tuple[list[Diagnostic], Report]:
    """As check_spec, with what the checks that passed established.

    The exhaustive checks (pfc.check.verify) and the body check (pfc.check.body) run on a
    spec with no other errors: they compile it, so names must resolve and machines must be
    sound first. Given the spec's `sources` (path -> text, as loaded), the report is kept
    between commands (pfc.cache) and read back for the same files and the same pfc.
    """
    if sources is None:
        return _judged(spec, exhaustive)
    from .. import cache
    return cache.kept(sources, lambda: _judged(spec, exhaustive), "check", exhaustive)


def _judged(spec: m.Spec, exhaustive: bool) -> tuple[list[Diagnostic], Report]:
    from .graph import check as graph           # here: networkx costs 0.15 s to import
    from .semantic import check as semantic
    report = Report()
    found = semantic(spec)
    if not any(d.is_error for d in found):
        found += graph(spec)
        report.machines = sum(not x.stateless for x in spec.modules) + bool(spec.modes)
        report.asserts = [f"{x.name}: {a.state} only -> {', '.join(a.targets)}" for x in spec.modules
                          for a in x.asserts]
    if exhaustive and not any(d.is_error for d in found):
        diagnostics, (report.exhaustive, report.exclusive, report.situations, report.configurations,
                      report.per_module, report.properties, report.body) = _exhaustive(spec)
        found += diagnostics
    return sorted(found, key=Diagnostic.sort_key), report


def _exhaustive(spec: m.Spec) -> tuple[list[Diagnostic], tuple]:
    """The exhaustive checks' and the body check's diagnostics, and what they established (the
    Report's fields, in order)."""
    from ..codegen.lower import lower
    from . import body
    from .verify import verify
    low = lower(spec)
    diagnostics, stats = verify(spec, low=low)
    exhaustive = not any(d.code == "W0502" for d in diagnostics)
    exclusive = exhaustive and not any(d.code == "W0501" for d in diagnostics)
    blind = body.check(spec, low)
    established = (exhaustive, exclusive, stats.represented, stats.configurations, stats.per_module,
                   stats.proved, not blind and bool(body.elements(spec, low)))
    return diagnostics + blind, established
