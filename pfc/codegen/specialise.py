"""Lowered spec → `step.py`: the spec's tick as straight-line Python, nothing interpreted.

`runtime/engine.py` runs any spec by walking its tables; this writes, for one spec, the code
that walk would execute. What the spec fixes is decided here, once:

- a distance level is never computed: a guard's `dist[3] <= near` becomes `d0_3 < 30`, the
  level's bound in cm, so a reading is checked and then only compared;
- each module's transitions are an `if`/`elif` chain on its state, in priority order, and its
  vector a constant, a table indexed by the peak's direction, or constants changed by the
  rules that touch them (a rule's ⊕ with a constant folds to a constant);
- the ⊕ sum is unrolled per mode, over the modules that mode switches on, direction by
  direction; selection tries directions nearest the front first;
- Table 1 is one look-up per (direction, stride difference), and the strides after each
  command one look-up per (command, left, right).

The guard texts `lower.py` writes are a small language (`lv[k][e] OP n`, `S[k] == s`,
`bearing_of(k, lv[k]) OP d`, `and`, `or`, `not`, `True`, `False`, integers); `_local`
rewrites its atoms into this file's local names. Integers only on the hot path: readings
are compared, never converted, except a compass's heading (rounded to whole degrees, as the
reference does). Decisions equal `Engine`'s exactly: tests/test_specialise.py holds them to
it on every bundled spec, on random and simulated readings, and on the fuzzers' specs.
"""

from __future__ import annotations

import contextlib
import pprint
import re
import textwrap

from ..runtime.pf import combine, strides_after
from .lower import PLUS_CELLS, Lowered

INDENT = "    "
LONG_CHAIN = 24     # transitions: more than this and the chain is flat `if`s (a long elif nests in the AST)
TABLE_STRIDES = 64  # strides within 0 .. this: their successors are one table; else computed
MAX_ZERO_VARIANTS = 2   # per mode, modules whose ⊕ is skipped when their vector is ZERO (2^n sums written)


def _py(value) -> str:
    return pprint.pformat(value, width=100, compact=True, sort_dicts=False)


class _Code:
    def __init__(self):
        self.lines: list[str] = []
        self.depth = 0

    def __call__(self, text: str = ""):
        self.lines.append(INDENT * self.depth + text if text else "")

    def block(self, head: str):
        self(head)
        return _Indent(self)


class _Indent:
    def __init__(self, code):
        self.code = code

    def __enter__(self):
        self.code.depth += 1

    def __exit__(self, *exc):
        self.code.depth -= 1


