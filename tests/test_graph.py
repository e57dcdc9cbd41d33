"""`pfc graph`: every state and transition of every machine is drawn, with its guard."""

import re
import shutil

import pytest

from pfc.diagram import to_dot, to_mermaid
from pfc.lang.loader import load
from pfc.lang.printer import guard

from conftest import ROOT, run_pfc


@pytest.fixture(scope="module")
def spec():
    return load(str(ROOT / "specs/quadruped.pf")).spec


def test_dot_has_every_state_and_every_transition(spec):
    dot = to_dot(spec)
    for k, mod in enumerate(spec.modules):
        for s in mod.states:
            assert f'"{k}:{s.name}" [label="{s.name}"' in dot
            for t in s.transitions:
                edge = f'"{k}:{s.name}" -> "{k}:{t.target}" [label="{guard(t.guard)}'
                assert edge in dot, edge
    k = len(spec.modules)
    assert f'"{k}:Blindness" [label="Blindness\\non Avoid, Compass, LMnavi", penwidth=2];' in dot
    assert f'"{k}:Arrival" -> "{k}:Blindness" [label="on leg"];' in dot
    # one entry arrow per machine, into its initial state
    assert len(re.findall(r'"\d+:start" -> ', dot)) == len(spec.modules) + 1


def test_one_module_only(spec):
    dot = to_dot(spec, "LMnavi")
    assert "module LMnavi" in dot and "module Avoid" not in dot and "event modes" not in dot
    assert '"0:Goal" -> "0:Short" [label="count(ir == short) < 3"];' in dot


def test_mermaid(spec):
    text = to_mermaid(spec, "modes")
    assert text.splitlines()[0] == "stateDiagram-v2"
    assert "        [*] --> m0_Blindness" in text
    assert "        m0_Blindness --> m0_Found : any ir != none" in text


def test_final_states_are_marked():
    spec = load(str(ROOT / "specs/hexapod.pf")).spec
    finals = [s.name for mod in spec.modules for s in mod.states if s.final]
    assert finals
    dot = to_dot(spec)
    for name in finals:
        assert re.search(rf'"\d+:{name}" \[label="{name}", peripheries=2', dot)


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
