"""`pfc coverage`: what runs of a spec exercised, and what the exhaustive checks prove no run can.

Three stages, each usable alone:

1. `Recorder` watches runs of one compiled package (`begin` at power-on, `tick` after every
   `Controller.step`) and counts into plain data: lists of integers in the tables' order,
   which sum across processes and files (`merge`) and go to JSON as they are.
2. `prove` asks the exhaustive checks (`pfc.check.verify`) what no run can reach. It claims
   only what their over-approximation of the reachable configurations rules out.
3. `build` joins the counts, the proof and the spec's lines into a `Report`, which
   `terminal`, `as_json` and `html` render.

The recorder re-evaluates the package's own guard functions (`tables.TRANSITIONS`) on the
levels `pfc.runtime.engine.Engine` reads, with the same `for N ticks` counters, so it knows
which transition fired when two share source and target, and every guard's outcome. It
checks its view against each decision and raises `CoverageError` if they part.
"""

from __future__ import annotations

import html as _html
import json
import os
from dataclasses import dataclass

from .runtime.engine import Engine
from .runtime.tick import NOTHING, held_for

FORMAT = 1            # the `pfc_coverage` version of the plain data
CATEGORIES = ("states", "transitions", "guard outcomes", "modes", "mode switches", "table cells")


class CoverageError(Exception):
    """Coverage data that cannot be recorded or merged: the message says why."""


# ---------------------------------------------------------------- 1. recording

def empty(tables, spec_sha256: str | None) -> dict:
    """Zero counts shaped like the package's tables. Transitions and guards are in the tables'
    order (highest priority first); a guard's outcomes are [seen true, seen false]."""
    t = tables
    return {
        "pfc_coverage": FORMAT, "spec_sha256": spec_sha256, "runs": {}, "ticks": 0,
        "modes": [0] * len(t.MODES),
        "mode_switches": [[0] * len(tr) for tr in t.MODE_TRANSITIONS],
        "mode_guards": [[[0, 0] for _ in tr] for tr in t.MODE_TRANSITIONS],
        "states": [[0] * len(names) for names in t.STATE_NAMES],
        "transitions": [[[0] * len(tr) for tr in per] for per in t.TRANSITIONS],
        "guards": [[[[0, 0] for _ in tr] for tr in per] for per in t.TRANSITIONS],
        "cells": [[0] * len(t.STRIDE_CLASSES) for _ in t.DIRECTIONS],
    }


def _sum(a, b, where: str):
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [_sum(x, y, where) for x, y in zip(a, b)]
    if type(a) is int and type(b) is int:
        return a + b
    raise CoverageError(f"coverage data of different specs cannot be merged ({where} differ)")


def merge(a: dict, b: dict) -> dict:
    """The counts of both: as if one recorder had watched the runs of both."""
    for d in (a, b):
        if not isinstance(d, dict) or d.get("pfc_coverage") != FORMAT or not isinstance(d.get("runs"), dict) \
                or not all(type(n) is int for n in d["runs"].values()):
            raise CoverageError(f"not pfc coverage data (format {FORMAT})")
    if a.get("spec_sha256") != b.get("spec_sha256"):
        raise CoverageError("coverage data recorded from different versions of the spec")
    out = {"pfc_coverage": FORMAT, "spec_sha256": a["spec_sha256"],
           "runs": {k: a["runs"].get(k, 0) + b["runs"].get(k, 0) for k in sorted({*a["runs"], *b["runs"]})}}
    for key in ("ticks", "modes", "mode_switches", "mode_guards", "states", "transitions", "guards", "cells"):
        if key not in a or key not in b:
            raise CoverageError(f"coverage data without `{key}`")
        out[key] = _sum(a[key], b[key], key)
    return out


def package_sha256(package) -> str | None:
    """The spec digest a compiled package's manifest records: what coverage data is of."""
    folder = getattr(package, "__path__", [None])[0]
    try:
        with open(os.path.join(folder, "manifest.json"), encoding="utf-8") as f:
            return json.load(f).get("spec_sha256")
    except (OSError, TypeError, ValueError):
        return None


