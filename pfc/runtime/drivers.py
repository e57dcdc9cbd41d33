"""Serial links to the robot's boards and the run loop: read sensors, step, send the command.

On pyserial's `serial_for_url`, so device paths and `loop://`, `socket://`, `spy://` URLs all
work. A reader thread per link feeds `protocol.FrameReader`. The run loop sends Stop before
anything else whenever the sensor frames stop (the watchdog), the port is lost, a step fails,
or the process is told to quit.
"""

from __future__ import annotations

import errno
import json
import math
import os
import select
import stat
import sys
import threading
import time

from . import protocol, tick

STOP = "Stop"


MAX_TEXT = 4 * 2 ** 20     # bytes: a spec, world, profile or mission (the bundled ones are under 20 kB)


class NotAFile(OSError):
    """A path that names no regular file, or one too large to be what it claims."""


def read_file(path: str, limit: int = MAX_TEXT) -> bytes:
    """A regular file's bytes, at most `limit` of them. A device (/dev/zero), a FIFO or a
    socket is refused before a byte is read: reading one may never end."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))   # a FIFO opens at once
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise IsADirectoryError(errno.EISDIR, "is a directory", path)
        if not stat.S_ISREG(info.st_mode):
            kind = ("a character device" if stat.S_ISCHR(info.st_mode) else "a block device"
                    if stat.S_ISBLK(info.st_mode) else "a FIFO" if stat.S_ISFIFO(info.st_mode) else "a socket")
            raise NotAFile(errno.EINVAL, f"is {kind}, not a regular file", path)
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(limit + 1 - size, 2 ** 20))
            if not chunk:
                return b"".join(chunks)
            chunks.append(chunk)
            size += len(chunk)
        raise NotAFile(errno.EFBIG, f"is larger than {limit // 2 ** 20} MiB", path)
    finally:
        os.close(fd)


def load_document(path: str):
    """A JSON or YAML file: PyYAML when it is installed, else pfc's own YAML subset reader."""
    try:
        text = read_file(path).decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"not UTF-8 text (byte {e.start})") from None
    except OSError as e:                  # said as `path: why`, by the caller
        raise ValueError(e.strerror or str(e)) from None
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


PERIOD_MS = (10, 1000)     # a control period: 10 ms is the sleep and scheduling jitter of a
                           # small Linux board; past 1 s the robot walks blind between decisions
WATCHDOG_MAX_MS = 2000     # the longest a robot may walk on its last reading
LOG_PATIENCE = 0.05        # s: the longest a tick waits for a pipe to take the rest of a log line


def limits(profile: dict, spec_period_ms: float | None) -> list[tuple[tuple, str, str]]:
    """(key path, problem, hint) for each figure that would make the run loop unsafe or crash it.
    `pfc hardware` reports them at their line; the run loop refuses to start on any."""
    out = []

    def number(x):
        return x.__class__ in (int, float) and math.isfinite(x)

    def shown(x):
        return f"{x:g}" if number(x) else repr(x)[:40]

    period = profile.get("period_ms", spec_period_ms)
    if period is not None and not (number(period) and PERIOD_MS[0] <= period <= PERIOD_MS[1]):
        # the profile's own figure, or the spec's when the profile has none: the one the loop runs at
        whose = "" if "period_ms" in profile else "the spec's period of "
        out.append((("period_ms",), f"{whose}{shown(period)} ms is not a control period",
                    f"between {PERIOD_MS[0]} and {PERIOD_MS[1]} ms" +
                    ("" if "period_ms" in profile else ": set `period_ms` in the profile or change the spec")))
        period = None
    if "watchdog_ms" in profile:
        watchdog = profile["watchdog_ms"]
        if not (number(watchdog) and 0 < watchdog <= WATCHDOG_MAX_MS):
            out.append((("watchdog_ms",), f"{shown(watchdog)} ms is not a watchdog",
                        f"at most {WATCHDOG_MAX_MS} ms: the robot walks that long on its last reading"))
        elif number(period) and watchdog <= period:
            out.append((("watchdog_ms",), f"a {watchdog:g} ms watchdog is not longer than the {period:g} ms period",
                        "a frame arrives once a period: the watchdog would stop a healthy robot; "
                        f"e.g. {min(3 * period, WATCHDOG_MAX_MS):g}"))
    for name, cal in (profile.get("calibration") or {}).items():
        if isinstance(cal, dict):
            out += [(("calibration", name, *where), message, hint)
                    for where, message, hint in calibration_limits(cal, number, shown)]
    return out


