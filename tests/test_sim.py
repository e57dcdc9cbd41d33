"""The simulator: worlds validated with positions, runs deterministic, walls never crossed,
and the robot driven by the compiled package itself."""

import json
import re

import pytest

from pfc.lang.loader import load
from pfc.sim.engine import METRIC_KEYS, Simulation, compiled_controller, run
from pfc.sim.geometry import footprint_hits
from pfc.sim.world import FOOTPRINT, WorldError, load_world

from conftest import ROOT, run_pfc, write

WORLDS = sorted((ROOT / "specs" / "worlds").glob("*.yaml"))


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    loaded = load(str(ROOT / "specs/quadruped.pf"))
    return compiled_controller(loaded.spec, loaded.sources, str(tmp_path_factory.mktemp("pkg")))


def test_the_simulated_robot_runs_the_compiled_package(package):
    # the same files `pfc compile` writes, byte for byte
    for name in ("step.py", "tick.py", "pf.py", "tables.py"):
        generated = (ROOT / "generated" / "quadruped" / name).read_text()
        assert open(package.__path__[0] + "/" + name).read() == generated
    assert package.Controller.__module__ == package.__name__ + ".step"     # the specialised code


@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.stem)
def test_every_bundled_world_runs_headless_with_the_metrics_keys(path, package):
    world = load_world(str(path))
    for arbiter in ("potential", "subsumption"):
        metrics, trail = run(package, world, seed=3, arbiter=arbiter, max_time=60)
        assert tuple(metrics) == METRIC_KEYS
        assert metrics["arbiter"] == arbiter and metrics["seed"] == 3
        assert isinstance(metrics["reached_goal"], bool) and metrics["ticks"] > 0
        assert metrics["time_s"] == pytest.approx(metrics["ticks"] * 0.2)
        json.dumps(metrics)


def test_same_seed_same_run_byte_for_byte(tmp_path):
    outs = []
    for i in range(2):
        trace = tmp_path / f"t{i}.jsonl"
        r = run_pfc("sim", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--headless",
                    "--json", "--seed", "7", "--max-time", "40", "--trace", str(trace))
        assert r.returncode == 0, r.stderr
        outs.append((r.stdout, trace.read_bytes()))
    assert outs[0] == outs[1]
    lines = outs[0][1].decode().splitlines()
    header = json.loads(lines.pop(0))
    assert header["pfc_trace"] == 1 and header["seed"] == 7 and header["world"]["name"] == "t-junction"
    assert len(lines) == json.loads(outs[0][0])["ticks"]
    first = json.loads(lines[0])
    assert set(first) == {"tick", "time_s", "x", "y", "heading", "readings", "decision", "collisions",
                          "blocked_ticks"}
    assert first["decision"]["behavior"] == "GoForward"
    other = run_pfc("sim", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--headless",
                    "--json", "--seed", "8", "--max-time", "40")
    assert other.stdout != outs[0][0]          # the seed matters


@pytest.mark.parametrize("spec", ["specs/quadruped.pf", "tests/specs/quadruped_before.pf"])
def test_walls_are_never_crossed_and_contacts_are_counted(spec, tmp_path):
    """The revised spec keeps clear of everything; the paper's spec as it was runs into the first
    obstacle (its front corners are blind) and is counted doing so. Neither ever crosses a wall."""
    loaded = load(str(ROOT / spec))
    pkg = compiled_controller(loaded.spec, loaded.sources, str(tmp_path))
    world = load_world(str(ROOT / "specs/worlds/paper_corridor.yaml"))
    sim = Simulation(pkg, world, seed=1)
    blocked = 0
    for _ in range(900):
        sim.step()
        blocked += sim.blocked
        assert 0 < sim.x < world.size[0] and 0 < sim.y < world.size[1]
        assert not footprint_hits(world.segments, world.obstacles, sim.x, sim.y, sim.heading, sim.footprint)
        if sim.done:
            break
    assert blocked == sim.blocked_ticks
    if spec == "specs/quadruped.pf":
        assert sim.collisions == 0 and sim.blocked_ticks == 0 and sim.min_clear > 0
    else:
        assert sim.collisions >= 1 and sim.blocked_ticks >= sim.collisions and sim.min_clear == 0.0


