"""The `pfc` console script end to end: exit codes, output, and no tracebacks on bad input."""

import re
import subprocess

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import EXAMPLES, MINI, ROOT, pfc_command, run_pfc, write
from fuzzing import Judge


def test_check_the_paper_spec_says_what_it_proved():
    r = run_pfc("check", "specs/quadruped.pf")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    # the spec's own declarations, copied from specs/quadruped.pf: each is reported as proved,
    # and nothing else is said
    assert lines[:3] == ["specs/quadruped.pf: ok: 3 modules, 28 states, 67 transitions, 3 modes",
                         "  sound: every state of 4 machines reachable, none a trap",     # 3 modules and the modes
                         "  held: Avoid: Urgent only -> RotateLeft, RotateRight"]
    assert re.fullmatch(r"  guards: no two transitions of one priority both hold, in [\d,]+ situations "
                        r"\(each state with each sensor level\)", lines[3])
    assert re.fullmatch(r"  proved over [\d,]+ reachable configurations:", lines[4])
    assert lines[5:] == ["    never selects each dist <= near", "    selects B only when Avoid in Urgent",
                         "    never selects each sweep <= danger",
                         "  body: every direction's path is seen by an element that forbids it"]
    assert r.stderr == ""


def test_check_claims_nothing_a_warning_contradicts_and_counts_in_words(tmp_path):
    """Two transitions of one priority that both fire: a warning, and no claim about the guards."""
    path = write(tmp_path, MINI.replace("        -> Blocked when dist[1] <= near\n",
                                        "        -> Blocked when dist[1] <= near\n        -> Blocked when dist[0] <= near\n"))
    r = run_pfc("check", path)
    assert r.returncode == 0 and "warning" in r.stderr
    assert r.stdout.splitlines()[0] == f"{path}: ok: 1 module, 2 states, 3 transitions, 1 mode, 1 warning"
    assert "guards:" not in r.stdout and "no properties declared" in r.stdout
    r = run_pfc("check", "--strict", path)
    assert r.returncode == 1 and f"{path}: 0 errors, 1 warning" in r.stderr


def too_big_to_check():
    """MINI with 14 distance elements, each told apart at near and at far: 3**14 joint levels in
    each of two states, over verify.MAX_READINGS."""
    angles = (90, 75, 60, 45, 30, 15, 5, 0, -5, -15, -30, -45, -60, -90)
    guards = ["L"] * 6 + ["F"] * 3 + ["R"] * 5
    text = MINI
    for old, new in [("distance[3]", f"distance[{len(angles)}]"),
                     ("    at     90  0 -90\n    guards  L  F   R\n",
                      f"    at {' '.join(map(str, angles))}\n    guards {' '.join(guards)}\n"),
                     ("-> Blocked when dist[1] <= near", "-> Blocked when any dist <= near"),
                     ("-> Clear when dist[1] >= far", "-> Clear when all dist >= far")]:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def test_check_of_a_spec_too_big_to_verify_claims_no_guards_and_no_properties(tmp_path):
    path = write(tmp_path, too_big_to_check())
    r = run_pfc("check", path)
    assert r.returncode == 0, r.stderr
    assert re.search(r"warning\[W0502\]: module `Avoid` meets [\d,]+ combinations", r.stderr), r.stderr
    assert r.stdout.splitlines() == [f"{path}: ok: 1 module, 2 states, 2 transitions, 1 mode, 1 warning",
                                     "  sound: every state of 2 machines reachable, none a trap",
                                     "  guards and properties: not verified (see the warning)"]


def test_check_claims_no_body_beside_a_blind_zone_warning():
    """The paper's spec before it had a body: blind at the front corners (W0503), and the summary
    says nothing of the body, while it still reports what was proved."""
    path = "tests/specs/quadruped_before.pf"
    r = run_pfc("check", path)
    assert r.returncode == 0, r.stderr
    assert "warning[W0503]: direction F:" in r.stderr
    assert re.search(r"^  guards: no two transitions", r.stdout, re.M), r.stdout
    assert "body" not in r.stdout


