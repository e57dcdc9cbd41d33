"""`pfc hardware`: a profile's every problem positioned, exit 1; a good one becomes the robot's JSON."""

import json
import re

import pytest

from conftest import ROOT, run_pfc, write

GOOD = (ROOT / "specs/hardware/quadruped.yaml").read_text()
SPEC = "specs/quadruped.pf"

BAD = [
    (GOOD.replace("/dev/ttyS1\n  baud: 38400", "/dev/ttyS1\n  baud: fast"), 9, 9,
     "sensors.baud: expected a whole number, not `fast`"),
    (GOOD.replace("port: /dev/ttyS2", 'port: ""'), 12, 9, "motors.port: expected a device path or a pyserial URL"),
    (GOOD.replace("/dev/ttyS2\n  baud: 38400", "/dev/ttyS2\n  baud: 12345"), 13, 9,
     "motors.baud: 12345 is not a standard baud rate"),
    (GOOD.replace("period_ms: 200", "period_ms: -5"), 5, 12, "period_ms: must be positive, not -5"),
    (GOOD.replace("watchdog_ms: 600", "watchdog_ms: .nan"), 6, 14, "watchdog_ms: `.nan` is not a finite number"),
    (GOOD.replace("watchdog_ms: 600", "watchdog: 600"), 6, 1, "unknown key `watchdog`"),
    (GOOD.replace("frame: [dist, heading, ir]", "frame: [dist, heading, ir, dist]"), 10, 30,
     "sensors.frame[3]: sensor `dist` is listed twice"),
    (GOOD.replace("frame: [dist, heading, ir]", "frame: [dist, headng, ir]"), 10, 17,
     "sensors.frame: the spec has no sensor `headng`"),
    (GOOD.replace("frame: [dist, heading, ir]", "frame: [dist, ir]"), 10, 10,
     "sensors.frame: sensor `heading` is missing from the frame"),
    (GOOD.replace("dist: {a: 2034, b: 50, c: 4.5}", "dist: {a: 2034, b: 50}"), 16, 9, "calibration.dist: missing key `c`"),
    (GOOD.replace("heading: {scale: 45, offset: 0}", "ir: {scale: 1}"), 18, 7,
     "calibration.ir: landmark receivers send IDs and beams: nothing to calibrate"),
    (GOOD.replace("motors:\n  port: /dev/ttyS2\n  baud: 38400\n", ""), 4, 1, "missing key `motors`"),
    ("sensors: [1, 2]\nmotors: {port: x, baud: 9600}\n", 1, 10, "sensors: expected a mapping of keys to values"),
    ("sensors: {port: x, baud: 9600\n", 2, 1, "not valid YAML"),
    ("", 1, 1, "the hardware profile file is empty"),
    (GOOD.replace("port: /dev/ttyS1", "port: 5"), 8, 9, "sensors.port: expected a device path or a pyserial URL"),
    (GOOD.replace("name: quadruped on L-card+", "name: [1]"), 4, 7, "name: expected the robot's name"),
    # issue 13, 11: profiles that passed and then crashed `pfc emulate` or made the watchdog useless
    (GOOD.replace("scale: 45", "scale: 0"), 18, 20, "calibration.heading.scale: a compass scale of 0 degrees makes no sectors"),
    (GOOD.replace("scale: 45", "scale: 50"), 18, 20, "calibration.heading.scale: a compass scale of 50 degrees makes no sectors"),
    (GOOD.replace("watchdog_ms: 600", "watchdog_ms: 1000000000"), 6, 14, "watchdog_ms: 1e+09 ms is not a watchdog"),
    (GOOD.replace("watchdog_ms: 600", "watchdog_ms: 150"), 6, 14,
     "watchdog_ms: a 150 ms watchdog is not longer than the 200 ms period"),
    (GOOD.replace("period_ms: 200", "period_ms: 0.0001"), 5, 12, "period_ms: 0.0001 ms is not a control period"),
    (GOOD.replace("watchdog_ms: 600", "watchdog_ms: 60").replace("period_ms: 200", "#"), 6, 14,
     "watchdog_ms: a 60 ms watchdog is not longer than the 200 ms period"),        # the spec's period, then
    (GOOD.replace("a: 2034", "a: -2034"), 16, 13, "calibration.dist.a: a = -2034: the count would rise with distance"),
    # found by attack: b < 0 calibrated the fault codes 0 and -1 as distances, c < 0 every count
    (GOOD.replace("b: 50", "b: -5"), 16, 22, "calibration.dist.b: b = -5 is negative: the sensor-fault counts"),
    (GOOD.replace("c: 4.5", "c: -81"), 16, 29, "calibration.dist.c: c = -81 is negative: any count"),
]


