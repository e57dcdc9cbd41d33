"""Mutated copies of every file pfc reads, and the verdict each one must get.

Shared by tests/test_fuzz.py (seconds of it in every test run) and bench/fuzz (hours). Every
input must be accepted, or rejected with diagnostics that are all positioned inside the file;
anything else (an exception escaping, an error with no position or one outside the file, a
judge running past its time limit) is a `Finding`. Inputs are made from (seed, index), so a
finding is reproduced by its seed and index alone.
"""

from __future__ import annotations

import pathlib
import random
import re
import shutil
import signal
import traceback
from collections import Counter
from dataclasses import dataclass, field

ROOT = pathlib.Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"
HANG_SECONDS = 60          # one input judged for longer than this is a hang
TRIED: Counter = Counter()  # (kind, verdict) -> inputs judged in this process, for the test summary


# ---------------------------------------------------------------- the corpus
def corpus(trace_dir: pathlib.Path) -> list[tuple[str, str, bytes]]:
    """(kind, path relative to specs/, bytes) of every file pfc reads, and one trace of ours."""
    files = [("spec", p) for p in sorted(SPECS.rglob("*.pf"))]
    files += [("world", p) for p in sorted((SPECS / "worlds").glob("*.yaml"))]
    files += [("hardware", p) for p in sorted((SPECS / "hardware").glob("*.yaml"))]
    out = [(kind, str(p.relative_to(SPECS)), p.read_bytes()) for kind, p in files]
    out.append(("mission", "mission.yaml", b'route: [1, 2]\nbearings: {"1-2": 0}\n'))
    out.append(("trace", "trace.jsonl", _trace(trace_dir)))
    out.append(("trace", "robot.log", _robot_log(trace_dir)))
    return out


def _robot_log(folder: pathlib.Path) -> bytes:
    """A robot's log as the run loop writes it (`drivers.RunLoop`): its header, ticks that
    stepped on simulated readings, a watchdog Stop, a refused frame's Stop, a port that would
    not open. Six ticks: `pfc replay` reads it with the trace's judge, every truncation too."""
    import time

    from pfc.lang.loader import load
    from pfc.runtime.drivers import RunLoop
    from pfc.sim.engine import Simulation, compiled_controller
    from pfc.sim.world import load_world

    path = folder / "seed-robot.log"
    if not path.exists():
        loaded = load(str(SPECS / "quadruped.pf"))
        package = compiled_controller(loaded.spec, loaded.sources)
        sim = Simulation(package, load_world(str(SPECS / "worlds/t_junction.yaml")), seed=3)
        profile = {"period_ms": 200, "sensors": {"port": "loop://", "frame": ["dist", "heading", "ir"]},
                   "motors": {"port": "loop://"}, "calibration": {}}
        with open(path, "ab", buffering=0) as log:
            loop = RunLoop(package.Controller(), package.tables, profile, log)
            loop.write_log(loop.log_header())
            for k in range(6):
                if k < 3:
                    loop.latest = (time.monotonic(), sim.step()[0])
                elif k == 3:
                    loop.latest = None
                elif k == 4:
                    loop.refused = "`dist` has a reading that is not a distance in cm: -1"
                else:
                    loop.sensors.problem = "sensors port /dev/ttyS1: No such file or directory (no such port)"
                loop.tick()
    return path.read_bytes()


def _trace(folder: pathlib.Path) -> bytes:
    """A 3-second trace of the paper's spec, written the way `pfc sim --trace` writes it."""
    from pfc.lang.loader import load
    from pfc.sim.engine import compiled_controller, run
    from pfc.sim.world import load_world

    path = folder / "seed-trace.jsonl"
    if not path.exists():
        loaded = load(str(SPECS / "quadruped.pf"))
        package = compiled_controller(loaded.spec, loaded.sources)
        with open(path, "w", encoding="utf-8") as f:
            run(package, load_world(str(SPECS / "worlds/t_junction.yaml")), max_time=3, trace=f)
    return path.read_bytes()


# ---------------------------------------------------------------- mutations
UNICODE = ["\u202e", "\u2066", "\u200b", "\ufeff", "\u0000", "\u00a0", "\u2028", "\u0301", "е", "Ｆ", "😀",
           "\\", "\"", "'", "\n", "\r", "\t", "{", "}", "[", "]", ":", "#", "-", "..", "__import__"]
NUMBERS = [b"0", b"-1", b"99999999999999999999999999999999", b"-99999999999999999999999999999999",
           b"1e309", b"-1e309", b".nan", b".inf", b"NaN", b"Infinity", b"1.5", b"0x10", b"1_000", b"017",
           b"1:30", b"5e-324", b"9" * 400, b"9" * 5000]
TOKEN = re.compile(rb"\w+|\s+|.", re.S)