def test_distance_sensors_see_a_wall_ahead(package, tmp_path):
    world = load_world(write(tmp_path, "size: [200, 200]\nlandmarks: []\nstart: {at: [100, 150], heading: 0}\n", "w.yaml"))
    sim = Simulation(package, world, seed=0)
    near = sim.grid.near(sim.x, sim.y, 100)
    r = sim.readings(near)
    # the wall at y = 200 is 50 cm ahead of the centre, 45 ahead of the front sensor (mounted 5 cm
    # forward); the side walls 100 cm from the centre are out of the side sensors' range
    assert abs(r["dist"][3] - 45) < 5
    assert r["dist"][1] == 81 and r["dist"][5] == 81
    assert r["heading"] in (0, 45, 315)       # the compass reads in 45 degree sectors


BAD_WORLDS = [
    ("size: [100, -5]\nlandmarks: []\nstart: {at: [50, 50]}\n", 1, 13, "size: must be positive, not -5"),
    ("size: [100, 100]\nlandmarks: [{id: 1, at: [1, .inf]}]\nstart: {at: [50, 50]}\n", 2, 29,
     "landmarks[0].at: `.inf` is not a finite number"),
    ("size: [100, 100]\nlandmarks: []\nstart: {at: [50, 50], heding: 0}\n", 3, 23, "start: unknown key `heding`"),
    ("size: [100, 100]\nlandmarks: [{id: 1, at: [1, 2]}, {id: 1, at: [3, 4]}]\nstart: {at: [50, 50]}\n", 2, 39,
     "landmarks[1].id: landmark ID 1 is used twice"),
    ("size: [100, 100]\nlandmarks: [{id: 1, at: [1, 2]}]\nstart: {at: [50, 50]}\nmission: {route: [1, 7]}\n", 4, 22,
     "mission.route[1]: no landmark has ID 7"),
    ("size: [100, 100]\nobstacles: [{box: [40, 40, 60, 60]}]\nlandmarks: []\nstart: {at: [50, 50]}\n", 4, 8,
     "start: the robot's 23 x 30 cm footprint at 50, 50 overlaps a wall or an obstacle"),
    ("size: [100, 100\n", 2, 1, "not valid YAML"),
    ("size: [a, 100]\nlandmarks: []\nstart: {at: [50, 50]}\n", 1, 8, "size: expected a number, not `a`"),
    ("landmarks: []\nstart: {at: [50, 50]}\n", 1, 1, "missing key `size`"),
    ("size: " + "[" * 5000 + "]" * 5000 + "\n", 1, 1, "nested too deeply to read"),
    ("size: [100, 1" + "0" * 5000 + "]\nlandmarks: []\nstart: {at: [50, 50]}\n", 1, 13,
     "size: expected a number, not `1000000"),
    ("size: [200, 900]\nlandmarks: []\nstart: {at: [500, 50]}\n", 3, 13,
     "start.at: 500, 50 is outside the world (0 .. 200 x 0 .. 900)"),
    ("size: [200, 900]\nlandmarks: [{id: 1, at: [10, 10]}, {id: 2, at: [300, -1]}]\nstart: {at: [50, 50]}\n", 2, 48,
     "landmarks[1].at: 300, -1 is outside the world"),
    ("size: [200, 900]\nlandmarks: []\nstart: {at: [50, 50]}\nname: [1]\n", 4, 7, "name: expected the world's name"),
    # three lines of nested aliases would stand for a million wall points
    ("p: &p [1, 2]\nl: &l [*p, *p, *p]\nsize: [200, 900]\nwalls: [*l, *l]\nlandmarks: []\nstart: {at: [50, 50]}\n", 2, 8,
     "not valid YAML: an alias (*p) is not allowed here"),
    ("size: [1.0e+12, 900]\nlandmarks: []\nstart: {at: [50, 50]}\n", 1, 8,
     "size: 1e+12 is too large: a world is at most 100,000 cm across"),
]


def test_hints_name_a_few_landmarks_not_all_of_them(tmp_path):
    """Found by attack: each unknown ID's hint listed every landmark, so 2,000 bad IDs among
    2,000 landmarks printed millions of characters (memory quadratic in the file)."""
    from pfc.sim.world import WorldError, load_world
    n = 2000
    marks = ", ".join(f"{{id: {i}, at: [{i % 100}, {i // 100}]}}" for i in range(n))
    route = ", ".join(str(n + i) for i in range(n))
    path = tmp_path / "w.yaml"
    path.write_text(f"size: [200, 900]\nlandmarks: [{marks}]\nstart: {{at: [150, 800]}}\nmission: {{route: [{route}]}}\n")
    with pytest.raises(WorldError) as e:
        load_world(str(path))
    hints = [d.hint for d in e.value.diagnostics if "no landmark has ID" in d.message]
    assert len(hints) == n
    assert hints[0] == "the landmarks are 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11 and 1988 more"
    assert max(map(len, hints)) < 80


