"""pfc coverage: the recorder's counts against hand-worked runs, merging, the proof of what no
run can reach, the reports, and a compare batch over every bundled world."""

import io
import json
from html.parser import HTMLParser

import pytest
from click.testing import CliRunner

from conftest import MINI, ROOT, write

from pfc import coverage as cov
from pfc.lang.loader import load
from pfc.sim import batch
from pfc.sim.engine import compiled_controller, run
from pfc.sim.world import load_world

# MINI with two more states: Stuck, reached only when all three sensors read near (the runs
# below mostly never give that), and Ghost, whose one way in can never hold (proved
# unreachable). Blocked has two transitions back to Clear, told apart only by their guards.
SPEC = MINI.replace('''    state Clear initial {
        F GO, B -10, else 0
        -> Blocked when dist[1] <= near
    }
    state Blocked {
        L 4, R 3, F -5, B -10
        -> Clear when dist[1] >= far
    }''', '''    state Clear initial {   # "clear": dist[1] > 40 & <no> obstacle
        F GO, B -10, else 0
        -> Blocked when dist[1] <= near
        -> Ghost when dist[1] <= near and dist[1] >= far
    }
    state Blocked {
        L 4, R 3, F -5, B -10
        -> Clear when dist[1] >= far
        -> Clear when dist[0] >= far priority 2
        -> Stuck when all dist <= near priority 1
    }
    state Stuck {
        L 1, R 1, F -5, B -10
        -> Clear when dist[1] >= far
    }
    state Ghost {
        L 1, R 1, F -5, B -10
        -> Clear when dist[1] >= far
    }''').replace("mode Run initial {", "assert never selects B\n\nmode Run initial {")

FAR, NEAR = 100, 10
# (dist = [L, F, R]) worked by hand in test_counts_of_a_scripted_run
SCRIPT = [[FAR, FAR, FAR], [FAR, NEAR, FAR], [NEAR, NEAR, NEAR], [FAR, FAR, NEAR], [FAR, NEAR, FAR],
          [FAR, NEAR, FAR]]
NO_STUCK = [[FAR, FAR, FAR], [FAR, NEAR, FAR], [FAR, NEAR, FAR]]


def line_of(text, needle):
    return next(n for n, line in enumerate(text.splitlines(), 1) if needle in line)


@pytest.fixture(scope="module")
def mini(tmp_path_factory):
    path = write(tmp_path_factory.mktemp("cov"), SPEC)
    loaded = load(path)
    assert loaded.spec is not None and not loaded.diagnostics
    return loaded, compiled_controller(loaded.spec, loaded.sources)


def record(package, *scripts, recorder=None):
    recorder = recorder or cov.Recorder()
    for script in scripts:
        recorder.begin(package)
        controller = package.Controller(None)
        for dist in script:
            readings = {"dist": dist}
            recorder.tick(readings, controller.step(readings))
    return recorder


def items(report, **match):
    return {i.name: i for i in report.items if all(getattr(i, k) == v for k, v in match.items())}


def test_counts_of_a_scripted_run(mini):
    loaded, package = mini
    data = record(package, SCRIPT).data
    # Clear, Blocked, Stuck, Ghost after each tick: Clear (t1, t4, t6), Blocked (t2, t5), Stuck (t3)
    assert data["states"] == [[3, 2, 1, 0]]
    assert data["ticks"] == 6 and data["runs"] == {"potential": 1} and data["modes"] == [6]
    t = package.tables
    # transitions in the tables' (priority) order; Blocked tries `dist[0] >= far` (priority 2),
    # then Stuck (1), then `dist[1] >= far`. t6 leaves Blocked by `dist[0] >= far`, not the other.
    assert [x[0] for x in t.TRANSITIONS[0][1]] == [0, 2, 0]
    assert data["transitions"] == [[[2, 0], [1, 1, 0], [1], [0]]]
    # guards [true, false] while their state was current: Clear at t1, t2, t5; Blocked at t3,
    # t6; Stuck at t4
    assert data["guards"] == [[[[2, 1], [0, 3]], [[1, 1], [1, 1], [0, 2]], [[1, 0]], [[0, 0]]]]
    # cells: t1 and t4 F with equal strides, t2, t5 and t6 L (t6: F vetoed, L and R tie at 0,
    # L comes first), t3 Stop (every direction negative) is no cell
    f, left = t.DIRECTIONS.index("F"), t.DIRECTIONS.index("L")
    equal = t.STRIDE_CLASSES.index("equal")
    cells = [[0] * 3 for _ in range(4)]
    cells[f][equal], cells[left][equal] = 2, 3
    assert data["cells"] == cells


def test_table_cell_from_the_strides_the_decision_was_made_with(mini):
    """Forward lengthens both strides from the start (2, 2): a robot turned so that the left is
    longer is not reachable here, so the test forces the strides and checks the class."""
    _, package = mini
    recorder = cov.Recorder()
    recorder.begin(package)
    controller = package.Controller(None)
    controller.strides = (4, 1)       # left - right = 3: class leftward; F then gives SpinRight
    d = controller.step({"dist": [FAR, FAR, FAR]})
    assert d.behavior == "SpinRight"
    recorder.tick({"dist": [FAR, FAR, FAR]}, d)
    t = package.tables
    assert recorder.data["cells"][t.DIRECTIONS.index("F")] == [0, 0, 1]


