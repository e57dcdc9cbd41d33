"""The live terminal view of `pfc sim` and `pfc replay` (curses, from the standard library).

The map (walls, obstacles, landmarks with their beams, the robot and its trail) fills the
left; the panel on the right shows the mode, each module's state and vector, their sum F
(forbidden directions in red, the chosen one highlighted), the command, the strides, every
sensor's readings with the level the controller saw, and a legend of the map's marks. Keys:
space pauses, n steps once while paused, + and - change the speed, q quits. It redraws on
resize and says when the terminal is too small instead of drawing garbage. Colour follows the
terminal and NO_COLOR (https://no-color.org): without it, highlighting is reverse video.
"""

from __future__ import annotations

import bisect
import curses
import math
import os
import time
from dataclasses import dataclass

from ..runtime.tick import distance_levels
from .geometry import inside

PANEL = 52                 # columns of the side panel
MIN_COLS, MIN_ROWS = 80, 18
SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 32.0, 0.0)   # x real time; 0: as fast as it goes
ARROWS = "↑↗→↘↓↙←↖"
LEGEND = ("map: # wall  ▒ obstacle  . trail  ↑ the robot",
          "     3 landmark 3,  · its wide beam,  o its short",
          "⊕ the sum of the vectors; red < 0: forbidden")
RED, YELLOW, GREEN = 1, 2, 3       # curses colour pairs


@dataclass
class Frame:
    tick: int
    time_s: float
    x: float | None           # None in a robot's log: the robot does not know where it is
    y: float | None
    heading: float | None
    decision: dict | None     # None on a robot's tick that sent Stop without stepping
    collisions: int
    blocked_ticks: int = 0
    readings: dict | None = None
    link: dict | None = None  # a robot's log: the link's counters, and why a Stop was sent
    behavior: str | None = None

    @property
    def command(self) -> str:
        return self.decision["behavior"] if self.decision else self.behavior or "Stop"


class SimSource:
    """Frames from a running simulation (stops at the goal or the time limit)."""

    def __init__(self, sim, max_time: float, trace=None):
        self.sim = sim
        self.world = sim.world
        self.limit = int(max_time / sim.period)
        self.period = sim.period
        self.trace = trace
        self.trail = sim.trail
        self.directions = list(sim.t.DIRECTIONS)
        self.levels = distance_levels(sim.t)
        self.frame = None
        self.quit = False                  # the user pressed q: the run did not end by itself

    @property
    def done(self) -> bool:
        return self.sim.done or self.sim.ticks >= self.limit

    def step(self) -> Frame | None:
        if self.done:
            return None
        readings, d = self.sim.step()
        if self.trace is not None:
            self.trace.write(self.sim.trace_line(readings, d.to_dict()) + "\n")
        s = self.sim
        self.frame = Frame(s.ticks, s.ticks * s.period, s.x, s.y, s.heading, d.to_dict(), s.collisions,
                           s.blocked_ticks, readings=readings)
        return self.frame


class TraceSource:
    """Frames read back from a `--trace` file or a robot's log (`pfc.sim.trace.read_trace`
    checked them all), played forwards, backwards, or from any tick or time. A log has no
    world unless one is given."""

    def __init__(self, header: dict, frames: list[Frame], world=None):
        from .world import world_from_dict
        self.world = world if world is not None else world_from_dict(header["world"]) if "world" in header else None
        self.period = header.get("period_s", 0.2)
        self.frames = frames
        self.at = -1                       # the index of the frame shown; -1 before the first
        self.start = tuple(self.world.start) if self.world is not None else None
        self.positions = [(f.x, f.y) for f in frames]
        self.directions = header.get("directions")
        self.levels = header.get("levels", {})

    @property
    def frame(self) -> Frame | None:
        return self.frames[self.at] if self.at >= 0 else None

    @property
    def done(self) -> bool:
        return self.at >= len(self.frames) - 1

    @property
    def trail(self):
        if self.start is None or not self.frames or self.frames[0].x is None:
            return []
        return [self.start] + self.positions[max(0, self.at - 399):self.at + 1]

    def step(self) -> Frame | None:
        if self.done:
            return None
        self.at += 1
        return self.frame

    def back(self) -> Frame | None:
        self.at = max(0, self.at - 1) if self.frames else -1
        return self.frame

    def seek(self, tick: int | None = None, time_s: float | None = None) -> Frame | None:
        """The last frame at or before `tick` (or `time_s`); the first when none is."""
        if not self.frames:
            return None
        keys = [f.tick for f in self.frames] if tick is not None else [f.time_s for f in self.frames]
        self.at = max(0, bisect.bisect_right(keys, tick if tick is not None else time_s) - 1)
        return self.frame

    def history(self, n: int) -> list[Frame]:
        return self.frames[max(0, self.at - n + 1):self.at + 1]


