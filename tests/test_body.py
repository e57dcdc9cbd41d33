"""The body check (pfc/check/body.py): blind zones where the paper's spec has them, none where a
guard closes them, and each zone confirmed by the simulator as a place the robot really hits."""

import math
import types

import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from pfc import model as m
from pfc.check import body
from pfc.codegen.lower import lower
from pfc.lang.loader import load
from pfc.sim.engine import Simulation, SimProfile, compiled_controller
from pfc.sim.world import world_from_dict

from conftest import MINI, ROOT, write

BEFORE = (ROOT / "tests/specs/quadruped_before.pf").read_text()   # specs/quadruped.pf before the body existed
QUIET = SimProfile(distance_noise=0.0, compass_noise_deg=0.0, frame_dropout=0.0, slip=0.0)


def warnings_of(tmp_path, text):
    loaded = load(write(tmp_path, text))
    assert loaded.spec is not None
    return {d.message.split(":")[0]: d for d in body.check(loaded.spec, lower(loaded.spec))}


def test_the_spec_as_it_was_is_blind_at_the_front_corners(tmp_path):
    found = warnings_of(tmp_path, BEFORE)
    f = found["direction F"]
    blind = [n for n in f.notes if n.startswith("blind: ahead of the front edge")]
    # both corners: from the centre line out to the body's edge, 11.5 cm each side
    assert any("y -11.5 .. -0.5 cm" in n for n in blind) and any("y +0.5 .. +11.5 cm" in n for n in blind), f.notes
    assert "only dist[3]" not in f.message and "dist[3] forbid it" in f.message
    fixes = [n for n in f.notes if "to close it" in n]
    assert any("`FR+F`" in n for n in fixes) and any("`FL+F`" in n for n in fixes)
    # the pivots have no guard at all
    assert "no element forbid it" in found["direction BL"].message


def test_where_no_element_sees_a_zone_the_mount_suggested_is_its_middle_just_inside_the_edge(tmp_path):
    """Worked out by hand from the zones the notes give: the body is 30 cm long, the distance
    sensors' range starts at 10 cm, so a new element sits 10 + 1 cm inside the edge (x = 15 - 11),
    across from the middle of the blind span."""
    found = warnings_of(tmp_path, BEFORE)
    fl, b = found["direction FL"].notes, found["direction B"].notes
    assert fl[fl.index("blind: ahead of the front edge (x +15), y -11.5 .. +9.5 cm, up to 3.74 cm out") + 1] == \
        "  to close it: no element sees it: mount one that forbids FL at (4, -1) looking 0 degrees, " \
        "11 cm inside the edge, so that its range starts before it"          # y: (-11.5 + 9.5) / 2
    assert b[b.index("blind: behind the rear edge (x -15), y -11.5 .. +11.5 cm, up to 1.50 cm out") + 1] == \
        "  to close it: no element sees it: mount one that forbids B at (-4, 0) looking 180 degrees, " \
        "11 cm inside the edge, so that its range starts before it"


AT = "at     -90 -60 -30   0  30  60  90 180"