DISTANCE_KINDS = ("inverse", "linear", "table")    # a distance calibration's `kind`; inverse when none is given
FAULT_WHY = "the sensor-fault counts 0 and -1 would calibrate as distances"


def calibration_limits(cal: dict, number, shown) -> list[tuple[tuple, str, str | None]]:
    """(key path within the calibration, problem, hint) for one sensor's calibration. A `scale`
    without a `kind` is a compass's; anything else a distance sensor's."""
    kind = cal.get("kind", "inverse")
    if kind not in DISTANCE_KINDS:
        return [(("kind",), f"{shown(kind)} is not a calibration kind",
                 "inverse (the default: cm = a / (count - b) - c), linear or table")]
    keys = {"inverse": ("a", "b", "c", "offset"), "linear": ("scale", "offset"), "table": ()}[kind]
    out = [((key,), f"{shown(cal[key])} is not a finite number", None)
           for key in keys if key in cal and not number(cal[key])]
    if kind == "table":
        return out + table_limits(cal.get("points"), number, shown)
    if kind == "linear":
        if "scale" in cal and number(cal["scale"]) and cal["scale"] == 0:
            out.append((("scale",), "a scale of 0 makes every count the same distance",
                        "cm per count: 1 for a sensor that reports centimetres"))
        top = cal.get("max_count")
        if "max_count" in cal and not (top.__class__ is int and top >= 1):
            out.append((("max_count",), f"{shown(top)} is not a largest count",
                        "the largest count the sensor sends, a whole number >= 1: e.g. 255 for an 8-bit count"))
        return out
    if "scale" in cal and "kind" not in cal:
        scale = cal["scale"]
        if not (number(scale) and 0 < scale <= 360 and abs(360 / scale - round(360 / scale)) < 1e-9):
            out.append((("scale",), f"a compass scale of {shown(scale)} degrees makes no sectors",
                        "the degrees per sector, dividing 360: 45 for the RDCM-802's 8 directions"))
    for key, why in (("b", FAULT_WHY), ("c", "any count, however large (noise), would calibrate as a distance")):
        if key in cal and number(cal[key]) and cal[key] < 0:
            out.append(((key,), f"{key} = {cal[key]:g} is negative: {why}",
                        "cm = a / (count - b) - c with b >= 0 and c >= 0, as the GP2D02's fit has"))
    if "a" in cal and number(cal["a"]) and cal["a"] <= 0:
        out.append((("a",), f"a = {cal['a']:g}: the count would rise with distance",
                    "cm = a / (count - b) - c with a > 0, as the GP2D02's count falls as distance grows"))
    return out


def table_limits(points, number, shown) -> list[tuple[tuple, str, str | None]]:
    """The problems of a table's [count, cm] points: at least two, whole counts >= 1, distances
    >= 0, and both strictly rising or falling (one count per distance, so the table inverts)."""
    if not isinstance(points, list) or len(points) < 2:
        return [(("points",), "a table needs at least 2 [count, cm] points", None)]
    for j, p in enumerate(points):
        if not (isinstance(p, list) and len(p) == 2 and p[0].__class__ is int and number(p[1])):
            return [((f"points[{j}]",), f"{shown(p)} is not a [count, cm] point",
                     "a whole count and the distance it was measured at, in cm")]
        if p[0] < 1:
            return [((f"points[{j}]",), f"count {p[0]} is a sensor-fault code, not a reading: {FAULT_WHY}",
                     "a table's counts are 1 or more")]
        if p[1] < 0:
            return [((f"points[{j}]",), f"{p[1]:g} cm is no distance", "a table's distances are 0 cm or more")]
    for column, what in ((0, "count"), (1, "distance")):
        rising = points[1][column] > points[0][column]
        for j in range(1, len(points)):
            here, before = points[j][column], points[j - 1][column]
            if here == before or (here > before) != rising:
                said = f"the {what} {here:g}" + (" cm" if column else "")
                return [((f"points[{j}]",), f"{said} is points[{j - 1}]'s too" if here == before else
                         f"{said} does not continue the {'rising' if rising else 'falling'} {what}s before it",
                         "a table's counts and distances each strictly rise or strictly fall from point to point "
                         f"(points[{j - 1}] is {points[j - 1]})")]
    return []


