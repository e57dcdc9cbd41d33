"""Semantic checks: each defect gets its own message at its own position; valid specs pass."""

import re

import pytest

from conftest import EXAMPLES, MINI, ROOT, diagnose, errors, write


def edit(old, new, text=MINI):
    assert old in text, old
    return text.replace(old, new, 1)


def line_of(text, needle):
    return text.splitlines().index(next(l for l in text.splitlines() if needle in l)) + 1


def test_mini_is_valid(tmp_path):
    assert diagnose(tmp_path, MINI) == []


def test_check_spec_runs_the_exhaustive_checks_unless_told_not_to(tmp_path):
    """`pfc lsp` and `pfc test` call check_spec with no options: a broken property must show."""
    from pfc.check import check_spec
    from pfc.lang.loader import load

    spec = load(write(tmp_path, MINI + "\nassert never selects F\n")).spec
    assert [d.code for d in check_spec(spec)] == ["E0504"]
    assert check_spec(spec, exhaustive=False) == []


@pytest.mark.parametrize("path", [p for p in EXAMPLES if "common" not in p.parts], ids=lambda p: p.name)
def test_example_specs_have_no_errors_or_warnings(path):
    from pfc.check import check_spec
    from pfc.lang.loader import load
    loaded = load(str(path))
    assert loaded.diagnostics == []
    assert check_spec(loaded.spec) == []