@pytest.mark.parametrize("at, reach, blind, mount", [
    # the left element turned to 60 degrees: the left side is seen by none; y = 11.5 - 11
    (AT.replace(" 90 180", " 60 180"), "10", ("direction BR", "beside the left side (y +11.5), x -15.0 .. -2.0 cm"),
     "mount one that forbids BR at (-8.5, 0.5) looking 90 degrees, 11 cm inside the edge, so that"),
    (AT.replace("-90 -60", "-60 -60"), "10", ("direction L", "beside the right side (y -11.5), x -15.0 .. -2.0 cm"),
     "mount one that forbids L at (-8.5, -0.5) looking -90 degrees, 11 cm inside the edge, so that"),
    # a range that starts 40 cm out, beyond the 23 cm width: at the opposite edge, not 41 cm inside
    (AT.replace(" 90 180", " 60 180"), "40", ("direction BR", "beside the left side (y +11.5), x -15.0 .. -2.0 cm"),
     "mount one that forbids BR at (-8.5, -11.5) looking 90 degrees, 23 cm inside the edge, as far back as "
     "the body allows: its range starts 40 cm out"),
    (AT, "40", ("direction B", "behind the rear edge (x -15), y -11.5 .. +11.5 cm"),
     "mount one that forbids B at (15, 0) looking 180 degrees, 30 cm inside the edge, as far back as"),
    (AT, "5", ("direction B", "behind the rear edge (x -15), y -11.5 .. +11.5 cm"),     # an odd start: 5 + 1
     "mount one that forbids B at (-9, 0) looking 180 degrees, 6 cm inside the edge, so that"),
    # no range given: it starts at the element, so 1 cm inside is enough
    (AT, None, ("direction B", "behind the rear edge (x -15), y -11.5 .. +11.5 cm"),
     "mount one that forbids B at (-14, 0) looking 180 degrees, 1 cm inside the edge, so that"),
])
def test_a_side_no_element_sees_gets_a_mount_on_that_side(tmp_path, at, reach, blind, mount):
    reach = f"range {reach} .. 80" if reach else ""
    found = warnings_of(tmp_path, BEFORE.replace(AT, at).replace("range 10 .. 80", reach))
    notes = found[blind[0]].notes
    [i] = [i for i, n in enumerate(notes) if n.startswith("blind: " + blind[1])]
    assert mount in notes[i + 1], notes[i + 1]


def test_the_suggested_guards_close_the_front_corners(tmp_path):
    fixed = BEFORE.replace("guards   R  FR  FR   F  FL  FL   L   B", "guards   R  FR  FR+F   F  FL+F  FL   L   B")
    assert fixed != BEFORE
    f = warnings_of(tmp_path, fixed).get("direction F")
    assert f is None or not any("ahead of the front edge" in n for n in f.notes if n.startswith("blind")), f.notes


def corner_world(apex_ahead_cm: float, lateral_cm: float):
    """The robot at (100, 100) facing +y; a box whose corner lies `apex_ahead_cm` ahead of the
    front edge (15 cm from the centre) and `lateral_cm` to the left, reaching forward and left."""
    x0 = 100 - lateral_cm
    y0 = 100 + 15 + apex_ahead_cm
    return world_from_dict({"name": "corner", "size": [300, 400], "walls": [],
                            "obstacles": [[[x0 - 40, y0], [x0, y0], [x0, y0 + 40], [x0 - 40, y0 + 40]]],
                            "landmarks": [{"id": 1, "at": [100, 60], "wide_radius": 10, "short_radius": 5},
                                          {"id": 2, "at": [100, 390], "wide_radius": 10, "short_radius": 5}],
                            "start": [100, 100], "heading": 0, "mission": {"route": [1, 2], "bearings": {"1-2": 0}}})


@pytest.mark.parametrize("guards, hits", [
    ("guards   R  FR  FR   F  FL  FL   L   B", True),          # as it was: F's corner is blind
    ("guards   R  FR  FR+F   F  FL+F  FL   L   B", False),     # the body check's suggestion
])
def test_a_blind_corner_is_one_the_simulated_robot_walks_into(tmp_path, guards, hits):
    """The oracle is the simulator: rays cast from the sensors, the compiled controller's own
    decision, and the footprint after one period."""
    text = BEFORE.replace("guards   R  FR  FR   F  FL  FL   L   B", guards)
    loaded = load(write(tmp_path, text))
    pkg = compiled_controller(loaded.spec, loaded.sources, str(tmp_path / "pkg"))
    sim = Simulation(pkg, corner_world(0.5, 9.0), 0, profile=QUIET)
    readings, d = sim.step()
    assert readings["dist"][3] > 30 and readings["dist"][4] < 30      # only the 30 degree ray sees it
    assert (d.direction == "F") == hits
    if hits:
        assert sim.blocked                  # one period of F takes the front edge into the box
    # whatever it hits, it hits walking a direction the body check warns about
    warned = {k.split()[1] for k in warnings_of(tmp_path, text)}
    assert not sim.blocked or d.direction in warned, (d.direction, warned)


