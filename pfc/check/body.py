"""The body check: do the sensors that guard a direction see what the body would hit walking it?

`assert never selects each dist <= near` is proved over sensor levels: a direction guarded
by an element that reads `near` or closer is never chosen. That keeps the robot out of
collisions only if, whenever the body is about to touch something, an element that forbids
the chosen direction does read so. This check asks exactly that, geometrically.

**What forbids a direction.** Only what is proved: `never selects each S CMP L` (each element
of S forbids the directions it guards while it reads CMP L) and `selects D only when G` where
G is `no S CMP L`, `all S CMP L`, `S[i] CMP L`, or an `and` of those (the elements named
forbid D while G's part about them fails).

**The path.** For every direction, every stride pair the robot can be in (those the table's
commands reach from the start) and the command Table 1 gives them, one control period of the
motion (the spec's `body`: footprint, track, travel per stride level; the command's gait and
stride effects) moves each point of the outline outwards by some depth: that band is where
an obstacle is hit within the period unless the direction is forbidden now.

**The probes.** Where the body walks into the band (the leading edge of a crawl), a box
`PROBE_CM` on a side is put with its corner at points of the band (every `GRID_CM` along the
outline, at half and at the full depth), turned from one face parallel to the outline to 45
degrees. Where only turning sweeps the band (the sides of a turning walk, the corners of a
pivot: slivers about a centimetre thin), a straight face (a wall, a box's side) is put through
those points, from parallel to the outline to `WALL_TURN` degrees off it; a box corner poking
into such a sliver between two narrow beams is not looked for, since no few narrow beams
could see it. Each element's ray is cast from its mounting point (`from`) at its angle (`at`);
a probe is seen when the first thing the ray meets is the probe, at a distance inside the
sensor's `range` (nearer than its minimum a GP2D02 folds back: untrusted) that reads a
forbidding level. Probes no forbidding element sees are blind spots; neighbouring ones along
one side of the body make a zone, reported with its geometry and a way to close it.

It is kinematic: no sensor noise, no slip. It answers for obstacles at least `PROBE_CM`
across: narrower ones (a chair leg) can pass between narrow beams whatever the layout.
"""

from __future__ import annotations

import math

from .. import model as m
from ..codegen.lower import Lowered
from ..diagnostics import WARNING, Diagnostic
from ..runtime.pf import strides_after

PROBE_CM = 20.0                      # the probes' size: the smallest obstacle the check answers for
GRID_CM = 0.5                        # spacing of the probe points along the outline
CORNER_TURNS = (-45.0, -22.5, 0.0, 22.5, 45.0)   # a box corner's bisector off the outline's normal
WALL_TURN = 30.0                     # a face through a sliver, at most this far off the outline
WALL_TURNS = tuple(WALL_TURN * k / 2 for k in (-2, -1, 0, 1, 2))


# ---------------------------------------------------------------- the path

def reachable_strides(low: Lowered) -> list[tuple[int, int]]:
    """The stride pairs the robot can be in at a decision: those the table's commands reach
    from the start, whatever direction is chosen each tick (Stop changes nothing)."""
    span = low.stride_hi - low.stride_lo
    seen, frontier = {tuple(low.stride_start)}, [tuple(low.stride_start)]
    while frontier:
        pair = frontier.pop()
        cls = low.class_of_diff[pair[0] - pair[1] + span]
        for command in {row[cls] for row in low.decide}:
            nxt = tuple(strides_after(pair, low.effects[command], low.stride_lo, low.stride_hi))
            if nxt not in seen:
                seen.add(nxt)
                frontier.append(nxt)
    return sorted(seen)


def motions(low: Lowered, d: int) -> list[tuple[float, float]]:
    """The distinct (forward travel cm, turn radians counter-clockwise) of one period walking
    towards direction d, from every stride pair the robot can be in (a command walks on the
    strides it has just set)."""
    width, length, track, travel = low.body
    span = low.stride_hi - low.stride_lo
    found = set()
    for left, right in reachable_strides(low):
        command = low.decide[d][low.class_of_diff[left - right + span]]
        strides = strides_after((left, right), low.effects[command], low.stride_lo, low.stride_hi)
        kind, way, yaw = low.gaits[command]
        if kind == "crawl":
            sign = 1 if way == "forward" else -1
            found.add((sign * travel * (strides[0] + strides[1]) / 2,
                       sign * travel * (strides[1] - strides[0]) / track))
        elif kind == "rotate":
            found.add((0.0, math.radians(yaw if way == "left" else -yaw)))
    return sorted(found)


