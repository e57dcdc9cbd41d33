"""The compiled controller against the paper: Table 1, hand-computed scenarios for both
arbiters, modes and mission legs, and a differential test against an independent reference
over 10,000 random reading sequences, run where neither pfc nor lark exists.

The controller here is the paper's spec as first written (tests/specs/quadruped_before.pf,
which tests/reference_quadruped.py implements by hand): the engine and the code generator
are what is tested, on a spec whose every potential the reference knows. The revised
specs/quadruped.pf is tested in the simulator (test_sim, test_physics) and below for the
interface DESIGN.md fixes."""

import json
import random
import subprocess
import sys

import pytest

from conftest import ROOT
from reference_quadruped import Reference


def _compiled(path, name):
    """The spec at `path` compiled into package `name` in a fresh folder, and that folder."""
    import tempfile
    from pfc.codegen import render, write_package
    from pfc.lang.loader import load
    loaded = load(str(path))
    folder = tempfile.mkdtemp(prefix="pfc-runtime-")
    write_package(render(loaded.spec, loaded.sources, name), f"{folder}/{name}")
    sys.path.insert(0, folder)
    return folder


BEFORE = _compiled(ROOT / "tests/specs/quadruped_before.pf", "paper_before")
from paper_before import Controller  # noqa: E402

MISSION = {"route": [1, 2], "bearings": {"1-2": 0}}
FAR = [100] * 8
NOTHING = [None] * 7


def reading(dist=FAR, heading=0, ir=NOTHING):
    return {"dist": list(dist), "heading": heading, "ir": list(ir)}


def test_first_decision_goes_forward_in_blindness():
    d = Controller(MISSION).step(reading())
    assert (d.direction, d.behavior, d.mode) == ("F", "GoForward", "Blindness")
    assert d.strides == (5, 5)
    assert list(d.potentials) == ["F", "FL", "L", "BL", "B", "BR", "R", "FR"]
    assert d.potentials == {"F": 16, "FL": 8, "L": 0, "BL": -10, "B": -10, "BR": -10, "R": 0, "FR": 8}
    assert json.loads(json.dumps(d.to_dict()))["behavior"] == "GoForward"


# Table 1 written out: for each direction, the command under each stride class
# (right much larger, right slightly, equal, left slightly, left much larger).
TABLE_1 = {
    "F": ["LeftTurn", "GoHold", "GoForward", "GoHold", "RightTurn"],
    "FL": ["LeftRotate", "LeftRotate", "LeftTurn", "GoHold", "GoForward"],
    "L": ["LeftRotate", "LeftRotate", "LeftRotate", "LeftRotate", "LeftTurn"],   # clamped below
    "FR": ["GoForward", "GoHold", "RightTurn", "RightRotate", "RightRotate"],
    "R": ["RightTurn", "RightRotate", "RightRotate", "RightRotate", "RightRotate"],  # clamped above
    "BL": ["LeftRotate"] * 5, "BR": ["RightRotate"] * 5, "B": ["GoBack"] * 5,
}
STRIDES = [(2, 8), (4, 5), (5, 5), (6, 5), (9, 3)]     # one (left, right) pair per class
PEAK_HEADING = {"F": 0, "FL": 45, "L": 90, "FR": 315, "R": 270}   # facing 45 east of the target: it lies FL


@pytest.mark.parametrize("direction", ["F", "FL", "L", "FR", "R"])
@pytest.mark.parametrize("k", range(5), ids=["right-much", "right-slightly", "equal", "left-slightly", "left-much"])
def test_every_row_of_table_1_under_every_stride_class(direction, k):
    ctl = Controller({"route": [1, 2], "bearings": {"1-2": 0}})
    ctl.strides = list(STRIDES[k])
    dist = [100] * 8
    if direction != "F":
        dist[3] = 20        # F near: the compass alone would pull ahead
    d = ctl.step(reading(dist, heading=PEAK_HEADING[direction]))
    assert d.direction == direction, d.potentials
    assert d.strides == STRIDES[k]
    assert d.behavior == TABLE_1[direction][k]