def test_check_several_files_one_line_each():
    files = [str(p.relative_to(ROOT)) for p in EXAMPLES if "common" not in p.parts]
    r = run_pfc("check", "-q", *files)
    assert r.returncode == 0, r.stderr
    assert [line.split(":")[0] for line in r.stdout.splitlines()] == files


def test_invalid_spec_exits_1_with_positioned_diagnostics(tmp_path):
    path = write(tmp_path, MINI.replace("-> Clear when", "-> Claer when").replace("L 4,", "L 40,"))
    r = run_pfc("check", path)
    assert r.returncode == 1 and r.stdout == ""
    assert r.stderr.splitlines() == [
        f"{path}:38:9: error[E0301]: potential 40 is outside the declared range -10 .. 10",
        "          L 40, R 3, F -5, B -10",
        "          ^~~~",
        f"{path}:39:12: error[E0205]: module `Avoid` has no state `Claer`",
        "          -> Claer when dist[1] >= far",
        "             ^~~~~",
        "  hint: did you mean `Clear`?",
        f"{path}: 2 errors, 0 warnings"]


def test_usage_errors_exit_2(tmp_path):
    # click's usage errors: the usage line, then what is wrong (click words it, per its version)
    r = run_pfc("check")
    lines = r.stderr.splitlines()
    assert r.returncode == 2 and lines[0] == "Usage: pfc check [OPTIONS] SPECS..." and r.stdout == ""
    assert lines[-1].startswith("Error: Missing argument") and "SPECS" in lines[-1]
    r = run_pfc("check", "--no-such-flag", "x.pf")
    lines = r.stderr.splitlines()
    assert r.returncode == 2 and lines[0] == "Usage: pfc check [OPTIONS] SPECS..." and r.stdout == ""
    assert lines[-1].startswith("Error: No such option") and "--no-such-flag" in lines[-1]
    r = run_pfc("check", str(tmp_path / "missing.pf"))
    assert r.returncode == 2 and r.stderr == f"pfc: error: {tmp_path / 'missing.pf'}: no such file\n"


def test_strict_makes_warnings_errors(tmp_path):
    path = write(tmp_path, MINI.replace("mode Run initial {", "module Idle uses dist { else 0 }\n\nmode Run initial {"))
    assert run_pfc("check", path).returncode == 0
    r = run_pfc("check", "--strict", path)
    assert r.returncode == 1 and "warning[W0403]: no event mode switches on module `Idle`" in r.stderr


def test_fmt_check_passes_on_every_example():
    r = run_pfc("fmt", "--check", *[str(p.relative_to(ROOT)) for p in EXAMPLES])
    assert r.returncode == 0, r.stderr


def test_fmt_rewrites_in_place_and_is_idempotent(tmp_path):
    messy = MINI.replace("    potential -10 .. 10", "potential   -10..10  # range").replace("F GO, B -10", "F GO B -10")
    path = write(tmp_path, messy)
    r = run_pfc("fmt", "--check", path)
    assert r.returncode == 1 and r.stderr == f"{path}: not in canonical form (run `pfc fmt {path}`)\n"
    assert open(path).read() == messy                          # --check changes nothing
    # and shows what would change: a unified diff whose patch gives what `pfc fmt` writes; its
    # changed lines are the two edits and the columns of `at` and `guards` lined up
    lines = r.stdout.splitlines()
    assert lines[0] == f"--- {path}" and lines[1] == f"+++ {path} (pfc fmt)"
    assert [line for line in lines[2:] if line[:1] in "+-"] == [
        "-potential   -10..10  # range", "+    potential -10 .. 10    # range",
        "-    at     90  0 -90", "-    guards  L  F   R", "+    at      90   0 -90", "+    guards   L   F   R",
        "-        F GO B -10, else 0", "+        F GO, B -10, else 0"]
    assert run_pfc("fmt", path).returncode == 0
    once = open(path).read()
    assert "    potential -10 .. 10    # range\n" in once and "F GO, B -10" in once
    patched = tmp_path / "patched.pf"
    patched.write_text(messy)
    done = subprocess.run(["patch", "-s", str(patched)], input=r.stdout, capture_output=True, text=True)
    assert done.returncode == 0 and patched.read_text() == once, done.stderr
    assert run_pfc("fmt", path).stdout == ""                   # nothing left to change
    assert open(path).read() == once
    assert run_pfc("fmt", "--check", path).returncode == 0


