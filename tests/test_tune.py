"""`pfc tune` and running on a Dask cluster: tunable constants in the language, the objective,
candidates vetted by the checks before any run, a study that resumes, and a real two-worker
Dask cluster on 127.0.0.1 giving the same results as local runs."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import signal
import socket
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st

from conftest import MINI, ROOT, errors, pfc_command, run_pfc, write
from pfc import model as m
from pfc import tune
from pfc.cli import main
from pfc.lang.loader import load
from pfc.lang.parser import parse_text
from pfc.sim import batch
from pfc.sim.world import load_world

# The paper's spec with two tunable constants: AHEAD (harmless) and VETO, which its collision
# properties need negative: VETO 5 is a candidate the checks must refuse. Six candidates in all.
PAPER = (ROOT / "specs" / "quadruped.pf").read_text(encoding="utf-8")
SPEC = (PAPER.replace("const TOP = 10 tune 4 .. 10", "const TOP = 10")
        .replace("const CLEAR = 12 tune 1 .. 24", "const CLEAR = 12")
        .replace("const AHEAD = 6 tune 1 .. 10", "const AHEAD = 6 tune 4 .. 8 step 2")
        .replace("const VETO = -5    #", "const VETO = -5 tune -5 .. 5 step 10    #"))
WORLDS = ROOT / "specs" / "worlds"


@pytest.fixture
def files(tmp_path):
    return write(tmp_path, SPEC), str(WORLDS / "u_trap.yaml"), str(WORLDS / "t_junction.yaml")


class Counting(batch.Local):
    """Local runs that remember every task (to see what was simulated), and can be told to
    stop (^C) at the n-th map."""

    def __init__(self, interrupt_at=None):
        super().__init__(1)
        self.tasks, self.maps, self.interrupt_at = [], 0, interrupt_at

    def map(self, tasks, progress=None):
        self.maps += 1
        if self.maps == self.interrupt_at:
            raise KeyboardInterrupt
        self.tasks += tasks
        return super().map(tasks, progress)


def tuner(spec_path, worlds, runner, study=None, seeds=2):
    loaded = load(spec_path)
    return tune.Tuner(loaded, [load_world(w) for w in worlds], seeds, runner, max_time=20.0, seed=3,
                      study_path=study, arbiter="potential")


def history(t):
    return [(c.values, c.score, c.unsafe, c.repeat_of) for c in t.candidates()]


# ---------------------------------------------------------------------- the language
def test_a_tune_range_parses_prints_and_round_trips():
    text = "const A = 5 tune 1 .. 9 step 2    # odd\nconst B = -3 tune -10 .. -1\nconst C = 4\n"
    spec_file, diagnostics, comments = parse_text(text, "t.pf")
    assert not diagnostics
    a, b, c = spec_file.items
    assert (a.tune.lo, a.tune.hi, a.tune.step, list(a.tune.values())) == (1, 9, 2, [1, 3, 5, 7, 9])
    assert (b.tune.lo, b.tune.hi, b.tune.step) == (-10, -1, 1) and c.tune is None
    from pfc.lang.printer import print_spec
    printed = print_spec(spec_file, comments, text)
    assert printed == text
    assert parse_text(printed, "t.pf")[0].items == spec_file.items


@pytest.mark.parametrize("tail, message", [
    ("tune 8 .. 12", "`GO`'s tune range 8 .. 12 does not hold its value 6"),
    ("tune 2 .. 9 step 2", "`GO`'s tune range 2 .. 9 step 2 does not end on its grid: 9 is not 2 plus a multiple of 2"),
    ("tune 6 .. 6", "`GO`'s tune range 6 .. 6 is empty or a single value"),
    ("tune 9 .. 2", "`GO`'s tune range 9 .. 2 is empty or a single value"),
    ("tune 2 .. 10 step 0", "`GO`'s tune range 2 .. 10 step 0: the step must be at least 1"),
])
def test_a_range_that_cannot_hold_its_constant_is_an_error_at_the_range(tmp_path, tail, message):
    found = errors(tmp_path, MINI.replace("const GO = 6\n", f"const GO = 6 {tail}\n"))
    assert [(line, col, msg) for _, line, col, msg, _ in found] == [(1, 14, message)]


def test_the_bundled_paper_spec_is_tunable_and_its_detuned_copy_differs_only_in_three_values():
    paper, detuned = load(str(ROOT / "specs" / "quadruped.pf")), load(str(ROOT / "specs" / "tuning" / "detuned_quadruped.pf"))
    assert [(k.name, k.value, k.lo, k.hi) for k in tune.knobs(paper)] == [
        ("TOP", 10, 4, 10), ("AHEAD", 6, 1, 10), ("CLEAR", 12, 1, 24)]
    assert {k.name: k.value for k in tune.knobs(detuned)} == {"TOP": 4, "AHEAD": 9, "CLEAR": 1}
    detuned_items = [it if not isinstance(it, m.Const) else dataclasses.replace(it, value={"TOP": 10, "AHEAD": 6, "CLEAR": 12}.get(it.name, it.value))
                     for it in detuned.files[0].items]
    assert detuned_items == list(paper.files[0].items)


# ---------------------------------------------------------------------- candidates and the objective
def test_a_candidate_changes_the_constants_and_nothing_else(files):
    loaded = load(files[0])
    text = tune.candidate(loaded, {"AHEAD": 4, "VETO": 5})
    assert "const AHEAD = 4 tune 4 .. 8 step 2    # Avoid's pull straight ahead while nothing is near\n" in text
    assert text.startswith("# The autonomous quadruped of Murai")      # comments kept
    changed = [it for it in parse_text(text, files[0])[0].items]
    new = {"AHEAD": 4, "VETO": 5}
    expected = [dataclasses.replace(it, value=new.get(it.name, it.value)) if isinstance(it, m.Const) else it
                for it in loaded.files[0].items]
    assert changed == expected


def test_the_checks_refuse_a_candidate_whose_veto_is_not_negative(files):
    loaded = load(files[0])
    assert tune.vet(loaded, tune.candidate(loaded, {"AHEAD": 8, "VETO": -5}))[0] == []
    problems = tune.vet(loaded, tune.candidate(loaded, {"AHEAD": 8, "VETO": 5}))[0]
    assert problems and all(d.is_error for d in problems)
    assert any("never selects each dist <= near" in d.message for d in problems), [d.message for d in problems]


RUN = st.fixed_dictionaries({"reached_goal": st.booleans(), "ticks": st.integers(0, 50),
                             "blocked_ticks": st.integers(0, 50), "collisions": st.integers(0, 50)})


@given(st.lists(RUN, min_size=1, max_size=6), st.lists(RUN, min_size=1, max_size=6))
def test_the_objective_is_success_then_blocked_and_collisions_then_time(a, b):
    """The oracle: the three criteria compared in turn, as tuples."""
    n = max(len(a), len(b))
    a, b = a + a[:1] * (n - len(a)), b + b[:1] * (n - len(b))     # same number of runs, as in a tune

    def key(runs):
        return (sum(r["reached_goal"] for r in runs), -sum(r["blocked_ticks"] + r["collisions"] for r in runs),
                -sum(r["ticks"] for r in runs))

    sa, sb = tune.score(a, 50), tune.score(b, 50)
    assert (sa > sb) == (key(a) > key(b)) and (sa == sb) == (key(a) == key(b))


def test_the_objective_is_exact_as_far_as_it_says():
    """At the edge `exact` allows, the lowest criterion still moves the score by exactly one."""
    n, limit = 100, 3000
    assert tune.exact(n, limit) and not tune.exact(2000, 10_000)
    best = [{"reached_goal": True, "ticks": limit - 1, "blocked_ticks": 0, "collisions": 0}] * n
    one_more_tick = best[:-1] + [dict(best[-1], ticks=limit)]
    assert tune.score(best, limit) - tune.score(one_more_tick, limit) == 1.0


# ---------------------------------------------------------------------- the search
def test_unsafe_candidates_are_counted_and_never_simulated(files):
    runner = Counting()
    t = tuner(files[0], files[1:2], runner)
    while len(t.finished()) < 6:
        t.step()
    found = t.candidates()
    assert found[0].values == {"VETO": -5, "AHEAD": 6} and found[0].unsafe is None    # the spec as written first
    unsafe = [c for c in found if c.unsafe is not None]
    assert unsafe and all(c.values["VETO"] == 5 and c.score is None and c.per_world is None for c in unsafe)
    assert all("never selects each dist <= near" in " ".join(c.unsafe) for c in unsafe)
    assert all(c.values["VETO"] == -5 and c.score is not None for c in found if c.unsafe is None)
    simulated = {dict(task.sources)[files[0]] for task in runner.tasks}
    assert all("const VETO = -5 tune" in text for text in simulated)
    assert len(simulated) == len({tuple(c.values.items()) for c in found if c.unsafe is None})
    assert t.best().score == max(c.score for c in found if c.score is not None)


def test_an_interrupted_tune_resumes_where_it_stopped_and_ends_as_an_uninterrupted_one(files, tmp_path):
    straight = tuner(files[0], files[1:2], Counting(), str(tmp_path / "a.db"))
    while len(straight.finished()) < 6:
        straight.step()
    study = str(tmp_path / "b.db")
    # ^C during the runs of the third simulated candidate
    broken = tuner(files[0], files[1:2], Counting(interrupt_at=3), study)
    with pytest.raises(KeyboardInterrupt):
        while len(broken.finished()) < 6:
            broken.step()
    held = len(broken.finished())
    assert 2 <= held < 6
    assert [t.user_attrs.get("interrupted") for t in broken.study.trials].count(True) == 1
    resumed = tuner(files[0], files[1:2], Counting(), study)
    assert history(resumed) == history(straight)[:held]
    while len(resumed.finished()) < 6:
        resumed.step()
    assert history(resumed) == history(straight)


def test_a_candidate_left_running_by_a_killed_tune_is_proposed_again(files, tmp_path):
    study = str(tmp_path / "k.db")
    first = tuner(files[0], files[1:2], Counting(), study)
    while len(first.finished()) < 2:
        first.step()
    from optuna.trial import TrialState
    first.study.ask(first.distributions)           # what a SIGKILLed tune leaves: a RUNNING trial
    again = tuner(files[0], files[1:2], Counting(), study)
    assert [t.state for t in again.study.trials][-1] == TrialState.FAIL
    while len(again.finished()) < 4:
        again.step()
    straight = tuner(files[0], files[1:2], Counting(), str(tmp_path / "s.db"))
    while len(straight.finished()) < 4:
        straight.step()
    assert history(again) == history(straight)


def test_a_study_file_that_is_not_a_database_is_said_in_one_line(files, tmp_path):
    result = run_pfc("tune", files[0], "--worlds", files[1], "--study", files[0])
    assert result.returncode == 2
    assert result.stderr == f"pfc: error: {files[0]}: cannot keep the study there: file is not a database\n"
    assert open(files[0], encoding="utf-8").read() == SPEC            # and it is left as it was


def test_a_study_of_another_tune_is_refused(files, tmp_path):
    study = str(tmp_path / "s.db")
    tuner(files[0], files[1:2], Counting(), study)
    with pytest.raises(tune.TuneError, match=r"s\.db holds a study of another tune \(it differs in: seeds, worlds\)"):
        tuner(files[0], files[1:3], Counting(), study, seeds=3)


def test_the_command_writes_the_tuned_spec_its_plots_and_a_report(files, tmp_path):
    out, plots = tmp_path / "tuned.pf", tmp_path / "plots"
    args = ["tune", files[0], "--worlds", files[1], "--holdout", files[2], "--seeds", "2", "--trials", "5",
            "--max-time", "20", "--seed", "3"]
    result = CliRunner().invoke(main, args + ["-o", str(out), "--plots", str(plots)])
    assert result.exit_code == 0, result.output
    as_json = CliRunner().invoke(main, args + ["--json"])
    outcome = json.loads(as_json.stdout)
    best = outcome["best"]["values"]
    assert out.read_text(encoding="utf-8") == tune.candidate(load(files[0]), best)
    assert outcome["worlds"] == ["u-trap"] and outcome["holdouts"] == ["t-junction"]
    assert set(outcome["before"]["holdout"]) == {"t-junction"} and outcome["before"]["holdout"]["t-junction"]["runs"] == 2
    assert outcome["unsafe"] == sum(c["unsafe"] is not None for c in outcome["candidates"]) >= 1
    assert sorted(os.listdir(plots)) == ["history.png", "importances.png", "tracks-t-junction.png", "tracks-u-trap.png"]
    assert all((plots / f).read_bytes().startswith(b"\x89PNG") for f in os.listdir(plots))
    assert re.search(r"\d+ of 5 candidates failed the checks and were never simulated:", result.output)
    assert "u-trap" in result.output and "t-junction" in result.output and f"wrote {out}" in result.output
    if outcome["best"]["number"] != 0:
        assert f"+const AHEAD = {best['AHEAD']} tune 4 .. 8 step 2" in result.output


def test_a_spec_that_fails_the_checks_as_written_is_said_at_once(tmp_path):
    spec = write(tmp_path, SPEC.replace("const VETO = -5 tune -5 .. 5 step 10", "const VETO = 5 tune -5 .. 5 step 10"))
    result = run_pfc("tune", spec, "--worlds", str(WORLDS / "u_trap.yaml"), "--trials", "50", "--study",
                     str(tmp_path / "s.db"), "--max-time", "20")
    assert result.returncode == 1, result.stderr
    assert result.stderr.startswith(f"pfc: {spec} as written fails `pfc check --strict`, so no candidate was tried:\n  ")
    import optuna
    study = optuna.load_study(study_name=tune.STUDY_NAME, storage=f"sqlite:///{tmp_path / 's.db'}")
    assert len(study.trials) == 1 and "unsafe" in study.trials[0].user_attrs


def test_worlds_and_holdouts_take_several_files_each(files):
    result = CliRunner().invoke(main, ["tune", files[0], "--worlds", files[1], files[2], "--holdout",
                                       "--seeds", "1", "--trials", "1", "--max-time", "4", "--json"])
    assert result.exit_code == 2 and "'--holdout' requires an argument" in result.output
    result = CliRunner().invoke(main, ["tune", files[0], "--worlds", files[1], files[2], "--seeds", "1",
                                       "--trials", "1", "--max-time", "4", "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["worlds"] == ["u-trap", "t-junction"]


def test_a_spec_without_tunable_constants_is_told_how_to_mark_one(tmp_path):
    spec = write(tmp_path, PAPER.replace(" tune 4 .. 10", "").replace(" tune 1 .. 10", "").replace(" tune 1 .. 24", ""))
    result = run_pfc("tune", spec, "--worlds", str(WORLDS / "u_trap.yaml"))
    assert result.returncode == 2
    assert result.stderr == f"pfc: error: {spec} has no tunable constant: mark one, e.g. `const VETO = -5 tune -10 .. -1`\n"


def test_control_c_stops_the_command_and_the_same_command_resumes(files, tmp_path):
    study = tmp_path / "s.db"
    args = ["tune", files[0], "--worlds", files[1], "--seeds", "2", "--trials", "6", "--max-time", "20",
            "--seed", "3", "--json"]
    proc = subprocess.Popen(pfc_command() + args + ["--study", str(study)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    import optuna
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            done = [t for t in optuna.load_study(study_name=tune.STUDY_NAME, storage=f"sqlite:///{study}").trials
                    if t.state.is_finished()]
        except Exception:                   # not created yet
            done = []
        if len(done) >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.fail("the tune ended before it could be interrupted: make it longer")
    assert proc.returncode == 130, err
    assert re.fullmatch(r"pfc: interrupted after \d candidates? of 6; `pfc tune` with the same arguments "
                        rf"resumes from {re.escape(str(study))}\n", err), err
    resumed = run_pfc(*args, "--study", str(study), timeout=120)
    straight = run_pfc(*args, "--study", str(tmp_path / "t.db"), timeout=120)
    assert resumed.returncode == 0 and straight.returncode == 0, resumed.stderr + straight.stderr
    assert json.loads(resumed.stdout) == json.loads(straight.stdout)


# ---------------------------------------------------------------------- a real Dask cluster
def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A Dask scheduler and two single-threaded workers, each its own process, on 127.0.0.1.
    Their folder is not the repository's: they load specs from the text sent with each task."""
    folder = tmp_path_factory.mktemp("dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__DAEMON="False")
    procs = [subprocess.Popen(dask + ["--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
                              cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for n in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                 "--nworkers", "1", "--memory-limit", "0", "--dashboard-address", ":0", "--name", f"w{n}",
                 "--local-directory", str(folder / f"w{n}")],
                cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
            pids = client.run(os.getpid)            # worker address -> its process
            assert len(pids) == 2 and len(set(pids.values()) | {os.getpid()}) == 3
        yield address
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs[::-1]:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_compare_on_the_cluster_gives_the_local_result_byte_for_byte(cluster, files, tmp_path):
    args = ["compare", files[0], "--world", files[1], "--seeds", "3", "--max-time", "20", "--json"]
    local = run_pfc(*args)
    remote = run_pfc(*args, "--scheduler", cluster, timeout=120)
    assert local.returncode == 0 and remote.returncode == 0, local.stderr + remote.stderr
    assert remote.stdout == local.stdout
    assert len(json.loads(local.stdout)["runs"]) == 6


def test_a_tune_on_the_cluster_gives_the_local_result_byte_for_byte(cluster, files):
    args = ["tune", files[0], "--worlds", files[1], files[2], "--seeds", "2", "--trials", "4", "--max-time", "20",
            "--seed", "3", "--json"]
    local = run_pfc(*args, timeout=120)
    remote = run_pfc(*args, "--scheduler", cluster, timeout=180)
    assert local.returncode == 0 and remote.returncode == 0, local.stderr + remote.stderr
    assert remote.stdout == local.stdout
    assert len(json.loads(local.stdout)["candidates"]) == 4


def test_the_workers_ran_the_tasks(cluster, files):
    """Not this process: each task's run reports the worker's process."""
    loaded = load(files[0])
    work = batch.tasks_of(loaded, load_world(files[1]), 4, ("potential",), 4.0, trail=False)
    pool = batch.Cluster(cluster)
    try:
        pids = pool.client.map(lambda _: os.getpid(), range(8), pure=False)
        assert os.getpid() not in set(pool.client.gather(pids))
        results = pool.map(work)
    finally:
        pool.close()
    local = batch.Local(1).map(work)
    assert results == local


def test_a_run_that_fails_on_a_worker_is_said_in_one_line(cluster, files, tmp_path):
    """A task whose spec does not load on the worker (what a version mismatch would look like)
    fails there, and the parent says so in one line that names the cluster."""
    loaded = load(files[0])
    work = batch.tasks_of(loaded, load_world(files[1]), 1, ("potential",), 4.0, trail=False,
                          root_text="robot {")
    pool = batch.Cluster(cluster)
    try:
        with pytest.raises(batch.ClusterError, match=r"a run failed on the cluster at tcp://127\.0\.0\.1:\d+: "
                                                     r"TaskError: .*spec\.pf: the spec sent with the task does not load"):
            pool.map(work)
    finally:
        pool.close()


def test_an_unreachable_scheduler_is_said_in_one_line(files):
    port = _free_port()
    result = run_pfc("compare", files[0], "--world", files[1], "--seeds", "1", "--scheduler",
                     f"tcp://127.0.0.1:{port}", timeout=60)
    assert result.returncode == 2
    assert result.stderr.startswith(f"pfc: error: cannot reach the Dask scheduler at tcp://127.0.0.1:{port}: ")
    assert result.stderr.count("\n") == 1