def test_each_direction_moves_the_body_as_its_command_walks():
    """Hand oracle from specs/quadruped.pf: `gait rotate left 3` pivots 3 degrees counter-clockwise
    a period (right: clockwise); crawls travel 0.15 cm a stride level, F evening the strides
    (no turn) and B backwards."""
    low = lower(load(str(ROOT / "specs/quadruped.pf")).spec)
    moves = {name: body.motions(low, d) for d, name in enumerate(low.directions)}
    turn = math.radians(3)
    assert moves["L"] == moves["BL"] == [(0.0, turn)] and moves["R"] == moves["BR"] == [(0.0, -turn)]
    assert all(w == 0 and v > 0 for v, w in moves["F"]) and all(w == 0 and v < 0 for v, w in moves["B"])
    levels = sorted({round(v / 0.15 * 2) / 2 for v, _ in moves["F"]})
    assert levels == [5, 6, 7, 8, 9, 10]        # even strides from the start's 5 up to the top level, 10
    # FL walks forward or pivots left, never turning right
    assert (0.0, turn) in moves["FL"] and all(v > 0 and w >= 0 for v, w in moves["FL"] if v)


def test_no_collision_property_means_nothing_to_check(tmp_path):
    assert warnings_of(tmp_path, MINI) == {}


def test_what_forbids_a_direction_comes_from_the_proved_properties():
    sel = m.Select("dist")
    no = m.Quantified("no", sel, "<=", "near")
    assert body.forbidders(no) == [(sel, "<=", "near")]
    assert body.forbidders(m.Quantified("all", sel, ">=", "mid")) == [(sel, "<", "mid")]
    assert body.forbidders(m.And((no, m.Compare(m.Select("dist", 3), ">", "danger")))) == \
        [(sel, "<=", "near"), (m.Select("dist", 3), "<=", "danger")]
    assert body.forbidders(m.Or((no, no))) is None            # a choice of conditions forbids nothing surely
    assert body.forbidders(m.InState("Avoid", "Urgent")) is None
    # `not any x <= near` is `no x <= near`; `not x <= near` of one element likewise
    assert body.forbidders(m.Not(m.Quantified("any", sel, "<=", "near"))) == [(sel, "<=", "near")]
    assert body.forbidders(m.Not(m.Compare(m.Select("dist", 3), "<=", "near"))) == [(m.Select("dist", 3), "<=", "near")]
    # `not all` and `not no` hold for some element: a choice again
    assert body.forbidders(m.Not(m.Quantified("all", sel, ">=", "mid"))) is None
    assert body.forbidders(m.Not(no)) is None
    assert body.forbidders(m.Quantified("any", sel, "<=", "near")) is None    # some element: a choice


def windows_of(spec):
    low = lower(spec)
    return {(name, e.index): e.windows for name, group in body.elements(spec, low).items() for e in group}


@pytest.mark.parametrize("first", ["assert never selects B",                          # no distance in it
                                   "assert selects B only when any dist <= near or Avoid in Urgent",  # an `or`
                                   "assert never selects each ir == short",              # receivers, not distances
                                   "assert selects B only when no ir == short"])
def test_a_property_that_forbids_nothing_by_distance_leaves_the_others_counted(tmp_path, first):
    """Put before the collision properties, a property the body check cannot read (it skips it)
    changes no element's windows."""
    as_is = load(write(tmp_path, BEFORE)).spec
    at = BEFORE.index("assert never selects each dist <= near")
    before = load(write(tmp_path, BEFORE[:at] + first + "\n" + BEFORE[at:])).spec
    assert len(before.properties) == len(as_is.properties) + 1
    assert windows_of(before) == windows_of(as_is) and any(windows_of(as_is).values())


