"""`pfc test` and pfc/scenario.py: the shipped scenarios pass on the compiled specs; a wrong
expectation fails with its place, tick, what was expected and what the controller did; a bad
scenario file gets positioned diagnostics with codes (and the schema refuses it too), never a
traceback; world runs, `-k` and the recorder API."""

import json
import re
from importlib import resources

import pytest
import yaml
from jsonschema import Draft202012Validator

from conftest import ROOT, run_pfc
from pfc.lang.loader import load
from pfc.scenario import default_paths, level_distance, load_suite, run_suite
from pfc.sim.engine import compiled_controller
from pfc.yamlfile import YamlError

SCHEMA = json.loads((resources.files("pfc.schemas") / "scenario.schema.json").read_text(encoding="utf-8"))
VALIDATOR = Draft202012Validator(SCHEMA)
SHIPPED = sorted(ROOT.glob("specs/scenarios/*.yaml"))
SPECS = ["quadruped", "hexapod", "wheeled"]


@pytest.fixture(scope="module")
def quadruped():
    loaded = load(str(ROOT / "specs" / "quadruped.pf"))
    return compiled_controller(loaded.spec, loaded.sources)


def scenario_count(spec: str) -> int:
    return sum(len(yaml.safe_load(open(p))["scenarios"]) for p in default_paths(str(ROOT / "specs" / f"{spec}.pf")))


@pytest.mark.parametrize("spec", SPECS)
def test_the_shipped_scenarios_pass(spec):
    r = run_pfc("test", f"specs/{spec}.pf")
    n = scenario_count(spec)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    assert len([x for x in lines if x.startswith("PASS ")]) == n and lines[-1] == f"{n} passed, 0 failed"


def test_every_spec_has_scenarios_and_the_paper_example_is_among_them():
    assert {p.name.split(".")[0] for p in SHIPPED} == set(SPECS)
    text = (ROOT / "specs/scenarios/quadruped.yaml").read_text()
    example = next(s for s in yaml.safe_load(text)["scenarios"] if "paper's example" in s["name"])
    assert example["start"]["strides"][0] - example["start"]["strides"][1] <= -3          # right_much
    assert example["steps"][0]["expect"]["direction"] == "F" and example["steps"][0]["expect"]["behavior"] == "LeftTurn"