BAUDS = (1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)
DEFAULT_BAUD = 38400
# the keys each calibration needs: a distance sensor's by its `kind`, a compass's
CALIBRATION_KEYS = {"inverse": ("a", "b", "c"), "linear": ("scale", "max_count"), "table": ("points",),
                    "compass": ("scale",)}


def load_profile(path: str, tables=None) -> dict:
    """A hardware profile, as `pfc hardware --spec` validates it (without its line numbers),
    against the package's `tables` when given: every sensor in the frame once, each calibrated."""
    return check_profile(load_document(path), tables)


def check_profile(profile, tables=None) -> dict:
    """The profile, when it is one the run loop can drive with `tables`; ValueError saying why not."""
    if not isinstance(profile, dict):
        raise ValueError("a hardware profile is a mapping")
    for key in ("sensors", "motors"):
        port = profile.get(key)
        if not isinstance(port, dict) or not isinstance(port.get("port"), str) or not port["port"]:
            raise ValueError(f"`{key}` needs a `port`: a device path or a pyserial URL "
                             "(check the profile with `pfc hardware`)")
        baud = port.get("baud", DEFAULT_BAUD)
        if baud.__class__ is not int or baud not in BAUDS:
            raise ValueError(f"`{key}.baud`: {str(baud)[:20]} is not a standard baud rate (e.g. 9600, 38400 or 115200)")
    frame = profile["sensors"].get("frame")
    if not isinstance(frame, list) or not frame or not all(isinstance(n, str) for n in frame):
        raise ValueError("`sensors.frame` must list the sensors in frame order")
    calibration = profile.get("calibration") or {}
    if not isinstance(calibration, dict):
        raise ValueError("`calibration` must map sensor names to their calibration")
    if tables is not None:
        kinds = {name: kind for name, kind, *_ in tables.SENSORS}
        if sorted(frame) != sorted(kinds):
            raise ValueError(f"`sensors.frame` must list each of the controller's sensors once: {', '.join(kinds)}")
        for name, kind in kinds.items():
            cal = calibration.get(name)
            form = cal.get("kind", "inverse") if kind == "distance" and isinstance(cal, dict) else kind
            if kind == "compass" and isinstance(cal, dict) and "kind" in cal:
                raise ValueError(f"`calibration.{name}`: a compass calibration has no `kind`, only scale and offset")
            missing = [k for k in CALIBRATION_KEYS.get(form, ()) if not isinstance(cal, dict) or k not in cal]
            if missing:
                raise ValueError(f"`calibration.{name}` needs {', '.join(missing)} for the {kind} sensor"
                                 + (f" ({form} calibration)" if kind == "distance" and form != "inverse" else ""))
    problems = limits(profile, tables.PERIOD_MS if tables is not None else None)
    if problems:
        path_, message, hint = problems[0]
        raise ValueError(f"`{'.'.join(path_)}`: {message}" + (f" ({hint})" if hint else ""))
    return profile


def port_problem(name: str, url: str, error: BaseException) -> str:
    """Why `url` would not open, said for a person: the port, the OS's error, and what to try."""
    code = getattr(error, "errno", None)
    text = os.strerror(code) if isinstance(code, int) else str(error) or type(error).__name__
    if code in (errno.EACCES, errno.EPERM):
        hint = ("this user may not open it: serial ports belong to the `dialout` group "
                "(`sudo usermod -aG dialout $USER`, then log in again)")
    elif code in (errno.ENOENT, errno.ENODEV, errno.ENXIO):
        hint = f"no such port; {serial_ports()}"
    elif code == errno.EBUSY:
        hint = "another program has it open (`fuser` names it)"
    else:
        hint = f"is it a serial port? {serial_ports()}"
    return f"{name} port {url}: {text} ({hint})"


def serial_ports() -> str:
    """The serial ports pyserial finds on this machine, as a phrase."""
    try:
        from serial.tools import list_ports
        found = sorted(p.device for p in list_ports.comports())
    except Exception as e:               # listing is a courtesy: never a second failure
        return f"the serial ports could not be listed ({e})"
    return "serial ports found: " + ", ".join(found) if found else "pyserial finds no serial port on this machine"


# ---------------------------------------------------------------- versions and hot reload

MANIFEST = "manifest.json"
RELOAD = "reload"          # TARGET/reload names the version a loop started with --reload-from should run