def outline(low: Lowered):
    """Points along the footprint's outline: (side, position along it, point, outward normal).
    Body coordinates: x forward, y to the left of the centre."""
    width, length = low.body[0], low.body[1]
    hw, hl = width / 2, length / 2
    out = []
    for side, (nx, ny), half, extent in (("front", (1.0, 0.0), hl, hw), ("left", (0.0, 1.0), hw, hl),
                                         ("rear", (-1.0, 0.0), hl, hw), ("right", (0.0, -1.0), hw, hl)):
        n = max(1, round(2 * extent / GRID_CM))
        for i in range(n + 1):
            along = -extent + 2 * extent * i / n     # y on the front and rear, x on the sides
            p = (nx * half, along) if nx else (along, ny * half)
            out.append((side, along, p, (nx, ny)))
    return out


def displacement(p, v: float, w: float, t: float = 1.0):
    """How far the body point p moves in time t (of one period) of the arc (v forward, w turn):
    the centre moves along the chord, at half the turn."""
    a = w * t
    c, s = math.cos(a), math.sin(a)
    tx, ty = v * t * math.cos(a / 2), v * t * math.sin(a / 2)
    return c * p[0] - s * p[1] + tx - p[0], s * p[0] + c * p[1] + ty - p[1]


def depths(p, n, moves) -> tuple[float, float]:
    """(how far the body walks into the band at p, how far it goes out there at all), along n."""
    walked = swept = 0.0
    for v, w in moves:
        for t in (0.5, 1.0):
            dx, dy = displacement(p, v, w, t)
            out = dx * n[0] + dy * n[1]
            swept = max(swept, out)
            if v * n[0] > 0:                 # the crawl's own travel carries this point outwards
                walked = max(walked, out)
    return walked, swept


# ---------------------------------------------------------------- probes and rays

def corner_probe(apex, n, turn: float):
    """A PROBE_CM box with its corner at apex, its bisector `turn` degrees off the normal n."""
    a = math.atan2(n[1], n[0]) + math.radians(turn)
    u1 = (math.cos(a + math.pi / 4), math.sin(a + math.pi / 4))
    u2 = (math.cos(a - math.pi / 4), math.sin(a - math.pi / 4))
    s = PROBE_CM
    pts = [apex, (apex[0] + s * u1[0], apex[1] + s * u1[1]),
           (apex[0] + s * (u1[0] + u2[0]), apex[1] + s * (u1[1] + u2[1])), (apex[0] + s * u2[0], apex[1] + s * u2[1])]
    return list(zip(pts, pts[1:] + pts[:1]))


def wall_probe(point, n, turn: float, body):
    """A straight face PROBE_CM either side of point, `turn` degrees off the outline's direction,
    or None when it would cut the body."""
    a = math.atan2(n[1], n[0]) + math.pi / 2 + math.radians(turn)
    ux, uy = math.cos(a), math.sin(a)
    s = PROBE_CM
    seg = ((point[0] - s * ux, point[1] - s * uy), (point[0] + s * ux, point[1] + s * uy))
    hl, hw = body[1] / 2, body[0] / 2
    if _segment_meets_box(seg, hl, hw):
        return None
    return [seg]


def _segment_meets_box(seg, hl, hw) -> bool:
    (x0, y0), (x1, y1) = seg
    t0, t1 = 0.0, 1.0
    dx, dy = x1 - x0, y1 - y0
    for p, q in ((-dx, x0 + hl), (dx, hl - x0), (-dy, y0 + hw), (dy, hw - y0)):
        if p == 0:
            if q < 0:
                return False
        else:
            r = q / p
            if p < 0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
            if t0 > t1:
                return False
    return True


def _first_hit(ox, oy, dx, dy, segments) -> float:
    best = math.inf
    for (x0, y0), (x1, y1) in segments:
        ex, ey = x1 - x0, y1 - y0
        denom = dx * ey - dy * ex
        if denom == 0:
            continue
        qx, qy = x0 - ox, y0 - oy
        t = (qx * ey - qy * ex) / denom
        u = (qx * dy - qy * dx) / denom
        if 0 <= t < best and 0 <= u <= 1:
            best = t
    return best


