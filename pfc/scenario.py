"""Scenario files: behaviours pinned down and run on the compiled package, as deployed (`pfc test`).

A scenario file (docs/scenarios.md; pfc/schemas/scenario.schema.json for editors) names reading
sets and lists scenarios: steps of readings, each with what the decision after it must be, and
headless world runs with the metrics they must give. Everything is checked against the
package's own tables before anything runs (each name the spec's, each reading shaped as its
sensor needs), so a mistake in the file is a positioned diagnostic with a code, never a
failure half-way through:

    package = compiled_controller(spec, sources)                 # pfc.sim.engine
    suite = load_suite("specs/scenarios/quadruped.yaml", package.tables)   # or YamlError
    for result in run_suite(package, suite, recorder=None, select="urgent"):
        print(result.report())

`recorder` is for tools that watch every tick (`pfc coverage`): `recorder.begin(package,
mission)` is called before each scenario's first step (a fresh controller on that mission), and
`recorder.tick(readings, decision)` after every `controller.step`, a world run's included
(pfc.sim.engine.run tells it of those).
"""

from __future__ import annotations

import copy
import os
import re
from dataclasses import dataclass

import yaml

from .diagnostics import did_you_mean, listing, read_text, shorten
from .yamlfile import KEY_TWICE, MISSING_KEY, OUT_OF_RANGE, WRONG_TYPE, Reader, YamlError, compose

UNKNOWN_READING = "Y0701"   # a reading set the file does not define
UNKNOWN_SENSOR = "Y0702"    # a sensor the spec has not, or a reading set without one it has
BAD_READING = "Y0703"       # a reading its sensor cannot give
UNKNOWN_NAME = "Y0704"      # a direction, command, mode, module, state, event or arbiter the spec has not
SAME_NAME = "Y0705"         # two scenarios with one name

MAX_TICKS = 100_000         # a step's repeats, at most: a typo of 10^9 must not hang the run
MAX_TIME_S = 3600.0         # a world run's simulated seconds, at most
ELEMENT = re.compile(r"([A-Za-z_]\w*)\[(\d+)\]")
RUN_METRICS = {"reached_goal": "bool", "outcome": "outcome", "final_mode": "mode", "collisions": "int",
               "blocked_ticks": "int", "reversals": "int", "ticks": "int", "time_s": "float",
               "path_length_cm": "float", "min_clearance_cm": "float"}
OUTCOMES = ("goal", "wedged", "timeout")


@dataclass(frozen=True)
class Expectation:
    """One thing the decision (or a run's metrics) must show: `key` names it, `op` is ==, <= or >=."""
    label: str
    key: tuple
    want: object
    line: int
    op: str = "=="

    def holds(self, got) -> bool:
        if self.op == "==":
            return got == self.want
        return got is not None and (got <= self.want if self.op == "<=" else got >= self.want)


@dataclass(frozen=True)
class Step:
    readings: dict
    ticks: int
    expects: tuple
    line: int


@dataclass(frozen=True)
class WorldRun:
    world: object           # pfc.sim.world.World
    name: str               # its path as the file gives it
    seed: int
    max_time: float
    expects: tuple


@dataclass(frozen=True)
class Scenario:
    name: str
    line: int
    arbiter: str | None
    strides: tuple | None
    steps: tuple
    run: WorldRun | None


@dataclass(frozen=True)
class Suite:
    path: str
    mission: dict | None
    scenarios: tuple


# ---------------------------------------------------------------------------- loading

def load_suite(path: str, tables, text: str | None = None) -> Suite:
    """Read a scenario file and check it against a compiled package's `tables`; raises
    YamlError with every problem found (a world file's own among them)."""
    root = compose(path, text, "scenario")
    return _Loader(path, tables).suite(root)