class _Specialiser:
    def __init__(self, low: Lowered):
        self.L = low
        self.n = len(low.directions)
        self.kinds = [s["kind"] for s in low.sensors]
        self.mission_compass = low.mission["compass"] if low.mission else None
        self.code = _Code()
        self.consts: list[str] = []           # module-level tables, in the order first used
        self.uses_held = [any(after > 1 for st in mod["states"] for _, _, after in st["emits"])
                          for mod in low.modules]
        self.uses_counters = [any(n for st in mod["states"] for _, _, n in st["transitions"])
                              for mod in low.modules]
        self.wholes = self.whole_sensor_chains()
        texts = [self.local(g) for g in low.guards] + \
            [self.local(f"({test})") for mod in low.modules for st in mod["states"]
             for rule in st["rules"] for _, test, _ in rule]
        self.extremes = set(re.findall(r"\b(?:lo|hi)\d+\b", " ".join(texts)))
        # modules with a state whose vector is 0 everywhere, whatever the readings
        self.zeroable = [any(st["peak"] is None and not st["rules"] and not any(st["base"]) for st in mod["states"])
                         for mod in low.modules]
        self.plus = self.plus_table()

    # ------------------------------------------------------------ guards
    _ATOM = re.compile(r"bearing_of\((\d+), lv\[\d+\]\)|lv\[(\d+)\]\[(\d+)\] (<=|>=|==|!=|<|>) (-?\d+)|S\[(\d+)\]")

    def local(self, text: str) -> str:
        """A guard or test of lower.py's, over this file's local names."""
        def atom(mt):
            if mt.group(1) is not None:
                return f"b{mt.group(1)}"
            if mt.group(6) is not None:
                return f"S{mt.group(6)}"
            k, e, op, n = int(mt.group(2)), int(mt.group(3)), mt.group(4), int(mt.group(5))
            if self.kinds[k] == "distance":
                return _in_cm(f"d{k}_{e}", self.L.sensors[k]["thresholds"], op, n)
            if self.kinds[k] == "compass":
                return f"{self.compass_direction(k)} {op} {n}"
            return f"l{k}_{e} {op} {n}"
        out = self._ATOM.sub(atom, text)
        assert "lv[" not in out and "S[" not in out, out
        for chain, whole in self.wholes:
            if chain in out:
                out = out.replace(chain, whole)
        return out

    def whole_sensor_chains(self) -> list[tuple[str, str]]:
        """A test of every element of one sensor, joined by `or` or `and`, as one comparison:
        the least or greatest distance against the bound, or the receivers' levels as a tuple.
        Only whole parenthesised chains (lower.py writes every and / or in parentheses) or
        a whole rule test are rewritten, so precedence cannot change."""
        out = []
        for k, s in enumerate(self.L.sensors):
            count = s["count"]
            if count < 2:
                continue
            if s["kind"] == "distance":
                for bound in map(_cm, sorted(set(s["thresholds"]))):
                    for op, any_, all_ in (("<", f"lo{k} < {bound}", f"hi{k} < {bound}"),
                                           (">=", f"hi{k} >= {bound}", f"lo{k} >= {bound}")):
                        tests = [f"d{k}_{e} {op} {bound}" for e in range(count)]
                        out.append((" or ".join(tests), any_))
                        out.append((" and ".join(tests), all_))
            elif s["kind"] == "landmark":
                for n in range(3):
                    same = _py((n,) * count)
                    for op, any_, all_ in (("==", f"{n} in lv{k}", f"lv{k} == {same}"),
                                           ("!=", f"lv{k} != {same}", f"{n} not in lv{k}")):
                        tests = [f"l{k}_{e} {op} {n}" for e in range(count)]
                        out.append((" or ".join(tests), any_))
                        out.append((" and ".join(tests), all_))
                    # how many receivers are at level n (a count test)
                    out.append((" + ".join(f"(l{k}_{e} == {n})" for e in range(count)), f"lv{k}.count({n})"))
        # longest first, parenthesised: a chain is rewritten only where it stands alone
        return [(f"({chain})", f"({whole})") for chain, whole in sorted(out, key=lambda x: -len(x[0]))]

    def guard(self, g: int | None) -> str:
        return "True" if g is None else self.local(self.L.guards[g])

    def compass_direction(self, k: int) -> str:
        """A compass's direction of the leg's bearing, -1 with none (only the mission's compass has one)."""
        return f"c{k}" if k == self.mission_compass else "-1"

    def const(self, name: str, value, comment: str = "") -> str:
        self.consts.append(f"{name} = {_py(value)}" + (f"   # {comment}" if comment else ""))
        return name

    # ------------------------------------------------------------ the file
    def run(self) -> str:
        L, c = self.L, self.code
        c("def step(self, readings):")
        with _Indent(c):
            c('"""One control tick: docs/language.md, "Semantics"; runtime/engine.py does the same by table."""')
            self.readings()
            c("self.tick = tick = self.tick + 1")
            c("strides = self.strides")
            with c.block("if type(strides) is not tuple:"):
                c("strides = tuple(strides)")
            c("sl, sr = strides")
            c(f"{', '.join(f'S{k}' for k in range(len(L.modules)))}{',' if len(L.modules) == 1 else ''} = self.states"
              if L.modules else "")
            self.modes()
            c("events = []")
            for k in range(len(L.modules)):
                self.module(k)
            self.arbitrate()
            self.table()
            self.mission()
            c(f"self.states = states = ({''.join(f'S{k}, ' for k in range(len(L.modules)))})")
            c("d = _new(Decision)")
            c("d._r = (_t, COMMANDS[command], DIRECTION[best], MODES[m], F, states, vectors, strides, events, tick, "
              "self.arbiter, decider, MODES_ON[m])")
            c("return d")
        body = c.lines
        rest = _HELPERS + "\n".join(self.consts) + "\n\n\n" + self.support() + \
            "\n".join(INDENT + line if line else "" for line in body) + "\n"
        return _HEAD.format(spec=L.spec_name) + _imports(rest) + rest

    def support(self) -> str:
        L = self.L
        span = L.stride_hi - L.stride_lo
        decide = tuple(tuple(L.decide[d][L.class_of_diff[i]] for i in range(2 * span + 1)) for d in range(self.n))
        text = ["DIRECTION = DIRECTIONS + (None,)   # by selected direction, -1: none (Stop)",
                f"DECIDE = {_py(decide)}   # Table 1 by (direction, left - right stride + {span})",
                f"NEGATIVE = {_py((-1,) * self.n)}   # subsumption with no layer active",
                f"ZERO = {_py((0,) * self.n)}   # no module switched on"]
        if 0 <= L.stride_lo and L.stride_hi <= TABLE_STRIDES:
            after = tuple(tuple(tuple(tuple(strides_after((a, b), eff, L.stride_lo, L.stride_hi))
                                      if L.stride_lo <= b else None for b in range(L.stride_hi + 1))
                                if L.stride_lo <= a else None for a in range(L.stride_hi + 1))
                          for eff in L.effects)
            text.append(f"AFTER = {_py(after)}   # (left, right) after a command, by (command, left, right)")
        on = [tuple(k in md["on"] for md in L.modes) for k in range(len(L.modules))]
        for k, flags in enumerate(on):
            if not all(flags):
                text.append(f"ON{k} = {_py(flags)}   # {L.modules[k]['name']} is switched on, by mode")
        text.append("")
        text.append("")
        text.append(_CLASS.format(initial=", ".join(str(s["initial"]) for s in L.modules) +
                                  ("," if len(L.modules) == 1 else ""),
                                  start=_py(tuple(L.stride_start))))
        return "\n".join(text)

    # ------------------------------------------------------------ 1. readings
    def readings(self):
        c, L = self.code, self.L
        with c.block("if type(readings) is not dict:"):
            with c.block("if not isinstance(readings, dict):"):
                c('raise ValueError("readings must be a mapping of sensor name to reading")')
            c("readings = _plain(readings)   # a dict subclass: read as the reference reads it")
        for k, s in enumerate(L.sensors):
            name, count = s["name"], s["count"]
            c(f"# {name}, {s['src']}")
            with c.block("try:"):
                c(f"r = readings[{name!r}]")
            with c.block("except KeyError:"):
                c(f"raise no_reading({name!r}) from None")
            if s["kind"] == "distance":
                names = [f"d{k}_{e}" for e in range(count)]
                refuse = f"classify({name!r}, r, {count}, {_py(s['thresholds'])})   # raises the reference's error"
                with c.block(f"if (type(r) is not list and type(r) is not tuple) or len(r) != {count}:"):
                    c(refuse)
                c(f"{', '.join(names)}{',' if count == 1 else ''} = r")
                fast = f"lo{k}" in self.extremes and count > 1    # see below
                if fast:
                    c(f"floats = {' and '.join(f'type({x}) is float' for x in names)}")
                with c.block("if not floats:" if fast else f"if not ({' and '.join(f'type({x}) is float' for x in names)}):"):
                    c("# the drivers' and the simulator's readings are floats; a user's may be ints")
                    with c.block(f"if not {{{', '.join(f'type({x})' for x in names)}}} <= NUMBERS:"):
                        c(refuse)
                for var, op, what in ((f"lo{k}", "<", "the nearest"), (f"hi{k}", ">", "the farthest")):
                    if var in self.extremes:
                        c(f"# {what}: tests of every element compare it (pairwise: cheaper than {'min' if op == '<' else 'max'}())")
                        _tournament(c, var, names, op)
                # a chained comparison is false for NaN too; 1e9 is LARGEST
                if fast:
                    c("# one test for the common case, floats: their sum is NaN when an element is, and below 1e9")
                    c("# only if each element is, none being below the nearest")
                with (c.block(f"if not (floats and 0.0 <= lo{k} and {' + '.join(names)} < 1e9):") if fast
                      else contextlib.nullcontext()):
                    with c.block(f"if not ({' and '.join(f'0.0 <= {x} < 1e9' for x in names)}):"):
                        c(refuse)
            elif s["kind"] == "landmark":
                self.landmark(k, s)
            else:
                with c.block("if type(r) not in NUMBERS or not -1e9 < r < 1e9:   # the largest reading, exactly"):
                    c(f"compass_degrees({name!r}, r)   # raises the reference's error")
                c(f"h{k} = (r if type(r) is int else round(r)) % 360   # a compass with a resolution reads ints")
        if self.mission_compass is not None:
            k = self.mission_compass
            c("# the leg's bearing, relative to the heading (compass bearings turn clockwise, directions counter-clockwise)")
            c("lb = None if self.complete else self._bearings[self.leg]")
            c(f"c{k} = -1 if lb is None else NEAREST[(h{k} - lb) % 360]")

    def landmark(self, k: int, s: dict):
        """A landmark sensor's levels, receiver by receiver (tick.receiver: the reference's
        reading of one); tick.receivers for a reading of another shape, to read or refuse it."""
        c, L, name, count = self.code, self.L, s["name"], s["count"]
        raw = [f"r{k}_{e}" for e in range(count)]
        levels = [f"l{k}_{e}" for e in range(count)]
        # only a leg's landmark counts (tick.ControllerState.target)
        target = "None if self.complete else self._targets[self.leg]" if L.mission is not None else "None"
        c(f"lv{k} = None")
        with c.block(f"if (type(r) is list or type(r) is tuple) and len(r) == {count}:"):
            c(f"{', '.join(raw)}{',' if count == 1 else ''} = r")
            with c.block(f"if {' and '.join(f'{x} is None' for x in raw)}:"):
                c(f"{' = '.join(levels)} = 0   # nothing received: the common case")
                c(f"lv{k} = {_py((0,) * count)}")
                c(f"p{k} = None")
                c(f"b{k} = -1")
            with c.block("else:"):
                if target != "None":
                    c(f"t = {target}")
                t = "t" if target != "None" else "None"
                c("# per receiver: nothing; one well-formed frame, read in place (another landmark's: as if")
                c("# nothing were seen); or tick.receiver, to read anything else or refuse it. A plain dict")
                c("# without `id` or `beam` raises KeyError: tick.receivers below reads or refuses it all")
                with c.block("try:"):
                    for e, x in enumerate(raw):
                        ident, beam = f"i{k}_{e}", f"b{k}_{e}"
                        with c.block(f"if {x} is None:"):
                            c(f"{levels[e]} = 0")
                        with c.block(f"elif type({x}) is dict and type({ident} := {x}['id']) is int and "
                                     f"(({beam} := {x}['beam']) == 'wide' or {beam} == 'short'):"):
                            seen = f"1 if {beam} == 'wide' else 2"
                            c(f"{levels[e]} = 0 if {ident} != t and t is not None else {seen}" if t == "t"
                              else f"{levels[e]} = {seen}")
                        with c.block("else:"):
                            c(f"{levels[e]}, {ident} = receiver({name!r}, {x}, {t})")
                    c(f"lv{k} = ({', '.join(levels)}{',' if count == 1 else ''})")
                with c.block("except KeyError:"):
                    c(f"pass   # lv{k} is still None")
                with c.block(f"if lv{k} is not None:"):
                    c("# the strongest beam names the landmark, the first of equals in front order")
                    cases = [(f"{levels[e]} == {lvl}", e) for lvl in (2, 1) for e in s["order"]]
                    for i, (test, e) in enumerate(cases):
                        with c.block(f"{'if' if i == 0 else 'elif'} {test}:"):
                            d = s["guards"][e][0]
                            c(f"p{k} = ({d}, i{k}_{e})   # {name}[{e}], {L.directions[d]}")
                    with c.block("else:"):
                        c(f"p{k} = None")
                    c(f"b{k} = -1 if p{k} is None else p{k}[0]")
        with c.block(f"if lv{k} is None:"):
            c(f"lv{k}, ids = receivers({name!r}, r, {count}, {target})")
            c(f"{', '.join(levels)}{',' if count == 1 else ''} = lv{k}")
            c(f"best = strongest({k}, lv{k}) if any(lv{k}) else None")
            c(f"p{k} = None if best is None else (GUARDED[{k}][best][0], ids[best])   # (direction, landmark)")
            c(f"b{k} = -1 if p{k} is None else p{k}[0]")

    # ------------------------------------------------------------ 2. event modes
    def modes(self):
        c, L = self.code, self.L
        c("m = self.mode")
        if not any(md["transitions"] for md in L.modes):
            return
        c("pending = self.pending")
        c("visited = None")
        c("# the mode machine: transitions chain while one fires, each event consumed once")
        with c.block("while True:"):
            def branch(i):
                md = L.modes[i]
                c(f"# {md['name']}{', ' + md['src'] if md['src'] else ''}")
                if not md["transitions"]:
                    c("break")
                    return
                if any(n for *_, n in md["transitions"]):
                    c("mc = self.mode_counters")
                fired = []
                for j, (target, event, g, ticks) in enumerate(md["transitions"]):
                    cond = " and ".join(x for x in (f"{event!r} in pending" if event else "",
                                                    self.guard(g) if g is not None else "") if x) or "True"
                    if ticks:
                        cond = f"held_for(mc, {j}, {cond}, {ticks})"
                    fired.append((cond, [f"nxt, ev = {target}, {event!r}   # -> {L.modes[target]['name']}"]))
                self.chain(fired, ["break"])
            self.dispatch("m", len(L.modes), branch)
            with c.block("if visited is None:"):
                c("visited = {m}")
            c("pending = pending - {ev}")
            c("m = nxt")
            c("self.mode_counters = [0] * MODE_TRANSITION_COUNT[m]")
            with c.block("if m in visited:"):
                c("break")
            c("visited.add(m)")
        c("self.mode = m")
        self.consts.append(f"MODE_TRANSITION_COUNT = {_py(tuple(len(md['transitions']) for md in L.modes))}")

    def chain(self, cases, otherwise):
        """if / elif over (condition, statements); `otherwise` when none holds."""
        c = self.code
        if len(cases) > LONG_CHAIN:
            c("done = False")
            for cond, body in cases:
                with c.block(f"if not done and {cond}:"):
                    for line in body:
                        c(line)
                    c("done = True")
            if otherwise:
                with c.block("if not done:"):
                    for line in otherwise:
                        c(line)
            return
        for j, (cond, body) in enumerate(cases):
            with c.block(f"{'if' if j == 0 else 'elif'} {cond}:"):
                for line in body:
                    c(line)
        if otherwise:
            if cases:
                with c.block("else:"):
                    for line in otherwise:
                        c(line)
            else:
                for line in otherwise:
                    c(line)

    def dispatch(self, var: str, count: int, branch, lo: int = 0, hi: int | None = None):
        """Code for `branch(i)` where var == i, for i in lo .. hi - 1: halves, then a short chain."""
        c = self.code
        hi = count if hi is None else hi
        if hi - lo == 1:
            branch(lo)
        elif hi - lo <= 4:
            for i in range(lo, hi):
                head = "if" if i == lo else "elif"
                with c.block(f"{head} {var} == {i}:" if i < hi - 1 else "else:"):
                    branch(i)
        else:
            mid = (lo + hi) // 2
            with c.block(f"if {var} < {mid}:"):
                self.dispatch(var, count, branch, lo, mid)
            with c.block("else:"):
                self.dispatch(var, count, branch, mid, hi)

    # ------------------------------------------------------------ 3. modules
    def module(self, k: int):
        c, L = self.code, self.L
        mod = L.modules[k]
        on_everywhere = all(k in md["on"] for md in L.modes)
        c(f"# ---- {mod['name']}, {mod['src']}")
        with contextlib.nullcontext() if on_everywhere else c.block(f"if ON{k}[m]:"):
            self.module_body(k)

    def module_body(self, k: int):
        c, mod = self.code, self.L.modules[k]
        if self.uses_held[k]:
            c("H = self.held")
        if any(st["transitions"] for st in mod["states"]):
            def transitions(p):
                st = mod["states"][p]
                if not st["transitions"]:
                    c("pass")
                    return
                if any(n for _, _, n in st["transitions"]):
                    c(f"C = self.counters[{k}]")
                cases = []
                for j, (target, g, ticks) in enumerate(st["transitions"]):
                    cond = self.guard(g)
                    if ticks:
                        cond = f"held_for(C, {j}, {cond}, {ticks})"
                    body = [f"S{k} = {target}   # {st['name']} -> {mod['states'][target]['name']}"]
                    if self.uses_held[k]:
                        body.append(f"H[{k}] = 0")
                    if self.uses_counters[k]:
                        body.append(f"self.counters[{k}] = {_py([0] * len(mod['states'][target]['transitions']))}")
                    cases.append((cond, body))
                self.chain(cases, [])
            c("# transitions, highest priority first")
            self.dispatch(f"S{k}", len(mod["states"]), transitions)
        if self.uses_held[k]:
            c(f"H[{k}] += 1")
        c("# the vector of the state it is in now, and its events")
        self.dispatch(f"S{k}", len(mod["states"]), lambda p: self.vector(k, p))

    def vector(self, k: int, p: int):
        c, L = self.code, self.L
        mod, st = L.modules[k], L.modules[k]["states"][p]
        name = f"V{k}_{p}"
        c(f"# {mod['name']}.{st['name']}, {st['src']}")
        peak = None
        if st["peak"] is not None:
            kind, sk, _ = st["peak"]
            peak = self.compass_direction(self.mission_compass) if kind == "compass" and \
                self.mission_compass is not None else "-1" if kind == "compass" else f"b{sk}"
        if peak is not None:
            table = []
            for d in range(self.n):
                v = list(st["base"])
                for e, x in st["spread"][d]:
                    v[e] = x
                table.append(tuple(v))
            table.append(tuple(st["base"]))
            self.const(name, tuple(table), f"{mod['name']}.{st['name']} by the peak's direction, -1: none")
            source = f"{name}[{peak}]"
        elif not any(st["base"]) and not st["rules"]:
            source = "ZERO"           # one object: the ⊕ sum skips it by identity
        else:
            self.const(name, tuple(st["base"]), f"{mod['name']}.{st['name']}")
            source = name
        rules = [r for rule in st["rules"] for r in rule]
        if not rules:
            c(f"v{k} = {source}")
        else:
            known: list[int | None]
            if peak is not None:
                c(f"{', '.join(f'x{d}' for d in range(self.n))}{',' if self.n == 1 else ''} = {source}")
                known = [None] * self.n
            else:
                known = list(st["base"])
            group: list = []          # rules in a row with one test share one `if`
            for d, test, value in rules + [(None, None, None)]:
                test = test and self.local(f"({test})")
                if d is not None and known[d] is not None and \
                        _clamp(combine(known[d], value), value, L.lo, L.hi) == known[d]:
                    continue          # the rule cannot change x_d
                if group and (test != group[0][1] or known[d] is not None):
                    with c.block(f"if {group[0][1]}:"):
                        for gd, _, gv in group:
                            self.rule(gd, gv)
                    group = []
                if d is None:
                    break
                if known[d] is not None:
                    c(f"x{d} = {_clamp(combine(known[d], value), value, L.lo, L.hi)} if {test} else {known[d]}")
                    known[d] = None
                else:
                    group.append((d, test, value))
            c(f"v{k} = ({', '.join(str(x) if x is not None else f'x{d}' for d, x in enumerate(known))}"
              f"{',' if self.n == 1 else ''})")
        for event, payload, after in st["emits"]:
            ident = f"p{payload}[1] if p{payload} is not None else None" \
                if payload is not None and self.kinds[payload] == "landmark" else "None"
            line = f"events.append({{'event': {event!r}, 'source': {mod['name']!r}, 'id': {ident}}})"
            if after > 1:
                with c.block(f"if H[{k}] >= {after}:"):
                    c(line)
            else:
                c(line)

    def rule(self, d: int, value: int):
        """x_d = clamp(x_d ⊕ value), inside the `if` of the rule's test (runtime/engine.py's
        vectors via tables.py)."""
        c, lo, hi, x = self.code, self.L.lo, self.L.hi, f"x{d}"
        if value > 0:
            # x ⊕ v = x + v for x >= 0, else x: only the sum can pass HI
            with c.block(f"if {x} >= 0:"):
                c(f"{x} = {x} + {value} if {x} <= {hi - value} else {hi}")
        elif value < 0:
            # x ⊕ v = x + v for x <= 0, else v
            c(f"{x} = ({x} + {value} if {x} >= {lo - value} else {lo}) if {x} <= 0 else {value}")
        else:
            with c.block(f"if {x} > {hi}:"):
                c(f"{x} = {hi}")

    # ------------------------------------------------------------ 4. the arbiter
    def arbitrate(self):
        c, L = self.code, self.L
        c("# ---- the arbiter")
        c("potential = self._potential")

        def per_mode(i):
            on = L.modes[i]["on"]
            c(f"vectors = ({''.join(f'v{k}, ' for k in on)})   # of MODES_ON[m]")
            with c.block("if potential:"):
                zeroable = [k for k in on if self.zeroable[k]][:MAX_ZERO_VARIANTS]
                self.combine(list(on), zeroable)
        self.dispatch("m", len(L.modes), per_mode)
        with c.block("if potential:"):
            c("decider = None")
            names = [f"F{d}" for d in range(self.n)]
            c(f"{', '.join(names)}{',' if self.n == 1 else ''} = F")
            c("# the largest, pairwise: max() costs more than the whole tournament")
            _tournament(c, "top", names, ">")
            cases = [(f"F{d} == top", [f"best = {d}   # {L.directions[d]}"]) for d in L.front_order[:-1]]
            last = L.front_order[-1]
            self.chain([("top < 0", ["best = -1   # every direction vetoed: Stop"])] + cases,
                       [f"best = {last}   # {L.directions[last]}"])
        with c.block("else:"):
            c("# subsumption: the first layer whose module is on and whose guard holds decides")
            c("best, decider, F = -1, None, NEGATIVE")
            cases = []
            for k, g in L.layers:
                on_everywhere = all(k in md["on"] for md in L.modes)
                cond = " and ".join(x for x in ("" if on_everywhere else f"ON{k}[m]",
                                                f"({self.guard(g)})" if g is not None else "") if x) or "True"
                cases.append((cond, [f"decider, F = {L.modules[k]['name']!r}, v{k}",
                                     "best = select(F, FRONT_ORDER)", "best = -1 if best is None else best"]))
            self.chain(cases, [])
        with c.block("if self.complete:"):
            c("best = -1")

    def plus_table(self) -> str | None:
        """The name of the table of x ⊕ y the sums index, or None to compute them. Every
        potential lies in lo .. hi (the checks see to it), so a sum of n vectors in n * lo ..
        n * hi: the left operand of the last ⊕ of the largest mode's sum in (n - 1) times that."""
        L = self.L
        n = max((len(md["on"]) for md in L.modes), default=0)
        y_lo, y_hi = min(L.lo, 0), max(L.hi, 0)
        x_lo, x_hi = (n - 1) * y_lo, (n - 1) * y_hi
        if n < 2 or (x_hi - x_lo + 1) * (y_hi - y_lo + 1) > PLUS_CELLS:
            return None
        self.consts.append(f"# x ⊕ y as PLUS[x][y] (pf.combine, eq. 1), for x in {x_lo} .. {x_hi} and y in {y_lo} .. {y_hi}")
        self.consts.append(f"PLUS = combine_table({x_lo}, {x_hi}, {y_lo}, {y_hi})")
        return "PLUS"

    def combine(self, on: list[int], zeroable: list[int]):
        """F = ⊕ of the vectors of the modules on; a module whose vector is ZERO this tick adds
        nothing (x ⊕ 0 = x), so for a few such modules the sum without it is written too."""
        c = self.code
        if zeroable:
            z = zeroable[0]
            with c.block(f"if v{z} is ZERO:"):
                self.combine([k for k in on if k != z], zeroable[1:])
            with c.block("else:"):
                self.combine(on, zeroable[1:])
            return
        if not on:
            c("F = ZERO")
        elif len(on) == 1:
            c(f"F = v{on[0]}")
        else:
            c(f"# F(i) = {' ⊕ '.join(self.L.modules[k]['name'] for k in on)}, eq. 1: same signs add, a negative vetoes")
            comma = "," if self.n == 1 else ""
            c(f"{', '.join(f'f{d}' for d in range(self.n))}{comma} = v{on[0]}")
            for k in on[1:]:
                c(f"{', '.join(f'u{d}' for d in range(self.n))}{comma} = v{k}")
                for d in range(self.n):
                    c(f"f{d} = {self.plus}[f{d}][u{d}]" if self.plus else
                      f"f{d} = f{d} + u{d} if f{d} * u{d} >= 0 else (f{d} if f{d} < u{d} else u{d})")
            c(f"F = ({', '.join(f'f{d}' for d in range(self.n))}{comma})")

    # ------------------------------------------------------------ 5. Table 1, the strides
    def table(self):
        c, L = self.code, self.L
        span = L.stride_hi - L.stride_lo
        c("# ---- Table 1 and the strides")
        c(f"command = STOP if best < 0 else DECIDE[best][sl - sr + {span}]")
        if 0 <= L.stride_lo and L.stride_hi <= TABLE_STRIDES:
            c("self.strides = AFTER[command][sl][sr]")
        else:
            with c.block("if EFFECTS[command]:"):
                c(f"self.strides = tuple(strides_after(strides, EFFECTS[command], {L.stride_lo}, {L.stride_hi}))")

    # ------------------------------------------------------------ 6. the mission
    def mission(self):
        c, L = self.code, self.L
        with c.block("if events:"):
            if L.mission is not None:
                with c.block("if not self.complete:"):
                    c(f"self.advance(events, {L.mission['advance']!r})")
            names = sorted({e for mod in L.modules for st in mod["states"] for e, _, _ in st["emits"]})
            if names:
                one = self.const("ONE_EVENT", {n: frozenset((n,)) for n in names},
                                 "the pending set of a tick with one event, by its name")
                c(f"self.pending = {one}[events[0]['event']] if len(events) == 1 else "
                  "frozenset(e['event'] for e in events)")
            else:
                c("self.pending = frozenset(e['event'] for e in events)")
        with c.block("else:"):
            c("self.pending = NOTHING")


