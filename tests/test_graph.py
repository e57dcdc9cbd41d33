"""`pfc graph`: every state and transition of every machine is drawn, with its guard, each
state with its vector and events, in declaration order, above a legend."""

import html
import re
import shutil

import pytest

from pfc.diagram import COLOURS, to_dot, to_mermaid
from pfc.lang.loader import load

from conftest import ROOT, run_pfc


@pytest.fixture(scope="module")
def spec():
    return load(str(ROOT / "specs/quadruped.pf")).spec


def node_lines(dot: str, node: str) -> list[str]:
    """The text lines of a node's HTML label, without the markup."""
    label = re.search(rf'"{re.escape(node)}" \[label=<(.*)>(?:, peripheries=2|, penwidth=2)*\];', dot).group(1)
    return [html.unescape(re.sub(r"<[^>]+>", "", line)).replace("\u00a0", " ")
            for line in re.split(r"<BR[^>]*/>", label) if line]


def edge_labels(dot: str) -> set[tuple[str, str, str]]:
    """(source, target, label) of every edge, the label's wrapped lines joined again."""
    return {(a, b, label.replace("\\n", " "))
            for a, b, label in re.findall(r'"([^"]+)" -> "([^"]+)" \[label="((?:[^"\\]|\\.)*)"\]', dot)}


TRANSITION = re.compile(r"->\s*(\w+)\s+when\s+(.+?)(?:\s+for\s+(\d+)\s+ticks)?(?:\s+priority\s+(\d+))?\s*(?:#.*)?$")


def test_dot_has_every_state_and_every_transition(spec):
    """Each edge's label is its transition's guard as written in specs/quadruped.pf (the file is
    in canonical layout), then `for N ticks` and the priority in brackets."""
    source = (ROOT / "specs/quadruped.pf").read_text().splitlines()
    dot = to_dot(spec)
    edges = edge_labels(dot)
    drawn = 0
    for k, mod in enumerate(spec.modules):
        for s in mod.states:
            assert node_lines(dot, f"{k}:{s.name}")[0] == s.name
            for t in s.transitions:
                assert t.span.line == t.span.end_line, t.span          # one line each in this spec
                written = TRANSITION.search(source[t.span.line - 1])
                assert written and written.group(1) == t.target, source[t.span.line - 1]
                _, when, ticks, priority = written.groups()
                label = when + (f" for {ticks} ticks" if ticks else "") + (f" [{priority}]" if priority else "")
                assert (f"{k}:{s.name}", f"{k}:{t.target}", label) in edges, (s.name, t.target, label)
                drawn += 1
    # and no edge of a module's machine the spec does not have
    assert drawn == len([e for e in edges if not e[0].startswith(f"{len(spec.modules)}:")
                         and not e[0].endswith(":start")]) > 40
    k = len(spec.modules)
    assert node_lines(dot, f"{k}:Blindness") == ["Blindness", "on Avoid, Compass, LMnavi"]
    assert (f"{k}:Arrival", f"{k}:Blindness", "on leg") in edges
    # one entry arrow per machine, into its initial state
    assert len(re.findall(r'"\d+:start" -> ', dot)) == len(spec.modules) + 1


def test_each_state_shows_its_vector_and_events(spec):
    dot = to_dot(spec)
    # written by hand from specs/quadruped.pf: the entries that always apply flowed together,
    # each conditional one on its own line
    assert node_lines(dot, "0:WallR") == [
        "WallR", "F AHEAD, FL 2, FR -5, R -5, BL -10, B -10", "BR -10, else 0", "FL 6 when dist[2] <= near",
        "each dist <= near: VETO", "each sweep <= danger: VETO"]
    assert node_lines(dot, "0:Urgent") == [
        "Urgent", "B 5, else -5", "B VETO when dist[7] <= near or dist[0] <=", "    danger or dist[6] <= danger"]
    assert node_lines(dot, "1:Lead") == ["Lead", "peak at bearing(heading): TOP, within 45: 5", "within 90: 3, else 0"]
    assert node_lines(dot, "2:Goal") == ["Goal", "else VETO", "emit goal with id(ir) after 2 ticks"]
    veto, emit = (f'<FONT COLOR="{COLOURS[k]}">' for k in ("veto", "emit"))
    wall = re.search(r'"0:WallR" \[label=<(.*?)>\];', dot).group(1)
    assert f"{veto}FR -5</FONT>" in wall and f"{veto}each sweep &lt;= danger: VETO</FONT>" in wall
    assert f"{veto}F AHEAD" not in wall and "F AHEAD, " in wall       # a constant shown by its name
    assert f"{emit}emit goal with id(ir) after 2 ticks</FONT>" in dot


