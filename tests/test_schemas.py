"""The JSON Schemas of the world file and the hardware profile (pfc/schemas/, for editors) and
the loaders agree: every bundled file passes both; each broken document below is refused by
both, the loader with a positioned diagnostic; each valid variant passes both. What only the
loader can check is listed with the reason the schema language cannot (docs/world.md and
docs/hardware.md, "Checked by pfc only"), and each such case is proved to pass the schema and
fail the loader, so the list stays true."""

import json
import re
from importlib import resources

import pytest
import yaml
from jsonschema import Draft202012Validator

from conftest import ROOT
from pfc.hardware import YamlError, load_profile
from pfc.sim.world import WorldError, load_world


def schema(name: str) -> dict:
    """The schema as installed (package data), not as a path in the repository."""
    return json.loads((resources.files("pfc.schemas") / f"{name}.schema.json").read_text(encoding="utf-8"))


WORLD_SCHEMA, HARDWARE_SCHEMA = Draft202012Validator(schema("world")), Draft202012Validator(schema("hardware"))

BUNDLED_WORLDS = sorted(ROOT.glob("specs/worlds/*.yaml")) + sorted(ROOT.glob("tests/**/worlds/*.yaml"))
BUNDLED_PROFILES = sorted(ROOT.glob("specs/hardware/*.yaml")) + sorted(ROOT.glob("tests/**/hardware/*.yaml"))


@pytest.mark.parametrize("name", ["world", "hardware"])
def test_the_schemas_are_valid_draft_2020_12(name):
    Draft202012Validator.check_schema(schema(name))
    assert schema(name)["$schema"] == "https://json-schema.org/draft/2020-12/schema"


@pytest.mark.parametrize("path", BUNDLED_WORLDS, ids=lambda p: p.name)
def test_every_bundled_world_passes_its_schema_and_its_loader(path):
    assert list(WORLD_SCHEMA.iter_errors(yaml.safe_load(path.read_text()))) == []
    load_world(str(path))


@pytest.mark.parametrize("path", BUNDLED_PROFILES, ids=lambda p: p.name)
def test_every_bundled_profile_passes_its_schema_and_its_loader(path):
    """Each against its spec (specs/hardware/quadruped.yaml: specs/quadruped.pf), as `pfc hardware --spec`."""
    from pfc.lang.loader import load
    assert list(HARDWARE_SCHEMA.iter_errors(yaml.safe_load(path.read_text()))) == []
    profile = load_profile(str(path), load(str(ROOT / "specs" / f"{path.stem}.pf")).spec)
    assert list(HARDWARE_SCHEMA.iter_errors(profile)) == []     # and the JSON the robot reads


def test_the_bundled_files_name_their_schema_for_editors():
    for path in BUNDLED_WORLDS + BUNDLED_PROFILES:
        kind = "world" if path in BUNDLED_WORLDS else "hardware"
        lines = [line for line in path.read_text().splitlines() if line.startswith("# yaml-language-server:")]
        assert lines == [f"# yaml-language-server: $schema=../../pfc/schemas/{kind}.schema.json"], path
        assert (path.parent / lines[0].split("=", 1)[1]).resolve() == ROOT / "pfc" / "schemas" / f"{kind}.schema.json"


@pytest.fixture(scope="module")
def quadruped():
    from pfc.lang.loader import load
    return load(str(ROOT / "specs" / "quadruped.pf")).spec


def edited(base: str, change) -> str:
    """`base` with one edit: (old, new) replaced once, old required to be there; or a whole text."""
    if isinstance(change, str):
        return change
    old, new = change
    assert base.count(old) == 1, old
    return base.replace(old, new)


def loader_refuses(load, error, path, text, message):
    with pytest.raises(error) as caught:
        load(path, text)
    found = caught.value.diagnostics
    assert found and all(d.span is not None and d.span.path == path and d.span.line >= 1 for d in found)
    assert any(message in d.message for d in found), [d.message for d in found]
    assert "^" in found[0].render(text)                                        # a caret under the place
    assert all(re.fullmatch(r"Y\d{4}", d.code or "") for d in found), [(d.code, d.message) for d in found]