class Recorder:
    """Counts what runs of one compiled spec exercise. `data` is plain, summable, JSON-ready."""

    def __init__(self):
        self.data: dict | None = None
        self.t = None

    def add(self, data: dict) -> None:
        """Count another recorder's data (from a worker process or a saved file) in."""
        self.data = merge(self.data if self.data is not None else empty_like(data), data)

    def begin(self, package, mission=None) -> None:
        """A fresh controller of `package` starts on `mission` (the one it was given)."""
        t = package.tables
        if self.t is not t:
            fresh = empty(t, package_sha256(package))
            self.data = fresh if self.data is None else merge(self.data, fresh)
            self.t = t
            self._reader = type("Reader", (Engine,), {"TABLES": t})
            self._direction = {name: i for i, name in enumerate(t.DIRECTIONS)}
        # an Engine only to read levels as the controller does; its leg follows the decisions
        self.reader = self._reader(mission)
        self.mode = t.INITIAL_MODE
        self.states = list(t.INITIAL_STATES)
        self.counters = [[0] * len(t.TRANSITIONS[k][s]) for k, s in enumerate(self.states)]
        self.mode_counters = [0] * len(t.MODE_TRANSITIONS[self.mode])
        self.pending = NOTHING
        self.first = True

    def tick(self, readings, decision) -> None:
        """Count the step that turned `readings` into `decision`."""
        t, data, states = self.t, self.data, self.states
        if t is None:
            raise CoverageError("Recorder.tick before begin()")
        lv = self.reader._levels(readings)[0]
        if self.first:
            data["runs"][decision.arbiter] = data["runs"].get(decision.arbiter, 0) + 1
            self.first = False

        # the mode machine, as Engine.step runs it; every guard of each mode passed through counted
        mode, pending, visited = self.mode, self.pending, None
        while True:
            fired, outcomes = None, data["mode_guards"][mode]
            for j, (target, event, guard, ticks) in enumerate(t.MODE_TRANSITIONS[mode]):
                held = guard is None or guard(lv, states)
                if guard is not None:
                    outcomes[j][0 if held else 1] += 1
                if fired is None:
                    ok = held and (event is None or event in pending)
                    if ticks:
                        ok = held_for(self.mode_counters, j, ok, ticks)
                    if ok:
                        fired = j
            if fired is None:
                break
            data["mode_switches"][mode][fired] += 1
            if visited is None:
                visited = {mode}
            target, event = t.MODE_TRANSITIONS[mode][fired][:2]
            pending = pending - {event}
            mode = target
            self.mode_counters = [0] * len(t.MODE_TRANSITIONS[mode])
            if mode in visited:
                break
            visited.add(mode)
        self.mode = mode
        data["modes"][mode] += 1

        # the modules switched on: every guard of the current state, then the one that fires
        for k in t.MODES_ON[mode]:
            s = states[k]
            transitions, outcomes, counters = t.TRANSITIONS[k][s], data["guards"][k][s], self.counters[k]
            fired = None
            for j, (target, guard, ticks) in enumerate(transitions):
                held = guard(lv, states)
                outcomes[j][0 if held else 1] += 1
                if fired is None and (held_for(counters, j, held, ticks) if ticks else held):
                    fired = j
            if fired is not None:
                data["transitions"][k][s][fired] += 1
                s = states[k] = transitions[fired][0]
                self.counters[k] = [0] * len(t.TRANSITIONS[k][s])
            data["states"][k][s] += 1

        seen = decision.module_states
        if t.MODES[mode] != decision.mode or any(t.STATE_NAMES[k][s] != seen[name]
                                                 for k, (name, s) in enumerate(zip(t.MODULES, states))):
            raise CoverageError(f"tick {decision.tick}: the recorder and the controller disagree "
                                "(begin() not called, or called with another mission?)")
        if decision.direction is not None:
            left, right = decision.strides          # the strides the decision was made with
            data["cells"][self._direction[decision.direction]][
                t.CLASS_OF_DIFF[left - right + t.STRIDE_HI - t.STRIDE_LO]] += 1
        events = decision.events
        if events:
            for e in events:
                if e["source"] == "mission":
                    if e["event"] == "leg":
                        self.reader.leg += 1
                    elif e["event"] == "complete":
                        self.reader.complete = True
            self.pending = frozenset(e["event"] for e in events)
        else:
            self.pending = NOTHING
        data["ticks"] += 1


def empty_like(data: dict) -> dict:
    """Zero counts of the shape of `data` (which `merge` then checks)."""
    def zero(x):
        return [zero(y) for y in x] if isinstance(x, list) else 0
    if not isinstance(data, dict):
        raise CoverageError(f"not pfc coverage data (format {FORMAT})")
    return {**{k: zero(v) for k, v in data.items() if isinstance(v, list)}, "ticks": 0, "runs": {},
            "pfc_coverage": data.get("pfc_coverage"), "spec_sha256": data.get("spec_sha256")}



# ---------------------------------------------------------------- 2. what no run can reach