class Element:
    """One distance element: where its ray starts and goes, and for each direction it forbids,
    the distances at which it does (from the proved properties)."""

    def __init__(self, sensor: str, index: int, origin, angle: float, guards=()):
        self.sensor, self.index = sensor, index
        self.guards = tuple(guards)         # the directions the spec has it guard
        self.origin = origin
        self.angle = angle
        self.ray = (math.cos(math.radians(angle)), math.sin(math.radians(angle)))
        self.windows: dict[int, list[tuple[float, float]]] = {}

    def distance(self, probe) -> float:
        return _first_hit(self.origin[0], self.origin[1], self.ray[0], self.ray[1], probe)

    def sees(self, probe, d: int) -> bool:
        return self.within(probe, self.windows.get(d, ()))

    def within(self, probe, windows) -> bool:
        """Whether the ray meets the probe at a distance inside one of `windows`."""
        t = self.distance(probe)
        return any(lo <= t < hi for lo, hi in windows)

    def label(self) -> str:
        return f"{self.sensor}[{self.index}]"


# ---------------------------------------------------------------- what the properties forbid

_NEGATE = {"==": "!=", "!=": "==", "<=": ">", ">": "<=", ">=": "<", "<": ">="}


def _windows(sensor: dict, levels: set) -> list[tuple[float, float]]:
    """The distances whose reading falls in one of `levels`, inside the sensor's range."""
    cuts = [-math.inf] + list(sensor["thresholds"]) + [math.inf]
    lo_range, hi_range = sensor["range"] if sensor["range"] else (0, math.inf)
    out = []
    for j in sorted(levels):
        lo, hi = max(cuts[j], lo_range), min(cuts[j + 1], hi_range + 1e-9)
        if lo < hi:
            out.append((lo, hi))
    return out


def forbidders(g: m.Guard):
    """The atoms (selection, op, level) any one of which, true, makes guard g false; None when
    g is not a conjunction of `no`, `all` and single-element comparisons."""
    if isinstance(g, m.And):
        out = []
        for x in g.operands:
            part = forbidders(x)
            if part is None:
                return None
            out += part
        return out
    if isinstance(g, m.Quantified) and g.quantifier == "no":
        return [(g.select, g.op, g.level)]
    if isinstance(g, m.Quantified) and g.quantifier == "all":
        return [(g.select, _NEGATE[g.op], g.level)]
    if isinstance(g, m.Compare):
        return [(g.select, _NEGATE[g.op], g.level)]
    if isinstance(g, m.Not) and isinstance(g.operand, (m.Quantified, m.Compare)) and \
            getattr(g.operand, "quantifier", "any") == "any":
        return [(g.operand.select, g.operand.op, g.operand.level)]
    return None


def elements(spec: m.Spec, low: Lowered) -> dict[str, list[Element]]:
    """Every distance element, with the windows in which the spec's properties have it forbid
    each direction; an empty dict when no property forbids anything by distance."""
    names = [s["name"] for s in low.sensors]
    out = {s["name"]: [Element(s["name"], e, (s["origins"] or [(0.0, 0.0)] * s["count"])[e], s["mounts"][e],
                               s["guards"][e]) for e in range(s["count"])]
           for s in low.sensors if s["kind"] == "distance"}
    used = False
    for prop in spec.properties:
        if isinstance(prop, m.NeverSelects) and prop.each is not None:
            atoms, dirs = [(prop.each.select, prop.each.op, prop.each.level)], None
        elif isinstance(prop, m.SelectsOnlyWhen):
            atoms, dirs = forbidders(prop.guard), [low.directions.index(d) for d in prop.directions]
            if atoms is None:
                continue
        else:
            continue
        for select, op, level in atoms:
            sensor = spec.resolve(select)
            if sensor is None or sensor.kind != "distance":
                continue
            s = low.sensors[names.index(sensor.name)]
            target = list(s["levels"]).index(level)
            window = _windows(s, {j for j in range(len(s["levels"])) if m.COMPARE[op](j, target)})
            guards = spec.guards_of(select)
            for e in spec.elements(select):
                el = out[sensor.name][e]
                for d in (dirs if dirs is not None else [low.directions.index(x) for x in guards[e]]):
                    el.windows.setdefault(d, []).extend(window)
                    used = True
    return out if used else {}


# ---------------------------------------------------------------- blind zones