# (id, old text, new text, needle on the line, column, message, hint)
CASES = [
    ("misspelt-state", "-> Clear when", "-> Claer when", "-> Claer", 12,
     "module `Avoid` has no state `Claer`", "did you mean `Clear`?"),
    ("out-of-range-potential", "L 4, R 3", "L 14, R 3", "L 14", 9,
     "potential 14 is outside the declared range -10 .. 10", None),
    ("missing-initial", "state Clear initial {", "state Clear {", "module Avoid", 1,
     "module `Avoid` has no initial state", "mark one: `state Clear initial {`"),
    ("two-initials", "state Blocked {", "state Blocked initial {", "state Blocked", 5,
     "module `Avoid` has a second initial state `Blocked`", "`Clear` is already initial"),
    ("unknown-level", "dist[1] >= far", "dist[1] >= fra", "dist[1] >= fra", 23,
     "unknown level `fra` of distance sensor `dist`", "did you mean `far`?"),
    ("unknown-direction", "L 4, R 3", "LL 4, R 3", "LL 4", 9,
     "unknown direction `LL`", "did you mean `L`?"),
    ("incomplete-vector", "L 4, R 3, F -5, B -10", "L 4, R 3, F -5", "state Blocked", 5,
     "state `Blocked` gives no value for B", "give each direction a value, or add `else N`"),
    ("unknown-constant", "F GO,", "F G0,", "F G0", 11, "unknown constant `G0`", "did you mean `GO`?"),
    ("unknown-sensor-in-guard", "dist[1] <= near", "dst[1] <= near", "dst[1]", 25,
     "unknown sensor or group `dst`", "did you mean `dist`?"),
    ("index-out-of-range", "dist[1] <= near", "dist[3] <= near", "dist[3]", 25,
     "index [3] is out of range: `dist` has elements 0 .. 2", None),
    ("many-elements-without-quantifier", "dist[1] <= near", "dist <= near", "-> Blocked", 25,
     "`dist` has 3 elements: compare one element, or say `any`, `all` or `no`", "e.g. `any dist <= near`"),
    ("unknown-command", "F Forward", "F Froward", "F Froward", 5,
     "unknown command `Froward`", "did you mean `Forward`?"),
    ("table-misses-direction", "    fixed B Back\n", "", "table {", 1,
     "the table maps no command for B", "give each direction a row, or a `fixed` mapping"),
    ("shift-misses-class", "shift rightward 1, equal 0, leftward -1", "shift rightward 1, equal 0",
     "shift rightward", 11, "the table's `shift` says nothing for stride class `leftward`",
     "add `leftward 0` if it keeps the row"),
    ("stride-class-gap", "equal 0,", "equal 1,", "rightward ..", 9,
     "no stride class holds the difference 0", "left - right lies in -3 .. 3: the classes must cover it all"),
    ("stride-class-overlap", "leftward 1 ..", "leftward 0 ..", "leftward 0", 9,
     "stride classes `equal` and `leftward` both hold the difference 0", None),
    ("unordered-thresholds", "near < 20, mid < 40", "near < 40, mid < 20", "levels", 25,
     "level thresholds must increase: 20 after 40", None),
    ("mode-unknown-module", "on Avoid", "on Avoid, Compas", "on Avoid, Compas", 5,
     "mode `Run` switches on unknown module `Compas`", None),
    ("mode-unknown-event", "    on Avoid\n", "    on Avoid\n    -> Run on goal\n", "-> Run on goal", 15,
     "no module emits the event `goal`", "modules emit no events; the mission emits leg and complete"),
    ("guard-reads-unused-sensor", "dist[1] >= far", "heading >= far", "heading >= far", 23,
     "`heading` reads sensor `heading`, which this module does not use", "add it to `uses`, or read only dist"),
    ("only-to-violated", "    }\n}\n\nmode", "    }\n    assert Blocked only -> Blocked\n}\n\nmode",
     "-> Clear when dist[1] >= far", 12,
     "state `Blocked` goes to `Clear`, but the module asserts `Blocked` only -> Blocked", None),
    ("duplicate-state", "state Blocked {", "state Clear {", "state Clear {", 5,
     "state `Clear` is declared twice in module `Avoid`", None),
    # the body and the sensors' mounting points
    ("unknown-body-entry", "        track 16\n", "        trak 16\n", "trak 16", 9,
     "unknown body entry `trak`", "did you mean `track`?"),
    ("body-entry-missing", "        travel 0.5\n", "", "    body {", 5,
     "the body gives no `travel`", "width and length are the footprint, track the distance between the left and "
     "right feet, travel the cm one stride level moves its side in one period"),
    ("body-entry-not-positive", "width 20", "width 0", "width 0", 9,
     "the body's width must lie in 0 .. 1000 cm, not 0", None),
    ("mount-off-the-body", "    guards  L  F   R", "    from (0, 5) (12.5, 0) (0, -5)\n    guards  L  F   R",
     "from (0, 5)", 5, "`dist[1]` sits at (12.5, 0), off the 20 x 20 cm body", "x runs -10 .. 10 (forward), y -10 .. 10 (left)"),
    ("mounts-miscounted", "    guards  L  F   R", "    from (0, 5) (5, 0)\n    guards  L  F   R",
     "from (0, 5)", 5, "sensor `dist` has 3 elements but 2 `from` points", None),
    ("guard-twice", "guards  L  F   R", "guards  L  F+F   R", "guards", 5,
     "`dist[1]` guards `F+F`: a direction twice", None),
    ("group-guards-miscounted", "module Avoid", "group sides = dist[0..1] guards L\n\nmodule Avoid",
     "group sides", 26, "group `sides` selects 2 elements but gives 1 guarded directions", None),
    ("conditional-entry-unknown-level", "L 4, R 3,", "L 4, R 3, F -5 when dist[1] <= nera,", "nera", 29,
     "unknown level `nera` of distance sensor `dist`", "did you mean `near`?"),
    ("bearing-of-a-distance-sensor", "-> Clear when dist[1] >= far", "-> Clear when bearing(dist) == F",
     "bearing(dist)", 23, "bearing(dist) in a guard is the landmark's direction or the mission leg's: it needs "
     "landmark receivers or the mission's compass",
     "a guard can test `bearing(ir)` for receivers, or `bearing(C)` for the compass the `mission` names"),
]


# the errors a defect brings with it, worked out by hand from the edit: (needle, column, message, hint)
CONSEQUENCES = {
    "unknown-direction": [("state Blocked {", 5, "state `Blocked` gives no value for L",
                           "give each direction a value, or add `else N`")],        # LL is not L
    "stride-class-gap": [("leftward 1 ..", 9, "stride classes `equal` and `leftward` both hold the difference 1",
                          None)],                                                   # equal is now 1
    "guard-reads-unused-sensor": [("heading >= far", 23, "`heading` is a compass: it has no levels to compare",
                                   "compare distance sensors and landmark receivers; a compass feeds `bearing()`")],
    "duplicate-state": [("-> Blocked when", 12, "module `Avoid` has no state `Blocked`", None)],   # renamed away
    "unknown-body-entry": [("    body {", 5, "the body gives no `track`",
                            "width and length are the footprint, track the distance between the left and "
                            "right feet, travel the cm one stride level moves its side in one period")],
}


