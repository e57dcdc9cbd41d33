"""`pfc emulate`: the simulator acting as the robot's boards on two pseudo-terminals.

The sensor board's side sends S frames of raw values (the hardware profile's calibration,
inverted) every control period. The locomotion board's side acknowledges each C frame and walks
the simulated robot with the last command it received. The compiled controller runs unmodified
against the two device paths. Faults can be injected: byte corruption and dropped frames
throughout, or one fault of a kind in FAULTS for a window of the run (`fault=(kind, at, for)`).
"""

from __future__ import annotations

import json
import os
import random
import select
import time
import tty

from ..runtime import protocol


# What a sensor board sends while the fault lasts (docs/reliability.md measures each):
FAULTS = {
    "garbage": "random bytes instead of frames",
    "truncated": "frames cut short, with or without their line end",
    "fields": "frames with a valid CRC and the wrong number of fields",
    "range": "frames with a valid CRC and one raw value out of range (0, -1, 10^9, a compass sector too many)",
    "long": "frames with a valid CRC, over the 160-byte limit",
    "flood": "100 valid frames each control period",
    "silence": "nothing",
    "unplug": "nothing: both ports are closed, and opened again when the fault ends (needs a link folder)",
}
FLOOD = 100
GONE_AFTER = 3.0     # s a sensor frame waits on a full line, once a controller has been heard, before it is gone


class ControllerGone(Exception):
    """The controller stopped reading the sensor board: nothing drains the line any more."""


def _raw_pty():
    master, slave = os.openpty()
    tty.setraw(slave)           # no line discipline: bytes pass as they are
    return master, slave, os.ttyname(slave)


def raw_count(cal: dict, d: float) -> int:
    """The count a sensor board sends for a distance of `d` cm: the profile's calibration
    inverted, held to the counts it calibrates (a sensor saturates; it sends no fault code)."""
    kind = cal.get("kind")
    if kind is None or kind == "inverse":
        a, b, c = cal["a"], cal["b"], cal["c"]
        # the GP2D02's 8-bit count, as the profile's fit gives it (255: nearer than the fit reaches)
        return max(0, min(255, round(b + a / (d + c)))) if d + c > a / 255 else 255
    if kind == "linear":
        return max(1, min(cal["max_count"], round((d - cal.get("offset", 0)) / cal["scale"])))
    points = sorted(cal["points"], key=lambda p: p[1])       # by distance: limits() made it one-to-one
    if d <= points[0][1]:
        return points[0][0]
    for (c0, d0), (c1, d1) in zip(points, points[1:]):
        if d <= d1:
            return round(c0 + (c1 - c0) * (d - d0) / (d1 - d0))
    return points[-1][0]


