"""The simulator's physics, each against a figure worked out by hand from the geometry or the
datasheet curve: rays from the sensors' mounting points, the GP2D02's fold-back, contact that
slides or pushes off, yaw from the track, blocked ticks, and receivers that see every landmark."""

import math

import pytest

from pfc.lang.loader import load
from pfc.sim.engine import WEDGED_S, Simulation, SimProfile, compiled_controller
from pfc.sim.geometry import footprint_hits
from pfc.sim.world import world_from_dict

from conftest import MINI, write

# MINI with its three sensors off the body's centre: the front one 10 cm ahead of it
BODY = MINI.replace('''    at     90  0 -90
    guards  L  F   R''', '''    at     90  0 -90
    from   (0, 8) (10, 0) (0, -8)
    guards  L  F   R''').replace("distance[3] cm {", "distance[3] cm {\n    range 10 .. 80")
QUIET = SimProfile(distance_noise=0.0, compass_noise_deg=0.0, frame_dropout=0.0, slip=0.0)


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    folder = tmp_path_factory.mktemp("physics")
    loaded = load(write(folder, BODY))
    assert loaded.spec is not None and not loaded.diagnostics, loaded.diagnostics
    return compiled_controller(loaded.spec, loaded.sources, str(folder / "pkg"))


def room(start, heading=0.0, obstacles=(), walls=(), landmarks=(), size=(300, 300)):
    return world_from_dict({"name": "room", "size": size, "walls": [list(map(list, w)) for w in walls],
                            "obstacles": [list(map(list, o)) for o in obstacles],
                            "landmarks": list(landmarks), "start": start, "heading": heading,
                            "mission": {}})


def box(x0, y0, x1, y1):
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


def sim_in(package, world, **kw):
    return Simulation(package, world, 0, profile=kw.pop("profile", QUIET), **kw)


# ---------------------------------------------------------------- rays and readings

def test_rays_start_at_the_sensors_mounting_point(package):
    # a wall 50 cm ahead of the centre is 40 cm from the front sensor mounted 10 cm forward;
    # the side sensors sit 8 cm off the centre line: the side walls (150 away) are out of range
    sim = sim_in(package, room((150, 250), walls=[[(0, 300), (300, 300)]], size=(300, 400)))
    sim.heading = 0.0
    r = sim.readings(sim.nearby())
    assert r["dist"][1] == pytest.approx(40.0, abs=0.05)
    # turned to face the east wall, 40 cm from the centre: the front sensor reads 30
    sim2 = sim_in(package, room((260, 200), heading=90, size=(300, 400)))
    r2 = sim2.readings(sim2.nearby())
    assert r2["dist"][1] == pytest.approx(300 - 260 - 10, abs=0.05)


def test_fold_back_follows_the_count_curve_instead_of_jumping_to_far(package):
    sim = sim_in(package, room((150, 150)))
    lo, hi = 10.0, 80.0
    a, b, c = sim.profile.count_curve
    # within the range: the distance itself
    assert sim.distance_reading(30.0, lo, hi) == 30.0
    # nearer than 10 cm the count falls linearly to `a` at contact; the calibration then reads
    # b / (count - a) - c: at 5 cm that is b / ((b / (10 + c)) * 0.5) - c = 2 * (10 + c) - c = 24.5
    assert sim.distance_reading(5.0, lo, hi) == pytest.approx(2 * (lo + c) - c, abs=0.05)
    assert sim.distance_reading(2.5, lo, hi) == pytest.approx(4 * (lo + c) - c, abs=0.05)   # 53.5
    # almost touching, the count is nearly `a`: the reading is beyond the range
    assert sim.distance_reading(1.0, lo, hi) == hi + 1
    # and it never reads nearer than the minimum while something is nearer than the minimum
    assert all(sim.distance_reading(d / 10, lo, hi) >= lo for d in range(1, 100))


