#!/usr/bin/env python3
"""Time the exhaustive checks on the paper's spec and on wider variants; print the figures.

    python bench/verify.py            # the paper's spec, best of 5
    python bench/verify.py --sweep    # and with 5 .. 9 distance sensors
"""

import argparse
import os
import re
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from pfc.check.verify import verify  # noqa: E402
from pfc.lang.loader import load  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..")
PAPER = open(os.path.join(ROOT, "specs", "quadruped.pf"), encoding="utf-8").read()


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
    """The paper's spec with n distance sensors spread over the front half-plane."""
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
    args = ap.parse_args()
    seconds, stats = best_of(os.path.join(ROOT, "specs", "quadruped.pf"), args.runs)
    print(f"quadruped.pf: {seconds:.3f} s  readings {stats.readings:,}  configurations {stats.configurations}  "
          f"combinations {stats.combinations:,}")
    if args.sweep:
        print("distance sensors | seconds | readings | combinations")
        with tempfile.TemporaryDirectory() as tmp:
            for n in range(5, 10):
                path = os.path.join(tmp, f"q{n}.pf")
                with open(path, "w", encoding="utf-8") as f:
                    f.write(with_sensors(n))
                seconds, stats = best_of(path, max(1, args.runs // 2))
                print(f"{n:16} | {seconds:7.3f} | {stats.readings:>10,} | {stats.combinations:,}")


if __name__ == "__main__":
    main()