@dataclass
class Proof:
    """What the exhaustive checks rule out, in the tables' indices; empty sets claim nothing."""
    states: set            # (module, state)
    transitions: set       # (module, state, j)
    guards: set            # (module, state, j, 0 true | 1 false)
    modes: set             # mode
    mode_switches: set     # (mode, j)
    mode_guards: set       # (mode, j, 0 | 1)
    cells: set             # (direction, stride class)


def _nothing() -> Proof:
    return Proof(set(), set(), set(), set(), set(), set(), set())


def prove(spec, arbiters=(None,)) -> Proof:
    """What no run under these arbiters can exercise, by the exhaustive checks' reachable
    configurations (an over-approximation: what is outside them cannot happen). Where the
    checks gave up (too many readings or configurations) nothing is claimed."""
    from .check.verify import MAX_READINGS, _describe, _TooBig, _Verifier
    from .model import NeverSelects
    from .runtime.pf import strides_after

    never = None            # directions a proved `never selects` forbids under every arbiter
    for n, arbiter in enumerate(arbiters):
        v = _Verifier(spec)
        if n == 0 and any(v.domain_size(k) > MAX_READINGS for k in range(len(spec.modules))):
            return _nothing()
        v.run(arbiter)
        proved = {d for p in spec.properties if isinstance(p, NeverSelects) and p.each is None
                  and _describe(p) in v.stats.proved for d in p.directions}
        never = proved if never is None else never & proved
    t, out = v.t, _nothing()
    posts = {kp: {q for q, _, _ in outs} for kp, outs in v.outcomes.items()}
    try:
        situations = v.situations()
    except _TooBig:
        situations = None
    v.steps = 0             # a fresh budget for the guards' truths below

    def truths(guard):
        return {True} if guard is None else v.truths(int(guard.__name__[2:]), None)

    try:
        if situations is None:       # each module alone: the states its own transitions reach
            reach, decided = [set(o) for o in v.options], None
        else:
            reach, decided = [set() for _ in t.MODULES], {mode for mode, _, _ in situations}
            for mode, options, _ in situations:
                for k, qs in enumerate(options):
                    reach[k].update(qs)
                    if k in t.MODES_ON[mode]:
                        for q in qs:
                            reach[k].update(posts[(k, q)])
        # after the mission completes the checks look no further: a module goes on through
        # whatever its transitions reach, a mode through any transition that can fire
        if t.MISSION is not None or situations is None:
            for k in range(len(t.MODULES)):
                todo = list(reach[k])
                while todo:
                    for q in posts[(k, todo.pop())] - reach[k]:
                        reach[k].add(q)
                        todo.append(q)
        emitted = {e for k in range(len(t.MODULES)) for q in reach[k] for e, _, _ in t.EMITS[k][q]}
        if t.MISSION is not None:
            emitted |= {"leg", "complete"}
        entered = None
        if decided is not None:
            entered, todo = set(decided) | {t.INITIAL_MODE}, list(decided | {t.INITIAL_MODE})
            while todo:
                for target, event, guard, _ in t.MODE_TRANSITIONS[todo.pop()]:
                    if target not in entered and (event is None or event in emitted) and True in truths(guard):
                        entered.add(target)
                        todo.append(target)
            if t.MISSION is not None:
                decided = entered
        for k, per in enumerate(t.TRANSITIONS):
            for p, transitions in enumerate(per):
                for j, (target, guard, _) in enumerate(transitions):
                    can = truths(guard) if p in reach[k] else set()
                    out.guards.update((k, p, j, i) for i, b in enumerate((True, False)) if b not in can)
                    if True not in can or (target != p and target not in posts[(k, p)]):
                        out.transitions.add((k, p, j))
            out.states.update((k, q) for q in range(len(per)) if q not in reach[k])
        if entered is not None:
            out.modes = set(range(len(t.MODES))) - decided
            for mode, transitions in enumerate(t.MODE_TRANSITIONS):
                for j, (_, event, guard, _) in enumerate(transitions):
                    can = truths(guard) if mode in entered else set()
                    if guard is not None:
                        out.mode_guards.update((mode, j, i) for i, b in enumerate((True, False)) if b not in can)
                    if True not in can or (event is not None and event not in emitted):
                        out.mode_switches.add((mode, j))
    except _TooBig:
        return _nothing()

    # the stride pairs any sequence of commands reaches from the start, and their classes
    seen, todo = {tuple(t.STRIDE_START)}, [tuple(t.STRIDE_START)]
    while todo:
        strides = todo.pop()
        for effects in t.EFFECTS:
            after = tuple(strides_after(strides, effects, t.STRIDE_LO, t.STRIDE_HI))
            if after not in seen:
                seen.add(after)
                todo.append(after)
    classes = {t.CLASS_OF_DIFF[a - b + t.STRIDE_HI - t.STRIDE_LO] for a, b in seen}
    out.cells = {(d, c) for d, name in enumerate(t.DIRECTIONS) for c in range(len(t.STRIDE_CLASSES))
                 if name in never or c not in classes}
    return out