def version_id(package: str, manifest: dict) -> str:
    """The folder name a deploy gives a version: the package and its spec's hash."""
    return f"{package}-{manifest['spec_sha256'][:12]}"


def file_problems(folder: str, manifest: dict) -> list[str]:
    """How the package's files differ from its manifest: missing, changed, or not in it."""
    import hashlib
    problems = []
    for name, digest in sorted(manifest["files"].items()):
        path = os.path.join(folder, name)
        if not os.path.isfile(path):
            problems.append(f"{name} is missing")
            continue
        try:
            if hashlib.sha256(read_file(path)).hexdigest() != digest:
                problems.append(f"{name} does not match the manifest (edited after compiling?)")
        except OSError as e:
            problems.append(f"{name} cannot be read: {e.strerror or e}")
    extra = sorted(set(os.listdir(folder)) - set(manifest["files"]) - {MANIFEST, "__pycache__"})
    return problems + [f"{name} is not in the manifest" for name in extra]


class ReloadRefused(Exception):
    """Why a version named in TARGET/reload was not switched to; the running one drives on."""


class Reloader:
    """Hot reload, proved first: `pfc deploy --reload` names a new version in TARGET/reload; at
    a tick boundary the loop switches to it only when its files match its manifest, its checks
    were clean when it was compiled (the manifest's `checks`), and the running profile fits its
    sensors. The run loop's own code (this file) is not replaced: a new controller is."""

    def __init__(self, root: str, package_dir: str, mission, profile: dict, arbiter: str | None = None):
        self.root, self.mission, self.profile, self.arbiter = root, mission, profile, arbiter
        self.package = os.path.basename(os.path.normpath(package_dir))
        with open(os.path.join(package_dir, MANIFEST), encoding="utf-8") as f:
            self.version = version_id(self.package, json.load(f))
        self.seen = None                  # the reload file as last read: (inode, mtime, size)

    def poll(self):
        """(controller, tables, version) to switch to now, or None. Raises ReloadRefused."""
        try:
            st = os.stat(os.path.join(self.root, RELOAD))
        except OSError:
            return None
        key = (st.st_ino, st.st_mtime_ns, st.st_size)
        if key == self.seen:
            return None
        self.seen = key
        try:
            wanted = read_file(os.path.join(self.root, RELOAD), 200).decode("utf-8").strip()
        except (OSError, UnicodeDecodeError) as e:
            raise ReloadRefused(f"{RELOAD}: {e}") from None
        if wanted == self.version:
            return None
        return self.load(wanted)

    def load(self, vid: str):
        import importlib.util
        if not vid or "/" in vid or vid.startswith(".") or not vid.startswith(self.package + "-"):
            raise ReloadRefused(f"{vid[:60]!r} is not a version of {self.package}")
        folder = os.path.join(self.root, "versions", vid, self.package)
        try:
            manifest = json.loads(read_file(os.path.join(folder, MANIFEST)))
            problems = file_problems(folder, manifest)
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
            raise ReloadRefused(f"{vid}: no manifest it can be checked against ({e})") from None
        if problems:
            raise ReloadRefused(f"{vid}: its files do not match its manifest: " + "; ".join(problems))
        checks = manifest.get("checks")
        if not isinstance(checks, dict) or checks.get("clean") is not True:
            said = f"{checks.get('errors')} errors, {checks.get('warnings')} warnings" if isinstance(checks, dict) \
                else "no outcome recorded"
            raise ReloadRefused(f"{vid}: its checks were not clean when it was compiled ({said})")
        name = "_pfc_reload_" + "".join(c if c.isalnum() else "_" for c in vid)
        try:
            spec = importlib.util.spec_from_file_location(name, os.path.join(folder, "__init__.py"),
                                                          submodule_search_locations=[folder])
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            spec.loader.exec_module(module)
            check_profile(self.profile, module.tables)
            controller = module.Controller(self.mission, self.arbiter)
        except Exception as e:            # whatever the new version does wrong, the old one drives on
            sys.modules.pop(name, None)
            raise ReloadRefused(f"{vid}: it does not load here: {str(e)[:200]}") from None
        return controller, module.tables, vid


def tell(report, message: str) -> None:
    """Say `message` through `report` (stderr, in the package), if there is one; a report that
    fails (a closed stderr) must not end a link or a tick."""
    if report is not None:
        try:
            report(message)
        except Exception:
            pass


