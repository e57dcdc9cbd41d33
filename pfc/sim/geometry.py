"""2-D geometry for the simulator: rays, the robot's footprint, clearances.

World coordinates are centimetres, x to the right, y up. A compass bearing b points along
(sin b, cos b): 0 is +y and 90 is +x, clockwise, as in the world schema. Segments are
(x0, y0, x1, y1) tuples; a uniform grid keeps the per-tick work to the walls nearby.

Compiled by Cython at install (setup.py; geometry.pxd): the `float` annotations of locals are
for it, where they become C doubles, and the loops unpack a segment once into such locals
rather than index it in every comparison. Interpreted, the same code gives the same floats.
"""

from __future__ import annotations

import math


RADIANS = math.pi / 180.0       # what math.radians multiplies by


def direction(bearing: float) -> tuple[float, float]:
    r: float = bearing * RADIANS
    return math.sin(r), math.cos(r)


def tenths(v: float) -> float:
    """`round(v, 1)`, the very same float, without the decimal conversion round() makes (a
    third of a distance reading's cost). v * 10 is within half an ulp of the exact product, so
    away from a tie its nearest whole number is the one round() finds, and n / 10 is the float
    nearest n tenths, as round()'s is. Ties, zero (round() keeps its sign), huge values and
    NaN go to round() itself."""
    y: float = v * 10
    t: float = y + 0.5
    n: float = t - t % 1.0                      # floor(t): no call
    if -1e9 < y < 1e9 and n != 0 and abs(abs(y - n) - 0.5) > 1e-6:
        return n / 10
    return round(v, 1)


