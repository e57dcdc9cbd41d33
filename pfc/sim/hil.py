"""`pfc emulate --run PACKAGE`: hardware in the loop in one command.

The emulated boards (`emulate.Emulator`) serve two pseudo-terminals; the compiled package is
started against them as a robot would run it (`python -m NAME --hardware PROFILE`, its ports
overridden with `--sensors-port` and `--motors-port`), with its telemetry sent to a listener
here (`monitor.LiveSource`). So the view shows the emulated robot where the simulator puts
it, and the decision the package itself made, tick by tick; `--trace` writes both as a trace
`pfc replay` plays. When the run ends (the time limit, the goal, the package exiting, or q)
the package gets SIGTERM, which it answers by sending Stop and exiting, then the boards close.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time

from ..runtime.tick import distance_levels
from .emulate import ControllerGone
from .monitor import LiveSource
from .view import Frame


class HilSource:
    """The emulated robot, one control period per step, beside the package's own decisions."""

    live = True

    def __init__(self, emulator, package: str, profile_path: str, max_time: float, arbiter=None,
                 robot_log: str | None = None, trace=None, telemetry=()):
        self.emu, self.max_time, self.trace = emulator, max_time, trace
        self.world, self.period = emulator.sim.world, emulator.period
        self.trail = emulator.sim.trail
        self.directions = list(emulator.t.DIRECTIONS)
        self.levels = distance_levels(emulator.t)
        self.telemetry = LiveSource(("127.0.0.1", 0))
        self.folder = tempfile.mkdtemp(prefix="pfc-hil-")
        mission = os.path.join(self.folder, "mission.json")
        with open(mission, "w", encoding="utf-8") as f:
            json.dump(self.world.mission or {}, f)
        ports = emulator.ports()
        package = os.path.abspath(package.rstrip(os.sep))
        command = [sys.executable, "-m", os.path.basename(package), "--hardware", os.path.abspath(profile_path),
                   "--sensors-port", ports["sensors"], "--motors-port", ports["motors"], "--mission", mission,
                   "--telemetry", "udp://%s:%d" % self.telemetry.address]
        for url in telemetry:                 # more monitors: `pfc monitor` elsewhere
            command += ["--telemetry", url]
        if arbiter:
            command += ["--arbiter", arbiter]
        if robot_log:
            command += ["--log", os.path.abspath(robot_log)]
        self.errors = open(os.path.join(self.folder, "package.stderr"), "w+", encoding="utf-8")
        self.process = subprocess.Popen(command, cwd=os.path.dirname(package), stdin=subprocess.DEVNULL,
                                        stdout=subprocess.DEVNULL, stderr=self.errors)
        self.start = time.monotonic()
        emulator.deadline = self.start + max_time     # a full sensor line never holds the run past it
        self.next_at = self.start
        self.frame = None
        self.exit_status = None
        self.ended = None                 # why the run ended, once it has

    @property
    def done(self) -> bool:
        return self.ended is not None

    @property
    def status(self) -> str:
        t = self.telemetry
        return (f"package pid {self.process.pid}" + (f" exited {self.exit_status}" if self.exit_status is not None else "")
                + f", telemetry {t.received} datagrams, {t.missed} missed")

    def step(self) -> Frame | None:
        """One control period of the emulated robot when one is due; the package's newest decision."""
        if self.ended is not None:
            return None
        self.telemetry.step()
        now = time.monotonic()
        if self.process.poll() is not None:
            self.end("the package exited")
            return None
        if now - self.start >= self.max_time:
            self.end("the time limit")
            return None
        if self.emu.arrived():
            self.end("the goal")
            return None
        if now < self.next_at:
            return None
        emu, sim = self.emu, self.emu.sim
        try:
            emu.step(now - self.start)
        except ControllerGone:
            self.end("the package stopped reading its sensors")
            return None
        self.next_at = max(self.next_at + self.period, now)
        told = self.telemetry.frame
        decision = told.decision if told is not None else None
        behavior = emu.command[0] if emu.command else "Stop"
        self.frame = Frame(emu.ticks, round(emu.ticks * self.period, 3), sim.x, sim.y, sim.heading, decision,
                           sim.collisions, sim.blocked_ticks, readings=emu.readings,
                           link=told.link if told is not None else None, behavior=behavior)
        if self.trace is not None:
            self.trace.write(sim.trace_line(emu.readings, decision, emu.ticks, self.period, behavior) + "\n")
        return self.frame

    def end(self, why: str) -> None:
        """Stop the package first (SIGTERM: it sends Stop and exits), then the boards."""
        if self.ended is not None:
            return
        self.ended = why
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.exit_status = self.process.returncode
        self.telemetry.step()                 # the last datagrams it sent on its way out
        self.emu.read_commands()              # and the Stop it sent the boards

    def package_errors(self) -> str:
        self.errors.seek(0)
        return self.errors.read()

    def metrics(self) -> dict:
        return dict(self.emu.metrics(), ended=self.ended, package_exit=self.exit_status,
                    telemetry={"received": self.telemetry.received, "missed": self.telemetry.missed})

    def close(self) -> None:
        self.end("closed")
        self.emu.close()
        self.telemetry.close()
        self.errors.close()
        for name in os.listdir(self.folder):
            os.unlink(os.path.join(self.folder, name))
        os.rmdir(self.folder)

    def run_headless(self) -> dict:
        while not self.done:
            self.step()
            time.sleep(max(0.0, min(0.005, self.next_at - time.monotonic())))
        return self.metrics()