def schema_refuses(validator, text, where):
    errors = list(validator.iter_errors(yaml.safe_load(text)))
    assert errors, "the schema accepts it"
    assert any(e.json_path.startswith(where) for e in errors), [(e.json_path, e.message) for e in errors]


# ---------------------------------------------------------------------------- worlds

WORLD = """\
name: small
size: [200, 300]
walls:
  - [[0, 150], [60, 150]]
obstacles:
  - {box: [120, 100, 160, 140]}
  - {polygon: [[150, 200], [190, 220], [170, 240]]}
landmarks:
  - {id: 1, at: [100, 40]}
  - {id: 2, at: [100, 260], wide_radius: 120, short_radius: 20}
start: {at: [100, 40], heading: 0}
mission:
  route: [1, 2]
  bearings: {"1-2": 0}
"""

# (id, change, what the loader says, where the schema says it: a JSON path prefix)
BAD_WORLDS = [
    ("not-a-mapping", "- 1\n- 2\n", "expected a mapping", "$"),
    ("unknown-key", ("walls:", "wall:"), "unknown key `wall`", "$"),
    ("missing-size", ("size: [200, 300]\n", ""), "missing key `size`", "$"),
    ("missing-landmarks", ("landmarks:\n  - {id: 1, at: [100, 40]}\n  - {id: 2, at: [100, 260], wide_radius: 120, "
                           "short_radius: 20}\n", ""), "missing key `landmarks`", "$"),
    ("missing-start", ("start: {at: [100, 40], heading: 0}\n", ""), "missing key `start`", "$"),
    ("blank-name", ("name: small", 'name: " "'), "expected the world's name", "$.name"),
    ("size-text", ("size: [200, 300]", "size: big"), "size: expected a list", "$.size"),
    ("size-three", ("size: [200, 300]", "size: [200, 300, 5]"), "expected [width, length]", "$.size"),
    ("size-negative", ("size: [200, 300]", "size: [-200, 300]"), "must be positive", "$.size[0]"),
    ("size-zero", ("size: [200, 300]", "size: [200, 0]"), "must be positive", "$.size[1]"),
    ("size-quoted", ("size: [200, 300]", 'size: ["200", 300]'), "expected a number", "$.size[0]"),
    ("size-too-large", ("size: [200, 300]", "size: [200, 1.0e+6]"), "too large", "$.size[1]"),
    ("wall-one-point", ("[[0, 150], [60, 150]]", "[[0, 150]]"), "expected at least 2 entries", "$.walls[0]"),
    ("wall-point-3d", ("[[0, 150], [60, 150]]", "[[0, 150, 1], [60, 150]]"), "a point is [x, y]", "$.walls[0][0]"),
    ("obstacle-both", ("{box: [120, 100, 160, 140]}", "{box: [120, 100, 160, 140], polygon: [[0, 0], [1, 0], [1, 1]]}"),
     "exactly one of `box` or `polygon`", "$.obstacles[0]"),
    ("obstacle-empty", ("{box: [120, 100, 160, 140]}", "{}"), "exactly one of `box` or `polygon`", "$.obstacles[0]"),
    ("obstacle-circle", ("{box: [120, 100, 160, 140]}", "{circle: [140, 120, 20]}"), "unknown key `circle`",
     "$.obstacles[0]"),
    ("box-three", ("box: [120, 100, 160, 140]", "box: [120, 100, 160]"), "a box is [x_min, y_min, x_max, y_max]",
     "$.obstacles[0].box"),
    ("polygon-two", ("polygon: [[150, 200], [190, 220], [170, 240]]", "polygon: [[150, 200], [190, 220]]"),
     "expected at least 3 entries", "$.obstacles[1].polygon"),
    ("landmark-no-id", ("{id: 1, at: [100, 40]}", "{at: [100, 40]}"), "missing key `id`", "$.landmarks[0]"),
    ("landmark-id-fraction", ("{id: 1, at", "{id: 1.5, at"), "expected a whole number", "$.landmarks[0].id"),
    ("landmark-id-text", ("{id: 1, at", "{id: one, at"), "expected a whole number", "$.landmarks[0].id"),
    ("landmark-unknown-key", ("{id: 1, at: [100, 40]}", "{id: 1, at: [100, 40], height: 250}"), "unknown key `height`",
     "$.landmarks[0]"),
    ("wide-radius-negative", ("wide_radius: 120", "wide_radius: -120"), "must be positive",
     "$.landmarks[1].wide_radius"),
    ("start-no-at", ("start: {at: [100, 40], heading: 0}", "start: {heading: 0}"), "missing key `at`", "$.start"),
    ("heading-text", ("heading: 0}", "heading: north}"), "expected a number", "$.start.heading"),
    ("mission-no-route", ("  route: [1, 2]\n", ""), "missing key `route`", "$.mission"),
    ("route-empty", ("route: [1, 2]", "route: []"), "expected at least 1 entries", "$.mission.route"),
    ("route-text", ("route: [1, 2]", "route: [1, two]"), "expected a whole number", "$.mission.route[1]"),
    ("bearing-text", ('{"1-2": 0}', '{"1-2": ahead}'), "expected a number", "$.mission.bearings"),
    ("bearing-not-a-leg", ('{"1-2": 0}', '{"north": 0}'), "`north` is not a leg of the route", "$.mission.bearings"),
    ("mission-unknown-key", ("  route: [1, 2]\n", "  route: [1, 2]\n  final: 2\n"), "unknown key `final`",
     "$.mission"),
]