class Emulator:
    def __init__(self, package, world, profile: dict, seed: int = 0, corrupt: float = 0.0,
                 drop: float = 0.0, fault=(None, None, 0.0), link_dir: str | None = None,
                 reopen_at: float | None = None):
        from .engine import Simulation                     # here: `pfc --help` lists FAULTS without it

        self.sim = Simulation(package, world, seed)       # its own controller is not used
        self.t = package.tables
        self.profile = profile
        self.period = profile.get("period_ms", self.t.PERIOD_MS) / 1000.0
        self.faults = random.Random(seed + 1)
        self.corrupt, self.drop = corrupt, drop
        self.fault, self.fault_at, self.fault_for = fault
        if self.fault is not None and self.fault not in FAULTS:
            raise ValueError(f"no fault `{self.fault}`: one of {', '.join(FAULTS)}")
        if self.fault == "unplug" and not link_dir:
            raise ValueError("an unplugged port comes back with a new path: it needs a link folder")
        self.fault_window = None          # [first, last] monotonic time the fault was applied
        self.unplugged = False
        self.commands = []                # (monotonic time, command name) as the board received them
        # With a link folder the ports are symlinks there (like /dev/serial/by-id): a stable
        # path the controller can reopen after the emulator closes and reopens its end.
        self.link_dir, self.reopen_at, self.reopened = link_dir, reopen_at, 0
        self._open_ports()
        self.reader = protocol.FrameReader()
        self.command = None               # (name, left, right) last received
        self.sent = self.received = self.seq = 0
        self.ticks = 0
        self.deadline = float("inf")      # monotonic; run() sets it
        self.ended = None                 # why run() ended: "time", "arrived", "controller gone"
        self.readings = None              # what the sensor board read last, in cm and degrees
        self._command_index = {name: i for i, name in enumerate(self.t.COMMANDS)}

    def _open_ports(self):
        self.sensor_master, self._sensor_slave, self.sensor_path = _raw_pty()
        self.motor_master, self._motor_slave, self.motor_path = _raw_pty()
        os.set_blocking(self.motor_master, False)
        os.set_blocking(self.sensor_master, False)    # a full line waits in _send, never past the deadline
        if self.link_dir:
            for name, target in (("sensors", self.sensor_path), ("motors", self.motor_path)):
                link = os.path.join(self.link_dir, name)
                tmp = link + ".new"
                if os.path.lexists(tmp):
                    os.unlink(tmp)
                os.symlink(target, tmp)
                os.replace(tmp, link)                       # repointed in one step

    def reopen(self):
        """Close both ends, as a board that resets does, and open new ones."""
        self.close()
        self._open_ports()
        self.reader = protocol.FrameReader()
        self.reopened += 1

    # ------------------------------------------------------------ the sensor board
    def raw_fields(self, readings: dict) -> list[str]:
        cal = self.profile.get("calibration", {})
        fields = []
        for name in self.profile["sensors"]["frame"]:
            kind = next(k for n, k, _, _, _ in self.t.SENSORS if n == name)
            value = readings[name]
            if kind == "distance":
                fields += [str(raw_count(cal[name], d)) for d in value]
            elif kind == "compass":
                scale, offset = cal[name]["scale"], cal[name].get("offset", 0)
                fields.append(str(round(((value - offset) % 360) / scale) % round(360 / scale)))
            else:
                fields += [protocol.receiver_field(None if r is None else [(x["beam"], x["id"]) for x in
                                                                           (r if isinstance(r, list) else [r])])
                           for r in value]
        return fields

    def faulty(self, now: float) -> str | None:
        """The fault in force at `now` (seconds since the start), noting when it was applied."""
        if self.fault is None or not self.fault_at <= now < self.fault_at + self.fault_for:
            return None
        t = time.monotonic()
        self.fault_window = [self.fault_window[0] if self.fault_window else t, t]
        return self.fault

    def send_sensors(self, readings, now):
        fault = self.faulty(now)
        if fault in ("silence", "unplug"):
            return                                          # the sensor board has gone quiet
        fields, rng = self.raw_fields(readings), self.faults
        if fault is None:
            if rng.random() < self.drop:
                return
            frame = bytearray(protocol.encode("S", self.seq, fields))
            for i in range(len(frame)):
                if rng.random() < self.corrupt:
                    frame[i] ^= 1 << rng.randrange(8)
            data = bytes(frame)
        elif fault == "flood":
            data = b"".join(protocol.encode("S", self.seq + k, fields) for k in range(FLOOD))
            self.seq += FLOOD - 1
        elif fault == "garbage":
            data = bytes(rng.randrange(256) for _ in range(80))
        elif fault == "truncated":
            frame = protocol.encode("S", self.seq, fields)
            data = frame[:rng.randrange(1, len(frame) - 2)] + (b"\r\n" if rng.random() < 0.5 else b"")
        elif fault == "fields":
            count = rng.choice([k for k in range(len(fields) + 3) if k != len(fields)])
            data = protocol.encode("S", self.seq, (fields * 2)[:count])
        elif fault == "range":
            data = protocol.encode("S", self.seq, self.out_of_range(fields))
        else:                                               # long: one distance of 400 digits
            data = protocol.encode("S", self.seq, ["9" * 400] + fields[1:])
        self.seq += 1
        self._send(data)
        self.sent += 1

    def _send(self, data: bytes):
        """Write all of `data`, waiting while the line is full (a slow reader slows the board, as
        the flood fault needs), but not past the run's deadline, and not for more than
        GONE_AFTER once a controller has been heard: then it has stopped reading."""
        view = memoryview(data)
        stalled = None
        while view:
            try:
                view = view[os.write(self.sensor_master, view):]
                stalled = None
                continue
            except BlockingIOError:
                pass
            now = time.monotonic()
            stalled = stalled or now
            if now >= self.deadline:
                return                                      # the run is over: run() ends it
            if self.received and now - stalled >= GONE_AFTER:
                raise ControllerGone(f"the controller stopped reading the sensor port {GONE_AFTER:g} s ago")
            select.select([], [self.sensor_master], [], min(self.deadline - now, 0.1))

    def out_of_range(self, fields: list[str]) -> list[str]:
        """The frame's fields with one raw value a sensor could not have measured: a fault code
        (0, -1) or 10^9 for a distance, a sector too many or -1 for the compass."""
        choices, i = [], 0
        for name in self.profile["sensors"]["frame"]:
            _, kind, count, _, _ = next(s for s in self.t.SENSORS if s[0] == name)
            if kind == "distance":
                choices += [(i + k, v) for k in range(count) for v in ("0", "-1", "999999999")]
            elif kind == "compass":
                sectors = round(360 / self.profile["calibration"][name]["scale"])
                choices += [(i, "-1"), (i, str(sectors))]
            i += 1 if kind == "compass" else count
        position, value = self.faults.choice(choices)
        return fields[:position] + [value] + fields[position + 1:]

    # ------------------------------------------------------------ the locomotion board
    def read_commands(self):
        try:
            data = os.read(self.motor_master, 4096)
        except (BlockingIOError, OSError):
            return
        for kind, seq, fields in self.reader.feed(data):
            if kind == "C" and len(fields) == 3 and fields[0] in self._command_index:
                self.command = (fields[0], int(fields[1]), int(fields[2]))
                self.commands.append((round(time.monotonic(), 4), fields[0]))
                self.received += 1
                os.write(self.motor_master, protocol.encode("A", seq))

    # ------------------------------------------------------------ the loop
    def step(self, now: float):
        """One control period at `now`, seconds since the start."""
        if self.reopen_at is not None and now >= self.reopen_at and not self.reopened:
            self.reopen()
        sim = self.sim
        near = sim.nearby()
        unplug = self.faulty(now) == "unplug"
        if unplug != self.unplugged:                      # pulled out, or plugged back in
            self.close() if unplug else self._open_ports()
            self.unplugged = unplug
        if not unplug:
            self.readings = sim.readings(near)
            self.send_sensors(self.readings, now)
            self.read_commands()
        if self.command is not None:
            name, left, right = self.command
            sim.move(self._command_index[name], (left, right), near)
            sim.contact(near)
        self.ticks += 1

    def arrived(self) -> bool:
        route = self.sim.world.mission.get("route") or []
        lm = self.sim.world.landmark(route[-1]) if route else None
        if lm is None:
            return False
        return (self.sim.x - lm.at[0]) ** 2 + (self.sim.y - lm.at[1]) ** 2 <= lm.short_radius ** 2

    def run(self, max_time: float, until_arrival: bool = True) -> dict:
        """Serve the boards until `max_time` s have passed, the robot arrives, or the controller
        is gone (metrics' `ended` says which)."""
        start = time.monotonic()
        self.deadline = start + max_time
        next_at = start
        self.ended = "time"
        while True:
            now = time.monotonic() - start
            if now >= max_time:
                break
            if until_arrival and self.arrived():
                self.ended = "arrived"
                break
            try:
                self.step(now)
            except ControllerGone:
                self.ended = "controller gone"
                break
            next_at += self.period
            time.sleep(max(0.0, next_at - time.monotonic()))
        return self.metrics()

    def metrics(self) -> dict:
        s = self.sim
        return {"ticks": self.ticks, "frames_sent": self.sent, "commands_received": self.received,
                "last_command": self.command[0] if self.command else None, "x": round(s.x, 1),
                "y": round(s.y, 1), "path_length_cm": round(s.path, 1), "collisions": s.collisions, "blocked_ticks": s.blocked_ticks,
                "arrived": self.arrived(), "reopened": self.reopened, "ended": self.ended,
                "command_frames": self.reader.counters.as_dict(),
                "fault": None if self.fault is None else {"kind": self.fault, "window": self.fault_window}}

    def ports(self) -> dict:
        if self.link_dir:
            return {"sensors": os.path.join(self.link_dir, "sensors"), "motors": os.path.join(self.link_dir, "motors")}
        return {"sensors": self.sensor_path, "motors": self.motor_path}

    def close(self):
        for fd in (self.sensor_master, self._sensor_slave, self.motor_master, self._motor_slave):
            try:
                os.close(fd)
            except OSError:
                pass


def write_ports(path: str, ports: dict) -> None:
    """In one step: a controller waiting for the file never reads half of it."""
    from ..util import write_bytes_atomic
    write_bytes_atomic(path, json.dumps(ports).encode())
