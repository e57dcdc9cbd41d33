"""What pfc worked out about a spec's files, kept between commands (pfc.cache): each file's
parse and each spec's check report, read back only for the same files and the same pfc, and
never worth less than no cache when something is wrong."""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

import pfc.check
from pfc import cache
from pfc.check import check_report
from pfc.lang import loader
from pfc.diagnostics import render_all
from pfc.lang.loader import load

ROOT = Path(__file__).resolve().parent.parent
# the paper's spec with a property it breaks: a counterexample, with readings, in the output
BROKEN = (ROOT / "specs" / "quadruped.pf").read_text() + "\nassert never selects L\n"


@pytest.fixture
def own_temp(tmp_path, monkeypatch):
    """A temp folder of this test's own: the cache lives in it, and nothing else's is touched."""
    temp = tmp_path / "tmp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    monkeypatch.delenv("PFC_NO_CACHE", raising=False)
    return temp


@pytest.fixture
def counted(monkeypatch):
    """How many times the exhaustive checks really ran."""
    runs = []
    real = pfc.check._exhaustive
    monkeypatch.setattr(pfc.check, "_exhaustive", lambda spec: runs.append(spec) or real(spec))
    return runs


def checked(path: Path):
    loaded = load(str(path), cached=True)
    found, report = check_report(loaded.spec, True, loaded.sources)
    return render_all(found, loaded.sources), report


def entries(temp: Path) -> list[Path]:
    return sorted(temp.rglob(cache.PREFIX + "*"))


def test_the_same_spec_is_judged_once_and_read_back_the_same(tmp_path, own_temp, counted):
    spec = tmp_path / "broken.pf"
    spec.write_text(BROKEN)
    first = checked(spec)
    assert "confirmed: from power-on" in first[0]
    assert len(entries(own_temp)) == 2 and len(counted) == 1        # the file's parse, the report
    again = checked(spec)
    assert again == first and len(counted) == 1            # read back: the checks did not run
    assert again[1].properties == first[1].properties and again[1].situations > 0


def test_an_edit_that_only_moves_lines_is_judged_again(tmp_path, own_temp, counted):
    spec = tmp_path / "broken.pf"
    spec.write_text(BROKEN)
    first, _ = checked(spec)
    spec.write_text("\n" + BROKEN)                       # one blank line on top: every span moves
    moved, _ = checked(spec)
    assert len(counted) == 2 and moved != first
    line = next(ln for ln in first.splitlines() if "broken.pf:" in ln)
    row = int(line.split("broken.pf:")[1].split(":")[0])
    assert f"broken.pf:{row + 1}:" in moved


def test_the_same_text_at_another_path_is_another_entry(tmp_path, own_temp, counted):
    for name in ("a.pf", "b.pf"):
        (tmp_path / name).write_text(BROKEN)
        out, _ = checked(tmp_path / name)
        assert f"{name}:" in out
    assert len(counted) == 2 and len(entries(own_temp)) == 4


def test_a_changed_pfc_is_a_new_key(tmp_path, own_temp, counted, monkeypatch):
    spec = tmp_path / "broken.pf"
    spec.write_text(BROKEN)
    checked(spec)
    monkeypatch.setattr(cache, "_code", "another pfc")
    checked(spec)
    assert len(counted) == 2 and len(entries(own_temp)) == 4


def test_the_code_digest_covers_pfcs_own_files(tmp_path, monkeypatch):
    # a copy of pfc with one line of verify.py changed digests differently from the original
    copy = tmp_path / "pfc"
    import shutil
    shutil.copytree(ROOT / "pfc", copy, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.c"))
    probe = "import pfc.cache as c; print(c._code_digest())"
    env = dict(os.environ, PYTHONPATH=str(tmp_path))
    before = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True)
    with open(copy / "check" / "verify.py", "a") as f:
        f.write("\n# changed\n")
    after = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert before.returncode == after.returncode == 0, before.stderr + after.stderr
    assert before.stdout.strip() != after.stdout.strip() and len(after.stdout.strip()) == 64


