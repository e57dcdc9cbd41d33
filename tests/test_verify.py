"""Exhaustive checks: the paper's properties hold; broken variants fail with real counterexamples."""

import os
import subprocess
import sys

import pytest

from pfc.check.verify import _Verifier, concrete_readings, replay, verify
from pfc.codegen import load_tables
from pfc.codegen.lower import lower
from pfc.lang.loader import load
from pfc.runtime.engine import Engine

from conftest import MINI, ROOT, diagnose, write

# the verifier's machinery is tested on the paper's spec as first written: small, and every
# number of it worked out by hand below; the revised specs/quadruped.pf has a test of its own
PAPER = (ROOT / "tests/specs/quadruped_before.pf").read_text()


# the paper's spec and variants of it that break a property or a guard check
BROKEN = [
    ("", ""),
    ("    always { each dist <= near: VETO }\n", ""),
    ("F 8, FL 2, FR 2, L -5, R -5, BL -10, B -10, BR -10", "F 8, FL 2, FR 2, L -5, R -5, BL -10, B 9, BR -10"),
    ("-> Short when any ir == short priority 1", "-> Short when any ir == short"),
    ("dist[0] <= mid and dist[6] <= mid", "dist[0] == mid and dist[6] != far"),
]


# what each variant breaks, worked out from the edit: (severity, message, the line it points at)
VERDICTS = {
    "": [],                                                     # the paper's spec: both properties hold
    "    always { each dist <= near: VETO }\n": [              # no veto: a near direction can win
        ("error", "property fails: never selects each dist <= near", "assert never selects each dist <= near")],
    "F 8, FL 2, FR 2, L -5, R -5, BL -10, B -10, BR -10": [     # Narrow pulls backwards: B outside Urgent
        ("error", "property fails: selects B only when Avoid in Urgent", "assert selects B only when Avoid in Urgent")],
    "-> Short when any ir == short priority 1": [               # two guards overlap, neither first
        ("warning", "in state `None` of `LMnavi`, the transitions to `Short` and `Wide` can both fire, and "
                    "neither has a higher priority", "        -> Wide when any ir == wide")],
    # Narrow entered on other readings: its vector and the veto still keep both properties
    "dist[0] <= mid and dist[6] <= mid": [],
}


def expected_verdicts(text, old):
    lines = text.splitlines()
    return [(sev, msg, lines.index(next(line for line in lines if line.startswith(needle))) + 1)
            for sev, msg, needle in VERDICTS[old]]


def verified(tmp_path, text):
    loaded = load(write(tmp_path, text))
    assert loaded.spec is not None and not loaded.diagnostics
    return loaded.spec, verify(loaded.spec)


def test_the_paper_spec_passes_all_its_properties(tmp_path):
    spec, (diagnostics, stats) = verified(tmp_path, PAPER)
    assert diagnostics == []
    assert len(spec.properties) == 2
    # every (state, reading) pair of every module: Avoid 4 x 4^8, Compass 9, LMnavi 4 x 3^7 ...
    assert stats.represented == 4 * 4 ** 8 + 9 + 4 * 3 ** 7
    # ... stood for by fewer: Avoid's code tells at most 3 of dist's 4 levels apart on each
    # element but B (only `<= near`, 2), read off the spec; the others' sensors are not reduced
    assert stats.readings == 4 * 3 ** 7 * 2 + 9 + 4 * 3 ** 7
    assert stats.configurations > 20 and stats.combinations > 0


def broken(old, new):
    assert old in PAPER
    return PAPER.replace(old, new, 1)


def check_counterexample_is_real(spec, case, guarded_near=True):
    """Drive the compiled controller into the situation and look at what it does."""
    low = lower(spec)
    tables = load_tables(low)
    d = replay(tables, low, case, "potential")
    assert d.direction == case["selects"]
    readings = concrete_readings(low, case["levels"])
    if guarded_near:
        dist = readings["dist"]
        guards = ["R", "FR", "FR", "F", "FL", "FL", "L", "B"]
        assert any(g == d.direction and cm < 30 for g, cm in zip(guards, dist)), (d.direction, dist)
    return d