class Link:
    """One serial port: a reader thread, reconnection with back-off, counters. A port that will
    not open is said on stderr (`report`) at each attempt, with the wait before the next."""

    def __init__(self, url: str, baud: int, on_frame, name: str, report=None):
        self.url, self.baud, self.on_frame, self.name = url, baud, on_frame, name
        self.report = report              # report(message): told each failed attempt to open
        self.problem = None               # why the port would not open, until it opens
        self.port = None
        self.reader = protocol.FrameReader()
        self.lost = 0                     # times the port was lost
        self.faults = 0                   # frames whose handling failed (never the thread)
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
        # a write that cannot finish in 0.2 s (a board that stopped reading) loses the port
        # instead of stalling the control loop
        port = serial.serial_for_url(self.url, baudrate=self.baud, timeout=0.02, write_timeout=0.2)
        self.reader.buffer.clear()           # half a frame from before the loss is no part of a new one
        with self._lock:
            self.port = port
        return port

    def _run(self):
        delay = 0.05
        while not self._stop.is_set():
            with self._lock:
                port = self.port
            if port is None:
                try:
                    port = self._open()
                    delay = 0.05
                    if self.problem is not None:
                        self.problem = None
                        self._say(f"pfc: {self.name} port {self.url}: open")
                except Exception as e:
                    self.problem = port_problem(self.name, self.url, e)
                    self._say(f"pfc: {self.problem}; trying again in {delay:g} s")
                    self._stop.wait(delay)
                    delay = min(delay * 2, 2.0)      # back off, up to 2 s between attempts
                    continue
            try:
                data = port.read(512)
            except Exception:
                self._drop(port)
                continue
            if port is not self.port:            # lost (by a failed write) while we read: not its data
                continue
            try:
                frames = self.reader.feed(data)
            except Exception:                # a fault of the reader's own: start afresh
                self.faults += 1
                self.reader.buffer.clear()
                continue
            for frame in frames:
                try:
                    self.on_frame(frame)
                except Exception:            # whatever a frame holds, the link reads on
                    self.faults += 1

    def _say(self, message: str) -> None:
        tell(self.report, message)

    def _drop(self, port):
        """Close `port` and count one loss, unless it was dropped already (by the other thread)."""
        with self._lock:
            if self.port is not port:
                return
            self.port = None
        try:
            port.close()
        except Exception:
            pass
        self.lost += 1

    def send(self, kind: str, fields) -> bool:
        with self._lock:
            port = self.port
        if port is None:
            return False
        try:
            port.write(protocol.encode(kind, self.seq, fields))
        except Exception:
            self._drop(port)
            return False
        self.seq = (self.seq + 1) % protocol.SEQ_MOD
        return True


def check_ports(profile: dict, out=None) -> bool:
    """Open and close each port of the profile, saying how each went (on `out`, stdout by
    default); True if all opened."""
    import serial
    out = out or sys.stdout
    ok = True
    for name in ("sensors", "motors"):
        url = profile[name]["port"]
        try:
            serial.serial_for_url(url, baudrate=profile[name].get("baud", DEFAULT_BAUD), timeout=0.02).close()
        except Exception as e:
            ok = False
            print(port_problem(name, url, e), file=out)
        else:
            print(f"{name} port {url}: opens", file=out)
    return ok


class FrameError(ValueError):
    """A valid frame whose fields are not readings: it is rejected and counted."""


def integer(field: str) -> int:
    """A number field as docs/protocol.md writes it: an optional `-` and 1 to 9 decimal digits."""
    digits = field[1:] if field.startswith("-") else field
    if not 1 <= len(digits) <= 9 or not all("0" <= c <= "9" for c in digits):
        raise FrameError(f"{field[:12]!r} is not a number field")
    return int(field)


def distance(cal: dict, raw: int) -> float | None:
    """cm for a distance count by its calibration, or None where it has none: at or below `b`
    (inverse), below 1 or above `max_count` (linear), outside the table's counts (table). So
    the sensor-fault counts 0 and -1 are no distance in any kind (limits() keeps a table's
    counts at 1 or more). A table is searched by halves: a few steps per element each tick."""
    kind = cal.get("kind")
    if kind is None or kind == "inverse":
        return cal["a"] / (raw - cal["b"]) - cal["c"] if raw > cal["b"] else None
    if kind == "linear":
        return cal["scale"] * raw + cal.get("offset", 0) if 0 < raw <= cal["max_count"] else None
    points = cal["points"]
    first, last = points[0][0], points[-1][0]
    rising = first < last
    if not (first <= raw <= last if rising else last <= raw <= first):
        return None
    lo, hi = 0, len(points) - 1
    while hi - lo > 1:                     # the segment [lo, hi] whose counts hold raw
        mid = (lo + hi) // 2
        if (points[mid][0] <= raw) == rising:
            lo = mid
        else:
            hi = mid
    (c0, d0), (c1, d1) = points[lo], points[hi]
    return d0 + (d1 - d0) * (raw - c0) / (c1 - c0)


