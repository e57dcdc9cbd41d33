"""Many runs of one spec (`pfc compare`, `pfc tune`), summarised and plotted.

A run is a task that carries everything it needs: the spec's text (every file), a world, a
seed and an arbiter, giving metrics. A worker loads and compiles the text itself (once per
process and spec), so the same tasks run alike in this process, in local processes or on a
Dask cluster, with the same results byte for byte: the compiler and the simulator are
deterministic.
"""

from __future__ import annotations

import hashlib
import statistics
import sys
from collections import OrderedDict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

from .engine import OUTCOMES

ARBITERS = ("potential", "subsumption")
COLOURS = {"goal": "tab:blue", "wedged": "tab:orange", "timeout": "tab:red"}   # the tracks, by outcome


@dataclass(frozen=True)
class Task:
    """One run. `sources`: (path, text) of every file of the spec, as `Loaded.sources` has them."""
    sources: tuple[tuple[str, str], ...]
    root: str
    world: object              # a pfc.sim.world.World
    seed: int
    arbiter: str | None = None
    max_time: float = 600.0
    covered: bool = False      # record coverage
    trail: bool = True         # keep the track (plots); a tune's scoring runs do without


class TaskError(Exception):
    """A task whose spec does not load: the parent checked it, so the worker's copy differs."""


_PACKAGES: OrderedDict = OrderedDict()      # per process: the newest compiled specs
_KEEP = 4


def _package(sources, root):
    key = hashlib.sha256(repr((root, sources)).encode()).hexdigest()
    package = _PACKAGES.get(key)
    if package is None:
        from ..lang.loader import load
        from .engine import compiled_controller

        loaded = load(root, sources=dict(sources))
        if loaded.spec is None:
            raise TaskError(f"{root}: the spec sent with the task does not load: "
                            + "; ".join(d.message for d in loaded.diagnostics[:3]))
        package = _PACKAGES[key] = compiled_controller(loaded.spec, loaded.sources)
        while len(_PACKAGES) > _KEEP:           # a tune compiles a spec per candidate
            _, old = _PACKAGES.popitem(last=False)
            for name in [n for n in sys.modules if n == old.__name__ or n.startswith(old.__name__ + ".")]:
                del sys.modules[name]
    _PACKAGES.move_to_end(key)
    return package


def execute(task: Task):
    """Run one task: (metrics, trail or None, coverage data or None)."""
    from .engine import run

    package = _package(task.sources, task.root)
    recorder = None
    if task.covered:
        from ..coverage import Recorder
        recorder = Recorder()
    metrics, trail = run(package, task.world, seed=task.seed, arbiter=task.arbiter, max_time=task.max_time,
                         recorder=recorder)
    return metrics, trail if task.trail else None, recorder.data if recorder else None


class Local:
    """Tasks in this process (jobs 1) or in `jobs` local processes, kept for the pool's life."""

    def __init__(self, jobs: int = 1):
        self.jobs = jobs
        self._pool = ProcessPoolExecutor(max_workers=jobs) if jobs > 1 else None

    def map(self, tasks, progress=None) -> list:
        """Each task's result, in the tasks' order; `progress()` after each one."""
        results = []
        if self._pool is None:
            stream = map(execute, tasks)
        else:
            stream = self._pool.map(execute, tasks, chunksize=max(1, len(tasks) // (self.jobs * 8)))
        for result in stream:
            results.append(result)
            if progress:
                progress()
        return results

    def close(self):
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)


class ClusterError(Exception):
    pass


class Cluster:
    """Tasks on a Dask distributed cluster: `address` is its scheduler's (tcp://HOST:PORT).
    The workers need pfc installed (the same version: the compiler's output is what they run)."""

    def __init__(self, address: str, timeout: float = 10.0):
        try:
            from distributed import Client
        except ImportError:
            raise ClusterError("running on a Dask cluster needs dask's `distributed`: "
                               "pip install 'pfc[cluster]'") from None
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError) as e:
            raise ClusterError(f"cannot reach the Dask scheduler at {address}: {e}") from None
        self.address = address

    def map(self, tasks, progress=None) -> list:
        from distributed import as_completed

        try:
            futures = self.client.map(execute, tasks, pure=False)
            for _ in as_completed(futures, loop=self.client.loop):
                if progress:
                    progress()
            return self.client.gather(futures)
        except Exception as e:           # a worker lost, the scheduler gone, a task that raised there
            raise ClusterError(f"a run failed on the cluster at {self.address}: {type(e).__name__}: {e}") from None

    def close(self):
        self.client.close()


def pool(jobs: int = 1, scheduler: str | None = None):
    """Where tasks run: the Dask cluster at `scheduler`, or `jobs` local processes."""
    return Cluster(scheduler) if scheduler else Local(jobs)


def tasks_of(loaded, world, seeds, arbiters=ARBITERS, max_time: float = 600.0, covered=False, trail=True,
             root_text: str | None = None):
    """The runs of `loaded` (a pfc.lang.loader.Loaded) on `world`, by arbiter then seed; its root
    file's text replaced by `root_text` when given (a tune's candidate)."""
    root = loaded.spec.path
    sources = dict(loaded.sources)
    if root_text is not None:
        sources[root] = root_text
    sources = tuple(sorted(sources.items()))
    return [Task(sources, root, world, seed, arbiter, max_time, covered, trail)
            for arbiter in arbiters for seed in range(seeds)]


def compare(loaded, world, seeds: int, runner=None, max_time: float = 600.0, progress=None, recorder=None):
    """[(metrics, trail)] for every (arbiter, seed), in a fixed order wherever they run.
    The world goes to the workers as it is (its mission possibly replaced by --mission).
    `recorder` (a `pfc.coverage.Recorder`): each run records its own coverage, summed into it."""
    work = tasks_of(loaded, world, seeds, max_time=max_time, covered=recorder is not None)
    own = runner is None
    runner = runner or Local(1)
    try:
        results = runner.map(work, progress)
    finally:
        if own:
            runner.close()
    for _, _, data in results:
        if recorder is not None:
            recorder.add(data)
    return [(metrics, trail) for metrics, trail, _ in results]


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
    names = {"potential": "PF method", "subsumption": "subsumption"}
    return plot_panels(world, [(names[a], [(m, t) for m, t in results if m["arbiter"] == a]) for a in ARBITERS], title)


def plot_panels(world, panels, title: str) -> bytes:
    """Side by side, one panel per (label, [(metrics, trail)]): the tracks coloured by outcome."""
    from .plot import draw_world, png, pyplot

    w, h = world.size
    n = len(panels)
    fig, axes = pyplot().subplots(1, n, figsize=(max(3.0 * n, n * 8 * w / h + 1.5), 9), dpi=110,
                                  sharey=True, squeeze=False)
    for ax, (label, runs) in zip(axes[0], panels):
        draw_world(ax, world)
        for m, trail in runs:
            xs, ys = zip(*trail)
            ax.plot(xs, ys, lw=0.9, alpha=0.6, color=COLOURS[m["outcome"]])
        counts = {o: sum(m["outcome"] == o for m, _ in runs) for o in OUTCOMES}
        ax.set_title(f"{label}\n{counts['goal']} goal (blue), {counts['wedged']} wedged (orange),\n"
                     f"{counts['timeout']} timeout (red)", fontsize=9)
    for ax in axes[0][1:]:
        ax.set_ylabel("")
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return png(fig)