def run_from_power_on(spec, case):
    """Feed the counterexample's readings to a fresh compiled controller, from power-on, with
    nothing of verify's: the last decision, and the last reading's distance levels."""
    low = lower(spec)
    tables = load_tables(low)
    trace = case["trace"]
    assert trace, "no readings from power-on"
    # the mission `replay` uses: the leg to landmark 1, bearing 0 if the reading has a leg bearing
    aimed = any(case["levels"].get(k) is not None for k, s in enumerate(low.sensors) if s["kind"] == "compass")
    mission = {"route": [0, 1], "bearings": {"0-1": 0} if aimed else {}}
    assert case["mission"] == mission
    controller = type("Replayed", (Engine,), {"TABLES": tables})(mission, "potential")
    for readings in trace:
        d = controller.step(readings)
    levels = {s["name"]: [sum(x >= cut for cut in s["thresholds"]) for x in trace[-1][s["name"]]]
              for s in low.sensors if s["kind"] == "distance"}
    return d, levels


def test_without_the_near_veto_the_robot_can_drive_into_an_obstacle(tmp_path):
    text = broken("    always { each dist <= near: VETO }\n", "")
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = diagnostics
    assert d.severity == "error" and d.message == "property fails: never selects each dist <= near"
    assert d.span.line == text.splitlines().index("assert never selects each dist <= near") + 1
    assert any(n.startswith("mode ") for n in d.notes) and any(n.startswith("F: ") for n in d.notes)
    assert d.notes[-1].startswith("confirmed: from power-on, ")
    [case] = stats.counterexamples
    check_counterexample_is_real(spec, case)
    last, _ = run_from_power_on(spec, case)
    assert last.direction == case["selects"] and d.notes[-1].endswith(f"it selects {last.direction} ({last.behavior})")


def test_backing_up_outside_urgent_is_caught(tmp_path):
    text = broken("F 8, FL 2, FR 2, L -5, R -5, BL -10, B -10, BR -10", "F 8, FL 2, FR 2, L -5, R -5, BL -10, B 9, BR -10")
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = diagnostics
    assert d.message == "property fails: selects B only when Avoid in Urgent"
    [case] = stats.counterexamples
    result = check_counterexample_is_real(spec, case, guarded_near=False)
    assert result.direction == "B" and result.module_states["Avoid"] != "Urgent"


def test_overlapping_guards_without_priority_get_a_witness(tmp_path):
    text = broken("-> Short when any ir == short priority 1", "-> Short when any ir == short")
    [w] = [x for x in diagnose(tmp_path, text) if x[0] == "warning" and "can both fire" in x[3]]
    _, line, col, msg, hint = w
    assert msg == ("in state `None` of `LMnavi`, the transitions to `Short` and `Wide` can both fire, "
                   "and neither has a higher priority")
    assert line == text.splitlines().index("        -> Wide when any ir == wide") + 1 and col == 9
    assert hint == "give one a higher `priority`, or make the guards exclusive"


def test_a_state_declared_complete_must_always_leave(tmp_path):
    text = MINI.replace("state Blocked {", "state Blocked complete {")
    [(sev, line, _, msg, hint)] = diagnose(tmp_path, text)
    assert (sev, msg) == ("error", "state `Blocked` is declared complete, but on some readings no transition fires")
    loaded = load(write(tmp_path, text))
    [d], _ = verify(loaded.spec)
    assert d.notes == ("for example: dist = [near, near, near]",)
    # with a guard for every reading, it is complete
    fixed = text.replace("-> Clear when dist[1] >= far", "-> Clear when dist[1] >= far\n        -> Blocked when dist[1] < far")
    assert diagnose(tmp_path, fixed) == []