@pytest.mark.parametrize("case", CASES, ids=lambda c: c[0])
def test_defect_is_reported_at_its_position(tmp_path, case):
    _, old, new, needle, col, message, hint = case
    text = edit(old, new)
    if case[0] == "guard-reads-unused-sensor":
        text = edit("sensor dist: distance[3] cm {", "sensor heading: compass deg\nsensor dist: distance[3] cm {", text)
    got = [(line, c, msg, h) for _, line, c, msg, h in errors(tmp_path, text)]
    expected = [(line_of(text, needle), col, message, hint)] + \
        [(line_of(text, n), c, m, h) for n, c, m, h in CONSEQUENCES.get(case[0], [])]
    assert sorted(got, key=str) == sorted(expected, key=str), got      # that error, said once, and no other


def test_a_robot_without_a_body_is_warned_about(tmp_path):
    text = MINI[:MINI.index("    body {")] + MINI[MINI.index("    command Forward"):]
    [(sev, line, col, msg, hint)] = diagnose(tmp_path, text)
    assert (sev, line, col) == ("warning", line_of(text, "robot mini"), 1)
    assert msg == "the robot declares no `body`: pfc takes it to be 23 x 30 cm with every sensor at its centre"


def test_a_receiver_names_one_direction(tmp_path):
    text = edit("sensor dist: distance[3] cm {", "sensor ir: landmark[2] { at 10 -10 guards F+L R }\nsensor dist: distance[3] cm {")
    got = [(msg, line) for _, line, _, msg, _ in errors(tmp_path, text)]
    assert got == [("receiver `ir[0]` guards F+L: a receiver names one direction, the one its landmark lies in",
                    line_of(text, "sensor ir"))], got


def test_a_broken_group_is_reported_once_at_the_group(tmp_path):
    text = edit("module Avoid", "group front = dist[0..1]\ngroup inner = front[0]\n\nmodule Avoid")
    text = edit("dist[1] <= near", "any inner <= near", text)
    [(_, line, col, msg, _)] = errors(tmp_path, text)
    assert (line, col, msg) == (line_of(text, "group inner"), 15, "`front` is a group; a group selects from a sensor")


def test_indices_are_checked_at_the_group_and_at_each_use_once(tmp_path):
    text = edit("module Avoid", "group front = dist[0..5]\ngroup two = dist[0..1]\n\nmodule Avoid")
    text = edit("dist[1] <= near", "two[2] <= near", text)
    assert [(line, col, msg) for _, line, col, msg, _ in errors(tmp_path, text)] == [
        (line_of(text, "group front"), 15, "index [0..5] is out of range: `dist` has elements 0 .. 2"),
        (line_of(text, "two[2]"), 25, "index [2] is out of range: `two` has elements 0 .. 1")]


def test_compass_compared_with_a_level(tmp_path):
    text = edit("sensor dist: distance[3] cm {", "sensor heading: compass deg\nsensor dist: distance[3] cm {")
    text = edit("module Avoid uses dist {", "module Avoid uses dist, heading {", text)
    text = edit("dist[1] >= far", "heading >= far", text)
    [(_, line, col, msg, hint)] = errors(tmp_path, text)
    assert (line, col) == (line_of(text, "heading >= far"), 23)
    assert msg == "`heading` is a compass: it has no levels to compare"
    assert hint == "compare distance sensors and landmark receivers; a compass feeds `bearing()`"


def test_subsumption_must_name_every_module(tmp_path):
    text = edit("arbiter potential", "arbiter subsumption\nsubsumption {\n    Avoid\n    Avoid\n}")
    got = [(line, msg) for _, line, _, msg, _ in errors(tmp_path, text)]
    assert got == [(line_of(text, "subsumption {") + 2, "module `Avoid` is listed twice in the subsumption list")], got
    text = edit("arbiter potential", "arbiter subsumption")
    assert [m for *_, m, _ in errors(tmp_path, text)] == [
        "`arbiter subsumption` needs a `subsumption { ... }` priority list"]