def test_fmt_refuses_a_broken_file_and_leaves_it_alone(tmp_path):
    path = write(tmp_path, MINI[:200])
    r = run_pfc("fmt", path)
    assert r.returncode == 1 and "error[E0103]: unexpected end of file" in r.stderr
    assert open(path).read() == MINI[:200]


def test_garbage_through_the_console_script(tmp_path):
    for i, data in enumerate([b"\x00\xff\xfe garbage", b"robot {{{{", b"}" * 50, "\u202e\u2066robot".encode()]):
        path = tmp_path / f"g{i}.pf"
        path.write_bytes(data)
        r = run_pfc("check", str(path))
        assert r.returncode == 1, r.stderr
        assert "Traceback" not in r.stderr and f"{path}:1:" in r.stderr


# ---------------------------------------------------------------- no input gives a traceback

def _diagnose_text(tmp_path, text, exhaustive=False):
    """The diagnostics of a spec text, each checked to be positioned inside it (tests/fuzzing.py)."""
    return Judge(tmp_path, exhaustive).diagnose("spec", "fuzz.pf", text.encode("utf-8"))


def test_huge_values_are_rejected_not_looped_over(tmp_path):
    text = MINI.replace("distance[3]", "distance[100000000000000000000]").replace("stride 1 .. 4", "stride 1 .. 1000000000000")
    lines = text.splitlines()
    assert [(d.message, d.span.line, d.span.column) for d in _diagnose_text(tmp_path, text)] == [
        ("1000000000000 stride levels are too many (at most 101)", lines.index("    stride 1 .. 1000000000000 start 2 2") + 1, 5),
        ("sensor `dist` has 100000000000000000000 elements; 1 .. 64 are allowed",
         lines.index("sensor dist: distance[100000000000000000000] cm {") + 1, 1)]
    # past 4,300 digits Python refuses to convert a number: pfc stops at 100, with the place
    [d] = _diagnose_text(tmp_path, MINI.replace("const GO = 6", "const GO = " + "7" * 5000))
    assert d.message == "this number has 5,000 digits" and (d.span.line, d.span.column) == (1, 12)


def test_deep_nesting_is_a_diagnostic_not_a_recursion_error(tmp_path):
    text = MINI.replace("-> Blocked when dist[1] <= near", "-> Blocked when " + "not " * 3000 + "dist[1] <= near")
    [d] = _diagnose_text(tmp_path, text)
    assert d.message == "this is nested more than 200 levels deep" and d.span.line == 35
    text = MINI.replace("-> Blocked when dist[1] <= near", "-> Blocked when " + "(" * 3000 + "dist[1] <= near" + ")" * 3000)
    assert _diagnose_text(tmp_path, text) == []                # parentheses alone add no depth


def test_a_one_megabyte_line_and_crlf_with_a_bom(tmp_path):
    assert _diagnose_text(tmp_path, MINI.replace("const GO = 6", "const GO = 6  #" + "x" * 1_000_000)) == []
    assert _diagnose_text(tmp_path, "\ufeff" + MINI.replace("\n", "\r\n")) == []
    [d] = _diagnose_text(tmp_path, MINI.replace("const GO = 6", "const GO = 6 " + "@" * 1_000_000))
    assert (d.span.line, d.span.column) == (1, 14) and len(d.render(None)) < 500


def test_sentences_generated_from_the_grammar_never_crash(tmp_path_factory):
    from hypothesis.extra.lark import from_lark
    from lark import Lark

    # the grammar as pfc ships it, loaded without the cache (which drops what from_lark reads)
    source = (ROOT / "pfc" / "lang" / "pf.lark").read_text()
    seen = []

    @settings(max_examples=120, deadline=None)
    @given(from_lark(Lark(source, parser="lalr"), start="start"))
    def check(text):
        seen.append(_diagnose_text(tmp_path_factory.mktemp("gen"), text))

    check()
    assert len(seen) >= 100


# ---------------------------------------------------------------- issue 13: files that are not what they claim

