"""What every controller of a compiled spec shares: the readings it accepts, its state at
power-on, and the `Decision` it returns.

Two controllers run a spec: the package's own, straight-line code specialised for the spec
(`step.py`, written by `pfc.codegen.specialise`), and `engine.Engine`, which interprets the
spec's tables and is the reference the specialised code is tested against. Both start from
`ControllerState` and check readings with the functions here, so a bad reading gets the same
error from either, before any state changes.
"""

from __future__ import annotations

import math
from bisect import bisect_right


NOTHING = frozenset()          # no events pending
NUMBERS = frozenset((int, float))
LARGEST = 10 ** 9              # no bearing or distance a robot reads is larger: a bigger number is an error


class Decision:
    """One tick's outcome. Built from one tuple, so a tick pays for one allocation; names and
    {direction: value} maps are made only when asked for."""

    __slots__ = ("_r",)

    # _r = (tables, behavior, direction, mode, potentials, states, vectors, strides, events,
    #       tick, arbiter, decider, the modules the vectors are of)
    behavior = property(lambda self: self._r[1])
    direction = property(lambda self: self._r[2])
    mode = property(lambda self: self._r[3])
    strides = property(lambda self: self._r[7])
    events = property(lambda self: self._r[8])
    tick = property(lambda self: self._r[9])
    arbiter = property(lambda self: self._r[10])
    decider = property(lambda self: self._r[11])

    @property
    def potentials(self) -> dict:
        return dict(zip(self._r[0].DIRECTIONS, self._r[4]))

    @property
    def module_states(self) -> dict:
        t = self._r[0]
        return {name: t.STATE_NAMES[k][s] for k, (name, s) in enumerate(zip(t.MODULES, self._r[5]))}

    @property
    def vectors(self) -> dict:
        t = self._r[0]
        return {t.MODULES[k]: dict(zip(t.DIRECTIONS, v)) for k, v in zip(self._r[12], self._r[6])}

    def to_dict(self) -> dict:
        return {"tick": self.tick, "behavior": self.behavior, "direction": self.direction,
                "mode": self.mode, "potentials": self.potentials, "module_states": self.module_states,
                "vectors": self.vectors, "strides": list(self.strides), "events": list(self.events),
                "arbiter": self.arbiter, "decider": self.decider}

    def __repr__(self):
        return f"Decision({self.behavior!r}, direction={self.direction!r}, mode={self.mode!r})"


def decision(raw: tuple) -> Decision:
    d = _new(Decision)
    d._r = raw
    return d


_new = object.__new__


class ControllerState:
    """A controller at power-on: `TABLES` is the compiled package's `tables` module."""

    TABLES = None

    def __init__(self, mission=None, arbiter: str | None = None):
        t = self.TABLES
        self.t = t
        arbiter = arbiter or t.DEFAULT_ARBITER
        if arbiter not in ("potential", "subsumption"):
            raise ValueError(f"arbiter must be `potential` or `subsumption`, not {arbiter!r}")
        if arbiter == "subsumption" and not t.LAYERS:
            raise ValueError("this spec declares no subsumption priority list")
        self.arbiter = arbiter
        self.route, self.bearings = mission_of(mission)
        self.leg = 0
        self.complete = False                           # the final landmark was reached
        self.mode = t.INITIAL_MODE
        self.states = list(t.INITIAL_STATES)
        self.held = [0] * len(t.MODULES)                # ticks in the current state
        self.counters = [[0] * len(t.TRANSITIONS[k][s]) for k, s in enumerate(self.states)]
        self.mode_counters = [0] * len(t.MODE_TRANSITIONS[self.mode])
        self.strides = list(t.STRIDE_START)
        self.pending = NOTHING                          # event names of the previous tick
        self.tick = 0

    @property
    def target(self):
        """The landmark the current leg heads for, or None with no mission (or when done)."""
        return None if self.complete else self.leg_target(self.leg)

    def leg_target(self, leg: int):
        """The landmark leg number `leg` heads for (a one-landmark route: that one), or None
        with no mission."""
        r = self.route
        if not r:
            return None
        return r[leg + 1] if len(r) > 1 else r[0]

    def leg_bearing(self):
        """The bearing the compass steers by now: the current leg's, None once complete."""
        return None if self.complete else self.bearing_of(self.leg)

    def bearing_of(self, leg: int):
        """The mission's bearing for leg number `leg`, or None (no such leg, or none given)."""
        r = self.route
        return self.bearings.get(f"{r[leg]}-{r[leg + 1]}") if leg + 1 < len(r) else None

    def advance(self, events, goal_event: str) -> None:
        """A goal event at the leg's landmark ends the leg (`leg`), or the mission (`complete`)."""
        target = self.target
        for e in list(events):
            if e["event"] == goal_event and e["id"] == target and target is not None:
                if self.leg + 2 >= len(self.route):
                    self.complete = True
                    events.append({"event": "complete", "source": "mission", "id": target})
                else:
                    self.leg += 1
                    events.append({"event": "leg", "source": "mission", "id": target})
                break


