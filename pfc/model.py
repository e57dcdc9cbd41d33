"""The typed spec model that every stage after the parser reads.

Everything is a frozen dataclass. Each node keeps the `Span` of the text it came
from; spans never take part in equality, so a model parsed from canonical text
equals the model it was printed from.

Numbers the user may write as a named constant are `Num`: an `int` or a
`ConstRef`. `Spec.value()` resolves them once the constants are known.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, field
from typing import Union


@dataclass(frozen=True)
class Span:
    path: str
    line: int
    column: int
    end_line: int
    end_column: int


def _span():
    return field(default=None, compare=False, repr=False)


def _entry_span(self, part: str) -> Span | None:
    """The span of one entry of a declaration (a robot's `potential`, a sensor's `at`, ...),
    else the declaration's own."""
    return dict(self.spans).get(part) or self.span


@dataclass(frozen=True)
class ConstRef:
    name: str
    span: Span | None = _span()


Num = Union[int, ConstRef]
Measure = Union[int, float, ConstRef]   # body sizes and mounting points: decimals allowed


# ---------------------------------------------------------------- robot frame

@dataclass(frozen=True)
class Direction:
    name: str
    angle: Num
    span: Span | None = _span()


@dataclass(frozen=True)
class Interval:
    """A closed interval of stride differences; `None` is an open end."""
    lo: Num | None
    hi: Num | None


@dataclass(frozen=True)
class StrideClass:
    name: str
    interval: Interval
    span: Span | None = _span()


@dataclass(frozen=True)
class Gait:
    kind: str            # crawl | rotate | stop
    way: str | None      # crawl: forward | backward; rotate: left | right
    yaw: Num | None      # rotate: degrees per gait cycle
    span: Span | None = _span()


@dataclass(frozen=True)
class StrideEffect:
    side: str            # left | right
    op: str              # "+" adds `amount` (which may be negative), "=" sets it
    amount: Num
    span: Span | None = _span()


@dataclass(frozen=True)
class Command:
    name: str
    gait: Gait | None
    effects: tuple[StrideEffect, ...]
    span: Span | None = _span()


@dataclass(frozen=True)
class Body:
    """The robot's body in cm: what the simulator moves and what the body check looks at."""
    width: Measure | None        # the footprint, centred on the body's origin
    length: Measure | None
    track: Measure | None        # between the feet lines of the left and right legs (or wheels)
    travel: Measure | None       # cm one stride level moves its side in one control period
    span: Span | None = _span()
    spans: tuple[tuple[str, Span | None], ...] = field(default=(), compare=False, repr=False)
    # every entry as written, (key, value), unknown and repeated ones too: `pfc fmt` prints them
    # all, so that a misspelt key stays for the checks to report and the user to fix
    entries: tuple[tuple[str, Measure], ...] = field(default=(), compare=False, repr=False)
    where = _entry_span


BODY_KEYS = ("width", "length", "track", "travel")
# A robot that declares no body is taken to be the paper's quadruped (sec. 2.3: about
# 230 x 300 mm) with every sensor at its centre, as pfc's simulator placed them before
# bodies were declared; `pfc check` says so.
DEFAULT_BODY = Body(23, 30, 23, 0.15)


@dataclass(frozen=True)
class Robot:
    name: str
    directions: tuple[Direction, ...]
    potential: tuple[Num, Num] | None
    stride: tuple[Num, Num] | None
    stride_start: tuple[Num, Num] | None
    period: tuple[Num, str] | None
    stride_classes: tuple[StrideClass, ...]
    commands: tuple[Command, ...]
    span: Span | None = _span()
    lines: tuple[tuple[str, int], ...] = field(default=(), compare=False, repr=False)
    spans: tuple[tuple[str, Span | None], ...] = field(default=(), compare=False, repr=False)
    where = _entry_span
    body: Body | None = None


# ---------------------------------------------------------------- sensors

@dataclass(frozen=True)
class Level:
    name: str
    below: Num | None    # the reading is this level when below the threshold; None: the rest
    span: Span | None = _span()


