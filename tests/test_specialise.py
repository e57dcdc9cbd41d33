"""The package's specialised controller (step.py) against the table interpreter (runtime/engine.py).

`pfc compile` writes each spec's tick as straight-line code; `Engine` runs the same spec by
walking its tables, as docs/language.md defines a tick. They must agree on everything a
decision carries (direction, behaviour, mode, module states, vectors, potentials, events,
strides, tick, decider) and on the strides after it, tick after tick, and must refuse a bad
reading with the same error, changing nothing. Checked on every spec in specs/, on the
paper's first spec, on small specs that use `for N ticks`, `after N ticks`, events and modes,
on broken variants the checks find counterexamples in: with random readings (more than
100,000 in all), with every tick of simulated runs on every bundled world, with each
counterexample's readings from power-on, and with hypothesis-drawn sequences that shrink to
the shortest disagreement. tests/fuzzing.py holds the fuzzers' accepted specs to the same.
"""

import math
import random

import pytest
from hypothesis import given, settings, strategies as st

from pfc.check.verify import verify
from pfc.codegen import load_controller
from pfc.codegen.lower import lower
from pfc.lang.loader import load
from pfc.runtime.engine import Engine
from pfc.sim.engine import Simulation
from pfc.sim.world import load_world

from conftest import MINI, ROOT, write
from test_verify import AFTER_3_TICKS, BROKEN, FOR_3_TICKS, LEAN, broken

BUNDLED = sorted((ROOT / "specs").glob("*.pf"))
WORLDS = sorted((ROOT / "specs" / "worlds").glob("*.yaml"))


def _edit(text, *edits):
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


# specs that take the specialiser's rarer paths
CHAIN = "".join(f"        -> Blocked when dist[{i % 3}] <= near and dist[{(i + 1) % 3}] >= mid priority {40 - i}\n"
                for i in range(30))
RARE = {
    # strides too wide for the successor table: computed with pf.strides_after
    "wide-strides": _edit(MINI, ("stride 1 .. 4 start 2 2", "stride 0 .. 90 start 45 45"),
                          ("command Forward { gait crawl forward, left +1, right +1 }",
                           "command Forward { gait crawl forward, left +7, right -3 }")),
    # a transition chain too long for elif: flat ifs
    "long-chain": _edit(MINI, ("        -> Blocked when dist[1] <= near\n", CHAIN)),
    # no modes declared: one implicit mode; guarded entries on one direction, positive and zero
    "no-modes": _edit(MINI, ("mode Run initial {\n    on Avoid\n}\n", ""),
                      ("        F GO, B -10, else 0\n",
                       "        F GO, B -10, else 0\n        L 2 when dist[0] >= far\n"
                       "        L 3 when dist[2] >= mid\n        R 0 when dist[1] <= near\n"
                       "        F 9 when dist[1] >= far\n")),
}
# a compass guard on the leg's bearing, read with no bearing (no mission, a leg without one, the
# mission done): `bearing(heading) == F` must not hold then
COMPASS_GUARD = _edit(MINI, ("mode Run initial {\n    on Avoid\n}", """sensor heading: compass deg { resolution 45 }

sensor ir: landmark[1] {
    at 0
    guards F
}

module Lead uses heading {
    state Off initial {
        else 0
        -> On when bearing(heading) == F
    }
    state On {
        F 3, else 0
        -> Off when bearing(heading) != F
    }
}

module Home uses ir {
    state Away initial {
        else 0
        -> Here when ir[0] == short
    }
    state Here {
        else 0
        emit goal with id(ir)
        -> Away when ir[0] != short
    }
}

mission {
    landmarks ir
    compass heading
    advance on goal
}

mode Run initial {
    on Avoid, Lead, Home
}"""))
RARE["compass-guard"] = COMPASS_GUARD
# potentials too wide for a table of x ⊕ y (lower.PLUS_CELLS): tables.py's rules call
# pf.combine instead
RARE["wide-potentials"] = _edit(MINI, ("potential -10 .. 10", "potential -3000 .. 3000"),
                                ("        F GO, B -10, else 0\n",
                                 "        F GO, B -10, else 0\n        L 2999 when dist[0] >= far\n"
                                 "        R -2999 when dist[2] <= mid\n        L 5 when dist[1] >= mid\n"))