def _span(rng, data):
    i = rng.randrange(len(data) + 1)
    return i, min(len(data), i + rng.randint(1, 16))


def delete(rng, data):
    i, j = _span(rng, data)
    return data[:i] + data[j:]


def duplicate(rng, data):
    i, j = _span(rng, data)
    return data[:j] + data[i:j] + data[j:]


def swap(rng, data):
    (i, j), (k, n) = sorted([_span(rng, data), _span(rng, data)])
    if k < j:
        return data
    return data[:i] + data[k:n] + data[j:k] + data[i:j] + data[n:]


def truncate(rng, data):
    return data[:rng.randrange(len(data) + 1)]


def unicode(rng, data):
    i = rng.randrange(len(data) + 1)
    junk = "".join(rng.choice(UNICODE) for _ in range(rng.randint(1, 4))).encode("utf-8")
    return data[:i] + junk + data[i:]


def raw_bytes(rng, data):
    i = rng.randrange(len(data) + 1)
    return data[:i] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 4))) + data[i:]


def huge_number(rng, data):
    numbers = [m.span() for m in re.finditer(rb"-?\d+(\.\d+)?", data)]
    if not numbers:
        return data
    i, j = rng.choice(numbers)
    return data[:i] + rng.choice(NUMBERS) + data[j:]


def nesting(rng, data):
    i = rng.randrange(len(data) + 1)
    opener = rng.choice([b"(", b"not ", b"[", b"{", b"- "])
    return data[:i] + opener * rng.choice([50, 500, 5000]) + data[i:]


def long_line(rng, data):
    i = rng.randrange(len(data) + 1)
    return data[:i] + rng.choice([b"x", b"#", b"9", b" "]) * rng.choice([10_000, 1_000_000]) + data[i:]


def line_ends(rng, data):
    return data.replace(b"\n", rng.choice([b"\r\n", b"\r"]))


def bom(rng, data):
    return b"\xef\xbb\xbf" + data


def nul(rng, data):
    i = rng.randrange(len(data) + 1)
    return data[:i] + b"\x00" + data[i:]


def _tokens(rng, data, action):
    tokens = TOKEN.findall(data)
    if not tokens:
        return data
    i = rng.randrange(len(tokens))
    if action == "delete":
        tokens.pop(i)
    elif action == "duplicate":
        tokens.insert(i, tokens[i])
    else:
        j = rng.randrange(len(tokens))
        tokens[i], tokens[j] = tokens[j], tokens[i]
    return b"".join(tokens)


def token_delete(rng, data):
    return _tokens(rng, data, "delete")


def token_duplicate(rng, data):
    return _tokens(rng, data, "duplicate")


def token_swap(rng, data):
    return _tokens(rng, data, "swap")


MUTATORS = {f.__name__.replace("_", "-"): f for f in (
    delete, duplicate, swap, truncate, unicode, raw_bytes, huge_number, nesting, long_line, line_ends, bom,
    nul, token_delete, token_duplicate, token_swap)}
RARE = {"long-line"}        # slow to judge (a 1 MB line): drawn a tenth as often


def mutate(seed: int, index: int, files):
    """The index-th input of a run: (kind, name, mutator names, bytes), from (seed, index) alone."""
    rng = random.Random(f"{seed}:{index}")
    kind, name, data = rng.choice(files)
    names = []
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        mutator = rng.choice(sorted(MUTATORS))
        if mutator in RARE and rng.random() > 0.1:
            mutator = "delete"
        names.append(mutator)
        data = MUTATORS[mutator](rng, data)
    return kind, name, "+".join(names), data


# ---------------------------------------------------------------- verdicts
class Finding(Exception):
    """An input pfc did not answer properly."""


class _Hang(BaseException):
    pass


def _alarm(signum, frame):
    raise _Hang()


def _lines(data: bytes) -> tuple[int, int]:
    """(lines, longest line) of a file under any reading of its line breaks: bounds for positions."""
    text = data.decode("utf-8", "replace")
    breaks = len(re.findall(r"\r\n|[\r\n\x85\u2028\u2029\x0b\x0c\x1c-\x1e]", text))
    longest = max((len(x) for x in text.replace("\r\n", "\n").split("\n")), default=0)
    return breaks + 1, longest