def test_a_sensor_against_a_box_face_reads_it_folded_back(package):
    # the front sensor 10 cm forward of the centre; the box face 5 cm in front of the sensor
    sim = sim_in(package, room((150, 100), obstacles=[box(100, 115, 200, 140)]))
    r = sim.readings(sim.nearby())
    assert r["dist"][1] == pytest.approx(24.5, abs=0.1)      # not 81: a GP2D02 folds back


# ---------------------------------------------------------------- locomotion

def forward_command(package):
    return package.tables.COMMANDS.index("Forward")


def test_yaw_comes_from_the_stride_difference_over_the_track(package):
    t = package.tables
    width, length, track, travel = t.BODY
    sim = sim_in(package, room((150, 150)))
    sim.move(forward_command(package), (2, 4), sim.nearby())
    # right stride longer: a left (counter-clockwise) turn of (4 - 2) * travel / track radians
    turn = math.degrees(2 * travel / track)
    assert sim.heading == pytest.approx((0 - turn) % 360)
    assert math.hypot(sim.x - 150, sim.y - 150) == pytest.approx(3 * travel, rel=1e-3)


def test_a_step_into_a_wall_at_an_angle_slides_along_it(package):
    # the robot faces 30 degrees right of a wall running north-south on its right side: pressed
    # against it, a forward step loses its part into the wall and keeps the part along it
    t = package.tables
    half_w = t.BODY[0] / 2
    wall_x = 150 + half_w * math.cos(math.radians(30)) + t.BODY[1] / 2 * math.sin(math.radians(30)) + 0.05
    sim = sim_in(package, room((150, 150), heading=30, walls=[[(wall_x, 0), (wall_x, 300)]]))
    near = sim.nearby()
    assert not sim.hits(near, sim.x, sim.y, sim.heading)
    y0 = sim.y
    for _ in range(5):
        sim.move(forward_command(package), (4, 4), near)
        assert sim.blocked
        assert not footprint_hits(near, (), sim.x, sim.y, sim.heading, sim.footprint)
    assert sim.y - y0 > 0.5 * 5 * 4 * t.BODY[3] * math.cos(math.radians(30))   # it slid north
    assert sim.x < wall_x


def test_a_step_straight_into_a_wall_stops(package):
    t = package.tables
    wall_y = 150 + t.BODY[1] / 2 + 0.05
    sim = sim_in(package, room((150, 150), walls=[[(0, wall_y), (300, wall_y)]]))
    near = sim.nearby()
    sim.move(forward_command(package), (4, 4), near)
    assert sim.blocked and sim.y - 150 < 0.06 and abs(sim.x - 150) < 1e-6


def test_a_pivot_in_contact_pushes_off_the_wall(package):
    t = package.tables
    spin = t.COMMANDS.index("SpinLeft")
    wall_x = 150 + t.BODY[0] / 2 + 0.05               # a wall along the right side, just clear
    sim = sim_in(package, room((150, 150), walls=[[(wall_x, 0), (wall_x, 300)]]))
    near = sim.nearby()
    yaw = t.GAITS[spin][2]
    sim.move(spin, (2, 2), near)
    # the whole turn happened (a left pivot swings the rear-right corner into the wall) and the
    # body moved away from the wall instead
    assert sim.blocked
    assert sim.heading == pytest.approx((0 - yaw) % 360)
    assert sim.x < 150
    assert not footprint_hits(near, (), sim.x, sim.y, sim.heading, sim.footprint)


# ---------------------------------------------------------------- metrics

