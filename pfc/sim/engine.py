"""The simulator: a world, the compiled controller, sensor models and locomotion, tick by tick.

The robot is driven by the compiled package itself (`compiled_controller`), the code that is
deployed, never by a second implementation of the method. All noise comes from one
`random.Random(seed)`: the same spec, world and seed give the same run, byte for byte.

The body comes from the spec (`body` and each sensor's `from`, baked into the package's
tables): the footprint, the track, the travel of one stride level, and where each sensor
sits, so rays start at the sensor and the body that moves is the one declared. The parts'
physics are `SimProfile`'s figures, each with its source.

Contact is quasi-static and frictionless: a step that would overlap a wall slides along it
(its part along the wall's normal is taken away), a pivot that would overlap one pushes the
body off it, and where neither frees the body (a corner) only the free part of the motion
happens. Every tick in which contact changed the commanded motion is a blocked tick.

Compiled by Cython at install, as geometry.py is (engine.pxd makes `Simulation` an extension
type); the `float` annotations of locals are for it. tests/test_compiled.py holds the compiled
and the interpreted simulator to the same traces, byte for byte.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import random
import sys
import tempfile
from dataclasses import dataclass

from ..runtime.tick import distance_levels
from .geometry import Grid, boxed_within, cast_rays, clearance, direction, footprint_hits, point_segment, tenths
from .world import World

MARGIN = 20.0      # cm the robot may move before the nearby walls are looked up again
WEDGED_S = 5.0     # blocked in every tick for this long: the robot is wedged and the run ends
TWOPI = 2.0 * math.pi   # random.py's own constant, for `gauss`
_sqrt, _log, _cos, _sin = math.sqrt, math.log, math.cos, math.sin
DEGREES = 180.0 / math.pi      # what math.degrees multiplies by
CACHED_PACKAGES = 256   # compiled specs kept in the cache, about 180 kB each: a tune makes one a candidate
METRIC_KEYS = ("reached_goal", "time_s", "ticks", "collisions", "path_length_cm", "min_clearance_cm",
               "reversals", "final_mode", "seed", "arbiter", "blocked_ticks", "outcome")
OUTCOMES = ("goal", "wedged", "timeout")


@dataclass(frozen=True)
class SimProfile:
    """The parts' physics. The body's own figures (footprint, track, travel per stride level,
    each sensor's mounting point) are the spec's, not these."""
    # Sharp GP2D02 datasheet (DESIGN.md sec. 7): an 8-bit count = a + b / (d + c) that falls
    # as the distance d (cm) grows: 190 at 10 cm, 107 at 30 cm, 75 at 80 cm. Nearer than the
    # range's minimum the count falls again, to `a` at contact (the datasheet's output curve
    # rises from nothing to its peak at 10 cm; modelled as a straight line), so a reading
    # nearer than 10 cm looks farther than it is, and one almost in contact looks far.
    count_curve: tuple[float, float, float] = (50.0, 2034.0, 4.5)
    distance_range: tuple[float, float] = (10.0, 80.0)   # GP2D02: for a sensor that declares no `range`
    distance_noise: float = 0.025      # GP2D02: "5 % accuracy over 10-80 cm", taken as 2 sigma, relative
    compass_noise_deg: float = 2.5     # RDCM-802: +-5 degrees accuracy, taken as 2 sigma
    receiver_fov_deg: float = 70.0     # CRVP1738 behind its hood: the angle a receiver sees (ours)
    frame_dropout: float = 0.05        # CRVP1738: a coded IR frame lost now and then (ours)
    # each side's travel in a period varies by this fraction (1 sigma): foot slip on a hard
    # floor (ours). The heading drifts by the difference of the two sides' slips over the
    # track, and a pivot by this fraction of its yaw.
    slip: float = 0.05


def compiled_controller(spec, sources, cache_dir: str | None = None):
    """The spec compiled into a real package (as `pfc compile` writes it) and imported."""
    from ..codegen import render, write_package

    import hashlib
    files = render(spec, sources, "pfc_sim")
    digest = hashlib.sha256(json.dumps(files, sort_keys=True).encode()).hexdigest()[:12]
    name = f"pfc_sim_{digest}"
    root = cache_dir or os.path.join(tempfile.gettempdir(), "pfc-sim-packages")
    folder = os.path.join(root, name)
    if os.path.isdir(folder):
        os.utime(folder)                  # used now: the last the cache would drop
    else:
        import fcntl
        os.makedirs(root, exist_ok=True)
        with open(os.path.join(root, ".lock"), "a") as lock:   # parallel runs compile the same spec
            fcntl.flock(lock, fcntl.LOCK_EX)
            if not os.path.isdir(folder):
                write_package(files, folder)
                _drop_least_used(root, CACHED_PACKAGES)
    if root not in sys.path:
        sys.path.insert(0, root)
    return importlib.import_module(name)


def _drop_least_used(root: str, keep: int):
    """Remove all but the `keep` most recently used packages of the cache (the caller holds its lock)."""
    import shutil
    names = [n for n in os.listdir(root) if n.startswith("pfc_sim_")]
    if len(names) <= keep:
        return
    names.sort(key=lambda n: os.stat(os.path.join(root, n)).st_mtime_ns)
    for n in names[:len(names) - keep]:
        shutil.rmtree(os.path.join(root, n), ignore_errors=True)


def footprint_of(tables) -> tuple[float, float]:
    """(width, length) of the package's body."""
    return tables.BODY[0], tables.BODY[1]


class Simulation:
    def __init__(self, package, world: World, seed: int = 0, arbiter: str | None = None,
                 profile: SimProfile = SimProfile(), mission: dict | None = None, record: list | None = None,
                 recorder=None):
        self.pkg = package
        self.t = t = package.tables
        self.world = world
        self.seed = seed
        self.rng = random.Random(seed)
        self._spare = None      # the second half of `gauss`'s last pair
        self._random = self.rng.random
        self.profile = profile
        mission = mission if mission is not None else world.mission or None
        self.controller = package.Controller(mission, arbiter)
        # a `pfc.coverage.Recorder` given: it sees every tick's readings and decision
        self.recorder = recorder
        if recorder is not None:
            recorder.begin(package, mission)
        self.arbiter = self.controller.arbiter
        self.grid = Grid(world.segments)
        self.x, self.y = float(world.start[0]), float(world.start[1])     # floats, as compiled
        self.heading = float(world.heading % 360)
        self.period = t.PERIOD_MS / 1000.0
        self.footprint = footprint_of(t)
        self.track, self.travel = t.BODY[2], t.BODY[3]
        self.reach = math.hypot(*self.footprint) / 2       # the body's half diagonal
        self.ticks = 0
        self.collisions = 0
        self.in_contact = False
        self.blocked = False          # contact changed this tick's motion
        self.blocked_ticks = 0
        self.blocked_run = 0          # blocked ticks in a row
        self.wedged = False
        self.wedged_after = max(1, round(WEDGED_S / self.period))
        self.path = 0.0
        self.min_clear = math.inf
        self.reversals = 0
        self.last_move = None          # compass bearing of the last translation
        self.decision = None
        self.trail = [(self.x, self.y)]
        # a list given: one (x, y, heading, mode, collided) per tick is appended, for a picture
        self.record = record
        self._ranges = [r or profile.distance_range for r in t.SENSOR_RANGES]
        self._landmarks = [(*lm.at, lm.wide_radius, lm.short_radius, lm.id) for lm in world.landmarks]
        self._command = {name: i for i, name in enumerate(t.COMMANDS)}
        mounts = [[direction(a) for a in angles] for angles in t.SENSOR_MOUNTS]
        origins = [given or [(0.0, 0.0)] * len(angles) for given, angles in zip(t.SENSOR_ORIGINS, t.SENSOR_MOUNTS)]
        # per distance sensor, per ray: its origin on the body and the sine and cosine of its mount
        self._rays = [[(bx, by, ms, mc) for (bx, by), (ms, mc) in zip(sensor_origins, sensor_mounts)]
                      for sensor_origins, sensor_mounts in zip(origins, mounts)]
        spread = max([math.hypot(*o) for each in origins for o in each] + [0.0])
        self._spread = spread
        # per sensor, in the spec's order, what a tick reads it with: a distance sensor's range
        # and rays, a compass's resolution, each receiver's mount and origin (None: the centre)
        self._plan = []
        for k, (name, kind, *_) in enumerate(t.SENSORS):
            if kind == "distance":
                table = (*self._ranges[k], self._rays[k])
            elif kind == "compass":
                table = t.SENSOR_RESOLUTIONS[k]
            else:
                given = t.SENSOR_ORIGINS[k]
                table = [(a, given[i] if given else None) for i, a in enumerate(t.SENSOR_MOUNTS[k])]
            self._plan.append((kind, name, table))
        # one look-up of nearby walls per tick serves the rays and the footprint (a step is < 30 cm)
        sight = max([r[1] for r in self._ranges] + [30]) + spread
        self._near = (self.x, self.y, None)
        self._near_radius = max(sight, self.reach) + 1 + 1.5 * MARGIN
        self._clearance(self.nearby())

    # ------------------------------------------------------------ noise
    def gauss(self, sigma: float) -> float:
        """A normal deviate of mean 0, as `random.Random.gauss(0, sigma)` draws it: the same
        Box-Muller pair from the same `random()` calls, its second half kept for the next call.
        Here so that the compiled simulator draws one without a call into random.py;
        tests/test_compiled.py holds the two to each other."""
        z: float
        if self._spare is None:
            draw = self._random
            x2pi: float = draw() * TWOPI
            g2rad: float = _sqrt(-2.0 * _log(1.0 - draw()))
            cos: float = _cos(x2pi)
            sin: float = _sin(x2pi)
            z = cos * g2rad
            self._spare = sin * g2rad
        else:
            z = self._spare
            self._spare = None
        return 0 + z * sigma

    # ------------------------------------------------------------ sensors
    def readings(self, near) -> dict:
        out = {}
        front = direction(self.heading)               # sin, cos of the heading, once per tick
        x: float = self.x
        y: float = self.y
        for kind, name, table in self._plan:
            if kind == "distance":
                lo, hi, rays = table
                distances = cast_rays(near, rays, hi + 1, x, y, front, self._spread)
                out[name] = self.distance_readings(distances, lo, hi)
            elif kind == "compass":
                h = (self.heading + self.gauss(self.profile.compass_noise_deg)) % 360
                out[name] = (round(h / table) * table) % 360 if table else round(h, 1)
            else:
                out[name] = self.receivers(table, front)
        return out

    def distance_reading(self, d: float, lo: float, hi: float) -> float:
        """What a GP2D02 at true distance d reports, in cm: beyond its range `hi + 1`."""
        return self.distance_readings((d,), lo, hi)[0]

    def distance_readings(self, distances, lo: float, hi: float) -> list[float]:
        """`distance_reading` of each true distance, in order (one call per sensor, not per ray)."""
        top: float = float(hi + 1)           # a float in Python as it is compiled
        noise: float = self.profile.distance_noise
        a: float
        b: float
        c: float
        a, b, c = self.profile.count_curve
        d: float
        above: float
        out = []
        for d in distances:
            if d > hi:
                out.append(top)
                continue
            if d < lo:
                # fold-back: the count above `a` falls in proportion from its value at `lo` to 0 at
                # contact, and the calibration reads that count as a distance beyond `lo`
                above = b / (lo + c) * d / lo
                if above <= 0 or b / above - c > hi:
                    out.append(top)
                    continue
                d = b / above - c
            d *= 1 + self.gauss(noise)
            out.append(tenths(min(max(d, 0.0), top)))
        return out

    def receivers(self, receivers, front):
        """Per receiver, given as (mount, origin on the body or None): None, or every landmark
        whose coded frame it received this period (one dict, or a list of them when it received
        several); the controller picks the leg's."""
        x0: float = self.x
        y0: float = self.y
        reach: float = self.reach
        lx: float
        ly: float
        wide: float
        short: float
        near = []
        for lm in self._landmarks:
            lx, ly, wide = lm[0], lm[1], lm[2]
            if math.hypot(lx - x0, ly - y0) <= wide + reach:
                near.append(lm)
        out = [None] * len(receivers)
        if not near:
            return out                      # out of every receiver's reach: the common case
        p, draw = self.profile, self._random
        half_fov: float = p.receiver_fov_deg / 2
        dropout: float = p.frame_dropout
        heading: float = self.heading
        fx: float
        fy: float
        fx, fy = front
        bx: float
        by: float
        x: float
        y: float
        a: float
        d: float
        off: float
        for lx, ly, wide, short, id_ in near:
            for i, (a, origin) in enumerate(receivers):
                if origin is not None:
                    bx, by = origin
                    x, y = x0 + fx * bx - fy * by, y0 + fy * bx + fx * by       # bx forward, by left
                else:
                    x, y = x0, y0
                d = math.hypot(lx - x, ly - y)
                if d > wide:
                    continue
                bearing: float = math.atan2(lx - x, ly - y)
                bearing *= DEGREES                            # `math.degrees`
                off = abs(((heading - bearing) % 360 - a + 180) % 360 - 180)
                if d <= short / 2:
                    beam = "short"                            # straight below: every receiver
                elif d <= short and off <= 90:
                    beam = "short"
                elif off <= half_fov:
                    beam = "wide"
                else:
                    continue
                if draw() >= dropout:                         # a whole coded frame came through
                    frame = {"beam": beam, "id": id_}
                    got = out[i]
                    if got is None:
                        out[i] = frame
                    elif type(got) is dict:
                        out[i] = [got, frame]
                    else:
                        got.append(frame)
        return out

    # ------------------------------------------------------------ locomotion
    def motion(self, command, strides):
        """The commanded pose after one period, and its travel (cm): None for a stop."""
        kind, way, yaw = self.t.GAITS[command]
        slip: float = self.profile.slip
        travel: float
        turn: float
        if kind == "crawl":
            left: float
            right: float
            left, right = strides
            sign: float = 1.0 if way == "forward" else -1.0
            dl: float = sign * self.travel * left * (1 + self.gauss(slip))
            dr: float = sign * self.travel * right * (1 + self.gauss(slip))
            travel = (dl + dr) / 2
            turn = (dr - dl) / self.track * DEGREES           # the longer side is the outside
        elif kind == "rotate":
            travel = 0.0
            turn = (yaw if way == "left" else -yaw) * (1 + self.gauss(slip))
        else:
            return None
        heading: float = (self.heading - turn) % 360          # counter-clockwise turn, compass clockwise
        dx: float
        dy: float
        dx, dy = direction(self.heading - turn / 2)           # along the chord of the arc
        return self.x + dx * travel, self.y + dy * travel, heading, travel

    def hits(self, near, x, y, heading) -> bool:
        w = self.world
        return footprint_hits(near, w.obstacles, x, y, heading, self.footprint, None, w.obstacle_boxes)

    def move(self, command, strides, near) -> None:
        target = self.motion(command, strides)
        self.blocked = False
        if target is None:
            return
        x: float
        y: float
        heading: float
        travel: float
        x, y, heading, travel = target
        if self.hits(near, x, y, heading):
            self.blocked = True
            self.min_clear = 0.0    # the motion would have touched: clearance reached nothing
            x, y, heading = self.resolve(near, x, y, heading)
            travel = math.copysign(math.hypot(x - self.x, y - self.y), travel)
        self.heading = heading
        if x != self.x or y != self.y:
            bearing: float = heading if travel > 0 else (heading + 180) % 360
            if self.last_move is not None:
                last: float = self.last_move
                if abs((bearing - last + 180) % 360 - 180) > 120:
                    self.reversals += 1
            self.last_move = bearing
            self.path += abs(travel)
            self.x, self.y = x, y
            self.trail.append((tenths(x), tenths(y)))

    def resolve(self, near, x1, y1, h1):
        """The pose contact leaves of a motion to (x1, y1, h1) that overlaps an obstacle."""
        x0, y0, h0 = self.x, self.y, self.heading
        # how far the motion can have carried the body into a wall: its translation plus the
        # sweep of the corners by its rotation
        turn = abs((h1 - h0 + 180) % 360 - 180)
        depth = math.hypot(x1 - x0, y1 - y0) + math.radians(turn) * self.reach + 0.01
        for nx, ny in self.normals(near, x0, y0, x1, y1, h1):
            if not self.hits(near, x1 + nx * depth, y1 + ny * depth, h1):
                lo, hi = 0.0, depth               # push out as little as frees the body
                for _ in range(10):
                    mid = (lo + hi) / 2
                    if self.hits(near, x1 + nx * mid, y1 + ny * mid, h1):
                        lo = mid
                    else:
                        hi = mid
                return x1 + nx * hi, y1 + ny * hi, h1
        # a corner, or walls on both sides: only the part of the motion that stays free
        dh = (h1 - h0 + 180) % 360 - 180
        lo, hi = 0.0, 1.0
        for _ in range(8):
            mid = (lo + hi) / 2
            if self.hits(near, x0 + (x1 - x0) * mid, y0 + (y1 - y0) * mid, (h0 + dh * mid) % 360):
                hi = mid
            else:
                lo = mid
        return x0 + (x1 - x0) * lo, y0 + (y1 - y0) * lo, (h0 + dh * lo) % 360

    def normals(self, near, x0, y0, x1, y1, h1):
        """Unit normals, pointing to the side the robot comes from, of the walls the pose
        (x1, y1, h1) overlaps, nearest first, then their sum (two walls meeting)."""
        found = []
        for s in near:
            if point_segment(x1, y1, *s) > self.reach or clearance([s], x1, y1, h1, self.footprint) > 0:
                continue
            ex, ey = s[2] - s[0], s[3] - s[1]
            length = math.hypot(ex, ey)
            if length == 0:
                continue
            nx, ny = -ey / length, ex / length
            if (x0 - s[0]) * nx + (y0 - s[1]) * ny < 0:
                nx, ny = -nx, -ny
            found.append((point_segment(x0, y0, *s), (nx, ny)))
        found.sort()
        out = [n for _, n in found]
        if len(out) > 1:
            sx, sy = sum(n[0] for n in out), sum(n[1] for n in out)
            if math.hypot(sx, sy) > 1e-9:
                out.append((sx / math.hypot(sx, sy), sy / math.hypot(sx, sy)))
        return out

    # ------------------------------------------------------------ one tick
    def nearby(self):
        """Walls within sight, looked up again only once the robot has moved `MARGIN` cm."""
        cx: float
        cy: float
        cx, cy, found = self._near
        if found is None or abs(self.x - cx) > MARGIN or abs(self.y - cy) > MARGIN:
            found = self.grid.near(self.x, self.y, self._near_radius)
            self._near = (self.x, self.y, found)
        return found

    def step(self):
        near = self.nearby()
        readings = self.readings(near)
        d = self.controller.step(readings)
        if self.recorder is not None:
            self.recorder.tick(readings, d)
        self.decision = d
        # the command walks on the strides it has just set
        x0: float = self.x
        y0: float = self.y
        h0: float = self.heading
        self.move(self._command[d.behavior], tuple(self.controller.strides), near)
        self.ticks += 1
        collisions = self.collisions
        self.contact(near)
        if x0 != self.x or y0 != self.y or h0 != self.heading:        # the pose changed
            self._clearance(near)
        if self.record is not None:
            self.record.append((tenths(self.x), tenths(self.y), tenths(self.heading), d.mode,
                                self.collisions > collisions))
        return readings, d

    def contact(self, near):
        """Count collisions (onsets of contact), blocked ticks, and a wedged robot."""
        if self.blocked:
            self.blocked_ticks += 1
            self.blocked_run += 1
            if not self.in_contact:
                self.collisions += 1
            self.in_contact = True
            self.wedged = self.blocked_run >= self.wedged_after
            return
        self.blocked_run = 0
        if self.in_contact:
            # contact ends once the body is clear of everything by a margin (0.5 cm)
            w, length = self.footprint
            self.in_contact = footprint_hits(near, self.world.obstacles, self.x, self.y, self.heading,
                                             (w + 1.0, length + 1.0), None, self.world.obstacle_boxes)

    def _clearance(self, near):
        if self.min_clear <= 0:
            return                  # it touched something already: the minimum cannot fall further
        # only walls whose distance from the centre, less the footprint's half diagonal, is
        # below the minimum so far can lower it; usually there are none, or one
        # a wall whose bounding box is already farther than the minimum cannot lower it
        x: float = self.x
        y: float = self.y
        x0: float
        y0: float
        x1: float
        y1: float
        close = []
        for s in boxed_within(near, x, y, self.min_clear + self.reach):
            x0, y0, x1, y1 = s
            if point_segment(x, y, x0, y0, x1, y1) - self.reach < self.min_clear:
                close.append(s)
        if close:
            self.min_clear = min(self.min_clear, clearance(close, self.x, self.y, self.heading, self.footprint))

    @property
    def done(self) -> bool:
        return self.controller.complete or self.wedged

    @property
    def outcome(self) -> str:
        return "goal" if self.controller.complete else "wedged" if self.wedged else "timeout"

    def metrics(self) -> dict:
        return {"reached_goal": bool(self.controller.complete), "time_s": round(self.ticks * self.period, 3),
                "ticks": self.ticks, "collisions": self.collisions, "path_length_cm": round(self.path, 1),
                "min_clearance_cm": round(self.min_clear, 1) if math.isfinite(self.min_clear) else None,
                "reversals": self.reversals, "final_mode": self.decision.mode if self.decision else
                self.t.MODES[self.t.INITIAL_MODE], "seed": self.seed, "arbiter": self.arbiter,
                "blocked_ticks": self.blocked_ticks, "outcome": self.outcome}

    def trace_line(self, readings, decision: dict | None, tick: int | None = None, period: float | None = None,
                   behavior: str | None = None) -> str:
        """One tick of a trace (`pfc.sim.trace` reads it back). `tick`, `period` and `behavior`
        are for `pfc emulate --run`: its ticks and period are the emulator's (the hardware
        profile's), and its package may send Stop without a decision (`decision` None)."""
        tick = self.ticks if tick is None else tick
        line = {"tick": tick, "time_s": round(tick * (period or self.period), 3),
                "x": round(self.x, 2), "y": round(self.y, 2), "heading": round(self.heading, 2),
                "readings": readings, "decision": decision, "collisions": self.collisions,
                "blocked_ticks": self.blocked_ticks}
        if behavior is not None:
            line["behavior"] = behavior
        return json.dumps(line, sort_keys=True)


def trace_header(sim: Simulation) -> str:
    """The first line of a trace: enough for `pfc replay` to draw the run without its files."""
    from .world import world_to_dict
    return json.dumps({"pfc_trace": 1, "robot": sim.t.ROBOT, "seed": sim.seed, "arbiter": sim.arbiter,
                       "period_s": sim.period, "footprint": list(sim.footprint),
                       "directions": list(sim.t.DIRECTIONS), "levels": distance_levels(sim.t),
                       "world": world_to_dict(sim.world)}, sort_keys=True)


def run(package, world: World, seed: int = 0, arbiter: str | None = None, max_time: float = 600.0,
        trace=None, profile: SimProfile = SimProfile(), record: list | None = None,
        recorder=None) -> tuple[dict, list]:
    """Run headless until the mission completes, the robot is wedged, or `max_time` simulated
    seconds pass. `record`, `recorder`: see `Simulation`."""
    sim = Simulation(package, world, seed, arbiter, profile, record=record, recorder=recorder)
    limit = int(max_time / sim.period)
    if trace is not None:
        trace.write(trace_header(sim) + "\n")
    while sim.ticks < limit and not sim.done:
        readings, d = sim.step()
        if trace is not None:
            trace.write(sim.trace_line(readings, d.to_dict()) + "\n")
    return sim.metrics(), sim.trail
