"""The simulator's kernel compiled (setup.py, Cython) and interpreted: one source, the same runs.

The install this suite runs on has compiled `pfc/sim/geometry.py` and `pfc/sim/engine.py`, so
every other simulator test exercises the extensions; here the interpreted sources are held to
them byte for byte, a stale extension is shown to give way to its edited source, and the
simulator's own normal deviates are held to the standard library's.
"""

import functools
import json
import os
import random
import shutil
import subprocess
import sys
from pathlib import Path

from hypothesis import given, settings, strategies as st

import pfc.sim
from pfc.lang.loader import load
from pfc.sim import engine, geometry
from pfc.sim.engine import Simulation, compiled_controller
from pfc.sim.world import load_world

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"
RUN = """
import io, json, sys
from pfc.lang.loader import load
from pfc.sim.engine import compiled_controller, run
from pfc.sim.world import load_world
import pfc.sim
out = {"compiled": list(pfc.sim.COMPILED), "runs": []}
for spec, world in [("quadruped", "paper_corridor"), ("quadruped", "cluttered_hall"), ("wheeled", "u_trap"),
                    ("hexapod", "route_turn")]:
    loaded = load("specs/%s.pf" % spec)
    package = compiled_controller(loaded.spec, loaded.sources)
    for seed in (0, 5):
        trace, record = io.StringIO(), []
        metrics, trail = run(package, load_world("specs/worlds/%s.yaml" % world), seed=seed, max_time=150,
                             trace=trace, record=record)
        out["runs"].append([trace.getvalue(), metrics, trail, record])
print(json.dumps(out))
"""


def run_python(code: str, pure: bool, path: str | None = None) -> str:
    env = {k: v for k, v in os.environ.items() if k != "PFC_PURE_PYTHON"}
    if pure:
        env["PFC_PURE_PYTHON"] = "1"
    if path:
        env["PYTHONPATH"] = path
    done = subprocess.run([sys.executable, "-c", code], cwd=path or ROOT, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_this_install_runs_the_compiled_kernel():
    # a machine with a C compiler (README's set-up, CI) builds both; if this fails, the install
    # printed why ("pfc: the simulator is not compiled ...") and everything ran interpreted
    assert pfc.sim.COMPILED == ("geometry", "engine"), "the simulator's kernel was not compiled at install"
    assert not engine.__file__.endswith(".py") and not geometry.__file__.endswith(".py")


def test_compiled_and_interpreted_runs_are_identical_byte_for_byte():
    compiled, interpreted = json.loads(run_python(RUN, pure=False)), json.loads(run_python(RUN, pure=True))
    assert compiled.pop("compiled") == ["geometry", "engine"] and interpreted.pop("compiled") == []
    assert json.dumps(compiled) == json.dumps(interpreted)          # traces as text: every digit
    runs = compiled["runs"]
    assert len(runs) == 8 and all(trace.count("\n") == metrics["ticks"] + 1 for trace, metrics, _, _ in runs)
    assert any(metrics["reached_goal"] for _, metrics, _, _ in runs)       # runs that go somewhere


def copy_of_pfc(tmp_path: Path) -> Path:
    shutil.copytree(ROOT / "pfc", tmp_path / "pfc", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path / "pfc"


WHICH = "import pfc.sim, pfc.sim.engine as e, pfc.sim.geometry as g; print(','.join(pfc.sim.COMPILED) or '-', e.__file__, g.__file__)"


def test_an_edited_source_runs_instead_of_its_stale_extension(tmp_path):
    copy = copy_of_pfc(tmp_path)
    fresh = run_python(WHICH, pure=False, path=str(tmp_path)).split()
    assert fresh[0] == "geometry,engine" and all(f.startswith(str(copy)) for f in fresh[-2:])
    assert not any(f.endswith(".py") for f in fresh[-2:])
    with open(copy / "sim" / "engine.py", "a") as f:
        f.write("\nEDITED = True\n")
    stale = run_python(WHICH + "; print(e.EDITED)", pure=False, path=str(tmp_path)).split()
    assert stale[0] == "geometry" and stale[1].endswith("engine.py") and stale[-1] == "True"
    assert not stale[2].endswith(".py")                 # geometry's extension is still current
    # geometry edited: engine's extension calls geometry's compiled functions, so both run from source
    with open(copy / "sim" / "geometry.py", "a") as f:
        f.write("\nEDITED = True\n")
    both = run_python(WHICH, pure=False, path=str(tmp_path)).split()
    assert both[0] == "-" and both[1].endswith("engine.py") and both[2].endswith("geometry.py")
    # no record of the build at all: nothing can be trusted, every module from its source
    (copy / "sim" / "compiled.json").unlink()
    assert run_python(WHICH, pure=False, path=str(tmp_path)).split()[0] == "-"


def test_pfc_pure_python_runs_the_sources():
    out = run_python(WHICH, pure=True).split()
    assert out[0] == "-" and out[1].endswith("engine.py") and out[2].endswith("geometry.py")


@functools.lru_cache(maxsize=1)
def quadruped():
    loaded = load(SPECS / "quadruped.pf")
    return compiled_controller(loaded.spec, loaded.sources)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32), sigmas=st.lists(st.sampled_from([0.025, 2.5, 0.05, 1.0]), min_size=1,
                                                     max_size=25))