@dataclass(frozen=True)
class Sensor:
    name: str
    kind: str            # distance | compass | landmark
    count: Num | None
    unit: str | None
    mounts: tuple[Num, ...]
    guards: tuple[tuple[str, ...], ...]   # per element, the direction(s) it guards
    levels: tuple[Level, ...]
    range: tuple[Num, Num] | None
    resolution: Num | None
    span: Span | None = _span()
    guards_span: Span | None = _span()
    lines: tuple[tuple[str, int], ...] = field(default=(), compare=False, repr=False)
    spans: tuple[tuple[str, Span | None], ...] = field(default=(), compare=False, repr=False)
    where = _entry_span
    origins: tuple[tuple[Measure, Measure], ...] = ()   # per element (x forward, y left), cm


LANDMARK_LEVELS = ("none", "wide", "short")
# what each comparison of a level means, for the checks that evaluate guards themselves
COMPARE = {"==": operator.eq, "!=": operator.ne, "<=": operator.le, ">=": operator.ge, "<": operator.lt, ">": operator.gt}


@dataclass(frozen=True)
class Select:
    """A sensor or group by name, optionally narrowed to one element or a slice."""
    name: str
    lo: Num | None = None
    hi: Num | None = None
    span: Span | None = _span()


@dataclass(frozen=True)
class Group:
    name: str
    select: Select
    span: Span | None = _span()
    guards: tuple[tuple[str, ...], ...] | None = None   # per element selected; None: the sensor's
    guards_span: Span | None = _span()


# ---------------------------------------------------------------- guards

@dataclass(frozen=True)
class Compare:
    """One element's level compared with a named level: `dist[0] <= mid`."""
    select: Select
    op: str
    level: str
    span: Span | None = _span()


@dataclass(frozen=True)
class Quantified:
    """`any`, `all` or `no` elements of a selection compare true."""
    quantifier: str
    select: Select
    op: str
    level: str
    span: Span | None = _span()


@dataclass(frozen=True)
class Counted:
    """`count(ir == short) >= 3`."""
    select: Select
    op: str
    level: str
    count_op: str
    count: Num
    span: Span | None = _span()


@dataclass(frozen=True)
class InState:
    module: str
    state: str
    span: Span | None = _span()


@dataclass(frozen=True)
class BearingIs:
    """`bearing(heading) == F`: the direction nearest the mission leg's bearing (for the
    mission's compass) is, or is not, F; with no leg, `==` is false and `!=` true."""
    sensor: str
    op: str              # == | !=
    direction: str
    span: Span | None = _span()


@dataclass(frozen=True)
class Truth:
    value: bool
    span: Span | None = _span()


@dataclass(frozen=True)
class Not:
    operand: Guard
    span: Span | None = _span()


@dataclass(frozen=True)
class And:
    operands: tuple[Guard, ...]
    span: Span | None = _span()


@dataclass(frozen=True)
class Or:
    operands: tuple[Guard, ...]
    span: Span | None = _span()


Guard = Union[Compare, Quantified, Counted, InState, BearingIs, Truth, Not, And, Or]


# ---------------------------------------------------------------- vectors

@dataclass(frozen=True)
class DirValue:
    direction: str
    value: Num
    span: Span | None = _span()
    guard: "Guard | None" = None     # `F -5 when ...`: combined (by ⊕) only while the guard holds


@dataclass(frozen=True)
class Default:
    value: Num
    span: Span | None = _span()


@dataclass(frozen=True)
class Peak:
    """The direction nearest to a bearing gets `value`."""
    sensor: str          # bearing(heading): the mission target; bearing(ir): the landmark
    value: Num
    span: Span | None = _span()


@dataclass(frozen=True)
class Within:
    """Directions within `degrees` of the peak (but not the peak) get `value`."""
    degrees: Num
    value: Num
    span: Span | None = _span()


@dataclass(frozen=True)
class Each:
    """Each direction guarded by an element that compares true gets `value` (by ⊕)."""
    select: Select
    op: str
    level: str
    value: Num
    span: Span | None = _span()


Entry = Union[DirValue, Default, Peak, Within, Each]


# ---------------------------------------------------------------- machines

