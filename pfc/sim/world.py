"""World files (YAML, the schema of DESIGN.md section 7) → a validated `World`.

The YAML is composed into nodes, not loaded into plain values, so every error can name
the file, the line and column, and the key path (`obstacles[2].box`). All problems of a
file are reported in one run.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import yaml

from ..diagnostics import did_you_mean, listing
from ..model import DEFAULT_BODY
from ..yamlfile import OUT_OF_RANGE, WRONG_TYPE, Reader
from ..yamlfile import YamlError as WorldError
from ..yamlfile import compose

DEFAULT_WIDE_RADIUS = 150.0     # cm: a landmark's wide beam on the floor (Fig. 1, ours)
DEFAULT_SHORT_RADIUS = 20.0     # cm: the narrow beam straight down
FOOTPRINT = (float(DEFAULT_BODY.width), float(DEFAULT_BODY.length))   # cm: a robot that declares no body
MAX_EXTENT = 100_000.0          # cm: no number in a world file is larger (1 km)


class _Reader(Reader):
    """Numbers bounded: a world of 10^12 cm would take the simulator's grid forever to build."""

    def number(self, node, where, positive=False):
        value = super().number(node, where, positive)
        if value is not None and abs(value) > MAX_EXTENT:
            self.error(node, where, f"{value:g} is too large: a world is at most {MAX_EXTENT:,.0f} cm across",
                       code=OUT_OF_RANGE)
            return None
        return value


@dataclass(frozen=True)
class Landmark:
    id: int
    at: tuple[float, float]
    wide_radius: float
    short_radius: float


@dataclass(frozen=True)
class World:
    name: str
    size: tuple[float, float]
    segments: tuple[tuple[float, float, float, float], ...]   # every wall edge, the border included
    walls: tuple[tuple[tuple[float, float], ...], ...]
    obstacles: tuple[tuple[tuple[float, float], ...], ...]   # polygons (boxes become 4 corners)
    landmarks: tuple[Landmark, ...]
    start: tuple[float, float]
    heading: float                                          # compass degrees: 0 = +y, clockwise
    mission: dict = field(default_factory=dict)
    # each obstacle's bounding box (x0, y0, x1, y1): the footprint check skips most obstacles by it
    obstacle_boxes: tuple[tuple[float, float, float, float], ...] = field(default=(), compare=False, repr=False)
    warnings: tuple = field(default=(), compare=False, repr=False)   # Diagnostics the file deserves


    def landmark(self, id_: int) -> Landmark | None:
        return next((lm for lm in self.landmarks if lm.id == id_), None)