def calibrate(profile: dict, tables, fields) -> dict:
    """Readings keyed by sensor name, in real units, from an S frame's fields; FrameError when
    the frame is not a whole set of valid readings.

    There is no safe value to put in place of an invalid element: read as far it walks the robot
    into what the sensor missed, read as near it turns the robot away from nothing. So a frame
    with one invalid element is refused whole, and the run loop stops the robot until a valid
    frame arrives. Invalid: a wrong number of fields; a number field that is not an optional `-`
    and 1 to 9 digits; a distance count its calibration has no distance for (`distance`: the
    sensor-fault codes 0 and -1 are none) or one that calibrates below 0 cm; a compass value
    outside its sectors; a receiver field that is not `-`, `W<id>` or `S<id>`. A valid distance
    beyond the sensor's `range` reads its maximum + 1 (far: the sensor cannot tell more), nearer
    than the range's minimum it reads the minimum."""
    kinds = {name: (k, kind, count) for k, (name, kind, count, _, _) in enumerate(tables.SENSORS)}
    frame = profile["sensors"]["frame"]
    expected = sum(kinds[name][2] if kinds[name][1] != "compass" else 1 for name in frame)
    if len(fields) != expected:
        raise FrameError(f"the sensor frame has {len(fields)} fields, the profile expects {expected}")
    out, i = {}, 0
    for name in frame:
        k, kind, count = kinds[name]
        cal = profile.get("calibration", {}).get(name, {})
        if kind == "distance":
            lo, hi = tables.SENSOR_RANGES[k] or (0, math.inf)
            values = []
            for j, field in enumerate(fields[i:i + count]):
                raw = integer(field)
                d = distance(cal, raw)
                if d is None or d < 0:
                    raise FrameError(f"`{name}[{j}]` count {raw} is no distance (calibrated: "
                                     f"{'none' if d is None else f'{d:.1f} cm'})")
                values.append(float(hi + 1) if d > hi else max(d, float(lo)))   # cm are floats
            out[name] = values
            i += count
        elif kind == "compass":
            raw, scale = integer(fields[i]), cal.get("scale", 1)
            sectors = round(360 / scale)               # limits() made scale divide 360
            if not 0 <= raw < sectors:
                raise FrameError(f"`{name}` value {raw} is outside its {sectors} sectors")
            out[name] = (raw * scale + cal.get("offset", 0)) % 360
            i += 1
        else:
            try:
                out[name] = [protocol.parse_receiver(f) for f in fields[i:i + count]]
            except ValueError as e:
                raise FrameError(f"`{name}`: {e}") from None
            i += count
    return out


