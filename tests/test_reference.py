"""The compiled controller against tests/reference.py, decision for decision, on every spec.

tests/reference.py interprets the spec model straight from docs/language.md and shares no code
with pfc/codegen or pfc/runtime, so a wrong table, a wrong specialisation or a wrong runtime
function shows as a disagreement here. Hypothesis draws reading SEQUENCES (derandomized, as
conftest's `ci` profile and the settings below fix it) in which every level of every sensor
occurs (the level is drawn, then a distance inside it, boundaries included), receivers see the
leg's landmark or another one (wide, short, several frames at once), the compass points into
every sector, readings repeat (so `for N ticks` and `after N ticks` come true), and the
strides start anywhere (so every stride class and Table 1 row is met). Run on:

- every spec in specs/, with and without a mission, under each arbiter the spec declares;
- tests/specs/*.pf that load clean, and small variants of conftest's MINI (no modes,
  `longer`, `= N`, `for N ticks`, `after N ticks`, a mode switched on an event);
- specs the fuzzer accepts (tests/fuzzing.py's mutations of specs/, a fixed seed);
- every counterexample `pfc.check.verify` replays from power-on ("trace").

On a disagreement the spec, the mission, the arbiter, the strides and the sequence are printed
with both decisions. Where docs/language.md leaves a case open, tests/reference.py marks its
choice "(open)": no modes (one mode `Run`, every module on); receivers with several frames and
no leg (the strongest, first of equals); a receiver guarding several directions
(`bearing()` is its first); a bearing exactly between two directions (front order); a mode
chain that re-enters a mode (it stays there); and with subsumption and no active module F is
not defined (not compared).
"""

from __future__ import annotations

import functools
import pathlib
import shutil
import tempfile

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from pfc.lang.loader import load
from pfc.sim.engine import compiled_controller

from conftest import MINI, ROOT
from reference import Reference

BUNDLED = sorted((ROOT / "specs").glob("*.pf"))
TESTS_SPECS = sorted((ROOT / "tests" / "specs").glob("*.pf"))
FOREIGN = 7                     # a landmark ID on no route
EXAMPLES = 120                  # sequences per test: about 3 - 10 s each on a shared core


def _edit(text, *edits):
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


# MINI variants for what the bundled specs do not use
SMALL = {
    "mini": MINI,
    "no-modes-longer-set": _edit(
        MINI, ("mode Run initial {\n    on Avoid\n}\n", ""),
        ("command Forward { gait crawl forward, left +1, right +1 }",
         "command Forward { gait crawl forward, longer -1, left +1 }"),
        ("command Back { gait crawl backward }", "command Back { gait crawl backward, left = 3, shorter +2 }"),
        ("command SpinLeft { gait rotate left 45 }", "command SpinLeft { gait rotate left 45, right +5, left -1 }"),
        ("    always { each dist <= near: -5 }", "    always { each dist <= near: -5, L 2, R -1 when dist[1] >= mid }"),
        ("        F GO, B -10, else 0\n", "        F GO, B -10, else 0, F 3 when dist[0] <= mid\n")),
    "timed-events": _edit(
        MINI, ("        -> Blocked when dist[1] <= near\n",
               "        -> Blocked when dist[1] <= near for 3 ticks\n"
               "        -> Clear when dist[0] == near and dist[2] == near priority 2\n"),
        ("        -> Clear when dist[1] >= far\n",
         "        emit stuck after 3 ticks\n        -> Clear when dist[1] >= far for 2 ticks\n")
    ) + "\nmode Wary {\n    on Avoid\n    -> Run when dist[0] >= far for 2 ticks\n}\n",
}
# transitions of one priority whose guards overlap (the checks warn; source order decides),
# in a module and in the modes
SMALL["overlap"] = _edit(
    MINI, ("        -> Blocked when dist[1] <= near\n",
           "        -> Blocked when dist[1] <= near\n        -> Clear when dist[0] <= near priority 0\n"),
    ("        -> Clear when dist[1] >= far\n",
     "        -> Clear when dist[1] >= far\n        -> Blocked when dist[2] >= mid\n"
     "        -> Clear when dist[0] >= far priority -1\n"),
    ("mode Run initial {\n    on Avoid\n}\n",
     "mode Run initial {\n    on Avoid\n    -> Calm when dist[2] <= near\n    -> Wary when dist[0] <= near\n}\n"
     "mode Wary {\n    on Avoid\n    -> Run when dist[1] >= far\n    -> Calm when dist[2] >= mid\n}\n"
     "mode Calm {\n    -> Run when dist[0] >= far\n    -> Wary when dist[1] >= mid\n}\n"))