def test_all_semantic_errors_come_out_in_one_run(tmp_path):
    text = edit("-> Clear when", "-> Claer when")
    text = edit("L 4, R 3", "L 14, R 3", text)
    text = edit("F Forward", "F Froward", text)
    got = [(line, msg) for _, line, _, msg, _ in errors(tmp_path, text)]
    # one error for each edit, each at its own line, in source order
    assert got == [(line_of(text, "L 14, R 3"), "potential 14 is outside the declared range -10 .. 10"),
                   (line_of(text, "-> Claer when"), "module `Avoid` has no state `Claer`"),
                   (line_of(text, "F Froward"), "unknown command `Froward`")], got


def test_warning_for_a_module_no_mode_switches_on(tmp_path):
    text = edit("mode Run initial {", "module Idle uses dist { else 0 }\n\nmode Run initial {")
    [(sev, line, col, msg, _)] = diagnose(tmp_path, text)
    assert (sev, msg) == ("warning", "no event mode switches on module `Idle`")
    assert line == line_of(text, "module Idle")


def test_missing_robot_and_table(tmp_path):
    got = [m for *_, m, _ in errors(tmp_path, "const A = 1\n")]
    assert got == ["the spec declares no `robot`", "the spec has no decision `table`"]


# ---------------------------------------------------------------- imports


def test_import_merges_definitions(tmp_path):
    shared, rest = MINI.split("module Avoid", 1)
    write(tmp_path, shared, "lib/frame.pf")
    assert diagnose(tmp_path, 'import "lib/frame.pf"\n\nmodule Avoid' + rest) == []


def test_import_of_a_missing_file(tmp_path):
    [(_, line, col, msg, _)] = errors(tmp_path, 'const A = 1\nimport "nope.pf"\n')
    assert (line, col) == (2, 1) and msg == f"cannot import {tmp_path}/nope.pf: no such file"


def test_import_cycle(tmp_path):
    write(tmp_path, 'import "spec.pf"\n', "other.pf")
    got = errors(tmp_path, 'import "other.pf"\n' + MINI)
    [(_, line, col, m, _)] = got
    assert m == f"import cycle: {tmp_path}/spec.pf -> {tmp_path}/other.pf -> {tmp_path}/spec.pf", got


def test_name_declared_in_two_files(tmp_path):
    write(tmp_path, "const GO = 5\n", "consts.pf")
    [(_, line, _, msg, hint)] = errors(tmp_path, 'import "consts.pf"\n' + MINI)
    assert (line, msg) == (1, "`GO` is declared twice")     # in consts.pf
    assert hint == f"the first is at {tmp_path}/spec.pf:2"


# ---------------------------------------------------------------- graph checks (networkx)

EXTRA_STATES = """    state Lost {
        else 0
        -> Found when dist[1] <= near
    }
    state Found {
        else 0
        -> Lost when dist[1] >= far
    }
"""


def with_states(extra, blocked_exit="-> Clear when dist[1] >= far"):
    text = edit("        " + "-> Clear when dist[1] >= far\n    }\n", "        " + blocked_exit + "\n    }\n" + extra)
    return text


def test_unreachable_state(tmp_path):
    text = edit("    state Blocked {", "    state Spare {\n        else 0\n        -> Clear when true\n    }\n    state Blocked {")
    [(sev, line, col, msg, hint)] = diagnose(tmp_path, text)
    assert (sev, line, col) == ("error", line_of(text, "state Spare"), 5)
    assert msg == "state `Spare` of module `Avoid` can never be reached from `Clear`"


def test_trap_of_two_states(tmp_path):
    text = with_states(EXTRA_STATES, "-> Lost when dist[0] <= near")
    got = diagnose(tmp_path, text)
    assert [(d[1], d[3]) for d in got] == [
        (line_of(text, "state Lost"), "states `Lost`, `Found` of module `Avoid` form a trap with no way back to `Clear`")]