def test_too_many_combinations_is_said_not_hidden(tmp_path):
    text = MINI.replace("distance[3]", "distance[14]").replace("at     90  0 -90", "at " + " 0" * 14) \
        .replace("guards  L  F   R", "guards" + " F" * 14) \
        .replace("each dist <= near: -5", "each dist <= near: -5, each dist >= far: 1")
    [(sev, _, _, msg, _)] = diagnose(tmp_path, text)
    # 3^14 x 2; every element's 3 levels are told apart (<= near, >= far), so all are to try
    assert sev == "warning" and msg.startswith("module `Avoid` meets 9,565,938 combinations of state and "
                                               "sensor levels (9,565,938 to try)")
    # without the second rule, levels mid and far of all but dist[1] are never told apart
    text = text.replace(", each dist >= far: 1", "")
    assert diagnose(tmp_path, text) == []


@pytest.mark.parametrize("name", ["wheeled.pf", "hexapod.pf"])
def test_the_other_examples_pass_their_properties(name):
    loaded = load(str(ROOT / "specs" / name))
    diagnostics, stats = verify(loaded.spec)
    assert diagnostics == [] and stats.readings > 0


def synthetic(n):
    import sys
    sys.path.insert(0, str(ROOT / "bench"))
    from growth import synthetic
    return synthetic(n)


def test_many_modules_are_verified_module_by_module(tmp_path):
    """3^12 joint configurations are too many for `reachable`; module by module they are 12 x 3."""
    spec, (diagnostics, stats) = verified(tmp_path, synthetic(12))
    assert diagnostics == [] and stats.per_module and stats.configurations == 1
    # without any veto a near obstacle can win: found, and replayed on the compiled controller
    text = synthetic(12).replace("    always { each dist <= near: -5 }\n", "")
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = diagnostics
    assert d.message == "property fails: never selects each dist <= near" and stats.per_module
    assert d.notes[-1].startswith("confirmed: from power-on, ")
    [case] = stats.counterexamples
    d = check_counterexample_is_real(spec, case, guarded_near=False)
    assert run_from_power_on(spec, case)[0].direction == d.direction
    assert case["levels"][0][["L", "F", "R", "B"].index(d.direction)] == 0     # near


def test_too_many_combinations_even_module_by_module_is_said_not_hidden(tmp_path):
    # true, but only every combination of the 12 modules' outcomes that selects L shows it
    text = synthetic(12).replace("assert never selects each dist <= near",
                                 "assert selects L only when M0 in Clear or M0 in Blocked or M0 in Turning")
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = diagnostics
    assert d.severity == "warning" and d.message.startswith("the exhaustive checks stopped after 300,000")
    assert "12 modules" in d.message and stats.per_module


def test_a_mode_guard_over_many_module_states_is_bounded_too(tmp_path):
    """Found in review: a guard reading 14 modules' states made the fallback try 3^14 of them."""
    guard = " and ".join(f"M{i} in Blocked" for i in range(14))
    text = synthetic(14).replace("mode Run initial {\n    on ", "mode Rest {\n    on M0\n    -> Run when M0 in Clear\n}\n"
                                 "mode Run initial {\n    -> Rest when " + guard + "\n    on ")
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = diagnostics
    assert d.message.startswith("the exhaustive checks stopped after 300,000 guard evaluations") and stats.per_module


@pytest.mark.parametrize("variant", BROKEN)
def test_module_by_module_proves_what_the_joint_search_proves(tmp_path, variant):
    """The coarser reachability, forced on the paper's spec and its broken variants."""
    from pfc.check import verify as v

    old, new = variant
    spec = load(write(tmp_path, PAPER.replace(old, new, 1))).spec
    joint = [(d.message, d.notes[-1:]) for d in verify(spec)[0]]
    coarse = _Verifier(spec)
    joint_search = coarse.reachable

    def too_big(per_module=False):
        if not per_module:
            raise v._TooBig("test")
        return joint_search(per_module=True)

    coarse.reachable = too_big
    # the same verdicts, and each counterexample as confirmed on the compiled controller
    found = coarse.run()
    assert [(d.message, d.notes[-1:]) for d in found] == joint and coarse.stats.per_module
    # the verdicts the edit calls for, and each counterexample real: fed from power-on to a
    # fresh compiled controller, it selects what the search said
    text = PAPER.replace(old, new, 1)
    assert [(d.severity, d.message, d.span.line) for d in found] == expected_verdicts(text, old)
    assert len(coarse.stats.counterexamples) == sum(sev == "error" for sev, *_ in VERDICTS[old])
    for case in coarse.stats.counterexamples:
        assert run_from_power_on(spec, case)[0].direction == case["selects"]