@dataclass(frozen=True)
class Transition:
    target: str
    event: str | None
    guard: Guard | None
    ticks: Num | None    # the guard must hold for this many consecutive ticks
    priority: Num | None
    span: Span | None = _span()
    target_span: Span | None = _span()
    event_span: Span | None = _span()     # the `on NAME`'s name, for a message about it


@dataclass(frozen=True)
class Emit:
    event: str
    payload: str | None  # the landmark sensor whose seen ID the event carries
    after: Num | None    # emitted once the state has held this many consecutive ticks
    span: Span | None = _span()


@dataclass(frozen=True)
class State:
    name: str
    initial: bool
    final: bool
    entries: tuple[Entry, ...]
    transitions: tuple[Transition, ...]
    emits: tuple[Emit, ...]
    span: Span | None = _span()
    complete: bool = False   # the author says some transition always fires: checked exhaustively


@dataclass(frozen=True)
class OnlyTo:
    """`assert Urgent only -> Rotate`: the states a state may go to."""
    state: str
    targets: tuple[str, ...]
    span: Span | None = _span()


@dataclass(frozen=True)
class Module:
    name: str
    uses: tuple[str, ...]
    always: tuple[Entry, ...]
    states: tuple[State, ...]
    asserts: tuple[OnlyTo, ...]
    stateless: bool      # written without states: one implicit state named like the module
    span: Span | None = _span()
    uses_spans: tuple[Span, ...] = field(default=(), compare=False, repr=False)   # per `uses` name

    def state(self, name: str) -> State | None:
        return next((s for s in self.states if s.name == name), None)


@dataclass(frozen=True)
class Mode:
    name: str
    initial: bool
    final: bool
    modules: tuple[str, ...]
    transitions: tuple[Transition, ...]
    span: Span | None = _span()
    modules_span: Span | None = _span()


# ---------------------------------------------------------------- arbitration, table, mission

@dataclass(frozen=True)
class Arbiter:
    kind: str            # potential | subsumption
    span: Span | None = _span()


@dataclass(frozen=True)
class Layer:
    module: str
    guard: Guard | None  # when the module is active; None: whenever it is switched on
    span: Span | None = _span()


@dataclass(frozen=True)
class Subsumption:
    layers: tuple[Layer, ...]   # highest priority first
    span: Span | None = _span()


@dataclass(frozen=True)
class Row:
    direction: str | None       # None: a `-` row between two directions
    command: str
    span: Span | None = _span()


@dataclass(frozen=True)
class Shift:
    stride_class: str
    rows: Num
    span: Span | None = _span()


@dataclass(frozen=True)
class Fixed:
    direction: str
    command: str
    span: Span | None = _span()


@dataclass(frozen=True)
class Table:
    rows: tuple[Row, ...]
    shifts: tuple[Shift, ...]
    fixed: tuple[Fixed, ...]
    span: Span | None = _span()


@dataclass(frozen=True)
class Mission:
    landmarks: str       # the landmark sensor: only the current leg's landmark counts
    compass: str         # the compass whose bearing() points along the current leg
    advance_on: str      # the event whose landmark ID ends a leg
    span: Span | None = _span()
    lines: tuple[tuple[str, int], ...] = field(default=(), compare=False, repr=False)
    name_spans: tuple[Span, ...] = field(default=(), compare=False, repr=False)   # the three names'


MISSION_EVENTS = ("leg", "complete")   # emitted by the mission, consumed by modes


# ---------------------------------------------------------------- properties

@dataclass(frozen=True)
class NeverSelects:
    """No reachable situation selects these directions (or a direction guarded so)."""
    directions: tuple[str, ...]
    each: Each | None           # `each dist <= near` (value unused)
    span: Span | None = _span()


@dataclass(frozen=True)
class SelectsOnlyWhen:
    directions: tuple[str, ...]
    guard: Guard
    span: Span | None = _span()


Property = Union[NeverSelects, SelectsOnlyWhen]


# ---------------------------------------------------------------- files and specs

@dataclass(frozen=True)
class Import:
    path: str
    span: Span | None = _span()


