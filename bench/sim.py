#!/usr/bin/env python3
"""Headless simulator speed on paper_corridor, and `pfc compare` wall time; print the figures.

    python bench/sim.py              # ticks per second, one core, best of 3 per seed
    python bench/sim.py --builds     # the compiled kernel and the interpreted one, interleaved
    python bench/sim.py --compare    # and 100 seeds x 2 arbiters with 1 and 2 jobs
    python bench/sim.py --json       # one JSON object, for bench/run_all

`--builds` runs this script again in subprocesses, with and without PFC_PURE_PYTHON, one after
the other for 3 rounds, and reports each build's median and the median of the rounds' ratios:
the interpreted simulator is what a machine without a C compiler runs (README, "Set-up").
"""

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

import pfc.sim  # noqa: E402
from pfc.lang.loader import load  # noqa: E402
from pfc.sim.engine import compiled_controller, run  # noqa: E402
from pfc.sim.world import load_world  # noqa: E402


def ticks_per_second(seeds: int = 5, runs: int = 3, max_time: float = 600, say=lambda *a: None):
    """(ticks/s, ticks): the paper's spec on paper_corridor, all ticks over the sum of each
    seed's best time of `runs`. bench/irsim.py measures pfc's side with this too."""
    loaded = load(os.path.join(ROOT, "specs", "quadruped.pf"))
    package = compiled_controller(loaded.spec, loaded.sources)
    world = load_world(os.path.join(ROOT, "specs", "worlds", "paper_corridor.yaml"))
    total_ticks = total_time = 0.0
    for seed in range(seeds):
        best = None
        for _ in range(runs):
            start = time.perf_counter()
            metrics, _ = run(package, world, seed=seed, max_time=max_time)
            elapsed = time.perf_counter() - start
            best = elapsed if best is None or elapsed < best else best
        total_ticks += metrics["ticks"]
        total_time += best
        say(f"seed {seed}: {metrics['ticks']:5d} ticks, {metrics['ticks'] / best:8.0f} ticks/s")
    return total_ticks / total_time, int(total_ticks)


def builds(rounds: int = 3) -> dict:
    """Both builds' ticks/s, each in its own process, alternating: medians, and the median ratio."""
    seen = {"compiled": [], "interpreted": []}
    for _ in range(rounds):
        for build in seen:
            env = {k: v for k, v in os.environ.items() if k != "PFC_PURE_PYTHON"}
            if build == "interpreted":
                env["PFC_PURE_PYTHON"] = "1"
            out = subprocess.run([sys.executable, os.path.abspath(__file__), "--json"], cwd=ROOT, env=env,
                                 check=True, capture_output=True, text=True).stdout
            figure = json.loads(out)
            if (build == "compiled") != bool(figure["compiled"]):
                raise SystemExit(f"bench/sim.py: no {build} build to measure (pfc.sim.COMPILED = {figure['compiled']})")
            seen[build].append(figure["ticks_per_s"])
    ratios = sorted(c / i for c, i in zip(seen["compiled"], seen["interpreted"]))
    return {"compiled_ticks_per_s": sorted(seen["compiled"])[rounds // 2],
            "interpreted_ticks_per_s": sorted(seen["interpreted"])[rounds // 2], "ratio": ratios[rounds // 2]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--compare", action="store_true")
    ap.add_argument("--builds", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    say = (lambda *a: None) if args.json else print
    figures = {}
    figures["compiled"] = list(pfc.sim.COMPILED)
    figures["ticks_per_s"], _ = ticks_per_second(say=say)
    build = "compiled kernel" if pfc.sim.COMPILED else "interpreted"
    say(f"paper_corridor, potential arbiter: {figures['ticks_per_s']:.0f} ticks/s on one core ({build})")
    if args.builds:
        figures["builds"] = builds()
        b = figures["builds"]
        say(f"interleaved, 3 rounds: compiled {b['compiled_ticks_per_s']:.0f} ticks/s, interpreted "
            f"{b['interpreted_ticks_per_s']:.0f} ticks/s (medians), {b['ratio']:.2f}x")
    if args.compare:
        for jobs in (1, 2):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "pfc.cli", "compare", "specs/quadruped.pf", "--world",
                            "specs/worlds/paper_corridor.yaml", "--seeds", "100", "--jobs", str(jobs), "--json"],
                           cwd=ROOT, check=True, capture_output=True)
            figures[f"compare_{jobs}_jobs_s"] = time.perf_counter() - start
            say(f"pfc compare, 100 seeds x 2 arbiters, {jobs} job(s): {figures[f'compare_{jobs}_jobs_s']:.1f} s")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