@settings(max_examples=300)
@given(st.tuples(*[st.floats(-30, 30, allow_nan=False)] * 4))
@example((16.0, 0.0, 25.0, 0.0))        # pointing away, the box within a length behind it
@example((0.0, 20.0, 0.0, 12.0))        # towards it, stopping short
@example((-20.0, 0.0, 20.0, 0.0))       # through it
@example((0.0, 12.0, 20.0, 12.0))       # beside it, parallel
def test_a_segment_meets_the_body_exactly_when_it_has_a_point_inside_or_crosses_an_edge(seg):
    """Oracle: orientation tests against the box's four edges, not the clipping body.py does."""
    (x0, y0, x1, y1), hl, hw = seg, 15.0, 11.5

    def inside(x, y):
        return -hl <= x <= hl and -hw <= y <= hw

    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return (v > 1e-9) - (v < -1e-9)

    def crosses(p, q, a, b):
        return orient(p, q, a) * orient(p, q, b) < 0 and orient(a, b, p) * orient(a, b, q) < 0

    corners = [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)]
    edges = list(zip(corners, corners[1:] + corners[:1]))
    p, q = (x0, y0), (x1, y1)
    expected = inside(*p) or inside(*q) or any(crosses(p, q, a, b) for a, b in edges)
    margin = min(abs(abs(c) - h) for c, h in ((x0, hl), (x1, hl), (y0, hw), (y1, hw)))
    assume(margin > 1e-6)           # a point on an edge: either answer is a touch
    assert body._segment_meets_box((p, q), hl, hw) == expected


@pytest.mark.parametrize("turn", [-30.0, 0.0, 45.0])
def test_a_corner_probe_is_a_square_at_the_apex_bisected_by_the_turned_normal(turn):
    apex, n = (15.0, 2.0), (1.0, 0.0)
    edges = body.corner_probe(apex, n, turn)
    pts = [a for a, _ in edges]
    s = body.PROBE_CM
    assert pts[0] == apex and [b for _, b in edges] == pts[1:] + pts[:1]
    for (a, b) in edges:
        assert math.dist(a, b) == pytest.approx(s)
    assert math.dist(pts[0], pts[2]) == pytest.approx(s * math.sqrt(2))       # a square, not a rhombus
    far = math.atan2(pts[2][1] - apex[1], pts[2][0] - apex[0])
    assert math.degrees(far) == pytest.approx(turn)


MIRROR = {"F": "F", "FL": "FR", "L": "R", "BL": "BR", "B": "B", "BR": "BL", "R": "L", "FR": "FL"}


def test_a_mirror_symmetric_robot_has_mirror_symmetric_blind_zones():
    """quadruped_before.pf is its own mirror image (mounts at +-a, guards and Table 1 mirrored),
    so what direction d misses on one side, its mirror misses on the other, point for point."""
    spec = load(str(ROOT / "tests/specs/quadruped_before.pf")).spec
    low = lower(spec)
    elems = [e for group in body.elements(spec, low).values() for e in group]
    side = {"front": "front", "rear": "rear", "left": "right", "right": "left"}
    checked = 0
    for d, name in enumerate(low.directions):
        mirrored = low.directions.index(MIRROR[name])

        def spots(k):
            return body.blind_spots(low, k, [e for e in elems if k in e.windows])
        here = sorted((s, round(a, 6), round(depth, 6), len(hidden)) for s, a, depth, hidden in spots(d))
        there = sorted((side[s], round(-a if s in ("front", "rear") else a, 6), round(depth, 6), len(hidden))
                       for s, a, depth, hidden in spots(mirrored))
        assert here == there, name
        checked += len(here)
    assert checked > 100


@pytest.mark.parametrize("p, v, w, t, moved", [
    ((15.0, 0.0), 0.0, math.pi / 2, 1.0, (-15.0, 15.0)),      # a quarter turn about the centre: to (0, 15)
    ((0.0, 10.0), 0.0, math.pi / 2, 1.0, (-10.0, -10.0)),     # (0, 10) to (-10, 0)
    ((15.0, 0.0), 0.0, math.pi / 2, 0.5, (15 * math.cos(math.pi / 4) - 15, 15 * math.sin(math.pi / 4))),
    ((7.0, -3.0), 2.0, 0.0, 1.0, (2.0, 0.0)),                 # straight: every point moves the same
    ((7.0, -3.0), 2.0, 0.0, 0.5, (1.0, 0.0)),
    # an arc: the centre moves 2 cm along the chord, at half the 0.2 rad turn, and p turns with it
    ((10.0, 0.0), 2.0, 0.2, 1.0, (10 * math.cos(0.2) + 2 * math.cos(0.1) - 10, 10 * math.sin(0.2) + 2 * math.sin(0.1))),
])
def test_a_body_point_moves_by_the_turn_about_the_centre_and_the_chord(p, v, w, t, moved):
    assert body.displacement(p, v, w, t) == pytest.approx(moved)