def test_a_damaged_entry_is_judged_again(tmp_path, own_temp, counted):
    spec = tmp_path / "broken.pf"
    spec.write_text(BROKEN)
    first = checked(spec)
    [entry] = [e for e in entries(own_temp) if e.stat().st_size < 20_000]     # the report, not the parse
    entry.write_bytes(entry.read_bytes()[:40])           # truncated
    assert checked(spec) == first and len(counted) == 2
    entry.write_bytes(b"not a pickle at all")
    assert checked(spec) == first and len(counted) == 3
    assert checked(spec) == first and len(counted) == 3    # and the entry is whole again


def test_no_cache_when_asked_or_when_it_cannot_be_written(tmp_path, own_temp, counted, monkeypatch):
    spec = tmp_path / "broken.pf"
    spec.write_text(BROKEN)
    monkeypatch.setenv("PFC_NO_CACHE", "1")
    first = checked(spec)
    checked(spec)
    assert len(counted) == 2 and entries(own_temp) == []
    monkeypatch.delenv("PFC_NO_CACHE")
    blocked = tmp_path / "a file, not a folder"
    blocked.write_text("")
    monkeypatch.setattr(cache, "folder", lambda: str(blocked))
    assert checked(spec) == first and checked(spec) == first and len(counted) == 4


def test_only_the_newest_entries_are_kept(tmp_path, own_temp, monkeypatch):
    monkeypatch.setattr(cache, "KEEP", 2)
    for n in range(4):
        cache.store(f"key{n}", n)
        stamp = (n + 1) * 10**9                          # in the order stored, all in the past
        [entry] = [p for p in entries(own_temp) if p.name == cache.PREFIX + f"key{n}"]
        os.utime(entry, ns=(stamp, stamp))
    kept = entries(own_temp)
    assert len(kept) == 2 and [cache.load(f"key{n}") for n in range(4)] == [None, None, 2, 3]


@pytest.fixture
def parses(monkeypatch):
    """How many times a file was really parsed."""
    runs = []
    real = loader.parse_text
    monkeypatch.setattr(loader, "parse_text", lambda text, path: runs.append(path) or real(text, path))
    return runs


def test_a_files_parse_is_kept_and_read_back_whole(tmp_path, own_temp, parses):
    (tmp_path / "frame.pf").write_text("# a shared part\nconst SHARED = 3\n")
    spec = tmp_path / "root.pf"
    spec.write_text('import "frame.pf"\n' + BROKEN)
    first = load(str(spec), cached=True)
    assert len(parses) == 2 and first.spec is not None
    again = load(str(spec), cached=True)
    assert len(parses) == 2                                     # both files read back
    assert again.spec == first.spec and again.sources == first.sources and again.comments == first.comments
    assert [f.path for f in again.spec.files] == [str(spec), str(tmp_path / "frame.pf")]
    (tmp_path / "frame.pf").write_text("# a shared part, edited\nconst SHARED = 3\n")
    third = load(str(spec), cached=True)
    assert len(parses) == 3 and third.comments[str(tmp_path / "frame.pf")] != first.comments[str(tmp_path / "frame.pf")]
    load(str(spec))                                             # not asked to: parsed afresh
    assert len(parses) == 5


def test_a_syntax_error_is_kept_with_its_position(tmp_path, own_temp, parses):
    bad = tmp_path / "bad.pf"
    bad.write_text("robot x {\n  directions { F 0\n}\nmodule {\n")
    first = load(str(bad), cached=True)
    again = load(str(bad), cached=True)
    assert len(parses) == 1 and first.diagnostics and render_all(again.diagnostics, again.sources) == \
        render_all(first.diagnostics, first.sources)


def test_pfc_check_twice_prints_the_same(tmp_path):
    spec = tmp_path / "broken.pf"
    spec.write_text(BROKEN)
    env = dict(os.environ, TMPDIR=str(tmp_path))
    env.pop("PFC_NO_CACHE", None)
    runs = [subprocess.run([sys.executable, "-m", "pfc.cli", "check", str(spec)], cwd=ROOT, env=env,
                           capture_output=True, text=True) for _ in range(2)]
    assert runs[0].returncode == runs[1].returncode != 0        # the broken property fails the check
    assert (runs[0].stdout, runs[0].stderr) == (runs[1].stdout, runs[1].stderr)
    assert "never selects L" in runs[0].stderr and entries(tmp_path)
