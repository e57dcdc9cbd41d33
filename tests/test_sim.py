"""The simulator: worlds validated with positions, runs deterministic, walls never crossed,
and the robot driven by the compiled package itself."""

import json
import math
import re

import pytest

from pfc.lang.loader import load
from pfc.sim.engine import METRIC_KEYS, Simulation, compiled_controller, run
from pfc.sim.geometry import footprint_hits
from pfc.sim.world import FOOTPRINT, WorldError, load_world

from conftest import MINI, ROOT, run_pfc, write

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
    package_spec = load(str(ROOT / "specs/quadruped.pf")).spec
    world = load_world(str(path))
    for arbiter in ("potential", "subsumption"):
        metrics, trail = run(package, world, seed=3, arbiter=arbiter, max_time=60)
        assert tuple(metrics) == METRIC_KEYS
        assert metrics["arbiter"] == arbiter and metrics["seed"] == 3
        assert isinstance(metrics["reached_goal"], bool) and 0 < metrics["ticks"] <= 300      # 60 s at 0.2 s
        assert metrics["time_s"] == pytest.approx(metrics["ticks"] * 0.2)
        # how it ended agrees with the run's length: only a timeout uses all 300 ticks
        assert metrics["reached_goal"] == (metrics["outcome"] == "goal")
        assert (metrics["outcome"] == "timeout") == (metrics["ticks"] == 300)
        if metrics["outcome"] == "wedged":      # blocked in every tick of the last 5 s
            assert metrics["blocked_ticks"] >= 25
        assert metrics["collisions"] <= metrics["blocked_ticks"] <= metrics["ticks"]
        assert (metrics["min_clearance_cm"] == 0) == (metrics["blocked_ticks"] > 0)
        assert metrics["final_mode"] in {m.name for m in package_spec.modes}
        # the path length measured again from the trail the run left (its points rounded to 0.1 cm)
        assert trail[0] == tuple(world.start) and len(trail) <= metrics["ticks"] + 1
        walked = sum(math.dist(a, b) for a, b in zip(trail, trail[1:]))
        assert metrics["path_length_cm"] == pytest.approx(walked, abs=0.1 * len(trail) ** 0.5 + 0.1)
        assert json.loads(json.dumps(metrics)) == metrics


def test_same_seed_same_run_byte_for_byte(tmp_path):
    import os
    import subprocess
    from conftest import pfc_command
    outs = []
    for i in range(2):
        trace = tmp_path / f"t{i}.jsonl"
        # two processes, each hashing strings its own way: nothing may hang on a set's order
        r = subprocess.run(pfc_command() + ["sim", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml",
                                            "--headless", "--json", "--seed", "7", "--max-time", "40",
                                            "--trace", str(trace)],
                           cwd=ROOT, capture_output=True, text=True, timeout=60,
                           env={**os.environ, "PYTHONHASHSEED": str(i + 1)})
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


def test_the_seed_drives_the_noise_and_nothing_else(package):
    """Without noise (every figure of the profile's noise 0) two seeds give the same run; with the
    datasheets' noise they part at once, in the first tick's readings."""
    from pfc.sim.engine import SimProfile
    world = load_world(str(ROOT / "specs/worlds/t_junction.yaml"))
    quiet = SimProfile(distance_noise=0.0, compass_noise_deg=0.0, frame_dropout=0.0, slip=0.0)
    runs = {seed: run(package, world, seed=seed, max_time=40, profile=quiet) for seed in (7, 8)}
    (m7, trail7), (m8, trail8) = runs[7], runs[8]
    assert {**m7, "seed": 8} == m8 and trail7 == trail8 and len(trail7) > 50
    first = {seed: Simulation(package, world, seed=seed).step()[0] for seed in (7, 8)}
    assert first[7]["dist"] != first[8]["dist"]
    assert run(package, world, seed=7, max_time=40)[1] != run(package, world, seed=8, max_time=40)[1]


@pytest.mark.parametrize("spec", ["specs/quadruped.pf", "tests/specs/quadruped_before.pf"])
def test_walls_are_never_crossed_and_contacts_are_counted(spec, tmp_path):
    """The revised spec keeps clear of everything; the paper's spec as it was runs into the second
    obstacle (its front corners are blind), then into the left wall, where it is wedged, and each
    contact is counted once. Neither ever crosses a wall."""
    from pfc.sim.geometry import clearance
    loaded = load(str(ROOT / spec))
    pkg = compiled_controller(loaded.spec, loaded.sources, str(tmp_path))
    world = load_world(str(ROOT / "specs/worlds/paper_corridor.yaml"))
    sim = Simulation(pkg, world, seed=1)
    blocked = onsets = 0
    touching = False           # counted here from the footprint's clearance, not the engine's contact flag
    for _ in range(900):
        sim.step()
        blocked += sim.blocked
        assert 0 < sim.x < world.size[0] and 0 < sim.y < world.size[1]
        assert not footprint_hits(world.segments, world.obstacles, sim.x, sim.y, sim.heading, sim.footprint)
        # a contact begins with a blocked tick and lasts until the body is 0.5 cm clear
        if sim.blocked:
            onsets += not touching
            touching = True
        elif touching:
            touching = clearance(world.segments, sim.x, sim.y, sim.heading, sim.footprint) < 0.5
        if sim.done:
            break
    assert blocked == sim.blocked_ticks and sim.collisions == onsets
    if spec == "specs/quadruped.pf":
        assert sim.collisions == 0 and sim.blocked_ticks == 0 and sim.min_clear > 0
    else:
        # the obstacle, then the wall (the contacts themselves are counted independently above)
        assert sim.collisions >= 2 and sim.outcome == "wedged" and sim.min_clear == 0.0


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