def test_a_point_seen_as_deep_as_it_walks_is_still_blind_where_a_turn_sweeps_it_further(monkeypatch):
    """A crawl of 1 cm and a pivot of 0.3 rad; a guard that sees what lies within 1.2 cm of the
    front edge. The crawl's band is seen everywhere, but the pivot swings the front's right-hand
    part further out than that: blind there, and only there."""
    class SeesNear:
        def sees(self, probe, d):
            return min(x for (x, _), _ in probe) <= 15 + 1.2
    monkeypatch.setattr(body, "motions", lambda low, d: [(1.0, 0.0), (0.0, 0.3)])
    low = types.SimpleNamespace(body=(23.0, 30.0, 23.0, 0.15))
    front = [(along, depth) for side, along, depth, _ in body.blind_spots(low, 0, [SeesNear()]) if side == "front"]
    # out at the corner (15, -11.5) after the turn: 15 cos 0.3 + 11.5 sin 0.3 - 15
    assert front and max(depth for _, depth in front) == pytest.approx(15 * math.cos(0.3) + 11.5 * math.sin(0.3) - 15)
    assert all(along < -6 for along, _ in front)    # out by more than 1.2 cm only below y = -6.3

    class SeesNothing:
        def sees(self, probe, d):
            return False
    # blind already as deep as the crawl walks: the corner probes there (2 depths x 5 turns) are
    # what a suggested element must see; the pivot's wall probes further out are not added
    corner = [hidden for side, along, _, hidden in body.blind_spots(low, 0, [SeesNothing()])
              if side == "front" and along == -11.5]
    assert [len(h) for h in corner] == [2 * len(body.CORNER_TURNS)]
    assert sorted({probe[0][0][0] for probe in corner[0]}) == [15.5, 16.0]      # apexes half and all the way
    # the pivot sweeps the sides: faces there lie at most WALL_TURN (30 degrees) off the side, both ways
    turns = {round(math.degrees(math.atan2(b[1] - a[1], b[0] - a[0])) % 180, 6)
             for side, _, _, hidden in body.blind_spots(low, 0, [SeesNothing()]) if side == "left"
             for probe in hidden if len(probe) == 1 for a, b in probe}
    # (those turned towards the body cut it, and are not made)
    assert turns <= {150.0, 165.0, 0.0, 15.0, 30.0} and {0.0, 150.0} <= turns


def test_an_element_sees_what_its_ray_meets_at_a_distance_inside_a_window():
    e = body.Element("dist", 0, (0.0, 0.0), 0.0)         # at the centre, looking along +x
    e.windows[0] = [(10.0, 20.0)]                         # forbids direction 0 from 10 cm to under 20

    def face(x, reverse=False):
        ends = ((x, -5.0), (x, 5.0))
        return [ends[::-1] if reverse else ends]
    assert e.distance(face(15.5)) == 15.5 and e.distance(face(15.5, reverse=True)) == 15.5   # met from either side
    assert e.sees(face(10.0), 0) and e.sees(face(19.99), 0)
    assert not e.sees(face(20.0), 0) and not e.sees(face(9.99), 0)     # 20 reads `mid`: near < 20
    assert not e.sees(face(15.0), 1)                                    # a direction it does not forbid
    assert e.distance(face(-15.0)) == math.inf                          # behind it
    assert e.distance([((5.0, 1.0), (9.0, 3.0))]) == math.inf           # beside the ray
    assert e.distance(face(12.0) + face(18.0, reverse=True)) == 12.0    # the nearest of several
    assert e.distance(face(0.5)) == 0.5                                 # however near
    turned = body.Element("dist", 1, (1.0, 2.0), 90.0)                  # along +y from (1, 2)
    assert turned.distance([((-3.0, 12.0), (5.0, 12.0))]) == pytest.approx(10.0)