def test_the_compiled_table_matches_table_1_for_all_eight_directions():
    from paper_before import tables
    for i, direction in enumerate(tables.DIRECTIONS):
        assert [tables.COMMANDS[c] for c in tables.DECIDE[i]] == TABLE_1[direction], direction


def test_paper_example_front_with_right_stride_much_larger_is_left_turn():
    ctl = Controller(MISSION)
    ctl.strides = [2, 9]
    d = ctl.step(reading())
    assert (d.direction, d.behavior) == ("F", "LeftTurn")
    assert tuple(ctl.strides) == (1, 9)       # LeftTurn shrinks the left stride


def test_rear_directions_ignore_the_strides():
    ctl = Controller(MISSION)
    ctl.strides = [9, 2]
    d = ctl.step(reading([10] * 8))            # everything in danger: Urgent, but B is vetoed too
    assert d.module_states["Avoid"] == "Urgent" and d.behavior == "Stop" and d.direction is None
    ctl = Controller(MISSION)
    ctl.strides = [9, 2]
    d = ctl.step(reading([10, 10, 10, 10, 10, 10, 10, 100]))   # the back is free: go back
    assert (d.direction, d.behavior) == ("B", "GoBack")


def test_section_2_2_obstacle_ahead_landmark_to_the_left():
    """PF weighs both modules and turns towards the landmark; subsumption lets Avoid alone
    decide, and Avoid has no idea where the landmark is (paper sec. 2.2)."""
    dist = [100, 100, 100, 20, 100, 100, 100, 100]
    ir = [None] * 6 + [{"beam": "wide", "id": 2}]              # the leftmost receiver sees it
    pf = Controller(MISSION, "potential").step(reading(dist, 0, ir))
    assert pf.mode == "Found" and pf.module_states["LMnavi"] == "Wide"
    # F = Avoid(-5) ⊕ LM(0) = -5; FL = 3 ⊕ 3 = 6; L = 0 ⊕ 10 = 10; FR = 3 ⊕ 0 = 3
    assert pf.potentials == {"F": -5, "FL": 6, "L": 10, "BL": -10, "B": -10, "BR": -10, "R": 0, "FR": 3}
    assert (pf.direction, pf.behavior) == ("L", "LeftRotate")
    sa = Controller(MISSION, "subsumption").step(reading(dist, 0, ir))
    assert sa.decider == "Avoid"
    assert sa.potentials == {"F": -5, "FL": 3, "L": 0, "BL": -10, "B": -10, "BR": -10, "R": 0, "FR": 3}
    assert (sa.direction, sa.behavior) == ("FL", "LeftTurn")     # FL/FR tie: FL is declared first
    # with the landmark on the right, subsumption still turns left: the fixed-priority problem
    ir_right = [{"beam": "wide", "id": 2}] + [None] * 6
    assert Controller(MISSION, "potential").step(reading(dist, 0, ir_right)).direction == "R"
    assert Controller(MISSION, "subsumption").step(reading(dist, 0, ir_right)).direction == "FL"


def test_only_the_legs_landmark_counts():
    ir = [{"beam": "short", "id": 7}] * 7
    d = Controller(MISSION).step(reading(ir=ir))
    assert d.mode == "Blindness" and d.module_states["LMnavi"] == "None"


def under(landmark):
    return [None, None, {"beam": "short", "id": landmark}, {"beam": "short", "id": landmark},
            {"beam": "short", "id": landmark}, None, None]