# mode transitions held `for N ticks`, each mode's counters from 0 once it is entered: Slow's
# way out may hold on the very tick Slow is entered, and must then hold 2 ticks more
RARE["mode-for-ticks"] = _edit(MINI, ("mode Run initial {\n    on Avoid\n}", """mode Run initial {
    on Avoid
    -> Slow when dist[0] <= near for 3 ticks
}

mode Slow {
    on Avoid
    -> Run when dist[1] >= far for 2 ticks
}"""))
SMALL = {"mini": MINI, "for-3-ticks": FOR_3_TICKS, "after-3-ticks": AFTER_3_TICKS, "lean": LEAN, **RARE,
         **{f"broken-{i}": broken(a, b) for i, (a, b) in enumerate(BROKEN) if a}}


def _pair(spec):
    """(specialised Controller class, Engine class) over the same tables."""
    specialised = load_controller(lower(spec))
    return specialised, type("Reference", (Engine,), {"TABLES": specialised.TABLES})


_LOADED = {}


def _spec(key, tmp_path_factory):
    if key not in _LOADED:
        if key in SMALL:
            path = write(tmp_path_factory.mktemp(key), SMALL[key])
        else:
            path = str(ROOT / key)
        loaded = load(path)
        assert loaded.spec is not None and not [d for d in loaded.diagnostics if d.is_error], key
        _LOADED[key] = loaded.spec
    return _LOADED[key]


KEYS = [str(p.relative_to(ROOT)) for p in BUNDLED] + ["tests/specs/quadruped_before.pf"] + sorted(SMALL)


def same(a, b, where):
    """Both decisions, and both controllers after them, equal in everything a user can see."""
    x, y = a[1], b[1]
    assert x.to_dict() == y.to_dict(), where
    assert (x.behavior, x.direction, x.mode, x.potentials, x.module_states, x.vectors, x.events,
            x.strides, x.tick, x.arbiter, x.decider) == \
           (y.behavior, y.direction, y.mode, y.potentials, y.module_states, y.vectors, y.events,
            y.strides, y.tick, y.arbiter, y.decider), where
    assert type(x.strides) is type(y.strides) is tuple, where
    assert tuple(a[0].strides) == tuple(b[0].strides), where
    assert (a[0].complete, a[0].leg, a[0].mode) == (b[0].complete, b[0].leg, b[0].mode), where


def random_reading(tables, rng):
    """A valid reading that lands on, just off and between the levels' bounds."""
    out = {}
    for name, kind, count, thresholds, _ in tables.SENSORS:
        if kind == "distance":
            near = [t + e for t in thresholds for e in (-0.05, 0, 0.05)] + [0, 0.0, 1e-9, 300, 81.0]
            out[name] = [rng.choice(near) if rng.random() < 0.6 else round(rng.uniform(0, 120), rng.choice((0, 1)))
                         for _ in range(count)]
        elif kind == "compass":
            out[name] = rng.choice([rng.randrange(360), rng.uniform(-1000, 1000), 22.5, 337.5, -0.5, 359.5])
        else:
            def frame():
                return {"beam": rng.choice(("wide", "short")), "id": rng.choice((0, 1, 2, 3))}
            out[name] = [rng.choice([None] * 5 + [frame(), frame(), [frame(), frame()], []]) for _ in range(count)]
    return out


MISSIONS = [None, {"route": [1, 2], "bearings": {"1-2": 90}}, {"route": [0, 1], "bearings": {"0-1": 0}},
            {"route": [1, 2, 3], "bearings": {"1-2": 0, "2-3": 225.4}}, {"route": [2]}, {"route": [1, 2]}]


def _controllers(pair, tables, rng):
    mission = rng.choice(MISSIONS)
    arbiter = rng.choice(["potential", "subsumption"] if tables.LAYERS else ["potential"])
    return [cls(mission, arbiter) for cls in pair]


def run_random(spec, readings, seed):
    pair = _pair(spec)
    tables = pair[0].TABLES
    rng = random.Random(seed)
    done = 0
    while done < readings:
        a, b = _controllers(pair, tables, rng)
        if rng.random() < 0.2:          # strides a user set: any pair in range
            a.strides = b.strides = [rng.randint(tables.STRIDE_LO, tables.STRIDE_HI) for _ in range(2)]
        for tick in range(rng.choice((5, 50, 300))):
            r = random_reading(tables, rng)
            same((a, a.step(r)), (b, b.step(r)), (seed, done, tick, r))
            done += 1
    return done


@pytest.mark.parametrize("key", KEYS)
def test_random_readings_give_the_engines_decisions(key, tmp_path_factory):
    spec = _spec(key, tmp_path_factory)
    n = 30_000 if key.startswith("specs/") else 2_500
    assert run_random(spec, n, seed=len(key)) >= n