# What the schema cannot say, each with the reason; the loader refuses it (docs/world.md).
LOADER_ONLY_WORLDS = [
    ("box-inside-out", ("box: [120, 100, 160, 140]", "box: [160, 100, 120, 140]"), "x_min < x_max",
     "an order between two items of one array"),
    ("short-not-smaller", ("short_radius: 20", "short_radius: 130"), "must be smaller than wide_radius",
     "a comparison of two properties"),
    ("landmark-id-twice", ("{id: 2, at: [100, 260]", "{id: 1, at: [100, 260]"), "landmark ID 1 is used twice",
     "uniqueness of one property across the items of a list"),
    ("route-unknown-landmark", ("route: [1, 2]", "route: [1, 3]"), "no landmark has ID 3",
     "a reference from one part of the file to another"),
    ("bearing-of-another-leg", ('{"1-2": 0}', '{"2-1": 0}'), "`2-1` is not a leg of the route",
     "a reference from one part of the file to another"),
    ("start-outside", ("start: {at: [100, 40]", "start: {at: [100, 400]"), "is outside the world",
     "a comparison with `size`"),
    ("landmark-outside", ("{id: 1, at: [100, 40]}", "{id: 1, at: [300, 40]}"), "is outside the world",
     "a comparison with `size`"),
    ("start-in-an-obstacle", ("start: {at: [100, 40]", "start: {at: [140, 120]"), "overlaps a wall or an obstacle",
     "geometry: the robot's footprint against walls and obstacles"),
    ("key-twice", ("name: small\n", "name: small\nname: big\n"), "`name` is given twice",
     "a YAML reader keeps the last of two equal keys: the schema sees one"),
    ("alias", edited(edited(WORLD, ("{id: 1, at: [100, 40]}", "{id: 1, at: &p [100, 40]}")),
                     ("start: {at: [100, 40]", "start: {at: *p")),
     "an alias (*p) is not allowed", "the schema sees the alias's value, written out"),
    ("not-a-number", ("heading: 0}", "heading: .nan}"), "is not a finite number",
     "NaN passes every numeric comparison in JSON Schema"),
    ("whole-number-with-a-point", ("{id: 1, at", "{id: 1.0, at"), "expected a whole number",
     "JSON Schema's integer is any number with no fraction, 1.0 too"),
]