@dataclass(frozen=True)
class Tune:
    """The values `pfc tune` may give a constant: lo, lo + step, ..., hi."""
    lo: int
    hi: int
    step: int = 1
    span: Span | None = _span()

    def values(self) -> range:
        return range(self.lo, self.hi + 1, self.step) if self.step > 0 else range(0)


@dataclass(frozen=True)
class Const:
    name: str
    value: int
    span: Span | None = _span()
    tune: Tune | None = None


Item = Union[Import, Const, Robot, Sensor, Group, Module, Mode, Arbiter,
             Subsumption, Table, Mission, NeverSelects, SelectsOnlyWhen]


@dataclass(frozen=True)
class SpecFile:
    """One source file's declarations, in source order (what `pfc fmt` prints)."""
    path: str = field(compare=False)
    items: tuple[Item, ...]


@dataclass(frozen=True)
class Spec:
    """A spec with its imports merged in: what checks, codegen and the simulator read."""
    path: str
    files: tuple[SpecFile, ...]        # the root file first, then imports depth-first
    consts: tuple[Const, ...]
    robot: Robot | None
    sensors: tuple[Sensor, ...]
    groups: tuple[Group, ...]
    modules: tuple[Module, ...]
    modes: tuple[Mode, ...]
    arbiter: Arbiter | None
    subsumption: Subsumption | None
    table: Table | None
    mission: Mission | None
    properties: tuple[Property, ...]

    def value(self, num: Num) -> int:
        """Resolve a number; an unknown constant is a check error, reported elsewhere."""
        if isinstance(num, ConstRef):
            for c in self.consts:
                if c.name == num.name:
                    return c.value
            raise KeyError(num.name)
        return num

    @property
    def period_ms(self) -> int:
        """The control period in ms: 100 when the robot declares none."""
        r = self.robot.period if self.robot else None
        return self.value(r[0]) * (1000 if r[1] == "s" else 1) if r else 100

    def sensor(self, name: str) -> Sensor | None:
        return next((s for s in self.sensors if s.name == name), None)

    def group(self, name: str) -> Group | None:
        return next((g for g in self.groups if g.name == name), None)

    def module(self, name: str) -> Module | None:
        return next((m for m in self.modules if m.name == name), None)

    def mode(self, name: str) -> Mode | None:
        return next((m for m in self.modes if m.name == name), None)

    def guards_of(self, sel: Select) -> tuple[tuple[str, ...], ...]:
        """Per element of the sensor `sel` reads, the directions it guards through `sel`: a
        group's own guards for the elements it selects, else the sensor's."""
        sensor = self.resolve(sel)
        if sensor is None:
            return ()
        g = self.group(sel.name)
        if g is None or g.guards is None:
            return sensor.guards
        out = list(sensor.guards)
        for e, names in zip(self.elements(Select(g.name)), g.guards):
            out[e] = names
        return tuple(out)

    def resolve(self, sel: Select) -> Sensor | None:
        """The sensor a selection reads (through a group), or None if unknown."""
        g = self.group(sel.name)
        return self.sensor(g.select.name if g else sel.name)

    def element_count(self, sensor: Sensor | None) -> int | None:
        if sensor is None:
            return None
        if sensor.count is None:
            return 1
        try:
            return self.value(sensor.count)
        except KeyError:
            return None

    def elements(self, sel: Select) -> tuple[int, ...]:
        """Element indices a selection covers, through a group; () when it cannot be resolved."""
        g = self.group(sel.name)
        n = self.element_count(self.resolve(sel))
        if n is None or n < 1:
            return ()
        idx = range(n)
        for part in ((g.select, sel) if g else (sel,)):
            if part.lo is not None:
                try:
                    lo = self.value(part.lo)
                    hi = self.value(part.hi) if part.hi is not None else lo
                except KeyError:
                    return ()
                if lo < 0 or hi < lo:
                    return ()
                idx = idx[lo:hi + 1]      # a range slices in O(1), whatever the count
        return tuple(idx)

    @property
    def body(self) -> Body:
        """The declared body, or the default one (`DEFAULT_BODY`) when the robot declares none."""
        return self.robot.body if self.robot is not None and self.robot.body is not None else DEFAULT_BODY

    @property
    def direction_names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.robot.directions) if self.robot else ()