# ---------------------------------------------------------------- 3. the report

@dataclass(frozen=True)
class Item:
    category: str
    name: str
    path: str
    line: int
    hits: int
    status: str            # hit | missed | unreachable

    @property
    def where(self) -> str:
        return f"{self.path}:{self.line}"


@dataclass
class Report:
    spec: str
    data: dict
    items: list            # in the spec's order, category by category

    def summary(self) -> dict:
        """Per category: total, hit, missed, unreachable, and percent hit of the reachable."""
        out = {}
        for c in CATEGORIES:
            mine = [i for i in self.items if i.category == c]
            n = {s: sum(i.status == s for i in mine) for s in ("hit", "missed", "unreachable")}
            reachable = n["hit"] + n["missed"]
            out[c] = {"total": len(mine), **n,
                      "percent": round(100 * n["hit"] / reachable, 1) if reachable else 100.0}
        return out


def build(spec, data: dict, proof: Proof) -> Report:
    """Counts and proof → one item per state, transition, guard outcome, mode, mode switch and
    table cell, each with its spec line."""
    from .codegen.lower import lower, priority_order
    from .runtime.pf import table_row

    low = lower(spec)
    items = []

    def add(category, name, span, hits, claimed):
        status = "hit" if hits else "unreachable" if claimed else "missed"
        items.append(Item(category, name, span.path if span else spec.path, span.line if span else 1, hits, status))

    for k, mod in enumerate(spec.modules):
        for s, st in enumerate(mod.states):
            add("states", f"{mod.name}.{st.name}", st.span or mod.span, data["states"][k][s], (k, s) in proof.states)
    for k, mod in enumerate(spec.modules):
        for s, st in enumerate(mod.states):
            order = priority_order(spec, st.transitions)
            for i, tr in enumerate(st.transitions):
                j = order.index(i)
                add("transitions", f"{mod.name}: {st.name} -> {tr.target}", tr.span,
                    data["transitions"][k][s][j], (k, s, j) in proof.transitions)
    for k, mod in enumerate(spec.modules):
        for s, st in enumerate(mod.states):
            order = priority_order(spec, st.transitions)
            for i, tr in enumerate(st.transitions):
                j = order.index(i)
                for o, word in enumerate(("true", "false")):
                    add("guard outcomes", f"{mod.name}: {st.name} -> {tr.target}: guard {word}", tr.span,
                        data["guards"][k][s][j][o], (k, s, j, o) in proof.guards)
    for m, md in enumerate(spec.modes):
        add("modes", md.name, md.span, data["modes"][m], m in proof.modes)
    for m, md in enumerate(spec.modes):
        order = priority_order(spec, md.transitions)
        for i, tr in enumerate(md.transitions):
            j = order.index(i)
            how = f" on {tr.event}" if tr.event else ""
            add("mode switches", f"{md.name} -> {tr.target}{how}", tr.span,
                data["mode_switches"][m][j], (m, j) in proof.mode_switches)
            if tr.guard is not None:
                for o, word in enumerate(("true", "false")):
                    add("guard outcomes", f"mode {md.name} -> {tr.target}: guard {word}", tr.span,
                        data["mode_guards"][m][j][o], (m, j, o) in proof.mode_guards)
    table = spec.table
    row_of = {row.direction: r for r, row in enumerate(table.rows) if row.direction is not None}
    fixed = {f.direction: f for f in table.fixed}
    shift = {x.stride_class: spec.value(x.rows) for x in table.shifts}
    for d, name in enumerate(low.directions):
        for c, cls in enumerate(low.class_names):
            if name in fixed:
                span = fixed[name].span
            else:
                span = table.rows[table_row(row_of[name], shift[cls], len(table.rows))].span
            command = low.commands[low.decide[d][c]]
            add("table cells", f"{name} x {cls}: {command}", span, data["cells"][d][c], (d, c) in proof.cells)
    return Report(spec.path, data, items)


def as_json(report: Report) -> str:
    """The report as one JSON document, in a fixed order."""
    return json.dumps({"spec": report.spec, "runs": report.data["runs"], "ticks": report.data["ticks"],
                       "summary": report.summary(),
                       "items": [{"category": i.category, "name": i.name, "where": i.where, "hits": i.hits,
                                  "status": i.status} for i in report.items]}, indent=2)