def _clamp(x: int, value: int, lo: int, hi: int) -> int:
    """x after a rule adding `value` is held to [LO, HI] on the side the rule moves it."""
    return (x if x >= lo else lo) if value < 0 else (x if x <= hi else hi)


def _tournament(c, var: str, names: list[str], op: str):
    """var = the least (op "<") or greatest (">") of names, compared pairwise."""
    level, n = list(names), 0
    while len(level) > 1:
        pairs = []
        for i in range(0, len(level) - 1, 2):
            a, b = level[i], level[i + 1]
            t = var if len(level) == 2 else f"{var}_{n}"
            n += 1
            c(f"{t} = {a} if {a} {op} {b} else {b}")
            pairs.append(t)
        level = pairs + level[len(level) - len(level) % 2:]
    if level[0] != var:
        c(f"{var} = {level[0]}")


def _cm(bound) -> str:
    """A level's bound as a float literal: readings in cm are floats (the drivers' and the
    simulator's), and CPython compares two floats without a call (exact for either type)."""
    return repr(float(bound)) if abs(bound) < 2 ** 53 else repr(bound)


def _in_cm(x: str, thresholds, op: str, n: int) -> str:
    """`level OP n` for a distance whose level is how many thresholds it has reached, as a
    comparison of the distance itself."""
    def below(j):           # level < j
        return "False" if j <= 0 else "True" if j > len(thresholds) else f"{x} < {_cm(thresholds[j - 1])}"

    def reached(j):         # level >= j
        return "True" if j <= 0 else "False" if j > len(thresholds) else f"{x} >= {_cm(thresholds[j - 1])}"
    if op == "<":
        return below(n)
    if op == "<=":
        return below(n + 1)
    if op == ">":
        return reached(n + 1)
    if op == ">=":
        return reached(n)
    low, high = reached(n), below(n + 1)
    if "False" in (low, high):
        equal = "False"
    elif low == "True" or high == "True":
        equal = high if low == "True" else low
    else:
        equal = f"{_cm(thresholds[n - 1])} <= {x} < {_cm(thresholds[n])}"
    if op == "==":
        return equal if equal in ("True", "False") else f"({equal})"
    return {"True": "False", "False": "True"}.get(equal, f"(not {equal})")