class _Loader(Reader):
    def __init__(self, path: str, tables):
        super().__init__(path)
        self.t = tables
        self.sensors = {s[0]: k for k, s in enumerate(tables.SENSORS)}
        emitted = {e[0] for module in tables.EMITS for state in module for e in state}
        self.events = sorted(emitted | ({"leg", "complete"} if tables.MISSION else set()))

    def suite(self, root) -> Suite:
        top = self.mapping(root, "", {"mission": False, "arbiter": False, "readings": False, "scenarios": True})
        if top is None:
            raise YamlError(self.out)
        mission = self.mission(top["mission"]) if "mission" in top else None
        arbiter = self.arbiter(top["arbiter"], "arbiter") if "arbiter" in top else None
        readings = {}
        if "readings" in top and isinstance(top["readings"], yaml.MappingNode):
            for k, v in top["readings"].value:
                name = self.text(k, "readings", "expected a name for this reading set")
                if name in readings:
                    self.error(k, "readings", f"`{name}` is given twice", code=KEY_TWICE)
                elif name is not None:
                    readings[name] = self.reading_set(v, f"readings.{name}")
        elif "readings" in top:
            self.error(top["readings"], "readings", "expected a mapping of names to reading sets", code=WRONG_TYPE)
        scenarios, names = [], {}
        listed = self.sequence(top["scenarios"], "scenarios", 1) if "scenarios" in top else None
        for j, node in enumerate(listed or []):
            sc = self.scenario(node, f"scenarios[{j}]", readings, arbiter)
            if sc is None:
                continue
            if sc.name in names:
                self.error(node, f"scenarios[{j}]", f"a scenario is already named `{sc.name}` (line {names[sc.name]})",
                           "give each its own name: `-k` and the report tell them apart by it", SAME_NAME)
            names.setdefault(sc.name, sc.line)
            scenarios.append(sc)
        if self.out:
            raise YamlError(sorted(self.out, key=lambda d: d.sort_key()))
        return Suite(self.path, mission, tuple(scenarios))

    # -------------------------------------------------------------- top level
    def mission(self, node) -> dict | None:
        if isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null":
            return None
        if not self.t.MISSION:
            # the controller would take it and do nothing with it: the scenarios would pass
            # while testing no mission at all
            self.error(node, "mission", "the spec declares no mission: its controller would ignore this one",
                       "add a `mission { ... }` block to the spec, or remove this one", UNKNOWN_NAME)
            return None
        keys = self.mapping(node, "mission", {"route": True, "bearings": False}) or {}
        route = [self.integer(v, f"mission.route[{j}]")
                 for j, v in enumerate(self.sequence(keys.get("route"), "mission.route", 1) or [])]
        legs = {f"{a}-{b}" for a, b in zip(route, route[1:])}
        bearings = {}
        node = keys.get("bearings")
        if node is not None and not isinstance(node, yaml.MappingNode):
            self.error(node, "mission.bearings", 'expected a mapping like {"1-2": 0}', code=WRONG_TYPE)
        elif node is not None:
            for k, v in node.value:
                if str(k.value) not in legs:
                    self.error(k, "mission.bearings", f"`{k.value}` is not a leg of the route",
                               did_you_mean(str(k.value), legs) or f"the legs are {listing(sorted(legs)) or 'none'}",
                               "Y0405")
                bearings[str(k.value)] = self.number(v, f"mission.bearings.{k.value}")
        return {"route": route, "bearings": bearings}

    def arbiter(self, node, where) -> str | None:
        value = self.text(node, where, "expected `potential` or `subsumption`")
        if value is not None and value not in ("potential", "subsumption"):
            self.error(node, where, f"no arbiter `{value}`", did_you_mean(value, ("potential", "subsumption")) or
                       "the arbiters are potential and subsumption", UNKNOWN_NAME)
        elif value == "subsumption" and not self.t.LAYERS:
            self.error(node, where, "the spec declares no subsumption priority list",
                       "add a `subsumption { ... }` block to the spec, or leave the spec's arbiter", UNKNOWN_NAME)
        return value

    # -------------------------------------------------------------- readings
    def reading_set(self, node, where) -> dict | None:
        """A full reading: every sensor of the spec, nothing else."""
        if not isinstance(node, yaml.MappingNode):
            self.error(node, where, "expected a mapping of sensor names to readings", code=WRONG_TYPE)
            return None
        out = {}
        for k, v in node.value:
            name = str(k.value)
            if self.known_sensor(k, where, name) and name not in out:
                out[name] = self.sensor_value(v, f"{where}.{name}", self.sensors[name])
        missing = [s for s in self.sensors if s not in out]
        if missing:
            self.error(node, where, f"no reading for {listing(f'`{s}`' for s in missing)}",
                       "a reading set gives every sensor of the spec: " + listing(self.sensors), UNKNOWN_SENSOR)
        return None if None in out.values() or missing else out

    def known_sensor(self, node, where, name) -> bool:
        if name in self.sensors:
            return True
        self.error(node, where, f"the spec has no sensor `{shorten(name)}`",
                   did_you_mean(name, self.sensors) or f"its sensors are {listing(self.sensors)}", UNKNOWN_SENSOR)
        return False

    def sensor_value(self, node, where, k):
        """A whole sensor's reading, as the controller takes it."""
        _, kind, count, _, _ = self.t.SENSORS[k]
        if kind == "compass":
            return self.degrees(node, where)
        items = self.sequence(node, where)
        if items is None:
            return None
        if len(items) != count:
            self.error(node, where, f"`{self.t.SENSORS[k][0]}` has {count} elements, not {len(items)}",
                       code=BAD_READING)
            return None
        values = [self.element(v, f"{where}[{i}]", k) for i, v in enumerate(items)]
        return None if any(v is _BAD for v in values) else values

    def degrees(self, node, where):
        value = self.number(node, where)
        return None if value is None else int(value) if value == int(value) else value

    def element(self, node, where, k):
        """One element: a distance (cm or a level name) or a receiver's entry; _BAD if wrong."""
        name, kind, _, thresholds, _ = self.t.SENSORS[k]
        if kind == "landmark":
            return self.receiver(node, where)
        if isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:str":
            levels = self.t.LEVEL_NAMES[k]
            if node.value not in levels:
                self.error(node, where, f"`{name}` has no level `{shorten(node.value)}`",
                           did_you_mean(node.value, levels) or f"its levels are {listing(levels)}", BAD_READING)
                return _BAD
            return level_distance(self.t, k, levels.index(node.value))
        value = self.number(node, where)
        if value is not None and value < 0:
            self.error(node, where, f"{shorten(node.value)} cm is no distance", "distances are 0 or more", BAD_READING)
            return _BAD
        return _BAD if value is None else int(value) if value == int(value) else value

    def receiver(self, node, where):
        """None, {beam, id}, or a list of those (several landmarks heard at once)."""
        if isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:null":
            return None
        if isinstance(node, yaml.SequenceNode):
            entries = [self.receiver(v, f"{where}[{i}]") for i, v in enumerate(node.value)]
            if any(e is None for e in entries):
                self.error(node, where, "a list of landmarks heard holds only {beam, id} entries", code=BAD_READING)
            return _BAD if any(e is None or e is _BAD for e in entries) else entries
        keys = self.mapping(node, where, {"beam": True, "id": True})
        if not keys or len(keys) < 2:
            return _BAD
        beam = self.text(keys["beam"], f"{where}.beam", "expected `wide` or `short`")
        ident = self.integer(keys["id"], f"{where}.id")
        if beam is not None and beam not in ("wide", "short"):
            self.error(keys["beam"], f"{where}.beam", f"no beam `{shorten(beam)}`",
                       did_you_mean(beam, ("wide", "short")) or "a receiver reads the `wide` or the `short` beam",
                       BAD_READING)
            return _BAD
        return _BAD if beam is None or ident is None else {"beam": beam, "id": ident}

    # -------------------------------------------------------------- scenarios
    def scenario(self, node, where, readings, arbiter) -> Scenario | None:
        keys = self.mapping(node, where, {"name": True, "arbiter": False, "start": False, "steps": False,
                                          "run": False})
        if keys is None or "name" not in keys:
            return None
        name = self.text(keys["name"], f"{where}.name", "expected the scenario's name")
        if "steps" not in keys and "run" not in keys:
            self.error(node, where, "a scenario needs `steps`, a `run`, or both", code=MISSING_KEY)
        if "arbiter" in keys:
            arbiter = self.arbiter(keys["arbiter"], f"{where}.arbiter")
        strides = self.start(keys["start"], f"{where}.start") if "start" in keys else None
        steps = [self.step(v, f"{where}.steps[{j}]", readings)
                 for j, v in enumerate(self.sequence(keys["steps"], f"{where}.steps", 1) or [])] \
            if "steps" in keys else []
        run = self.world_run(keys["run"], f"{where}.run") if "run" in keys else None
        return Scenario(name or "", node.start_mark.line + 1, arbiter, strides, tuple(s for s in steps if s), run)

    def start(self, node, where) -> tuple | None:
        keys = self.mapping(node, where, {"strides": True}) or {}
        items = self.sequence(keys.get("strides"), f"{where}.strides") if "strides" in keys else None
        if items is None:
            return None
        if len(items) != 2:
            self.error(keys["strides"], f"{where}.strides", "strides are [left, right]", code=WRONG_TYPE)
            return None
        lo, hi = self.t.STRIDE_LO, self.t.STRIDE_HI
        levels = [self.integer(v, f"{where}.strides") for v in items]
        for v, item in zip(levels, items):
            if v is not None and not lo <= v <= hi:
                self.error(item, f"{where}.strides", f"{v} is not a stride level: the spec's are {lo} .. {hi}",
                           code=OUT_OF_RANGE)
                return None
        return None if None in levels else tuple(levels)

    def step(self, node, where, readings) -> Step | None:
        if isinstance(node, yaml.ScalarNode):          # `- clear`: the reading set alone
            base = self.named_reading(node, where, readings)
            return None if base is None else Step(base, 1, (), node.start_mark.line + 1)
        if not isinstance(node, yaml.MappingNode):
            self.error(node, where, "expected a reading set's name, or a mapping with `reading`", code=WRONG_TYPE)
            return None
        errors, keys = len(self.out), {}
        for k, v in node.value:
            if str(k.value) in keys:
                self.error(k, where, f"`{k.value}` is given twice", code=KEY_TWICE)
            keys.setdefault(str(k.value), (k, v))
        if "reading" not in keys:
            self.error(node, where, "missing key `reading`", "name the reading set this step starts from",
                       MISSING_KEY)
            return None
        base = self.named_reading(keys["reading"][1], f"{where}.reading", readings)
        readings_now = copy.deepcopy(base) if base is not None else None
        ticks, expects = 1, ()
        for key, (knode, vnode) in keys.items():
            if key == "reading":
                continue
            if key == "ticks":
                ticks = self.integer(vnode, f"{where}.ticks")
                if ticks is not None and not 1 <= ticks <= MAX_TICKS:
                    self.error(vnode, f"{where}.ticks", f"a step repeats 1 .. {MAX_TICKS:,} times, not {ticks}",
                               code=OUT_OF_RANGE)
                    ticks = None
            elif key == "expect":
                expects = self.expect(vnode, f"{where}.expect")
            else:
                self.override(knode, vnode, where, key, readings_now)
        if len(self.out) > errors:
            return None
        return Step(readings_now, ticks, expects, node.start_mark.line + 1)

    def named_reading(self, node, where, readings) -> dict | None:
        name = self.text(node, where, "expected the name of a reading set")
        if name is None:
            return None
        if name not in readings:
            self.error(node, where, f"no reading set `{shorten(name)}`",
                       did_you_mean(name, readings) or (f"the file's readings are {listing(readings)}" if readings
                                                        else "define it under `readings:`"), UNKNOWN_READING)
            return None
        return readings[name]

    def override(self, knode, vnode, where, key, readings_now) -> None:
        """`dist: [...]` replaces a sensor's reading, `dist[3]: 12` one element."""
        element = ELEMENT.fullmatch(key)
        sensor = element.group(1) if element else key
        if sensor not in self.sensors:
            hint = did_you_mean(sensor, list(self.sensors) + ["reading", "ticks", "expect"])
            self.error(knode, where, f"`{shorten(key)}` is neither a sensor of the spec nor a step's key",
                       hint or f"a step has `reading`, `ticks`, `expect` and the spec's sensors: "
                       f"{listing(self.sensors)}", UNKNOWN_SENSOR)
            return
        k = self.sensors[sensor]
        if element is None:
            value = self.sensor_value(vnode, f"{where}.{key}", k)
        else:
            i, count = int(element.group(2)), self.t.SENSORS[k][2]
            if self.t.SENSORS[k][1] == "compass" or i >= count:
                self.error(knode, where, f"`{sensor}` has no element {i}" +
                           (": a compass is one reading" if count == 1 else f": it has {count}, 0 .. {count - 1}"),
                           code=BAD_READING)
                return
            value = self.element(vnode, f"{where}.{key}", k)
            if readings_now is not None and value is not _BAD:
                readings_now[sensor][i] = value
            return
        if readings_now is not None and value is not None:
            readings_now[sensor] = value

    # -------------------------------------------------------------- expectations
    def expect(self, node, where) -> tuple:
        keys = self.mapping(node, where, {"direction": False, "behavior": False, "mode": False, "states": False,
                                          "events": False, "strides": False, "potential": False,
                                          "decider": False})
        t, out = self.t, []
        for key, v in (keys or {}).items():
            at = f"{where}.{key}"
            line = v.start_mark.line + 1
            if key == "direction":
                null = isinstance(v, yaml.ScalarNode) and v.tag == "tag:yaml.org,2002:null"
                want = None if null else self.one_of(v, at, t.DIRECTIONS, "direction")
                if null or want is not None:
                    out.append(Expectation("direction", ("direction",), want, line))
            elif key in ("behavior", "mode", "decider"):
                pool = {"behavior": t.COMMANDS, "mode": t.MODES, "decider": t.MODULES}[key]
                want = self.one_of(v, at, pool, {"behavior": "command", "mode": "mode", "decider": "module"}[key])
                if want is not None:
                    out.append(Expectation(key, (key,), want, line))
            elif key == "states":
                for module_node, state_node in self.pairs(v, at):
                    module = self.one_of(module_node, at, t.MODULES, "module")
                    if module is not None:
                        state = self.one_of(state_node, f"{at}.{module}", t.STATE_NAMES[t.MODULES.index(module)],
                                            "state", f"module `{module}`")
                        if state is not None:
                            out.append(Expectation(f"{module} in", ("states", module), state,
                                                   state_node.start_mark.line + 1))
            elif key == "potential":
                for d_node, value_node in self.pairs(v, at):
                    direction = self.one_of(d_node, at, t.DIRECTIONS, "direction")
                    value = self.integer(value_node, f"{at}.{d_node.value}")
                    if direction is not None and value is not None:
                        out.append(Expectation(f"F({direction})", ("potential", direction), value,
                                               value_node.start_mark.line + 1))
            elif key == "events":
                names = [self.one_of(e, f"{at}[{i}]", self.events, "event")
                         for i, e in enumerate(self.sequence(v, at) or [])]
                if isinstance(v, yaml.SequenceNode) and None not in names:
                    out.append(Expectation("events", ("events",), sorted(names), line))
            elif key == "strides":
                items = self.sequence(v, at)
                levels = [self.integer(x, at) for x in items or []]
                if items is not None and len(items) != 2:
                    self.error(v, at, "strides are [left, right]", code=WRONG_TYPE)
                elif items is not None and None not in levels:
                    out.append(Expectation("strides", ("strides",), levels, line))
        return tuple(out)

    def pairs(self, node, where):
        if not isinstance(node, yaml.MappingNode):
            self.error(node, where, "expected a mapping", code=WRONG_TYPE)
            return []
        return node.value

    def one_of(self, node, where, pool, what, owner="the spec") -> str | None:
        """The node's name if `owner` has it; otherwise an error with a hint."""
        name = self.text(node, where, f"expected a {what} name")
        if name is None or name in pool:
            return name
        self.error(node, where, f"{owner} has no {what} `{shorten(name)}`",
                   did_you_mean(name, pool) or f"they are {listing(pool) or 'none'}", UNKNOWN_NAME)
        return None

    # -------------------------------------------------------------- world runs
    def world_run(self, node, where) -> WorldRun | None:
        from .sim.world import WorldError, load_world
        keys = self.mapping(node, where, {"world": True, "seed": False, "max_time": False, "expect": False})
        if not keys or "world" not in keys:
            return None
        given = self.text(keys["world"], f"{where}.world", "expected a world file's path")
        seed = self.integer(keys["seed"], f"{where}.seed") if "seed" in keys else 0
        max_time = self.number(keys["max_time"], f"{where}.max_time", positive=True) if "max_time" in keys else 600.0
        if max_time is not None and max_time > MAX_TIME_S:
            self.error(keys["max_time"], f"{where}.max_time", f"at most {MAX_TIME_S:g} simulated seconds",
                       code=OUT_OF_RANGE)
            max_time = None
        expects = self.run_expect(keys["expect"], f"{where}.expect") if "expect" in keys else ()
        if given is None:
            return None
        path = os.path.join(os.path.dirname(self.path), given)
        text, problem = read_text(path, "world")
        if problem is not None:
            self.error(keys["world"], f"{where}.world", problem.message,
                       "a world's path is relative to the scenario file", problem.code)
            return None
        try:
            world = load_world(path, text, footprint=self.t.BODY[:2])
        except WorldError as e:
            self.out += e.diagnostics
            return None
        if seed is None or max_time is None:
            return None
        return WorldRun(world, given, seed, max_time, expects)

    def run_expect(self, node, where) -> tuple:
        keys = self.mapping(node, where, dict.fromkeys(RUN_METRICS, False)) or {}
        out = []
        for key, v in keys.items():
            kind, at, line = RUN_METRICS[key], f"{where}.{key}", v.start_mark.line + 1
            if kind == "bool":
                if isinstance(v, yaml.ScalarNode) and v.tag == "tag:yaml.org,2002:bool":
                    out.append(Expectation(key, (key,), v.value.lower() in ("true", "yes", "on"), line))
                else:
                    self.error(v, at, "expected true or false", code=WRONG_TYPE)
            elif kind in ("outcome", "mode"):
                want = self.one_of(v, at, OUTCOMES, kind, "a run") if kind == "outcome" else \
                    self.one_of(v, at, self.t.MODES, kind)
                if want is not None:
                    out.append(Expectation(key, (key,), want, line))
            elif isinstance(v, yaml.MappingNode):      # {at_most: N, at_least: M}
                bounds = self.mapping(v, at, {"at_most": False, "at_least": False}) or {}
                if not v.value:
                    self.error(v, at, "expected `at_most`, `at_least` or both", code=MISSING_KEY)
                for bound, b in bounds.items():
                    value = self.number(b, f"{at}.{bound}")
                    if value is not None:
                        out.append(Expectation(key, (key,), value, b.start_mark.line + 1,
                                               "<=" if bound == "at_most" else ">="))
            elif kind == "int":
                value = self.integer(v, at)
                if value is not None:
                    out.append(Expectation(key, (key,), value, line))
            else:
                self.error(v, at, f"`{key}` is a measurement: give {{at_most: N}} or {{at_least: N}}",
                           code=WRONG_TYPE)
        return tuple(out)