def test_dead_state_and_final_exemption(tmp_path):
    dead = "    state Halt {\n        else -1\n    }\n"
    text = with_states(dead, "-> Halt when dist[0] <= near")
    [(_, line, _, msg, hint)] = diagnose(tmp_path, text)
    assert (line, msg) == (line_of(text, "state Halt"), "state `Halt` of module `Avoid` has no way back to `Clear`")
    assert hint == "add a transition out, or mark it `final` if the robot is meant to stay"
    assert diagnose(tmp_path, text.replace("state Halt {", "state Halt final {")) == []


@pytest.mark.parametrize("ghost_first", [True, False])
def test_an_unreachable_dead_end_does_not_hide_a_trap(tmp_path, ghost_first):
    """Both are sinks of the graph of components, visited in some order: the unreachable one is
    reported unreachable and passed over, and the trap after or before it is still reported (a
    `continue` turned `break` survived mutation testing)."""
    ghost = "    state Ghost {\n        else 0\n    }\n"
    halt = "    state Halt {\n        else -1\n    }\n"
    text = with_states(ghost + halt if ghost_first else halt + ghost, "-> Halt when dist[0] <= near")
    got = sorted((d[1], d[3]) for d in diagnose(tmp_path, text))
    assert got == sorted([(line_of(text, "state Ghost"), "state `Ghost` of module `Avoid` can never be reached from `Clear`"),
                          (line_of(text, "state Halt"), "state `Halt` of module `Avoid` has no way back to `Clear`")])


@pytest.mark.parametrize("final_first", [True, False])
def test_a_final_dead_end_does_not_hide_a_trap(tmp_path, final_first):
    """A `final` sink is passed over, and a trap beside it still reported, whichever of the two
    the graph of components gives first (another `continue` turned `break` survived)."""
    done = "    state Done final {\n        else -1\n    }\n"
    halt = "    state Halt {\n        else -1\n    }\n"
    exits = ["-> Done when dist[2] <= near", "-> Halt when dist[0] <= near"]
    text = with_states(done + halt if final_first else halt + done,
                       "\n        ".join(exits if final_first else exits[::-1]))
    got = [(d[1], d[3]) for d in diagnose(tmp_path, text)]
    assert got == [(line_of(text, "state Halt"), "state `Halt` of module `Avoid` has no way back to `Clear`")]


def test_one_final_state_exempts_the_whole_trap_it_is_in(tmp_path):
    """Issue 19: `any(final)` turned into `all(final)` survived: every trap tested had one state."""
    text = with_states(EXTRA_STATES, "-> Lost when dist[0] <= near")
    assert diagnose(tmp_path, text.replace("state Found {", "state Found final {")) == []
    assert diagnose(tmp_path, text.replace("state Lost {", "state Lost final {")) == []


def test_mode_machine_trap(tmp_path):
    text = edit("mode Run initial {\n    on Avoid\n}",
                "mode Run initial {\n    on Avoid\n    -> Rest when dist[1] <= near\n}\nmode Rest {\n    on Avoid\n}")
    [(_, line, _, msg, _)] = diagnose(tmp_path, text)
    assert (line, msg) == (line_of(text, "mode Rest"), "mode `Rest` of the event modes has no way back to `Run`")
    text = edit("mode Rest {", "mode Rest final {", text)
    assert diagnose(tmp_path, text) == []


@pytest.mark.parametrize("old, new, message", [
    ("potential -10 .. 10", "potential 10 .. -10", "potential range 10 .. -10 must include negative and positive values"),
    ("stride 1 .. 4 start 2 2", "stride 4 .. 1 start 2 2", "stride levels 4 .. 1 are empty"),
    ("stride 1 .. 4 start 2 2", "stride 1 .. 4 start 2 9", "the start right stride 9 is outside 1 .. 4"),
    ("period 100 ms", "period 0 ms", "the control period must be positive, not 0"),
    ("directions { F 0, L 90, B 180, R 270 }", "directions { F 10, L 90, B 180, R 270 }",
     "no direction has angle 0 (the front)"),
    ("at     90  0 -90", "at     90  0", "sensor `dist` has 3 elements but 2 `at` angles"),
    ("at     90  0 -90", "at     90  0 -900", "mounting angle -900 of `dist` is outside -359 .. 359"),
    ("levels { near < 20, mid < 40, far }", "levels { far }", "distance sensor `dist` needs at least 2 levels"),
])
def test_a_robot_or_sensor_entry_error_points_at_the_entry(tmp_path, old, new, message):
    text = MINI.replace(old, new)
    [(sev, line, col, msg, _)] = [d for d in diagnose(tmp_path, text) if d[3] == message]
    assert (sev, line, col) == ("error", text.splitlines().index("    " + new) + 1, 5)