def test_a_world_that_is_not_utf8_gets_the_bad_bytes_position(tmp_path):
    path = tmp_path / "w.yaml"
    path.write_bytes(b"size: [100, 100]\nlandmarks: []\nname: caf\xe9\n")
    r = run_pfc("sim", "specs/quadruped.pf", "--world", str(path), "--headless")
    assert r.returncode == 1 and f"{path}:3:10: error[E0002]: the file is not UTF-8 text (byte 0xe9)" in r.stderr


def test_yaml_numbers_in_every_form_yaml_allows(tmp_path):
    """YAML 1.1 integers Python's int() refuses: octal 017, sexagesimal 1:30, 1_000, 0x1f."""
    path = write(tmp_path, "size: [1_000, 0x1f4]\nlandmarks: [{id: 017, at: [10, 10]}]\n"
                           "start: {at: [500, 250], heading: 1:30}\n", "w.yaml")
    world = load_world(path)
    assert world.size == (1000, 500) and world.landmarks[0].id == 15 and world.heading == 90


@pytest.mark.parametrize("text, line, col, message", BAD_WORLDS, ids=[m.split(":")[0] for *_, m in BAD_WORLDS])
def test_bad_worlds_get_positioned_errors(tmp_path, text, line, col, message):
    path = write(tmp_path, text, "w.yaml")
    with pytest.raises(WorldError) as e:
        load_world(path)
    got = [(d.span.line, d.span.column, d.message) for d in e.value.diagnostics]
    assert any(g[:2] == (line, col) and g[2].startswith(message) for g in got), got
    r = run_pfc("sim", "specs/quadruped.pf", "--world", path, "--headless")
    assert r.returncode == 1 and re.search(rf"{re.escape(path)}:{line}:{col}: error\[Y\d{{4}}\]:", r.stderr)
    assert "Traceback" not in r.stderr