def test_the_wide_spec_computes_its_sums_and_the_others_index_tables(tmp_path_factory):
    """Both ways tables.py's vector rules take ⊕ are among the specs held to step.py above: a
    table of x ⊕ y for the paper's range, pf.combine past PLUS_CELLS cells."""
    for key, table in (("wide-potentials", False), ("mini", True), ("specs/quadruped.pf", True)):
        tables = _pair(_spec(key, tmp_path_factory))[0].TABLES
        names = set().union(*(f.__code__.co_names for per in tables.VECTORS for f in per))
        assert ("PLUS" in names, "combine" in names) == (table, not table), key


def test_the_random_readings_number_over_100000():
    assert 30_000 * len(BUNDLED) + 2_500 * (len(KEYS) - len(BUNDLED)) >= 100_000


@pytest.mark.parametrize("world", WORLDS, ids=lambda p: p.stem)
@pytest.mark.parametrize("key", [str(p.relative_to(ROOT)) for p in BUNDLED])
def test_every_tick_of_a_simulated_run_gives_the_engines_decision(key, world, tmp_path_factory):
    from pfc.sim.engine import compiled_controller
    loaded = load(str(ROOT / key))
    package = compiled_controller(loaded.spec, loaded.sources, str(tmp_path_factory.getbasetemp() / "pkgs"))
    w = load_world(str(world))
    for arbiter in ("potential", "subsumption") if package.tables.LAYERS else ("potential",):
        sim = Simulation(package, w, seed=3, arbiter=arbiter)
        reference = type("Reference", (Engine,), {"TABLES": package.tables})(w.mission or None, arbiter)
        for tick in range(1500):
            readings, d = sim.step()
            same((sim.controller, d), (reference, reference.step(readings)), (world.stem, arbiter, tick))
            if sim.done:
                break


def _bad_readings(tables):
    """Readings each controller must refuse, one defect each, with the reference's message."""
    good = random_reading(tables, random.Random(0))
    out = [[], None, "dist", {k: v for k, v in good.items() if k != tables.SENSORS[0][0]}]
    for name, kind, count, _, _ in tables.SENSORS:
        def edit(value, name=name):
            return {**good, name: value}
        if kind == "distance":
            base = [50.0] * count
            for bad in (math.nan, math.inf, -math.inf, -1, -0.001, True, False, "5", None, 10 ** 400, 1e9, 10 ** 9,
                        [5], {}):
                for at in {0, count - 1}:
                    out.append(edit(base[:at] + [bad] + base[at + 1:]))
            out += [edit(base[:-1]), edit(base + [1.0]), edit(tuple(base[:-1])), edit("x" * count), edit(None),
                    edit(5), edit({i: 1.0 for i in range(count)})]
        elif kind == "compass":
            out += [edit(v) for v in (math.nan, math.inf, None, "90", True, 10 ** 400, 1e9, [90])]
        else:
            quiet = [None] * count
            for bad in (0, {}, {"beam": "wide"}, {"id": 1}, {"beam": "wide", "id": True}, {"beam": "far", "id": 1},
                        {"beam": "short", "id": 1.0}, [{"beam": "wide", "id": 1}, 7], "S1"):
                out.append(edit([bad] + quiet[1:]))
                # after well-formed frames, of the leg's landmark and of another
                out.append(edit([{"beam": "short", "id": 1}, {"beam": "wide", "id": 3}] + quiet[2:-1] + [bad]))
            out += [edit(quiet[:-1]), edit(quiet + [None]), edit(None), edit("x" * count)]
    return out, good


@pytest.mark.parametrize("key", KEYS)
def test_a_bad_reading_gets_the_engines_error_and_changes_nothing(key, tmp_path_factory):
    spec = _spec(key, tmp_path_factory)
    pair = _pair(spec)
    bad, good = _bad_readings(pair[0].TABLES)
    a, b = (cls({"route": [1, 2], "bearings": {"1-2": 90}}) for cls in pair)
    same((a, a.step(good)), (b, b.step(good)), "first")
    for r in bad:
        errors = []
        for c in (a, b):
            with pytest.raises(ValueError) as e:
                c.step(r)
            errors.append(str(e.value))
        assert errors[0] == errors[1], r
        same((a, a.step(good)), (b, b.step(good)), r)      # the refused reading changed nothing


@pytest.mark.parametrize("key", KEYS)
def test_readings_valid_one_by_one_but_summing_past_the_largest_are_read_as_the_engine_reads_them(key, tmp_path_factory):
    """step.py tests a distance sensor's range by its nearest element and the elements' sum:
    a sum of 1e9 or more (or NaN) sends it to the test of each element, which must accept these."""
    spec = _spec(key, tmp_path_factory)
    pair = _pair(spec)
    _, good = _bad_readings(pair[0].TABLES)
    a, b = (cls({"route": [1, 2], "bearings": {"1-2": 90}}) for cls in pair)
    for name, kind, count, _, _ in pair[0].TABLES.SENSORS:
        if kind != "distance":
            continue
        for far in ([2e8] * count, [999_999_999.9] + [5.0] * (count - 1), [10 ** 9 - 1] * count,
                    [0.0] * (count - 1) + [999_999_999.0]):
            r = {**good, name: far}
            same((a, a.step(r)), (b, b.step(r)), (name, far))