def test_blocked_ticks_count_every_tick_contact_changed_and_wedged_ends_the_run(package):
    t = package.tables
    wall_y = 150 + t.BODY[1] / 2 + 0.05
    sim = sim_in(package, room((150, 150), walls=[[(0, wall_y), (300, wall_y)]]))
    near = sim.nearby()
    forward = forward_command(package)
    for n in range(1, 4):
        sim.move(forward, (4, 4), near)
        sim.contact(near)
        assert sim.blocked_ticks == n and sim.blocked_run == n
    assert sim.collisions == 1                        # one contact, however long
    # a tick with no motion is not blocked: the run of blocked ticks starts again
    sim.move(t.COMMANDS.index("Stop"), (4, 4), near)
    sim.contact(near)
    assert sim.blocked_ticks == 3 and sim.blocked_run == 0 and sim.collisions == 1 and sim.in_contact
    for _ in range(sim.wedged_after):
        sim.move(forward, (4, 4), near)
        sim.contact(near)
    assert sim.wedged and sim.done and sim.metrics()["outcome"] == "wedged"
    assert sim.wedged_after == round(WEDGED_S / sim.period)
    assert sim.metrics()["blocked_ticks"] == 3 + sim.wedged_after


def test_contact_ends_only_once_the_body_is_clear(package):
    t = package.tables
    wall_y = 150 + t.BODY[1] / 2 + 0.05
    sim = sim_in(package, room((150, 150), walls=[[(0, wall_y), (300, wall_y)]]))
    near = sim.nearby()
    sim.move(forward_command(package), (4, 4), near)
    sim.contact(near)
    # a pivot that stays within half a centimetre of the wall keeps the contact: no new collision
    sim.move(t.COMMANDS.index("SpinLeft"), (2, 2), near)
    sim.contact(near)
    sim.move(forward_command(package), (4, 4), near)
    sim.contact(near)
    assert sim.collisions == 1


# ---------------------------------------------------------------- receivers

def test_every_landmark_in_view_is_reported_and_the_controller_picks_the_legs(tmp_path):
    loaded = load("specs/quadruped.pf")
    pkg = compiled_controller(loaded.spec, loaded.sources, str(tmp_path))
    # landmark 5 right ahead and near; the leg's landmark 7 farther ahead, also in view
    world = world_from_dict({"name": "two", "size": [400, 400], "walls": [], "obstacles": [],
                             "landmarks": [{"id": 5, "at": [200, 150], "wide_radius": 150, "short_radius": 20},
                                           {"id": 7, "at": [200, 260], "wide_radius": 150, "short_radius": 20}],
                             "start": [200, 120], "heading": 0,
                             "mission": {"route": [5, 7], "bearings": {"5-7": 0}}})
    sim = Simulation(pkg, world, 0, profile=QUIET)
    ir = sim.readings(sim.nearby())["ir"]
    front = ir[3]
    assert isinstance(front, list) and {x["id"] for x in front} == {5, 7}
    # the controller sees the leg's landmark, not the nearer one
    d = sim.controller.step(sim.readings(sim.nearby()))
    assert d.module_states["LMnavi"] != "None"
    only_near = [None if r is None else [x for x in (r if isinstance(r, list) else [r]) if x["id"] == 5] or None
                 for r in ir]
    other = Simulation(pkg, world, 0, profile=QUIET).controller
    assert other.step({**sim.readings(sim.nearby()), "ir": only_near}).module_states["LMnavi"] == "None"


def test_each_new_contact_after_the_body_came_clear_is_one_more_collision(package):
    """Issue 19: contact never reset (one collision per run at most) survived the suite."""
    t = package.tables
    wall_y = 150 + t.BODY[1] / 2 + 0.05
    sim = sim_in(package, room((150, 150), walls=[[(0, wall_y), (300, wall_y)]]))
    near = sim.nearby()
    back = t.COMMANDS.index("Back")
    for contact in (1, 2, 3):
        for _ in range(3):                             # into the wall: one contact, however long
            sim.move(forward_command(package), (4, 4), near)
            sim.contact(near)
        assert sim.collisions == contact and sim.in_contact
        for _ in range(50):                            # back off until the body is clear by 0.5 cm
            sim.move(back, (4, 4), near)
            sim.contact(near)
            if wall_y - (sim.y + t.BODY[1] / 2) > 1.0:
                break
        assert not sim.in_contact
    assert sim.collisions == 3 and sim.blocked_ticks >= 3
