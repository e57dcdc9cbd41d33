#!/usr/bin/env python3
"""What a tune costs: evaluations per second (a run of the paper's spec on paper_corridor, the
spec's text in the task) in this process, in 2 local processes, and on a Dask cluster of two
single-threaded workers started here; the cluster's per-task overhead; one candidate's checks;
and from those, how long a 1,000-candidate x 5-world x 20-seed tune would take on N workers.

    python bench/tune.py              # print the figures
    python bench/tune.py --json       # one JSON object, for bench/run_all
    python bench/tune.py --runs 80    # runs per measurement (default 40)
"""

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from pfc import tune  # noqa: E402
from pfc.lang.loader import load  # noqa: E402
from pfc.sim import batch  # noqa: E402
from pfc.sim.world import load_world  # noqa: E402


def _noop(x):
    return x


def start_cluster(folder):
    """A scheduler and two single-threaded workers, each a process, on 127.0.0.1: (address, procs)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=folder)
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--dashboard-address", ":0"], **quiet)]
    for n in range(2):
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads",
                                       "1", "--memory-limit", "0", "--dashboard-address", ":0",
                                       "--local-directory", os.path.join(folder, f"w{n}")], **quiet))
    from distributed import Client
    with Client(address, timeout=60) as client:
        client.wait_for_workers(2, timeout=60)
    return address, procs


def rate(pool, work, rounds):
    """Evaluations per second, the median of `rounds` maps of `work` (the first warms up: each
    worker compiles the spec once)."""
    pool.map(work[:4])
    times = []
    for _ in range(rounds):
        start = time.perf_counter()
        pool.map(work)
        times.append(time.perf_counter() - start)
    return len(work) / statistics.median(times)


def overhead(pool, n=200):
    """Seconds per no-op task, sent and gathered n at a time."""
    if isinstance(pool, batch.Cluster):
        start = time.perf_counter()
        pool.client.gather(pool.client.map(_noop, range(n), pure=False))
        return (time.perf_counter() - start) / n
    start = time.perf_counter()
    list(pool._pool.map(_noop, range(n)))
    return (time.perf_counter() - start) / n


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    say = (lambda *a: None) if args.json else print

    loaded = load(os.path.join(ROOT, "specs", "quadruped.pf"))
    world = load_world(os.path.join(ROOT, "specs", "worlds", "paper_corridor.yaml"))
    work = batch.tasks_of(loaded, world, args.runs, ("potential",), 600.0, trail=False)
    ticks = sum(m["ticks"] for m, _, _ in batch.Local(1).map(work))
    say(f"{args.runs} runs of specs/quadruped.pf on paper_corridor, {ticks / args.runs:.0f} ticks each on average")

    start = time.perf_counter()
    for _ in range(3):
        problems, _ = tune.vet(loaded, tune.candidate(loaded, {k.name: k.value for k in tune.knobs(loaded)}))
        assert not problems
    check_s = (time.perf_counter() - start) / 3
    say(f"one candidate's checks (pfc check --strict, in the parent): {check_s:.2f} s")

    figures = {"runs": args.runs, "mean_ticks": round(ticks / args.runs), "check_s": round(check_s, 3)}
    one = batch.Local(1)
    figures["local_1"] = rate(one, work, args.rounds)
    two = batch.Local(2)
    try:
        figures["local_2"] = rate(two, work, args.rounds)
        figures["local_task_overhead_s"] = overhead(two)
    finally:
        two.close()
    import tempfile
    with tempfile.TemporaryDirectory() as folder:
        address, procs = start_cluster(folder)
        try:
            cluster = batch.Cluster(address)
            try:
                figures["dask_2"] = rate(cluster, work, args.rounds)
                figures["dask_task_overhead_s"] = overhead(cluster)
            finally:
                cluster.close()
        finally:
            for p in procs[::-1]:
                p.terminate()
            for p in procs:
                p.wait(timeout=30)
    say(f"evaluations/s: 1 process {figures['local_1']:.1f}, 2 local processes {figures['local_2']:.1f}, "
        f"Dask, 2 workers {figures['dask_2']:.1f}")
    say(f"per-task overhead (a no-op, 200 at a time): local pool {figures['local_task_overhead_s'] * 1e3:.2f} ms, "
        f"Dask {figures['dask_task_overhead_s'] * 1e3:.2f} ms")
    # a 1,000-candidate x 5-world x 20-seed tune: candidates one after another (the sampler
    # learns from each), each checked in the parent, then its 100 runs spread over the workers
    # in ceil(100 / N) waves, each as long as a run on one worker
    run_s = 2 / figures["dask_2"]
    figures["big_tune_hours"] = {}
    for n in (1, 2, 8, 32, 100):
        seconds = 1000 * (check_s + -(-100 // n) * run_s)
        figures["big_tune_hours"][n] = round(seconds / 3600, 2)
    say("a 1,000 x 5 x 20 tune (100,000 runs, 1,000 checks), hours on N workers: "
        + ", ".join(f"{n}: {h}" for n, h in figures["big_tune_hours"].items()))
    for key in ("local_1", "local_2", "dask_2"):
        figures[key] = round(figures[key], 2)
    for key in ("local_task_overhead_s", "dask_task_overhead_s"):
        figures[key] = round(figures[key], 6)
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
