"""2-D geometry for the simulator: rays, the robot's footprint, clearances.

World coordinates are centimetres, x to the right, y up. A compass bearing b points along
(sin b, cos b): 0 is +y and 90 is +x, clockwise, as in the world schema. Segments are
(x0, y0, x1, y1) tuples; a uniform grid keeps the per-tick work to the walls nearby.
"""

from __future__ import annotations

import math


def direction(bearing: float) -> tuple[float, float]:
    r = math.radians(bearing)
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
        for i, (x0, y0, x1, y1) in enumerate(self.segments):
            for cx in range(int(min(x0, x1) // cell), int(max(x0, x1) // cell) + 1):
                for cy in range(int(min(y0, y1) // cell), int(max(y0, y1) // cell) + 1):
                    self.cells.setdefault((cx, cy), []).append(i)

    def near(self, x: float, y: float, radius: float):
        """Segments that may lie within `radius` of (x, y), each once, in a fixed order."""
        c = self.cell
        found = set()
        for cx in range(int((x - radius) // c), int((x + radius) // c) + 1):
            for cy in range(int((y - radius) // c), int((y + radius) // c) + 1):
                found.update(self.cells.get((cx, cy), ()))
        return [self.segments[i] for i in sorted(found)]


def cast_rays(segments, rays, max_range: float, x: float, y: float, spread: float = 0.0) -> list[float]:
    """For each ray (ox, oy, dx, dy), from (ox, oy) along the unit (dx, dy), the distance to the
    first segment it meets, or `max_range` when none is nearer; one pass over the segments
    serves every ray. Every origin lies within `spread` of (x, y): the segments wholly out of
    reach of that disc along an axis are skipped."""
    x0: float
    y0: float
    x1: float
    y1: float
    ox: float
    oy: float
    dx: float
    dy: float
    denom: float
    qx: float
    qy: float
    t: float
    u: float
    best = [max_range] * len(rays)
    r: float = max_range + spread
    for x0, y0, x1, y1 in segments:
        if (x0 - x > r and x1 - x > r) or (x - x0 > r and x - x1 > r) or \
                (y0 - y > r and y1 - y > r) or (y - y0 > r and y - y1 > r):
            continue                    # wholly out of reach along an axis: no ray can meet it sooner
        ex: float = x1 - x0
        ey: float = y1 - y0
        for i, (ox, oy, dx, dy) in enumerate(rays):
            denom = dx * ey - dy * ex
            if denom == 0:
                continue
            qx, qy = x0 - ox, y0 - oy
            t = (qx * ey - qy * ex) / denom
            if 0 <= t < best[i]:
                u = (qx * dy - qy * dx) / denom
                if 0 <= u <= 1:
                    best[i] = t
    return best


def body_point(x: float, y: float, front, bx: float, by: float) -> tuple[float, float]:
    """The world position of the body point (bx forward, by left) of a robot at (x, y) facing
    `front` = direction(heading)."""
    fx, fy = front
    return x + fx * bx - fy * by, y + fy * bx + fx * by


def corners(x: float, y: float, heading: float, size, front=None) -> list[tuple[float, float]]:
    """The footprint's corners; `front` is direction(heading) when the caller has it already."""
    w, length = size
    fx, fy = front or direction(heading)
    rx, ry = fy, -fx                                # to the robot's right
    hw, hl = w / 2, length / 2
    return [(x + fx * a + rx * b, y + fy * a + ry * b) for a, b in ((hl, hw), (hl, -hw), (-hl, -hw), (-hl, hw))]


def _cross(ax, ay, bx, by, cx, cy):
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def segments_cross(a, b, c, d) -> bool:
    d1 = _cross(c[0], c[1], d[0], d[1], a[0], a[1])
    d2 = _cross(c[0], c[1], d[0], d[1], b[0], b[1])
    d3 = _cross(a[0], a[1], b[0], b[1], c[0], c[1])
    d4 = _cross(a[0], a[1], b[0], b[1], d[0], d[1])
    return (d1 > 0) != (d2 > 0) and (d3 > 0) != (d4 > 0)


def inside(px: float, py: float, polygon) -> bool:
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
        return any(inside(x, y, ob) for ob in obstacles)
    for ob, (x0, y0, x1, y1) in zip(obstacles, boxes):      # a loop: no generator to start each tick
        if x0 <= x <= x1 and y0 <= y <= y1 and inside(x, y, ob):
            return True
    return False


def boxed_within(segments, x: float, y: float, r: float) -> list:
    """The segments whose bounding boxes come within `r` of (x, y) along both axes: a segment
    farther than that along one axis is farther than `r` whole. (Comparisons: min() and max()
    cost more.)"""
    lo_x, hi_x, lo_y, hi_y = x - r, x + r, y - r, y + r
    return [s for s in segments
            if not ((s[0] > hi_x and s[2] > hi_x) or (s[0] < lo_x and s[2] < lo_x)
                    or (s[1] > hi_y and s[3] > hi_y) or (s[1] < lo_y and s[3] < lo_y))]


def footprint_hits(segments, obstacles, x: float, y: float, heading: float, size, front=None, boxes=()) -> bool:
    """Does the footprint at this pose touch a segment, or sit inside an obstacle? `boxes`, the
    obstacles' bounding boxes if given, spare testing the obstacles far from the centre.

    The footprint's corners, the even-odd test of a segment's ends against them (`inside`) and
    the crossing test of its edges (`segments_cross`) are written out here on plain floats:
    this runs once or more every tick."""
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
    px: float
    py: float
    for x0, y0, x1, y1 in close:
        for px, py in ((x0, y0), (x1, y1)):         # an end inside the footprint (`inside`)
            hit = False
            for (ax, ay), (bx, by) in edges:
                if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
                    hit = not hit
            if hit:
                return True
        for (ax, ay), (bx, by) in edges:          # an edge crossing it (`segments_cross`)
            if ((x1 - x0) * (ay - y0) - (y1 - y0) * (ax - x0) > 0) != \
                    ((x1 - x0) * (by - y0) - (y1 - y0) * (bx - x0) > 0) and \
                    ((bx - ax) * (y0 - ay) - (by - ay) * (x0 - ax) > 0) != \
                    ((bx - ax) * (y1 - ay) - (by - ay) * (x1 - ax) > 0):
                return True
    return _inside_any(x, y, obstacles, boxes)


def point_segment(px, py, x0, y0, x1, y1) -> float:
    ex, ey = x1 - x0, y1 - y0
    length2 = ex * ex + ey * ey
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((px - x0) * ex + (py - y0) * ey) / length2))
    return math.hypot(px - (x0 + t * ex), py - (y0 + t * ey))


def clearance(segments, x: float, y: float, heading: float, size) -> float:
    """The gap between the footprint and the nearest segment (0 when touching).

    Each segment is taken into the robot's frame, where the footprint is the axis-aligned box
    |u| <= w/2, |v| <= l/2: the distance from a point to it is a clamp, and the nearest points
    of a segment and a box not touching lie at a segment end or at a box corner.
    """
    hw, hl = size[0] / 2, size[1] / 2
    fx, fy = direction(heading)                 # the robot's front; its right is (fy, -fx)
    box_corners = ((hw, hl), (hw, -hl), (-hw, -hl), (-hw, hl))
    best = math.inf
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


def _segment_meets_box(u0, v0, u1, v1, hw, hl) -> bool:
    """Liang-Barsky: does the segment enter the box |u| <= hw, |v| <= hl?"""
    t0, t1 = 0.0, 1.0
    du, dv = u1 - u0, v1 - v0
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