def held_for(counters, j, ok, ticks) -> bool:
    """`for N ticks`: count in counters[j] the ticks in a row the guard held; true from the N-th."""
    n = counters[j] = counters[j] + 1 if ok else 0
    return n >= ticks


# ---------------------------------------------------------------- readings

def no_reading(name: str) -> ValueError:
    return ValueError(f"no reading for sensor `{name}`")


def classify(name, values, count, thresholds):
    """A distance sensor's levels: for each element, how many thresholds it has reached."""
    if not isinstance(values, (list, tuple)) or len(values) != count:
        raise ValueError(f"`{name}` must be a list of {count} distances")
    levels = []
    for v in values:
        if v.__class__ not in NUMBERS or not finite(v) or v < 0:    # inf is no distance either
            raise ValueError(f"`{name}` has a reading that is not a distance in cm: {short(v)}")
        levels.append(bisect_right(thresholds, v))
    return tuple(levels)


def distance_levels(t) -> dict:
    """Each distance sensor's thresholds and level names (from the tables `t`): what a trace or
    a log carries so that a viewer shows each reading's level as the controller saw it."""
    return {s[0]: {"thresholds": list(s[3]), "names": list(names)}
            for s, names in zip(t.SENSORS, t.LEVEL_NAMES) if s[1] == "distance"}


def compass_degrees(name, r) -> int:
    """A compass reading in whole degrees, 0 .. 359."""
    if r.__class__ not in NUMBERS or not finite(r):
        raise ValueError(f"`{name}` must be a compass bearing in degrees, not {short(r)}")
    return int(round(r)) % 360


def finite(x) -> bool:
    """Finite and of a robot's size; a 400-digit integer is neither (and would overflow a float)."""
    return -LARGEST < x < LARGEST if x.__class__ is int else math.isfinite(x) and abs(x) < LARGEST


def short(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def receivers(name, values, count, target):
    """A landmark sensor's levels (0 none, 1 wide, 2 short) and the landmark ID each receiver
    names; only the leg's landmark counts while there is a leg."""
    if not isinstance(values, (list, tuple)) or len(values) != count:
        raise ValueError(f"`{name}` must be a list of {count} receiver readings")
    if all(v is None for v in values):
        return (0,) * count, (None,) * count     # nothing received: the common case (0, {} are errors)
    seen = [UNSEEN if v is None else receiver(name, v, target) for v in values]
    return tuple(level for level, _ in seen), tuple(ident for _, ident in seen)


UNSEEN = (0, None)


def receiver(name, v, target):
    """One receiver's (level, landmark ID) from its reading (not None), checked."""
    if type(v) is dict:                       # one frame: the common case, read in place
        beam, ident = v.get("beam"), v.get("id")
        if type(ident) is int and (beam == "wide" or beam == "short"):
            return UNSEEN if target is not None and ident != target else (1 if beam == "wide" else 2, ident)
    if isinstance(v, list):
        # several landmarks' frames came through this period: the leg's landmark counts,
        # and with no leg the strongest beam (the first of equals)
        for x in v:
            check_receiver(name, x)
        mine = [x for x in v if target is None or x["id"] == target]
        if not mine:
            return UNSEEN
        v = max(mine, key=lambda x: x["beam"] == "short")
    check_receiver(name, v)
    if target is not None and v["id"] != target:
        return UNSEEN                         # not this leg's landmark: as if nothing were seen
    return (1 if v["beam"] == "wide" else 2), v["id"]


def check_receiver(name, v):
    if not isinstance(v, dict) or v.get("beam") not in ("wide", "short") or \
            isinstance(v.get("id"), bool) or not isinstance(v.get("id"), int):
        raise ValueError(f"`{name}` readings are None, {{\"beam\": \"wide\"|\"short\", \"id\": N}} "
                         f"or a list of those, not {v!r}")


def mission_of(mission):
    """(route, {"a-b": bearing in whole degrees}) of a mission mapping, checked."""
    if mission is None:
        return (), {}
    if not isinstance(mission, dict):
        raise ValueError("a mission is a mapping with `route` and optionally `bearings`")
    route = mission.get("route", [])
    if not isinstance(route, (list, tuple)) or not all(isinstance(x, int) and not isinstance(x, bool) for x in route):
        raise ValueError("the mission's `route` must be a list of landmark IDs")
    bearings = mission.get("bearings") or {}
    if not isinstance(bearings, dict):
        raise ValueError("the mission's `bearings` must map \"a-b\" to degrees")
    clean = {}
    for key, value in bearings.items():
        if value.__class__ not in NUMBERS or not finite(value):
            raise ValueError(f"the bearing of leg {short(key)} must be a number of degrees")
        clean[str(key)] = int(round(value)) % 360
    return tuple(route), clean