def blind_spots(low: Lowered, d: int, guards: list[Element]):
    """Outline points whose probes in direction d's path no element in `guards` sees:
    (side, position along it, depth, the probes it misses)."""
    moves = motions(low, d)
    spots = []
    for side, along, p, n in outline(low):
        walked, swept = depths(p, n, moves)
        if swept <= 1e-6:
            continue
        hidden = []
        for depth, corners in ((walked, True), (swept, False)):
            if depth <= 1e-6 or (not corners and swept <= walked + 1e-6):
                continue
            for s in sorted({depth / 2, depth}):
                at = (p[0] + n[0] * s, p[1] + n[1] * s)
                probes = [corner_probe(at, n, a) for a in CORNER_TURNS] if corners else \
                    [x for x in (wall_probe(at, n, a, low.body) for a in WALL_TURNS) if x is not None]
                hidden += [x for x in probes if not any(e.sees(x, d) for e in guards)]
            if hidden:
                break
        if hidden:
            spots.append((side, along, swept, hidden))
    return spots


def zones(spots):
    """Runs of neighbouring blind points along one side: (side, from, to, depth, probes)."""
    out = []
    for side, along, depth, hidden in spots:
        last = out[-1] if out else None
        if last and last[0] == side and along - last[2] <= GRID_CM * 1.5:
            out[-1] = (side, last[1], along, max(last[3], depth), last[4] + hidden)
        else:
            out.append((side, along, along, depth, list(hidden)))
    return out


def describe(side: str, a: float, b: float, depth: float, body) -> str:
    width, length = body[0], body[1]
    if side in ("front", "rear"):
        where = f"{'ahead of the front' if side == 'front' else 'behind the rear'} edge (x {'+' if side == 'front' else '-'}" \
                f"{length / 2:g}), y {a:+.1f} .. {b:+.1f} cm"
    else:
        where = f"beside the {side} side (y {'+' if side == 'left' else '-'}{width / 2:g}), x {a:+.1f} .. {b:+.1f} cm"
    return f"{where}, up to {depth:.2f} cm out"


def suggestion(zone, elems: list[Element], d: int, low: Lowered) -> str:
    """An element that already sees every probe of the zone at a distance at which it forbids
    some direction, and could forbid d too; else where to mount one."""
    side, a, b, depth, probes = zone
    name = low.directions[d]
    for e in elems:
        windows = [w for d2, ws in e.windows.items() if d2 != d for w in ws]
        if d in e.windows or not windows:
            continue
        if all(e.within(x, windows) for x in probes):
            guards = "+".join(low.directions[g] for g in e.guards)
            return f"{e.label()} (at {e.angle:g} degrees) sees it: let it guard {name} too (`{guards}+{name}`)"
    lo_range = min((s["range"][0] for s in low.sensors if s["kind"] == "distance" and s["range"]), default=0)
    width, length = low.body[0], low.body[1]
    mid, back = (a + b) / 2, lo_range + 1
    angle = {"front": 0, "left": 90, "rear": 180, "right": -90}[side]
    across = length if side in ("front", "rear") else width     # the body, measured along the look
    inside = min(back, across)                                  # no further back than the opposite edge
    at = (across / 2 - inside) * (1 if side in ("front", "left") else -1)
    point = (at, mid) if side in ("front", "rear") else (mid, at)
    why = "so that its range starts before it" if inside == back else \
        f"as far back as the body allows: its range starts {lo_range:g} cm out, more than the body's {across:g} cm"
    return (f"no element sees it: mount one that forbids {name} at ({point[0]:g}, {point[1]:g}) "
            f"looking {angle:g} degrees, {inside:g} cm inside the edge, {why}")


def check(spec: m.Spec, low: Lowered) -> list[Diagnostic]:
    """One warning per direction whose path holds an obstacle no forbidding element sees."""
    by_sensor = elements(spec, low)
    if not by_sensor:
        return []
    elems = [e for group in by_sensor.values() for e in group]
    where = next((s.guards_span or s.span for s in spec.sensors if s.name in by_sensor), None)
    out = []
    for d, name in enumerate(low.directions):
        guards = [e for e in elems if d in e.windows]
        found = zones(blind_spots(low, d, guards))
        if not found:
            continue
        notes = []
        for z in found:
            notes.append(f"blind: {describe(z[0], z[1], z[2], z[3], low.body)}")
            notes.append("  to close it: " + suggestion(z, elems, d, low))
        seen_by = ", ".join(e.label() for e in guards) or "no element"
        out.append(Diagnostic(
            WARNING, f"direction {name}: the body can hit an obstacle within one period that no element "
                     f"forbidding {name} sees ({seen_by} forbid it)",
            where, "the collision properties are proved over sensor levels; here the sensors do not "
                   "cover the body's path (docs/language.md, \"The body check\")", tuple(notes),
            code="W0503"))
    return out
