"""The live view, in a real terminal: tmux runs `pfc sim` and `pfc replay`, we read the screen."""

import json
import re
import shutil
import subprocess
import time

import pytest

from conftest import ROOT, pfc_command

pytestmark = pytest.mark.skipif(shutil.which("tmux") is None, reason="tmux is installed by .ci/run")


class Terminal:
    def __init__(self, name, command, cols=130, rows=40):
        self.name = name
        subprocess.run(["tmux", "kill-session", "-t", name], capture_output=True)
        subprocess.run(["tmux", "new-session", "-d", "-s", name, "-x", str(cols), "-y", str(rows),
                        "-c", str(ROOT), command], check=True)
        # sizes set by resize-window, not by whichever client attaches
        subprocess.run(["tmux", "set-option", "-t", name, "window-size", "manual"], capture_output=True)

    def screen(self) -> str:
        return subprocess.run(["tmux", "capture-pane", "-p", "-t", self.name],
                              capture_output=True, text=True).stdout

    def wait_for(self, pattern, timeout=20.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            text = self.screen()
            if re.search(pattern, text):
                return text
            time.sleep(0.1)
        size = subprocess.run(["tmux", "display", "-p", "-t", self.name, "#{window_width}x#{window_height}"],
                              capture_output=True, text=True).stdout.strip()
        raise AssertionError(f"{pattern!r} never appeared in the {size} window:\n{self.screen()}")

    def keys(self, *keys):
        subprocess.run(["tmux", "send-keys", "-t", self.name, *keys], check=True)

    def resize(self, cols, rows):
        subprocess.run(["tmux", "resize-window", "-t", self.name, "-x", str(cols), "-y", str(rows)], check=True)

    def close(self):
        subprocess.run(["tmux", "kill-session", "-t", self.name], capture_output=True)


def tick(text):
    return int(re.search(r"tick (\d+)", text).group(1))


def test_live_view_pause_step_resize_and_quit(tmp_path):
    trace = tmp_path / "live.jsonl"
    cmd = " ".join(pfc_command()) + f" sim specs/quadruped.pf --world specs/worlds/t_junction.yaml --trace {trace}"
    term = Terminal("pfc-live", cmd + "; echo EXIT=$?; sleep 30")
    try:
        screen = term.wait_for(r"tick \d+")
        for label in ("mode", "command", "strides", "Avoid", "Compass", "LMnavi", "F  FL   L  BL   B  BR   R  FR"):
            assert label in screen, label
        term.keys("Space")
        term.wait_for("paused")
        time.sleep(0.4)                               # a tick drawn as the key came has settled
        before = tick(term.screen())
        time.sleep(1.0)                               # five periods of 0.2 s at real time
        assert tick(term.screen()) == before          # paused: time stands still
        term.keys("n")
        term.wait_for(rf"tick {before + 1}\b")
        term.keys("n")
        stepped = term.wait_for(rf"tick {before + 2}\b")
        term.resize(50, 12)
        term.wait_for("terminal too small: 50x12")
        term.resize(130, 40)
        term.wait_for(r"tick \d+.*\n(.*\n)*.*mode")
        term.keys("q")
        screen = term.wait_for("EXIT=0")
        assert "t-junction: stopped by the user after" in screen
        lines = trace.read_text().splitlines()
        assert json.loads(lines[0])["pfc_trace"] == 1
        assert len(lines) - 1 == before + 2 and json.loads(lines[-1])["tick"] == before + 2
        # the robot on the map: one arrow, pointing the trace's heading, where the trace puts it
        # within the world's border as drawn (y = 0 at the bottom wall, x = 0 at the left one)
        last = json.loads(lines[-1])
        assert_robot_drawn(stepped, last["x"], last["y"], last["heading"], (600, 560), map_cols=130 - 52)
    finally:
        term.close()


def assert_robot_drawn(screen, x, y, heading, size, map_cols):
    rows = screen.splitlines()
    walls = [i for i, line in enumerate(rows) if line.startswith("#" * 20)]
    top, bottom = walls[0], walls[-1]
    right = len(rows[top][:map_cols].rstrip()) - 1
    arrows = [(r, c, ch) for r, line in enumerate(rows) for c, ch in enumerate(line[:map_cols]) if ch in "↑↗→↘↓↙←↖"]
    assert len(arrows) == 1, (arrows, screen)
    [(r, c, ch)] = arrows
    # compass headings clockwise from up, in 45 degree sectors centred on the arrows
    assert ch == "↑↗→↘↓↙←↖"[int((heading % 360 + 22.5) // 45) % 8], (ch, heading)
    w, h = size
    assert abs(c - x / w * right) <= 1.5 and abs(r - (bottom - y / h * (bottom - top))) <= 1.5, (r, c, x, y, screen)


LEVEL = {"d": (0, 15), "n": (15, 30), "m": (30, 50), "f": (50, 10 ** 9)}    # specs/quadruped.pf's dist levels


def test_the_view_explains_itself_readings_levels_legend_and_the_whole_world(tmp_path):
    """t_junction at 120 x 40 once lost its right wall (the world's far edge fell one column
    beyond the map); the panel shows each reading with its level, the sum row and a legend."""
    cmd = " ".join(pfc_command()) + " sim specs/quadruped.pf --world specs/worlds/t_junction.yaml"
    term = Terminal("pfc-explained", cmd + "; echo EXIT=$?; sleep 30", cols=120, rows=40)
    try:
        term.wait_for(r"tick \d+")
        term.keys("Space")
        screen = term.wait_for("paused")
        lines = screen.splitlines()
        walls = [i for i, line in enumerate(lines) if line.startswith("#" * 20)]
        top, bottom = walls[0], walls[-1]
        right = len(lines[top].split(" ")[0]) - 1          # the top wall's last column
        assert bottom - top > 20 and right > 40
        for i in range(top, bottom + 1):
            assert lines[i][right] == "#", (i, lines[i])
        for text in ("map: # wall  ▒ obstacle  . trail  ↑ the robot", "3 landmark 3,  · its wide beam,  o its short",
                     "⊕ the sum of the vectors", "d danger  n near  m mid  f far"):
            assert text in screen, text
        row = re.search(r"dist((?: +\d+[dnmf]){8})", screen)
        assert row, screen
        for value, level in re.findall(r"(\d+)([dnmf])", row.group(1)):
            lo, hi = LEVEL[level]
            assert lo <= int(value) < hi + 1, (value, level)     # shown rounded: 14.6 reads "15d"
        sums = re.search(r"⊕((?: +-?\d+){8})", screen)
        assert sums and re.search(r"Avoid +\w+((?: +-?\d+){8})", screen)
        coloured = term_escapes(term)
        negative = re.search(r"\x1b\[[0-9;]*31m *(-\d+)", coloured)
        assert negative and int(negative.group(1)) < 0                # forbidden directions in red
        assert re.search(r"\x1b\[[0-9;]*7m[^\n]*? +F\b", coloured)     # the chosen column highlighted
        term.keys("q")
        screen = term.wait_for("EXIT=0")
        assert "stopped by the user" in screen and "did not reach" not in screen
    finally:
        term.close()


def test_no_color_leaves_the_view_without_colour_but_keeps_the_highlight():
    cmd = "NO_COLOR=1 " + " ".join(pfc_command()) + " sim specs/quadruped.pf --world specs/worlds/t_junction.yaml"
    term = Terminal("pfc-nocolor", cmd + "; sleep 30", cols=120, rows=40)
    try:
        term.wait_for(r"tick \d+")
        term.keys("Space")
        term.wait_for("paused")
        coloured = term_escapes(term)
        assert not re.search(r"\x1b\[[0-9;]*3[123]m", coloured)     # no red, yellow or green
        assert re.search(r"\x1b\[[0-9;]*7m *F\b", coloured)
    finally:
        term.close()


def term_escapes(term) -> str:
    return subprocess.run(["tmux", "capture-pane", "-e", "-p", "-t", term.name], capture_output=True, text=True).stdout


def test_replay_plays_a_trace_back(tmp_path):
    trace = tmp_path / "run.jsonl"
    done = subprocess.run(pfc_command() + ["sim", "specs/quadruped.pf", "--world", "specs/worlds/narrow_passage.yaml",
                                           "--headless", "--max-time", "20", "--trace", str(trace)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    term = Terminal("pfc-replay", " ".join(pfc_command()) + f" replay {trace}; sleep 30")
    try:
        term.keys("+")
        term.keys("+")
        screen = term.wait_for("finished", timeout=30)
        assert "tick 100" in screen and "pfc replay" in screen
        assert re.search(r"dist(?: +\d+[dnmf]){8}", screen) and "d danger  n near  m mid  f far" in screen
        assert "state      F  FL   L  BL   B  BR   R  FR" in screen     # the spec's order, not alphabetical
        term.keys("q")
    finally:
        term.close()


def test_replay_of_a_damaged_trace_says_where_before_drawing(tmp_path):
    trace = tmp_path / "run.jsonl"
    done = subprocess.run(pfc_command() + ["sim", "specs/quadruped.pf", "--world", "specs/worlds/narrow_passage.yaml",
                                           "--headless", "--max-time", "2", "--trace", str(trace)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = trace.read_text().splitlines()
    tick = json.loads(lines[3])
    header = json.loads(lines[0])
    cases = [
        (lines[:4] + ['{"tick": "oops"'] + lines[4:], 5, "not a pfc trace: a tick that is not JSON"),
        (lines[:2] + [json.dumps({**tick, "x": float("nan")})] + lines[2:], 3,
         "this tick: `x` must be a finite number, not NaN"),
        (lines[:2] + [json.dumps({**tick, "decision": {**tick["decision"], "strides": [1]}})], 3,
         "this tick: `decision.strides` must be a list of 2, not [1]"),
        (lines[:2] + [json.dumps({**tick, "decision": {k: v for k, v in tick["decision"].items() if k != "mode"}})],
         3, "this tick: `decision` has no `mode`"),
        ([json.dumps({**header, "world": {**header["world"], "size": [200, -5]}})] + lines[1:], 1,
         "the trace header: `world.size[1]` must be positive, not -5"),
        (lines[:3] + ["[1, 2]"], 4, "this tick: the line must be a JSON object, not [1, 2]"),
        # found in review: each of these passed the checks and then crashed the view
        (lines[:2] + [json.dumps({**tick, "decision": {**tick["decision"], "mode": "a\u0000b"}})], 3,
         "this tick: `decision.mode` holds a control character"),
        (lines[:2] + [json.dumps({**tick, "time_s": 10 ** 400})], 3, "this tick: `time_s` is too large"),
        ([json.dumps({**header, "period_s": 5e-324})] + lines[1:], 1, "`period_s` must be 0.001 .. 60 s"),
    ]
    for body, line, message in cases:
        trace.write_text("\n".join(body) + "\n")
        r = subprocess.run(pfc_command() + ["replay", str(trace)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 1 and f"{trace}:{line}:" in r.stderr and message in r.stderr, (message, r.stderr)
        assert "Traceback" not in r.stderr and "^" in r.stderr
    bad = tmp_path / "not-a-trace.jsonl"
    bad.write_text("hello\n")
    r = subprocess.run(pfc_command() + ["replay", str(bad)], capture_output=True, text=True)
    assert r.returncode == 1 and f"{bad}:1:1: error[T0101]: not a pfc trace" in r.stderr


@pytest.fixture(scope="module")
def robot_log(tmp_path_factory):
    """A real robot's log: the compiled package against `pfc emulate` over pseudo-terminals,
    the sensors silent from 4 s of the emulator's time to the end (the watchdog's Stops are in it
    too)."""
    from test_drivers import run_controller, start_emulator
    tmp = tmp_path_factory.mktemp("robot-log")
    emu, profile, mission = start_emulator(tmp, "--silence-at", "4", "--silence-for", "600")
    try:
        done = run_controller(ROOT / "generated", profile, mission, tmp / "robot.log", 130)
    finally:
        emu.terminate()
        emu.wait(timeout=30)
    assert done.returncode == 0, done.stderr
    return tmp / "robot.log", json.loads(profile.read_text())


def test_a_robot_log_reads_back_as_ticks_with_the_link(robot_log):
    from pfc.sim.trace import read_trace
    log, profile = robot_log
    header, frames = read_trace(str(log))
    assert header["pfc_log"] == 1 and header["ports"] == {"sensors": profile["sensors"]["port"],
                                                           "motors": profile["motors"]["port"]}
    assert len(frames) == 130 and [f.tick for f in frames] == list(range(1, 131))
    # times never go back, and the ticks are a period apart but for the one tick that follows a
    # stall at once (the run loop's rule; on a loaded machine two ticks then share a millisecond)
    assert frames[0].time_s == 0 and all(b.time_s >= a.time_s for a, b in zip(frames, frames[1:]))
    assert frames[-1].time_s >= 0.5 * (len(frames) - 1) * header["period_s"], frames[-1].time_s
    stepped = [f for f in frames if f.decision is not None]
    assert len(stepped) > 40 and all(f.command == f.decision["behavior"] and f.readings for f in stepped)
    # the silence: after the last decision, only Stops, each with its reason (before it, a
    # loaded machine may make the watchdog stop the robot for a tick or two: its job too)
    first = max(i for i, f in enumerate(frames) if f.decision is not None) + 1
    silent = frames[first:]
    assert len(silent) > 20 and all(f.decision is None and f.command == "Stop" and f.link["watchdog"] and
                                    f.link["frame_age_s"] > 0.15 for f in silent)
    frames_seen = [f.link["counters"]["sensors"]["frames"] for f in frames]
    # frames counted as they came, none during the silence (a tick may step on a frame twice)
    assert frames_seen == sorted(frames_seen) and len(set(frames_seen[first:])) == 1 and frames_seen[-1] > 40


def test_replay_plays_a_robot_log_and_seeks_back_and_forth(robot_log):
    from pfc.sim.trace import read_trace
    log, _ = robot_log
    term = Terminal("pfc-replay-log", " ".join(pfc_command()) + f" replay {log} --at 20; sleep 30")
    try:
        screen = term.wait_for(r"robot log, quadruped")
        term.keys(" ")                                   # pause
        for label in ("tick   time s  command", "link  frames", "dist ", "heading ", "ir ",
                      "F  FL   L  BL   B  BR   R  FR"):    # the spec's order, not the JSON's
            assert label in term.wait_for(re.escape(label)), label
        term.keys("g", "1", "2", "Enter")
        screen = term.wait_for(r"time +\S+ s   tick 12\b")
        assert "n b step" in screen and "go to" in screen
        term.keys("b")
        term.wait_for(r"tick 11\b")
        term.keys("]")                                   # 10 s on: into the silence at the end
        screen = term.wait_for(r"why +watchdog: last frame")
        assert "command   Stop" in screen and re.search(r"\d+ +\S+ +Stop +- +watchdog", screen)
        term.keys("[")                                   # 10 s back from the end (6.5 s): the start
        term.wait_for(r"time +0\.0 s   tick 1\b")
        term.keys("g", "2", "s", "Enter")                # a time: the last frame at or before it
        # the log's times are the controller's clock, which a loaded machine makes late: the
        # frame is read from the log, not assumed to fall at 2.0 s
        at = [f for f in read_trace(str(log))[1] if f.time_s <= 2.0][-1]
        term.wait_for(rf"time +{at.time_s:.1f} s   tick {at.tick}\b")
        term.keys("q")
    finally:
        term.close()


def test_replay_of_a_damaged_robot_log_says_where_and_a_bad_at_is_a_usage_error(robot_log, tmp_path):
    log, _ = robot_log
    lines = log.read_text().splitlines()
    header, tick_ = json.loads(lines[0]), json.loads(lines[30])
    bad = tmp_path / "bad.log"
    cases = [
        ([json.dumps({**header, "pfc_log": 2})] + lines[1:], 1, "the log header: log format 2; this pfc reads format 1"),
        (lines[:5] + [json.dumps({**tick_, "counters": {**tick_["counters"], "lost": "x"}})], 6,
         "this tick: `counters.lost` must be a whole number, not \"x\""),
        (lines[:5] + [json.dumps({k: v for k, v in tick_.items() if k != "behavior"})], 6, "this tick: no `behavior`"),
        (lines[:5] + [json.dumps({**tick_, "watchdog": "yes"})], 6, "this tick: `watchdog` must be true or false"),
        (lines[:5] + [json.dumps({**tick_, "readings": {"dist": [1, float("inf")]}})], 6,
         "this tick: `readings.dist[1]` must be a finite number"),
        (lines[:5] + [json.dumps({**header, "period_s": 0})] + lines[5:], 6, "the log header: `period_s` must be positive"),
    ]
    for body, line, message in cases:
        bad.write_text("\n".join(body) + "\n")
        r = subprocess.run(pfc_command() + ["replay", str(bad)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 1 and f"{bad}:{line}:" in r.stderr and message in r.stderr, (message, r.stderr)
        assert "Traceback" not in r.stderr and "^" in r.stderr
    # a second run appended to the same log is read on, its time from its own start
    bad.write_text("\n".join(lines + lines) + "\n")
    from pfc.sim.trace import read_trace
    _, frames = read_trace(str(bad))
    assert len(frames) == 2 * (len(lines) - 1) and frames[len(lines) - 1].time_s == 0
    r = subprocess.run(pfc_command() + ["replay", str(log), "--at", "soon"], capture_output=True, text=True)
    assert r.returncode == 2 and "'soon' is neither a tick (120) nor a time (30s)" in r.stderr, r.stderr


def free_udp_port() -> int:
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_monitor_shows_a_running_robot_live_and_says_when_it_falls_silent(tmp_path):
    """`pfc monitor` in a real terminal; the compiled package against `pfc emulate` over ptys,
    sending its telemetry over UDP on loopback."""
    import sys
    from test_drivers import start_emulator
    port = free_udp_port()
    term = Terminal("pfc-monitor", " ".join(pfc_command()) + f" monitor 127.0.0.1:{port}; sleep 30")
    emu, profile, mission = start_emulator(tmp_path)
    try:
        term.wait_for(rf"waiting for telemetry on udp://127\.0\.0\.1:{port}")
        robot = subprocess.Popen([sys.executable, "-m", "quadruped", "--hardware", str(profile), "--mission", str(mission),
                                  "--telemetry", f"udp://127.0.0.1:{port}", "--ticks", "80"],
                                 cwd=ROOT / "generated", stderr=subprocess.PIPE, text=True)
        screen = term.wait_for(r"quadruped: \d+ datagrams, 0 missed, 0 not log lines")
        first = tick(term.wait_for(r"time +\S+ s   tick \d+"))
        for label in ("tick   time s  command", "link  frames", "telemetry datagrams not sent 0", "dist ", " live "):
            assert label in term.wait_for(re.escape(label)), label
        time.sleep(1)
        later = tick(term.wait_for(r"time +\S+ s   tick \d+"))
        assert later > first + 5                         # it follows the robot, tick by tick
        assert robot.wait(timeout=60) == 0, robot.stderr.read()
        screen = term.wait_for(r"quadruped: \d+ datagrams, 0 missed, 0 not log lines, silent \d")
        assert tick(re.search(r"time .*", screen).group(0)) == 80   # every tick came (loopback loses none)
        term.keys("q")
    finally:
        term.close()
        emu.terminate()
        emu.wait(timeout=30)


def test_the_monitor_counts_missed_and_foreign_datagrams_and_keeps_the_good_ones(robot_log):
    """Real UDP on loopback: the log's own lines sent as the run loop sends them, a gap in `seq`,
    and datagrams that are no log line (garbage, a tick of the wrong shape)."""
    import socket
    from pfc.sim.monitor import LiveSource, listen_address
    log, _ = robot_log
    header, *ticks = [json.loads(x) for x in log.read_text().splitlines()]
    clock = [100.0]
    source = LiveSource(("127.0.0.1", 0), clock=lambda: clock[0])
    assert listen_address("5599") == ("0.0.0.0", 5599) and listen_address("udp://10.0.0.2:7") == ("10.0.0.2", 7)
    out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        assert source.status.startswith("waiting for telemetry on udp://127.0.0.1:")
        sent = [dict(header, seq=1)] + [dict(t, seq=i) for i, t in enumerate(ticks[:10], 2)]
        del sent[4]                                      # seq 5 lost on the way
        for d in sent:
            out.sendto(json.dumps(d).encode(), source.address)
        for junk in (b"\xff\xfe", b"[1, 2]", json.dumps({**ticks[0], "behavior": 5, "seq": 12}).encode()):
            out.sendto(junk, source.address)
        deadline = time.monotonic() + 5
        while source.received < len(sent) + 3 and time.monotonic() < deadline:
            source.step()
            time.sleep(0.01)
        assert source.header["robot"] == "quadruped" and len(source.frames) == 9
        assert [f.time_s for f in source.frames] == [round(t["t"] - ticks[0]["t"], 3) for t in ticks[:10] if t is not ticks[3]]
        assert (source.received, source.missed, source.rejected) == (len(sent) + 3, 1, 3)
        assert source.status == f"quadruped: {len(sent) + 3} datagrams, 1 missed, 3 not log lines"
        clock[0] += 5
        assert source.status.endswith(", silent 5.0 s")
        assert source.step() is None                     # nothing new
    finally:
        out.close()
        source.close()


def test_hardware_in_the_loop_is_shown_live_and_q_stops_the_package_then_the_boards(tmp_path):
    import os
    cmd = " ".join(pfc_command()) + (" emulate specs/quadruped.pf --world specs/worlds/t_junction.yaml "
                                     "--hardware specs/hardware/quadruped.yaml --run generated/quadruped "
                                     "--max-time 120")
    term = Terminal("pfc-hil", cmd + "; echo EXIT=$?; sleep 30")
    try:
        screen = term.wait_for(r"running quadruped \| package pid \d+, telemetry [1-9]\d* datagrams", timeout=60)
        pid = int(re.search(r"package pid (\d+)", screen).group(1))
        screen = term.wait_for(r"command   GoForward")
        for label in ("#####", "link  frames", "dist ", "module   state", " live "):
            assert label in screen, label
        assert any(ch in screen for ch in "↑↗→↘↓↙←↖")             # the emulated robot, on the map
        first = tick(screen)
        later = tick(term.wait_for(rf"tick (?!{first}\b)\d+"))
        assert later > first
        term.keys("q")
        screen = term.wait_for(r"EXIT=0")
        metrics = json.loads(re.search(r'(\{"ticks".*\})\s*EXIT=0', screen.replace("\n", "")).group(1))
        assert metrics["ended"] == "closed" and metrics["package_exit"] == 0 and metrics["last_command"] == "Stop"
        assert not os.path.exists(f"/proc/{pid}")             # the package is gone, not left running
    finally:
        term.close()


def test_one_hil_command_watched_live_by_pfc_monitor_then_replayed(tmp_path):
    """Issue 15's whole loop: `pfc emulate --run` (the package against the emulated boards over
    ptys) sends its telemetry to a `pfc monitor` as well, which shows it live; its trace then
    plays in `pfc replay`."""
    port = free_udp_port()
    monitor = Terminal("pfc-hil-monitor", " ".join(pfc_command()) + f" monitor 127.0.0.1:{port}; sleep 30")
    trace = tmp_path / "hil.jsonl"
    try:
        monitor.wait_for(r"waiting for telemetry")
        hil = subprocess.Popen(pfc_command() + ["emulate", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml",
                                                "--hardware", "specs/hardware/quadruped.yaml", "--run", "generated/quadruped",
                                                "--headless", "--max-time", "8", "--trace", str(trace),
                                                "--telemetry", f"udp://127.0.0.1:{port}"],
                               cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        screen = monitor.wait_for(r"quadruped: \d+ datagrams, 0 missed", timeout=60)
        screen = monitor.wait_for(r"command   GoForward")
        assert "link  frames" in screen and "dist " in screen
        out, err = hil.communicate(timeout=120)
        assert hil.returncode == 0, err
        metrics = json.loads(out.splitlines()[-1])
        # the monitor saw what the package sent: as many ticks as the package ran
        screen = monitor.wait_for(r"silent \d")
        assert metrics["telemetry"]["missed"] == 0 and tick(re.search(r"time .*", screen).group(0)) >= 30
        monitor.keys("q")
    finally:
        monitor.close()
    replay = Terminal("pfc-hil-replay", " ".join(pfc_command()) + f" replay {trace} --at 10; sleep 30")
    try:
        replay.wait_for(r"pfc replay .* \(trace, quadruped\)")
        replay.keys(" ")
        screen = replay.wait_for(r"command   GoForward")
        assert any(ch in screen for ch in "↑↗→↘↓↙←↖") and "#####" in screen
        replay.keys("q")
    finally:
        replay.close()