def test_modes_and_mission_legs_over_a_scripted_run():
    ctl = Controller({"route": [1, 2, 3], "bearings": {"1-2": 0, "2-3": 90}})
    wide2 = [None, None, None, {"beam": "wide", "id": 2}, None, None, None]
    script = [
        (reading(), "Blindness", "None", "GoForward", []),
        (reading(ir=wide2), "Found", "Wide", "GoForward", []),
        (reading(ir=under(2)), "Found", "Goal", "Stop", []),
        (reading(ir=under(2)), "Found", "Goal", "Stop", ["goal", "leg"]),   # held 2 ticks: the ID
        # goal then leg: through Arrival back to Blindness; landmark 2 is ignored from now on
        (reading(ir=under(2)), "Blindness", "Short", "RightRotate", []),     # leg 2-3 bears 90: right
        (reading(heading=0), "Blindness", "None", "RightRotate", []),
        (reading(ir=under(3)), "Found", "Short", "GoForward", []),
        (reading(ir=under(3)), "Found", "Goal", "Stop", []),
        (reading(ir=under(3)), "Found", "Goal", "Stop", ["goal", "complete"]),
        (reading(), "Arrival", "Short", "Stop", []),                          # mission done: stopped
        (reading(), "Arrival", "None", "Stop", []),
    ]
    for i, (r, mode, lm, behavior, events) in enumerate(script):
        d = ctl.step(r)
        got = (d.mode, d.module_states["LMnavi"], d.behavior, [e["event"] for e in d.events])
        assert got == (mode, lm, behavior, events), f"tick {i + 1}: {got}"
    assert d.direction is None


def test_goal_event_carries_the_landmark_id():
    ctl = Controller({"route": [1, 2]})
    states = [ctl.step(reading(ir=under(2))).module_states["LMnavi"] for _ in range(2)]
    assert states == ["Short", "Goal"]
    d = ctl.step(reading(ir=under(2)))
    assert d.events[0] == {"event": "goal", "source": "LMnavi", "id": 2}
    assert d.events[1] == {"event": "complete", "source": "mission", "id": 2}


@pytest.mark.parametrize("bad, message", [
    ({"dist": FAR, "heading": 0}, "no reading for sensor `ir`"),
    ({"dist": FAR[:7], "heading": 0, "ir": NOTHING}, "`dist` must be a list of 8 distances"),
    ({"dist": [float("nan")] * 8, "heading": 0, "ir": NOTHING}, "`dist` has a reading that is not a distance in cm: nan"),
    # no distance reads as far by accident: infinity, a float that overflowed, a negative fault code
    ({"dist": [float("inf")] + FAR[1:], "heading": 0, "ir": NOTHING}, "`dist` has a reading that is not a distance in cm: inf"),
    ({"dist": [1e999] + FAR[1:], "heading": 0, "ir": NOTHING}, "`dist` has a reading that is not a distance in cm: inf"),
    ({"dist": FAR[:7] + [-1], "heading": 0, "ir": NOTHING}, "`dist` has a reading that is not a distance in cm: -1"),
    ({"dist": FAR[:7] + [-0.5], "heading": 0, "ir": NOTHING}, "`dist` has a reading that is not a distance in cm: -0.5"),
    # falsy entries are not "nothing received": only None is
    ({"dist": FAR, "heading": 0, "ir": [0] + NOTHING[1:]}, "`ir` readings are None, {"),
    ({"dist": FAR, "heading": 0, "ir": [{}] + NOTHING[1:]}, "`ir` readings are None, {"),
    ({"dist": FAR, "heading": 0, "ir": [False] + NOTHING[1:]}, "`ir` readings are None, {"),
    ({"dist": FAR, "heading": None, "ir": NOTHING}, "`heading` must be a compass bearing in degrees, not None"),
    ({"dist": FAR, "heading": 0, "ir": [{"beam": "x", "id": 1}] + NOTHING[1:]}, "`ir` readings are None, {"),
    # several landmarks heard by one receiver: every entry is checked, not only the leg's
    ({"dist": FAR, "heading": 0, "ir": [[{"beam": "wide", "id": 2}, {"beam": "x", "id": 1}]] + NOTHING[1:]},
     "`ir` readings are None, {"),
])
def test_bad_readings_raise_before_any_state_changes(bad, message):
    ctl = Controller(MISSION)
    with pytest.raises(ValueError) as e:
        ctl.step(bad)
    assert str(e.value).startswith(message)
    assert ctl.tick == 0 and ctl.step(reading()).tick == 1


