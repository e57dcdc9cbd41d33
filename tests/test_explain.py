"""Diagnostic codes and `pfc explain`: every code the source gives is explained, every
explanation's code is given, and each explanation's examples are checked: the error example
gets its code, the fixed one does not. So the explanations cannot drift from the checker."""

import pathlib
import re

import pytest

from conftest import ROOT, run_pfc

from pfc import model as m
from pfc.check import check_spec
from pfc.diagnostics import explanation, explanations
from pfc.lang.loader import _merge, load
from pfc.lang.parser import parse_text
from pfc.hardware import load_profile
from pfc.sim.trace import TraceError, read_trace
from pfc.sim.world import WorldError, load_world
from pfc.yamlfile import YamlError

CODES = explanations()["codes"]
CODE = re.compile(r'"([EWYT]\d{4})"')


def codes_in_source() -> set[str]:
    return {c for path in (ROOT / "pfc").rglob("*.py") for c in CODE.findall(path.read_text(encoding="utf-8"))}


def test_every_code_in_the_source_is_explained_and_every_explanation_is_used():
    used = codes_in_source()
    assert used - set(CODES) == set(), "codes without an explanation in pfc/errors.yaml"
    assert set(CODES) - used == set(), "explanations of codes nothing gives"


def test_docs_list_every_code_with_its_title():
    rows = re.findall(r"^\| `([EWYT]\d{4})` \| (.+?) \|$", (ROOT / "docs/errors.md").read_text(encoding="utf-8"), re.M)
    assert rows == [(code, entry["title"]) for code, entry in CODES.items()]


def _key(item):
    """What a declaration of an example replaces in the prelude: the one robot, table, ...,
    or the declaration of that kind and name."""
    name = getattr(item, "name", None)
    return (type(item).__name__, name) if name is not None else type(item).__name__


def codes_of(tmp_path: pathlib.Path, text: str, kind: str | None = None, encoding: str = "utf-8") -> set[str]:
    """The codes of every diagnostic `text` gets: as a world file, a trace, a hardware profile or
    a scenario file, or as a spec checked on top of the prelude (each of its declarations
    replacing the prelude's of the same kind and name)."""
    if kind == "world":
        try:
            world = load_world(str(tmp_path / "world.yaml"), text)
        except WorldError as e:
            return {d.code for d in e.diagnostics}
        return {d.code for d in world.warnings}
    if kind == "trace":
        (tmp_path / "run.jsonl").write_text(text, encoding="utf-8")
        try:
            read_trace(str(tmp_path / "run.jsonl"))
        except TraceError as e:
            return {e.diagnostic.code}
        return set()
    if kind == "hardware":                   # a profile for the prelude's robot (one sensor, `dist`)
        (tmp_path / "prelude.pf").write_text(explanations()["prelude"], encoding="utf-8")
        try:
            load_profile(str(tmp_path / "hardware.yaml"), load(str(tmp_path / "prelude.pf")).spec, text)
        except YamlError as e:
            return {d.code for d in e.diagnostics}
        return set()
    if kind == "scenario":                   # a scenario file for the prelude's compiled controller
        from pfc.scenario import load_suite
        from pfc.sim.engine import compiled_controller
        (tmp_path / "prelude.pf").write_text(explanations()["prelude"], encoding="utf-8")
        prelude = load(str(tmp_path / "prelude.pf"))
        try:
            load_suite(str(tmp_path / "scenarios.yaml"), compiled_controller(prelude.spec, prelude.sources).tables,
                       text)
        except YamlError as e:
            return {d.code for d in e.diagnostics}
        return set()
    (tmp_path / "common.pf").write_text("const SHARED = 1\n", encoding="utf-8")
    path = tmp_path / "example.pf"
    path.write_bytes(text.encode(encoding))
    loaded = load(str(path))
    found = list(loaded.diagnostics)
    if loaded.spec is not None:
        mine = [item for f in loaded.files for item in f.items]
        replaced = {_key(item) for item in mine}
        prelude = parse_text(explanations()["prelude"], "prelude.pf")[0]
        items = [item for item in prelude.items if _key(item) not in replaced] + mine
        spec = _merge([m.SpecFile(str(path), tuple(items))], found)
        if not any(d.is_error for d in found):
            found += check_spec(spec)
    return {d.code for d in found}


def test_the_prelude_checks_clean(tmp_path):
    assert codes_of(tmp_path, "") == set()


@pytest.mark.parametrize("code", list(CODES))
def test_each_example_gets_its_code_and_its_fix_does_not(tmp_path, code):
    entry = CODES[code]
    assert code in codes_of(tmp_path, entry["error"], entry.get("kind"), entry.get("encoding", "utf-8"))
    assert code not in codes_of(tmp_path, entry["fix"], entry.get("kind"))


def test_pfc_explain_prints_the_explanation():
    r = run_pfc("explain", "E0203")
    assert r.returncode == 0 and r.stdout == explanation("E0203") + "\n"
    assert r.stdout.startswith("E0203: unknown sensor\n") and "    module Avoid uses dsit {" in r.stdout
    assert run_pfc("explain", "e0203").stdout == r.stdout


def test_pfc_explain_of_an_unknown_code_exits_2_with_a_suggestion():
    r = run_pfc("explain", "E0214x")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == "pfc: error: no diagnostic has the code `E0214X`: did you mean `E0214`?\n"
    r = run_pfc("explain", "E0230")           # two digits swapped: E0203 (unknown sensor) among the offers
    assert r.returncode == 2 and "`E0203`" in r.stderr.split("did you mean")[1]
    r = run_pfc("explain", "nonsense")
    assert r.returncode == 2 and "docs/errors.md lists them" in r.stderr
