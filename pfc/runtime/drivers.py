"""Serial links to the robot's boards and the run loop: read sensors, step, send the command.

On pyserial's `serial_for_url`, so device paths and `loop://`, `socket://`, `spy://` URLs all
work. A reader thread per link feeds `protocol.FrameReader`. The run loop sends Stop before
anything else whenever the sensor frames stop (the watchdog), the port is lost, a step fails,
or the process is told to quit.
"""

from __future__ import annotations

import json
import math
import threading
import time

from . import protocol

STOP = "Stop"


def load_document(path: str):
    """A JSON or YAML file: PyYAML when it is installed, else pfc's own YAML subset reader."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    try:
        return json.loads(text)
    except ValueError:
        pass
    try:
        import yaml
    except ImportError:
        from . import miniyaml
        return miniyaml.loads(text)
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:           # neither JSON nor YAML: say where, as pfc would
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise ValueError(f"{where}not JSON or YAML: {getattr(e, 'problem', None) or e}") from None


def load_profile(path: str) -> dict:
    """A hardware profile, as `pfc hardware` validates it."""
    profile = load_document(path)
    if not isinstance(profile, dict):
        raise ValueError("a hardware profile is a mapping")
    for key in ("sensors", "motors"):
        if not isinstance(profile.get(key), dict) or "port" not in profile[key]:
            raise ValueError(f"`{key}` needs a `port` (check the profile with `pfc hardware`)")
    if not profile["sensors"].get("frame"):
        raise ValueError("`sensors.frame` must list the sensors in frame order")
    return profile


class Link:
    """One serial port: a reader thread, reconnection with back-off, counters."""

    def __init__(self, url: str, baud: int, on_frame, name: str):
        self.url, self.baud, self.on_frame, self.name = url, baud, on_frame, name
        self.port = None
        self.reader = protocol.FrameReader()
        self.lost = 0                     # times the port was lost
        self.seq = 0
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name=f"pfc-{name}", daemon=True)

    def start(self):
        self._thread.start()
        return self

    def close(self):
        self._stop.set()
        self._thread.join(timeout=2)
        with self._lock:
            if self.port is not None:
                self.port.close()

    def _open(self):
        import serial
        port = serial.serial_for_url(self.url, baudrate=self.baud, timeout=0.02)
        with self._lock:
            self.port = port

    def _run(self):
        delay = 0.05
        while not self._stop.is_set():
            if self.port is None:
                try:
                    self._open()
                    delay = 0.05
                except Exception:
                    self._stop.wait(delay)
                    delay = min(delay * 2, 2.0)      # back off, up to 2 s between attempts
                    continue
            try:
                data = self.port.read(512)
            except Exception:
                self._drop()
                continue
            for frame in self.reader.feed(data):
                self.on_frame(frame)

    def _drop(self):
        with self._lock:
            if self.port is not None:
                try:
                    self.port.close()
                except Exception:
                    pass
            self.port = None
        self.lost += 1

    def send(self, kind: str, fields) -> bool:
        with self._lock:
            port = self.port
        if port is None:
            return False
        try:
            port.write(protocol.encode(kind, self.seq, fields))
        except Exception:
            self._drop()
            return False
        self.seq = (self.seq + 1) % protocol.SEQ_MOD
        return True


def calibrate(profile: dict, tables, fields) -> dict:
    """Readings keyed by sensor name from an S frame's fields, in real units."""
    out, i = {}, 0
    kinds = {name: (kind, count) for name, kind, count, _, _ in tables.SENSORS}
    for name in profile["sensors"]["frame"]:
        kind, count = kinds[name]
        cal = profile.get("calibration", {}).get(name, {})
        if kind == "distance":
            values = []
            for raw in fields[i:i + count]:
                raw = int(raw)
                # cm = a / (count - b) - c; a count at or below b is out of range: far
                values.append(cal["a"] / (raw - cal["b"]) - cal["c"] if raw > cal["b"] else 1000.0)
            out[name] = values
            i += count
        elif kind == "compass":
            out[name] = (int(fields[i]) * cal.get("scale", 1) + cal.get("offset", 0)) % 360
            i += 1
        else:
            out[name] = [protocol.parse_receiver(f) for f in fields[i:i + count]]
            i += count
    if i != len(fields):
        raise ValueError(f"the sensor frame has {len(fields)} fields, the profile expects {i}")
    return out