def test_an_import_path_with_a_nul_byte_is_a_diagnostic(tmp_path):
    """Found by bench/fuzz (seed 777): open() raised ValueError on the NUL."""
    [(sev, line, col, msg, _)] = diagnose(tmp_path, 'import "common/\x00frame.pf"\n' + MINI)
    assert (sev, line, col) == ("error", 1, 1)
    assert msg.startswith("cannot import ") and msg.endswith("common/\\x00frame.pf: cannot read: the name holds a NUL byte")


@pytest.mark.parametrize("resolution, message", [
    ("stride", "unknown constant `stride`"),
    ("0", "a resolution of 0 degrees is outside 1 .. 180"),
    ("-45", "a resolution of -45 degrees is outside 1 .. 180"),
])
def test_a_compass_resolution_is_checked(tmp_path, resolution, message):
    """Found by bench/fuzz (seed 1213): `resolution stride` passed the checks and crashed lowering."""
    paper = (ROOT / "specs/quadruped.pf").read_text()
    assert "{ resolution 45 }" in paper
    text = paper.replace("{ resolution 45 }", "{ resolution " + resolution + " }")
    [(sev, line, col, msg, _)] = [d for d in diagnose(tmp_path, text) if d[0] == "error"]
    assert msg == message and line == text.splitlines().index(
        next(x for x in text.splitlines() if "resolution " + resolution in x)) + 1


def test_stop_is_reserved_so_the_fail_safe_always_stops(tmp_path):
    """Issue 13: `command Stop { gait crawl forward, ... }` passed, and the watchdog's Stop walked."""
    text = edit("    command Back {", "    command Stop { gait crawl forward, left +1, right +1 }\n    command Back {")
    [(sev, line, col, msg, hint)] = [d for d in diagnose(tmp_path, text) if d[0] == "error"]
    assert (line, col) == (line_of(text, "command Stop"), 5)
    assert msg == "`Stop` is the built-in fail-safe command: it stands the robot still, and a spec cannot declare it"
    # however a table uses it, the compiled Stop stands still and keeps the strides
    from pfc.codegen.lower import lower
    from pfc.lang.loader import load
    low = lower(load(write(tmp_path, MINI.replace("fixed B Back", "fixed B Stop"))).spec)
    assert low.gaits[low.stop_command] == ("stop", None, 0) and low.effects[low.stop_command] == ()


# issue 16: one misspelt name in `uses` is one error, not one per read of the sensor
def test_a_misspelt_sensor_in_uses_is_one_error(tmp_path):
    quadruped = (ROOT / "specs/quadruped.pf").read_text(encoding="utf-8")
    for text in (edit("module Avoid uses dist", "module Avoid uses dsit"),
                 quadruped.replace("module Avoid uses dist", "module Avoid uses dsit")):
        found = errors(tmp_path, text)
        assert [(msg, hint) for *_, msg, hint in found] == [
            ("module `Avoid` uses unknown sensor `dsit`", "did you mean `dist`?")]


def test_reads_of_unused_sensors_are_still_reported_when_uses_is_right(tmp_path):
    text = edit("module Avoid uses dist", "sensor rear: distance[1] cm { at 180 guards B levels { near < 20, far } }\n\n"
                "module Avoid uses dist")
    text = edit("-> Clear when dist[1] >= far", "-> Clear when rear[0] >= far", text)
    assert [msg for *_, msg, _ in errors(tmp_path, text)] == [
        "`rear` reads sensor `rear`, which this module does not use"]


# issue 16: codes in the rendering, colour on a terminal only
def _diagnostic():
    from pfc.diagnostics import ERROR, Diagnostic
    from pfc.model import Span
    return Diagnostic(ERROR, "unknown sensor `dsit`", Span("a.pf", 1, 19, 1, 23), "did you mean `dist`?", code="E0203")