def _modes_and_landmarks_seen(trace):
    """Per tick of a trace: the mode, and the IDs of the landmarks the receivers got a frame of."""
    out = []
    for line in trace.read_text().splitlines()[1:]:
        t = json.loads(line)
        frames = [f for r in t["readings"]["ir"] if r for f in (r if isinstance(r, list) else [r])]
        out.append((t["decision"]["mode"], {f["id"] for f in frames}))
    return out


def test_a_mission_file_replaces_the_worlds_mission(tmp_path):
    """The world's route is 1, 2, 3; a mission file's 1, 3 makes landmark 2 no leg's: its beam
    still reaches the receivers, but the controller follows the leg's landmark only, so the
    robot never leaves `Blindness` for `Found` (within 60 s it gets nowhere near landmark 3)."""
    base = ["sim", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--headless", "--json",
            "--max-time", "60"]
    plain = run_pfc(*base, "--trace", str(tmp_path / "plain.jsonl"))
    assert plain.returncode == 0, plain.stderr
    # a world file's mission section works as a mission file: the same run
    same = run_pfc(*base, "--mission", "specs/worlds/t_junction.yaml")
    assert same.returncode == 0 and same.stdout == plain.stdout
    world = load_world(str(ROOT / "specs/worlds/t_junction.yaml"))
    first, *_, last = world.mission["route"]
    assert (first, last) == (1, 3)
    direct = write(tmp_path, f"route: [{first}, {last}]\n", "direct.yaml")
    other = run_pfc(*base, "--mission", str(direct), "--trace", str(tmp_path / "direct.jsonl"))
    assert other.returncode == 0 and json.loads(other.stdout).keys() == json.loads(plain.stdout).keys()
    seen_plain = _modes_and_landmarks_seen(tmp_path / "plain.jsonl")
    seen_direct = _modes_and_landmarks_seen(tmp_path / "direct.jsonl")
    found = next(i for i, (mode, _) in enumerate(seen_plain) if mode == "Found")
    assert 2 in seen_plain[found][1] and all(mode == "Blindness" for mode, _ in seen_plain[:found])
    assert any(2 in ids for _, ids in seen_direct) and all(mode == "Blindness" for mode, _ in seen_direct)
    assert not any(3 in ids for _, ids in seen_direct)
    assert (json.loads(plain.stdout)["final_mode"], json.loads(other.stdout)["final_mode"]) == ("Found", "Blindness")
    # pfc compare flies the mission file's route too, in every worker, as `pfc sim` does
    runs = {}
    for mission in (None, str(direct)):
        args = ["compare", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--seeds", "1",
                "--jobs", "2", "--max-time", "60", "--json"] + (["--mission", mission] if mission else [])
        r = run_pfc(*args)
        assert r.returncode == 0, r.stderr
        runs[mission] = json.loads(r.stdout)
    assert [(r["arbiter"], r["final_mode"]) for r in runs[None]["runs"]] == [("potential", "Found"),
                                                                             ("subsumption", "Found")]
    assert [(r["arbiter"], r["final_mode"]) for r in runs[str(direct)]["runs"]] == [("potential", "Blindness"),
                                                                                    ("subsumption", "Blindness")]
    assert runs[None]["runs"][0] == json.loads(plain.stdout) and runs[str(direct)]["runs"][0] == json.loads(other.stdout)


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


def test_the_package_cache_keeps_the_packages_used_last(tmp_path, monkeypatch):
    """Every spec compiled for a run stays in the cache until it is among the least recently
    used: a long tune compiles one per candidate."""
    import os
    import time

    from pfc.sim import engine

    monkeypatch.setattr(engine, "CACHED_PACKAGES", 2)
    cache = tmp_path / "cache"

    def compiled(go):
        loaded = load(write(tmp_path, MINI.replace("const GO = 6", f"const GO = {go}"), f"go{go}.pf"))
        time.sleep(0.01)                   # mtimes apart
        return compiled_controller(loaded.spec, loaded.sources, str(cache)).__name__

    a, b = compiled(1), compiled(2)
    assert sorted(os.listdir(cache)) == sorted([".lock", a, b])
    assert compiled(1) == a                 # used again: now the most recent
    c = compiled(3)
    assert sorted(os.listdir(cache)) == sorted([".lock", a, c])
    assert len({a, b, c}) == 3