class Grid:
    """Segments bucketed by the cells their bounding boxes touch."""

    def __init__(self, segments, cell: float = 50.0):
        self.cell = cell
        self.cells: dict[tuple[int, int], list[int]] = {}
        self.segments = list(segments)
        self.spans = []           # per segment, the cells it is bucketed in: (x0, y0, x1, y1)
        for i, (x0, y0, x1, y1) in enumerate(self.segments):
            span = (int(min(x0, x1) // cell), int(min(y0, y1) // cell), int(max(x0, x1) // cell),
                    int(max(y0, y1) // cell))
            self.spans.append(span)
            for cx in range(span[0], span[2] + 1):
                for cy in range(span[1], span[3] + 1):
                    self.cells.setdefault((cx, cy), []).append(i)

    def near(self, x: float, y: float, radius: float):
        """Segments that may lie within `radius` of (x, y), each once, in a fixed order: those
        bucketed in a cell of the square around it. Where that square has more cells than the
        world has segments, each segment's span of cells is tested instead: the same list."""
        c = self.cell
        lo_x, lo_y = int((x - radius) // c), int((y - radius) // c)
        hi_x, hi_y = int((x + radius) // c), int((y + radius) // c)
        if (hi_x - lo_x + 1) * (hi_y - lo_y + 1) >= len(self.segments):
            return [s for s, (a, b, e, f) in zip(self.segments, self.spans)
                    if a <= hi_x and e >= lo_x and b <= hi_y and f >= lo_y]
        found = set()
        for cx in range(lo_x, hi_x + 1):
            for cy in range(lo_y, hi_y + 1):
                found.update(self.cells.get((cx, cy), ()))
        return [self.segments[i] for i in sorted(found)]


def cast_rays(segments, rays, max_range: float, x: float, y: float, front, spread: float = 0.0) -> list[float]:
    """For each ray of a robot at (x, y) facing `front` = direction(heading), given in the body's
    frame as (bx, by, sin, cos): from the body point (bx forward, by left) along the bearing
    heading - mount (sin and cos of the mount), the distance to the first segment it meets, or
    `max_range` when none is nearer. Every origin lies within `spread` of (x, y): the segments
    wholly out of reach of that disc along an axis are never tested."""
    x0: float
    y0: float
    x1: float
    y1: float
    bx: float
    by: float
    ms: float
    mc: float
    hs: float
    hc: float
    ox: float
    oy: float
    dx: float
    dy: float
    denom: float
    qx: float
    qy: float
    t: float
    u: float
    best: float
    r: float = max_range + spread
    reach = []
    for s in segments:
        x0, y0, x1, y1 = s
        if not ((x0 - x > r and x1 - x > r) or (x - x0 > r and x - x1 > r) or
                (y0 - y > r and y1 - y > r) or (y - y0 > r and y - y1 > r)):
            reach.append(s)
    if not reach:
        return [max_range] * len(rays)
    hs, hc = front
    out = []
    for bx, by, ms, mc in rays:
        # the ray's origin: the body point (bx forward, by left) in the world; its direction:
        # the angle-difference formulas
        ox, oy = x + hs * bx - hc * by, y + hc * bx + hs * by
        dx, dy = hs * mc - hc * ms, hc * mc + hs * ms
        best = max_range
        for x0, y0, x1, y1 in reach:
            denom = dx * (y1 - y0) - dy * (x1 - x0)
            if denom == 0:
                continue
            qx, qy = x0 - ox, y0 - oy
            t = (qx * (y1 - y0) - qy * (x1 - x0)) / denom
            if 0 <= t < best:
                u = (qx * dy - qy * dx) / denom
                if 0 <= u <= 1:
                    best = t
        out.append(best)
    return out


def corners(x: float, y: float, heading: float, size, front=None) -> list[tuple[float, float]]:
    """The footprint's corners; `front` is direction(heading) when the caller has it already."""
    w, length = size
    fx, fy = front or direction(heading)
    rx, ry = fy, -fx                                # to the robot's right
    hw, hl = w / 2, length / 2
    return [(x + fx * a + rx * b, y + fy * a + ry * b) for a, b in ((hl, hw), (hl, -hw), (-hl, -hw), (-hl, hw))]


def inside(px: float, py: float, polygon) -> bool:
    """Even-odd: is the point inside the polygon (a list of corners)?"""
    x0: float
    y0: float
    x1: float
    y1: float
    hit = False
    n = len(polygon)
    for i in range(n):
        x0, y0 = polygon[i]
        x1, y1 = polygon[(i + 1) % n]
        if (y0 > py) != (y1 > py) and px < x0 + (py - y0) * (x1 - x0) / (y1 - y0):
            hit = not hit
    return hit


def _inside_any(x: float, y: float, obstacles, boxes) -> bool:
    if not boxes:
        for ob in obstacles:
            if inside(x, y, ob):
                return True
        return False
    x0: float
    y0: float
    x1: float
    y1: float
    for i in range(len(boxes)):         # by index: no zip, no generator to start each tick
        x0, y0, x1, y1 = boxes[i]
        if x0 <= x <= x1 and y0 <= y <= y1 and inside(x, y, obstacles[i]):
            return True
    return False


def boxed_within(segments, x: float, y: float, r: float) -> list:
    """The segments whose bounding boxes come within `r` of (x, y) along both axes: a segment
    farther than that along one axis is farther than `r` whole. (Comparisons: min() and max()
    cost more.)"""
    lo_x: float = x - r
    hi_x: float = x + r
    lo_y: float = y - r
    hi_y: float = y + r
    x0: float
    y0: float
    x1: float
    y1: float
    out = []
    for s in segments:
        x0, y0, x1, y1 = s
        if not ((x0 > hi_x and x1 > hi_x) or (x0 < lo_x and x1 < lo_x)
                or (y0 > hi_y and y1 > hi_y) or (y0 < lo_y and y1 < lo_y)):
            out.append(s)
    return out


def footprint_hits(segments, obstacles, x: float, y: float, heading: float, size, front=None, boxes=()) -> bool:
    """Does the footprint at this pose touch a segment, or sit inside an obstacle? `boxes`, the
    obstacles' bounding boxes if given, spare testing the obstacles far from the centre.

    The test of a segment crossing an edge (each pair of ends on either side of the other's
    line) is written out here on plain floats: this runs once or more every tick."""
    w: float
    length: float
    w, length = size
    reach: float = math.hypot(w, length) / 2     # no segment farther than this from the centre can touch
    close = boxed_within(segments, x, y, reach)
    if not close:
        return _inside_any(x, y, obstacles, boxes)
    box = corners(x, y, heading, size, front)
    edges = list(zip(box, box[1:] + box[:1]))
    x0: float
    y0: float
    x1: float
    y1: float
    ax: float
    ay: float
    bx: float
    by: float
    for x0, y0, x1, y1 in close:
        if inside(x0, y0, box) or inside(x1, y1, box):      # an end inside the footprint
            return True
        for (ax, ay), (bx, by) in edges:          # an edge crossing it
            if ((x1 - x0) * (ay - y0) - (y1 - y0) * (ax - x0) > 0) != \
                    ((x1 - x0) * (by - y0) - (y1 - y0) * (bx - x0) > 0) and \
                    ((bx - ax) * (y0 - ay) - (by - ay) * (x0 - ax) > 0) != \
                    ((bx - ax) * (y1 - ay) - (by - ay) * (x1 - ax) > 0):
                return True
    return _inside_any(x, y, obstacles, boxes)


def point_segment(px: float, py: float, x0: float, y0: float, x1: float, y1: float) -> float:
    ex: float = x1 - x0
    ey: float = y1 - y0
    length2: float = ex * ex + ey * ey
    t: float = 0.0 if length2 == 0 else max(0.0, min(1.0, ((px - x0) * ex + (py - y0) * ey) / length2))
    return math.hypot(px - (x0 + t * ex), py - (y0 + t * ey))


def clearance(segments, x: float, y: float, heading: float, size) -> float:
    """The gap between the footprint and the nearest segment (0 when touching).

    Each segment is taken into the robot's frame, where the footprint is the axis-aligned box
    |u| <= w/2, |v| <= l/2: the distance from a point to it is a clamp, and the nearest points
    of a segment and a box not touching lie at a segment end or at a box corner.
    """
    hw: float = size[0] / 2
    hl: float = size[1] / 2
    fx: float
    fy: float
    fx, fy = direction(heading)                 # the robot's front; its right is (fy, -fx)
    box_corners = ((hw, hl), (hw, -hl), (-hw, -hl), (-hw, hl))
    best: float = math.inf
    x0: float
    y0: float
    x1: float
    y1: float
    ax: float
    ay: float
    bx: float
    by: float
    u0: float
    v0: float
    u1: float
    v1: float
    u: float
    v: float
    du: float
    dv: float
    cu: float
    cv: float
    for x0, y0, x1, y1 in segments:
        ax, ay, bx, by = x0 - x, y0 - y, x1 - x, y1 - y
        u0, v0 = ax * fy - ay * fx, ax * fx + ay * fy          # (right, front) coordinates
        u1, v1 = bx * fy - by * fx, bx * fx + by * fy
        if _segment_meets_box(u0, v0, u1, v1, hw, hl):
            return 0.0
        for u, v in ((u0, v0), (u1, v1)):
            du, dv = max(abs(u) - hw, 0.0), max(abs(v) - hl, 0.0)
            best = min(best, math.hypot(du, dv))
        for cu, cv in box_corners:
            best = min(best, point_segment(cu, cv, u0, v0, u1, v1))
    return best


def _segment_meets_box(u0: float, v0: float, u1: float, v1: float, hw: float, hl: float) -> bool:
    """Liang-Barsky: does the segment enter the box |u| <= hw, |v| <= hl?"""
    t0: float = 0.0
    t1: float = 1.0
    du: float = u1 - u0
    dv: float = v1 - v0
    p: float
    q: float
    r: float
    for p, q in ((-du, u0 + hw), (du, hw - u0), (-dv, v0 + hl), (dv, hl - v0)):
        if p == 0:
            if q < 0:
                return False
        else:
            r = q / p
            if p < 0:
                if r > t1:
                    return False
                t0 = max(t0, r)
            else:
                if r < t0:
                    return False
                t1 = min(t1, r)
    return True