@pytest.mark.parametrize("variant", BROKEN)
def test_trying_one_level_per_class_finds_what_trying_every_level_finds(tmp_path, variant):
    """The reduction of `level_choices` against the whole domain: same outcomes, same verdicts."""
    old, new = variant
    assert old in PAPER
    spec = load(write(tmp_path, PAPER.replace(old, new, 1))).spec
    reduced, full = _Verifier(spec), _Verifier(spec)
    full.choices = {}
    full.module_choices = [{} for _ in spec.modules]
    assert any(len(levels) < 4 for levels in reduced.choices[0])
    by = {}
    for v in (reduced, full):
        found = v.run()
        by[v] = ({kp: set(outs) for kp, outs in v.outcomes.items()}, set(v.overlaps), set(v.incomplete),
                 [(d.severity, d.message, d.span) for d in found])
    assert by[reduced] == by[full]
    assert reduced.stats.readings < full.stats.readings / 5
    # and both are right: the verdicts the edit calls for
    assert [(sev, msg, span.line) for sev, msg, span in by[full][3]] == \
        expected_verdicts(PAPER.replace(old, new, 1), old)


# --------------------------------------------------------------- counterexamples from power-on
NEAR = 1        # the paper's and MINI's `near` level
PAPER_GUARDS = ["R", "FR", "FR", "F", "FL", "FL", "L", "B"]


def side_sensor(text):
    """MINI with a second distance sensor, `side`, at the left."""
    assert "sensor dist" in text
    return text.replace("sensor dist", "sensor side: distance[1] cm {\n    at 90\n    guards L\n"
                                       "    levels { near < 20, far }\n}\n\nsensor dist", 1)


def mini(*edits):
    text = MINI
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text + "\nassert never selects L\n"


# L is only ever selected in Blocked, entered after 3 ticks of dist[1] near
FOR_3_TICKS = mini(("-> Blocked when dist[1] <= near", "-> Blocked when dist[1] <= near for 3 ticks"),
                   ("F GO, B -10, else 0", "F GO, R 1, B -10, else 0"))
# L is only ever selected in mode Escape, entered on the event Blocked emits once held 3 ticks
AFTER_3_TICKS = side_sensor(mini(
    ("F GO, B -10, else 0", "F GO, B 1, else 0"), ("L 4, R 3, F -5, B -10", "L 0, R 3, F -5, B 1"),
    ("        -> Clear when dist[1] >= far\n", "        -> Clear when dist[1] >= far\n        emit stuck after 3 ticks\n"),
    ("mode Run initial {\n    on Avoid\n}", "module Push uses side {\n    L 9, else 0\n}\n\n"
     "mode Run initial {\n    on Avoid\n    -> Escape on stuck\n}\n\n"
     "mode Escape {\n    on Avoid, Push\n    -> Run when dist[1] >= far\n}")))
# Lean pulls to L only when `side` reads near, which is exactly when the mode machine switches
# it off: the abstract search combines the two (it lets a mode guard and a module's reading go
# their ways apart), the compiled controller never can
LEAN = side_sensor(mini(
    ("F GO, B -10, else 0", "F GO, B 1, else 0"), ("L 4, R 3, F -5, B -10", "L 0, R 4, F -5, B 1"),
    ("mode Run initial {\n    on Avoid\n}", "module Lean uses side {\n    always { each side <= near: 9 }\n    else 0\n}\n\n"
     "mode Run initial {\n    on Avoid, Lean\n    -> Calm when side[0] <= near\n}\n\n"
     "mode Calm {\n    on Avoid\n    -> Run when side[0] >= far\n}")))