@pytest.mark.parametrize("text, line, col, message", BAD, ids=[m.split(":")[0] + str(i) for i, (*_, m) in enumerate(BAD)])
def test_bad_profiles_get_positioned_errors(tmp_path, text, line, col, message):
    path = write(tmp_path, text, "hw.yaml")
    r = run_pfc("hardware", path, "--spec", SPEC)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert re.search(rf"{re.escape(path)}:{line}:{col}: error\[Y\d{{4}}\]: {re.escape(message)}", r.stderr), r.stderr


def test_a_good_profile_becomes_the_json_the_robot_reads(tmp_path):
    out = tmp_path / "hw.json"
    r = run_pfc("hardware", "specs/hardware/quadruped.yaml", "--spec", SPEC, "-o", str(out))
    assert r.returncode == 0, r.stderr
    profile = json.loads(out.read_text())
    assert profile["sensors"] == {"port": "/dev/ttyS1", "baud": 38400, "frame": ["dist", "heading", "ir"]}
    assert profile["motors"] == {"port": "/dev/ttyS2", "baud": 38400}
    assert profile["calibration"]["dist"] == {"a": 2034, "b": 50, "c": 4.5}
    assert (profile["period_ms"], profile["watchdog_ms"]) == (200, 600)
    from pfc.runtime.drivers import load_profile
    assert load_profile(str(out)) == profile          # what the robot's run loop accepts


