"""Exhaustive checks: the paper's properties hold; broken variants fail with real counterexamples."""

import pytest

from pfc.check.verify import _Verifier, concrete_readings, replay, verify
from pfc.codegen import load_tables
from pfc.codegen.lower import lower
from pfc.lang.loader import load

from conftest import MINI, ROOT, diagnose, write

PAPER = (ROOT / "specs/quadruped.pf").read_text()


# the paper's spec and variants of it that break a property or a guard check
BROKEN = [
    ("", ""),
    ("    always { each dist <= near: VETO }\n", ""),
    ("F 8, FL 2, FR 2, L -5, R -5, BL -10, B -10, BR -10", "F 8, FL 2, FR 2, L -5, R -5, BL -10, B 9, BR -10"),
    ("-> Short when any ir == short priority 1", "-> Short when any ir == short"),
    ("dist[0] <= mid and dist[6] <= mid", "dist[0] == mid and dist[6] != far"),
]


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


def test_without_the_near_veto_the_robot_can_drive_into_an_obstacle(tmp_path):
    text = broken("    always { each dist <= near: VETO }\n", "")
    spec, (diagnostics, stats) = verified(tmp_path, text)
    [d] = diagnostics
    assert d.severity == "error" and d.message == "property fails: never selects each dist <= near"
    assert d.span.line == text.splitlines().index("assert never selects each dist <= near") + 1
    assert any(n.startswith("mode ") for n in d.notes) and any(n.startswith("F: ") for n in d.notes)
    assert d.notes[-1].startswith("confirmed: the compiled controller")
    [case] = stats.counterexamples
    check_counterexample_is_real(spec, case)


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
    [w] = [x for x in diagnose(tmp_path, text) if x[0] == "warning"]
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
    assert d.notes[-1].startswith("confirmed: the compiled controller")
    [case] = stats.counterexamples
    d = check_counterexample_is_real(spec, case, guarded_near=False)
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
    assert [(d.message, d.notes[-1:]) for d in coarse.run()] == joint and coarse.stats.per_module


@pytest.mark.parametrize("variant", BROKEN)
def test_trying_one_level_per_class_finds_what_trying_every_level_finds(tmp_path, variant):
    """The reduction of `level_choices` against the whole domain: same outcomes, same verdicts."""
    old, new = variant
    assert old in PAPER
    spec = load(write(tmp_path, PAPER.replace(old, new, 1))).spec
    reduced, full = _Verifier(spec), _Verifier(spec)
    full.choices = {}
    assert any(len(levels) < 4 for levels in reduced.choices[0])
    by = {}
    for v in (reduced, full):
        found = v.run()
        by[v] = ({kp: set(outs) for kp, outs in v.outcomes.items()}, set(v.overlaps), set(v.incomplete),
                 [(d.severity, d.message, d.span) for d in found])
    assert by[reduced] == by[full]
    assert reduced.stats.readings < full.stats.readings / 5
