"""`pfc monitor`: a running robot watched live, in the view `pfc replay` uses.

The robot's run loop, started with `--telemetry udp://HOST:PORT`, sends each tick's log line
(docs/protocol.md, "The robot's log") as one UDP datagram, and its header once a second. This
side binds the port, checks each datagram as `pfc replay` checks a log line, and shows the
newest; one that is not a log line is counted and dropped, and gaps in the datagrams' `seq`
are counted as missed. Nothing is sent back: the robot never waits on a monitor.
"""

from __future__ import annotations

import json
import socket
import time

from .trace import BadLine, check_log_header, log_frame

KEEP = 10_000             # frames kept for the tick list (about half an hour at 5 Hz)


def listen_address(text: str) -> tuple[str, int]:
    """Where to listen: `udp://HOST:PORT`, `HOST:PORT`, or `PORT` (every interface)."""
    rest = text[len("udp://"):] if text.startswith("udp://") else text
    host, _, port = rest.rpartition(":")
    if not port.isdigit() or not 0 < int(port) < 65536:
        raise ValueError(f"expected PORT, HOST:PORT or udp://HOST:PORT, not {text!r}")
    return host.strip("[]") or "0.0.0.0", int(port)


class LiveSource:
    """Frames as they arrive from a robot's telemetry; `live`: the view shows the newest."""

    live = True

    def __init__(self, address: tuple[str, int], world=None, clock=time.monotonic):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(address)
        self.sock.setblocking(False)
        self.address = self.sock.getsockname()
        self.world, self.clock = world, clock
        self.header = None
        self.frames: list = []
        self.start = None                # the robot's clock at the first tick received
        self.received = self.rejected = self.missed = 0
        self.last_seq = None
        self.last_at = None              # when the newest datagram came, on this machine's clock
        self.period = 0.2
        self.directions = None
        self.levels = {}
        self.trail = []
        self.done = False

    @property
    def frame(self):
        return self.frames[-1] if self.frames else None

    def history(self, n: int) -> list:
        return self.frames[-n:]

    def step(self):
        """Take every datagram waiting; the newest frame, or None when none came."""
        fresh = None
        while True:
            try:
                data = self.sock.recv(65536)
            except OSError:              # nothing waiting (BlockingIOError), or the socket closed
                return fresh
            self.received += 1
            self.last_at = self.clock()
            try:
                value = json.loads(data)
                if not isinstance(value, dict):
                    raise BadLine("not an object")
                seq = value.pop("seq", None)
                if "pfc_log" in value:
                    check_log_header(value)
                    self.header, self.period = value, value["period_s"]
                    self.directions, self.levels = value.get("directions"), value.get("levels", {})
                else:
                    frame = log_frame(value, self.start, (self.frames[-1].tick + 1) if self.frames else 1)
                    self.start = value["t"] if self.start is None else self.start
                    self.frames.append(frame)
                    del self.frames[:-KEEP]
                    fresh = frame
            except (ValueError, BadLine, RecursionError):
                self.rejected += 1
                continue
            if isinstance(seq, int) and not isinstance(seq, bool):
                if self.last_seq is not None and seq > self.last_seq + 1:
                    self.missed += seq - self.last_seq - 1
                self.last_seq = seq if self.last_seq is None or seq > self.last_seq else self.last_seq

    @property
    def status(self) -> str:
        """The telemetry's own health, for the title line."""
        host, port = self.address
        if self.last_at is None:
            return f"waiting for telemetry on udp://{host}:{port}"
        quiet = self.clock() - self.last_at
        robot = self.header["robot"] if self.header else "a robot"
        text = f"{robot}: {self.received} datagrams, {self.missed} missed, {self.rejected} not log lines"
        return text + (f", silent {quiet:.1f} s" if quiet > max(1.0, 3 * self.period) else "")

    def close(self):
        self.sock.close()
