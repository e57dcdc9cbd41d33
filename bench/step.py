#!/usr/bin/env python3
"""Microseconds per `step()`: the compiled quadruped controller against the hand-written
reference implementation of the paper's method (tests/reference_quadruped.py), on the same
recorded reading sequences (the readings a simulated run produced), in the same process.

    python bench/step.py            # one line per world
    python bench/step.py --json     # one JSON object, for bench/run_all

pfc has no interpreter of the spec model: the compiled package is the only way it runs a spec
(the simulator and the exhaustive checks run the compiled code too), so there is no third column.
"""

import argparse
import json
import os
import statistics
import sys
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path[:0] = [os.path.join(ROOT, "generated"), os.path.join(ROOT, "tests"), ROOT]

from quadruped import Controller  # noqa: E402
from reference_quadruped import Reference  # noqa: E402

from pfc.lang.loader import load  # noqa: E402
from pfc.sim.engine import Simulation, compiled_controller  # noqa: E402
from pfc.sim.world import load_world  # noqa: E402


def recorded(world_name: str, seeds=range(3), ticks=2000):
    loaded = load(os.path.join(ROOT, "specs", "quadruped.pf"))
    package = compiled_controller(loaded.spec, loaded.sources)
    world = load_world(os.path.join(ROOT, "specs", "worlds", f"{world_name}.yaml"))
    runs = []
    for seed in seeds:
        sim = Simulation(package, world, seed=seed)
        runs.append((world.mission, [sim.step()[0] for _ in range(ticks)]))
    return runs


def timings(make, runs, repeat=3):
    samples = []
    for _ in range(repeat):
        for mission, readings in runs:
            ctl = make(mission)
            step = ctl.step
            for r in readings:
                start = time.perf_counter_ns()
                step(r)
                samples.append(time.perf_counter_ns() - start)
    samples.sort()
    return statistics.median(samples) / 1000, samples[int(len(samples) * 0.99)] / 1000


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    figures = {}
    for world in ("paper_corridor", "t_junction"):
        runs = recorded(world)
        n = sum(len(r) for _, r in runs)
        compiled = timings(lambda m: Controller(m), runs)
        reference = timings(lambda m: Reference(m), runs)
        figures[world] = {"readings": n, "compiled_median_us": compiled[0], "compiled_p99_us": compiled[1],
                          "hand_written_median_us": reference[0], "hand_written_p99_us": reference[1],
                          "ratio": reference[0] / compiled[0]}
        if not args.json:
            print(f"{world} ({n} readings x 3): compiled median {compiled[0]:.1f} us, p99 {compiled[1]:.1f} us | "
                  f"hand-written median {reference[0]:.1f} us, p99 {reference[1]:.1f} us | "
                  f"ratio {reference[0] / compiled[0]:.2f}x")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