GOOD_WORLDS = [
    ("as-is", WORLD),
    ("no-name-no-mission-no-walls", ("name: small\n", "")),
    ("numbers-as-yaml-writes-them", ("size: [200, 300]", "size: [0xc8, 3.0e+2]")),
    ("name-a-number", ("name: small", "name: 5")),
    ("no-heading", ("start: {at: [100, 40], heading: 0}", "start: {at: [100, 40]}")),
    ("heading-negative-fraction", ("heading: 0}", "heading: -22.5}")),
    ("empty-lists", ("walls:\n  - [[0, 150], [60, 150]]\n", "walls: []\n")),
    ("route-of-one", ("  route: [1, 2]\n  bearings: {\"1-2\": 0}\n", "  route: [1]\n")),
    ("leg-without-bearing", ('bearings: {"1-2": 0}', "bearings: {}")),           # a warning, not an error
]


@pytest.mark.parametrize("change, message, where", [c[1:] for c in BAD_WORLDS], ids=[c[0] for c in BAD_WORLDS])
def test_a_broken_world_is_refused_by_the_loader_and_the_schema(tmp_path, change, message, where):
    text = edited(WORLD, change)
    loader_refuses(load_world, WorldError, str(tmp_path / "w.yaml"), text, message)
    schema_refuses(WORLD_SCHEMA, text, where)


@pytest.mark.parametrize("change, message, why", [c[1:] for c in LOADER_ONLY_WORLDS],
                         ids=[c[0] for c in LOADER_ONLY_WORLDS])
def test_what_only_the_world_loader_checks(tmp_path, change, message, why):
    text = edited(WORLD, change)
    loader_refuses(load_world, WorldError, str(tmp_path / "w.yaml"), text, message)
    assert list(WORLD_SCHEMA.iter_errors(yaml.safe_load(text))) == [], why


@pytest.mark.parametrize("change", [c[1] for c in GOOD_WORLDS], ids=[c[0] for c in GOOD_WORLDS])
def test_a_valid_world_variant_passes_both(tmp_path, change):
    text = edited(WORLD, change)
    assert list(WORLD_SCHEMA.iter_errors(yaml.safe_load(text))) == []
    load_world(str(tmp_path / "w.yaml"), text)


# ---------------------------------------------------------------------------- hardware profiles

PROFILE = """\
name: test robot
period_ms: 100
watchdog_ms: 300
sensors: {port: /dev/ttyS1, baud: 38400, frame: [dist, heading, ir]}
motors: {port: /dev/ttyS2, baud: 38400}
calibration:
  dist: {a: 2034, b: 50, c: 4.5}
  heading: {scale: 45, offset: 0}
"""
LINEAR = ("dist: {a: 2034, b: 50, c: 4.5}", "dist: {kind: linear, scale: 1, offset: 0, max_count: 400}")
TABLE = ("dist: {a: 2034, b: 50, c: 4.5}", "dist: {kind: table, points: [[190, 10], [107, 30], [75, 80]]}")


def without_spec(path, text):
    return load_profile(path, None, text)


def also(first, change):
    """PROFILE with two edits, in order."""
    return edited(edited(PROFILE, first), change)


