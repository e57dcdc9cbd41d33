#!/usr/bin/env python3
"""Time the exhaustive checks on the paper's spec and on wider variants; print the figures.

    python bench/verify.py            # the paper's spec, best of 5
    python bench/verify.py --sweep    # and the paper's first spec with 5 .. 10 distance sensors
    python bench/verify.py --profile  # and where the time goes (cProfile, top 12 by own time)
    python bench/verify.py --json     # one JSON object, for bench/run_all
"""

import argparse
import cProfile
import io
import json
import os
import pstats
import re
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pfc.check.verify import verify  # noqa: E402
from pfc.lang.loader import load  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..")
# the sweep widens the paper's spec as first written (tests/specs/quadruped_before.pf): the
# revised specs/quadruped.pf names more of its sensors' elements than a narrower ring has
PAPER = open(os.path.join(ROOT, "tests", "specs", "quadruped_before.pf"), encoding="utf-8").read()


def best_of(path, runs):
    loaded = load(path)
    times, stats = [], None
    for _ in range(runs):
        start = time.perf_counter()
        diagnostics, stats = verify(loaded.spec)
        times.append(time.perf_counter() - start)
        assert not [d for d in diagnostics if d.is_error], [d.message for d in diagnostics]
    return min(times), stats


def with_sensors(n):
    """The paper's first spec with n distance sensors spread over the front half-plane."""
    angles = [round(-90 + 180 * i / (n - 1)) for i in range(n)]
    names = {-90: "R", 90: "L"}
    guards = [names.get(a, "F" if abs(a) < 23 else "FR" if a < 0 else "FL") for a in angles]
    text = re.sub(r"distance\[8\]", f"distance[{n}]", PAPER)
    text = re.sub(r"(sensor dist: .*?\n)    at .*?\n    guards .*?\n",
                  lambda m_: m_.group(1) + "    at " + " ".join(map(str, angles)) + "\n    guards " + " ".join(guards) + "\n",
                  text, count=1, flags=re.S)
    mid = n // 2
    text = text.replace("group front5 = dist[1..5]", f"group front5 = dist[1..{n - 2}]")
    text = text.replace("group front3 = dist[2..4]", f"group front3 = dist[{max(0, mid - 1)}..{min(n - 1, mid + 1)}]")
    text = text.replace("group ahead = dist[3]", f"group ahead = dist[{mid}]")
    text = text.replace("dist[6]", f"dist[{n - 1}]")
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--sweep", action="store_true")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    say = (lambda *a: None) if args.json else print
    paper = os.path.join(ROOT, "specs", "quadruped.pf")
    seconds, stats = best_of(paper, args.runs)
    figures = {"seconds": seconds, "readings_tried": stats.readings, "readings_represented": stats.represented,
               "configurations": stats.configurations, "combinations": stats.combinations, "sweep": []}
    say(f"quadruped.pf: {seconds:.3f} s  (state, reading) pairs {stats.represented:,}, {stats.readings:,} tried  "
        f"configurations {stats.configurations}  combinations {stats.combinations:,}")
    if args.sweep:
        say("distance sensors | seconds | pairs | tried | combinations")
        with tempfile.TemporaryDirectory() as tmp:
            for n in range(5, 11):
                path = os.path.join(tmp, f"q{n}.pf")
                with open(path, "w", encoding="utf-8") as f:
                    f.write(with_sensors(n))
                seconds, stats = best_of(path, max(1, args.runs // 2))
                figures["sweep"].append({"sensors": n, "seconds": seconds, "readings_tried": stats.readings,
                                         "readings_represented": stats.represented,
                                         "combinations": stats.combinations})
                say(f"{n:16} | {seconds:7.3f} | {stats.represented:>10,} | {stats.readings:>9,} | "
                    f"{stats.combinations:,}")
    if args.profile:
        spec = load(paper).spec
        profiler = cProfile.Profile()
        profiler.runcall(verify, spec)
        out = io.StringIO()
        pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(12)
        say(out.getvalue())
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