@pytest.mark.parametrize("heading", [10 ** 9, -10 ** 9, 10 ** 9 + 1, -10 ** 9 - 1, 1e9, -1e9, 1.5e9, -1e12])
def test_a_compass_reading_of_a_billion_degrees_either_way_is_refused(heading):
    """No robot's bearing is that large (tick.LARGEST): an integer at the bound is refused on
    both sides, as a float there would be."""
    with pytest.raises(ValueError) as e:
        Controller(MISSION).step(reading(heading=heading))
    assert str(e.value) == f"`heading` must be a compass bearing in degrees, not {heading}"
    assert Controller(MISSION).step(reading(heading=10 ** 9 - 1)).tick == 1


@pytest.mark.parametrize("length", [39, 40, 41, 60])
def test_a_bad_reading_is_shown_whole_up_to_40_characters_then_cut_to_37_and_dots(length):
    value = "x" * (length - 2)                 # its repr has quotes: `length` characters
    with pytest.raises(ValueError) as e:
        Controller(MISSION).step(reading(heading=value))
    shown = repr(value) if length <= 40 else repr(value)[:37] + "..."
    assert str(e.value) == f"`heading` must be a compass bearing in degrees, not {shown}"


def test_a_frame_made_by_another_mapping_type_reads_as_the_same_frame_in_a_dict():
    """A frame in an OrderedDict (what some decoders give) takes tick.receiver's long way: a
    frame of another landmark reads as nothing, whether its ID is above or below the leg's,
    and the leg's landmark reads as it does from a plain dict."""
    from collections import OrderedDict

    def decided(frame):
        d = Controller(MISSION).step(reading(ir=[None, None, None, frame, None, None, None]))
        return d.to_dict()
    nothing = decided(None)
    for beam in ("wide", "short"):
        for other in (1, 3, 9):                # the first leg heads for landmark 2
            assert decided(OrderedDict(beam=beam, id=other)) == nothing, (beam, other)
        mine = decided(OrderedDict(beam=beam, id=2))
        assert mine == decided({"beam": beam, "id": 2}) and mine != nothing, beam
    # IDs compared by value: 300 read from a frame is another int object than the route's 300
    route = {"route": [1, int("300")], "bearings": {"1-300": 0}}
    for beam in ("wide", "short"):
        seen = [None, None, None, OrderedDict(beam=beam, id=int("300")), None, None, None]
        assert Controller(route).step(reading(ir=seen)).to_dict() != \
            Controller(route).step(reading(ir=NOTHING)).to_dict(), beam


# ---------------------------------------------------------------- differential test

def random_sequence(rnd: random.Random) -> dict:
    ids = [1, 2, 3, 9]
    route = rnd.choice([[1, 2], [1, 2, 3], [2], [3, 1, 2]])
    bearings = {f"{a}-{b}": rnd.randrange(0, 360, rnd.choice([1, 45])) for a, b in zip(route, route[1:])}
    if rnd.random() < 0.2 and bearings:
        bearings.pop(next(iter(bearings)))
    dist = [rnd.choice([100, 60]) for _ in range(8)]
    ir = [None] * 7
    heading = rnd.randrange(360)
    steps = []
    for _ in range(rnd.randint(1, 20)):
        for i in range(8):            # readings persist, so states can hold for several ticks
            if rnd.random() < 0.35:
                dist[i] = rnd.choice([5, 10, 14, 15, 16, 29, 30, 31, 49, 50, 51, 80, 300, 22.5])
        for i in range(7):
            if rnd.random() < 0.3:
                ir[i] = rnd.choice([None, None, {"beam": "wide", "id": rnd.choice(ids)},
                                    {"beam": "short", "id": rnd.choice(ids)}])
        if rnd.random() < 0.15:
            for i in (2, 3, 4, 5):
                ir[i] = {"beam": "short", "id": rnd.choice(route)}
        if rnd.random() < 0.3:
            heading = rnd.choice([rnd.randrange(360), heading + rnd.uniform(-30, 30)])
        steps.append({"dist": list(dist), "heading": heading, "ir": [dict(x) if x else None for x in ir]})
    return {"mission": {"route": route, "bearings": bearings},
            "arbiter": rnd.choice(["potential", "subsumption"]), "readings": steps}