# what step.py may import; each name only where the code uses it
_IMPORTS = (("pf", ("combine_table", "select", "strides_after")),
            ("tables", ("COMMANDS", "DIRECTIONS", "EFFECTS", "FRONT_ORDER", "GUARDED", "MISSION", "MODES",
                        "MODES_ON", "NEAREST", "STOP", "strongest")),
            ("tick", ("LARGEST", "NOTHING", "NUMBERS", "ControllerState", "Decision", "classify",
                      "UNSEEN", "compass_degrees", "held_for", "no_reading", "receiver", "receivers")))


def _imports(code: str) -> str:
    out = "from . import tables as _t\n"
    for module, names in _IMPORTS:
        used = sorted((n for n in names if re.search(rf"\b{n}\b", code)), key=lambda n: (not n.isupper(), n))
        line = f"from .{module} import " + ", ".join(used)
        if used and len(line) <= 100:
            out += line + "\n"
        elif used:
            out += "\n".join(textwrap.wrap(f"from .{module} import (" + ", ".join(used) + ")", 100,
                                            subsequent_indent="    ", break_on_hyphens=False)) + "\n"
    return out


def specialise(low: Lowered, header: str) -> str:
    """The text of the package's `step.py`."""
    return header + "\n" + _Specialiser(low).run()