# what mutation testing of lower.py found no spec using: a transition with no priority before
# one of priority 1 (both fire when dist[0] and dist[1] read near: "none counts as 0", so the
# second wins), a guard that is the literal `false`, and `within` spreads whose directions
# fall inside them, not on their edge (45 degrees within 60; 90 and 135 within 135)
SMALL["priorities-literals"] = _edit(
    MINI, ("        -> Blocked when dist[1] <= near\n",
           "        -> Blocked when dist[1] <= near\n        -> Clear when dist[0] <= near priority 1\n"),
    ("        -> Clear when dist[1] >= far\n",
     "        -> Clear when false\n        -> Clear when dist[1] >= far or (true and dist[0] >= far)\n"))
SMALL["spreads-inside"] = _edit(
    (ROOT / "specs" / "hexapod.pf").read_text(encoding="utf-8"),
    ("peak at bearing(heading): TOP, within 45: 6, within 90: 2, else 0",
     "peak at bearing(heading): TOP, within 60: 6, within 135: 2, else 0"))
SMALL["timed-events"] = _edit(SMALL["timed-events"],
                              ("mode Run initial {\n    on Avoid\n}", "mode Run initial {\n    on Avoid\n    -> Wary on stuck\n}"))


@functools.lru_cache(maxsize=None)
def _folder() -> pathlib.Path:
    """A copy of specs/ (imports resolve) where the small specs and mutants are written."""
    folder = pathlib.Path(tempfile.mkdtemp(prefix="pfc-reference-"))
    shutil.copytree(ROOT / "specs", folder / "specs")
    return folder


@functools.lru_cache(maxsize=None)
def _loaded(key: str):
    """(spec, compiled package) of a spec path, a SMALL name, or `mutant:N`."""
    if key.startswith("mutant:"):
        return _mutants()[int(key[7:])]
    if key in SMALL:
        path = _folder() / "specs" / f"small_{key.replace('-', '_')}.pf"
        path.write_text(SMALL[key], encoding="utf-8")
        key = str(path)
    loaded = load(key)
    assert loaded.spec is not None and not any(d.is_error for d in loaded.diagnostics), key
    return loaded.spec, compiled_controller(loaded.spec, loaded.sources)


MUTANTS = 4


@functools.lru_cache(maxsize=None)
def _mutants():
    """The first MUTANTS mutations of specs/*.pf (tests/fuzzing.py, seed 19) that load and check
    clean and mean something other than the spec they came from."""
    import fuzzing
    from pfc.check import check_spec

    files = [("spec", str(p.relative_to(ROOT / "specs")), p.read_bytes()) for p in BUNDLED]
    originals = {repr(load(str(p)).spec) for p in BUNDLED}
    found = []
    for index in range(400):
        _, name, _, data = fuzzing.mutate(19, index, files)
        path = _folder() / "specs" / f"mutant_{index}.pf"
        path.write_bytes(data)
        loaded = load(str(path))
        if loaded.spec is None or any(d.is_error for d in loaded.diagnostics):
            continue
        if repr(loaded.spec).replace(str(path), name) in originals or \
                any(d.is_error for d in check_spec(loaded.spec, exhaustive=False)):
            continue
        found.append((loaded.spec, compiled_controller(loaded.spec, loaded.sources)))
        if len(found) == MUTANTS:
            break
    assert len(found) == MUTANTS, f"only {len(found)} accepted mutants"
    return found


# ---------------------------------------------------------------- readings
def _distance(sensor, spec):
    """A level drawn first (the farthest twice as often as the rest together, so that a robot
    is not boxed in at every tick), then a distance inside it (its lower bound included)."""
    bounds = [0] + [spec.value(lv.below) for lv in sensor.levels if lv.below is not None]
    spans = [(lo, hi) for lo, hi in zip(bounds, bounds[1:] + [bounds[-1] + 60])]
    level = st.one_of(st.just(spans[-1]), st.just(spans[-1]), st.sampled_from(spans))
    return level.flatmap(lambda s: st.one_of(st.just(float(s[0])), st.floats(s[0], s[1], exclude_max=True),
                                             st.integers(s[0], max(s[0], s[1] - 1))))