def terminal(report: Report, console) -> None:
    """Print the summary table, then what no run exercised, then what no run can."""
    from rich.table import Table

    runs = ", ".join(f"{n} {a}" for a, n in sorted(report.data["runs"].items())) or "no runs"
    table = Table(title=f"coverage of {report.spec}: {runs}, {report.data['ticks']:,} ticks")
    for name, justify in (("", "left"), ("covered", "right"), ("total", "right"), ("%", "right"),
                          ("never", "right"), ("unreachable", "right")):
        table.add_column(name, justify=justify)
    for c, s in report.summary().items():
        table.add_row(c, str(s["hit"]), str(s["total"] - s["unreachable"]), f"{s['percent']:.1f}",
                      str(s["missed"]), str(s["unreachable"]))
    console.print(table)
    for status, title in (("missed", "never exercised"), ("unreachable", "unreachable (proved by the exhaustive checks)")):
        chosen = [i for i in report.items if i.status == status]
        if not chosen:
            continue
        listing = Table(title=f"{title}: {len(chosen)}", show_header=False)
        listing.add_column("where", no_wrap=True)
        listing.add_column("category")
        listing.add_column("item")
        for i in chosen:
            listing.add_row(i.where, i.category, i.name)
        console.print(listing)


CSS = """body { font-family: sans-serif; margin: 1em 2em; }
table.summary { border-collapse: collapse; margin-bottom: 1em; }
table.summary td, table.summary th { border: 1px solid #ccc; padding: 2px 8px; text-align: right; }
table.summary td:first-child { text-align: left; }
table.source { border-collapse: collapse; font-family: monospace; width: 100%; }
table.source td { padding: 0 6px; vertical-align: top; }
td.n, td.hits { text-align: right; color: #666; width: 4em; }
td.src { white-space: pre; }
tr.hit { background: #dfd; } tr.miss { background: #fcc; } tr.part { background: #ffc; }
tr.unreachable { background: #e4e4e4; color: #555; }
span.key { padding: 0 6px; margin-right: 6px; }
"""


def line_class(items) -> str:
    """A line's colour from its items: all hit, none hit, some, or only unreachable (or none)."""
    live = [i for i in items if i.status != "unreachable"]
    if not items:
        return "none"
    if not live:
        return "unreachable"
    hit = sum(i.status == "hit" for i in live)
    return "hit" if hit == len(live) else "miss" if hit == 0 else "part"


def html(report: Report, spec, sources: dict) -> str:
    """The spec's every file, annotated: each line coloured by its items' hits, with its count
    and, on hover, each item and its count. Self-contained, every text escaped."""
    e = _html.escape
    by_line: dict = {}
    for i in report.items:
        by_line.setdefault((i.path, i.line), []).append(i)
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f"<title>pfc coverage: {e(report.spec)}</title>", f"<style>\n{CSS}</style></head><body>",
           f"<h1>Coverage of {e(report.spec)}</h1>"]
    runs = ", ".join(f"{n} {a}" for a, n in sorted(report.data["runs"].items())) or "no runs"
    out.append(f"<p>{e(runs)}, {report.data['ticks']:,} ticks. "
               '<span class="key" style="background:#dfd">exercised</span>'
               '<span class="key" style="background:#ffc">partly</span>'
               '<span class="key" style="background:#fcc">never</span>'
               '<span class="key" style="background:#e4e4e4">unreachable (proved)</span></p>')
    out.append('<table class="summary"><tr><th></th><th>covered</th><th>total</th><th>%</th>'
               "<th>never</th><th>unreachable</th></tr>")
    for c, s in report.summary().items():
        out.append(f"<tr><td>{e(c)}</td><td>{s['hit']}</td><td>{s['total'] - s['unreachable']}</td>"
                   f"<td>{s['percent']:.1f}</td><td>{s['missed']}</td><td>{s['unreachable']}</td></tr>")
    out.append("</table>")
    for n, f in enumerate(spec.files):
        out.append(f'<h2 id="file{n}">{e(f.path)}</h2>')
        out.append('<table class="source">')
        for number, text in enumerate(sources[f.path].lstrip("\ufeff").splitlines(), 1):
            items = by_line.get((f.path, number), [])
            cls = line_class(items)
            primary = [i.hits for i in items if i.category != "guard outcomes"] or [i.hits for i in items]
            hits = str(sum(primary)) if items else ""
            title = "; ".join(f"{i.name}: {i.hits} ({i.status})" for i in items)
            attr = f' title="{e(title)}"' if title else ""
            out.append(f'<tr class="{cls}" id="f{n}-{number}"{attr}><td class="n">{number}</td>'
                       f'<td class="hits">{hits}</td><td class="src">{e(text)}</td></tr>')
        out.append("</table>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
