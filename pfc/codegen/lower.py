"""Model → resolved tables and Python expressions, ready for the templates.

Everything the controller would otherwise work out at run time is worked out here:
constants resolved, names turned into indices, the nearest direction for every one of
360 relative bearings, the `within` spreads for every peak direction, the stride class
of every stride difference. The run-time hot path is then table look-ups and integer
comparisons. Spec text never reaches the output except through `repr()` of a string or
as an integer, so no identifier or string in a spec can inject code.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field

from .. import model as m
from ..runtime.pf import front_order, table_row


STRIDE_SIDES = ("left", "right", "shorter", "longer")   # the indices pfc.runtime.pf.strides_after reads


def angular_distance(a: int, b: int) -> int:
    d = (a - b) % 360
    return min(d, 360 - d)


PLUS_CELLS = 4096   # generated code indexes a table of x ⊕ y when it has at most this many cells; else computes


@dataclass
class Lowered:
    spec_name: str                   # the root file's name, for headers and comments
    robot: str
    directions: tuple[str, ...]
    angles: tuple[int, ...]
    front_order: tuple[int, ...]
    nearest: tuple[int, ...]         # nearest direction index for each relative bearing 0..359
    lo: int
    hi: int
    stride_lo: int
    stride_hi: int
    stride_start: tuple[int, int]
    period_ms: int
    sensors: list[dict]
    modules: list[dict]
    modes: list[dict]
    initial_mode: int
    default_arbiter: str
    layers: list[tuple[int, str | None]]
    commands: list[str]
    effects: list[tuple]             # per command: ((side index in STRIDE_SIDES, op "+"|"=", amount), ...)
    gaits: list[tuple]               # per command: (kind, way, yaw), for the simulator and drivers
    class_names: tuple[str, ...]
    class_of_diff: tuple[int, ...]   # stride class index for each difference, from -span
    decide: tuple[tuple[int, ...], ...]  # command index per (direction, stride class)
    stop_command: int
    mission: dict | None
    body: tuple[float, float, float, float]   # width, length, track, travel (cm)
    guards: list[str] = field(default_factory=list)   # Python expressions, by guard number
    guard_reads: list[tuple[frozenset, frozenset]] = field(default_factory=list)  # (sensors, modules)
    property_guards: list[int | None] = field(default_factory=list)  # per spec property
    # every (op, level) each sensor element is compared with, over all generated code: the
    # exhaustive checks need try only one level of those no comparison tells apart
    level_tests: dict[tuple[int, int], set] = field(default_factory=dict)
    # the same, for the code of each module alone (its transitions and vectors); None: the
    # rest (modes, arbiter, properties)
    module_tests: dict[int | str | None, dict[tuple[int, int], set]] = field(default_factory=dict)
    # the same, for the vectors of each module alone: a module's vectors tell apart fewer levels
    # than its guards, and the checks evaluate each vector once per class
    vector_tests: dict[int, dict[tuple[int, int], set]] = field(default_factory=dict)

    @property
    def rule_sums(self) -> tuple[int, int, int, int] | None:
        """(x_lo, x_hi, y_lo, y_hi) of a table of x ⊕ y for the vectors' rules, x a potential
        and y a rule's value; None when it would have more than PLUS_CELLS cells (or no rule)."""
        values = [value for mod in self.modules for st in mod["states"] for rule in st["rules"] for _, _, value in rule]
        if not values:
            return None
        x_lo, x_hi, y_lo, y_hi = min(self.lo, 0), max(self.hi, 0), min(values + [0]), max(values + [0])
        return None if (x_hi - x_lo + 1) * (y_hi - y_lo + 1) > PLUS_CELLS else (x_lo, x_hi, y_lo, y_hi)


def priority_order(spec: m.Spec, transitions) -> list[int]:
    """Indices of transitions as the controller tries them: highest priority first (none
    counts as 0), then source order (Python's sort is stable)."""
    prio = [spec.value(t.priority) if t.priority is not None else 0 for t in transitions]
    return sorted(range(len(prio)), key=lambda i: -prio[i])


def safe_text(text: str) -> str:
    """A file name fit for a comment or docstring: anything unusual becomes `?`."""
    return re.sub(r"[^A-Za-z0-9._/+-]", "?", text)


def _src(span: m.Span | None, root_dir: str) -> str:
    if span is None:
        return ""
    rel = os.path.relpath(span.path, root_dir) if root_dir else os.path.basename(span.path)
    if rel.startswith(".."):
        rel = os.path.basename(span.path)
    return f"{safe_text(rel.replace(os.sep, '/'))}:{span.line}"


