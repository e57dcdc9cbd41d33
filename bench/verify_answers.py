#!/usr/bin/env python3
"""Every answer the exhaustive checks give on a corpus of specs, as JSON lines, so that a change
made for speed can be shown to change no answer: run it in both trees and diff the outputs.

    python bench/verify_answers.py > after.jsonl
    (cd ../before && python bench/verify_answers.py) > before.jsonl && cmp before.jsonl after.jsonl

The corpus is every bundled spec, and random edits of them (a number, a comparison, a
quantifier, a level name or a direction name changed; the same edits for the same --seed), kept when
they still load without errors: those edits make guards overlap, properties fail, and
counterexamples come from other places than the bundled specs'. Each line is one spec under
one arbiter: its diagnostics (message, place, notes), every statistic, and every
counterexample with its readings from power-on.
"""

import argparse
import json
import os
import random
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from pfc.check import check_spec  # noqa: E402
from pfc.check.verify import verify  # noqa: E402
from pfc.lang.loader import load  # noqa: E402

BUNDLED = ["specs/quadruped.pf", "specs/hexapod.pf", "specs/wheeled.pf", "specs/tuning/detuned_quadruped.pf",
           "tests/specs/quadruped_before.pf"]
SWAPS = {"<=": ">=", ">=": "<=", "<": ">", ">": "<", "any": "all", "all": "no", "no": "any"}


def edit(text: str, rng: random.Random) -> str:
    """One random edit of a spec's text outside its comments."""
    code = [m for m in re.finditer(r"(?m)^[^#\n]*", text)]
    line = rng.choice([m for m in code if m.group().strip()])
    body = line.group()
    def declared(block):          # the first word of each item of `block { a ..., b ... }`
        return sorted({item.split()[0] for found in re.findall(block + r"\s*\{([^}]*)\}", text)
                       for item in found.split(",") if item.split()})
    levels, directions = declared("levels"), declared("directions")
    numbers = [("number", m) for m in re.finditer(r"(?<![\w.])-?\d+(?![\w.])", body)]
    swaps = [("swap", m) for m in re.finditer(r"<=|>=|(?<![-<>])[<>](?![=-])|\b(?:any|all|no)\b", body)]
    names = [("level", m) for m in re.finditer(r"\w+", body) if m.group() in levels]
    names += [("direction", m) for m in re.finditer(r"\w+", body) if m.group() in directions]
    kinds = [x for x in (numbers, swaps, names) if x]
    if not kinds:
        return text
    kind, m = rng.choice(rng.choice(kinds))
    if kind == "number":
        new = str(int(m.group()) + rng.choice([-3, -1, 1, 2]))
    elif kind == "swap":
        new = SWAPS[m.group()]
    else:
        new = rng.choice(levels if kind == "level" else directions)
    start = line.start() + m.start()
    return text[:start] + new + text[line.start() + m.end():]


def corpus(seed: int, edits: int):
    """(name, loaded spec) of the bundled specs and of `edits` random edits of them with no
    errors (the exhaustive checks run only on those)."""
    rng = random.Random(seed)
    out = [(path, load(os.path.join(ROOT, path))) for path in BUNDLED]
    made = tries = 0
    while made < edits and tries < edits * 20:
        tries += 1
        path = rng.choice(BUNDLED)
        text = open(os.path.join(ROOT, path), encoding="utf-8").read()
        for _ in range(rng.randint(1, 4)):
            text = edit(text, rng)
        loaded = load(os.path.join(ROOT, path), text=text)      # its imports read beside the original
        if loaded.spec is None or any(d.is_error for d in loaded.diagnostics + check_spec(loaded.spec, False)):
            continue
        made += 1
        out.append((f"{path} edit {made}", loaded))
    return out


def answers(loaded, arbiter: str) -> dict:
    diagnostics, stats = verify(loaded.spec, arbiter)
    shown = [{"code": d.code, "severity": d.severity, "message": d.message, "line": d.span.line,
              "column": d.span.column, "notes": list(d.notes)} for d in diagnostics]
    cases = [{k: (str(v) if k == "property" else v) for k, v in case.items()} for case in stats.counterexamples]
    figures = {k: v for k, v in vars(stats).items() if k != "counterexamples"}
    return {"diagnostics": shown, "stats": figures, "counterexamples": cases}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--edits", type=int, default=40)
    args = ap.parse_args()
    for name, loaded in corpus(args.seed, args.edits):
        for arbiter in ("potential", "subsumption"):
            line = {"spec": name, "arbiter": arbiter, **answers(loaded, arbiter)}
            print(json.dumps(line, sort_keys=True, default=_plain), flush=True)


def _plain(x):
    """Sets in sorted order (their own order changes with the hash seed), anything else as repr."""
    return sorted(x, key=repr) if isinstance(x, (set, frozenset)) else repr(x)


if __name__ == "__main__":
    main()