BAD_PROFILES = [
    ("not-a-mapping", "[1, 2]\n", "expected a mapping", "$"),
    ("unknown-key", ("watchdog_ms:", "watchdog:"), "unknown key `watchdog`", "$"),
    ("missing-sensors", ("sensors: {port: /dev/ttyS1, baud: 38400, frame: [dist, heading, ir]}\n", ""),
     "missing key `sensors`", "$"),
    ("missing-motors", ("motors: {port: /dev/ttyS2, baud: 38400}\n", ""), "missing key `motors`", "$"),
    ("blank-name", ("name: test robot", 'name: ""'), "expected the robot's name", "$.name"),
    ("period-below-10-ms", ("period_ms: 100", "period_ms: 5"), "5 ms is not a control period", "$.period_ms"),
    ("period-negative", ("period_ms: 100", "period_ms: -5"), "must be positive", "$.period_ms"),
    ("period-text", ("period_ms: 100", "period_ms: fast"), "expected a number", "$.period_ms"),
    ("watchdog-too-long", ("watchdog_ms: 300", "watchdog_ms: 3000"), "3000 ms is not a watchdog", "$.watchdog_ms"),
    ("watchdog-zero", ("watchdog_ms: 300", "watchdog_ms: 0"), "must be positive", "$.watchdog_ms"),
    ("sensors-no-frame", (", frame: [dist, heading, ir]", ""), "missing key `frame`", "$.sensors"),
    ("sensors-no-port", ("port: /dev/ttyS1, ", ""), "missing key `port`", "$.sensors"),
    ("motors-no-baud", ("/dev/ttyS2, baud: 38400", "/dev/ttyS2"), "missing key `baud`", "$.motors"),
    ("baud-non-standard", ("/dev/ttyS2, baud: 38400", "/dev/ttyS2, baud: 12345"), "not a standard baud rate",
     "$.motors.baud"),
    ("baud-text", ("/dev/ttyS2, baud: 38400", "/dev/ttyS2, baud: fast"), "expected a whole number", "$.motors.baud"),
    ("port-a-number", ("port: /dev/ttyS1", "port: 5"), "expected a device path", "$.sensors.port"),
    ("port-blank", ("port: /dev/ttyS1", 'port: ""'), "expected a device path", "$.sensors.port"),
    ("frame-empty", ("frame: [dist, heading, ir]", "frame: []"), "expected at least 1 entries", "$.sensors.frame"),
    ("frame-twice", ("frame: [dist, heading, ir]", "frame: [dist, heading, dist]"), "`dist` is listed twice",
     "$.sensors.frame"),
    ("frame-a-number", ("frame: [dist, heading, ir]", "frame: [dist, heading, 3]"), "expected a sensor name",
     "$.sensors.frame[2]"),
    ("motors-with-a-frame", ("/dev/ttyS2, baud: 38400", "/dev/ttyS2, baud: 38400, frame: [dist]"),
     "unknown key `frame`", "$.motors"),
    ("calibration-a-list", ("calibration:\n  dist: {a: 2034, b: 50, c: 4.5}\n  heading: {scale: 45, offset: 0}\n",
                            "calibration: [dist]\n"), "expected a mapping", "$.calibration"),
    ("calibration-empty", ("dist: {a: 2034, b: 50, c: 4.5}", "dist: {}"), "missing key `a`", "$.calibration.dist"),
    ("inverse-missing-c", ("b: 50, c: 4.5", "b: 50"), "missing key `c`", "$.calibration.dist"),
    ("inverse-a-negative", ("a: 2034", "a: -2034"), "the count would rise with distance", "$.calibration.dist"),
    ("inverse-b-negative", ("b: 50", "b: -5"), "b = -5 is negative", "$.calibration.dist"),
    ("inverse-c-negative", ("c: 4.5", "c: -81"), "c = -81 is negative", "$.calibration.dist"),
    ("inverse-a-text", ("a: 2034", "a: many"), "expected a number", "$.calibration.dist"),
    ("inverse-unknown-key", ("c: 4.5}", "c: 4.5, d: 1}"), "unknown key `d`", "$.calibration.dist"),
    ("kind-unknown", ("dist: {a: 2034", "dist: {kind: cubic, a: 2034"), "no calibration kind `cubic`",
     "$.calibration.dist"),
    ("linear-no-max-count", (LINEAR[0], LINEAR[1].replace(", max_count: 400", "")), "missing key `max_count`",
     "$.calibration.dist"),
    ("linear-scale-zero", (LINEAR[0], LINEAR[1].replace("scale: 1", "scale: 0")), "a scale of 0",
     "$.calibration.dist"),
    ("linear-max-count-zero", (LINEAR[0], LINEAR[1].replace("400", "0")), "0 is not a largest count",
     "$.calibration.dist"),
    ("linear-max-count-fraction", (LINEAR[0], LINEAR[1].replace("400", "2.5")), "expected a whole number",
     "$.calibration.dist"),
    ("linear-with-points", (LINEAR[0], LINEAR[1].replace("}", ", points: [[1, 1], [2, 2]]}")),
     "unknown key `points`", "$.calibration.dist"),
    ("table-one-point", (TABLE[0], TABLE[1].replace("[[190, 10], [107, 30], [75, 80]]", "[[190, 10]]")),
     "expected at least 2 entries", "$.calibration.dist"),
    ("table-not-a-list", (TABLE[0], TABLE[1].replace("[[190, 10], [107, 30], [75, 80]]", "190")),
     "expected a list", "$.calibration.dist"),
    ("table-point-of-three", (TABLE[0], TABLE[1].replace("[107, 30]", "[107, 30, 1]")), "a table point is [count, cm]",
     "$.calibration.dist"),
    ("table-fault-count", (TABLE[0], TABLE[1].replace("[75, 80]", "[0, 80]")), "count 0 is a sensor-fault code",
     "$.calibration.dist"),
    ("table-count-fraction", (TABLE[0], TABLE[1].replace("[107, 30]", "[107.5, 30]")), "expected a whole number",
     "$.calibration.dist"),
    ("table-negative-cm", (TABLE[0], TABLE[1].replace("[190, 10]", "[190, -10]")), "-10 cm is no distance",
     "$.calibration.dist"),
    ("compass-scale-zero", ("scale: 45", "scale: 0"), "makes no sectors", "$.calibration.heading"),
    ("compass-scale-over-360", ("scale: 45", "scale: 720"), "makes no sectors", "$.calibration.heading"),
    ("compass-offset-text", ("offset: 0", "offset: north"), "expected a number", "$.calibration.heading"),
]