def test_the_schema_is_valid_draft_2020_12_and_every_shipped_file_passes_it():
    Draft202012Validator.check_schema(SCHEMA)
    assert SCHEMA["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    for path in SHIPPED:
        assert list(VALIDATOR.iter_errors(yaml.safe_load(path.read_text()))) == [], path
        assert path.read_text().startswith("# yaml-language-server: $schema=../../pfc/schemas/scenario.schema.json\n")


BASE = """\
mission: {route: [1, 2], bearings: {"1-2": 0}}
readings:
  clear: {dist: [80, 80, 80, 80, 80, 80, 80, 80], heading: 0, ir: [null, null, null, null, null, null, null]}
scenarios:
  - name: clear ahead
    start: {strides: [5, 5]}
    steps:
      - reading: clear
        dist[3]: near
        ticks: 2
        expect: {direction: L, behavior: LeftRotate, states: {Avoid: RotateLeft}, events: [], potential: {L: 9}}
"""

# (id, (old, new), what the loader says, its code, where the schema says it: a JSON path prefix)
BAD = [
    ("no-scenarios", ("scenarios:", "scenario:"), "unknown key `scenario`", "Y0201", "$"),
    ("negative-distance", ("dist: [80, 80,", "dist: [-80, 80,"), "cm is no distance", "Y0703",
     "$.readings.clear.dist"),
    ("bad-beam", ("ir: [null,", "ir: [{beam: narrow, id: 2},"), "no beam `narrow`", "Y0703", "$.readings.clear.ir"),
    ("ticks-zero", ("ticks: 2", "ticks: 0"), "a step repeats 1", "Y0302", "$.scenarios[0].steps[0]"),
    ("strides-of-three", ("strides: [5, 5]", "strides: [5, 5, 5]"), "strides are [left, right]", "Y0301",
     "$.scenarios[0].start.strides"),
    ("unknown-expect-key", ("expect: {", "expect: {colour: red, "), "unknown key `colour`", "Y0201",
     "$.scenarios[0].steps[0]"),
    ("neither-steps-nor-run", ("    start: {strides: [5, 5]}\n    steps:\n      - reading: clear\n        dist[3]: near\n"
                               "        ticks: 2\n        expect: {direction: L, behavior: LeftRotate, states: {Avoid: "
                               "RotateLeft}, events: [], potential: {L: 9}}\n", ""), "needs `steps`, a `run`",
     "Y0203", "$.scenarios[0]"),
    ("arbiter-unknown", ("mission:", "arbiter: votes\nmission:"), "no arbiter `votes`", "Y0704", "$.arbiter"),
    ("potential-not-a-number", ("{L: 9}", "{L: high}"), "expected a whole number", "Y0301",
     "$.scenarios[0].steps[0]"),
]

# What the schema cannot know: the spec's names and sensor sizes, and references within the file.
LOADER_ONLY = [
    ("unknown-reading", ("reading: clear", "reading: claer"), "no reading set `claer`", "Y0701", "`clear`"),
    ("too-few-distances", ("dist: [80, 80, 80, 80, 80, 80, 80, 80]", "dist: [80, 80]"), "`dist` has 8 elements, not 2",
     "Y0703", None),
    ("unknown-sensor", ("heading: 0,", "heading: 0, sonar: 3,"), "the spec has no sensor `sonar`", "Y0702",
     "its sensors are dist, heading, ir"),
    ("missing-sensor", ("heading: 0, ", ""), "no reading for `heading`", "Y0702", "every sensor of the spec"),
    ("unknown-level", ("dist[3]: near", "dist[3]: nera"), "`dist` has no level `nera`", "Y0703", "`near`"),
    ("no-such-element", ("dist[3]: near", "dist[8]: near"), "`dist` has no element 8", "Y0703", None),
    ("unknown-command", ("behavior: LeftRotate", "behavior: LeftRotat"), "no command `LeftRotat`", "Y0704",
     "`LeftRotate`"),
    ("unknown-state", ("Avoid: RotateLeft", "Avoid: Rotat"), "module `Avoid` has no state `Rotat`", "Y0704", None),
    ("unknown-module", ("Avoid: RotateLeft", "Avodi: RotateLeft"), "no module `Avodi`", "Y0704", "`Avoid`"),
    ("unknown-direction", ("direction: L", "direction: LL"), "no direction `LL`", "Y0704", None),
    ("unknown-event", ("events: []", "events: [gaol]"), "no event `gaol`", "Y0704", "`goal`"),
    ("stride-out-of-range", ("strides: [5, 5]", "strides: [0, 11]"), "the spec's are 1 .. 10", "Y0302", None),
    ("same-name", ("scenarios:\n", "scenarios:\n  - {name: clear ahead, steps: [clear]}\n"),
     "already named `clear ahead`", "Y0705", None),
]


def test_a_mission_for_a_spec_without_one_is_refused_at_its_place(tmp_path):
    """wheeled.pf declares no mission: its controller would take a scenario's and ignore it."""
    loaded = load(str(ROOT / "specs" / "wheeled.pf"))
    package = compiled_controller(loaded.spec, loaded.sources)
    text = (ROOT / "specs/scenarios/wheeled.yaml").read_text()
    assert "mission" not in yaml.safe_load(text)
    load_suite(str(tmp_path / "s.yaml"), package.tables, text)      # as shipped: fine
    text = text.replace("\nreadings:\n", "\nmission: {route: [1, 2]}\n\nreadings:\n", 1)
    with pytest.raises(YamlError) as caught:
        load_suite(str(tmp_path / "s.yaml"), package.tables, text)
    [d] = caught.value.diagnostics
    assert (d.code, d.span.line) == ("Y0704", text.splitlines().index("mission: {route: [1, 2]}") + 1)
    assert d.message == "mission: the spec declares no mission: its controller would ignore this one"
    assert "mission { ... }" in d.hint


def edited(change) -> str:
    old, new = change
    assert BASE.count(old) == 1, old
    return BASE.replace(old, new)


def refused(package, tmp_path, text, message, code):
    path = str(tmp_path / "s.yaml")
    with pytest.raises(YamlError) as caught:
        load_suite(path, package.tables, text)
    found = caught.value.diagnostics
    assert all(d.span is not None and d.span.path == path and re.fullmatch(r"[YE]\d{4}", d.code or "") for d in found)
    hit = [d for d in found if message in d.message]
    assert hit and hit[0].code == code, [(d.code, d.message) for d in found]
    assert "^" in hit[0].render(text)
    return hit[0]


def test_the_base_file_passes_both(quadruped, tmp_path):
    assert list(VALIDATOR.iter_errors(yaml.safe_load(BASE))) == []
    suite = load_suite(str(tmp_path / "s.yaml"), quadruped.tables, BASE)
    assert [r.passed for r in run_suite(quadruped, suite)] == [True]


@pytest.mark.parametrize("change, message, code, where", [c[1:] for c in BAD], ids=[c[0] for c in BAD])
def test_a_broken_file_is_refused_by_the_loader_and_the_schema(quadruped, tmp_path, change, message, code, where):
    text = edited(change)
    refused(quadruped, tmp_path, text, message, code)
    errors = list(VALIDATOR.iter_errors(yaml.safe_load(text)))
    assert errors, "the schema accepts it"
    assert where is None or any(e.json_path.startswith(where) for e in errors), [(e.json_path, e.message) for e in errors]


@pytest.mark.parametrize("change, message, code, hint", [c[1:] for c in LOADER_ONLY], ids=[c[0] for c in LOADER_ONLY])
def test_what_only_the_loader_checks(quadruped, tmp_path, change, message, code, hint):
    text = edited(change)
    assert list(VALIDATOR.iter_errors(yaml.safe_load(text))) == []
    found = refused(quadruped, tmp_path, text, message, code)
    assert hint is None or hint in (found.hint or ""), found.hint


def test_a_wrong_expectation_fails_with_place_tick_expected_and_got(tmp_path):
    text = edited(("behavior: LeftRotate", "behavior: GoForward"))
    (tmp_path / "s.yaml").write_text(text)
    r = run_pfc("test", "specs/quadruped.pf", str(tmp_path / "s.yaml"))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "FAIL clear ahead" and lines[-1] == "0 passed, 1 failed"
    line = text.splitlines().index(next(x for x in text.splitlines() if "GoForward" in x)) + 1
    assert lines[1] == f"  {tmp_path / 's.yaml'}:{line}: scenario clear ahead, tick 2: expected behavior GoForward, " \
                       "got LeftRotate"
    assert lines[2].startswith("  mode Blindness; Avoid in RotateLeft, Compass in Lead, LMnavi in None; strides 5 5")
    assert lines[3].split() == ["F", "FL", "L", "BL", "B", "BR", "R", "FR"]
    assert lines[-2].split() == ["F", "-10", "-5", "9", "4", "-10", "-5", "-5", "-10"]     # F(i) in direction order


def test_a_bad_file_gets_positioned_diagnostics_and_exit_1(tmp_path):
    (tmp_path / "bad.yaml").write_text(edited(("behavior: LeftRotate", "behavior: LeftRotat")))
    (tmp_path / "broken.yaml").write_text("scenarios: [\n")
    r = run_pfc("test", "specs/quadruped.pf", str(tmp_path / "bad.yaml"), str(tmp_path / "broken.yaml"))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert f"{tmp_path / 'bad.yaml'}:11:42: error[Y0704]: scenarios[0].steps[0].expect.behavior: the spec has no " \
           "command `LeftRotat`" in r.stderr
    assert "hint: did you mean `LeftRotate`?" in r.stderr
    assert f"{tmp_path / 'broken.yaml'}:2:1: error[Y0101]" in r.stderr
    assert r.stdout.splitlines()[-1] == "0 passed, 0 failed, 2 invalid files"


def test_usage_errors_exit_2(tmp_path):
    assert run_pfc("test", "specs/quadruped.pf", str(tmp_path / "none.yaml")).returncode == 2
    (tmp_path / "lonely.pf").write_text((ROOT / "specs/wheeled.pf").read_text())
    r = run_pfc("test", str(tmp_path / "lonely.pf"))
    assert r.returncode == 2 and "none beside" in r.stderr
    r = run_pfc("test", "specs/quadruped.pf", "-k", "no such scenario")
    assert r.returncode == 2 and "no scenario's name contains" in r.stderr


def test_k_selects_scenarios_by_name():
    r = run_pfc("test", "specs/quadruped.pf", "specs/scenarios/quadruped.yaml", "-k", "TABLE 1")
    assert r.returncode == 0
    names = [x[5:] for x in r.stdout.splitlines() if x.startswith("PASS ")]
    assert len(names) == 3 and all(n.startswith("Table 1:") for n in names)


RUN = """\
scenarios:
  - name: a short walk
    run:
      world: worlds/corridor.yaml
      max_time: 4
      expect: {reached_goal: false, outcome: timeout, collisions: 0, ticks: {at_most: 20}, final_mode: Blindness}
"""


def test_a_world_run_scenario(quadruped, tmp_path):
    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds/corridor.yaml").write_text((ROOT / "specs/worlds/paper_corridor.yaml").read_text())
    (tmp_path / "runs.yaml").write_text(RUN)
    r = run_pfc("test", "specs/quadruped.pf", str(tmp_path / "runs.yaml"))
    assert r.returncode == 0 and r.stdout.splitlines() == ["PASS a short walk", "1 passed, 0 failed"], r.stdout + r.stderr
    path = str(tmp_path / "runs.yaml")
    [result] = run_suite(quadruped, load_suite(path, quadruped.tables, RUN.replace("goal: false", "goal: true")))
    assert result.report().splitlines()[:3] == [
        "FAIL a short walk",
        f"  {path}:6: scenario a short walk, world run (worlds/corridor.yaml, seed 0): expected reached_goal true, "
        "got false"] + result.report().splitlines()[2:3]
    assert result.report().splitlines()[2].startswith("  metrics: reached_goal false, time_s 4, ticks 20, collisions 0,")
    (tmp_path / "worlds/corridor.yaml").write_text("size: [200, 900]\nlandmarks: []\n")
    with pytest.raises(YamlError) as caught:
        load_suite(path, quadruped.tables, RUN)
    [d] = caught.value.diagnostics
    assert (d.span.path, d.span.line, d.code, d.message) == (str(tmp_path / "worlds/corridor.yaml"), 1, "Y0203",
                                                              "missing key `start`")


def test_the_recorder_sees_every_tick_of_every_scenario(quadruped, tmp_path):
    class Recorder:
        def __init__(self):
            self.log = []

        def begin(self, package, mission=None):
            self.log.append(("begin", package))

        def tick(self, readings, decision):
            self.log.append((readings["dist"][3], decision.behavior))

    text = BASE + "  - {name: then clear, steps: [clear]}\n" + RUN.split("\n", 1)[1].replace("max_time: 4", "max_time: 1")
    (tmp_path / "worlds").mkdir()
    (tmp_path / "worlds/corridor.yaml").write_text((ROOT / "specs/worlds/paper_corridor.yaml").read_text())
    suite = load_suite(str(tmp_path / "s.yaml"), quadruped.tables, text)
    recorder = Recorder()
    results = run_suite(quadruped, suite, recorder)
    assert [r.passed for r in results] == [True, True, True]
    log = recorder.log
    assert log[:5] == [("begin", quadruped), (22.5, "LeftRotate"), (22.5, "LeftRotate"), ("begin", quadruped),
                       (80, "GoForward")]
    assert log[5] == ("begin", quadruped) and len(log) == 6 + 5
    assert [r.name for r in run_suite(quadruped, suite, select="THEN")] == ["then clear"]


def test_a_reading_the_controller_refuses_fails_the_scenario(quadruped, tmp_path):
    suite = load_suite(str(tmp_path / "s.yaml"), quadruped.tables, edited(("heading: 0", "heading: 1.0e+10")))
    [result] = run_suite(quadruped, suite)
    assert not result.passed and "tick 1: the controller refused the reading" in result.report()


@pytest.mark.parametrize("spec", SPECS)
def test_each_level_name_reads_as_that_level(spec):
    """A level name stands for a distance the controller classifies into that very level."""
    loaded = load(str(ROOT / "specs" / f"{spec}.pf"))
    t = compiled_controller(loaded.spec, loaded.sources).tables
    from bisect import bisect_right
    for k, (name, kind, _, thresholds, _) in enumerate(t.SENSORS):
        if kind == "distance":
            for j, level in enumerate(t.LEVEL_NAMES[k]):
                cm = level_distance(t, k, j)
                assert bisect_right(thresholds, cm) == j, (name, level, cm)
                assert t.SENSOR_RANGES[k] is None or t.SENSOR_RANGES[k][0] <= cm <= t.SENSOR_RANGES[k][1]


def test_scenario_runs_are_a_source_of_coverage(tmp_path):
    """`pfc test --coverage` saves what the scenarios exercised; `pfc coverage --from` reads it:
    every state a scenario of specs/scenarios/quadruped.yaml expects was exercised."""
    import json
    import re
    saved = tmp_path / "scenarios.json"
    r = run_pfc("test", "specs/quadruped.pf", "specs/scenarios/quadruped.yaml", "--coverage", str(saved))
    assert r.returncode == 0, r.stdout + r.stderr
    r = run_pfc("coverage", "specs/quadruped.pf", "--from", str(saved), "--json")
    assert r.returncode == 0, r.stderr
    status = {(i["category"], i["name"]): i["status"] for i in json.loads(r.stdout)["items"]}
    text = (ROOT / "specs/scenarios/quadruped.yaml").read_text(encoding="utf-8")
    expected = {f"{m}.{s}" for block in re.findall(r"states: \{([^}]*)\}", text)
                for m, s in re.findall(r"(\w+): (\w+)", block)}
    assert expected and all(status[("states", name)] == "hit" for name in expected), expected
