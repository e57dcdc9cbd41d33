"""A CI-sized fuzz run over every file pfc reads (bench/fuzz runs the same for hours).

Every mutated spec, world, hardware profile, mission and trace must be accepted or get
diagnostics positioned inside the file: never an exception, an unpositioned error or a hang.
The counts each test tried are printed (`pytest -s`) and recorded in docs/reliability.md.
"""

import pytest

import fuzzing
from fuzzing import MUTATORS, Finding, Judge, corpus, cuts, judged, mutations

SEED = 2026


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return corpus(tmp_path_factory.mktemp("corpus"))


@pytest.fixture(scope="module")
def judge(tmp_path_factory):
    return Judge(tmp_path_factory.mktemp("judge"))


def test_random_mutations_of_every_file_are_answered(files, judge):
    tally = judged(judge, mutations(files, SEED, 0, 700))
    print(f"\n{tally.inputs} mutated inputs: {dict(tally.verdicts)}")
    assert tally.findings == []
    kinds = {kind for kind, _, _ in files}
    # every kind of file, both answers for each, and every mutator came up
    assert {(k, v) for k, v in tally.verdicts} >= {(k, v) for k in kinds for v in ("accepted", "diagnosed")}
    assert set(tally.mutators) == set(MUTATORS)


def test_every_truncation_of_every_file_is_answered(files, judge):
    # every length of the YAML files, the mission and the trace; every 13th of the specs
    small = judged(judge, cuts(files, step=1, kinds={"world", "hardware", "mission", "trace"}))
    specs = judged(judge, cuts(files, step=13, kinds={"spec"}))
    print(f"\n{small.inputs + specs.inputs} truncations: {dict(small.verdicts) | dict(specs.verdicts)}")
    assert small.findings == [] and specs.findings == []
    assert small.inputs > 10_000 and specs.inputs > 1_500


def test_the_judge_catches_what_it_must(tmp_path, monkeypatch):
    """Planted faults, one of each kind a finding can be: the oracle itself can fail."""
    from pfc.diagnostics import ERROR, Diagnostic
    from pfc.model import Span

    from collections import Counter
    monkeypatch.setattr(fuzzing, "TRIED", Counter())      # planted findings stay out of the summary
    judge = Judge(tmp_path)
    world = (fuzzing.SPECS / "worlds/u_trap.yaml").read_bytes()
    assert judge("world", "worlds/u_trap.yaml", world) == "accepted"
    assert judge("world", "worlds/u_trap.yaml", world.replace(b"size", b"sise")) == "diagnosed"

    def escapes(path):
        raise KeyError("size")

    def outside(path):
        return [Diagnostic(ERROR, "planted", Span(path, 999, 1, 999, 2))]

    def unpositioned(path):
        return [Diagnostic(ERROR, "planted", None)]

    def hangs(path):
        while True:
            pass

    # a printer that loses the last comment
    from pfc.lang import printer
    spec = (fuzzing.SPECS / "wheeled.pf").read_bytes()
    assert judge("spec", "wheeled.pf", spec) == "accepted"
    real = printer.print_spec
    monkeypatch.setattr(printer, "print_spec", lambda f, comments=(), source=None: real(f, comments[:-1], source))
    with pytest.raises(Finding, match="pfc fmt lost or reordered comments"):
        judge("spec", "wheeled.pf", spec)
    monkeypatch.setattr(printer, "print_spec", real)
    # an accepted spec whose compiled controller raises on a valid reading
    from pfc.runtime.engine import Engine
    real_step = Engine.step
    monkeypatch.setattr(Engine, "step", lambda self, readings: 1 / 0)
    judge._checked.clear()            # the model was judged above, with the working controller
    with pytest.raises(Finding, match="the compiled controller of an accepted spec raised"):
        judge("spec", "wheeled.pf", spec)
    monkeypatch.setattr(Engine, "step", real_step)
    # an accepted spec whose specialised controller (step.py) decides otherwise than the engine
    import pfc.codegen
    real_specialise = pfc.codegen.specialise
    monkeypatch.setattr(pfc.codegen, "specialise", lambda low, header: real_specialise(low, header).replace(
        "self.tick = tick = self.tick + 1", "self.tick = tick = self.tick + 2"))
    judge._checked.clear()
    with pytest.raises(Finding, match="step.py decided"):
        judge("spec", "wheeled.pf", spec)
    for fault, expected in [(escapes, "KeyError escaped"), (outside, "999:1 is outside the file"),
                            (unpositioned, "a diagnostic with no position"), (hangs, "still judging after")]:
        monkeypatch.setattr(judge, "world", fault)
        with pytest.raises(Finding, match=expected):
            judge("world", "worlds/u_trap.yaml", world, timeout=0.5)


def test_inputs_are_reproduced_from_seed_and_index(files, tmp_path):
    """Another process, hashing strings its own way, asked for inputs 42 then 41 of the same files,
    makes the same bytes as this one asked for 41 then 42: nothing but (seed, index) chooses them."""
    import os
    import pickle
    import subprocess
    import sys
    (tmp_path / "files.pickle").write_bytes(pickle.dumps(files))
    script = ("import pickle, sys; sys.path.insert(0, sys.argv[1]); import fuzzing; "
              "files = pickle.load(open(sys.argv[2], 'rb')); "
              f"out = {{i: fuzzing.mutate({SEED}, i, files) for i in (42, 41, 7)}}; "
              "pickle.dump(out, open(sys.argv[3], 'wb'))")
    here = {i: fuzzing.mutate(SEED, i, files) for i in (41, 42, 7)}
    for hashseed in ("1", "2"):
        subprocess.run([sys.executable, "-c", script, os.path.dirname(fuzzing.__file__), str(tmp_path / "files.pickle"),
                        str(tmp_path / "out.pickle")], check=True, timeout=60,
                       env={**os.environ, "PYTHONHASHSEED": hashseed})
        assert pickle.loads((tmp_path / "out.pickle").read_bytes()) == here
    assert len({here[i] for i in here}) == 3           # and each index its own input
