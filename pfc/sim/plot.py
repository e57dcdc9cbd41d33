"""Pictures of simulated runs over their world: `pfc sim --plot/--gif` and `pfc compare --plot`.

matplotlib draws with its Agg backend (no display needed); files carry no version stamp, so
the same runs give the same bytes. Lengths are the world's, in cm, on equal axes.
"""

from __future__ import annotations

import io
import math
import textwrap

from .geometry import corners

# the track's colour in each mode, by the mode's place in the spec (red is for collisions)
MODE_COLOURS = ("tab:blue", "tab:orange", "tab:purple", "tab:green", "tab:brown", "tab:pink",
                "tab:olive", "tab:cyan")
COLLISION = "red"
GIF_FRAMES = 150     # at most: a long run is sampled, so a GIF takes seconds to write
GIF_FPS = 10
GIF_DPI = 60


def pyplot():
    """matplotlib.pyplot on the Agg backend: no display needed."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def draw_world(ax, world) -> None:
    """The border, walls, obstacles, landmarks (wide and narrow beams), start and goal, on
    equal axes in cm."""
    from matplotlib.patches import Circle, Polygon

    w, h = world.size
    ax.add_patch(Polygon([(0, 0), (w, 0), (w, h), (0, h)], closed=True, fill=False, lw=2, ec="black"))
    for wall in world.walls:
        ax.plot([p[0] for p in wall], [p[1] for p in wall], color="black", lw=2)
    for ob in world.obstacles:
        ax.add_patch(Polygon(ob, closed=True, fc="0.55", ec="black"))
    for lm in world.landmarks:
        ax.add_patch(Circle(lm.at, lm.wide_radius, fc="gold", alpha=0.12, ec="goldenrod", ls="--"))
        ax.add_patch(Circle(lm.at, lm.short_radius, fc="gold", alpha=0.5, ec="goldenrod"))
        ax.annotate(f"LM {lm.id}", lm.at, xytext=(0, -14), textcoords="offset points", ha="center",
                    va="center", fontsize=8)
    ax.plot(*world.start, marker="o", ms=9, mfc="white", mec="black", mew=1.5, ls="", label="start", zorder=5)
    route = world.mission.get("route") if world.mission else None
    goal = world.landmark(route[-1]) if route else None
    if goal is not None:
        ax.plot(*goal.at, marker="*", ms=15, color="black", ls="", label=f"goal (LM {goal.id})", zorder=5)
    ax.set_xlim(-10, w + 10)
    ax.set_ylim(-10, h + 10)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")


def png(fig) -> bytes:
    out = io.BytesIO()
    fig.savefig(out, format="png", metadata={"Software": None})     # no version stamp: same runs, same bytes
    pyplot().close(fig)
    return out.getvalue()


def _segments(world, record):
    """The track as one segment per tick, from the pose before it to the pose after it."""
    points = [world.start] + [(x, y) for x, y, *_ in record]
    return [(a, b) for a, b in zip(points, points[1:])]


def run_figure(world, record, modes, title: str):
    """One run's track over the world, each tick's segment in the colour of its mode, each
    collision (an onset of contact) a red cross. `record`: `Simulation.record`; `modes`: the
    spec's modes in declaration order (their colours do not depend on the run)."""
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    plt = pyplot()
    w, h = world.size
    width = min(14.0, max(6.0, 9 * w / h + 2.5))
    fig, ax = plt.subplots(figsize=(width, 9), dpi=100)
    draw_world(ax, world)
    colour = {mode: MODE_COLOURS[i % len(MODE_COLOURS)] for i, mode in enumerate(modes)}
    ax.add_collection(LineCollection(_segments(world, record), colors=[colour[r[3]] for r in record],
                                     lw=2, capstyle="round", label="_track", zorder=3))
    hits = [(x, y) for x, y, _, _, collided in record if collided]
    ax.plot([x for x, _ in hits], [y for _, y in hits], marker="X", ms=10, color=COLLISION, mec="black",
            ls="", label=f"collision ({len(hits)})", zorder=6)
    handles = [Line2D([], [], color=colour[mode], lw=2, label=f"mode {mode}") for mode in modes]
    ax.legend(handles=handles + ax.get_legend_handles_labels()[0], loc="upper left",
              bbox_to_anchor=(1.02, 1), borderaxespad=0, fontsize=9)
    fig.suptitle("\n".join(textwrap.wrap(title, int(width * 11))), fontsize=10)   # ~11 characters an inch
    fig.tight_layout()
    return fig, ax


def run_png(world, record, modes, title: str) -> bytes:
    """`run_figure` as PNG."""
    return png(run_figure(world, record, modes, title)[0])


def run_gif(world, record, modes, footprint, title: str, period_s: float) -> bytes:
    """The run animated: the body's footprint moving along the growing track, at most
    `GIF_FRAMES` frames, each a sample of the run. The still parts are drawn once and each
    frame draws only the moving ones over them (a full redraw per frame took 20 s a run)."""
    from matplotlib.patches import Polygon
    from PIL import Image

    fig, ax = run_figure(world, record, modes, title)
    fig.set_dpi(GIF_DPI)
    track = next(c for c in ax.collections if c.get_label() == "_track")
    hits = next(line for line in ax.lines if line.get_label().startswith("collision"))
    segments, colours = _segments(world, record), track.get_colors()
    x0, y0 = world.start
    body = ax.add_patch(Polygon(corners(x0, y0, world.heading, footprint), closed=True, fc="none",
                                ec="black", lw=1.5, zorder=7))
    clock = ax.text(1.02, 0, "", transform=ax.transAxes, va="bottom", fontsize=10)     # under the legend
    moving = (track, hits, body, clock)
    for artist in moving:
        artist.set_animated(True)           # left out of the canvas's own draw
    fig.canvas.draw()
    still = fig.canvas.copy_from_bbox(fig.bbox)
    count = min(GIF_FRAMES, len(record)) or 1
    frames = []
    for n in (math.ceil(len(record) * (k + 1) / count) for k in range(count)):
        fig.canvas.restore_region(still)
        track.set_segments(segments[:n])
        track.set_colors(colours[:n])
        hit = [r for r in record[:n] if r[4]]
        hits.set_data([r[0] for r in hit], [r[1] for r in hit])
        x, y, heading, mode = record[n - 1][:4] if n else (x0, y0, world.heading, "")
        body.set_xy(corners(x, y, heading, footprint))
        clock.set_text(f"{n * period_s:.1f} s\nmode {mode}")
        for artist in moving:
            ax.draw_artist(artist)
        frames.append(Image.frombuffer("RGBA", fig.canvas.get_width_height(), fig.canvas.buffer_rgba()).convert("RGB"))
    pyplot().close(fig)
    # one palette, the last frame's (it has every colour of the run): a palette per frame
    # took most of the time
    palette = frames[-1].quantize(colors=256)
    frames = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    out = io.BytesIO()
    frames[0].save(out, format="GIF", save_all=True, append_images=frames[1:], duration=1000 // GIF_FPS, loop=0)
    return out.getvalue()