def test_the_code_is_shown_like_rustc_and_colour_off_is_plain():
    d = _diagnostic()
    plain = d.render("module Avoid uses dsit {")
    assert plain == ("a.pf:1:19: error[E0203]: unknown sensor `dsit`\n"
                     "  module Avoid uses dsit {\n"
                     "                    ^~~~\n"
                     "  hint: did you mean `dist`?")
    assert "\x1b" not in plain and d.render("module Avoid uses dsit {", color=False) == plain
    import dataclasses
    assert dataclasses.replace(d, code=None).render("x").splitlines()[0] == "a.pf:1:19: error: unknown sensor `dsit`"


def test_colour_marks_severity_caret_and_hint():
    from pfc.diagnostics import WARNING, render_all
    d = _diagnostic()
    lines = render_all([d], {"a.pf": "module Avoid uses dsit {"}, color=True).splitlines()
    assert lines[0] == "\x1b[1ma.pf:1:19:\x1b[0m \x1b[1;31merror[E0203]\x1b[0m: unknown sensor `dsit`"
    assert lines[2] == "  " + " " * 18 + "\x1b[1;31m^~~~\x1b[0m"
    assert lines[3] == "  \x1b[1;36mhint:\x1b[0m did you mean `dist`?"
    import dataclasses
    warning = dataclasses.replace(d, severity=WARNING).render("x", color=True)
    assert "\x1b[1;33mwarning[E0203]\x1b[0m" in warning
    assert re.sub("\x1b\\[[0-9;]*m", "", "\n".join(lines)) == d.render("module Avoid uses dsit {")


class _Stream:
    def __init__(self, tty):
        self.tty = tty

    def isatty(self):
        return self.tty


@pytest.mark.parametrize("tty, env, expected", [
    (True, {}, True), (False, {}, False), (True, {"NO_COLOR": "1"}, False), (True, {"NO_COLOR": "0"}, False),
    (True, {"TERM": "dumb"}, False), (True, {"TERM": "xterm-256color"}, True)])
def test_colour_only_on_a_terminal_without_no_color(tty, env, expected):
    from pfc.diagnostics import use_color
    assert use_color(_Stream(tty), env) is expected


def test_summaries_count_in_words(tmp_path):
    from conftest import run_pfc
    one = run_pfc("check", write(tmp_path, edit("L 4,", "L 40,")))
    two = run_pfc("check", write(tmp_path, edit("L 4,", "L 40,", edit("F GO,", "F 60,")), "two.pf"))
    assert one.stderr.splitlines()[-1].endswith(": 1 error, 0 warnings")
    assert two.stderr.splitlines()[-1].endswith(": 2 errors, 0 warnings")
    assert "\x1b" not in one.stderr          # not a terminal: no colour


def test_misspelt_names_are_pointed_at_where_they_are_written(tmp_path):
    """The error once pointed at the transition's `->` or at the `mission {` line."""
    quadruped = (ROOT / "specs/quadruped.pf").read_text(encoding="utf-8")
    text = quadruped.replace("    -> Arrival on goal\n", "    -> Arrival on gaol\n", 1)
    line = line_of(text, "-> Arrival on gaol")
    [(_, at, col, msg, hint)] = errors(tmp_path, text)
    assert (at, col, msg) == (line, text.splitlines()[line - 1].index("gaol") + 1, "no module emits the event `gaol`")
    assert hint == "did you mean `goal`?"
    text = quadruped.replace("    advance on goal\n", "    advance on gaol\n")
    assert [(at, col, msg) for _, at, col, msg, _ in errors(tmp_path, text)] == [
        (line_of(text, "advance on gaol"), 16, "the mission advances on `gaol`, which no module emits")]
    text = quadruped.replace("    compass heading\n", "    compass haeding\n")
    assert (line_of(text, "compass haeding"), 13, "unknown sensor `haeding` in the mission") in \
        [(at, col, msg) for _, at, col, msg, _ in errors(tmp_path, text)]
    text = quadruped.replace("module Avoid uses dist {", "module Avoid uses dsit {")
    [(_, at, col, *_)] = errors(tmp_path, text)
    assert (at, col) == (line_of(text, "module Avoid uses dsit"), 19)