def test_the_outline_runs_along_the_four_edges_corner_to_corner():
    low = types.SimpleNamespace(body=(23.0, 31.0, 23.0, 0.15))       # an odd length: the front at x = 15.5
    points = body.outline(low)
    edge = {"front": (0, 15.5), "rear": (0, -15.5), "left": (1, 11.5), "right": (1, -11.5)}
    for side, (axis, at) in edge.items():
        mine = [p for s, _, p, _ in points if s == side]
        assert all(p[axis] == at for p in mine), side
        across = sorted(p[1 - axis] for p in mine)
        half = 11.5 if axis == 0 else 15.5
        assert across[0] == -half and across[-1] == half             # corner to corner
        assert max(b - a for a, b in zip(across, across[1:])) <= body.GRID_CM * 1.05
    assert body.describe("front", -1.0, 1.0, 0.5, low.body).startswith("ahead of the front edge (x +15.5)")
    assert body.describe("rear", -1.0, 1.0, 0.5, low.body).startswith("behind the rear edge (x -15.5)")


def test_only_a_crawl_towards_a_side_walks_into_it_a_turn_only_sweeps():
    """depths(): (walked, swept). Backing while turning left swings the front's right-hand
    corner 1.74 cm out, but it is the turn that carries it there, not the crawl."""
    corner, front = (15.0, -11.5), (1.0, 0.0)
    out = 15 * math.cos(0.3) + 11.5 * math.sin(0.3) - 1.0 * math.cos(0.15) - 15
    assert body.depths(corner, front, [(-1.0, 0.3)]) == pytest.approx((0.0, out))
    assert body.depths(corner, front, [(1.0, 0.0)]) == pytest.approx((1.0, 1.0))         # straight ahead
    assert body.depths(corner, front, [(-1.0, 0.0)]) == pytest.approx((0.0, 0.0))        # straight back


def test_a_wall_probe_is_a_face_either_side_of_its_point_unless_it_cuts_the_body():
    body_dims = (23.0, 30.0)            # width, length: the front edge at x = 15
    s = body.PROBE_CM
    [(a, b)] = body.wall_probe((15.1, 0.0), (1.0, 0.0), 0.0, body_dims)    # just ahead, along the edge
    assert a == pytest.approx((15.1, -s)) and b == pytest.approx((15.1, s))
    assert body.wall_probe((15.1, 0.0), (1.0, 0.0), 90.0, body_dims) is None      # across the edge: into the body
    # by the corner (15, 11.5), tilted: one way the face runs out past the corner, the other back
    # across the front edge, down to (5.1, -5.7)
    assert body.wall_probe((15.1, 11.6), (1.0, 0.0), 30.0, body_dims) is not None
    assert body.wall_probe((15.1, 11.6), (1.0, 0.0), -30.0, body_dims) is None


def test_the_distances_a_level_covers_are_its_thresholds_within_the_range():
    """near < 20, mid < 40, far, in a range of 10 .. 80 cm: by hand."""
    sensor = {"thresholds": [20, 40], "range": (10, 80)}
    far = (40, pytest.approx(80 + 1e-9))
    assert body._windows(sensor, {0}) == [(10, 20)]
    assert body._windows(sensor, {1}) == [(20, 40)]
    assert body._windows(sensor, {2}) == [far]
    assert body._windows(sensor, {0, 2}) == [(10, 20), far]
    assert body._windows({"thresholds": [5, 20], "range": (10, 80)}, {0}) == []      # below the range: nothing
    assert body._windows({"thresholds": [20, 40], "range": None}, {0}) == [(0, 20)]     # no range: from 0


def test_straight_walks_even_the_strides_so_the_robot_is_never_far_from_even(tmp_path):
    loaded = load(write(tmp_path, BEFORE))
    before = body.reachable_strides(lower(loaded.spec))
    assert {a - b for a, b in before} == {-1, 0, 1}        # a turning walk leaves one level; GoHold keeps it
    evened = BEFORE.replace("command GoHold { gait crawl forward }", "command GoHold { gait crawl forward, shorter +1 }")
    moves = body.motions(lower(load(write(tmp_path, evened, "e.pf")).spec), 0)
    assert all(w == 0 for _, w in moves)                    # F walks straight from every stride pair