def test_the_legend_explains_the_notation(spec):
    dot = to_dot(spec, "Avoid")
    legend = re.search(r"^    label=<(.*)>; labelloc=b;", dot, re.M).group(1)
    for notation in ("guard [n]", "initial state", "final state", "emit E", "VETO = -5, TOP = 10"):
        assert notation in html.unescape(legend), notation
    assert "highest priority n wins (none: 0)" in legend


def test_one_module_only(spec):
    dot = to_dot(spec, "LMnavi")
    assert "module LMnavi" in dot and "module Avoid" not in dot and "event modes" not in dot
    assert '"0:Goal" -> "0:Short" [label="count(ir == short) < 3"];' in dot


def test_mermaid(spec):
    text = to_mermaid(spec, "modes")
    assert text.splitlines()[0] == "stateDiagram-v2"
    assert "        [*] --> m0_Blindness" in text
    assert "        m0_Blindness --> m0_Found : any ir != none" in text
    assert "        m0_Blindness : on Avoid, Compass, LMnavi" in text


def test_mermaid_lines_are_all_mermaid(spec):
    """Every line is one of the statements Mermaid's state diagrams know; a description or an
    edge label holds no `:` or `;` (Mermaid would end it there)."""
    text = to_mermaid(spec)
    assert "        m0_WallR : FL 6 when dist[2] <= near" in text
    assert "        m0_Urgent : B 5, else -5" in text
    statement = re.compile(r'stateDiagram-v2|    state "[^"]*" as m\d+ \{|    \}|        state "\w+" as m\d+_\w+'
                           r'|        \[\*\] --> m\d+_\w+|        m\d+_\w+ --> \[\*\]'
                           r'|        m\d+_\w+ (--> m\d+_\w+ )?: [^:;]+|        m\d+_\w+ --> m\d+_\w+')
    for line in text.splitlines():
        assert statement.fullmatch(line), line


def test_final_states_are_marked():
    spec = load(str(ROOT / "specs/hexapod.pf")).spec
    finals = [s.name for mod in spec.modules for s in mod.states if s.final]
    assert finals
    dot = to_dot(spec)
    for name in finals:
        assert re.search(rf'"\d+:{name}" \[label=<<B>{name}</B>.*>, peripheries=2', dot)


def test_cli_unknown_module_is_a_usage_error():
    r = run_pfc("graph", "specs/quadruped.pf", "--module", "Avod")
    assert r.returncode == 2 and "did you mean `Avoid`?" in r.stderr


def test_cli_writes_the_format_its_suffix_names(tmp_path):
    out = tmp_path / "q.mmd"
    assert run_pfc("graph", "specs/quadruped.pf", "-o", str(out)).returncode == 0
    assert out.read_text().startswith("stateDiagram-v2")


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz is installed by .ci/run")
def test_svg_shows_every_state_of_every_module(tmp_path, spec):
    out = tmp_path / "q.svg"
    r = run_pfc("graph", "specs/quadruped.pf", "-f", "svg", "-o", str(out))
    assert r.returncode == 0, r.stderr
    svg = out.read_text()
    titles = set(re.findall(r"<text[^>]*>([^<]+)</text>", svg))
    for mod in spec.modules:
        for s in mod.states:
            assert s.name in titles
    for mode in spec.modes:
        assert mode.name in titles


def cluster_titles_top_to_bottom(svg: str) -> list[str]:
    found = re.findall(r'<text[^>]* y="([-\d.]+)"[^>]*>(module \w+|event modes)</text>', svg)
    return [title for _, title in sorted(found, key=lambda f: float(f[0]))]


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz is installed by .ci/run")
def test_machines_are_drawn_in_declaration_order_above_the_legend(spec):
    from pfc.diagram import render
    svg = render(to_dot(spec), "svg").decode()
    assert cluster_titles_top_to_bottom(svg) == [f"module {m.name}" for m in spec.modules] + ["event modes"]
    ys = {t: float(y) for y, t in re.findall(r'<text[^>]* y="([-\d.]+)"[^>]*>(event modes|legend)</text>', svg)}
    assert ys["legend"] > ys["event modes"]


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz is installed by .ci/run")
def test_pdf_by_suffix_and_by_flag_the_same_bytes_every_time(tmp_path):
    a, b = tmp_path / "q.pdf", tmp_path / "q.out"
    assert run_pfc("graph", "specs/quadruped.pf", "-o", str(a)).returncode == 0
    r = run_pfc("graph", "specs/quadruped.pf", "-f", "pdf", "-o", str(b))
    assert r.returncode == 0, r.stderr
    assert a.read_bytes().startswith(b"%PDF-") and a.read_bytes() == b.read_bytes()
    r = run_pfc("graph", "specs/quadruped.pf", "-f", "pdf")
    assert r.returncode == 2 and "PDF is binary" in r.stderr