def load_world(path: str, text: str | None = None, footprint: tuple[float, float] = FOOTPRINT) -> World:
    """Read and validate a world file; raises WorldError with every problem found. The start
    is checked against `footprint` (width, length): the simulated robot's body."""
    r = _Reader(path)
    root = compose(path, text, "world")
    top = r.mapping(root, "", {"name": False, "size": True, "walls": False, "obstacles": False,
                               "landmarks": True, "start": True, "mission": False})
    if top is None:
        raise WorldError(r.out)
    name = (r.text(top["name"], "name", "expected the world's name") if "name" in top else None) or path
    size = None
    if "size" in top:
        items = r.sequence(top["size"], "size")
        if items is not None and len(items) != 2:
            r.error(top["size"], "size", "expected [width, length]", code=WRONG_TYPE)
        elif items is not None:
            w, h = (r.number(v, "size", positive=True) for v in items)
            size = (w, h) if w and h else None

    walls = []
    for i, wall in enumerate(r.sequence(top["walls"], "walls") or [] if "walls" in top else []):
        where = f"walls[{i}]"
        points = r.sequence(wall, where, min_len=2)
        if points is not None:
            pts = [r.point(p, f"{where}[{j}]") for j, p in enumerate(points)]
            if all(pts):
                walls.append(tuple(pts))

    obstacles = []
    for i, ob in enumerate(r.sequence(top["obstacles"], "obstacles") or [] if "obstacles" in top else []):
        where = f"obstacles[{i}]"
        keys = r.mapping(ob, where, {"box": False, "polygon": False})
        if keys is None:
            continue
        if len(keys) != 1:
            r.error(ob, where, "give exactly one of `box` or `polygon`", code="Y0401")
            continue
        if "box" in keys:
            items = r.sequence(keys["box"], where + ".box")
            if items is None:
                continue
            if len(items) != 4:
                r.error(keys["box"], where + ".box", "a box is [x_min, y_min, x_max, y_max]", code="Y0401")
                continue
            x0, y0, x1, y1 = (r.number(v, where + ".box") for v in items)
            if None in (x0, y0, x1, y1):
                continue
            if not (x0 < x1 and y0 < y1):
                r.error(keys["box"], where + ".box", "x_min < x_max and y_min < y_max are needed", code="Y0401")
                continue
            obstacles.append(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
        else:
            points = r.sequence(keys["polygon"], where + ".polygon", min_len=3)
            if points is not None:
                pts = [r.point(p, f"{where}.polygon[{j}]") for j, p in enumerate(points)]
                if all(pts):
                    obstacles.append(tuple(pts))

    landmarks, ids, at_nodes = [], {}, {}
    for i, lm in enumerate(r.sequence(top["landmarks"], "landmarks") or [] if "landmarks" in top else []):
        where = f"landmarks[{i}]"
        keys = r.mapping(lm, where, {"id": True, "at": True, "wide_radius": False, "short_radius": False})
        if not keys or "id" not in keys or "at" not in keys:
            continue
        id_ = r.integer(keys["id"], where + ".id")
        at = r.point(keys["at"], where + ".at")
        wide = r.number(keys["wide_radius"], where + ".wide_radius", True) if "wide_radius" in keys else DEFAULT_WIDE_RADIUS
        short = r.number(keys["short_radius"], where + ".short_radius", True) if "short_radius" in keys else DEFAULT_SHORT_RADIUS
        if id_ is None or at is None or wide is None or short is None:
            continue
        if id_ in ids:
            r.error(keys["id"], where + ".id", f"landmark ID {id_} is used twice", f"the first is landmarks[{ids[id_]}]",
                    code="Y0402")
            continue
        if short >= wide:
            r.error(lm, where, f"short_radius {short:g} must be smaller than wide_radius {wide:g}", code="Y0403")
            continue
        ids[id_] = i
        at_nodes[id_] = keys["at"]
        landmarks.append(Landmark(id_, at, wide, short))

    start, heading, start_node = None, 0.0, None
    if "start" in top:
        keys = r.mapping(top["start"], "start", {"at": True, "heading": False})
        if keys and "at" in keys:
            start_node = keys["at"]
            start = r.point(keys["at"], "start.at")
            heading = r.number(keys["heading"], "start.heading") if "heading" in keys else 0.0

    mission = _mission(r, top["mission"], "mission", ids) if "mission" in top else {}

    if size and start and not (0 <= start[0] <= size[0] and 0 <= start[1] <= size[1]):
        r.error(start_node, "start.at", f"{start[0]:g}, {start[1]:g} is outside the world "
                f"(0 .. {size[0]:g} x 0 .. {size[1]:g})", code="Y0404")
    for lm in landmarks if size else ():
        if not (0 <= lm.at[0] <= size[0] and 0 <= lm.at[1] <= size[1]):
            r.error(at_nodes[lm.id], f"landmarks[{ids[lm.id]}].at", f"{lm.at[0]:g}, {lm.at[1]:g} is outside the world "
                    f"(0 .. {size[0]:g} x 0 .. {size[1]:g})", code="Y0404")

    world = None
    if size and start and not r.out:
        world = world_from_dict({"name": name, "size": size, "walls": walls, "obstacles": obstacles,
                                 "landmarks": [lm.__dict__ for lm in landmarks], "start": start,
                                 "heading": heading, "mission": mission})
        from .geometry import footprint_hits
        if footprint_hits(world.segments, world.obstacles, start[0], start[1], heading, footprint,
                          boxes=world.obstacle_boxes):
            r.error(top["start"], "start", f"the robot's {footprint[0]:g} x {footprint[1]:g} cm footprint at "
                    f"{start[0]:g}, {start[1]:g} overlaps a wall or an obstacle", code="Y0404")
    if r.out:
        raise WorldError(r.out)
    return replace(world, warnings=tuple(r.warnings))


def world_to_dict(world: World) -> dict:
    """The world as plain data (for trace headers, so a replay needs no world file)."""
    return {"name": world.name, "size": list(world.size), "walls": [list(map(list, w)) for w in world.walls],
            "obstacles": [list(map(list, o)) for o in world.obstacles],
            "landmarks": [{"id": lm.id, "at": list(lm.at), "wide_radius": lm.wide_radius,
                           "short_radius": lm.short_radius} for lm in world.landmarks],
            "start": list(world.start), "heading": world.heading, "mission": world.mission}


def world_from_dict(data: dict) -> World:
    size = tuple(data["size"])
    walls = tuple(tuple(map(tuple, w)) for w in data["walls"])
    obstacles = tuple(tuple(map(tuple, o)) for o in data["obstacles"])
    border = ((0, 0), (size[0], 0), (size[0], size[1]), (0, size[1]))
    segments = _edges(border, closed=True)
    for w in walls:
        segments += _edges(w, closed=False)
    for ob in obstacles:
        segments += _edges(ob, closed=True)
    return World(data["name"], size, tuple(segments), walls, obstacles,
                 tuple(Landmark(lm["id"], tuple(lm["at"]), lm["wide_radius"], lm["short_radius"])
                       for lm in data["landmarks"]), tuple(data["start"]), data["heading"], data.get("mission", {}),
                 tuple((min(x for x, _ in ob), min(y for _, y in ob), max(x for x, _ in ob), max(y for _, y in ob))
                       for ob in obstacles))


def _edges(points, closed: bool):
    pts = list(points) + ([points[0]] if closed else [])
    return [(a[0], a[1], b[0], b[1]) for a, b in zip(pts, pts[1:])]


def _mission(r: _Reader, node, where: str, ids) -> dict:
    """{"route": [...], "bearings": {...}} of a mission mapping, its IDs among the landmarks'."""
    keys = r.mapping(node, where, {"route": True, "bearings": False})
    pre = f"{where}." if where else ""
    if not keys or "route" not in keys:
        return {}
    route, nodes = [], []
    for j, item in enumerate(r.sequence(keys["route"], f"{pre}route", min_len=1) or []):
        v = r.integer(item, f"{pre}route[{j}]")
        if v is not None and v not in ids:
            r.error(item, f"{pre}route[{j}]", f"no landmark has ID {v}",
                    f"the landmarks are {listing(ids) or 'none'}", code="Y0405")
        elif v is not None:
            route.append(v)
            nodes.append((j, item))
    bearings = {}
    if "bearings" in keys:
        bnode = keys["bearings"]
        if not isinstance(bnode, yaml.MappingNode):
            r.error(bnode, f"{pre}bearings", 'expected a mapping like {"1-2": 0}', code=WRONG_TYPE)
        else:
            legs = {f"{a}-{b}" for a, b in zip(route, route[1:])}
            for k, v in bnode.value:
                label = str(k.value)
                if label not in legs:
                    r.error(k, f"{pre}bearings", f"`{label}` is not a leg of the route",
                            did_you_mean(label, legs) or f"the legs are {listing(sorted(legs)) or 'none'}",
                                         code="Y0405")
                value = r.number(v, f"{pre}bearings.{label}")
                if value is not None:
                    bearings[label] = value
    given = {str(k.value) for k, _ in keys["bearings"].value} \
        if isinstance(keys.get("bearings"), yaml.MappingNode) else set()
    for a, b, (j, node) in zip(route, route[1:], nodes[1:]):
        if f"{a}-{b}" not in given:
            r.warn(node, f"{pre}route[{j}]", f"the leg {a}-{b} has no bearing: on it the compass points nowhere",
                   f'add "{a}-{b}": DEGREES to `bearings` (compass degrees from landmark {a} towards {b})',
                                                           code="Y0406")
    return {"route": route, "bearings": bearings}


def load_mission(path: str, world: World, text: str | None = None) -> World:
    """The world with its mission replaced by a mission file's: `{route, bearings}`, or a
    document with a `mission` section (a world file's works); raises WorldError."""
    r = _Reader(path)
    root = compose(path, text, "mission")
    node = root
    if isinstance(root, yaml.MappingNode) and any(k.value == "mission" for k, _ in root.value):
        node = next(v for k, v in root.value if k.value == "mission")
    mission = _mission(r, node, "mission" if node is not root else "", {lm.id: lm for lm in world.landmarks})
    if r.out:
        raise WorldError(r.out)
    return replace(world, mission=mission, warnings=tuple(r.warnings))