_BAD = object()      # an element whose reading was reported wrong


def level_distance(t, k: int, j: int) -> float:
    """The distance a level name stands for: the middle of level j's band, within the sensor's
    range when it declares one; the last level, beyond the last threshold, up to the range's
    top (or the threshold itself, with no range)."""
    thresholds, limits = t.SENSORS[k][3], t.SENSOR_RANGES[k]
    lo = thresholds[j - 1] if j else 0
    hi = thresholds[j] if j < len(thresholds) else None
    if limits is not None:
        lo, hi = max(lo, limits[0]), limits[1] if hi is None else min(hi, limits[1])
    return lo if hi is None else (lo + hi) / 2


# ---------------------------------------------------------------------------- running

@dataclass(frozen=True)
class Result:
    name: str
    failure: tuple = ()      # the report's lines: where, what was expected, what the controller did

    @property
    def passed(self) -> bool:
        return not self.failure

    def report(self) -> str:
        return "\n".join([f"{'PASS' if self.passed else 'FAIL'} {self.name}"] + [f"  {x}" for x in self.failure])


def run_suite(package, suite: Suite, recorder=None, select: str | None = None) -> list[Result]:
    """Run the scenarios of `suite` (those whose name contains `select`, any case) on `package`."""
    chosen = [s for s in suite.scenarios if select is None or select.lower() in s.name.lower()]
    return [run_scenario(package, suite, s, recorder) for s in chosen]