@dataclass
class Judge:
    """Writes an input where its kind belongs (beside a copy of specs/, for imports) and reads
    it as pfc does."""
    folder: pathlib.Path
    exhaustive: bool = True
    _spec: object = field(default=None, repr=False)
    _world: object = field(default=None, repr=False)
    _checked: dict = field(default_factory=dict, repr=False)     # repr(model) -> its check diagnostics

    def __post_init__(self):
        if not (self.folder / "specs").exists():
            shutil.copytree(SPECS, self.folder / "specs")

    def __call__(self, kind: str, name: str, data: bytes, timeout: float = HANG_SECONDS) -> str:
        """"accepted" or "diagnosed"; raises Finding for anything else."""
        errors = [d for d in self.diagnose(kind, name, data, timeout) if d.is_error]
        return "diagnosed" if errors else "accepted"

    def diagnose(self, kind: str, name: str, data: bytes, timeout: float = HANG_SECONDS) -> list:
        """The diagnostics pfc gives for the input, each checked; raises Finding."""
        try:
            diagnostics = self._diagnose(kind, name, data, timeout)
        except Finding:
            TRIED[(kind, "FINDING")] += 1
            raise
        TRIED[(kind, "diagnosed" if any(d.is_error for d in diagnostics) else "accepted")] += 1
        return diagnostics

    def _diagnose(self, kind, name, data, timeout):
        path = self.folder / "specs" / name
        original = (SPECS / name).read_bytes() if (SPECS / name).exists() else None
        path.write_bytes(data)
        old = signal.signal(signal.SIGALRM, _alarm) if timeout else None
        if timeout:
            signal.setitimer(signal.ITIMER_REAL, timeout)
        try:
            diagnostics = getattr(self, kind)(str(path))
        except _Hang:
            raise Finding(f"{kind} {name}: still judging after {timeout:g} s") from None
        except Finding:
            raise
        except BaseException as e:        # noqa: BLE001 - any escape is what we look for
            raise Finding(f"{kind} {name}: {type(e).__name__} escaped:\n{traceback.format_exc()}") from e
        finally:
            if timeout:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, old)
            if original is not None:
                path.write_bytes(original)     # an import of it by another spec reads the real one
        for d in diagnostics:
            if d.span is None:
                raise Finding(f"{kind} {name}: a diagnostic with no position: {d.message}")
            source = data if d.span.path == str(path) else pathlib.Path(d.span.path).read_bytes()
            lines, longest = _lines(source)
            if not (1 <= d.span.line <= lines and 1 <= d.span.column <= longest + 1):
                raise Finding(f"{kind} {name}: {d.span.line}:{d.span.column} is outside the file "
                              f"({lines} lines, the longest {longest}): {d.message}")
            d.render(source.decode("utf-8", "replace"))
        return diagnostics

    # one method per kind: the diagnostics pfc gives for the file
    def spec(self, path):
        from pfc.check import check_spec
        from pfc.lang.loader import load

        loaded = load(path)
        self.formats(loaded, path)
        if loaded.spec is None or any(d.is_error for d in loaded.diagnostics):
            return loaded.diagnostics
        # truncations that cut only comments or blank lines give the same model, spans and all:
        # its checks (the exhaustive ones take seconds) and its drive are judged once
        key = repr(loaded.spec)
        if key not in self._checked:
            checked = check_spec(loaded.spec, self.exhaustive)
            if not any(d.is_error for d in loaded.diagnostics + checked):
                self.drive(loaded.spec)
            self._checked[key] = checked
        return loaded.diagnostics + self._checked[key]

    def formats(self, loaded, path):
        """What parses, `pfc fmt` prints as text that parses to the same model, keeps every
        comment, and prints again unchanged. `loaded` holds the file as pfc parsed it."""
        from pfc.lang.parser import parse_text
        from pfc.lang.printer import print_spec

        spec_file = next((f for f in loaded.files if f.path == path), None)
        if spec_file is None:
            return
        comments, text = loaded.comments[path], loaded.sources[path]
        canonical = print_spec(spec_file, comments, text)
        again, errors, kept = parse_text(canonical, path)
        if again is None or any(d.is_error for d in errors):
            raise Finding(f"pfc fmt printed text that does not parse: {[d.message for d in errors][:3]}")
        if again != spec_file:
            raise Finding("pfc fmt changed the meaning: the reprinted text parses to another model")
        if [c[2] for c in kept] != [c[2] for c in comments]:
            raise Finding(f"pfc fmt lost or reordered comments: {len(comments)} before, {len(kept)} after")
        if print_spec(again, kept, canonical) != canonical:
            raise Finding("pfc fmt is not idempotent on this input")

    def drive(self, spec, ticks=30):
        """A spec pfc accepts compiles, and its controller takes random valid readings: any
        exception is a finding, and so is a decision of the package's specialised controller
        (step.py) that differs from the table interpreter's (runtime/engine.py)."""
        from pfc.codegen import load_controller
        from pfc.codegen.lower import lower
        from pfc.runtime.engine import Engine

        specialised = load_controller(lower(spec))
        t = specialised.TABLES
        rng = random.Random(len(t.SENSORS))
        try:
            mission = {"route": [1, 2], "bearings": {"1-2": 90}}
            controller = type("Fuzzed", (Engine,), {"TABLES": t})(mission)
            fast = specialised(mission)
            for tick in range(ticks):
                readings = {}
                for name, kind, count, _, _ in t.SENSORS:
                    if kind == "distance":
                        readings[name] = [rng.choice([0, 5.5, 20, 45, 80, 300]) for _ in range(count)]
                    elif kind == "compass":
                        readings[name] = rng.randrange(360)
                    else:
                        readings[name] = [rng.choice([None, {"beam": "wide", "id": 1}, {"beam": "short", "id": 2}])
                                          for _ in range(count)]
                reference, got = controller.step(readings).to_dict(), fast.step(readings).to_dict()
                if got != reference:
                    raise Finding(f"tick {tick + 1}: step.py decided {got} where the engine decided {reference}, "
                                  f"on {readings}")
        except Finding:
            raise
        except Exception as e:
            raise Finding(f"the compiled controller of an accepted spec raised:\n{traceback.format_exc()}") from e

    def world(self, path):
        from pfc.sim.world import WorldError, load_world
        try:
            load_world(path)
        except WorldError as e:
            return e.diagnostics
        return []

    def hardware(self, path):
        from pfc.hardware import YamlError, load_profile
        try:
            load_profile(path, self.paper())
        except YamlError as e:
            return e.diagnostics
        return []

    def mission(self, path):
        from pfc.sim.world import WorldError, load_mission, load_world
        if self._world is None:
            self._world = load_world(str(SPECS / "worlds/paper_corridor.yaml"))
        try:
            load_mission(path, self._world)
        except WorldError as e:
            return e.diagnostics
        return []

    def trace(self, path):
        from pfc.sim.trace import TraceError, read_trace
        from pfc.sim.view import TraceSource, View
        try:
            header, frames = read_trace(path)
        except TraceError as e:
            return [e.diagnostic]
        # an accepted trace must also play: every frame drawn, as `pfc replay` would
        view = View(_Screen(30, 110), TraceSource(header, frames[:50]), "fuzz")
        view.layout()
        while view.src.step() is not None:
            view.draw()
        return []

    def paper(self):
        if self._spec is None:
            from pfc.lang.loader import load
            self._spec = load(str(SPECS / "quadruped.pf")).spec
        return self._spec


