"""Reading a `pfc sim --trace` file or a robot's log back, every line checked before the view
draws any of it.

A trace is JSON lines: a header (`pfc_trace: 1`, the world, the period), then one line per
tick. A robot's log (`python -m PKG --log`, docs/protocol.md "The robot's log") is a header
(`pfc_log: 1`, the robot, its ports and sensors), then one line per control period: no pose,
and the link's health besides the decision. `pfc replay` reads the whole file first, so a
damaged line is an error naming its line and column and the field, not a crash halfway
through drawing.
"""

from __future__ import annotations

import json
import math

from ..diagnostics import ERROR, Diagnostic, read_text, shorten
from ..model import Span
from .view import Frame


class TraceError(Exception):
    def __init__(self, diagnostic: Diagnostic):
        super().__init__(diagnostic.message)
        self.diagnostic = diagnostic


class BadLine(Exception):
    """A field that does not have the shape `pfc sim --trace` or the robot's log writes."""


LARGEST = 1e9       # cm, s or degrees: anything larger is no trace pfc wrote


def _number(value, where, positive=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            (isinstance(value, float) and not math.isfinite(value)):
        raise BadLine(f"`{where}` must be a finite number, not {_show(value)}")
    if abs(value) > LARGEST:
        raise BadLine(f"`{where}` is too large: {_show(value)}")
    if positive and value <= 0:
        raise BadLine(f"`{where}` must be positive, not {_show(value)}")
    return value


def _int(value, where):
    if isinstance(value, bool) or not isinstance(value, int):
        raise BadLine(f"`{where}` must be a whole number, not {_show(value)}")
    return value


def _text(value, where, optional=False):
    if optional and value is None:
        return value
    if not isinstance(value, str):
        raise BadLine(f"`{where}` must be a string, not {_show(value)}")
    if not value.isprintable():
        raise BadLine(f"`{where}` holds a control character: {_show(value)}")
    return value


def _list(value, where, length=None):
    if not isinstance(value, list) or (length is not None and len(value) != length):
        raise BadLine(f"`{where}` must be a list" + (f" of {length}" if length is not None else "")
                   + f", not {_show(value)}")
    return value


def _dict(value, where, keys=()):
    if not isinstance(value, dict):
        raise BadLine(f"`{where}` must be an object, not {_show(value)}" if where else
                   f"the line must be a JSON object, not {_show(value)}")
    for key in keys:
        if key not in value:
            raise BadLine(f"`{where}` has no `{key}`" if where else f"no `{key}`")
    return value


def _point(value, where):
    for i, x in enumerate(_list(value, where, 2)):
        _number(x, f"{where}[{i}]")


def _show(value) -> str:
    return shorten(json.dumps(value))


def _header(h: dict) -> None:
    _dict(h, "", ("pfc_trace", "world"))
    if h["pfc_trace"] != 1:
        raise BadLine(f"trace format {_show(h['pfc_trace'])}; this pfc reads format 1")
    if "period_s" in h and not 0.001 <= _number(h["period_s"], "period_s", positive=True) <= 60:
        raise BadLine(f"`period_s` must be 0.001 .. 60 s, not {_show(h['period_s'])}")
    w = _dict(h["world"], "world", ("name", "size", "walls", "obstacles", "landmarks", "start", "heading"))
    _text(w["name"], "world.name")
    _point(w["size"], "world.size")
    for i, x in enumerate(w["size"]):
        _number(x, f"world.size[{i}]", positive=True)
    for key in ("walls", "obstacles"):
        for i, points in enumerate(_list(w[key], f"world.{key}")):
            for j, p in enumerate(_list(points, f"world.{key}[{i}]")):
                _point(p, f"world.{key}[{i}][{j}]")
    for i, lm in enumerate(_list(w["landmarks"], "world.landmarks")):
        where = f"world.landmarks[{i}]"
        _dict(lm, where, ("id", "at", "wide_radius", "short_radius"))
        _int(lm["id"], f"{where}.id")
        _point(lm["at"], f"{where}.at")
        _number(lm["wide_radius"], f"{where}.wide_radius", positive=True)
        _number(lm["short_radius"], f"{where}.short_radius", positive=True)
    _directions(h)
    _levels(h)
    if "footprint" in h:
        for i, x in enumerate(_list(h["footprint"], "footprint", 2)):
            _number(x, f"footprint[{i}]", positive=True)
    _point(w["start"], "world.start")
    _number(w["heading"], "world.heading")
    if "mission" in w:
        _dict(w["mission"], "world.mission")


def _decision(d, where="decision") -> dict:
    _dict(d, where, ("mode", "arbiter", "direction", "behavior", "strides", "potentials", "module_states",
                     "vectors", "events"))
    for key in ("mode", "arbiter", "behavior"):
        _text(d[key], f"{where}.{key}")
    _text(d["direction"], f"{where}.direction", optional=True)
    _text(d.get("decider"), f"{where}.decider", optional=True)
    for i, x in enumerate(_list(d["strides"], f"{where}.strides", 2)):
        _int(x, f"{where}.strides[{i}]")
    names = list(_dict(d["potentials"], f"{where}.potentials"))
    for n in names:
        _int(d["potentials"][n], f"{where}.potentials.{n}")
    for module, state in _dict(d["module_states"], f"{where}.module_states").items():
        _text(state, f"{where}.module_states.{module}")
    for module, vector in _dict(d["vectors"], f"{where}.vectors").items():
        _dict(vector, f"{where}.vectors.{module}", names)
        for n in names:
            _int(vector[n], f"{where}.vectors.{module}.{n}")
    for i, e in enumerate(_list(d["events"], f"{where}.events")):
        _dict(e, f"{where}.events[{i}]", ("event", "source", "id"))
        _text(e["event"], f"{where}.events[{i}].event")
        _text(e["source"], f"{where}.events[{i}].source")
        if e["id"] is not None:
            _int(e["id"], f"{where}.events[{i}].id")
    return d


def _readings(r, where="readings") -> dict:
    """Readings as the run loop and the simulator log them: numbers, or lists of numbers, of
    None, of receiver frames ({beam, id}) and of lists of those."""
    def value(v, at, depth):
        if v is None:
            return
        if isinstance(v, str):
            _text(v, at)
        elif isinstance(v, dict) and depth < 3:
            for key, x in v.items():
                value(x, f"{at}.{key}", depth + 1)
        elif isinstance(v, list) and depth < 3:
            for i, x in enumerate(v):
                value(x, f"{at}[{i}]", depth + 1)
        else:
            _number(v, at)
    for name, v in _dict(r, where).items():
        value(v, f"{where}.{name}", 0)
    return r


def _tick(t: dict) -> Frame:
    _dict(t, "", ("tick", "time_s", "x", "y", "heading", "decision", "collisions"))
    for key in ("time_s", "x", "y", "heading"):
        _number(t[key], key)
    # `pfc emulate --run`'s trace: a tick the package sent Stop without deciding has no decision
    decision = None if t["decision"] is None and "behavior" in t else _decision(t["decision"])
    return Frame(_int(t["tick"], "tick"), t["time_s"], t["x"], t["y"], t["heading"], decision,
                 _int(t["collisions"], "collisions"), _int(t.get("blocked_ticks", 0), "blocked_ticks"),
                 readings=_readings(t["readings"]) if t.get("readings") is not None else None,
                 behavior=_text(t["behavior"], "behavior") if "behavior" in t else None)


def _directions(h: dict) -> None:
    """The spec's direction names in its order, for the view's columns (optional)."""
    if "directions" in h:
        for i, n in enumerate(_list(h["directions"], "directions")):
            _text(n, f"directions[{i}]")


def _levels(h: dict) -> None:
    """Each distance sensor's thresholds and level names, for the view's readings (optional)."""
    for name, lv in _dict(h.get("levels", {}), "levels").items():
        where = f"levels.{name}"
        _dict(lv, where, ("thresholds", "names"))
        thresholds, names = _list(lv["thresholds"], f"{where}.thresholds"), _list(lv["names"], f"{where}.names")
        for i, x in enumerate(thresholds):
            _number(x, f"{where}.thresholds[{i}]")
        for i, n in enumerate(names):
            _text(n, f"{where}.names[{i}]")
        if len(names) != len(thresholds) + 1:
            raise BadLine(f"`{where}` has {len(thresholds)} thresholds, so {len(thresholds) + 1} names, "
                          f"not {len(names)}")


def check_log_header(h: dict) -> None:
    _dict(h, "", ("pfc_log", "robot", "period_s", "ports", "sensors"))
    if h["pfc_log"] != 1:
        raise BadLine(f"log format {_show(h['pfc_log'])}; this pfc reads format 1")
    _text(h["robot"], "robot")
    if not 0.001 <= _number(h["period_s"], "period_s", positive=True) <= 60:
        raise BadLine(f"`period_s` must be 0.001 .. 60 s, not {_show(h['period_s'])}")
    for name, port in _dict(h["ports"], "ports").items():
        _text(port, f"ports.{name}")
    _directions(h)
    _levels(h)
    for i, s in enumerate(_list(h["sensors"], "sensors")):
        _list(s, f"sensors[{i}]", 3)
        _text(s[0], f"sensors[{i}][0]")
        _text(s[1], f"sensors[{i}][1]")
        _int(s[2], f"sensors[{i}][2]")


LINK_FLAGS = ("watchdog", "port_lost")                    # true on a tick the loop sent Stop for them
LINK_REASONS = ("refused", "error")                       # the words of a reading refused or a step failed


def log_frame(t: dict, start: float | None, tick: int) -> Frame:
    """A run-loop tick: its time (from the run's first tick, `start`, or this one's when it is
    the first), the command sent, and why when it was a Stop without a decision."""
    _dict(t, "", ("t", "behavior", "counters"))
    _number(t["t"], "t")
    start = t["t"] if start is None else start
    _text(t["behavior"], "behavior")
    if "frame_age_s" in t:
        _number(t["frame_age_s"], "frame_age_s")
    for key in LINK_FLAGS:
        if key in t and not isinstance(t[key], bool):
            raise BadLine(f"`{key}` must be true or false, not {_show(t[key])}")
    for key in LINK_REASONS:
        if key in t:
            _text(t[key], key)
    for name, why in _dict(t.get("port_problems", {}), "port_problems").items():
        _text(why, f"port_problems.{name}")
    c = _dict(t["counters"], "counters", ("sensors", "rejected", "lost", "stops"))
    for key, x in c.items():
        if key == "sensors":
            for k, n in _dict(x, "counters.sensors").items():
                _int(n, f"counters.sensors.{k}")
        else:
            _int(x, f"counters.{key}")
    decision = _decision(t["decision"]) if "decision" in t else None
    readings = _readings(t["readings"]) if "readings" in t else None
    link = {key: t[key] for key in ("frame_age_s", *LINK_FLAGS, *LINK_REASONS, "port_problems") if key in t}
    link["counters"] = c
    return Frame(tick, round(t["t"] - start, 3), None, None, None, decision, 0, 0,
                 readings=readings, link=link, behavior=t["behavior"])


TRACE_LIMIT = 512 * 2 ** 20    # bytes: a 600 s run writes about 1.5 MB


def read_trace(path: str) -> tuple[dict, list[Frame]]:
    """(header, frames) of a trace file (`pfc sim --trace`) or of a robot's log (`python -m PKG
    --log`); raises TraceError at the first line that is wrong. A log that several runs were
    appended to holds a header before each: their ticks follow on, each run's time from its
    own start."""
    text, problem = read_text(path, "trace", TRACE_LIMIT)
    if problem is not None:
        raise TraceError(problem)
    header, frames, start = None, [], None
    for number, line in enumerate(text.split("\n"), 1):
        if number > 1 and not line.strip():
            continue
        try:
            value = json.loads(line)
        except ValueError as e:
            col = getattr(e, "colno", 1)
            what = "the header" if number == 1 else "a tick"
            hint = "the first line must be the header `pfc sim --trace` or a robot's `--log` writes" \
                if number == 1 else None
            raise TraceError(Diagnostic(ERROR, f"not a pfc trace: {what} that is not JSON "
                                               f"({getattr(e, 'msg', e)})", Span(path, number, col, number, col + 1),
                                        hint, code="T0101")) from None
        except RecursionError:
            raise TraceError(Diagnostic(ERROR, "nested too deeply to be a trace line",
                                        Span(path, number, 1, number, 2), code="T0101")) from None
        log = header is not None and "pfc_log" in header
        is_log_header = isinstance(value, dict) and "pfc_log" in value
        what = ("the log header" if is_log_header else "the trace header") if number == 1 else \
            "the log header" if log and is_log_header else "this tick"
        try:
            if number == 1:
                (check_log_header if is_log_header else _header)(value)
                header = value
            elif log and is_log_header:
                check_log_header(value)               # another run, appended to the same log
                start = None
            elif log:
                frames.append(log_frame(value, start, len(frames) + 1))
                start = value["t"] if start is None else start
            else:
                frames.append(_tick(value))
        except BadLine as e:
            raise TraceError(Diagnostic(ERROR, f"{what}: {e}", Span(path, number, 1, number, 2),
                                        "a trace is what `pfc sim --trace` writes, a log what the robot's "
                                        "`--log` writes" if number == 1 else None, code="T0301")) from None
    return header, frames