# Runs in `python -I -S`: no site-packages at all, so no pfc, lark, networkx or jinja2.
ISOLATED = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
for forbidden in ("pfc", "lark", "networkx", "jinja2", "yaml"):
    try:
        __import__(forbidden)
    except ImportError:
        pass
    else:
        raise SystemExit(f"{forbidden} is importable: the test is not isolated")
from paper_before import Controller
for line in sys.stdin:
    seq = json.loads(line)
    ctl = Controller(seq["mission"], seq["arbiter"])
    out = []
    for r in seq["readings"]:
        d = ctl.step(r).to_dict()
        del d["tick"], d["arbiter"]
        out.append(d)
    print(json.dumps(out))
"""

SEQUENCES = 10_000


def test_compiled_package_agrees_with_the_reference_on_random_sequences():
    rnd = random.Random(20261213)
    sequences = [random_sequence(rnd) for _ in range(SEQUENCES)]
    stdin = "".join(json.dumps(s) + "\n" for s in sequences)
    done = subprocess.run([sys.executable, "-I", "-S", "-c", ISOLATED, BEFORE],
                          input=stdin, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    outputs = done.stdout.splitlines()
    assert len(outputs) == SEQUENCES
    steps = behaviours = 0
    seen = set()
    for n, (seq, line) in enumerate(zip(sequences, outputs)):
        ref = Reference(seq["mission"], seq["arbiter"])
        for t, (r, got) in enumerate(zip(seq["readings"], json.loads(line))):
            want = json.loads(json.dumps(ref.step(r)))
            assert got == want, f"sequence {n}, tick {t + 1}: {seq}"
            steps += 1
            seen.add(("mode", got["mode"]))
            seen.update(got["module_states"].items())
            behaviours |= 1 << ["GoForward", "GoBack", "LeftTurn", "RightTurn", "GoHold", "LeftRotate",
                                "RightRotate", "Stop"].index(got["behavior"])
    assert steps > 80_000
    assert behaviours == 0xFF             # every command the table can give came up
    assert seen == {("mode", "Blindness"), ("mode", "Found"), ("mode", "Arrival"), ("Compass", "Compass"),
                    *(("Avoid", x) for x in ("Avoid", "Narrow", "Rotate", "Urgent")),
                    *(("LMnavi", x) for x in ("None", "Wide", "Short", "Goal"))}   # every state came up


def test_the_revised_spec_keeps_the_interface_design_md_fixes():
    """DESIGN.md sec. 5: every distance far, no landmark, equal strides, the heading on the
    first leg's bearing: the first decision is F / GoForward in mode Blindness."""
    folder = str(ROOT / "generated")
    done = subprocess.run([sys.executable, "-I", "-S", "-c", """
import json, sys
sys.path.insert(0, sys.argv[1])
from quadruped import Controller
d = Controller({"route": [1, 2], "bearings": {"1-2": 0}}).step(
    {"dist": [100] * 8, "heading": 0, "ir": [None] * 7})
print(json.dumps(d.to_dict()))""", folder], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    d = json.loads(done.stdout)
    assert (d["direction"], d["behavior"], d["mode"], d["strides"]) == ("F", "GoForward", "Blindness", [5, 5])
    assert list(d["potentials"]) == ["F", "FL", "L", "BL", "B", "BR", "R", "FR"]
    assert set(d["module_states"]) == {"Avoid", "Compass", "LMnavi"}


@pytest.mark.parametrize("name", ["quadruped", "hexapod", "wheeled"])
def test_every_stride_difference_has_its_class_and_the_extremes_decide(name):
    """Issue 19: `range(-span, span)` in lower.py left the largest difference without a class:
    at strides (hi, lo) the compiled controller raised IndexError, and no test went there."""
    import importlib

    from pfc.lang.loader import load
    spec = load(str(ROOT / "specs" / f"{name}.pf")).spec
    sys.path.insert(0, str(ROOT / "generated"))
    package = importlib.import_module(name)
    t = package.tables
    lo, hi = t.STRIDE_LO, t.STRIDE_HI

    def declared_class(diff):                 # from the spec's own stride_diff intervals
        for i, c in enumerate(spec.robot.stride_classes):
            a = -10 ** 9 if c.interval.lo is None else spec.value(c.interval.lo)
            b = 10 ** 9 if c.interval.hi is None else spec.value(c.interval.hi)
            if a <= diff <= b:
                return i
    assert [declared_class(d) for d in range(lo - hi, hi - lo + 1)] == list(t.CLASS_OF_DIFF)
    readings = {}
    for sensor_name, kind, count, *_ in t.SENSORS:
        readings[sensor_name] = [60.0] * count if kind == "distance" else 0 if kind == "compass" else [None] * count
    for strides in ((hi, lo), (lo, hi), (hi, hi), (lo, lo)):
        controller = package.Controller()
        controller.strides = strides
        d = controller.step(readings)
        assert d.behavior in t.COMMANDS or d.behavior == "Stop"
        assert all(lo <= s <= hi for s in d.strides), (strides, d.strides)


def test_the_levels_a_trace_carries_are_each_distance_sensors_and_no_other_sensors():
    """A trace or a log names each distance sensor's thresholds and level names (what the
    viewer shows a reading as), read from the compiled tables; the compass and the receivers
    have none. The oracle is the spec's own line: `levels { danger < 15, near < 30, mid < 50, far }`."""
    import paper_before.tables as tables
    from paper_before.tick import distance_levels
    assert distance_levels(tables) == {"dist": {"thresholds": [15, 30, 50], "names": ["danger", "near", "mid", "far"]}}


def test_a_sensor_of_more_elements_than_cpython_keeps_small_ints_for_is_read_by_its_count():
    """The element count is compared by value: 300 from `len()` is another int object than the
    300 a package's tables hold, as CPython shares only -5 .. 256."""
    from paper_before import tick
    count = int("300")                      # made at run time, as a loaded table's would be
    assert tick.classify("d", [50.0] * 300, count, (15, 30, 50)) == (3,) * 300
    assert tick.receivers("ir", [None] * 300, count, None) == ((0,) * 300, (None,) * 300)
    frames = [None] * 299 + [{"beam": "short", "id": 4}]
    assert tick.receivers("ir", frames, count, None) == ((0,) * 299 + (2,), (None,) * 299 + (4,))


def test_a_frame_is_read_by_the_value_of_its_beam_not_the_identity_of_the_string():
    """A frame decoded off a serial line carries strings made at run time, not the interned
    literals of the code: `beam is "wide"` would read such a wide beam as short (mutation
    testing, tick.py `receiver`)."""
    from pfc.runtime import tick
    literals, made = ("wide", "short"), ("".join(["wi", "de"]), "".join(["sh", "ort"]))
    assert made == literals and all(a is not b for a, b in zip(made, literals))    # equal, not the same
    for target in (None, 2):
        for beam, level in zip(made, (1, 2)):
            assert tick.receiver("ir", {"beam": beam, "id": 2}, target) == (level, 2)
            assert tick.receiver("ir", [{"beam": beam, "id": 2}], target) == (level, 2)


@pytest.mark.parametrize("route", [["a"], [1.5], [True], [1, False], "12", 12])
def test_a_route_of_anything_but_landmark_ids_is_refused(route):
    from pfc.runtime import tick
    with pytest.raises(ValueError, match="the mission's `route` must be a list of landmark IDs"):
        tick.mission_of({"route": route})
    assert tick.mission_of({"route": [1, 2, 300]})[0] == (1, 2, 300)