def _receivers(count, ids):
    """Nothing seen (half the ticks), or every receiver none, wide or short, mostly of one
    landmark per tick, sometimes another's frame or several frames at once."""
    def frame(ident):
        return st.sampled_from(["short", "wide"]).map(lambda beam: {"beam": beam, "id": ident})

    def one(ident):
        return st.one_of(st.none(), frame(ident), frame(ident), st.sampled_from(ids).flatmap(frame),
                         st.lists(st.sampled_from(ids).flatmap(frame), min_size=1, max_size=3))
    scene = st.sampled_from(ids).flatmap(lambda ident: st.lists(one(ident), min_size=count, max_size=count))
    return st.one_of(st.just([None] * count), scene)


def _reading(spec, ids):
    parts = {}
    for s in spec.sensors:
        n = spec.element_count(s)
        if s.kind == "distance":
            parts[s.name] = st.lists(_distance(s, spec), min_size=n, max_size=n)
        elif s.kind == "landmark":
            parts[s.name] = _receivers(n, ids)
        else:   # every sector's middle and edges, and any heading
            parts[s.name] = st.one_of(st.sampled_from(range(0, 360, 45)).flatmap(
                lambda c: st.integers(c - 23, c + 23).map(lambda h: h % 360)), st.integers(0, 359))
    return st.fixed_dictionaries(parts)


def _sequence(spec, ids):
    """Readings, each held for 1 .. 14 ticks (timed guards need a reading to repeat)."""
    held = st.tuples(_reading(spec, ids), st.one_of(st.just(1), st.integers(1, 14)))
    return st.lists(held, min_size=1, max_size=12).map(lambda xs: [r for r, n in xs for _ in range(n)])


def _mission(spec, with_route):
    if not with_route:
        return st.just(None)
    return st.tuples(st.sampled_from([[1, 2], [1, 2, 3], [3, 1, 2]]), st.integers(0, 359), st.integers(0, 359),
                     st.booleans()).map(
        lambda x: {"route": x[0], "bearings": {f"{a}-{b}": x[1 + k] for k, (a, b) in
                                               enumerate(zip(x[0], x[0][1:])) if k == 0 or x[3]}})


# ---------------------------------------------------------------- comparison
def _compiled_view(d) -> dict:
    return {"behavior": d.behavior, "direction": d.direction, "mode": d.mode, "module_states": d.module_states,
            "potentials": d.potentials, "vectors": d.vectors, "strides": tuple(d.strides),
            "events": [dict(e) for e in d.events], "decider": d.decider}


def run_both(spec, package, mission, arbiter, strides, readings):
    """Step both controllers through the readings; fail at the first tick they disagree."""
    ref, ctl = Reference(spec, mission, arbiter), package.Controller(mission, arbiter)
    if strides is not None:
        ref.strides, ctl.strides = list(strides), list(strides)
    for tick, r in enumerate(readings, 1):
        want, got = ref.step(r), _compiled_view(ctl.step(r))
        if want["potentials"] is None:           # subsumption, no module active: F undefined
            got["potentials"] = None
        if want != got:
            diff = {k: (want[k], got[k]) for k in want if want[k] != got[k]}
            pytest.fail(f"spec {spec.path}, mission {mission}, arbiter {ctl.arbiter}, strides {strides}: "
                        f"tick {tick} disagrees on {sorted(diff)}\n"
                        f"readings from power-on: {readings[:tick]}\n"
                        f"reference: {want}\ncompiled:  {got}")
    return tick


def _arbiters(spec):
    return ["potential", "subsumption"] if spec.subsumption is not None else ["potential"]


def _check(key, with_route, examples=EXAMPLES):
    spec, package = _loaded(key)
    ids = [1, 2, 3, FOREIGN]
    lo, hi = (spec.value(x) for x in spec.robot.stride)
    strides = st.one_of(st.none(), st.tuples(st.integers(lo, hi), st.integers(lo, hi)))

    @settings(max_examples=examples, deadline=None, suppress_health_check=list(HealthCheck))
    @given(_mission(spec, with_route), st.sampled_from(_arbiters(spec)), strides, _sequence(spec, ids))
    def differential(mission, arbiter, start, readings):
        run_both(spec, package, mission, arbiter, start, readings)
    differential()


