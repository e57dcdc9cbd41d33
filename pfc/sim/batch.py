"""`pfc compare`: both arbiters over many seeds, in parallel processes, summarised and plotted.

Each job compiles nothing: the parent compiles the spec once into a package folder and the
workers import it from there, so every run drives the same compiled code.
"""

from __future__ import annotations

import os
import statistics
from concurrent.futures import ProcessPoolExecutor

from .engine import OUTCOMES

ARBITERS = ("potential", "subsumption")
COLOURS = {"goal": "tab:blue", "wedged": "tab:orange", "timeout": "tab:red"}   # the tracks, by outcome


def _one(args):
    """One run: (metrics, trail, its coverage data or None)."""
    package_root, package_name, world, seed, arbiter, max_time, covered = args
    import importlib
    import sys

    from .engine import run

    if package_root not in sys.path:
        sys.path.insert(0, package_root)
    package = importlib.import_module(package_name)
    recorder = None
    if covered:
        from ..coverage import Recorder
        recorder = Recorder()
    metrics, trail = run(package, world, seed=seed, arbiter=arbiter, max_time=max_time, recorder=recorder)
    return metrics, trail, recorder.data if recorder else None


def compare(package, world, seeds: int, jobs: int = 1, max_time: float = 300.0, progress=None, recorder=None):
    """[(metrics, trail)] for every (arbiter, seed), in a fixed order whatever the job count.
    The world goes to the workers as it is (its mission possibly replaced by --mission).
    `recorder` (a `pfc.coverage.Recorder`): each run records its own coverage, summed into it."""
    root = os.path.dirname(package.__path__[0])
    work = [(root, package.__name__, world, seed, arbiter, max_time, recorder is not None)
            for arbiter in ARBITERS for seed in range(seeds)]
    results = []

    def done(result):
        metrics, trail, data = result
        if recorder is not None:
            recorder.add(data)
        results.append((metrics, trail))
        if progress:
            progress()

    if jobs <= 1:
        for item in work:
            done(_one(item))
        return results
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for result in pool.map(_one, work, chunksize=max(1, len(work) // (jobs * 8))):
            done(result)
    return results


def summarise(results) -> dict:
    """Per arbiter: success rate and the means and medians the paper's comparison needs."""
    out = {}
    for arbiter in ARBITERS:
        runs = [m for m, _ in results if m["arbiter"] == arbiter]
        if not runs:
            continue
        times = [m["time_s"] for m in runs if m["reached_goal"]]
        clear = [m["min_clearance_cm"] for m in runs if m["min_clearance_cm"] is not None]
        out[arbiter] = {
            "runs": len(runs),
            "success_rate": round(sum(m["reached_goal"] for m in runs) / len(runs), 3),
            "mean_time_s": round(statistics.fmean(times), 2) if times else None,
            "median_time_s": round(statistics.median(times), 2) if times else None,
            "mean_collisions": round(statistics.fmean(m["collisions"] for m in runs), 2),
            "mean_path_length_cm": round(statistics.fmean(m["path_length_cm"] for m in runs), 1),
            "mean_min_clearance_cm": round(statistics.fmean(clear), 1) if clear else None,
            "mean_reversals": round(statistics.fmean(m["reversals"] for m in runs), 2),
            "mean_blocked_ticks": round(statistics.fmean(m["blocked_ticks"] for m in runs), 2),
            "outcomes": {o: sum(m["outcome"] == o for m in runs) for o in OUTCOMES},
        }
    return out


def plot(world, results, title: str) -> bytes:
    """Both arbiters' tracks over the world, side by side (like the paper's Fig. 10 and 11), as PNG."""
    from .plot import draw_world, png, pyplot

    w, h = world.size
    fig, axes = pyplot().subplots(1, 2, figsize=(max(6.0, 2 * 8 * w / h + 1.5), 9), dpi=110, sharey=True)
    for ax, arbiter in zip(axes, ARBITERS):
        draw_world(ax, world)
        runs = [(m, t) for m, t in results if m["arbiter"] == arbiter]
        for m, trail in runs:
            xs, ys = zip(*trail)
            ax.plot(xs, ys, lw=0.9, alpha=0.6, color=COLOURS[m["outcome"]])
        counts = {o: sum(m["outcome"] == o for m, _ in runs) for o in OUTCOMES}
        ax.set_title({"potential": "PF method", "subsumption": "subsumption"}[arbiter] +
                     f"\n{counts['goal']} goal (blue), {counts['wedged']} wedged (orange),\n"
                     f"{counts['timeout']} timeout (red)", fontsize=9)
    axes[1].set_ylabel("")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return png(fig)
