"""`pfc sim --plot/--gif`: one run's track over its world, coloured by mode, collisions marked."""

import io

import pytest
from matplotlib.colors import to_rgba
from PIL import Image

from pfc.lang.loader import load
from pfc.sim import plot
from pfc.sim.engine import compiled_controller, footprint_of, run
from pfc.sim.world import load_world

from conftest import ROOT, run_pfc


@pytest.fixture(scope="module")
def collided(tmp_path_factory):
    """The paper's spec as it was, on the corridor: it runs into obstacles (tests/test_sim.py)
    and switches mode when it sees the goal's landmark."""
    loaded = load(str(ROOT / "tests/specs/quadruped_before.pf"))
    package = compiled_controller(loaded.spec, loaded.sources, str(tmp_path_factory.mktemp("pkg")))
    world = load_world(str(ROOT / "specs/worlds/paper_corridor.yaml"))
    record = []
    metrics, _ = run(package, world, seed=0, max_time=300, record=record)
    return package, world, metrics, record


def test_the_record_has_one_pose_per_tick_and_every_collision(collided):
    package, world, metrics, record = collided
    assert len(record) == metrics["ticks"]
    assert sum(r[4] for r in record) == metrics["collisions"] >= 1
    assert record[-1][3] == metrics["final_mode"]


def test_the_track_is_coloured_by_mode_and_each_collision_marked(collided):
    package, world, metrics, record = collided
    modes = package.tables.MODES
    fig, ax = plot.run_figure(world, record, modes, "t")
    track = next(c for c in ax.collections if c.get_label() == "_track")
    segments = track.get_segments()
    assert len(segments) == len(record) and tuple(segments[0][0]) == world.start
    seen = {r[3] for r in record}
    assert len(seen) > 1                                   # the test tells modes apart
    expected = [to_rgba(plot.MODE_COLOURS[modes.index(r[3])]) for r in record]
    assert [tuple(c) for c in track.get_colors()] == expected
    hits = next(line for line in ax.lines if line.get_label().startswith("collision"))
    assert list(zip(hits.get_xdata(), hits.get_ydata())) == [(r[0], r[1]) for r in record if r[4]]
    assert len(hits.get_xdata()) == metrics["collisions"]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [f"mode {m}" for m in modes] + ["start", "goal (LM 2)", f"collision ({metrics['collisions']})"]
    assert ax.get_aspect() == 1.0 and ax.get_xlabel() == "x (cm)" and ax.get_ylabel() == "y (cm)"
    plot.pyplot().close(fig)


def test_png_and_gif_are_the_same_bytes_for_the_same_run(collided):
    package, world, metrics, record = collided
    first = plot.run_png(world, record, package.tables.MODES, "t")
    assert first == plot.run_png(world, record, package.tables.MODES, "t")
    gif = plot.run_gif(world, record, package.tables.MODES, footprint_of(package.tables), "t", 0.2)
    frames = Image.open(io.BytesIO(gif))
    assert frames.n_frames == plot.GIF_FRAMES        # a long run is sampled, never more frames
    assert gif == plot.run_gif(world, record, package.tables.MODES, footprint_of(package.tables), "t", 0.2)


def test_cli_writes_a_png_and_a_gif(tmp_path):
    png, gif = tmp_path / "run.png", tmp_path / "run.gif"
    r = run_pfc("sim", "specs/quadruped.pf", "--world", "specs/worlds/u_trap.yaml", "--headless",
                "--max-time", "20", "--plot", str(png), "--gif", str(gif))
    assert r.returncode == 0, r.stderr
    data = png.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    width, height = Image.open(io.BytesIO(data)).size
    assert 400 <= width <= 2000 and 400 <= height <= 2000
    frames = Image.open(gif)
    assert frames.format == "GIF" and 1 < frames.n_frames <= plot.GIF_FRAMES


def test_cli_a_picture_that_cannot_be_written_is_a_usage_error(tmp_path):
    target = tmp_path / "no such folder" / "run.png"
    r = run_pfc("sim", "specs/quadruped.pf", "--world", "specs/worlds/u_trap.yaml", "--headless",
                "--max-time", "2", "--plot", str(target))
    assert r.returncode == 2 and "cannot write" in r.stderr and not target.parent.exists()