def test_an_arbiter_named_by_a_string_made_at_run_time_is_that_arbiter(tmp_path_factory):
    """"potential" read from a file or a command line is another str object than the literal."""
    spec = _spec("specs/quadruped.pf", tmp_path_factory)
    specialised, engine = _pair(spec)
    rng = random.Random(11)
    mission = {"route": [1, 2], "bearings": {"1-2": 90}}
    for name in ("potential", "subsumption"):
        made = "".join(list(name))
        assert made == name and made is not name
        a, b, c = specialised(mission, name), engine(mission, made), specialised(mission, made)
        for i in range(300):
            r = random_reading(specialised.TABLES, rng)
            d = a.step(r)
            same((a, d), (b, b.step(r)), (name, i))
            same((a, d), (c, c.step(r)), (name, i))


class Readings(dict):
    """A dict subclass, read through its own methods as the reference reads it."""

    def __getitem__(self, key):
        return super().__getitem__(key)


def test_a_dict_subclass_and_list_subclasses_are_read_as_the_reference_reads_them(tmp_path_factory):
    spec = _spec("specs/quadruped.pf", tmp_path_factory)
    pair = _pair(spec)
    rng = random.Random(5)
    a, b = (cls({"route": [1, 2], "bearings": {"1-2": 0}}) for cls in pair)

    class Distances(list):
        pass

    class Frame(dict):
        pass

    class Landmark(int):
        pass

    def odd(frame):       # a receiver's frame as a dict subclass, or its ID as an int subclass
        if not isinstance(frame, dict):
            return frame
        return rng.choice([Frame(frame), dict(frame, id=Landmark(frame["id"])), frame])
    for _ in range(300):
        r = random_reading(pair[0].TABLES, rng)
        r = Readings(r, dist=Distances(r["dist"]), ir=tuple(odd(x) for x in r["ir"]))
        same((a, a.step(r)), (b, b.step(r)), r)


@pytest.mark.parametrize("key", ["broken-1", "broken-2", "after-3-ticks", "for-3-ticks"])   # each fails a property
def test_each_counterexample_from_power_on_gives_the_engines_decisions(key, tmp_path_factory):
    spec = _spec(key, tmp_path_factory)
    diagnostics, stats = verify(spec)
    cases = [c for c in stats.counterexamples if c.get("trace")]
    assert cases, "these variants break a property: the checks find a counterexample"
    pair = _pair(spec)
    for case in cases:
        a, b = (cls(case["mission"], "potential") for cls in pair)
        for i, r in enumerate(case["trace"]):
            same((a, a.step(r)), (b, b.step(r)), (key, i))


# hypothesis: sequences of readings for the paper's spec, shrunk to the shortest disagreement
def _distance(thresholds):
    return st.one_of(st.sampled_from([t + e for t in thresholds for e in (-0.1, 0, 0.1)]),
                     st.floats(min_value=0, max_value=200, allow_nan=False), st.integers(0, 200))


_HYPOTHESIS = {}


def _hypothesis_pair():
    if not _HYPOTHESIS:
        loaded = load(str(ROOT / "specs" / "quadruped.pf"))
        _HYPOTHESIS["pair"] = _pair(loaded.spec)
    return _HYPOTHESIS["pair"]


_beam = st.fixed_dictionaries({"beam": st.sampled_from(["wide", "short"]), "id": st.integers(0, 3)})
_reading = st.fixed_dictionaries({
    "dist": st.lists(_distance((15, 30, 50)), min_size=8, max_size=8),
    "heading": st.one_of(st.integers(0, 359), st.floats(-720, 720, allow_nan=False)),
    "ir": st.lists(st.one_of(st.none(), st.none(), _beam, st.lists(_beam, max_size=3)), min_size=7, max_size=7),
})


@settings(max_examples=150)
@given(st.lists(_reading, min_size=1, max_size=40), st.sampled_from(MISSIONS), st.sampled_from(["potential", "subsumption"]))
def test_hypothesis_finds_no_sequence_the_two_controllers_disagree_on(readings, mission, arbiter):
    a, b = (cls(mission, arbiter) for cls in _hypothesis_pair())
    for i, r in enumerate(readings):
        same((a, a.step(r)), (b, b.step(r)), i)