def run_scenario(package, suite: Suite, sc: Scenario, recorder=None) -> Result:
    """Its steps on a fresh controller, then its world run; the first step that fails ends it."""
    where = f"{suite.path}:{{line}}: scenario {sc.name}"
    if sc.steps:
        ctl = package.Controller(suite.mission, sc.arbiter)
        if sc.strides is not None:
            ctl.strides = sc.strides
        if recorder is not None:
            recorder.begin(package, suite.mission)
        tick = 0
        for step in sc.steps:
            for _ in range(step.ticks):
                readings = copy.deepcopy(step.readings)
                tick += 1
                try:
                    d = ctl.step(readings)
                except ValueError as e:
                    return Result(sc.name, (f"{where.format(line=step.line)}, tick {tick}: "
                                                        f"the controller refused the reading: {e}",))
                if recorder is not None:
                    recorder.tick(readings, d)
            wrong = [e for e in step.expects if not e.holds(_actual(d, e.key))]
            if wrong:
                lines = [f"{where.format(line=e.line)}, tick {tick}: {_mismatch(e, _actual(d, e.key))}"
                         for e in wrong]
                return Result(sc.name, tuple(lines + decision_table(d)))
    if sc.run is not None:
        from .sim.engine import run
        metrics = run(package, sc.run.world, sc.run.seed, sc.arbiter, sc.run.max_time, recorder=recorder)[0]
        wrong = [e for e in sc.run.expects if not e.holds(metrics[e.key[0]])]
        if wrong:
            run = f"world run ({sc.run.name}, seed {sc.run.seed})"
            return Result(sc.name, tuple(
                [f"{where.format(line=e.line)}, {run}: {_mismatch(e, metrics[e.key[0]])}" for e in wrong] +
                ["metrics: " + ", ".join(f"{k} {_show(v)}" for k, v in metrics.items())]))
    return Result(sc.name)


