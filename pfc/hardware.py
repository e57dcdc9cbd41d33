"""Hardware profiles (YAML): ports, baud rates, frame order, calibration, period, watchdog.

`load_profile` validates a profile with positioned errors, and against a spec when given one
(the frame must list the spec's sensors). The compiled package's run loop reads the same
profile, as JSON or YAML, with a check of its own, since pfc is not on the robot.
"""

from __future__ import annotations

import yaml

from . import model as m
from .diagnostics import did_you_mean, listing
from .runtime.drivers import BAUDS, DISTANCE_KINDS, limits
from .yamlfile import KEY_TWICE, MISSING_KEY, WRONG_TYPE, Reader, YamlError, compose


def _port(r: Reader, node, where, frame: bool) -> dict | None:
    """A port's `port` and `baud`, and its `frame` when it is the sensor board's."""
    keys = r.mapping(node, where, {"port": True, "baud": True, **({"frame": False} if frame else {})})
    if keys is None:
        return None                       # reported by mapping(), as a missing key is
    out = {}
    if "port" in keys:
        out["port"] = r.text(keys["port"], where + ".port", "expected a device path or a pyserial URL",
                             strings_only=True) or ""
    if "baud" in keys:
        baud = out["baud"] = r.integer(keys["baud"], where + ".baud")
        if baud is not None and baud not in BAUDS:
            r.error(keys["baud"], where + ".baud", f"{baud} is not a standard baud rate",
                    "e.g. 9600, 38400 or 115200", code="Y0501")
    if "frame" in keys:
        names = r.sequence(keys["frame"], where + ".frame", min_len=1) or []
        out["frame"], out["frame_nodes"], out["frame_node"], first = [], [], keys["frame"], {}
        for j, n in enumerate(names):
            if not isinstance(n, yaml.ScalarNode) or n.tag != "tag:yaml.org,2002:str":
                r.error(n, f"{where}.frame[{j}]", "expected a sensor name",
                        code=WRONG_TYPE)   # the robot takes text only
                continue
            name = str(n.value)
            if name in first:
                r.error(n, f"{where}.frame[{j}]", f"sensor `{name}` is listed twice",
                        f"the first is {where}.frame[{first[name]}]", code="Y0502")
                continue
            first[name] = j
            out["frame"].append(name)
            out["frame_nodes"].append(n)
    return out


# what each calibration holds (key: required), docs/hardware.md
FORMS = {"inverse": {"kind": False, "a": True, "b": True, "c": True},
         "linear": {"kind": True, "scale": True, "offset": False, "max_count": True},
         "table": {"kind": True, "points": True},
         "compass": {"scale": True, "offset": False}}
HINTS = {"distance": "{a, b, c} for cm = a / (count - b) - c, {kind: linear, scale, max_count} or "
                     "{kind: table, points: [[count, cm], ...]} (docs/hardware.md)",
         "compass": "{scale, offset} for degrees = value * scale + offset"}


def _names(r: Reader, node) -> dict | None:
    """{sensor name: node} of a calibration read without a spec: any names, each once."""
    if not isinstance(node, yaml.MappingNode):
        r.error(node, "calibration", "expected a mapping of sensor names to their calibration", code=WRONG_TYPE)
        return None
    found = {}
    for k, v in node.value:
        name = r.text(k, "calibration", "expected a sensor name", strings_only=True)
        if name in found:
            r.error(k, "calibration", f"`{name}` is given twice", code=KEY_TWICE)
        elif name is not None:
            found[name] = v
    return found


def _calibration(r: Reader, node, where: str, kind: str | None, nodes: dict, name: str) -> dict | None:
    """One sensor's calibration as plain data, its nodes noted for limits(). `kind` is the
    spec's sensor kind; without a spec a `scale` without a `kind` is a compass's."""
    if not isinstance(node, yaml.MappingNode):
        r.error(node, where, "expected a mapping of keys to values", HINTS.get(kind or "distance"), code=WRONG_TYPE)
        return None
    given = {k.value: v for k, v in node.value if isinstance(k, yaml.ScalarNode)}
    if kind is None:
        kind = "compass" if "scale" in given and "kind" not in given else "distance"
    form = kind
    if kind == "distance" and "kind" in given:
        form = r.text(given["kind"], where + ".kind", "expected a calibration kind", strings_only=True)
        if form not in FORMS or form == "compass":
            if form is not None:
                r.error(given["kind"], where + ".kind", f"no calibration kind `{form}`",
                        did_you_mean(form, DISTANCE_KINDS) or "inverse (the default), linear or table", code="Y0503")
            return None
    elif kind == "distance":
        form = "inverse"
    keys = r.mapping(node, where, FORMS[form])
    if keys is None:
        return None
    out = {}
    for key, value in keys.items():
        nodes[("calibration", name, key)] = value
        if key == "kind":
            out[key] = form
        elif key == "max_count":
            out[key] = r.integer(value, f"{where}.{key}")
        elif key == "points":
            out[key] = _points(r, value, f"{where}.{key}", nodes, name)
        else:
            out[key] = r.number(value, f"{where}.{key}")
    return out