def open_log(path: str):
    """The run loop's log: appended to, unbuffered (whole lines: see RunLoop.write_log) and never
    blocking, so that a FIFO nobody reads, or one that fills, cannot stall the robot's loop."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NONBLOCK, 0o644)
    except OSError as e:
        if e.errno == errno.ENXIO:
            raise OSError(e.errno, "a FIFO that nobody reads: start its reader first") from None
        raise
    return os.fdopen(fd, "ab", buffering=0)


LOG_FORMAT = 1         # the robot's log: a header line, then one line per tick
TELEMETRY_MAX = 60_000  # bytes: a datagram; a tick's line is about 2 kB


class Telemetry:
    """Each tick's log line as one UDP datagram to each `udp://HOST:PORT` (`pfc monitor` listens).
    UDP because a send never waits: the socket is non-blocking and a datagram the network or a
    full buffer cannot take is dropped and counted, so control never waits on a laptop that
    went away; no connection to keep, and a broadcast address lets any machine on the network
    watch. Each datagram carries `seq`, so the monitor counts what it missed."""

    def __init__(self, *urls: str):
        import socket
        self.destinations = [telemetry_address(url) for url in urls]
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        self.sock.setblocking(False)
        self.seq = 0
        self.dropped = 0                 # datagrams not sent (a full buffer, no route, refused)

    def send(self, entry: dict) -> None:
        self.seq += 1
        data = json.dumps(dict(entry, seq=self.seq), sort_keys=True, default=_plain).encode()
        if len(data) > TELEMETRY_MAX:    # too large for a datagram
            self.dropped += len(self.destinations)
            return
        for destination in self.destinations:
            try:
                self.sock.sendto(data, destination)
            except OSError:              # never the control loop's problem
                self.dropped += 1

    def close(self) -> None:
        self.sock.close()


def telemetry_address(url: str) -> tuple[str, int]:
    """(host, port) of `udp://HOST:PORT`; ValueError saying what is expected otherwise."""
    import socket
    rest = url[len("udp://"):] if url.startswith("udp://") else None
    host, _, port = (rest or "").rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"expected udp://HOST:PORT (the machine running `pfc monitor`), not {url!r}")
    try:
        return socket.gethostbyname(host.strip("[]")), int(port)
    except OSError as e:
        raise ValueError(f"{host}: {e}") from None


class RunLoop:
    def __init__(self, controller, tables, profile, log=None, verbose=False, clock=time.monotonic,
                 report=None, telemetry: Telemetry | None = None, reloader: Reloader | None = None):
        self.ctl, self.t, self.profile = controller, tables, profile
        self.period = profile.get("period_ms", tables.PERIOD_MS) / 1000.0
        self.deadline = profile.get("watchdog_ms", min(3 * self.period * 1000, WATCHDOG_MAX_MS)) / 1000.0
        self.log, self.verbose, self.clock = log, verbose, clock
        self.telemetry = telemetry
        self.ticks_sent = 0
        self.reloader = reloader
        self.report = report
        self.latest = None                # (receive time, readings)
        self.rejected = 0                 # frames that arrived intact but were not valid readings
        self.refused = None               # why the newest such frame was refused, until the next valid one
        self.stops = 0
        self.log_failed = None            # why the log stopped being written, once it did
        self.log_dropped = 0              # lines a full pipe had no room for
        self.lost_seen = 0                # port losses already answered with a Stop
        self.quit = threading.Event()
        s, mo = profile["sensors"], profile["motors"]
        self.sensors = Link(s["port"], s.get("baud", DEFAULT_BAUD), self._on_sensor, "sensors", report)
        self.motors = Link(mo["port"], mo.get("baud", DEFAULT_BAUD), lambda frame: None, "motors", report)

    def _on_sensor(self, frame):
        kind, _, fields = frame
        if kind != "S":
            return
        try:
            readings = calibrate(self.profile, self.t, fields)
        except Exception as e:             # each frame judged on its own; an invalid one stops the robot
            self.rejected += 1
            self.latest, self.refused = None, str(e)[:200]
            return
        self.latest, self.refused = (self.clock(), readings), None

    def command(self, name: str, strides) -> None:
        self.motors.send("C", protocol.command_fields(name, strides[0], strides[1]))

    def tick(self) -> dict:
        now = self.clock()
        entry = {"t": round(now, 3)}
        latest = self.latest
        if latest is not None:
            entry["frame_age_s"] = round(now - latest[0], 3)   # since the last valid sensor frame
        swap = self._reload(entry)
        lost = self.sensors.lost + self.motors.lost
        if swap is not None:                               # a new version, proved: Stop this one tick
            self.command(STOP, self.ctl.strides)
            self.stops += 1
            old, (new, tables, vid) = self.ctl, swap
            if list(new.route) == list(old.route):
                new.leg, new.complete = old.leg, old.complete   # the mission goes on where it was
            self.ctl, self.t = new, tables
            entry.update(reloaded={"from": self.reloader.version, "to": vid}, behavior=STOP)
            self.reloader.version = vid
            self._say(f"pfc: now running {vid}")
        elif lost > self.lost_seen:                        # a port went away: stop, if we still can
            self.lost_seen = lost
            self.latest = None                             # and nothing but Stop until a fresh frame
            self.command(STOP, self.ctl.strides)
            self.stops += 1
            entry.update(port_lost=True, behavior=STOP)
        elif latest is None and self.refused is not None:
            self.command(STOP, self.ctl.strides)          # the newest frame was invalid: stop
            self.stops += 1
            entry.update(refused=self.refused, behavior=STOP)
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
        problems = {link.name: link.problem for link in (self.sensors, self.motors) if link.problem}
        if problems:
            entry["port_problems"] = problems              # a port that will not open, and why
        entry["counters"] = {"sensors": self.sensors.reader.counters.as_dict(), "rejected": self.rejected,
                             "lost": self.sensors.lost + self.motors.lost, "stops": self.stops,
                             "log_dropped": self.log_dropped}
        if self.telemetry is not None:
            entry["counters"]["telemetry_dropped"] = self.telemetry.dropped
        self.write_log(entry)
        if self.telemetry is not None:
            self.ticks_sent += 1
            if self.ticks_sent % max(1, round(1.0 / self.period)) == 0:
                self.telemetry.send(self.log_header())     # once a second: a monitor may start late
            self.telemetry.send(entry)
        return entry

    def _reload(self, entry):
        if self.reloader is None:
            return None
        try:
            return self.reloader.poll()
        except ReloadRefused as e:
            entry["reload_refused"] = str(e)
            self._say(f"pfc: not switching: {e}; the running version drives on")
            return None

    def _say(self, message: str) -> None:
        tell(self.report, message)

    def write_log(self, entry) -> None:
        """One whole JSON line, or none. Driving matters more than logging: a log that cannot be
        written (a full disk, a file too large) is cut back to its last whole line and given up,
        said once on stderr, and the robot goes on. A pipe that is full (its reader is slow)
        loses this line, counted in `log_dropped`, and the next is tried; a line the pipe took
        only part of is finished within LOG_PATIENCE or the log is given up (it would be torn).
        `self.log` is a binary, unbuffered, non-blocking file."""
        if self.log is None or self.log_failed is not None:
            return
        line = (json.dumps(entry, sort_keys=True, default=_plain) + "\n").encode()
        try:
            start = self.log.seek(0, os.SEEK_END)
        except (OSError, ValueError):
            start = None                                   # a pipe or a device: nothing to cut back
        try:
            view, waited = memoryview(line), 0.0
            while view:
                n = self.log.write(view)
                if n is None:                              # would block: the pipe is full
                    if len(view) == len(line):
                        self.log_dropped += 1
                        return
                    if waited >= LOG_PATIENCE:
                        raise OSError("the log's reader took part of a line and no more")
                    select.select([], [self.log], [], 0.005)
                    waited += 0.005
                    continue
                if not n:
                    raise OSError("the log took no bytes")
                view = view[n:]
        except (OSError, ValueError) as e:
            self.log_failed = str(e)
            if start is not None:
                try:
                    os.ftruncate(self.log.fileno(), start)
                except (OSError, ValueError):
                    pass
            print(f"pfc: the log is no longer written ({e}); the robot carries on", file=sys.stderr)

    def log_header(self) -> dict:
        """The log's first line (docs/protocol.md, "The robot's log"): what `pfc replay` needs
        to show the run without the package."""
        t = self.t
        return {"pfc_log": LOG_FORMAT, "robot": t.ROBOT, "arbiter": self.ctl.arbiter,
                "period_s": self.period, "watchdog_s": self.deadline,
                "ports": {"sensors": self.sensors.url, "motors": self.motors.url},
                "sensors": [[name, kind, count] for name, kind, count, *_ in t.SENSORS],
                "directions": list(t.DIRECTIONS), "modules": list(t.MODULES), "levels": tick.distance_levels(t)}

    def run(self, max_ticks: int | None = None) -> None:
        self.write_log(self.log_header())
        if self.telemetry is not None:
            self.telemetry.send(self.log_header())
        self.sensors.start()
        self.motors.start()
        ticks, next_at = 0, self.clock()
        try:
            while not self.quit.is_set() and (max_ticks is None or ticks < max_ticks):
                entry = self.tick()
                ticks += 1
                if self.verbose:
                    print(f"\r{entry['behavior']:>12}  tick {ticks}  stops {self.stops}", end="", flush=True)
                # after a stall (a suspended process, a slow disk) the next tick is now, not a
                # burst of the ticks missed: they would all decide on the same frame
                next_at = max(next_at + self.period, self.clock())
                self.quit.wait(max(0.0, next_at - self.clock()))
        finally:
            self.command(STOP, self.ctl.strides)          # on the way out, always stop the robot
            self.sensors.close()
            self.motors.close()
            if self.telemetry is not None:
                self.telemetry.close()


def _plain(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return str(value)