# What the schema cannot say, each with the reason; the loader refuses it (docs/hardware.md).
LOADER_ONLY_PROFILES = [
    ("table-counts-not-monotonic", also(TABLE, ("[75, 80]", "[120, 80]")), "the count 120 does not continue the falling counts",
     "an order between the items of a list"),
    ("table-count-twice", also(TABLE, ("[107, 30]", "[190, 30]")), "the count 190 is points[0]'s too",
     "an order between the items of a list"),
    ("table-distances-not-monotonic", also(TABLE, ("[75, 80]", "[75, 20]")), "the distance 20 cm does not continue the rising distances",
     "an order between the items of a list"),
    ("compass-scale-not-dividing-360", ("scale: 45", "scale: 50"), "makes no sectors",
     "`multipleOf` says a number is a multiple of another, not that it divides one"),
    ("watchdog-not-longer-than-period", ("watchdog_ms: 300", "watchdog_ms: 100"), "is not longer than the",
     "a comparison of two properties"),
    ("key-twice", ("name: test robot\n", "name: test robot\nname: other\n"), "`name` is given twice",
     "a YAML reader keeps the last of two equal keys: the schema sees one"),
    ("alias", also(("/dev/ttyS1, baud: 38400", "/dev/ttyS1, baud: &b 38400"), ("/dev/ttyS2, baud: 38400", "/dev/ttyS2, baud: *b")),
     "an alias (*b) is not allowed", "the schema sees the alias's value, written out"),
    ("not-a-number", ("offset: 0", "offset: .nan"), "is not a finite number",
     "NaN passes every numeric comparison in JSON Schema"),
    ("whole-number-with-a-point", ("/dev/ttyS2, baud: 38400", "/dev/ttyS2, baud: 38400.0"), "expected a whole number",
     "JSON Schema's integer is any number with no fraction, 38400.0 too"),
]
LOADER_ONLY_PROFILES = [(i, edited(PROFILE, c) if not isinstance(c, str) else c, m, w)
                        for i, c, m, w in LOADER_ONLY_PROFILES]

# With a spec (`pfc hardware --spec`): what depends on the spec's sensors is the loader's alone.
SPEC_ONLY_PROFILES = [
    ("frame-names-no-sensor", ("frame: [dist, heading, ir]", "frame: [dist, headng, ir]"), "no sensor `headng`"),
    ("frame-misses-a-sensor", ("frame: [dist, heading, ir]", "frame: [dist, heading]"), "`ir` is missing from the frame"),
    ("no-calibration", ("  heading: {scale: 45, offset: 0}\n", ""), "no calibration for compass sensor `heading`"),
    ("compass-given-a-distance-calibration", ("heading: {scale: 45, offset: 0}", "heading: {a: 1, b: 2, c: 3}"),
     "unknown key `a`"),
    ("compass-given-a-table", ("heading: {scale: 45, offset: 0}", "heading: {kind: table, points: [[1, 0], [8, 315]]}"),
     "unknown key `kind`"),
    ("a-receiver-calibrated", ("  heading: {scale: 45, offset: 0}\n", "  heading: {scale: 45}\n  ir: {scale: 1}\n"),
     "nothing to calibrate"),
]

