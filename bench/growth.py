#!/usr/bin/env python3
"""Wall time of `pfc check` and `pfc compile` (interpreter start included) on the paper's spec
and on synthetic specs of 10 to 1,000 modules, to show how they grow.

    python bench/growth.py           # the table
    python bench/growth.py --json    # one JSON object, for bench/run_all
    python bench/growth.py --upto 100

The paper's spec is timed 10 times (minimum and median); the synthetic ones best of 3, or once
from 300 modules up. Every run judges its spec afresh (PFC_NO_CACHE=1), but for the paper's
spec's "warm" figure: `pfc check` again on a spec whose parse and report pfc.cache kept.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
PFC = [sys.executable, "-m", "pfc.cli"]

HEAD = """robot synthetic {
    directions { F 0, L 90, B 180, R 270 }
    potential -10 .. 10
    stride 1 .. 4 start 2 2
    period 100 ms
    stride_diff {
        rightward .. -1,
        equal 0,
        leftward 1 ..
    }
    command Go { gait crawl forward, left +1, right +1 }
    command Back { gait crawl backward }
    command SpinLeft { gait rotate left 45 }
    command SpinRight { gait rotate right 45 }
}

sensor dist: distance[3] cm {
    at     90  0 -90
    guards  L  F   R
    levels { near < 20, mid < 40, far }
}
"""

MODULE = """
module M{i} uses dist {{
    always {{ each dist <= near: -5 }}
    state Clear initial {{
        F {f}, B -10, else 0
        -> Blocked when dist[1] <= near
    }}
    state Blocked {{
        L 4, R 3, F -5, B -10
        -> Turning when dist[0] <= near priority 1
        -> Clear when dist[1] >= far
    }}
    state Turning {{
        L 2, R 5, F -5, B -10
        -> Clear when dist[1] >= mid
    }}
}}
"""

TAIL = """
mode Run initial {{
    on {modules}
}}

arbiter potential

table {{
    R SpinRight
    F Go
    L SpinLeft
    shift rightward 1, equal 0, leftward -1
    fixed B Back
}}

assert never selects each dist <= near
"""


def synthetic(n: int) -> str:
    return HEAD + "".join(MODULE.format(i=i, f=1 + i % 9) for i in range(n)) + \
        TAIL.format(modules=", ".join(f"M{i}" for i in range(n)))


def timed(args, cached: bool = False) -> float:
    env = {k: v for k, v in os.environ.items() if k != "PFC_NO_CACHE"}
    if not cached:
        env["PFC_NO_CACHE"] = "1"
    start = time.perf_counter()
    done = subprocess.run(PFC + args, cwd=ROOT, capture_output=True, text=True, env=env)
    if done.returncode != 0:
        raise SystemExit(done.stderr)
    if "not verified" in done.stderr:       # a time for checks that gave up would flatter pfc
        raise SystemExit(f"pfc {' '.join(args)}: the properties were not verified:\n{done.stderr}")
    return time.perf_counter() - start


def best(args, runs=3) -> float:
    return min(timed(args) for _ in range(runs))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--upto", type=int, default=1000, help="largest synthetic spec, in modules")
    args = ap.parse_args()
    say = (lambda *a: None) if args.json else print
    figures = {}
    paper = os.path.join(ROOT, "specs", "quadruped.pf")
    with tempfile.TemporaryDirectory() as tmp:
        check = sorted(timed(["check", paper]) for _ in range(10))
        timed(["check", paper], cached=True)           # the findings kept, then read back
        warm = sorted(timed(["check", paper], cached=True) for _ in range(10))
        compile_ = sorted(timed(["compile", paper, "-o", os.path.join(tmp, "q")]) for _ in range(10))
        figures["paper"] = {"check_min": check[0], "check_median": statistics.median(check),
                            "check_warm_median": statistics.median(warm),
                            "compile_min": compile_[0], "compile_median": statistics.median(compile_)}
        say(f"quadruped.pf: check min {check[0]:.3f} s, median {statistics.median(check):.3f} s; "
            f"compile min {compile_[0]:.3f} s, median {statistics.median(compile_):.3f} s; "
            f"check again, its findings kept: median {statistics.median(warm):.3f} s")
        say("spec                 | modules | states | check (s) | compile (s)")
        figures["synthetic"] = []
        for n in (n for n in (10, 30, 100, 300, 1000) if n <= args.upto):
            path = os.path.join(tmp, f"s{n}.pf")
            with open(path, "w") as f:
                f.write(synthetic(n))
            runs = 3 if n <= 100 else 1
            row = {"modules": n, "states": 3 * n, "check": best(["check", path], runs),
                   "compile": best(["compile", path, "-o", os.path.join(tmp, f"p{n}")], runs)}
            figures["synthetic"].append(row)
            say(f"{'synthetic':20} | {n:7} | {3 * n:6} | {row['check']:9.2f} | {row['compile']:11.2f}")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