def _actual(d, key: tuple):
    what = key[0]
    if what == "states":
        return d.module_states[key[1]]
    if what == "potential":
        return d.potentials[key[1]]
    if what == "events":
        return sorted(e["event"] for e in d.events)
    if what == "strides":
        return list(d.strides)
    return getattr(d, what)


def _mismatch(e: Expectation, got) -> str:
    bound = {"==": "", "<=": "at most ", ">=": "at least "}[e.op]
    return f"expected {e.label} {bound}{_show(e.want)}, got {_show(got)}"


def _show(v) -> str:
    if v is None:
        return "none"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_show(x) for x in v) + "]"
    return f"{v:g}" if isinstance(v, float) else str(v)


def decision_table(d) -> list[str]:
    """What the controller decided: mode, states, strides, then each vector and F by direction."""
    chosen = f"{d.direction} ({d.behavior})" if d.direction else d.behavior
    states = ", ".join(f"{m} in {s}" for m, s in d.module_states.items())
    lines = [f"mode {d.mode}; {states}; strides {d.strides[0]} {d.strides[1]}; selects {chosen}"]
    rows = list(d.vectors.items()) + [("F", d.potentials)]
    directions = list(d.potentials)
    width = max(len(name) for name, _ in rows)
    cells = {x: max(3, len(x), *(len(str(v[x])) for _, v in rows)) + 1 for x in directions}
    lines.append(" " * width + "".join(x.rjust(cells[x]) for x in directions))
    lines += [name.ljust(width) + "".join(str(v[x]).rjust(cells[x]) for x in directions) for name, v in rows]
    return lines


def default_paths(spec_path: str) -> list[str]:
    """The scenario files that go with a spec by convention: `scenarios/STEM.yaml`, then
    `scenarios/STEM.*.yaml`, beside it."""
    folder = os.path.join(os.path.dirname(spec_path), "scenarios")
    stem = os.path.splitext(os.path.basename(spec_path))[0]
    try:
        names = sorted(os.listdir(folder))
    except OSError:
        return []
    mine = [n for n in names if n == f"{stem}.yaml" or n.startswith(f"{stem}.") and n.endswith(".yaml")]
    return [os.path.join(folder, n) for n in sorted(mine, key=lambda n: (n != f"{stem}.yaml", n))]