GOOD_PROFILES = [
    ("as-is", PROFILE),
    ("least", "sensors: {port: loop://, baud: 9600, frame: [dist]}\nmotors: {port: 'socket://robot:7000', baud: 9600}\n"),
    ("inverse-named", ("dist: {a: 2034", "dist: {kind: inverse, a: 2034")),
    ("linear", LINEAR),
    ("linear-falling-no-offset", ("dist: {a: 2034, b: 50, c: 4.5}", "dist: {kind: linear, scale: -0.5, max_count: 255}")),
    ("table-falling-counts", TABLE),
    ("table-rising-counts", ("dist: {a: 2034, b: 50, c: 4.5}", "dist: {kind: table, points: [[1, 2], [1000, 400.5]]}")),
    ("any-sensor-names-without-a-spec", ("frame: [dist, heading, ir]", "frame: [back, skim]")),
    ("compass-39-sectors", ("scale: 45", f"scale: {360 / 39!r}")),
    ("name-a-number", ("name: test robot", "name: 7")),
]


@pytest.mark.parametrize("text, message, where", [c[1:] for c in BAD_PROFILES], ids=[c[0] for c in BAD_PROFILES])
def test_a_broken_profile_is_refused_by_the_loader_and_the_schema(tmp_path, text, message, where):
    text = edited(PROFILE, text)
    loader_refuses(without_spec, YamlError, str(tmp_path / "hw.yaml"), text, message)
    schema_refuses(HARDWARE_SCHEMA, text, where)


@pytest.mark.parametrize("text, message, why", [c[1:] for c in LOADER_ONLY_PROFILES],
                         ids=[c[0] for c in LOADER_ONLY_PROFILES])
def test_what_only_the_profile_loader_checks(tmp_path, text, message, why):
    loader_refuses(without_spec, YamlError, str(tmp_path / "hw.yaml"), text, message)
    assert list(HARDWARE_SCHEMA.iter_errors(yaml.safe_load(text))) == [], why


@pytest.mark.parametrize("change, message", [c[1:] for c in SPEC_ONLY_PROFILES], ids=[c[0] for c in SPEC_ONLY_PROFILES])
def test_what_only_the_profile_loader_checks_against_a_spec(tmp_path, quadruped, change, message):
    """The schema cannot know the spec's sensors: names, kinds and which need a calibration."""
    text = edited(PROFILE, change)
    load_profile(str(tmp_path / "hw.yaml"), None, text)              # the format is fine
    assert list(HARDWARE_SCHEMA.iter_errors(yaml.safe_load(text))) == []
    loader_refuses(lambda path, text: load_profile(path, quadruped, text), YamlError, str(tmp_path / "hw.yaml"),
                   text, message)


@pytest.mark.parametrize("change", [c[1] for c in GOOD_PROFILES], ids=[c[0] for c in GOOD_PROFILES])
def test_a_valid_profile_variant_passes_both(tmp_path, change):
    text = edited(PROFILE, change)
    assert list(HARDWARE_SCHEMA.iter_errors(yaml.safe_load(text))) == []
    profile = load_profile(str(tmp_path / "hw.yaml"), None, text)
    assert list(HARDWARE_SCHEMA.iter_errors(profile)) == []            # the JSON `pfc hardware -o` writes


@pytest.mark.parametrize("doc, validator, load", [
    ("world.md", WORLD_SCHEMA, lambda path, text: load_world(path, text)),
    ("hardware.md", HARDWARE_SCHEMA, without_spec),
], ids=["world", "hardware"])
def test_the_complete_example_of_each_reference_passes_both(tmp_path, doc, validator, load):
    """The docs' examples are loaded, so the docs cannot rot."""
    text = (ROOT / "docs" / doc).read_text().split("## A complete example", 1)[1]
    example = text.split("```yaml\n", 1)[1].split("```", 1)[0]
    assert list(validator.iter_errors(yaml.safe_load(example))) == []
    load(str(tmp_path / "example.yaml"), example)