# ---------------------------------------------------------------- the tests
@pytest.mark.parametrize("with_route", [True, False], ids=["mission", "no-mission"])
@pytest.mark.parametrize("path", BUNDLED + TESTS_SPECS, ids=lambda p: p.name)
def test_reference_agrees_on_every_bundled_spec(path, with_route):
    _check(str(path), with_route)


ROUTED = {"spreads-inside"}       # its peaks point along the mission's legs


@pytest.mark.parametrize("name", sorted(SMALL))
def test_reference_agrees_on_small_specs(name):
    _check(name, name in ROUTED)


def test_literal_guards_and_priorities_step_as_worked_out_by_hand():
    """priorities-literals, scripted: the states worked out by hand from docs/language.md, and
    both controllers held to them (random sequences rarely stay in Blocked on readings that
    are not far, where `when false` would show)."""
    spec, package = _loaded("priorities-literals")
    readings = [{"dist": d} for d in ([50.0, 10.0, 50.0],    # Clear -> Blocked (dist[1] near)
                                      [30.0, 30.0, 30.0],    # stays: `when false` never fires
                                      [10.0, 10.0, 50.0],    # stays: neither far
                                      [50.0, 30.0, 50.0],    # `true and dist[0] >= far`: Clear
                                      [10.0, 10.0, 50.0])]   # both fire: priority 1 beats none
    ref = Reference(spec, None, "potential")
    assert [ref.step(r)["module_states"]["Avoid"] for r in readings] == \
        ["Blocked", "Blocked", "Blocked", "Clear", "Clear"]
    assert run_both(spec, package, None, "potential", None, readings) == len(readings)


@pytest.mark.parametrize("k", range(MUTANTS))
def test_reference_agrees_on_fuzzer_accepted_specs(k):
    _check(f"mutant:{k}", True, examples=60)


FAILING = {
    "mini": MINI + "assert never selects L\nassert never selects F\nassert selects R only when dist[2] >= far\n",
    "timed": SMALL["timed-events"] + "assert never selects R\nassert selects L only when dist[0] >= far\n",
}


@pytest.mark.parametrize("name", sorted(FAILING))
def test_reference_agrees_on_every_counterexample_the_checks_replay(name):
    from pfc.check.verify import verify
    SMALL[f"failing-{name}"] = FAILING[name]
    spec, package = _loaded(f"failing-{name}")
    replayed = 0
    for arbiter in _arbiters(spec):
        _, stats = verify(spec, arbiter)
        assert stats.counterexamples, "the property was meant to fail"
        for case in stats.counterexamples:
            if case.get("trace"):
                run_both(spec, package, case["mission"], arbiter, None, case["trace"])
                replayed += 1
    assert replayed


def test_first_decision_of_the_paper_spec_is_forward():
    """DESIGN.md sec. 5: every distance far, no landmark, equal strides, heading on the leg."""
    spec, _ = _loaded(str(ROOT / "specs" / "quadruped.pf"))
    d = Reference(spec, {"route": [1, 2], "bearings": {"1-2": 0}}).step(
        {"dist": [100.0] * 8, "heading": 0, "ir": [None] * 7})
    assert (d["direction"], d["behavior"], d["mode"]) == ("F", "GoForward", "Blindness")


# Finding: docs/language.md (Modules) has ties between receivers go "to the receiver mounted
# nearest the front", and mounting angles are degrees counter-clockwise from the front, so one
# at 350 is 10 degrees from it; the compiled controller ranks receivers by |angle| and takes
# the one at 20 (pfc/codegen/lower.py, the sensors' "order").
FRONT_RECEIVERS = _edit(MINI, ("module Avoid uses dist {", """sensor ir: landmark[2] {
    at 350 20
    guards R L
}

module Seek uses ir {
    peak at bearing(ir): 9, else 0
}

module Avoid uses dist {"""), ("    on Avoid\n", "    on Avoid, Seek\n"))


def test_receivers_mounted_past_180_degrees_rank_by_their_angle_from_the_front():
    """Found by this reference: lower.py ranked receivers by |mounting angle|, so one at 350
    degrees (10 from the front) lost a tie to one at 20."""
    SMALL["front-receivers"] = FRONT_RECEIVERS
    spec, package = _loaded("front-receivers")
    run_both(spec, package, None, None, None, [{"dist": [100.0] * 3, "ir": [{"beam": "short", "id": 1}] * 2}])
