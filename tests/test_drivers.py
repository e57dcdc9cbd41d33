"""End to end over real pseudo-terminals: `pfc emulate` serves the simulated robot's boards and
the compiled package's run loop drives it; then with faults injected."""

import json
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from conftest import ROOT, pfc_command

PERIOD_MS, WATCHDOG_MS = 50, 150


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    """The paper's spec compiled into a folder of its own, as on the robot."""
    root = tmp_path_factory.mktemp("robot")
    done = subprocess.run(pfc_command() + ["compile", "specs/quadruped.pf", "-o",
                                           str(root / "quadruped")], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return root


STARTED = []        # every emulator a test started: the fixture below ends each, however the test ends


@pytest.fixture(autouse=True)
def end_the_emulators():
    try:
        yield
    finally:
        while STARTED:
            emu = STARTED.pop()
            if emu.poll() is None:
                emu.kill()
            emu.communicate(timeout=30)


def start_emulator(tmp_path, *extra, world="t_junction", max_time=30, period_ms=PERIOD_MS, watchdog_ms=WATCHDOG_MS):
    hw = tmp_path / "hw.yaml"
    hw.write_text(f"period_ms: {period_ms}\nwatchdog_ms: {watchdog_ms}\n"
                  "sensors: {port: pty, baud: 115200, frame: [dist, heading, ir]}\n"
                  "motors: {port: pty, baud: 115200}\n"
                  "calibration:\n  dist: {a: 2034, b: 50, c: 4.5}\n  heading: {scale: 45, offset: 0}\n")
    ports = tmp_path / "ports.json"
    emu = subprocess.Popen(pfc_command() + ["emulate", "specs/quadruped.pf", "--world",
                                            f"specs/worlds/{world}.yaml", "--hardware", str(hw), "--ports", str(ports),
                                            "--max-time", str(max_time), *extra],
                           cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    STARTED.append(emu)
    deadline = time.monotonic() + 30
    while not ports.exists():
        assert emu.poll() is None, emu.stderr.read()
        assert time.monotonic() < deadline, "the emulator never wrote its ports"
        time.sleep(0.05)
    paths = json.loads(ports.read_text())
    profile = tmp_path / "hw.json"
    profile.write_text(json.dumps({"period_ms": period_ms, "watchdog_ms": watchdog_ms,
                                   "sensors": {"port": paths["sensors"], "baud": 115200,
                                               "frame": ["dist", "heading", "ir"]},
                                   "motors": {"port": paths["motors"], "baud": 115200},
                                   "calibration": {"dist": {"a": 2034, "b": 50, "c": 4.5},
                                                   "heading": {"scale": 45, "offset": 0}}}))
    mission = tmp_path / "mission.json"
    mission.write_text(json.dumps({"route": [1, 2, 3], "bearings": {"1-2": 0, "2-3": 90}}))
    return emu, profile, mission


def run_controller(robot, profile, mission, log, ticks):
    return subprocess.run([sys.executable, "-m", "quadruped", "--hardware", str(profile),
                           "--mission", str(mission), "--log", str(log), "--ticks", str(ticks)],
                          cwd=robot, capture_output=True, text=True, timeout=120)


def read_log(path):
    """The ticks of a robot's log, after its header (docs/protocol.md, "The robot's log")."""
    header, *ticks = [json.loads(line) for line in path.read_text().splitlines()]
    assert header["pfc_log"] == 1 and header["robot"] == "quadruped", header
    assert [s[0] for s in header["sensors"]] == ["dist", "heading", "ir"] and "t" not in header
    return ticks


def test_an_emulator_nobody_reads_still_ends_at_its_time_limit(tmp_path):
    """A flood fills the sensor line within a second; no controller ever drains it. The
    emulator waits on the full line, but not past --max-time (it once blocked in a write for
    ever, and orphaned emulators piled up)."""
    start = time.monotonic()
    emu, _, _ = start_emulator(tmp_path, "--fault", "flood", "--fault-at", "0", "--fault-for", "100", max_time=4)
    out, err = emu.communicate(timeout=40)
    metrics = json.loads(out.splitlines()[-1])
    assert emu.returncode == 0, err
    assert metrics["ended"] == "time" and metrics["commands_received"] == 0
    assert time.monotonic() - start < 4 + 20        # start-up included; it used to never end


def test_an_emulator_whose_controller_has_gone_ends_long_before_its_time_limit(robot, tmp_path):
    """The controller runs 20 ticks and exits; a flood from 3 s then fills the line that nobody
    reads any more, and the emulator ends GONE_AFTER later with the reason said."""
    from pfc.sim.emulate import GONE_AFTER
    emu, profile, mission = start_emulator(tmp_path, "--fault", "flood", "--fault-at", "3", "--fault-for", "100",
                                           max_time=120)
    started = time.monotonic()
    done = run_controller(robot, profile, mission, tmp_path / "run.jsonl", ticks=20)
    assert done.returncode == 0, done.stderr
    out, err = emu.communicate(timeout=90)
    metrics = json.loads(out.splitlines()[-1])
    assert metrics["ended"] == "controller gone" and metrics["commands_received"] >= 1
    assert "pfc emulate: the controller stopped reading the sensor port; ended after" in err
    assert 3 + GONE_AFTER <= time.monotonic() - started < 60


def test_the_compiled_controller_drives_the_emulated_robot(robot, tmp_path):
    record = tmp_path / "record.json"
    emu, profile, mission = start_emulator(tmp_path, "--record", str(record))
    log = tmp_path / "run.jsonl"
    done = run_controller(robot, profile, mission, log, ticks=300)
    assert done.returncode == 0, done.stderr
    time.sleep(0.5)                                # ten of the emulator's periods: it reads the last commands
    emu.send_signal(signal.SIGINT)
    metrics = json.loads(emu.communicate(timeout=30)[0].splitlines()[-1])
    ticks = read_log(log)
    assert len(ticks) == 300
    # the board received, in order, the command of every tick and the Stop the loop sends on its way
    # out, bar the first Stops: sent while the motors' port was still being opened
    sent = [t["behavior"] for t in ticks] + ["Stop"]
    received = [name for _, name in json.loads(record.read_text())["commands"]]
    missed = len(sent) - len(received)
    assert 0 <= missed <= 5 and set(sent[:missed]) <= {"Stop"} and received == sent[missed:], missed
    assert metrics["commands_received"] == len(received) and metrics["command_frames"]["bad_crc"] == 0
    # once frames flow, every tick decides: nothing is refused, nothing goes stale on a quiet machine
    # bar a late frame (a Stop the watchdog gives is still a decision not made, so few are allowed)
    first = next(i for i, t in enumerate(ticks) if "decision" in t)
    undecided = [t for t in ticks[first:] if "decision" not in t]
    assert all(t.get("watchdog") for t in undecided) and len(undecided) <= 5, undecided[:3]
    assert {t["decision"]["mode"] for t in ticks[first:] if "decision" in t} >= {"Blindness", "Found"}
    # the frames the controller counted are the frames it decided on, bar a few that came late on
    # a loaded machine (the tick before decided again on the newest frame, younger than the watchdog)
    decided = len(ticks) - first - len(undecided)
    assert ticks[-1]["counters"]["sensors"]["frames"] >= decided - 5
    assert ticks[-1]["counters"]["sensors"]["bad_crc"] == ticks[-1]["counters"]["sensors"]["malformed"] == 0
    assert metrics["path_length_cm"] > 150                    # 15 s of walking at GoForward's 10-20 cm/s


SILENT_PERIOD_MS, SILENT_WATCHDOG_MS = 20, 250


def test_silence_stops_the_robot_once_its_newest_frame_is_older_than_the_watchdog_then_it_resumes(robot, tmp_path):
    """The quantity is the age of the newest valid sensor frame (`frame_age_s`, the controller's
    own clock): no decision is made on a frame older than the watchdog, every tick on one is a
    watchdog Stop, and the first such Stop comes before the frame is a watchdog and 3 periods
    old. A short period and a long watchdog: a deadline twice as long is far outside that."""
    period, watchdog = SILENT_PERIOD_MS / 1000, SILENT_WATCHDOG_MS / 1000
    emu, profile, mission = start_emulator(tmp_path, "--silence-at", "2", "--silence-for", "1.5",
                                           period_ms=SILENT_PERIOD_MS, watchdog_ms=SILENT_WATCHDOG_MS)
    log = tmp_path / "run.jsonl"
    done = run_controller(robot, profile, mission, log, ticks=200)          # 4 s
    assert done.returncode == 0, done.stderr
    ticks = read_log(log)
    assert json.loads(open(log).readline())["watchdog_s"] == watchdog       # the profile's, not a default
    half_ms = 0.0005                                                        # frame_age_s is rounded to ms
    decided = [t for t in ticks if "decision" in t]
    assert decided and max(t["frame_age_s"] for t in decided) <= watchdog + half_ms
    stale = [t for t in ticks if t.get("frame_age_s", 0) > watchdog + half_ms]
    assert stale and all(t.get("watchdog") and t["behavior"] == "Stop" for t in stale)
    # the silence: the first watchdog Stop after frames had flowed, and the frame's age then
    start = next(i for i, t in enumerate(ticks) if "decision" in t)
    first = next(i for i in range(start, len(ticks)) if ticks[i].get("watchdog"))
    age = ticks[first]["frame_age_s"]
    assert watchdog - half_ms <= age <= watchdog + 3 * period, (age, watchdog)
    assert "decision" in ticks[first - 1]                                   # it drove until then
    # and it stays stopped through the silence (1.5 s, less the watchdog), then drives again
    back = next(i for i in range(first, len(ticks)) if "decision" in ticks[i])
    assert all(t.get("watchdog") for t in ticks[first:back])
    assert ticks[back]["t"] - ticks[first]["t"] >= 1.5 - watchdog - 3 * period
    assert sum("decision" in t for t in ticks[back:]) >= 10


def test_corrupted_bytes_are_rejected_and_the_loop_carries_on(robot, tmp_path):
    emu, profile, mission = start_emulator(tmp_path, "--corrupt", "0.01")
    log = tmp_path / "run.jsonl"
    done = run_controller(robot, profile, mission, log, ticks=120)
    assert done.returncode == 0, done.stderr
    emu.send_signal(signal.SIGINT)
    emu.communicate(timeout=30)
    ticks = read_log(log)
    counters = ticks[-1]["counters"]["sensors"]
    damaged = counters["bad_crc"] + counters["malformed"]
    total = damaged + counters["frames"]
    # one frame a period for 6 s; at 1 % a byte, 1 - 0.99^n of n-byte frames (~60 bytes: 45 %) are
    # hit: between 20 and 70 % is more than 4 standard deviations either side for 120 frames
    assert total >= 100 and 0.2 <= damaged / total <= 0.7, counters
    # the loop carries on: it decides on the intact frames and stops, by the watchdog only, when
    # three in a row (0.45^3, ~9 % of ticks) were damaged
    first = next(i for i, t in enumerate(ticks) if "decision" in t)
    undecided = [t for t in ticks[first:] if "decision" not in t]
    assert all(t.get("watchdog") for t in undecided) and len(undecided) <= 0.3 * len(ticks[first:]), len(undecided)


def test_the_emulator_closing_and_reopening_its_end(robot, tmp_path):
    links = tmp_path / "dev"
    emu, profile, mission = start_emulator(tmp_path, "--link-dir", str(links), "--reopen-at", "3")
    log = tmp_path / "run.jsonl"
    done = run_controller(robot, profile, mission, log, ticks=160)
    assert done.returncode == 0, done.stderr
    emu.send_signal(signal.SIGINT)
    metrics = json.loads(emu.communicate(timeout=30)[0].splitlines()[-1])
    assert metrics["reopened"] == 1
    ticks = read_log(log)
    lost_at = next(i for i, t in enumerate(ticks) if t["counters"]["lost"] >= 1)
    assert ticks[lost_at]["behavior"] == "Stop" and ticks[lost_at]["port_lost"]   # stopped at once
    assert any("decision" in t for t in ticks[lost_at + 2:])    # reconnected: it drives again


def test_losing_the_port_stops_and_sigterm_exits_cleanly(robot, tmp_path):
    emu, profile, mission = start_emulator(tmp_path, max_time=2)
    log = tmp_path / "run.jsonl"
    ctl = subprocess.Popen([sys.executable, "-m", "quadruped", "--hardware", str(profile),
                            "--mission", str(mission), "--log", str(log)], cwd=robot,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    emu.communicate(timeout=30)                    # the emulator ends: its ports go away
    time.sleep(1.0)
    ctl.send_signal(signal.SIGTERM)
    out, err = ctl.communicate(timeout=30)
    assert ctl.returncode == 0, err
    ticks = read_log(log)
    after = [t for t in ticks if t["t"] >= ticks[-1]["t"] - 0.5]
    assert after and all(t["behavior"] == "Stop" for t in after)
    assert ticks[-1]["counters"]["lost"] >= 1


def test_yaml_profile_and_mission_on_a_robot_with_only_pyserial(robot, tmp_path):
    """The run loop reads the YAML files with its own subset reader when PyYAML is absent."""
    import os
    import serial

    only = tmp_path / "site"
    only.mkdir()
    os.symlink(serial.__path__[0], only / "serial")          # pyserial, and nothing else
    emu, profile_json, _ = start_emulator(tmp_path)
    paths = json.loads(profile_json.read_text())
    profile = tmp_path / "robot.yaml"
    profile.write_text(
        f"# as written by hand on the robot\nperiod_ms: {PERIOD_MS}\nwatchdog_ms: {WATCHDOG_MS}\n"
        f"sensors:\n  port: {paths['sensors']['port']}\n  baud: 115200\n  frame: [dist, heading, ir]\n"
        f"motors: {{port: {paths['motors']['port']}, baud: 115200}}\n"
        "calibration:\n  dist: {a: 2034, b: 50, c: 4.5}\n  heading: {scale: 45, offset: 0}\n")
    mission = tmp_path / "mission.yaml"
    mission.write_text('route:\n- 1\n- 2\n- 3\nbearings: {"1-2": 0, "2-3": 90}\n')
    log = tmp_path / "run.jsonl"
    probe = "import importlib.util, sys, serial; sys.exit('yaml found' if importlib.util.find_spec('yaml') else 0)"
    env = {"PATH": os.environ["PATH"], "PYTHONPATH": str(only)}
    assert subprocess.run([sys.executable, "-S", "-c", probe], env=env).returncode == 0
    done = subprocess.run([sys.executable, "-S", "-m", "quadruped", "--hardware", str(profile),
                           "--mission", str(mission), "--log", str(log), "--ticks", "60"],
                          cwd=robot, env=env, capture_output=True, text=True, timeout=120)
    emu.send_signal(signal.SIGINT)
    emu.communicate(timeout=30)
    assert done.returncode == 0, done.stderr
    ticks = read_log(log)
    assert len(ticks) == 60
    first = next(i for i, t in enumerate(ticks) if "decision" in t)
    assert first <= 10 and ticks[first]["decision"]["mode"] == "Blindness"     # the spec's initial mode
    assert all("decision" in t or t.get("watchdog") for t in ticks[first:])
    assert sum("decision" in t for t in ticks[first:]) >= len(ticks[first:]) - 5


@pytest.mark.parametrize("site", ["with PyYAML", "without PyYAML"])
def test_a_broken_mission_or_profile_on_the_robot_names_its_line(robot, tmp_path, site):
    """Found by writing bad files of our own: broken JSON fell through to PyYAML, whose error escaped."""
    import os
    env = dict(os.environ)
    flags = []
    if site == "without PyYAML":
        only = tmp_path / "site"
        only.mkdir()
        import serial
        os.symlink(serial.__path__[0], only / "serial")
        env, flags = {"PATH": os.environ["PATH"], "PYTHONPATH": str(only)}, ["-S"]
    # the unclosed bracket opens on the last line of each; PyYAML says where the stream ended (the
    # line after the last), the subset reader where the bracket was opened
    cases = [("--mission", "m.json", '{\n  "route": [1, 2\n', 3, 1),
             ("--mission", "m.yaml", "# by hand\n# on the robot\nroute: [1, 2\n", 4, 3),
             ("--hardware", "h.yaml", "# by hand\nperiod_ms: 50\nsensors: {port: x, baud: 9600\n", 4, 3)]
    for option, name, text, pyyaml_line, subset_line in cases:
        path = tmp_path / name
        path.write_text(text)
        done = subprocess.run([sys.executable, *flags, "-m", "quadruped", option, str(path)],
                              cwd=robot, env=env, capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
        assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
        line = pyyaml_line if site == "with PyYAML" else subset_line
        said = done.stderr.strip().splitlines()[-1]
        assert said.startswith(f"python -m quadruped: error: {path}: line {line}") and \
            not said[len(f"python -m quadruped: error: {path}: line {line}"):][:1].isdigit(), done.stderr


# ---------------------------------------------------------------- issue 13: faults the run loop must survive

def run_with_fault(robot, tmp_path, fault, ticks=110, log=None, **popen):
    """The controller against the emulator sending `fault` from 2 s for 1.5 s; (log entries or
    None, the controller's result, the emulator's record)."""
    links = tmp_path / "dev"
    record = tmp_path / "record.json"
    emu, profile, mission = start_emulator(tmp_path, "--fault", fault, "--fault-at", "2", "--fault-for", "1.5",
                                           "--link-dir", str(links), "--record", str(record))
    log = log or tmp_path / "run.jsonl"
    done = subprocess.run([sys.executable, "-m", "quadruped", "--hardware", str(profile), "--mission",
                           str(mission), "--log", str(log), "--ticks", str(ticks)],
                          cwd=robot, capture_output=True, text=True, timeout=120, **popen)
    emu.send_signal(signal.SIGINT)
    emu.communicate(timeout=30)
    entries = read_log(log) if log.is_file() else None
    return entries, done, json.loads(record.read_text())


def decided_on(entry):
    """When the frame a decision was made on arrived (the controller's clock)."""
    return entry["t"] - entry["frame_age_s"]


@pytest.mark.parametrize("fault", ["fields", "range", "long"])
def test_frames_that_are_not_valid_readings_stop_the_robot_and_the_link_lives_on(robot, tmp_path, fault):
    """Reproduced first: `$S,5*crc` killed the reader thread for good (every later tick Stop,
    `lost` still 0); a raw distance of 0 or -1 read as 1,000 cm and the robot walked on; a
    450-byte frame that arrived in one read was accepted."""
    entries, done, record = run_with_fault(robot, tmp_path, fault)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    start, end = record["fault"]["window"]
    # no decision on a frame that arrived while only invalid frames were sent
    assert not [e for e in entries if "decision" in e and start + 0.01 < decided_on(e) <= end + 0.01]
    # a frame the reader refuses (over-long) is noise on the line: the watchdog stops the robot;
    # a frame that arrived whole but holds no valid readings stops it at the next tick
    allowed = (WATCHDOG_MS if fault == "long" else 0) + PERIOD_MS
    during = [e for e in entries if start + allowed / 1000 + 0.01 < e["t"] <= end]
    assert len(during) >= 20 and all(e["behavior"] == "Stop" for e in during)
    assert entries[-1]["counters"]["lost"] == 0
    if fault == "long":
        assert entries[-1]["counters"]["sensors"]["malformed"] >= 20     # refused by the reader
    else:
        assert entries[-1]["counters"]["rejected"] >= 20 and any(e.get("refused") for e in during)
    assert sum("decision" in e for e in entries if e["t"] > end + 0.2) >= 20       # and it drives again


def test_after_losing_the_sensor_port_only_stop_until_a_fresh_frame(robot, tmp_path):
    """Reproduced first: Stop 50 ms after the loss, then GoForward twice on the last frame."""
    entries, done, record = run_with_fault(robot, tmp_path, "unplug")
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    lost_at = next(e["t"] for e in entries if e.get("port_lost"))
    stale = [e for e in entries if "decision" in e and e["t"] >= lost_at and decided_on(e) < lost_at]
    assert stale == []
    assert entries[-1]["counters"]["lost"] >= 1
    assert sum("decision" in e for e in entries if e["t"] > lost_at + 2.0) >= 10     # plugged back in: drives


def test_a_log_on_a_full_disk_never_stops_the_driving(robot, tmp_path):
    """Reproduced first: with --log /dev/full the run loop died before sending any command."""
    _, done, record = run_with_fault(robot, tmp_path, "silence", ticks=80, log=pathlib.Path("/dev/full"))
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert done.stderr.count("the log is no longer written") == 1
    assert sum(name != "Stop" for _, name in record["commands"]) >= 20


def test_a_log_that_hits_the_file_size_limit_keeps_whole_lines_and_the_robot_drives_on(robot, tmp_path):
    """EFBIG midway through a line: the line is cut back, never left torn."""
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    log = tmp_path / "run.jsonl"
    entries, done, record = run_with_fault(robot, tmp_path, "silence", ticks=100, log=log, preexec_fn=limit)
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    assert "the log is no longer written" in done.stderr
    assert 0 < log.stat().st_size <= 20_000 and log.read_bytes().endswith(b"\n")
    assert len(entries) < 100                                  # every line parsed (read_log), and it was cut
    last = max(t for t, _ in record["commands"])
    assert sum(name != "Stop" for t, name in record["commands"] if t > entries[-1]["t"] + 0.5) >= 10
    assert last > entries[-1]["t"] + 2


def test_the_robot_refuses_a_profile_that_does_not_fit_its_sensors_and_a_log_nobody_reads(robot, tmp_path):
    """Found by attacking the same classes again: a frame naming an unknown sensor, or a distance
    sensor without its calibration, made every frame fail (the robot never moved, saying
    nothing); a FIFO log with no reader blocked the run loop before its first command."""
    import os
    base = ("period_ms: 50\nwatchdog_ms: 150\nsensors: {port: /dev/null, frame: [dist, heading, ir]}\n"
            "motors: {port: /dev/null}\ncalibration:\n  dist: {a: 2034, b: 50, c: 4.5}\n  heading: {scale: 45}\n")
    fifo = tmp_path / "log.fifo"
    os.mkfifo(fifo)
    cases = [(base.replace("b: 50, c: 4.5", "b: 50"), [], "`calibration.dist` needs c for the distance sensor"),
             (base.replace("[dist, heading, ir]", "[dist, heading, ir, sonar]"), [],
              "`sensors.frame` must list each of the controller's sensors once: dist, heading, ir"),
             (base, ["--log", str(fifo)], "a FIFO that nobody reads")]
    for text, extra, message in cases:
        profile = tmp_path / "hw.yaml"
        profile.write_text(text)
        done = subprocess.run([sys.executable, "-m", "quadruped", "--hardware", str(profile), *extra, "--ticks", "5"],
                              cwd=robot, capture_output=True, text=True, timeout=30)
        assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_half_a_frame_from_before_a_port_loss_is_not_completed_after_it(tmp_path):
    """Found by attack: a frame whole but for its `\\n` when the port went away stayed in the
    reader's buffer; the first `\\n` from the reconnected port completed it, and the robot
    drove on a reading from before the loss. Two real pseudo-terminals behind one symlink."""
    import os
    import pty

    sys.path.insert(0, str(ROOT))
    from pfc.runtime import protocol
    from pfc.runtime.drivers import Link

    link_path = tmp_path / "sensors"

    def plug():
        master, slave = pty.openpty()
        tmp = tmp_path / "next"
        tmp.symlink_to(os.ttyname(slave))
        os.replace(tmp, link_path)
        return master, slave

    frames = []
    master, slave = plug()
    link = Link(str(link_path), 115200, frames.append, "sensors").start()
    try:
        deadline = time.monotonic() + 5
        while link.port is None and time.monotonic() < deadline:
            time.sleep(0.01)                           # pyserial has set the terminal raw
        old = protocol.encode("S", 1, ["old"])
        os.write(master, old[:-1])                     # all of it but the line end
        while not link.reader.buffer and time.monotonic() < deadline:
            time.sleep(0.01)
        assert bytes(link.reader.buffer) == old[:-1]
        os.close(master)                               # unplugged: the next read fails
        os.close(slave)
        while not link.lost and time.monotonic() < deadline:
            time.sleep(0.01)
        assert link.lost == 1
        master, slave = plug()
        while link.port is None and time.monotonic() < deadline:
            time.sleep(0.01)
        os.write(master, b"\n" + protocol.encode("S", 2, ["new"]))
        while len(frames) < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        time.sleep(0.1)
        assert frames == [("S", 2, ["new"])]
    finally:
        link.close()
        for fd in (master, slave):
            try:
                os.close(fd)
            except OSError:
                pass


def run_loop_on_loop_ports(**options):
    """The compiled quadruped's RunLoop in this process, its ports pyserial's loop:// (nothing
    to read: Stop each tick), a 50 ms period."""
    sys.path.insert(0, str(ROOT / "generated"))
    from quadruped import Controller, tables
    from quadruped.drivers import RunLoop
    profile = {"period_ms": 50, "sensors": {"port": "loop://", "frame": ["dist", "heading", "ir"]},
               "motors": {"port": "loop://"}, "calibration": {}}
    return RunLoop(Controller(), tables, profile, **options)


def test_after_a_stall_the_run_loop_does_not_burst_through_the_ticks_it_missed(tmp_path):
    """Found by attack: after the process was stopped for a second (SIGSTOP, a slow disk), the loop
    ran the 20 missed ticks back to back. The clock here jumps a second at the fifth tick, as a
    suspended process sees it."""
    jump = [0.0]
    ticks = []

    def clock():
        return time.monotonic() + jump[0]

    loop = run_loop_on_loop_ports(clock=clock)
    original = loop.tick

    def tick():
        entry = original()
        ticks.append(entry["t"])
        if len(ticks) == 5:
            jump[0] = 1.0
        return entry

    loop.tick = tick
    loop.run(max_ticks=12)
    gaps = [b - a for a, b in zip(ticks, ticks[1:])]
    assert gaps[4] >= 0.99                             # the stall itself
    # a burst is ticks back to back; one late tick on a loaded machine may follow its
    # predecessor closely, a burst makes every tick after the stall do so (6 here)
    assert sum(g < 0.025 for g in gaps) <= 1, [round(g, 3) for g in gaps]


def test_emulate_reports_a_link_folder_it_cannot_use_and_a_ports_file_it_cannot_write(tmp_path):
    """Found by attack: a folder named `sensors` inside --link-dir was a traceback."""
    from conftest import run_pfc
    hw = ROOT / "specs/hardware/quadruped.yaml"
    links = tmp_path / "links"
    (links / "sensors").mkdir(parents=True)
    a_file = tmp_path / "file"
    a_file.write_text("")
    for extra, message in ((["--link-dir", str(links)], f"pfc: error: --link-dir {links}: "),
                           (["--link-dir", str(a_file)], "Invalid value for '--link-dir'"),
                           (["--ports", "/dev/full"], "pfc: error: /dev/full: cannot write: ")):
        r = run_pfc("emulate", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--hardware", str(hw),
                    "--max-time", "1", *extra)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
        assert message in r.stderr, r.stderr


def test_a_log_pipe_whose_reader_is_slow_loses_lines_whole_and_logging_goes_on(tmp_path):
    """Found by attack: the first time the log's pipe was full (its reader slow), logging ended
    for good. A full pipe now loses that line, counted; the lines it does take are whole."""
    import fcntl
    import os

    read_end, write_end = os.pipe()
    fcntl.fcntl(write_end, fcntl.F_SETFL, fcntl.fcntl(write_end, fcntl.F_GETFL) | os.O_NONBLOCK)
    log = os.fdopen(write_end, "ab", buffering=0)
    loop = run_loop_on_loop_ports(log=log)
    entry = {"t": 0, "payload": "x" * 1000}
    for k in range(200):                               # 200 kB into a 64 kB pipe nobody reads yet
        loop.write_log(dict(entry, t=k))
    assert loop.log_failed is None and loop.log_dropped > 100
    received = os.read(read_end, 1 << 20)
    for k in range(200, 210):                          # read now: logging goes on
        loop.write_log(dict(entry, t=k))
    received += os.read(read_end, 1 << 20)
    log.close()
    os.close(read_end)
    lines = [json.loads(line) for line in received.decode().splitlines()]
    assert len(lines) == 200 - loop.log_dropped + 10
    assert [x["t"] for x in lines][-10:] == list(range(200, 210))


def port_profile(tmp_path, sensors, motors):
    profile = tmp_path / "ports-hw.json"
    profile.write_text(json.dumps({"period_ms": PERIOD_MS, "watchdog_ms": WATCHDOG_MS,
                                   "sensors": {"port": sensors, "baud": 115200, "frame": ["dist", "heading", "ir"]},
                                   "motors": {"port": motors, "baud": 115200},
                                   "calibration": {"dist": {"a": 2034, "b": 50, "c": 4.5},
                                                   "heading": {"scale": 45, "offset": 0}}}))
    return profile


def a_pty():
    """A real pseudo-terminal: (master fd, slave fd, the slave's path)."""
    import os
    import pty
    master, slave = pty.openpty()
    return master, slave, os.ttyname(slave)


def test_a_missing_port_is_said_on_stderr_at_each_attempt_with_the_ports_there_are(robot, tmp_path):
    """Issue 15: on a machine without the profile's port the robot printed only `Stop tick 25`."""
    import os
    missing = str(tmp_path / "ttyUSB7")
    master, slave, motors = a_pty()
    try:
        log = tmp_path / "log.jsonl"
        done = subprocess.run([sys.executable, "-m", "quadruped", "--hardware", str(port_profile(tmp_path, missing, motors)),
                               "--log", str(log), "--ticks", "12"],
                              cwd=robot, capture_output=True, text=True, timeout=60)
    finally:
        os.close(master)
        os.close(slave)
    assert done.returncode == 0, done.stderr
    said = [line for line in done.stderr.splitlines() if line.strip()]
    # the port, the OS's error, what ports there are, and the back-off: 0.05 s, then twice as long
    assert said[0].startswith(f"pfc: sensors port {missing}: No such file or directory (no such port; "), said
    from serial.tools import list_ports
    found = sorted(p.device for p in list_ports.comports())
    assert (", ".join(found) if found else "pyserial finds no serial port") in said[0]
    assert said[0].endswith("trying again in 0.05 s") and said[1].endswith("trying again in 0.1 s"), said
    assert len(said) >= 3 and all(f"sensors port {missing}" in line for line in said), said
    assert not any("motors" in line for line in said)          # the pty opened: nothing to say of it
    entries = read_log(log)
    assert len(entries) == 12 and all(e["behavior"] == "Stop" for e in entries)
    assert all(e["port_problems"] == {"sensors": said[0][len("pfc: "):].split("; trying")[0]} for e in entries[1:])


def test_a_port_this_user_may_not_open_is_said_with_the_dialout_hint(robot, tmp_path):
    """A user outside the `dialout` group: the port exists and opening it is refused. A real pty
    the process may not open (root reads any file, so the package runs as `nobody` then)."""
    import os
    import shutil
    import tempfile
    master, slave, path = a_pty()
    other, other_slave, motors = a_pty()
    home = tempfile.mkdtemp(prefix="pfc-robot-")              # readable by `nobody`, unlike tmp_path
    try:
        os.chmod(home, 0o755)
        shutil.copytree(robot / "quadruped", os.path.join(home, "quadruped"))
        profile = shutil.copy(port_profile(tmp_path, path, motors), os.path.join(home, "hw.json"))
        for p in (profile, *(os.path.join(d, f) for d, _, fs in os.walk(home) for f in fs)):
            os.chmod(p, 0o644)
        for d, _, _ in os.walk(home):
            os.chmod(d, 0o755)
        command = [sys.executable, "-m", "quadruped", "--hardware", profile, "--ticks", "6"]
        if os.geteuid() == 0:
            os.chown(path, 0, 0)
            os.chmod(path, 0o600)
            os.chmod(motors, 0o666)
            command = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", *command]
            can = subprocess.run(command[:4] + [sys.executable, "-c", "import serial"], cwd=home,
                                 capture_output=True, text=True, timeout=60)
            if can.returncode != 0:
                pytest.fail(f"`nobody` cannot import pyserial from {sys.prefix}: this test runs the controller "
                            "as another user, so the checkout and its virtual environment must be in folders "
                            f"others may read (chmod o+rx each folder above it)\n{can.stderr}")
        else:
            os.chmod(path, 0o000)
        done = subprocess.run(command, cwd=home, capture_output=True, text=True, timeout=60,
                              env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))
        check = subprocess.run(command[:-2] + ["--check-ports"], cwd=home, capture_output=True, text=True, timeout=60)
    finally:
        for fd in (master, slave, other, other_slave):
            os.close(fd)
        shutil.rmtree(home, ignore_errors=True)
    assert done.returncode == 0, done.stderr
    first = done.stderr.strip().splitlines()[0]
    assert first == (f"pfc: sensors port {path}: Permission denied (this user may not open it: serial ports "
                     "belong to the `dialout` group (`sudo usermod -aG dialout $USER`, then log in again)); "
                     "trying again in 0.05 s"), done.stderr
    # --check-ports says the same of each port, once, and fails
    assert check.returncode == 1, check.stdout + check.stderr
    assert check.stdout.splitlines() == [first[len("pfc: "):].split("; trying")[0], f"motors port {motors}: opens"]


def test_check_ports_opens_each_port_and_exits_0_when_all_open(robot, tmp_path):
    import os
    a, a_slave, sensors = a_pty()
    b, b_slave, motors = a_pty()
    try:
        ok = subprocess.run([sys.executable, "-m", "quadruped", "--hardware", str(port_profile(tmp_path, sensors, motors)),
                             "--check-ports"], cwd=robot, capture_output=True, text=True, timeout=60)
        missing = str(tmp_path / "nothing")
        bad = subprocess.run([sys.executable, "-m", "quadruped", "--hardware",
                              str(port_profile(tmp_path, sensors, missing)), "--check-ports"],
                             cwd=robot, capture_output=True, text=True, timeout=60)
        alone = subprocess.run([sys.executable, "-m", "quadruped", "--check-ports"],
                               cwd=robot, capture_output=True, text=True, timeout=60)
    finally:
        for fd in (a, a_slave, b, b_slave):
            os.close(fd)
    assert ok.returncode == 0 and ok.stdout.splitlines() == [f"sensors port {sensors}: opens",
                                                             f"motors port {motors}: opens"], ok.stdout + ok.stderr
    assert bad.returncode == 1 and bad.stdout.splitlines()[0] == f"sensors port {sensors}: opens"
    assert bad.stdout.splitlines()[1].startswith(f"motors port {missing}: No such file or directory (no such port; ")
    assert alone.returncode == 2 and "--check-ports needs --hardware PROFILE" in alone.stderr


def test_telemetry_nobody_receives_or_cannot_send_never_touches_the_control_loop(robot, tmp_path):
    """Telemetry to a port nobody listens on: every tick still logged and driven, at the period.
    A datagram the socket cannot send is counted in `telemetry_dropped`, never raised."""
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]                      # free again: nobody listens there
    emu, profile, mission = start_emulator(tmp_path)
    log = tmp_path / "run.jsonl"
    try:
        done = subprocess.run([sys.executable, "-m", "quadruped", "--hardware", str(profile), "--mission", str(mission),
                               "--log", str(log), "--ticks", "60", "--telemetry", f"udp://127.0.0.1:{port}"],
                              cwd=robot, capture_output=True, text=True, timeout=120)
    finally:
        emu.terminate()
        emu.wait(timeout=30)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    ticks = read_log(log)
    assert len(ticks) == 60 and sum("decision" in t for t in ticks) > 40
    gaps = [b["t"] - a["t"] for a, b in zip(ticks, ticks[1:])]
    assert max(gaps) < 3 * PERIOD_MS / 1000, gaps
    assert all(t["counters"]["telemetry_dropped"] == 0 for t in ticks)

    sys.path.insert(0, str(robot))
    from quadruped.drivers import Telemetry
    sender = Telemetry(f"udp://127.0.0.1:{port}")
    sender.send({"t": 1.0, "payload": "x" * 100_000})    # more than a datagram holds
    sender.send({"t": 2.0})
    assert sender.dropped == 1 and sender.seq == 2
    sender.close()


def test_a_bad_telemetry_address_is_a_usage_error(robot, tmp_path):
    profile = port_profile(tmp_path, "loop://", "loop://")
    for args, message in ((["--hardware", str(profile), "--telemetry", "tcp://x:1"], "expected udp://HOST:PORT"),
                          (["--hardware", str(profile), "--telemetry", "udp://host.invalid:5599"], "host.invalid: "),
                          (["--telemetry", "udp://127.0.0.1:5599"], "--telemetry needs --hardware PROFILE")):
        done = subprocess.run([sys.executable, "-m", "quadruped", *args, "--ticks", "1"],
                              cwd=robot, capture_output=True, text=True, timeout=60)
        assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_hardware_in_the_loop_in_one_command_with_a_fault_a_trace_and_the_robots_log(tmp_path):
    """`pfc emulate --run`: the package started against the emulated boards over real ptys, its
    decisions in the trace beside the emulated pose, the silence answered with Stops, and at the
    end SIGTERM: the package sends Stop and exits 0, then the boards close."""
    from pfc.sim.trace import read_trace
    trace, log = tmp_path / "hil.jsonl", tmp_path / "robot.log"
    hw = tmp_path / "hw.yaml"
    hw.write_text(f"period_ms: {PERIOD_MS}\nwatchdog_ms: {WATCHDOG_MS}\n"
                  "sensors: {port: /dev/ttyS1, baud: 115200, frame: [dist, heading, ir]}\n"
                  "motors: {port: /dev/ttyS2, baud: 115200}\n"
                  "calibration:\n  dist: {a: 2034, b: 50, c: 4.5}\n  heading: {scale: 45, offset: 0}\n")
    done = subprocess.run(pfc_command() + ["emulate", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml",
                                           "--hardware", str(hw), "--run", "generated/quadruped", "--headless",
                                           "--max-time", "6", "--silence-at", "2", "--silence-for", "1.5",
                                           "--trace", str(trace), "--robot-log", str(log)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    metrics = json.loads(done.stdout.splitlines()[-1])
    assert metrics["ended"] == "the time limit" and metrics["package_exit"] == 0
    assert metrics["last_command"] == "Stop"                      # its last word, on SIGTERM
    assert metrics["fault"]["kind"] == "silence" and metrics["telemetry"]["missed"] == 0
    header, frames = read_trace(str(trace))
    assert header["pfc_trace"] == 1 and header["world"]["name"] == "t-junction"
    assert len(frames) == metrics["ticks"] > 80
    decided = [f for f in frames if f.decision is not None]
    assert len(decided) > 40 and {f.decision["behavior"] for f in decided} >= {"GoForward"}
    # the emulated robot moved on the package's commands, and stood while the sensors were silent
    assert metrics["path_length_cm"] > 10 and (frames[-1].x, frames[-1].y) != (frames[0].x, frames[0].y)
    silent = [f for f in frames if 2.4 <= f.time_s <= 3.4]
    assert silent and all(f.command == "Stop" for f in silent)
    ticks = read_log(log)                                          # the package's own log, format 1
    assert any(t.get("watchdog") for t in ticks) and sum("decision" in t for t in ticks) > 40


def test_hardware_in_the_loop_says_why_when_the_package_will_not_run(tmp_path):
    """The hexapod's package against the quadruped's boards refuses the profile: the run ends,
    the package's own words on stderr, exit 1; a folder that is no package is a usage error."""
    base = pfc_command() + ["emulate", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml",
                            "--hardware", "specs/hardware/quadruped.yaml", "--headless", "--max-time", "30"]
    done = subprocess.run(base + ["--run", "generated/hexapod"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1 and "pfc: the package exited 2:" in done.stderr, done.stderr
    assert "python -m hexapod: error: " in done.stderr and "Traceback" not in done.stderr
    assert json.loads(done.stdout.splitlines()[-1])["ended"] == "the package exited"
    done = subprocess.run(base + ["--run", "specs"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "not a compiled package" in done.stderr, done.stderr
    done = subprocess.run(base[:-3] + ["--trace", str(tmp_path / "t.jsonl"), "--max-time", "1"], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "--trace goes with --run PACKAGE" in done.stderr, done.stderr


# ---------------------------------------------------------------- calibration kinds (issue 16)

def paper_tables():
    """The compiled quadruped's tables: 8 distances in 10 .. 80 cm, a compass, 7 receivers."""
    sys.path.insert(0, str(ROOT / "generated"))
    from quadruped import tables
    return tables


def calibrated_dist(calibration, counts):
    from pfc.runtime.drivers import calibrate
    profile = {"sensors": {"frame": ["dist", "heading", "ir"]},
               "calibration": {"dist": calibration, "heading": {"scale": 45, "offset": 0}}}
    return calibrate(profile, paper_tables(), [str(c) for c in counts] + ["0"] + ["-"] * 7)["dist"]


LINEAR = {"kind": "linear", "scale": 0.5, "offset": 3, "max_count": 150}
TABLE = {"kind": "table", "points": [[190, 10], [107, 30], [75, 80]]}      # the GP2D02's, measured by hand


def test_a_linear_calibration_is_scale_times_count_plus_offset():
    # 0.5 * 20 + 3 = 13; * 40 + 3 = 23; * 100 + 3 = 53; * 150 + 3 = 78 (max_count); * 14 + 3 = 10
    # count 1: 3.5 cm, nearer than the range's 10: the minimum
    assert calibrated_dist(LINEAR, [20, 40, 100, 150, 14, 1, 20, 20]) == [13, 23, 53, 78, 10, 10, 13, 13]


def test_a_table_calibration_interpolates_between_its_points_in_either_order():
    # on a point: its cm; 150 between 190 (10 cm) and 107 (30): 10 + 20 * 40 / 83 = 19.6386 cm;
    # 91 between 107 (30) and 75 (80): 30 + 50 * 16 / 32 = 55 cm; 80: 30 + 50 * 27 / 32 = 72.1875
    expected = [10, 30, 80, 19.6386, 55, 72.1875, 10, 80]
    for points in (TABLE["points"], TABLE["points"][::-1]):
        got = calibrated_dist({"kind": "table", "points": points}, [190, 107, 75, 150, 91, 80, 190, 75])
        assert got == pytest.approx(expected, abs=1e-4), points


@pytest.mark.parametrize("calibration, count", [
    (LINEAR, 0), (LINEAR, -1), (LINEAR, 151), (LINEAR, 999999999),     # fault codes; above max_count
    (TABLE, 0), (TABLE, -1), (TABLE, 74), (TABLE, 191), (TABLE, 999999999),   # outside the table's counts
    ({"kind": "linear", "scale": -1, "offset": 50, "max_count": 255}, 60),     # calibrates to -10 cm
], ids=lambda v: str(v) if isinstance(v, int) else v["kind"])
def test_a_count_a_calibration_has_no_distance_for_refuses_the_frame(calibration, count):
    from pfc.runtime.drivers import FrameError
    with pytest.raises(FrameError, match=rf"`dist\[3\]` count {count} is no distance"):
        calibrated_dist(calibration, [107 if calibration is TABLE else 40] * 3 + [count] + [100] * 4)


def test_the_emulators_counts_calibrate_back_to_the_distance_it_measured():
    """The emulator inverts the table; a count is whole, so the round trip is off by at most half
    a count's worth of cm in the segment: 0.5 * 20 / 83 = 0.120 cm from 10 to 30 cm, 0.5 * 50 / 32
    = 0.781 cm from 30 to 80 cm. Beyond the table the sensor saturates at its last point."""
    from types import SimpleNamespace

    from pfc.sim.emulate import Emulator
    tables = paper_tables()
    profile = {"sensors": {"frame": ["dist", "heading", "ir"]},
               "calibration": {"dist": TABLE, "heading": {"scale": 45, "offset": 0}}}
    board = SimpleNamespace(profile=profile, t=tables)
    for tenth in range(100, 801):
        true = [tenth / 10] * 8
        fields = Emulator.raw_fields(board, {"dist": true, "heading": 90, "ir": [None] * 7})
        got = calibrated_dist(TABLE, fields[:8])[0]
        bound = 0.5 * 20 / 83 if true[0] <= 30 else 0.5 * 50 / 32
        assert abs(got - true[0]) <= bound + 1e-9, (true[0], fields[0], got)
    far = Emulator.raw_fields(board, {"dist": [81.0, 5.0] + [40.0] * 6, "heading": 90, "ir": [None] * 7})
    assert far[:2] == ["75", "190"]                       # the table's ends: counts the controller reads
    assert Emulator.raw_fields(SimpleNamespace(profile=dict(profile, calibration=dict(
        profile["calibration"], dist=LINEAR)), t=tables), {"dist": [3.4, 53, 500] + [40] * 5, "heading": 0,
                                                           "ir": [None] * 7})[:3] == ["1", "100", "150"]