def test_the_simulators_gauss_is_the_standard_librarys(seed, sigmas):
    sim = Simulation(quadruped(), load_world(str(SPECS / "worlds" / "paper_corridor.yaml")), seed=seed)
    reference = random.Random(seed)
    assert [sim.gauss(s) for s in sigmas] == [reference.gauss(0, s) for s in sigmas]
    assert sim.rng.random() == reference.random()          # and the two streams stay in step


# ---------------------------------------------------------------- the kernel's shortcuts, each
# against what it stands for

finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=3000, deadline=None)
@given(st.one_of(finite, st.floats(-2000, 2000), st.integers(-40000, 40000).map(lambda n: n / 20),
                 st.integers(-40000, 40000).map(lambda n: n / 100), st.sampled_from(
                     [0.05, 0.15, 0.25, 2.675, -0.04, -0.05, 0.0, -0.0, 81.0, 80.95, 1e300, 5e-324,
                      float("nan"), float("inf"), -float("inf"), 123456789.05, 1e9, -1e9])))
def test_tenths_is_round_to_one_digit_to_the_last_bit(v):
    assert repr(geometry.tenths(v)) == repr(round(v, 1))          # repr: the sign of zero, NaN


segment = st.tuples(*[st.floats(-300, 1300, allow_nan=False)] * 4)


@settings(max_examples=300, deadline=None)
@given(segments=st.lists(segment, min_size=1, max_size=40), x=st.floats(-400, 1400), y=st.floats(-400, 1400),
       radius=st.floats(0, 400), cell=st.sampled_from([20.0, 50.0, 137.0]))
def test_the_grids_two_lookups_find_the_same_segments(segments, x, y, radius, cell):
    grid = geometry.Grid(segments, cell)
    # the cells of the square around (x, y), as the grid buckets them; then the spans' way
    by_cells = set()
    for cx in range(int((x - radius) // cell), int((x + radius) // cell) + 1):
        for cy in range(int((y - radius) // cell), int((y + radius) // cell) + 1):
            by_cells.update(grid.cells.get((cx, cy), ()))
    expected = [segments[i] for i in sorted(by_cells)]
    assert grid.near(x, y, radius) == expected
    # and what it is for: every segment within `radius` is among them
    assert all(s in expected for s in segments if geometry.point_segment(x, y, *s) <= radius)
    grid.segments = grid.segments + [(1e6, 1e6, 1e6, 1e6)] * 2000     # more segments than cells:
    grid.spans = grid.spans + [(10**9,) * 4] * 2000                   # the other path, same answer
    assert grid.near(x, y, radius) == expected