@pytest.mark.parametrize("text, breaks, readings", [
    (broken("    always { each dist <= near: VETO }\n", ""),
     lambda d, lv: any(g == d.direction and x <= NEAR for g, x in zip(PAPER_GUARDS, lv["dist"])), 1),
    (broken("F 8, FL 2, FR 2, L -5, R -5, BL -10, B -10, BR -10", "F 8, FL 2, FR 2, L -5, R -5, BL -10, B 9, BR -10"),
     lambda d, lv: d.direction == "B" and d.module_states["Avoid"] != "Urgent", 1),
    (synthetic(12).replace("    always { each dist <= near: -5 }\n", ""),
     lambda d, lv: any(g == d.direction and x <= NEAR for g, x in zip("LFR", lv["dist"])), 1),
    (FOR_3_TICKS, lambda d, lv: d.direction == "L", 3),
    (AFTER_3_TICKS, lambda d, lv: d.direction == "L", None),
], ids=["no-veto", "backing-up", "12-modules", "for-3-ticks", "after-3-ticks"])
def test_a_counterexample_comes_with_readings_from_power_on(tmp_path, text, breaks, readings):
    """Replayed here from power-on, the readings end in a decision that breaks the property."""
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = [x for x in diagnostics if x.message.startswith("property fails")]
    [case] = stats.counterexamples
    last, levels = run_from_power_on(spec, case)
    assert breaks(last, levels)
    n = len(case["trace"])
    assert d.notes[-1] == (f"confirmed: from power-on, {n} reading{'s' if n > 1 else ''} drive{'' if n > 1 else 's'} "
                           f"the compiled controller here; it selects {last.direction} ({last.behavior})")
    assert last.direction == case["selects"] and d.notes[-2] == f"selects {last.direction}"
    assert d.notes[0] == f"mode {last.mode}; " + ", ".join(f"{k} in {v}" for k, v in last.module_states.items())
    if readings is not None:
        assert n == readings
    else:       # 3 ticks in Blocked to emit, one more for the mode to change
        assert n >= 4 and last.mode == "Escape"
    if not any(ticks for per in load_tables(lower(spec)).TRANSITIONS for state in per for *_, ticks in state):
        # the situation it reached, forced on a fresh controller, does the same
        assert replay(load_tables(lower(spec)), lower(spec), case, "potential").direction == last.direction


def first_candidate(spec, i):
    """The counterexample the search starts from: the first the abstract search meets."""
    v = _Verifier(spec)
    v.run()
    v.charged = 0
    found = next(v.candidates(i, spec.properties[i], v.situations()))
    return v.case(spec.properties[i], found)


@pytest.mark.parametrize("prop, breaks", [
    ("assert never selects L", lambda d, ir: d.direction == "L"),
    ("assert selects FL only when all ir == none", lambda d, ir: d.direction == "FL" and any(ir)),
])
def test_a_spurious_first_candidate_gives_way_to_a_confirmed_one(tmp_path, prop, breaks):
    """The first combination the abstract search meets has LMnavi see a beam in mode Blindness:
    the mode machine leaves Blindness on any beam, so no controller makes it. A later one is real."""
    text = PAPER + prop + "\n"
    spec, (diagnostics, stats) = verified(tmp_path, text)
    first = first_candidate(spec, 2)
    assert first["mode"] == 0 and first["levels"][2] != (0,) * 7        # Blindness, a beam seen
    forced = replay(load_tables(lower(spec)), lower(spec), first, "potential")
    assert forced.mode == "Found"       # not reproduced: the pre-search verdict on it
    [d] = diagnostics
    assert d.message == "property fails: " + prop.replace("assert ", "")
    [case] = stats.counterexamples
    assert case is not first and d.notes[-1].startswith("confirmed: from power-on, ")
    last, _ = run_from_power_on(spec, case)
    assert breaks(last, [x is not None for x in case["trace"][-1]["ir"]]) and last.mode == "Found"


