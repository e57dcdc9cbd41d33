"""Exhaustive checks: the paper's properties hold; broken variants fail with real counterexamples."""

import pytest

from pfc.check.verify import concrete_readings, replay, verify
from pfc.codegen import load_tables
from pfc.codegen.lower import lower
from pfc.lang.loader import load

from conftest import MINI, ROOT, diagnose, write

PAPER = (ROOT / "specs/quadruped.pf").read_text()


def verified(tmp_path, text):
    loaded = load(write(tmp_path, text))
    assert loaded.spec is not None and not loaded.diagnostics
    return loaded.spec, verify(loaded.spec)


def test_the_paper_spec_passes_all_its_properties(tmp_path):
    spec, (diagnostics, stats) = verified(tmp_path, PAPER)
    assert diagnostics == []
    assert len(spec.properties) == 2
    # every (state, reading) pair of every module: Avoid 4 x 4^8, Compass 9, LMnavi 4 x 3^7
    assert stats.readings == 4 * 4 ** 8 + 9 + 4 * 3 ** 7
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
        .replace("guards  L  F   R", "guards" + " F" * 14)
    [(sev, _, _, msg, _)] = diagnose(tmp_path, text)
    assert sev == "warning" and msg.startswith("module `Avoid` meets 9,565,938 combinations")     # 3^14 x 2


@pytest.mark.parametrize("name", ["wheeled.pf", "hexapod.pf"])
def test_the_other_examples_pass_their_properties(name):
    loaded = load(str(ROOT / "specs" / name))
    diagnostics, stats = verify(loaded.spec)
    assert diagnostics == [] and stats.readings > 0


def test_many_modules_stop_the_search_with_a_warning_not_a_hang(tmp_path):
    import sys
    sys.path.insert(0, str(ROOT / "bench"))
    from growth import synthetic

    spec, (diagnostics, _) = verified(tmp_path, synthetic(12))
    [d] = diagnostics
    assert d.severity == "warning" and d.message.startswith("the exhaustive checks stopped after 300,000")
    assert "12 modules" in d.message
