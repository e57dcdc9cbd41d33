#!/usr/bin/env python3
"""Microseconds per `step()`: the compiled quadruped controller (its specialised step.py), the
table interpreter it is tested against (pfc/runtime/engine.py), the plain hand-written oracle
of the tests (tests/reference_quadruped.py), and a lean hand-written PF controller from
outside the project (../shared/peers/naive_pf.py: dicts, no tables, no mission legs or
compass bearing, no reading checks), on the same recorded reading sequences (the readings a
simulated run of specs/quadruped.pf produced), in one process, interleaved.

Each round times every controller over every sequence in turn (a whole sequence between two
clock reads, so the clock costs nothing per step); the figure is the median over rounds, and
the ratio is taken within each round, then its median reported. With `--callgrind`, and
valgrind installed, it also counts instructions per step (the difference between 0 and N steps
of a fresh interpreter, so start-up cancels).

    python bench/step.py            # one line per controller
    python bench/step.py --json     # one JSON object, for bench/run_all
    python bench/step.py --callgrind
"""

import argparse
import json
import os
import pickle
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
PEERS = os.path.join(ROOT, "..", "shared", "peers")
sys.path[:0] = [os.path.join(ROOT, "generated"), os.path.join(ROOT, "tests"), ROOT]

from quadruped import Controller  # noqa: E402
from quadruped import tables  # noqa: E402
from reference_quadruped import Reference  # noqa: E402

from pfc.lang.loader import load  # noqa: E402
from pfc.runtime.engine import Engine  # noqa: E402
from pfc.sim.engine import Simulation, compiled_controller  # noqa: E402
from pfc.sim.world import load_world  # noqa: E402


def recorded(world_name: str = "paper_corridor", seeds=range(3), ticks=2000):
    loaded = load(os.path.join(ROOT, "specs", "quadruped.pf"))
    package = compiled_controller(loaded.spec, loaded.sources)
    world = load_world(os.path.join(ROOT, "specs", "worlds", f"{world_name}.yaml"))
    runs = []
    for seed in seeds:
        sim = Simulation(package, world, seed=seed)
        runs.append((world.mission, [sim.step()[0] for _ in range(ticks)]))
    return runs


def peer():
    """The hand-written peer's Controller, or None where ../shared/peers is absent."""
    if not os.path.exists(os.path.join(PEERS, "naive_pf.py")):
        return None
    sys.path.insert(0, PEERS)
    import naive_pf
    return naive_pf.Controller


def controllers():
    out = {"compiled": Controller, "engine": type("Interpreted", (Engine,), {"TABLES": tables})}
    naive = peer()
    if naive is not None:
        out["hand_written_peer"] = naive
    out["test_oracle"] = Reference
    return out


def per_step(make, runs) -> float:
    """Microseconds per step over all the runs, from fresh controllers."""
    n, spent = 0, 0
    for mission, readings in runs:
        step = make(mission).step
        start = time.perf_counter_ns()
        for r in readings:
            step(r)
        spent += time.perf_counter_ns() - start
        n += len(readings)
    return spent / n / 1000


def interleaved(runs, rounds=7):
    makers = controllers()
    samples = {name: [] for name in makers}
    for _ in range(rounds):
        for name, make in makers.items():
            samples[name].append(per_step(make, runs))
    return samples


CALLGRIND_SCRIPT = """
import pickle, sys
sys.path[:0] = sys.argv[3].split(":")
runs = pickle.load(open(sys.argv[1], "rb"))
n = int(sys.argv[2])
which = sys.argv[4]
if which == "compiled":
    from quadruped import Controller
else:
    from naive_pf import Controller
for mission, readings in runs:
    step = Controller(mission).step
    for r in readings[:n]:
        step(r)
"""


HASH_SEEDS = (0, 1, 2, 3)   # str hashes move dict and set layouts: a few hundred instructions a step


def instructions(runs, which: str, steps=1000):
    """Instructions per step under callgrind, or None without valgrind: the mean over
    HASH_SEEDS, each a fixed PYTHONHASHSEED, so that two trees compare like for like."""
    if shutil.which("valgrind") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        data, script = os.path.join(tmp, "runs.pkl"), os.path.join(tmp, "run.py")
        with open(data, "wb") as f:
            pickle.dump(runs, f)
        with open(script, "w") as f:
            f.write(CALLGRIND_SCRIPT)
        path = ":".join([os.path.join(ROOT, "generated"), PEERS])
        per_seed = []
        for seed in HASH_SEEDS:
            counts = []
            for n in (0, steps):
                out = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg.out",
                                      sys.executable, script, data, str(n), path, which],
                                     capture_output=True, text=True, env=dict(os.environ, PYTHONHASHSEED=str(seed)))
                line = next(x for x in out.stderr.splitlines() if "Collected" in x)
                counts.append(int(line.split()[-1]))
            per_seed.append((counts[1] - counts[0]) / (steps * len(runs)))
        return statistics.mean(per_seed)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--callgrind", action="store_true", help="also count instructions per step (valgrind)")
    args = ap.parse_args()
    runs = recorded()
    samples = interleaved(runs, args.rounds)
    figures = {"readings": sum(len(r) for _, r in runs), "rounds": args.rounds,
               "median_us": {k: statistics.median(v) for k, v in samples.items()},
               "min_us": {k: min(v) for k, v in samples.items()},
               "ratio": {k: statistics.median(b / a for a, b in zip(samples["compiled"], v))
                         for k, v in samples.items() if k != "compiled"}}
    if args.callgrind:
        figures["instructions"] = {"compiled": instructions(runs, "compiled")}
        if "hand_written_peer" in samples:
            figures["instructions"]["hand_written_peer"] = instructions(runs, "peer")
    if args.json:
        print(json.dumps(figures))
        return
    print(f"paper_corridor, {figures['readings']} readings, {args.rounds} interleaved rounds")
    for name in samples:
        ratio = "" if name == "compiled" else f"   compiled is {figures['ratio'][name]:.2f}x faster"
        print(f"  {name:18} median {figures['median_us'][name]:6.2f} us/step, min {figures['min_us'][name]:6.2f}{ratio}")
    for name, n in figures.get("instructions", {}).items():
        print(f"  {name:18} {n:,.0f} instructions/step (callgrind)" if n else f"  {name}: no valgrind")


if __name__ == "__main__":
    main()