def test_a_counterexample_no_controller_makes_may_not_arise(tmp_path):
    spec, (diagnostics, stats) = verified(tmp_path, LEAN)
    [d] = diagnostics
    assert d.message == "property fails: never selects L"
    assert d.notes[0] == "mode Run; Avoid in Blocked, Lean in Lean" and d.notes[-2] == "selects L"
    assert d.notes[-1] == ("not reproduced by the compiled controller: the reachability analysis "
                           "over-approximates, so this situation may not arise")
    [case] = stats.counterexamples
    assert case["trace"] is None
    # and it does not arise: every reading, in every controller state reachable from power-on
    # (mode and module states are all there is to it: no counters, no events)
    controller = type("Brute", (Engine,), {"TABLES": load_tables(lower(spec))})
    readings = [{"side": [s], "dist": [a, b, c]} for s in (10, 30) for a in (10, 30, 50)
                for b in (10, 30, 50) for c in (10, 30, 50)]
    seen, frontier = {("Run", ("Clear", "Lean"))}, [()]
    while frontier:
        path = frontier.pop()
        for r in readings:
            c = controller(None, "potential")
            for x in path + (r,):
                d = c.step(x)
            assert d.direction != "L"
            key = (d.mode, tuple(d.module_states.values()))
            if key not in seen:
                seen.add(key)
                frontier.append(path + (r,))
    assert len(seen) == 4       # Run and Calm, Clear and Blocked: all met


def test_the_search_for_a_confirmed_counterexample_is_bounded(tmp_path, monkeypatch):
    from pfc.check import verify as v

    text = PAPER + "assert selects FL only when all ir == none\n"
    monkeypatch.setattr(v, "MAX_TICKS", 3)
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = diagnostics
    assert stats.ticks <= 3 + 2 and "from power-on" not in d.notes[-1]
    monkeypatch.setattr(v, "MAX_TICKS", 20_000)
    monkeypatch.setattr(v, "HUNT_SITUATION", 1)
    spec, (diagnostics, stats) = verified(tmp_path, text)
    assert stats.combinations < 6_000


def test_the_counterexample_is_the_same_whatever_the_hash_seed(tmp_path):
    path = write(tmp_path, PAPER + "assert never selects L\n")
    code = ("import sys; from pfc.lang.loader import load; from pfc.check.verify import verify; "
            "ds, stats = verify(load(sys.argv[1]).spec); "
            "print(repr([d.notes for d in ds]), repr([(c['before'], c['levels'], c['trace']) for c in stats.counterexamples]))")
    outs = set()
    for seed in ("0", "1", "2"):
        done = subprocess.run([sys.executable, "-c", code, path], capture_output=True, text=True, cwd=ROOT,
                              env={**os.environ, "PYTHONHASHSEED": seed}, timeout=120)
        assert done.returncode == 0, done.stderr
        outs.add(done.stdout)
    [out] = outs
    assert "from power-on" in out


def test_a_property_over_a_group_is_judged_by_the_groups_guards(tmp_path):
    """`never selects each front <= near` with `front` guarding F and L: the front element near
    must forbid L too. The sensor's own guards (only F) would make the property true."""
    text = MINI.replace("module Avoid", "group front = dist[1] guards F+L\n\nmodule Avoid") \
        + "\nassert never selects each front <= near\n"
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = diagnostics
    assert d.message == "property fails: never selects each front <= near"
    [case] = stats.counterexamples
    assert case["selects"] == "L"
    # with the rule over the group, L is forbidden as well and the property holds
    fixed = text.replace("always { each dist <= near: -5 }", "always { each dist <= near: -5, each front <= near: -5 }")
    assert verified(tmp_path, fixed)[1][0] == []


def test_the_revised_paper_spec_proves_its_properties_and_its_body(tmp_path):
    """specs/quadruped.pf: every property holds, nothing was left unverified, and the body
    check finds no blind zone (it runs with the checks: `pfc check --strict` is clean)."""
    from pfc.check import check_spec
    loaded = load(str(ROOT / "specs/quadruped.pf"))
    diagnostics, stats = verify(loaded.spec)
    assert diagnostics == [] and stats.counterexamples == []
    assert len(loaded.spec.properties) == 3 and stats.configurations > 0 and stats.combinations > 0
    assert check_spec(loaded.spec) == []