class View:
    def __init__(self, screen, source, title: str):
        self.scr = screen
        self.src = source
        self.title = title
        self.paused = False
        self.speed = 2                     # index into SPEEDS: real time
        self.static = None
        self.size = None
        self.prompt = None                 # the text typed after `g`, while it is typed
        self.colour = False

    # ------------------------------------------------------------ layout
    def layout(self):
        rows, cols = self.scr.getmaxyx()
        self.size = (rows, cols)
        self.map_cols = cols - PANEL - 1
        self.map_rows = rows - 2
        if self.src.world is None:
            self.static = {}               # a robot's log without --world: its ticks fill the left
            return
        w, h = self.src.world.size
        # a character cell is about twice as tall as wide
        self.scale = max(w / self.map_cols, h / (2 * self.map_rows))
        # the cells the world covers: its far edges (x = w, y = h) fall in the last of them, not
        # one beyond, where they would be cut off
        self.world_cells = (max(1, math.ceil(w / self.scale)), max(1, math.ceil(h / (2 * self.scale))))
        self.static = self.rasterise()

    def cell(self, x: float, y: float):
        (cols, rows), (w, h) = self.world_cells, self.src.world.size
        col, up = int(x / self.scale), int(y / (2 * self.scale))
        return self.map_rows - 1 - (min(up, rows - 1) if y <= h else up), min(col, cols - 1) if x <= w else col

    def rasterise(self):
        world, grid = self.src.world, {}
        s = self.scale
        for ob in world.obstacles:
            for row in range(self.map_rows):
                for col in range(self.map_cols):
                    x, y = (col + 0.5) * s, (self.map_rows - row - 0.5) * 2 * s
                    if inside(x, y, ob):
                        grid[(row, col)] = "▒"
        most = 4 * (self.map_rows + self.map_cols)      # points enough for any curve across the map
        for lm in world.landmarks:
            for radius, mark in ((lm.wide_radius, "·"), (lm.short_radius, "o")):
                steps = min(most, max(12, int(2 * math.pi * radius / s)))
                for i in range(steps):
                    a = 2 * math.pi * i / steps
                    grid.setdefault(self.cell(lm.at[0] + radius * math.cos(a), lm.at[1] + radius * math.sin(a)), mark)
            grid[self.cell(*lm.at)] = str(lm.id)[-1]
        for x0, y0, x1, y1 in world.segments:
            steps = min(most, max(1, int(math.hypot(x1 - x0, y1 - y0) / (s / 2))))
            for i in range(steps + 1):
                grid[self.cell(x0 + (x1 - x0) * i / steps, y0 + (y1 - y0) * i / steps)] = "#"
        cols, rows = self.world_cells
        return {k: v for k, v in grid.items() if self.map_rows - rows <= k[0] < self.map_rows and 0 <= k[1] < cols}

    # ------------------------------------------------------------ drawing
    def put(self, row, col, text, attr=0):
        rows, cols = self.size
        if 0 <= row < rows and 0 <= col < cols:
            text = "".join(c if c.isprintable() else "?" for c in text[: max(0, cols - col - 1)])
            try:
                self.scr.addstr(row, col, text, attr)
            except curses.error:
                pass

    def draw(self):
        self.scr.erase()
        rows, cols = self.scr.getmaxyx()
        if (rows, cols) != self.size:
            self.layout()
        if rows < MIN_ROWS or cols < MIN_COLS:
            self.put(0, 0, f"terminal too small: {cols}x{rows}, pfc sim needs {MIN_COLS}x{MIN_ROWS}")
            self.put(1, 0, "enlarge it, or press q to quit")
            self.scr.refresh()
            return
        for (r, c), ch in self.static.items():
            self.put(r + 1, c, ch)
        for x, y in self.src.trail[-400:]:
            r, c = self.cell(x, y)
            if (r, c) not in self.static:
                self.put(r + 1, c, ".")
        f = self.src.frame
        if f is not None and f.x is not None and self.src.world is not None:
            r, c = self.cell(f.x, f.y)
            self.put(r + 1, c, ARROWS[int(((f.heading % 360) + 22.5) // 45) % 8], curses.A_BOLD)
        if self.src.world is None:
            self.ticks_table()
        self.panel(cols - PANEL)
        state = "paused" if self.paused else ("fastest" if SPEEDS[self.speed] == 0 else f"x{SPEEDS[self.speed]:g}")
        if self.src.done:
            state = "finished"
        elif getattr(self.src, "live", False):
            state = "paused" if self.paused else "live"
        keys = "space pause  n b step  [ ] 10 s  g go to  + - speed  q quit" if hasattr(self.src, "seek") \
            else "space pause  q quit" if getattr(self.src, "live", False) else "space pause  n step  + - speed  q quit"
        status = getattr(self.src, "status", None)
        self.put(0, 0, f" {self.title} " + (f"| {status} " if status else ""), curses.A_REVERSE)
        if self.prompt is not None:
            self.put(rows - 1, 0, f" go to tick, or time with s (12.5s): {self.prompt}_ ", curses.A_REVERSE)
        else:
            self.put(rows - 1, 0, f" {state} | {keys} ", curses.A_REVERSE)
        self.scr.refresh()

    def ticks_table(self):
        """A robot's log with no world to draw: its latest ticks, one a line."""
        self.put(1, 0, f"{'tick':>6} {'time s':>8}  {'command':13} {'dir':4} {'mode':11} {'L':>2} {'R':>2}  note")
        for i, f in enumerate(self.src.history(self.map_rows - 1)):
            d = f.decision
            note = _stop_reason(f.link, short=True) or " ".join(f"{e['event']}" for e in (d["events"] if d else []))
            row = (f"{f.tick:6d} {f.time_s:8.2f}  {f.command[:13]:13} {(d['direction'] or '-') if d else '-':4} "
                   f"{(d['mode'] if d else '')[:11]:11} {d['strides'][0] if d else '':>2} "
                   f"{d['strides'][1] if d else '':>2}  {note}")
            self.put(2 + i, 0, row[:self.map_cols], curses.A_BOLD if f is self.src.frame else 0)

    def panel(self, col):
        """The side panel: lines of text, or of (text, attribute) pieces where one is highlighted."""
        f = self.src.frame
        lines = [f"time {f.time_s:7.1f} s   tick {f.tick}" if f else "time     0.0 s"]
        if f is not None and f.decision is None:
            lines += [f"command   {f.command}", f"why       {_stop_reason(f.link) or '-'}", ""]
        if f is not None and f.decision is not None:
            d = f.decision
            lines += [f"mode      {d['mode']}", f"arbiter   {d['arbiter']}" + (f" ({d['decider']})" if d.get("decider") else ""),
                      f"direction {d['direction'] or '- (every direction forbidden)'}", f"command   {d['behavior']}",
                      f"strides   L {d['strides'][0]}  R {d['strides'][1]}"]
            if f.x is not None:
                lines.append(f"collisions {f.collisions}  blocked {f.blocked_ticks}")
            lines.append("")
            order = getattr(self.src, "directions", None) or []      # the spec's order, where known
            names = [n for n in order if n in d["potentials"]] + [n for n in d["potentials"] if n not in order]
            chosen = self.attr(GREEN, 0) | curses.A_REVERSE
            lines.append([("module   state   ", 0)] + [(f" {n:>3}", chosen if n == d["direction"] else 0) for n in names])
            for module, state in d["module_states"].items():
                vec = d["vectors"].get(module)
                values = " ".join(f"{vec[n]:3d}" for n in names) if vec else "  (off)"
                lines.append(f"{module[:8]:8} {state[:7]:7}  {values}")
            lines.append([("⊕" + " " * 16, 0)] + [(f" {d['potentials'][n]:3d}", chosen if n == d["direction"] else
                                                   self.attr(RED, 0) if d["potentials"][n] < 0 else 0) for n in names])
            for e in d["events"]:
                lines.append(f"event {e['event']} from {e['source']}" + (f" id {e['id']}" if e["id"] is not None else ""))
        if f is not None and f.readings:
            lines.append("")
            lines += self.readings(f.readings)
        if f is not None and f.link is not None:
            c = f.link["counters"]
            s = c.get("sensors", {})
            lines += ["", f"link  frames {s.get('frames', 0)}  rejected {c['rejected']}  lost {c['lost']}  "
                          f"stops {c['stops']}",
                      f"      crc {s.get('bad_crc', 0)}  malformed {s.get('malformed', 0)}  "
                      f"repeats {s.get('duplicates', 0)}  noise {s.get('noise_bytes', 0)} B"]
            if "telemetry_dropped" in c:
                lines.append(f"      telemetry datagrams not sent {c['telemetry_dropped']}")
            if "frame_age_s" in f.link:
                lines.append(f"      last frame {f.link['frame_age_s']:.2f} s old")
            for name, why in f.link.get("port_problems", {}).items():
                lines.append(f"port  {why}")
        if self.src.world is not None:
            lines += [""] + list(LEGEND)
        for i, line in enumerate(lines):
            at = col
            for text, attr in ([(line, 0)] if isinstance(line, str) else line):
                text = text[:max(0, col + PANEL - 1 - at)]
                self.put(1 + i, at, text, attr)
                at += len(text)

    def readings(self, readings: dict) -> list:
        """Each sensor's readings; a distance's with the initial of its level, the nearest two
        levels coloured, then what the initials stand for."""
        levels = getattr(self.src, "levels", None) or {}
        lines, keys = [], []
        for name, value in readings.items():
            lv = levels.get(name)
            if lv is None or not isinstance(value, list):
                lines.append(f"{name[:8]:8} {_reading(value)}")
                continue
            short = _initials(lv["names"])
            pieces, width = [(f"{name[:8]:8}", 0)], 8
            for v in value:
                if not isinstance(v, (int, float)) or isinstance(v, bool):
                    text, attr = f" {_reading(v)}", 0
                else:
                    level = bisect.bisect_right(lv["thresholds"], v)
                    text = f" {v:.0f}{short[level]}"
                    attr = self.attr(RED, curses.A_BOLD) if level == 0 else self.attr(YELLOW, 0) if level == 1 else 0
                if width + len(text) > PANEL - 1:         # more elements than a line holds
                    lines.append(pieces)
                    pieces, width = [(" " * 8, 0)], 8
                pieces.append((text, attr))
                width += len(text)
            lines.append(pieces)
            keys.append("  ".join(f"{a} {n}" for a, n in zip(short, lv["names"])))
        for key in dict.fromkeys(keys):
            lines.append(f"{'':8} {key}")
        return lines

    def attr(self, pair: int, otherwise: int) -> int:
        """A colour pair's attribute on a colour terminal; `otherwise` without colour."""
        return curses.color_pair(pair) | (curses.A_BOLD if pair != YELLOW else 0) if self.colour else otherwise

    def start_colour(self) -> None:
        if os.environ.get("NO_COLOR") or not curses.has_colors():
            return
        try:
            curses.start_color()
            curses.use_default_colors()
            for pair, colour in ((RED, curses.COLOR_RED), (YELLOW, curses.COLOR_YELLOW), (GREEN, curses.COLOR_GREEN)):
                curses.init_pair(pair, colour, -1)
        except curses.error:
            return
        self.colour = True

    # ------------------------------------------------------------ the loop
    def run(self):
        curses.curs_set(0)
        self.start_colour()
        self.scr.nodelay(True)
        self.layout()
        last = time.monotonic()
        while True:
            key = self.scr.getch()
            if self.prompt is not None:
                self.type_prompt(key)
                key = -1
            if key in (ord("q"), ord("Q"), 27):
                self.src.quit = not self.src.done      # stopped by the user, not at its end
                return
            if hasattr(self.src, "seek") and key in (ord("b"), ord("B"), ord("["), ord("]"), ord("g"), ord("G")):
                self.paused = True             # looking back: hold the frame in view
                if key in (ord("b"), ord("B")):
                    self.src.back()
                elif key in (ord("["), ord("]")):
                    now = self.src.frame.time_s if self.src.frame else 0.0
                    self.src.seek(time_s=now + (10 if key == ord("]") else -10))
                else:
                    self.prompt = ""
                key = -1
            if key == ord(" "):
                self.paused = not self.paused
            elif key in (ord("+"), ord("=")):
                self.speed = min(len(SPEEDS) - 1, self.speed + 1)
            elif key == ord("-"):
                self.speed = max(0, self.speed - 1)
            elif key == curses.KEY_RESIZE:
                curses.update_lines_cols()
                self.layout()
            stepped = False
            if getattr(self.src, "live", False):
                # a live source runs whatever the view does (a robot does not pause): pausing
                # holds the screen as it was; it is drawn when something changed, or twice a second
                was_done = self.src.done
                stepped = self.src.step() is not None
                changed = key != -1 or self.src.done != was_done
                if changed or not self.paused and (stepped or time.monotonic() - last >= 0.5):
                    last = time.monotonic()
                    self.draw()
                else:
                    time.sleep(0.005)
                continue
            elif self.paused:
                if key in (ord("n"), ord("N")) and not self.src.done:
                    self.src.step()
                    stepped = True
            elif not self.src.done:
                speed = SPEEDS[self.speed]
                due = 1 if speed == 0 else int((time.monotonic() - last) * speed / self.src.period)
                batch = 50 if speed == 0 else min(due, 200)
                for _ in range(batch):
                    if self.src.step() is None:
                        break
                    stepped = True
                if stepped:
                    last = time.monotonic()
            self.draw()
            time.sleep(0.03 if not stepped else 0.01)


    def type_prompt(self, key: int) -> None:
        """One key typed after `g`: Enter goes to the tick (or the time, with `s`), Esc gives up."""
        if key in (10, 13, curses.KEY_ENTER):
            text, self.prompt = self.prompt.strip(), None
            try:
                if text.endswith("s"):
                    self.src.seek(time_s=float(text[:-1]))
                elif text:
                    self.src.seek(tick=int(text))
            except ValueError:
                pass                           # not a tick or a time: stay where it is
        elif key == 27:
            self.prompt = None
        elif key in (curses.KEY_BACKSPACE, 127, 8):
            self.prompt = self.prompt[:-1]
        elif 0 <= key < 128 and chr(key) in "0123456789.s" and len(self.prompt) < 12:
            self.prompt += chr(key)


def _reading(value, top=True) -> str:
    """A reading, compact: distances as whole cm, a receiver as W1 / S1 (beam, landmark), - for
    none, frames that came through one receiver together joined by +."""
    if isinstance(value, list):
        return (" " if top else "+").join(_reading(v, False) for v in value) or "[]"
    if value is None:
        return "-"
    if isinstance(value, dict):
        return (str(value.get("beam", "?"))[:1].upper() + str(value.get("id", "?")))
    if isinstance(value, float):
        return f"{value:.0f}"
    return str(value)


def _initials(names) -> list[str]:
    """The shortest prefixes that tell a sensor's level names apart (danger near mid far: d n m f)."""
    for k in range(1, max(map(len, names), default=1) + 1):
        short = [n[:k] for n in names]
        if len(set(short)) == len(short):
            return short
    return list(names)


def _stop_reason(link, short=False) -> str | None:
    """Why the robot's run loop sent Stop without stepping, in words; None when it stepped."""
    if not link:
        return None
    if link.get("port_lost"):
        return "port lost" if short else "a port was lost"
    if "refused" in link:
        return "refused" if short else f"refused: {link['refused']}"
    if "error" in link:
        return "step failed" if short else f"step failed: {link['error']}"
    if link.get("watchdog"):
        age = link.get("frame_age_s")
        if age is None:
            return "no frame yet" if short else "watchdog: no sensor frame yet"
        return f"watchdog {age:.2f} s" if short else f"watchdog: last frame {age:.2f} s old"
    return None


def show(source, title: str) -> None:
    # follow the real terminal's size: not LINES/COLUMNS a parent exported (ncurses prefers them
    # to the window size, at start and on every resize), and take SIGWINCH even when a parent
    # left it ignored (ncurses only installs its handler over the default)
    import os
    import signal
    for name in ("LINES", "COLUMNS"):
        os.environ.pop(name, None)
    if hasattr(signal, "SIGWINCH"):
        signal.signal(signal.SIGWINCH, signal.SIG_DFL)
    curses.wrapper(lambda screen: View(screen, source, title).run())