_HEAD = '''"""The controller of {spec}: its tick as straight-line code, specialised for this spec.

Written by pfc.codegen.specialise from the same lowered spec as tables.py; runtime/engine.py
(in pfc) interprets those tables, and this file's decisions equal its, tick for tick.
Locals: d<sensor>_<element> a distance in cm, l<sensor>_<element> a receiver's level (0 none,
1 wide, 2 short), b<sensor> the direction a landmark sensor names (-1: none), p<sensor> its
(direction, landmark ID), c<sensor> the compass's leg direction (-1: none), S<module> a
module's state, v<module> its vector, F the combined potentials (F<direction> each), m the mode.
"""

'''

_HELPERS = '''
_new = object.__new__


def _plain(readings):
    """A mapping's readings as a plain dict, looked up the way the reference looks them up."""
    return {name: readings[name] for name, *_ in _t.SENSORS if name in readings}


'''

_CLASS = '''class Controller(ControllerState):
    """Controller(mission=None, arbiter=None): `arbiter` is "potential" or "subsumption"."""

    TABLES = _t

    def __init__(self, mission=None, arbiter=None):
        super().__init__(mission, arbiter)
        r = self.route
        # the bearing and the landmark of each leg, looked up once
        self._bearings = tuple(self.bearing_of(i) for i in range(len(r) - 1)) or (None,)
        self._targets = tuple(self.leg_target(i) for i in range(max(len(r) - 1, 1)))
        self._potential = self.arbiter == "potential"
        self.states = ({initial})
        self.strides = {start}

'''