class _Lower:
    def __init__(self, spec: m.Spec):
        self.spec = spec
        self.v = spec.value
        self.root_dir = os.path.dirname(spec.path)
        self.sensor_index = {s.name: i for i, s in enumerate(spec.sensors)}
        self.module_index = {x.name: i for i, x in enumerate(spec.modules)}
        self.dirs = spec.direction_names
        self.guards: list[str] = []
        self.guard_reads: list[tuple[frozenset, frozenset]] = []
        self.level_tests: dict[tuple[int, int], set] = {}
        self.module_tests: dict[int | None, dict[tuple[int, int], set]] = {}
        self.current: int | None = None          # the module being lowered, if any
        self.vector_tests: dict[int, dict[tuple[int, int], set]] = {}
        self.in_vector = False                   # lowering a state's vector

    # ------------------------------------------------------------ guards → Python
    def level_index(self, sensor: m.Sensor, level: str) -> int:
        if sensor.kind == "landmark":
            return m.LANDMARK_LEVELS.index(level)
        return [lv.name for lv in sensor.levels].index(level)

    def test(self, k: int, e: int, op: str, n: int) -> str:
        """The one way generated code reads a level: element e of sensor k compared with n."""
        self.level_tests.setdefault((k, e), set()).add((op, n))
        self.module_tests.setdefault(self.current, {}).setdefault((k, e), set()).add((op, n))
        if self.in_vector:
            self.vector_tests.setdefault(self.current, {}).setdefault((k, e), set()).add((op, n))
        return f"lv[{k}][{e}] {op} {n}"

    def element_tests(self, sel: m.Select, op: str, level: str) -> list[str]:
        sensor = self.spec.resolve(sel)
        k = self.sensor_index[sensor.name]
        n = self.level_index(sensor, level)
        return [self.test(k, e, op, n) for e in self.spec.elements(sel)]

    def expr(self, g: m.Guard) -> str:
        if isinstance(g, m.And):
            return "(" + " and ".join(self.expr(x) for x in g.operands) + ")"
        if isinstance(g, m.Or):
            return "(" + " or ".join(self.expr(x) for x in g.operands) + ")"
        if isinstance(g, m.Not):
            return f"(not {self.expr(g.operand)})"
        if isinstance(g, m.Truth):
            return "True" if g.value else "False"
        if isinstance(g, m.Compare):
            return self.element_tests(g.select, g.op, g.level)[0]
        if isinstance(g, m.Quantified):
            tests = self.element_tests(g.select, g.op, g.level)
            if g.quantifier == "any":
                return "(" + " or ".join(tests) + ")"
            if g.quantifier == "all":
                return "(" + " and ".join(tests) + ")"
            return "(not (" + " or ".join(tests) + "))"
        if isinstance(g, m.Counted):
            tests = self.element_tests(g.select, g.op, g.level)
            return "((" + ") + (".join(tests) + f")) {g.count_op} {self.v(g.count)}"
        if isinstance(g, m.InState):
            mod = self.spec.module(g.module)
            k = self.module_index[mod.name]
            s = [x.name for x in mod.states].index(g.state)
            return f"S[{k}] == {s}"
        if isinstance(g, m.BearingIs):
            k = self.sensor_index[g.sensor]
            d = self.dirs.index(g.direction)
            if self.spec.sensor(g.sensor).kind == "landmark":
                return f"bearing_of({k}, lv[{k}]) {g.op} {d}"
            # a compass's level tuple is (heading, direction of the leg's bearing or -1)
            return f"lv[{k}][1] {g.op} {d}"
        raise TypeError(g)

    def guard(self, g: m.Guard | None) -> int | None:
        """The number of the guard function for `g` (identical guards share one)."""
        if g is None:
            return None
        text = self.expr(g)
        if text not in self.guards:
            self.guards.append(text)
            self.guard_reads.append(self.reads(g))
        return self.guards.index(text)

    def reads(self, g: m.Guard) -> tuple[frozenset, frozenset]:
        """The sensor indices and module indices a guard looks at."""
        sensors, modules = set(), set()
        stack = [g]
        while stack:
            x = stack.pop()
            if isinstance(x, (m.And, m.Or)):
                stack.extend(x.operands)
            elif isinstance(x, m.Not):
                stack.append(x.operand)
            elif isinstance(x, m.InState):
                modules.add(self.module_index[x.module])
            elif isinstance(x, (m.Compare, m.Quantified, m.Counted)):
                sensors.add(self.sensor_index[self.spec.resolve(x.select).name])
            elif isinstance(x, m.BearingIs):
                sensors.add(self.sensor_index[x.sensor])
        return frozenset(sensors), frozenset(modules)

    # ------------------------------------------------------------ vectors
    def vector(self, mod: m.Module, state: m.State) -> dict:
        size = len(self.dirs)
        default = next((self.v(e.value) for e in state.entries if isinstance(e, m.Default)), 0)
        base = [default] * size
        explicit = [False] * size
        peak, withins, rules = None, [], []
        for e in state.entries:
            if isinstance(e, m.DirValue) and e.guard is not None:
                rules.append([(self.dirs.index(e.direction), self.expr(e.guard), self.v(e.value))])
            elif isinstance(e, m.DirValue):
                i = self.dirs.index(e.direction)
                base[i], explicit[i] = self.v(e.value), True
            elif isinstance(e, m.Peak):
                s = self.spec.sensor(e.sensor)
                peak = (s.kind, self.sensor_index[s.name], self.v(e.value))
            elif isinstance(e, m.Within):
                withins.append((self.v(e.degrees), self.v(e.value)))
            elif isinstance(e, m.Each):
                rules.append(self.each_rule(e))
        for e in mod.always:          # rules that hold in every state, combined after the state's own
            if isinstance(e, m.Each):
                rules.append(self.each_rule(e))
            elif isinstance(e, m.DirValue):
                test = self.expr(e.guard) if e.guard is not None else "True"
                rules.append([(self.dirs.index(e.direction), test, self.v(e.value))])
        spread = None
        if peak is not None:
            # for each possible peak direction: the (direction, value) pairs it sets
            spread = []
            for p in range(size):
                pairs = [(p, peak[2])] if not explicit[p] else []
                done = {p}
                for deg, val in withins:
                    for d in range(size):
                        if d not in done and not explicit[d] and \
                                angular_distance(self.angles[d], self.angles[p]) <= deg:
                            pairs.append((d, val))
                            done.add(d)
                spread.append(tuple(pairs))
            spread = tuple(spread)
        return {"base": tuple(base), "peak": peak, "spread": spread, "rules": rules}

    def each_rule(self, e: m.Each) -> list[tuple[int, str, int]]:
        """[(direction index, Python test, value)] for each direction some element guards."""
        sensor = self.spec.resolve(e.select)
        k = self.sensor_index[sensor.name]
        n = self.level_index(sensor, e.level)
        by_dir: dict[int, list[str]] = {}
        guards = self.spec.guards_of(e.select)
        for el in self.spec.elements(e.select):
            for name in guards[el]:
                by_dir.setdefault(self.dirs.index(name), []).append(self.test(k, el, e.op, n))
        return [(d, " or ".join(tests), self.v(e.value)) for d, tests in sorted(by_dir.items())]

    # ------------------------------------------------------------ the whole spec
    def run(self) -> Lowered:
        spec, v = self.spec, self.v
        r = spec.robot
        self.angles = tuple(v(d.angle) for d in r.directions)
        front = front_order(self.angles)
        rank = {d: k for k, d in enumerate(front)}
        nearest = tuple(min(range(len(self.angles)), key=lambda i: (angular_distance(self.angles[i], b), rank[i]))
                        for b in range(360))
        lo, hi = (v(x) for x in r.potential)
        s_lo, s_hi = (v(x) for x in r.stride)
        period = spec.period_ms

        sensors = []
        for s in spec.sensors:
            count = v(s.count) if s.count is not None else 1
            mounts = tuple(v(a) for a in s.mounts)
            sensors.append({
                "name": s.name, "kind": s.kind, "count": count, "mounts": mounts,
                "guards": tuple(tuple(self.dirs.index(g) for g in names) for names in s.guards),
                "origins": tuple((float(v(x)), float(v(y))) for x, y in s.origins) or None,
                "levels": tuple(lv.name for lv in s.levels) if s.kind == "distance" else m.LANDMARK_LEVELS,
                "thresholds": tuple(v(lv.below) for lv in s.levels if lv.below is not None),
                # receivers nearest the front first (by the angle from it: 350 is 10 from the
                # front, not 350): who names the landmark on a tie
                "order": front_order(mounts) if mounts else tuple(range(count)),
                "range": tuple(v(x) for x in s.range) if s.range else None,
                "resolution": v(s.resolution) if s.resolution is not None else None,
                "src": _src(s.span, self.root_dir),
            })

        modules = []
        for index, mod in enumerate(spec.modules):
            self.current = index
            names = [x.name for x in mod.states]
            states = []
            for st in mod.states:
                trans = [(names.index(t.target), self.guard(t.guard), v(t.ticks) if t.ticks is not None else 0)
                         for t in (st.transitions[i] for i in priority_order(spec, st.transitions))]
                emits = tuple((e.event, self.sensor_index[e.payload] if e.payload else None,
                               v(e.after) if e.after is not None else 1) for e in st.emits)
                self.in_vector = True
                vector = self.vector(mod, st)
                self.in_vector = False
                states.append({"name": st.name, "src": _src(st.span, self.root_dir),
                               "transitions": tuple(trans), "emits": emits, **vector})
            modules.append({"name": mod.name, "states": states, "src": _src(mod.span, self.root_dir),
                            "initial": next(i for i, x in enumerate(mod.states) if x.initial)})
        self.current = None

        if spec.modes:
            mode_names = [x.name for x in spec.modes]
            modes = []
            for md in spec.modes:
                trans = [(mode_names.index(t.target), t.event, self.guard(t.guard),
                          v(t.ticks) if t.ticks is not None else 0)
                         for t in (md.transitions[i] for i in priority_order(spec, md.transitions))]
                on = sorted(self.module_index[x] for x in md.modules)
                modes.append({"name": md.name, "on": tuple(on), "transitions": tuple(trans),
                              "src": _src(md.span, self.root_dir)})
            initial_mode = next(i for i, x in enumerate(spec.modes) if x.initial)
        else:        # no modes declared: one implicit mode with every module on
            modes = [{"name": "Run", "on": tuple(range(len(modules))), "transitions": (), "src": ""}]
            initial_mode = 0

        layers = []
        if spec.subsumption is not None:
            layers = [(self.module_index[x.module], self.guard(x.guard)) for x in spec.subsumption.layers]

        commands = [c.name for c in r.commands if c.name != "Stop"] + ["Stop"]   # built in, last
        by_name = {c.name: c for c in r.commands if c.name != "Stop"}   # Stop: stand, change nothing
        effects, gaits = [], []
        for name in commands:
            c = by_name.get(name)
            effects.append(tuple((STRIDE_SIDES.index(e.side), e.op, v(e.amount)) for e in c.effects) if c else ())
            g = c.gait if c and c.gait else m.Gait("stop", None, None)
            gaits.append((g.kind, g.way, v(g.yaw) if g.yaw is not None else 0))

        span = s_hi - s_lo
        class_names = tuple(c.name for c in r.stride_classes)
        class_of = []
        for d in range(-span, span + 1):
            for i, c in enumerate(r.stride_classes):
                a = -span if c.interval.lo is None else v(c.interval.lo)
                b = span if c.interval.hi is None else v(c.interval.hi)
                if a <= d <= b:
                    class_of.append(i)
                    break
        table = spec.table
        shift = {s.stride_class: v(s.rows) for s in table.shifts}
        rows = [commands.index(row.command) for row in table.rows]
        row_of = {row.direction: i for i, row in enumerate(table.rows) if row.direction is not None}
        fixed = {f.direction: commands.index(f.command) for f in table.fixed}
        decide = []
        for name in self.dirs:
            if name in fixed:
                decide.append(tuple(fixed[name] for _ in class_names))
            else:
                decide.append(tuple(rows[table_row(row_of[name], shift[c], len(rows))] for c in class_names))

        mission = None
        if spec.mission is not None:
            mi = spec.mission
            mission = {"landmarks": self.sensor_index[mi.landmarks], "compass": self.sensor_index[mi.compass],
                       "advance": mi.advance_on}
        arbiter = spec.arbiter.kind if spec.arbiter else "potential"
        self.current = "properties"
        property_guards = [self.guard(p.guard) if isinstance(p, m.SelectsOnlyWhen) else None
                           for p in spec.properties]
        self.current = None
        return Lowered(
            spec_name=safe_text(os.path.basename(spec.path)), robot=r.name, directions=self.dirs, angles=self.angles,
            front_order=front, nearest=nearest, lo=lo, hi=hi, stride_lo=s_lo, stride_hi=s_hi,
            stride_start=tuple(v(x) for x in r.stride_start), period_ms=period, sensors=sensors,
            modules=modules, modes=modes, initial_mode=initial_mode, default_arbiter=arbiter,
            layers=layers, commands=commands, effects=effects, gaits=gaits, class_names=class_names,
            class_of_diff=tuple(class_of), decide=tuple(decide), stop_command=commands.index("Stop"),
            mission=mission, body=tuple(float(v(getattr(spec.body, k))) for k in m.BODY_KEYS),
            guards=self.guards, guard_reads=self.guard_reads,
            property_guards=property_guards, level_tests=self.level_tests, module_tests=self.module_tests,
            vector_tests=self.vector_tests)


def lower(spec: m.Spec) -> Lowered:
    """Lower a spec that passed the checks (lowering assumes every name resolves)."""
    return _Lower(spec).run()