@pytest.mark.parametrize("command", [["check"], ["fmt", "--check"], ["hardware"], ["sim", "specs/quadruped.pf", "--world"],
                                     ["sim", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--mission"]])
def test_devices_and_fifos_are_refused_before_a_byte_is_read(tmp_path, command):
    """Reproduced first: /dev/zero read until memory ran out; a FIFO hung forever."""
    import os
    fifo = tmp_path / "pipe.pf"
    os.mkfifo(fifo)
    for path, kind in (("/dev/zero", "a character device"), (str(fifo), "a FIFO")):
        r = subprocess.run(pfc_command() + command + [path], cwd=ROOT, capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
        assert f"{path}: is {kind}, not a regular file" in r.stderr


def test_an_import_of_a_device_or_fifo_is_an_error_at_the_import(tmp_path):
    import os
    os.mkfifo(tmp_path / "pipe.pf")
    for target, kind in (("/dev/zero", "a character device"), ("pipe.pf", "a FIFO")):
        path = write(tmp_path, f'import "{target}"\n' + MINI)
        r = subprocess.run(pfc_command() + ["check", path], capture_output=True, text=True, timeout=60)
        assert r.returncode == 1 and f"{path}:1:1: error[E0001]: cannot import " in r.stderr, r.stderr
        assert f"is {kind}, not a regular file" in r.stderr


def test_a_file_over_the_size_cap_is_refused(tmp_path):
    from pfc.runtime.drivers import MAX_TEXT
    path = write(tmp_path, MINI + "#" * MAX_TEXT)
    r = run_pfc("check", path)
    assert r.returncode == 2 and f"{path}: is larger than 4 MiB, the most pfc reads as a spec" in r.stderr


def test_a_chain_of_1200_imports_is_read_without_recursion(tmp_path):
    """Reproduced first: about 1,000 imports crashed `pfc check` with RecursionError."""
    n = 1200
    for i in range(n):
        (tmp_path / f"c{i}.pf").write_text(f'import "c{i + 1}.pf"\n' if i < n - 1 else MINI)
    r = run_pfc("check", str(tmp_path / "c0.pf"))
    assert r.returncode == 0 and "ok: 1 module, 2 states" in r.stdout, r.stderr
    (tmp_path / f"c{n - 1}.pf").write_text('import "c0.pf"\n' + MINI)        # and a cycle that long
    r = run_pfc("check", str(tmp_path / "c0.pf"))
    assert r.returncode == 1 and "import cycle: " in r.stderr and "Traceback" not in r.stderr


def test_a_typo_hint_in_a_two_megabyte_spec_is_found_in_linear_time(tmp_path):
    """Reproduced first: 99 s in `_one_edit` (quadratic); now well under the 30 s bound set here."""
    name = "Blocked" + "x" * 1_000_000
    text = re.sub(r"\bBlocked\b", name, MINI).replace(f"-> {name} when", f"-> {name[:-1]} when", 1)
    path = write(tmp_path, text)
    r = subprocess.run(pfc_command() + ["check", path], capture_output=True, text=True, timeout=30)
    assert r.returncode == 1 and "hint: did you mean `Blockedxxx" in r.stderr


@given(st.text("ab", max_size=6), st.text("ab", max_size=6))
def test_one_edit_against_every_deletion_and_substitution(a, b):
    from pfc.diagnostics import _one_edit
    deletions = {b[:i] + b[i + 1:] for i in range(len(b))} | {a[:i] + a[i + 1:] for i in range(len(a))}
    substitutions = {b[:i] + c + b[i + 1:] for i in range(len(b)) for c in "ab"}
    expected = a != b and (a in deletions or b in deletions or a in substitutions)
    assert _one_edit(a, b) == expected


@given(st.sets(st.text("abAB", min_size=1, max_size=5), min_size=201, max_size=260), st.text("abAB", max_size=6))
def test_a_large_pool_suggests_as_a_scan_of_every_name_would(pool, name):
    """Found by attack: 3,000 misspelt states took 59 s, each hint a difflib scan of 3,000
    names. A pool past DIFFLIB_POOL is looked up in an index; the oracle here is the scan."""
    from pfc.diagnostics import _one_edit, did_you_mean
    same_case = sorted(c for c in pool if c.lower() == name.lower())
    swaps = {name[:k] + name[k + 1] + name[k] + name[k + 2:] for k in range(len(name) - 1)}
    near = sorted(c for c in pool if c != name and (_one_edit(name, c) or c in swaps))
    expected = (same_case or near)[:1]
    assert did_you_mean(name, pool) == (f"did you mean `{expected[0]}`?" if expected else None)


@pytest.mark.parametrize("command", [
    ["graph", "specs/quadruped.pf", "-o"], ["hardware", "specs/hardware/quadruped.yaml", "-o"],
    ["sim", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--headless", "--max-time", "5", "--trace"],
    ["compare", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--seeds", "1", "--max-time", "5",
     "--plot"]])
def test_an_output_on_a_full_device_is_an_error_and_the_device_stays(tmp_path, command):
    """Found by attacking the same classes again: `--trace /dev/full` was a traceback, and as root
    `-o /dev/full` replaced the device with a regular file (the atomic rename)."""
    import os
    import stat
    r = subprocess.run(pfc_command() + command + ["/dev/full"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "/dev/full: cannot write" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    fifo = tmp_path / ("out.png" if command[0] == "compare" else "out.dot")
    os.mkfifo(fifo)
    r = subprocess.run(pfc_command() + command + [str(fifo)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "a FIFO that nobody reads" in r.stderr and stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_an_output_through_a_symlink_is_written_where_it_points(tmp_path):
    import os
    real = tmp_path / "real.dot"
    real.write_text("old")
    os.symlink(real, tmp_path / "link.dot")
    assert run_pfc("graph", "specs/quadruped.pf", "-o", str(tmp_path / "link.dot")).returncode == 0
    assert os.path.islink(tmp_path / "link.dot") and real.read_text().startswith("digraph")


@pytest.mark.parametrize("umask, file_mode, folder_mode", [(0o022, 0o644, 0o755), (0o077, 0o600, 0o700)])
def test_what_pfc_writes_follows_the_umask(tmp_path, umask, file_mode, folder_mode):
    """Files made through a private temporary (mkstemp's 0600, mkdtemp's 0700) once kept it."""
    import os
    import stat

    def pfc(*args):
        done = subprocess.run(pfc_command() + list(args), cwd=ROOT, capture_output=True, text=True, umask=umask)
        assert done.returncode == 0, done.stderr

    mode = lambda p: stat.S_IMODE(os.stat(p).st_mode)      # noqa: E731
    pfc("graph", "specs/quadruped.pf", "-o", str(tmp_path / "g.dot"))
    pfc("graph", "specs/quadruped.pf", "-o", str(tmp_path / "g.svg"))
    pfc("compile", "specs/quadruped.pf", "-o", str(tmp_path / "quadruped"))
    pfc("deploy", str(tmp_path / "quadruped"), "--to", str(tmp_path / "robot"))
    assert mode(tmp_path / "g.dot") == mode(tmp_path / "g.svg") == file_mode
    assert mode(tmp_path / "quadruped") == folder_mode and mode(tmp_path / "quadruped" / "step.py") == file_mode
    version = os.path.realpath(tmp_path / "robot" / "current")
    assert mode(version) == folder_mode and mode(os.path.join(version, "quadruped", "tables.py")) == file_mode
    os.chmod(tmp_path / "g.dot", 0o640)                    # a file replaced keeps its own mode
    pfc("graph", "specs/quadruped.pf", "-o", str(tmp_path / "g.dot"))
    assert mode(tmp_path / "g.dot") == 0o640


@pytest.mark.parametrize("robot, frame", [("quadruped", "dist, heading, ir"), ("wheeled", "dist, back, skim"),
                                          ("hexapod", "skim, dist, heading, ir")])
def test_init_makes_a_project_that_checks_clean_and_simulates(tmp_path, robot, frame):
    r = run_pfc("init", "mybot", "--robot", robot, "--dir", str(tmp_path))
    assert r.returncode == 0, r.stderr
    project = tmp_path / "mybot"
    spec = (project / "mybot.pf").read_text()
    assert "robot mybot {" in spec and f"robot {robot} {{" not in spec
    assert f"  frame: [{frame}]" in (project / "hardware.yaml").read_text()      # the spec's sensors, in order
    r = run_pfc("check", "--strict", str(project / "mybot.pf"))
    assert r.returncode == 0 and r.stderr == "", r.stderr
    r = run_pfc("hardware", str(project / "hardware.yaml"), "--spec", str(project / "mybot.pf"))
    assert r.returncode == 0, r.stderr
    r = run_pfc("sim", str(project / "mybot.pf"), "--world", str(project / "world.yaml"), "--headless", "--json",
                "--max-time", "30", "--strict")
    assert r.returncode == 0, r.stderr
    import json
    metrics = json.loads(r.stdout)
    assert metrics["collisions"] == 0 and metrics["path_length_cm"] > 50


def test_init_never_overwrites_and_refuses_a_name_that_is_no_identifier(tmp_path):
    (tmp_path / "mybot").mkdir()
    (tmp_path / "mybot" / "notes.txt").write_text("mine")
    r = run_pfc("init", "mybot", "--dir", str(tmp_path))
    assert r.returncode == 2 and "already exists" in r.stderr
    assert [p.name for p in (tmp_path / "mybot").iterdir()] == ["notes.txt"]
    r = run_pfc("init", "my-bot", "--dir", str(tmp_path))
    assert r.returncode == 2 and "cannot name a robot" in r.stderr and not (tmp_path / "my-bot").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mybot"]        # no scratch folder left behind


def test_a_spec_without_a_mission_is_told_it_can_reach_no_goal():
    r = run_pfc("sim", "specs/wheeled.pf", "--world", "specs/worlds/t_junction.yaml", "--headless", "--max-time", "2")
    assert r.returncode == 0 and "specs/wheeled.pf declares no mission, so no run reaches a goal" in r.stderr
    r = run_pfc("sim", "specs/quadruped.pf", "--world", "specs/worlds/t_junction.yaml", "--headless", "--max-time", "2")
    assert r.returncode == 0 and "mission" not in r.stderr


def _complete(words: str, cwd=ROOT) -> list[str]:
    """What bash completion offers for the last of `words` (click's protocol: type,value lines)."""
    import os
    env = {**os.environ, "_PFC_COMPLETE": "bash_complete", "COMP_WORDS": words, "COMP_CWORD": str(len(words.split(" ")) - 1)}
    done = subprocess.run(pfc_command(), cwd=cwd, env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()


def test_completion_offers_specs_worlds_and_the_specs_modules():
    worlds = sorted(p.name for p in (ROOT / "specs" / "worlds").glob("*.yaml"))
    assert _complete("pfc compare specs/quadruped.pf --world specs/worlds/") == \
        [f"plain,specs/worlds/{w}" for w in worlds]
    assert _complete("pfc compare specs/quadruped.pf --world specs/worlds/t_") == ["plain,specs/worlds/t_junction.yaml"]
    offered = _complete("pfc check specs/")
    assert {"plain,specs/quadruped.pf", "plain,specs/hexapod.pf", "plain,specs/wheeled.pf",
            "plain,specs/worlds/"} <= set(offered) and not any(".yaml" in o for o in offered)
    assert _complete("pfc check spe") == ["file,spe"]        # only a folder: the shell's own path completion
    assert _complete("pfc graph specs/quadruped.pf --module ") == ["plain,Avoid", "plain,Compass", "plain,LMnavi",
                                                                   "plain,modes"]


def test_help_shows_whole_descriptions_examples_and_the_version():
    r = run_pfc("--help")
    commands = r.stdout.split("Commands:")[1]
    assert "..." not in commands and "…" not in commands
    names = [line.split()[0] for line in commands.strip().splitlines()]
    assert {"check", "init", "sim", "graph", "compile", "deploy", "explain"} <= set(names)
    for name in names:
        text = run_pfc(name, "--help").stdout
        assert re.search(r"^ +(\w+: +)?(pfc|python -m) ", text, re.M), f"`pfc {name} --help` has no example"
    from pfc import __version__
    assert run_pfc("-V").stdout == run_pfc("--version").stdout == f"pfc, version {__version__}\n"