class RunLoop:
    def __init__(self, controller, tables, profile, log=None, verbose=False, clock=time.monotonic):
        self.ctl, self.t, self.profile = controller, tables, profile
        self.period = profile.get("period_ms", tables.PERIOD_MS) / 1000.0
        self.deadline = profile.get("watchdog_ms", 3 * tables.PERIOD_MS) / 1000.0
        self.log, self.verbose, self.clock = log, verbose, clock
        self.latest = None                # (receive time, readings)
        self.rejected = 0                 # frames that were valid but unreadable as readings
        self.stops = 0
        self.lost_seen = 0                # port losses already answered with a Stop
        self.quit = threading.Event()
        s, mo = profile["sensors"], profile["motors"]
        self.sensors = Link(s["port"], s.get("baud", 38400), self._on_sensor, "sensors")
        self.motors = Link(mo["port"], mo.get("baud", 38400), lambda frame: None, "motors")

    def _on_sensor(self, frame):
        kind, _, fields = frame
        if kind != "S":
            return
        try:
            self.latest = (self.clock(), calibrate(self.profile, self.t, fields))
        except (ValueError, KeyError, ZeroDivisionError):
            self.rejected += 1

    def command(self, name: str, strides) -> None:
        self.motors.send("C", protocol.command_fields(name, strides[0], strides[1]))

    def tick(self) -> dict:
        now = self.clock()
        entry = {"t": round(now, 3)}
        latest = self.latest
        if latest is not None:
            entry["frame_age_s"] = round(now - latest[0], 3)   # since the last valid sensor frame
        lost = self.sensors.lost + self.motors.lost
        if lost > self.lost_seen:                          # a port went away: stop, if we still can
            self.lost_seen = lost
            self.command(STOP, self.ctl.strides)
            self.stops += 1
            entry.update(port_lost=True, behavior=STOP)
        elif latest is None or now - latest[0] > self.deadline:
            self.command(STOP, self.ctl.strides)          # the sensors went quiet: stop first
            self.stops += 1
            entry.update(watchdog=True, behavior=STOP)
        else:
            readings = latest[1]
            try:
                d = self.ctl.step(readings)
            except Exception as e:                         # a bad reading, or worse: stop
                self.command(STOP, self.ctl.strides)
                self.stops += 1
                entry.update(error=str(e), behavior=STOP)
            else:
                self.command(d.behavior, self.ctl.strides)
                entry.update(readings=readings, decision=d.to_dict(), behavior=d.behavior)
        entry["counters"] = {"sensors": self.sensors.reader.counters.as_dict(), "rejected": self.rejected,
                             "lost": self.sensors.lost + self.motors.lost, "stops": self.stops}
        if self.log is not None:
            self.log.write(json.dumps(entry, sort_keys=True, default=_plain) + "\n")
            self.log.flush()
        return entry

    def run(self, max_ticks: int | None = None) -> None:
        self.sensors.start()
        self.motors.start()
        ticks, next_at = 0, self.clock()
        try:
            while not self.quit.is_set() and (max_ticks is None or ticks < max_ticks):
                entry = self.tick()
                ticks += 1
                if self.verbose:
                    print(f"\r{entry['behavior']:>12}  tick {ticks}  stops {self.stops}", end="", flush=True)
                next_at += self.period
                self.quit.wait(max(0.0, next_at - self.clock()))
        finally:
            self.command(STOP, self.ctl.strides)          # on the way out, always stop the robot
            self.sensors.close()
            self.motors.close()


def _plain(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return str(value)