def test_never_exercised_and_proved_unreachable_with_their_lines(mini):
    loaded, package = mini
    report = cov.build(loaded.spec, record(package, NO_STUCK).data, cov.prove(loaded.spec))
    states = items(report, category="states")
    assert states["Avoid.Stuck"].status == "missed"
    assert states["Avoid.Stuck"].line == line_of(SPEC, "state Stuck")
    assert states["Avoid.Stuck"].path == loaded.spec.path
    assert states["Avoid.Ghost"].status == "unreachable"
    assert states["Avoid.Ghost"].line == line_of(SPEC, "state Ghost")
    assert states["Avoid.Clear"].status == states["Avoid.Blocked"].status == "hit"
    ghost = [i for i in report.items if i.category == "transitions" and "Ghost" in i.name]
    assert {i.status for i in ghost} == {"unreachable"} and len(ghost) == 2
    # strides only ever grow together (Forward), so the difference is always 0; B is proved
    # never selected: those cells are unreachable, R x equal merely missed
    cells = items(report, category="table cells")
    assert {n for n, i in cells.items() if i.status == "unreachable"} == {
        "F x rightward: SpinLeft", "F x leftward: SpinRight", "L x rightward: SpinLeft",
        "L x leftward: Forward", "R x rightward: Forward", "R x leftward: SpinRight",
        "B x rightward: Back", "B x equal: Back", "B x leftward: Back"}
    assert cells["R x equal: SpinRight"].status == "missed"
    assert cells["R x equal: SpinRight"].line == line_of(SPEC, "R SpinRight")
    summary = report.summary()["states"]
    assert (summary["hit"], summary["missed"], summary["unreachable"], summary["percent"]) == (2, 1, 1, 66.7)


def test_merging_two_recorders_equals_recording_both(mini):
    _, package = mini
    both = record(package, SCRIPT, NO_STUCK).data
    assert cov.merge(record(package, SCRIPT).data, record(package, NO_STUCK).data) == both
    merged = cov.Recorder()
    merged.add(record(package, SCRIPT).data)
    merged.add(json.loads(json.dumps(record(package, NO_STUCK).data)))     # through a file
    assert merged.data == both
    assert both["states"] == [[3 + 2, 2 + 1, 1, 0]] and both["runs"] == {"potential": 2}


def test_merging_refuses_other_specs(mini):
    _, package = mini
    data = record(package, SCRIPT).data
    with pytest.raises(cov.CoverageError):
        cov.merge(data, {**data, "spec_sha256": "0" * 64})
    with pytest.raises(cov.CoverageError):
        cov.merge(data, {**data, "states": [[1, 2, 3]]})


def test_a_recorder_fed_another_run_says_so(mini):
    _, package = mini
    recorder = cov.Recorder()
    recorder.begin(package)
    controller = package.Controller(None)
    controller.step({"dist": [FAR, NEAR, FAR]})             # a tick the recorder did not see
    with pytest.raises(cov.CoverageError, match="disagree"):
        recorder.tick({"dist": [NEAR] * 3}, controller.step({"dist": [NEAR] * 3}))   # Stuck, not Blocked


class Rows(HTMLParser):
    """The annotated source's rows: (class, line number, hits, source text)."""

    def __init__(self):
        super().__init__()
        self.rows, self.cell, self.row = [], None, None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "tr" and attrs.get("id", "").startswith("f"):
            self.row = [attrs["class"], "", "", ""]
        elif tag == "td" and self.row is not None:
            self.cell = {"n": 1, "hits": 2, "src": 3}[attrs["class"]]

    def handle_endtag(self, tag):
        if tag == "td":
            self.cell = None
        elif tag == "tr" and self.row is not None:
            self.rows.append(tuple(self.row))
            self.row = None

    def handle_data(self, data):
        if self.cell is not None:
            self.row[self.cell] += data


def test_html_has_every_line_escaped_and_coloured(mini):
    loaded, package = mini
    report = cov.build(loaded.spec, record(package, NO_STUCK).data, cov.prove(loaded.spec))
    page = cov.html(report, loaded.spec, loaded.sources)
    assert "&lt;no&gt;" in page and "<no>" not in page and "&amp; " in page
    parser = Rows()
    parser.feed(page)
    lines = SPEC.splitlines()
    assert [r[3] for r in parser.rows] == lines
    assert [r[1] for r in parser.rows] == [str(n) for n in range(1, len(lines) + 1)]
    by_line = {int(r[1]): r for r in parser.rows}
    # Clear -> Blocked fired at t2 (its guard true at t2, false at t1): all hit
    assert by_line[line_of(SPEC, "-> Blocked when")][:3] == ("hit", str(line_of(SPEC, "-> Blocked when")), "1")
    assert by_line[line_of(SPEC, "state Stuck")][0] == "miss"
    assert by_line[line_of(SPEC, "state Ghost")][0] == "unreachable"
    assert by_line[line_of(SPEC, "state Clear")][:3] == ("hit", str(line_of(SPEC, "state Clear")), "2")
    # Blocked -> Stuck: its guard was seen false, never true, and it never fired
    assert by_line[line_of(SPEC, "-> Stuck when")][0] == "part"
    assert by_line[1][0] == "none"         # `const GO = 6`: nothing to cover


