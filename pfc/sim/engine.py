"""The simulator: a world, the compiled controller, sensor models and locomotion, tick by tick.

The robot is driven by the compiled package itself (`compiled_controller`), the code that is
deployed, never by a second implementation of the method. All noise comes from one
`random.Random(seed)`: the same spec, world and seed give the same run, byte for byte.

Sensor and gait figures are the defaults of `SimProfile`, from the parts' public datasheets
(DESIGN.md section 7) where they exist and our own choice where they do not.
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

from .geometry import Grid, cast_all, clearance, direction, footprint_hits, point_segment
from .world import FOOTPRINT, World

MARGIN = 20.0      # cm the robot may move before the nearby walls are looked up again
METRIC_KEYS = ("reached_goal", "time_s", "ticks", "collisions", "path_length_cm", "min_clearance_cm",
               "reversals", "final_mode", "seed", "arbiter")


@dataclass(frozen=True)
class SimProfile:
    distance_range: tuple[float, float] = (10.0, 80.0)   # GP2D02: about 10-80 cm
    distance_noise_cm: float = 1.0
    compass_noise_deg: float = 2.0                       # RDCM-802: +-5 deg accuracy (sigma ours)
    receiver_fov_deg: float = 70.0                       # each CRVP1738's field of view (ours)
    frame_dropout: float = 0.05                          # IR frames lost now and then (ours)
    stride_cm: float = 0.5                               # forward travel per stride level per cycle (ours)
    turn_deg: float = 2.5                                # yaw per level of stride difference per cycle (ours)
    slip: float = 0.05                                   # relative noise on each step's travel (ours)
    yaw_noise_deg: float = 1.0
    footprint: tuple[float, float] = FOOTPRINT


def compiled_controller(spec, sources, cache_dir: str | None = None):
    """The spec compiled into a real package (as `pfc compile` writes it) and imported."""
    from ..codegen import render, write_package

    import hashlib
    files = render(spec, sources, "pfc_sim")
    digest = hashlib.sha256(json.dumps(files, sort_keys=True).encode()).hexdigest()[:12]
    name = f"pfc_sim_{digest}"
    root = cache_dir or os.path.join(tempfile.gettempdir(), "pfc-sim-packages")
    folder = os.path.join(root, name)
    if not os.path.isdir(folder):
        os.makedirs(root, exist_ok=True)
        write_package(files, folder)
    if root not in sys.path:
        sys.path.insert(0, root)
    return importlib.import_module(name)


class Simulation:
    def __init__(self, package, world: World, seed: int = 0, arbiter: str | None = None,
                 profile: SimProfile = SimProfile(), mission: dict | None = None):
        self.pkg = package
        self.t = package.tables
        self.world = world
        self.seed = seed
        self.rng = random.Random(seed)
        self.profile = profile
        self.controller = package.Controller(mission if mission is not None else world.mission or None, arbiter)
        self.arbiter = self.controller.arbiter
        self.grid = Grid(world.segments)
        self.x, self.y = world.start
        self.heading = world.heading % 360
        self.period = self.t.PERIOD_MS / 1000.0
        self.ticks = 0
        self.collisions = 0
        self.touching = False
        self.path = 0.0
        self.min_clear = math.inf
        self.reversals = 0
        self.last_move = None          # compass bearing of the last translation
        self.decision = None
        self.trail = [(self.x, self.y)]
        # one look-up of nearby walls per tick serves the rays and the footprint (a step is < 30 cm)
        self.sight = max([r[1] for r in self.t.SENSOR_RANGES if r] + [profile.distance_range[1], 30])
        self._ranges = [r or profile.distance_range for r in self.t.SENSOR_RANGES]
        self._command = {name: i for i, name in enumerate(self.t.COMMANDS)}
        self._mounts = [[direction(a) for a in mounts] for mounts in self.t.SENSOR_MOUNTS]
        self._near = (self.x, self.y, None)
        self._near_radius = self.sight + 1 + 1.5 * MARGIN
        self._clearance(self.nearby())

    # ------------------------------------------------------------ sensors
    def readings(self, near) -> dict:
        t, p, rng = self.t, self.profile, self.rng
        out = {}
        hs, hc = direction(self.heading)          # sin, cos of the heading, once per tick
        for k, (name, kind, count, _, _) in enumerate(t.SENSORS):
            if kind == "distance":
                lo, hi = self._ranges[k]
                # each ray's compass bearing is heading - mount: the angle-difference formulas
                rays = [(hs * mc - hc * ms, hc * mc + hs * ms) for ms, mc in self._mounts[k]]
                values = []
                for d in cast_all(near, self.x, self.y, rays, hi + 1):
                    if d <= hi:
                        d += rng.gauss(0, p.distance_noise_cm)
                    if d < lo:
                        d = hi + 1          # nearer than its minimum the GP2D02 folds back: far
                    values.append(round(d, 1))
                out[name] = values
            elif kind == "compass":
                h = (self.heading + rng.gauss(0, p.compass_noise_deg)) % 360
                step = t.SENSOR_RESOLUTIONS[k]
                out[name] = (round(h / step) * step) % 360 if step else round(h, 1)
            else:
                out[name] = self.receivers(t.SENSOR_MOUNTS[k])
        return out

    def receivers(self, mounts):
        p, rng = self.profile, self.rng
        seen = [None] * len(mounts)
        best = None
        for lm in self.world.landmarks:
            d = math.hypot(lm.at[0] - self.x, lm.at[1] - self.y)
            if d <= lm.wide_radius and (best is None or d < best[0]):
                best = (d, lm)
        if best is None:
            return seen
        d, lm = best
        bearing = math.degrees(math.atan2(lm.at[0] - self.x, lm.at[1] - self.y))
        rel = (self.heading - bearing) % 360                  # counter-clockwise from the front
        for i, a in enumerate(mounts):
            off = abs((rel - a + 180) % 360 - 180)
            if d <= lm.short_radius / 2:
                beam = "short"                                # straight below: every receiver
            elif d <= lm.short_radius and off <= 90:
                beam = "short"
            elif off <= p.receiver_fov_deg / 2:
                beam = "wide"
            else:
                continue
            if rng.random() >= p.frame_dropout:               # a whole coded frame came through
                seen[i] = {"beam": beam, "id": lm.id}
        return seen

    # ------------------------------------------------------------ locomotion
    def move(self, command: int, strides, near) -> None:
        t, p, rng = self.t, self.profile, self.rng
        kind, way, yaw = t.GAITS[command]
        left, right = strides
        if kind == "rotate":
            turn, travel = (yaw if way == "left" else -yaw), 0.0
        elif kind == "crawl":
            travel = p.stride_cm * (left + right) / 2 * (1 if way == "forward" else -1)
            turn = p.turn_deg * (right - left)                # the shorter side is the inside
        else:
            return
        turn += rng.gauss(0, p.yaw_noise_deg)
        travel *= 1 + rng.gauss(0, p.slip)
        heading = (self.heading - turn) % 360                 # counter-clockwise turn, compass clockwise
        dx, dy = direction(heading)
        x, y = self.x + dx * travel, self.y + dy * travel
        w = self.world
        if footprint_hits(near, w.obstacles, x, y, heading, p.footprint, (dx, dy), w.obstacle_boxes):
            # walls stop the robot, it never passes one; it may still turn where it stands
            if not self.touching:
                self.collisions += 1
            self.touching = True
            self.min_clear = 0.0    # the step would have touched: clearance reached nothing
            if not footprint_hits(near, w.obstacles, self.x, self.y, heading, p.footprint, (dx, dy), w.obstacle_boxes):
                self.heading = heading
            return
        self.touching = False
        self.heading = heading
        if travel:
            bearing = heading if travel > 0 else (heading + 180) % 360
            if self.last_move is not None and abs((bearing - self.last_move + 180) % 360 - 180) > 120:
                self.reversals += 1
            self.last_move = bearing
            self.path += abs(travel)
            self.x, self.y = x, y
            self.trail.append((round(x, 1), round(y, 1)))

    # ------------------------------------------------------------ one tick
    def nearby(self):
        """Walls within sight, looked up again only once the robot has moved `MARGIN` cm."""
        cx, cy, found = self._near
        if found is None or abs(self.x - cx) > MARGIN or abs(self.y - cy) > MARGIN:
            found = self.grid.near(self.x, self.y, self._near_radius)
            self._near = (self.x, self.y, found)
        return found

    def step(self):
        near = self.nearby()
        readings = self.readings(near)
        d = self.controller.step(readings)
        self.decision = d
        # the command walks on the strides it has just set
        pose = (self.x, self.y, self.heading)
        self.move(self._command[d.behavior], tuple(self.controller.strides), near)
        self.ticks += 1
        if pose != (self.x, self.y, self.heading):
            self._clearance(near)
        return readings, d

    def _clearance(self, near):
        if self.min_clear <= 0:
            return                  # it touched something already: the minimum cannot fall further
        # only walls whose distance from the centre, less the footprint's half diagonal, is
        # below the minimum so far can lower it; usually there are none, or one
        reach = math.hypot(*self.profile.footprint) / 2
        close = [s for s in near if point_segment(self.x, self.y, *s) - reach < self.min_clear]
        if close:
            self.min_clear = min(self.min_clear, clearance(close, self.x, self.y, self.heading, self.profile.footprint))

    @property
    def done(self) -> bool:
        return self.controller.complete

    def metrics(self) -> dict:
        return {"reached_goal": bool(self.controller.complete), "time_s": round(self.ticks * self.period, 3),
                "ticks": self.ticks, "collisions": self.collisions, "path_length_cm": round(self.path, 1),
                "min_clearance_cm": round(self.min_clear, 1) if math.isfinite(self.min_clear) else None,
                "reversals": self.reversals, "final_mode": self.decision.mode if self.decision else
                self.t.MODES[self.t.INITIAL_MODE], "seed": self.seed, "arbiter": self.arbiter}

    def trace_line(self, readings, d) -> str:
        return json.dumps({"tick": self.ticks, "time_s": round(self.ticks * self.period, 3),
                           "x": round(self.x, 2), "y": round(self.y, 2), "heading": round(self.heading, 2),
                           "readings": readings, "decision": d.to_dict(), "collisions": self.collisions},
                          sort_keys=True)


def trace_header(sim: Simulation) -> str:
    """The first line of a trace: enough for `pfc replay` to draw the run without its files."""
    from .world import world_to_dict
    return json.dumps({"pfc_trace": 1, "robot": sim.t.ROBOT, "seed": sim.seed, "arbiter": sim.arbiter,
                       "period_s": sim.period, "world": world_to_dict(sim.world)}, sort_keys=True)


def run(package, world: World, seed: int = 0, arbiter: str | None = None, max_time: float = 300.0,
        trace=None, profile: SimProfile = SimProfile()) -> tuple[dict, list]:
    """Run headless until the mission completes or `max_time` simulated seconds pass."""
    sim = Simulation(package, world, seed, arbiter, profile)
    limit = int(max_time / sim.period)
    if trace is not None:
        trace.write(trace_header(sim) + "\n")
    while sim.ticks < limit and not sim.done:
        readings, d = sim.step()
        if trace is not None:
            trace.write(sim.trace_line(readings, d) + "\n")
    return sim.metrics(), sim.trail