@pytest.mark.parametrize("change, message", [
    (("scale: 45", "scale: 0"), "`calibration.heading.scale`: a compass scale of 0 degrees makes no sectors"),
    (("watchdog_ms: 600", "watchdog_ms: 1000000000"), "`watchdog_ms`: 1e+09 ms is not a watchdog"),
    (("period_ms: 200", "period_ms: 0.0001"), "`period_ms`: 0.0001 ms is not a control period"),
    (("b: 50", "b: -5"), "`calibration.dist.b`: b = -5 is negative"),
    (("c: 4.5", "c: -81"), "`calibration.dist.c`: c = -81 is negative"),
    # the robot has no pfc to type-check its ports: its own check does
    (("baud: 38400", "baud: fast"), "`sensors.baud`: fast is not a standard baud rate"),
    (("baud: 38400", "baud: 12345"), "`sensors.baud`: 12345 is not a standard baud rate"),
    (("port: /dev/ttyS1", "port: 5"), "`sensors` needs a `port`: a device path or a pyserial URL"),
])
def test_the_robot_refuses_the_same_profiles_before_it_drives(tmp_path, change, message):
    """The compiled package has no pfc: its own check applies the same limits (drivers.limits)."""
    import subprocess
    import sys
    path = write(tmp_path, GOOD.replace(*change), "hw.yaml")
    done = subprocess.run([sys.executable, "-m", "quadruped", "--hardware", path], cwd=ROOT / "generated",
                          capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"error: {path}: {message}" in done.stderr, done.stderr


def test_the_period_the_run_loop_would_use_is_checked_when_it_comes_from_the_spec(tmp_path):
    """Found by attack: a profile without `period_ms` passed whatever the spec's period (4 s, 1 ms),
    though that is the period the run loop then runs at."""
    from types import SimpleNamespace

    from conftest import MINI
    from pfc.runtime.drivers import load_profile
    profile = re.sub(r"(period|watchdog)_ms: .*\n", "", GOOD)
    for period in (4000, 1):
        spec = write(tmp_path, MINI.replace("period 100 ms", f"period {period} ms"), "slow.pf")
        hw = write(tmp_path, profile.replace("[dist, heading, ir]", "[dist]").replace(
            "  heading: {scale: 45, offset: 0}\n", ""), "hw.yaml")
        r = run_pfc("hardware", hw, "--spec", spec)
        assert r.returncode == 1 and "Traceback" not in r.stderr
        assert f"error[Y0504]: period_ms: the spec's period of {period} ms is not a control period" in r.stderr, \
            r.stderr
        tables = SimpleNamespace(SENSORS=(("dist", "distance", 3, None, None),), PERIOD_MS=period)
        with pytest.raises(ValueError, match=f"the spec's period of {period} ms is not a control period"):
            load_profile(hw, tables)


# issue 16: two more calibration kinds for distance sensors, `kind: linear` and `kind: table`
INVERSE = "dist: {a: 2034, b: 50, c: 4.5}"
TABLE = "dist: {kind: table, points: [[190, 10], [107, 30], [75, 80]]}"


@pytest.mark.parametrize("calibration, at, message, hint", [
    (TABLE.replace("[75, 80]", "[120, 80]"), "[120, 80]", "calibration.dist.points[2]: the count 120 does not continue "
     "the falling counts before it", "each strictly rise or strictly fall from point to point (points[1] is [107, 30.0])"),
    (TABLE.replace("[107, 30]", "[190, 30]"), "[190, 30]", "calibration.dist.points[1]: the count 190 is points[0]'s too",
     "strictly rise or strictly fall"),
    (TABLE.replace("[75, 80]", "[75, 20]"), "[75, 20]", "calibration.dist.points[2]: the distance 20 cm does not "
     "continue the rising distances before it", "strictly rise or strictly fall"),
    (TABLE.replace("[75, 80]", "[0, 80]"), "[0, 80]", "calibration.dist.points[2]: count 0 is a sensor-fault code",
     "a table's counts are 1 or more"),
    (TABLE.replace("[[190, 10], [107, 30], [75, 80]]", "[[190, 10]]"), "[[", "calibration.dist.points: expected at "
     "least 2 entries, not 1", None),
    (INVERSE.replace("{a: 2034", "{kind: tabel, a: 2034"), "tabel", "calibration.dist.kind: no calibration kind `tabel`",
     "did you mean `table`?"),
    ("dist: {kind: linear, scale: 0, max_count: 255}", "0", "calibration.dist.scale: a scale of 0", "cm per count"),
    ("dist: {kind: linear, scale: 1, max_count: 0}", "0}", "calibration.dist.max_count: 0 is not a largest count",
     "the largest count the sensor sends"),
    ("dist: {kind: linear, scale: 1}", "{", "calibration.dist: missing key `max_count`", None),
])
def test_a_bad_table_or_linear_calibration_is_said_at_its_place_with_a_hint(tmp_path, calibration, at, message, hint):
    path = write(tmp_path, GOOD.replace(INVERSE, calibration), "hw.yaml")
    r = run_pfc("hardware", path, "--spec", SPEC)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    col = len("  ") + calibration.index(at) + 1                 # the line is `  dist: {...}`, line 16
    head, source, caret, *rest = r.stderr.split(f"{path}:16:{col}: error", 1)[1].splitlines()
    assert message in head and source.strip() == calibration and caret.index("^") == len("  ") + col - 1, r.stderr
    assert (hint in rest[0]) if hint else not rest[0].strip().startswith("hint:"), r.stderr


@pytest.mark.parametrize("calibration, expected", [
    (TABLE, {"kind": "table", "points": [[190, 10], [107, 30], [75, 80]]}),
    ("dist: {kind: linear, scale: 1, max_count: 400}", {"kind": "linear", "scale": 1, "max_count": 400}),
    ("dist: {kind: inverse, a: 2034, b: 50, c: 4.5}", {"kind": "inverse", "a": 2034, "b": 50, "c": 4.5}),
])
def test_a_linear_or_table_profile_becomes_json_the_robot_accepts(tmp_path, calibration, expected):
    from types import SimpleNamespace

    from pfc.runtime.drivers import load_profile
    out = tmp_path / "hw.json"
    r = run_pfc("hardware", write(tmp_path, GOOD.replace(INVERSE, calibration), "hw.yaml"), "--spec", SPEC,
                "-o", str(out))
    assert r.returncode == 0, r.stderr
    profile = json.loads(out.read_text())
    assert profile["calibration"]["dist"] == expected
    tables = SimpleNamespace(SENSORS=(("dist", "distance", 8, None, None), ("heading", "compass", 1, None, None),
                                      ("ir", "landmark", 7, None, None)), PERIOD_MS=200)
    assert load_profile(str(out), tables) == profile            # what the robot's run loop accepts


@pytest.mark.parametrize("calibration, message", [
    ({"kind": "table", "points": [[190, 10], [107, 30], [120, 80]]},
     "`calibration.dist.points[2]`: the count 120 does not continue the falling counts before it"),
    ({"kind": "table", "points": [[190, 10], [-1, 80]]}, "`calibration.dist.points[1]`: count -1 is a sensor-fault code"),
    ({"kind": "table", "points": [[190, 10], [107, "far"]]}, "`calibration.dist.points[1]`: [107, 'far'] is not a "
     "[count, cm] point"),
    ({"kind": "table", "points": "190"}, "`calibration.dist.points`: a table needs at least 2 [count, cm] points"),
    ({"kind": "linear", "scale": 1}, "`calibration.dist` needs max_count for the distance sensor (linear calibration)"),
    ({"kind": "linear", "scale": 1, "max_count": True}, "`calibration.dist.max_count`: True is not a largest count"),
    ({"kind": "cubic"}, "`calibration.dist.kind`: 'cubic' is not a calibration kind"),
])
def test_the_robot_refuses_the_same_tables_and_linear_calibrations(calibration, message):
    """The robot reads JSON pfc did not check: drivers.limits() says the same, without positions."""
    from types import SimpleNamespace

    from pfc.runtime.drivers import check_profile
    tables = SimpleNamespace(SENSORS=(("dist", "distance", 8, None, None),), PERIOD_MS=200)
    profile = {"sensors": {"port": "loop://", "frame": ["dist"]}, "motors": {"port": "loop://"},
               "calibration": {"dist": calibration}}
    with pytest.raises(ValueError) as caught:
        check_profile(profile, tables)
    assert str(caught.value).startswith(message), caught.value