def test_compare_runs_both_arbiters_the_same_with_one_or_two_jobs(tmp_path):
    args = ["compare", "specs/quadruped.pf", "--world", "specs/worlds/narrow_passage.yaml", "--seeds", "3",
            "--max-time", "30", "--json"]
    one = run_pfc(*args, "--jobs", "1")
    two = run_pfc(*args, "--jobs", "2", "--plot", str(tmp_path / "tracks.png"))
    assert one.returncode == 0 and two.returncode == 0, one.stderr + two.stderr
    a, b = json.loads(one.stdout), json.loads(two.stdout)
    assert a == b
    assert [(r["arbiter"], r["seed"]) for r in a["runs"]] == \
        [(arb, s) for arb in ("potential", "subsumption") for s in range(3)]
    for arbiter, row in a["summary"].items():
        runs = [r for r in a["runs"] if r["arbiter"] == arbiter]
        assert row["runs"] == 3
        assert row["success_rate"] == round(sum(r["reached_goal"] for r in runs) / 3, 3)
        assert row["mean_collisions"] == round(sum(r["collisions"] for r in runs) / 3, 2)
    assert (tmp_path / "tracks.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_prints_a_table():
    r = run_pfc("compare", "specs/quadruped.pf", "--world", "specs/worlds/narrow_passage.yaml", "--seeds", "2",
                "--max-time", "20")
    assert r.returncode == 0, r.stderr
    for label in ("success rate", "mean time (s)", "median time (s)", "collisions (mean)",
                  "path length (cm, mean)", "min clearance (cm, mean)", "reversals (mean)", "potential", "subsumption"):
        assert label in r.stdout, label


def test_clearance_agrees_with_sampling_the_footprint_outline():
    import random
    from pfc.sim.geometry import clearance, corners, point_segment
    rnd = random.Random(1)
    for _ in range(500):
        x, y, h = rnd.uniform(0, 100), rnd.uniform(0, 100), rnd.uniform(0, 360)
        seg = tuple(rnd.uniform(-20, 120) for _ in range(4))
        box = corners(x, y, h, FOOTPRINT)
        outline = [(ax + (bx - ax) * i / 100, ay + (by - ay) * i / 100)
                   for (ax, ay), (bx, by) in zip(box, box[1:] + box[:1]) for i in range(100)]
        touching = footprint_hits([seg], (), x, y, h, FOOTPRINT)
        got = clearance([seg], x, y, h, FOOTPRINT)
        assert (got == 0.0) == touching
        if not touching:
            assert abs(got - min(point_segment(px, py, *seg) for px, py in outline)) < 0.5


def test_a_mission_file_replaces_the_worlds_mission(tmp_path):
    base = ["sim", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--headless", "--json",
            "--max-time", "60"]
    plain = run_pfc(*base)
    assert plain.returncode == 0, plain.stderr
    # a world file's mission section works as a mission file: the same run
    same = run_pfc(*base, "--mission", "specs/worlds/t_junction.yaml")
    assert same.returncode == 0 and same.stdout == plain.stdout
    world = load_world(str(ROOT / "specs/worlds/t_junction.yaml"))
    first, *_, last = world.mission["route"]
    direct = write(tmp_path, f"route: [{first}, {last}]\n", "direct.yaml")
    other = run_pfc(*base, "--mission", str(direct))
    assert other.returncode == 0 and json.loads(other.stdout).keys() == json.loads(plain.stdout).keys()
    assert other.stdout != plain.stdout       # one leg straight to the last landmark: another run
    # pfc compare flies the mission file's route too, in every worker
    runs = {}
    for mission in (None, str(direct)):
        args = ["compare", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--seeds", "1",
                "--jobs", "2", "--max-time", "60", "--json"] + (["--mission", mission] if mission else [])
        r = run_pfc(*args)
        assert r.returncode == 0, r.stderr
        runs[mission] = json.loads(r.stdout)
    assert len(runs[None]["runs"]) == len(runs[str(direct)]["runs"]) == 2
    assert runs[None]["runs"] != runs[str(direct)]["runs"]


@pytest.mark.parametrize("text, line, col, message", [
    ("route: [1, 99]\n", 1, 12, "route[1]: no landmark has ID 99"),
    ("route: []\n", 1, 8, "route: "),
    ("mission:\n  route: [1, 2]\n  bearing: {\"1-2\": 0}\n", 3, 3, "mission: unknown key `bearing`"),
    ("route: [1, 2]\nbearings: {\"2-1\": 0}\n", 2, 12, "bearings: `2-1` is not a leg of the route"),
    ("route: [1, 2]\nbearings: {\"1-2\": .nan}\n", 2, 19, "bearings.1-2: "),
    ("- 1\n- 2\n", 1, 1, "expected a mapping"),
])
def test_bad_mission_files_get_positioned_errors(tmp_path, text, line, col, message):
    path = write(tmp_path, text, "mission.yaml")
    r = run_pfc("sim", "specs/quadruped.pf", "--world", "specs/worlds/paper_corridor.yaml", "--headless",
                "--mission", str(path))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert re.search(rf"{re.escape(path)}:{line}:{col}: error(\[Y\d{{4}}\])?: ", r.stderr) and message in r.stderr, r.stderr


def test_a_leg_without_a_bearing_is_a_positioned_warning_and_an_error_under_strict(tmp_path):
    path = write(tmp_path, "size: [300, 300]\nlandmarks: [{id: 1, at: [50, 50]}, {id: 2, at: [250, 250]},"
                           " {id: 3, at: [50, 250]}]\nstart: {at: [50, 50]}\n"
                           "mission:\n  route: [1, 2, 3]\n  bearings: {\"1-2\": 45}\n", "w.yaml")
    world = load_world(path)
    [w] = world.warnings
    assert (w.severity, w.span.line, w.span.column) == ("warning", 5, 17)
    assert w.message == "mission.route[2]: the leg 2-3 has no bearing: on it the compass points nowhere"
    base = ["sim", "specs/quadruped.pf", "--world", path, "--headless", "--json", "--max-time", "1"]
    plain = run_pfc(*base)
    assert plain.returncode == 0 and f"{path}:5:17: warning[Y0406]: mission.route[2]: the leg 2-3" in plain.stderr
    strict = run_pfc(*base, "--strict")
    assert strict.returncode == 1 and "errors under --strict" in strict.stderr
    # a mission file is judged the same way, at its own lines
    mission = write(tmp_path, "route: [1, 3]\n", "m.yaml")
    r = run_pfc(*base, "--mission", mission)
    assert f"{mission}:1:12: warning[Y0406]: route[1]: the leg 1-3 has no bearing" in r.stderr


def test_the_metrics_say_how_the_run_ended(package):
    world = load_world(str(ROOT / "specs/worlds/narrow_passage.yaml"))
    metrics, _ = run(package, world, seed=0, max_time=5)
    assert metrics["outcome"] == "timeout" and not metrics["reached_goal"]
    assert metrics["blocked_ticks"] == 0 and set(METRIC_KEYS) <= set(metrics)