def _points(r: Reader, node, where: str, nodes: dict, name: str) -> list | None:
    """A table's [count, cm] points, each node noted (`points[2]`) to place what limits() finds."""
    items = r.sequence(node, where, min_len=2)
    if items is None:
        return None
    out = []
    for j, item in enumerate(items):
        nodes[("calibration", name, f"points[{j}]")] = item
        pair = item.value if isinstance(item, yaml.SequenceNode) else None
        if pair is None or len(pair) != 2:
            r.error(item, f"{where}[{j}]", "a table point is [count, cm]",
                    "the sensor's count and the distance it was measured at", code=WRONG_TYPE)
            continue
        out.append([r.integer(pair[0], f"{where}[{j}]"), r.number(pair[1], f"{where}[{j}]")])
    return out


def load_profile(path: str, spec: m.Spec | None = None, text: str | None = None) -> dict:
    """The profile as plain data (what the run loop reads); raises YamlError with every problem."""
    r = Reader(path)
    root = compose(path, text, "hardware profile")
    top = r.mapping(root, "", {"name": False, "period_ms": False, "watchdog_ms": False,
                               "sensors": True, "motors": True, "calibration": False})
    if top is None:
        raise YamlError(r.out)
    profile = {"name": (r.text(top["name"], "name", "expected the robot's name") if "name" in top else None) or path}
    nodes = {}                            # key path -> node, to place the run loop's limits
    for key in ("period_ms", "watchdog_ms"):
        if key in top:
            profile[key] = r.number(top[key], key, positive=True)
            nodes[(key,)] = top[key]
    sensors = _port(r, top["sensors"], "sensors", frame=True) if "sensors" in top else None
    motors = _port(r, top["motors"], "motors", frame=False) if "motors" in top else None
    if sensors is not None and "frame" not in sensors:
        r.error(top["sensors"], "sensors", "missing key `frame`", "list the spec's sensors in frame order",
                code=MISSING_KEY)
    calibration, given = {}, {}           # given: {sensor name: node}, each reported if it is wrong
    if "calibration" in top:
        given = (r.mapping(top["calibration"], "calibration", {s.name: False for s in spec.sensors}) if spec else
                 _names(r, top["calibration"])) or {}
        for name, node in given.items():
            sensor = spec.sensor(name) if spec else None
            if sensor is not None and sensor.kind == "landmark":
                r.error(node, f"calibration.{name}", "landmark receivers send IDs and beams: nothing to calibrate",
                        code="Y0503")
                continue
            found = _calibration(r, node, f"calibration.{name}", sensor.kind if sensor else None, nodes, name)
            if found is not None:
                calibration[name] = found
    if spec is not None and sensors is not None and "frame" in sensors:
        names = [s.name for s in spec.sensors]
        for node, name in zip(sensors["frame_nodes"], sensors["frame"]):
            if name not in names:
                r.error(node, "sensors.frame", f"the spec has no sensor `{name}`",
                        did_you_mean(name, names) or f"the spec's sensors are {listing(names)}", code="Y0502")
        for name in names:
            if name not in sensors["frame"]:
                r.error(sensors["frame_node"], "sensors.frame", f"sensor `{name}` is missing from the frame",
                        code="Y0502")
        for s in spec.sensors:
            if s.kind in ("distance", "compass") and s.name not in given:
                r.error(top.get("calibration", root), "calibration", f"no calibration for {s.kind} sensor `{s.name}`",
                        HINTS[s.kind], code="Y0503")
    if not r.out:
        figures = {k: v for k, v in profile.items() if k in ("period_ms", "watchdog_ms")}
        for path_, message, hint in limits(dict(figures, calibration=calibration),
                                           spec.period_ms if spec else None):
            r.error(nodes.get(path_, root), ".".join(path_), message, hint, code="Y0504")   # the spec's period: the top
    if r.out:
        raise YamlError(r.out)
    for port in (sensors, motors):
        port.pop("frame_nodes", None)
        port.pop("frame_node", None)
    profile.update(sensors=sensors, motors=motors, calibration=calibration)
    return profile


__all__ = ["load_profile", "YamlError"]