WORLD = """\
name: box
size: [300, 300]
landmarks: []
start: {at: [150, 60], heading: 0}
"""


def test_the_command_is_deterministic(tmp_path, mini):
    loaded, _ = mini
    world = write(tmp_path, WORLD, "box.yaml")
    outputs = []
    for n in range(2):
        page = tmp_path / f"{n}.html"
        result = CliRunner().invoke(__import__("pfc.cli").cli.main, [
            "coverage", loaded.spec.path, "--world", world, "--seeds", "2", "--max-time", "8",
            "--json", "--html", str(page)])
        assert result.exit_code == 0, result.output
        outputs.append((result.stdout, page.read_text(encoding="utf-8")))
    assert outputs[0] == outputs[1]
    report = json.loads(outputs[0][0])
    assert report["runs"] == {"potential": 2} and 0 < report["ticks"] <= 2 * 80
    assert report["summary"]["modes"]["hit"] == 1


def test_a_compare_batch_over_every_world_names_what_it_missed():
    """The oracle: the same runs' traces, read back decision by decision."""
    loaded = load(str(ROOT / "specs" / "quadruped.pf"))
    spec = loaded.spec
    package = compiled_controller(spec, loaded.sources)
    recorder = cov.Recorder()
    visited_states, visited_cells = set(), set()
    span = spec.value(spec.robot.stride[1]) - spec.value(spec.robot.stride[0])

    def stride_class(left, right):
        for c in spec.robot.stride_classes:
            lo = -span if c.interval.lo is None else spec.value(c.interval.lo)
            hi = span if c.interval.hi is None else spec.value(c.interval.hi)
            if lo <= left - right <= hi:
                return c.name

    worlds = sorted((ROOT / "specs" / "worlds").glob("*.yaml"))
    assert len(worlds) >= 7
    for path in worlds:
        world = load_world(str(path))
        batch.compare(loaded, world, 1, max_time=6.0, recorder=recorder)
        for arbiter in batch.ARBITERS:
            trace = io.StringIO()
            run(package, world, seed=0, arbiter=arbiter, max_time=6.0, trace=trace)
            for line in trace.getvalue().splitlines()[1:]:
                d = json.loads(line)["decision"]
                visited_states.update(f"{m}.{s}" for m, s in d["module_states"].items())
                if d["direction"] is not None:
                    visited_cells.add((d["direction"], stride_class(*d["strides"])))
    assert recorder.data["runs"] == {"potential": len(worlds), "subsumption": len(worlds)}
    report = cov.build(spec, recorder.data, cov.prove(spec, sorted(recorder.data["runs"])))
    states = items(report, category="states")
    every = {f"{mod.name}.{st.name}" for mod in spec.modules for st in mod.states}
    assert {n for n, i in states.items() if i.status != "hit"} == every - visited_states
    assert every - visited_states                 # a short run leaves some states unvisited
    source = loaded.sources[spec.path].splitlines()
    for name, item in states.items():
        assert f"state {name.split('.')[1]}" in source[item.line - 1]
    cells = items(report, category="table cells")
    every_cell = {(d.name, c.name) for d in spec.robot.directions for c in spec.robot.stride_classes}
    assert len(cells) == len(every_cell)
    unvisited = {tuple(n.split(":")[0].split(" x ")) for n, i in cells.items() if i.status != "hit"}
    assert unvisited == every_cell - visited_cells
    terminal = io.StringIO()
    from rich.console import Console
    cov.terminal(report, Console(file=terminal, width=200))
    for item in report.items:
        if item.status != "hit" and item.category in ("states", "table cells"):
            assert f"{item.where} " in terminal.getvalue() and item.name in terminal.getvalue()


def test_for_n_ticks_decides_which_of_two_transitions_fired(tmp_path):
    """Stuck has two ways to Clear; the first must hold 2 ticks in a row, so on t3 neither
    fires, and on t4 the first does although the second holds too."""
    text = SPEC.replace('''    state Stuck {
        L 1, R 1, F -5, B -10
        -> Clear when dist[1] >= far
    }''', '''    state Stuck {
        L 1, R 1, F -5, B -10
        -> Clear when dist[1] >= far for 2 ticks
        -> Clear when dist[2] >= far
    }''')
    loaded = load(write(tmp_path, text))
    package = compiled_controller(loaded.spec, loaded.sources)
    data = record(package, [[FAR, NEAR, FAR], [NEAR] * 3, [FAR, FAR, NEAR], [FAR, FAR, FAR]]).data
    assert data["states"] == [[1, 1, 2, 0]]          # Blocked t1, Stuck t2 and t3, Clear t4
    assert data["transitions"][0][2] == [1, 0]
    assert data["guards"][0][2] == [[2, 0], [1, 1]]  # Stuck current at t3 and t4