class _Screen:
    """A curses window's few methods the view calls, as strict as curses about what it is given."""

    def __init__(self, rows, cols):
        self.rows, self.cols = rows, cols

    def getmaxyx(self):
        return self.rows, self.cols

    def addstr(self, row, col, text, attr=0):
        import curses
        if "\0" in text:
            raise ValueError("embedded null character")       # what curses raises
        if not (0 <= row < self.rows and 0 <= col < self.cols) or col + len(text) > self.cols:
            raise curses.error("addwstr() returned ERR")

    def erase(self):
        pass

    def refresh(self):
        pass


@dataclass
class Tally:
    verdicts: Counter = field(default_factory=Counter)      # (kind, verdict) -> inputs
    mutators: Counter = field(default_factory=Counter)      # mutator -> inputs
    findings: list = field(default_factory=list)            # (seed, index, message)

    @property
    def inputs(self) -> int:
        return sum(self.verdicts.values())

    def add(self, other: "Tally"):
        self.verdicts.update(other.verdicts)
        self.mutators.update(other.mutators)
        self.findings += other.findings


def mutations(files, seed: int, start: int, count: int):
    """Inputs start .. start+count-1 of a seed's sequence, as (label, kind, name, mutators, bytes)."""
    for index in range(start, start + count):
        kind, name, mutators, data = mutate(seed, index, files)
        yield f"seed {seed} index {index}", kind, name, mutators, data


def cuts(files, step: int = 1, kinds=None):
    """Every truncation (every `step` bytes) of every file, as `mutations` gives inputs."""
    for kind, name, data in files:
        if not kinds or kind in kinds:
            for cut in range(0, len(data) + 1, step):
                yield f"{name}[:{cut}]", kind, name, "truncate", data[:cut]


def judged(judge: Judge, inputs, before=None, after=None) -> Tally:
    """Judge each input and count the verdicts. `before(label, kind)` hears of an input before
    it is judged (bench/fuzz names a crash by it), `after(label, kind, mutators, verdict,
    message)` after."""
    tally = Tally()
    for label, kind, name, mutators, data in inputs:
        if before:
            before(label, kind)
        message = None
        try:
            verdict = judge(kind, name, data)
        except Finding as f:
            verdict, message = "FINDING", str(f)
            tally.findings.append((label, message))
        tally.verdicts[(kind, verdict)] += 1
        for m in mutators.split("+"):
            tally.mutators[m] += 1
        if after:
            after(label, kind, mutators, verdict, message)
    return tally
