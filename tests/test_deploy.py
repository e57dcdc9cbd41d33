"""`pfc deploy`: to a real folder, and over real ssh to an sshd on 127.0.0.1 that the fixture starts."""

import contextlib
import json
import os
import shutil
import socket
import subprocess
import sys
import time

import pytest

from conftest import ROOT, run_pfc

SSHD = shutil.which("sshd") or ("/usr/sbin/sshd" if os.path.exists("/usr/sbin/sshd") else None)


@pytest.fixture
def package(tmp_path):
    folder = tmp_path / "pkg" / "quadruped"
    shutil.copytree(ROOT / "generated" / "quadruped", folder, ignore=shutil.ignore_patterns("__pycache__"))
    return folder


def live_decision(root):
    done = subprocess.run([sys.executable, "-S", "-c", "import quadruped; print(quadruped.Controller({'route': [1, 2]})"
                           ".step({'dist': [100] * 8, 'heading': 0, 'ir': [None] * 7, 'skim': [100] * 2}).behavior)"],
                          cwd=os.path.join(root, "current"), capture_output=True, text=True)
    return done.stdout.strip() or done.stderr


def test_deploy_to_a_folder_is_versioned_and_swapped(package, tmp_path):
    target = tmp_path / "robot"
    dry = run_pfc("deploy", str(package), "--to", str(target), "--dry-run")
    assert dry.returncode == 0 and dry.stdout.startswith("dry run: install quadruped-") and not target.exists()
    r = run_pfc("deploy", str(package), "--to", str(target))
    assert r.returncode == 0, r.stderr
    version = os.readlink(target / "current")
    assert version.startswith("versions/quadruped-") and live_decision(target) == "GoForward"
    again = run_pfc("deploy", str(package), "--to", str(target))
    assert "already current" in again.stdout and os.readlink(target / "current") == version


def test_a_package_that_does_not_match_its_manifest_is_refused(package, tmp_path):
    target = tmp_path / "robot"
    assert run_pfc("deploy", str(package), "--to", str(target)).returncode == 0
    before = os.readlink(target / "current")
    with open(package / "tables.py", "a") as f:
        f.write("# edited by hand\n")
    r = run_pfc("deploy", str(package), "--to", str(target))
    assert r.returncode == 1 and "tables.py does not match the manifest" in r.stderr
    (package / "notes.txt").write_text("x")
    r = run_pfc("deploy", str(package), "--to", str(target))
    assert r.returncode == 1 and "notes.txt is not in the manifest" in r.stderr, r.stderr
    assert os.readlink(target / "current") == before and live_decision(target) == "GoForward"


def test_a_fifo_where_a_manifest_belongs_is_refused_not_waited_on(package, tmp_path):
    """Found by attack: a FIFO named manifest.json (in the package, in the live version on the
    robot, in a compile's output folder) was opened with plain open() and hung pfc for good."""
    target = tmp_path / "robot"
    assert run_pfc("deploy", str(package), "--to", str(target)).returncode == 0
    live = target / os.readlink(target / "current") / "quadruped" / "manifest.json"
    live.unlink()
    os.mkfifo(live)                                # the live version's manifest: unknown, so copy all
    (package / "tables.py").write_text((package / "tables.py").read_text())    # unchanged
    r = run_pfc("deploy", str(package), "--to", str(target), "--dry-run", timeout=30)
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    (package / "manifest.json").unlink()
    os.mkfifo(package / "manifest.json")
    r = run_pfc("deploy", str(package), "--to", str(target), timeout=30)
    assert r.returncode == 1 and "is a FIFO, not a regular file" in r.stderr, r.stderr
    out = tmp_path / "out"
    out.mkdir()
    os.mkfifo(out / "manifest.json")
    r = run_pfc("compile", "specs/quadruped.pf", "-o", str(out), timeout=60)
    assert r.returncode != 0 and "holds files pfc did not generate" in r.stderr, r.stderr


def test_a_target_inside_the_package_is_refused(package, tmp_path):
    """Found by attack: deploying a package into a folder of its own copied it into itself."""
    before = sorted(os.listdir(package))
    for target in (package / "robot", package):
        r = run_pfc("deploy", str(package), "--to", str(target), timeout=30)
        assert r.returncode == 1 and "is inside the package" in r.stderr, r.stderr
    assert sorted(os.listdir(package)) == before


def test_a_copy_failing_midway_leaves_the_live_version(package, tmp_path, monkeypatch):
    from pfc import deploy

    target = tmp_path / "robot"
    deploy.deploy_local(str(package), str(target))
    before = os.readlink(target / "current")
    other = tmp_path / "pkg2" / "quadruped"
    shutil.copytree(ROOT / "generated" / "hexapod", other)
    real_copy = shutil.copyfile
    count = []

    def failing_copy(src, dst, **kw):       # the disk fills up at the third file
        count.append(src)
        if len(count) == 3:
            raise OSError(28, "No space left on device")
        return real_copy(src, dst, **kw)

    monkeypatch.setattr(shutil, "copyfile", failing_copy)
    with pytest.raises(OSError, match="No space left on device"):    # the copy's own error, not another
        deploy.deploy_local(str(other), str(target))
    assert os.readlink(target / "current") == before and live_decision(target) == "GoForward"
    assert sorted(os.listdir(target / "versions")) == [os.path.basename(before)]      # no half version left
    assert not (target / "previous").exists()


def test_a_copy_altered_after_it_landed_is_refused_and_the_live_version_stays(package, tmp_path, monkeypatch):
    """Fault injected into the copy step: the copy is made, then one of its files changes (a bad
    disk, another process) before deploy reads it back. The hash check of the copy must catch it."""
    from pfc import deploy

    target = tmp_path / "robot"
    deploy.deploy_local(str(package), str(target))
    before = os.readlink(target / "current")
    other = tmp_path / "pkg2" / "quadruped"
    shutil.copytree(ROOT / "generated" / "hexapod", other, ignore=shutil.ignore_patterns("__pycache__"))
    real_copytree, altered = shutil.copytree, []

    def copytree_then_alter(src, dst, *args, **kw):
        out = real_copytree(src, dst, *args, **kw)
        with open(os.path.join(dst, "tables.py"), "a") as f:
            f.write("# altered after it was copied\n")
        altered.append(dst)
        return out

    monkeypatch.setattr(shutil, "copytree", copytree_then_alter)
    with pytest.raises(deploy.DeployError, match=r"^tables\.py changed while it was copied; nothing was changed$"):
        deploy.deploy_local(str(other), str(target))
    assert len(altered) == 1 and not os.path.exists(altered[0])   # the altered copy is gone
    assert os.readlink(target / "current") == before and live_decision(target) == "GoForward"
    assert sorted(os.listdir(target / "versions")) == [os.path.basename(before)]
    assert not (target / "previous").exists()


KILLED_DEPLOY = """
import os, shutil, signal, sys
sys.path.insert(0, {root!r})
from pfc import deploy
real, count = shutil.copyfile, []
def copyfile(src, dst, **kw):          # killed by the kernel while the third file is copied
    count.append(src)
    if len(count) == 3:
        os.kill(os.getpid(), signal.SIGKILL)
    return real(src, dst, **kw)
shutil.copyfile = copyfile
deploy.deploy_local({package!r}, {target!r})
"""


def test_a_deploy_killed_midway_leaves_the_live_version_and_the_next_one_cleans_up(package, tmp_path):
    from pfc import deploy

    target = tmp_path / "robot"
    deploy.deploy_local(str(package), str(target))
    before = os.readlink(target / "current")
    other = tmp_path / "pkg2" / "quadruped"
    shutil.copytree(ROOT / "generated" / "hexapod", other)
    script = KILLED_DEPLOY.format(root=str(ROOT), package=str(other), target=str(target))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == -9, done.stderr
    half = [p for p in os.listdir(target / "versions") if p.startswith(".copy.")]
    assert half                                              # it died with a version half copied
    assert os.readlink(target / "current") == before and live_decision(target) == "GoForward"
    deploy.deploy_local(str(other), str(target))
    # the hexapod's controller is live now: its first command is its own `Walk`
    assert os.readlink(target / "current") != before and live_decision(target) == "Walk"
    assert not [p for p in os.listdir(target / "versions") if p.startswith(".")]
    assert not [p for p in os.listdir(target) if p.startswith(".")]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def running_sshd(d, sftp="internal-sftp"):
    """An sshd on 127.0.0.1 with keys of its own in folder d, `sftp` its sftp subsystem (what scp
    copies with); (port, the user's key) while it runs, stopped however the test ends."""
    if SSHD is None:
        pytest.skip("openssh-server is installed by .ci/run")
    d.mkdir()
    subprocess.run(["ssh-keygen", "-q", "-t", "ed25519", "-N", "", "-f", str(d / "host")], check=True)
    subprocess.run(["ssh-keygen", "-q", "-t", "ed25519", "-N", "", "-f", str(d / "user")], check=True)
    shutil.copy(d / "user.pub", d / "authorized_keys")
    os.chmod(d / "authorized_keys", 0o600)
    port = free_port()
    (d / "config").write_text(
        f"Port {port}\nListenAddress 127.0.0.1\nHostKey {d / 'host'}\nAuthorizedKeysFile {d / 'authorized_keys'}\n"
        f"PidFile {d / 'pid'}\nPasswordAuthentication no\nKbdInteractiveAuthentication no\nUsePAM no\n"
        f"StrictModes no\nPermitRootLogin prohibit-password\nSubsystem sftp {sftp}\n")
    os.makedirs("/run/sshd", exist_ok=True)
    proc = subprocess.Popen([SSHD, "-D", "-e", "-f", str(d / "config")], stderr=subprocess.PIPE)
    try:
        options = ["-p", str(port), "-i", str(d / "user"), "-o", "StrictHostKeyChecking=no",
                   "-o", "UserKnownHostsFile=/dev/null", "-o", "BatchMode=yes", "-o", "LogLevel=ERROR"]
        deadline = time.monotonic() + 15
        while subprocess.run(["ssh", *options, "127.0.0.1", "true"], capture_output=True).returncode != 0:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "sshd did not come up"
            time.sleep(0.2)
        yield port, d / "user"
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@pytest.fixture
def sshd(tmp_path):
    with running_sshd(tmp_path / "sshd") as server:
        yield server


def ssh_args(port, key):
    return ["--port", str(port), "--identity", str(key), "--ssh-option", "StrictHostKeyChecking=no",
            "--ssh-option", "UserKnownHostsFile=/dev/null", "--ssh-option", "BatchMode=yes",
            "--ssh-option", "LogLevel=ERROR"]


def test_deploy_over_ssh_on_loopback(package, tmp_path, sshd):
    port, key = sshd
    target = tmp_path / "remote"
    user = os.environ.get("USER") or "root"
    args = ["--port", str(port), "--identity", str(key), "--ssh-option", "StrictHostKeyChecking=no",
            "--ssh-option", "UserKnownHostsFile=/dev/null", "--ssh-option", "BatchMode=yes",
            "--ssh-option", "LogLevel=ERROR"]
    dry = run_pfc("deploy", str(package), "--to", f"{user}@127.0.0.1:{target}", "--dry-run", *args)
    assert dry.returncode == 0, dry.stderr
    assert "install quadruped-" in dry.stdout and not target.exists()
    r = run_pfc("deploy", str(package), "--to", f"{user}@127.0.0.1:{target}", *args)
    assert r.returncode == 0, r.stderr
    assert os.readlink(target / "current").startswith("versions/quadruped-")
    assert live_decision(target) == "GoForward"
    manifest = json.loads((package / "manifest.json").read_text())
    for name, digest in manifest["files"].items():
        import hashlib
        assert hashlib.sha256((target / "current" / "quadruped" / name).read_bytes()).hexdigest() == digest
    again = run_pfc("deploy", str(package), "--to", f"{user}@127.0.0.1:{target}", *args)
    assert "already current" in again.stdout


# the robot's side of scp: its sftp server, and then, before the session ends (so before scp
# returns and deploy reads the hashes back), one file of each copy being made is changed
ALTERING_SFTP = """#!/bin/sh
{server} "$@"
status=$?
for f in {versions}/.*.tmp/tables.py; do
    [ -f "$f" ] && printf '# altered on the robot after it landed\\n' >> "$f" && echo "$f" >> {altered}
done
exit $status
"""


def test_a_copy_altered_on_the_robot_after_scp_is_refused_and_the_live_version_stays(package, tmp_path):
    """Fault injected on the remote side: the files arrive whole, then one changes before deploy
    checks them where they landed. The check must refuse the version and leave `current` alone."""
    server = next((p for p in ("/usr/lib/openssh/sftp-server", "/usr/libexec/openssh/sftp-server",
                               "/usr/libexec/sftp-server") if os.path.exists(p)), None)
    if server is None:
        pytest.skip("no sftp-server to wrap")
    target, altered = tmp_path / "remote", tmp_path / "altered.txt"
    hook = tmp_path / "altering-sftp"
    hook.write_text(ALTERING_SFTP.format(server=server, versions=target / "versions", altered=altered))
    hook.chmod(0o755)
    user = os.environ.get("USER") or "root"
    with running_sshd(tmp_path / "sshd", sftp=str(hook)) as (port, key):
        assert run_pfc("deploy", str(package), "--to", str(target)).returncode == 0    # v1, put there locally
        before = os.readlink(target / "current")
        other = tmp_path / "pkg2" / "quadruped"
        shutil.copytree(ROOT / "generated" / "hexapod", other, ignore=shutil.ignore_patterns("__pycache__"))
        r = run_pfc("deploy", str(other), "--to", f"{user}@127.0.0.1:{target}", *ssh_args(port, key))
    assert r.returncode == 1, r.stdout + r.stderr
    assert r.stderr == f"pfc: error: the files on {user}@127.0.0.1 do not match the manifest; the live version is " \
                       "unchanged\n", r.stderr
    assert len(altered.read_text().splitlines()) == 1           # the hook ran, on the one copy
    assert os.readlink(target / "current") == before and live_decision(target) == "GoForward"
    assert sorted(os.listdir(target / "versions")) == [os.path.basename(before)]    # the copy removed
    assert not (target / "previous").exists()


# ---------------------------------------------------------------- issue 13: what a deploy must refuse

def rewrite_manifest(package, **changes):
    path = package / "manifest.json"
    manifest = json.loads(path.read_text())
    manifest.update(changes)
    path.write_text(json.dumps(manifest))


@pytest.mark.parametrize("field, value, message", [
    ("spec_sha256", "/../../../pw", "`spec_sha256` is not a SHA-256 in hex"),
    ("spec_sha256", "", "`spec_sha256` is not a SHA-256 in hex"),
    ("files", {"../../pw": "0" * 64}, "'../../pw' is not a file name of a package"),
    ("files", {"-oProxyCommand=x": "0" * 64}, "is not a file name of a package"),
    ("files", {"../" + "x" * 100: "0" * 64}, f"{'../' + 'x' * 57!r} is not a file name of a package"),   # cut at 60
    ("files", {"tables.py": "../x"}, "the hash of tables.py is not a SHA-256 in hex"),
])
def test_a_manifest_field_that_would_become_a_path_outside_the_target_is_refused(package, tmp_path, field, value,
                                                                                  message):
    """Reproduced first: after a deploy with `spec_sha256: ""`, one with "/../../../pw" made a
    folder outside the target and pointed `current` at it."""
    target = tmp_path / "robot"
    assert run_pfc("deploy", str(package), "--to", str(target)).returncode == 0
    before = os.readlink(target / "current")
    rewrite_manifest(package, **{field: value})
    r = run_pfc("deploy", str(package), "--to", str(target))
    assert r.returncode == 1 and message in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert os.readlink(target / "current") == before and live_decision(target) == "GoForward"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pkg", "robot"]       # nothing written beside it


def test_a_local_version_can_be_run_by_another_user(package, tmp_path):
    """Reproduced first: local versions/<id> folders were 0700 (the ssh ones 0755)."""
    target = tmp_path / "robot"
    assert run_pfc("deploy", str(package), "--to", str(target)).returncode == 0
    version = target / os.readlink(target / "current")
    assert version.stat().st_mode & 0o777 == 0o755
    assert all((version / "quadruped" / f).stat().st_mode & 0o044 == 0o044 for f in os.listdir(version / "quadruped"))


@pytest.mark.parametrize("target", ["-oProxyCommand=touch${IFS}pwned:/robot", "me@-oProxyCommand=x:/robot"])
def test_a_host_that_reads_as_an_ssh_option_is_refused(package, tmp_path, target):
    r = subprocess.run([sys.executable, "-m", "pfc.cli", "deploy", str(package), "--to", target], cwd=tmp_path,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "it starts with `-`" in r.stderr, r.stderr
    assert not (tmp_path / "pwned").exists()


@pytest.mark.parametrize("name", ["serial", "json", "os", "yaml", "threading"])
def test_a_package_named_after_a_module_it_needs_is_refused(tmp_path, name):
    """Reproduced first: `pfc compile -o x/serial` succeeded, and `import serial` found the package."""
    r = run_pfc("compile", "specs/quadruped.pf", "-o", str(tmp_path / name))
    assert r.returncode == 2 and f"a package named `{name}` would hide the module" in r.stderr
    assert not (tmp_path / name).exists()
    renamed = tmp_path / "pkg" / name                      # and a deploy of one renamed by hand
    shutil.copytree(ROOT / "generated" / "quadruped", renamed, ignore=shutil.ignore_patterns("__pycache__"))
    r = run_pfc("deploy", str(renamed), "--to", str(tmp_path / "robot"))
    assert r.returncode == 1 and "would hide the module" in r.stderr and not (tmp_path / "robot").exists()


# ---------------------------------------------------------------- issue 15: hot reload, proved first

def variant(tmp_path, name, old, new):
    """specs/quadruped.pf with one edit, compiled by `pfc compile` into tmp_path/name/quadruped."""
    text = (ROOT / "specs/quadruped.pf").read_text()
    assert old in text
    spec = tmp_path / f"{name}.pf"
    spec.write_text(text.replace(old, new))
    out = tmp_path / name / "quadruped"
    r = run_pfc("compile", str(spec), "-o", str(out))
    assert r.returncode == 0, r.stderr
    return out, json.loads((out / "manifest.json").read_text())


LEAD = "    state Lead initial {\n        peak at bearing(heading): TOP, within 45: 5, within 90: 3, else 0\n"


def test_hot_reload_switches_at_a_tick_with_one_stop_and_refuses_what_is_not_proved(package, tmp_path):
    """A loop over real ptys (the package against `pfc emulate`) started with --reload-from:
    `pfc deploy --reload` of a new version switches it within one period with one Stop; a
    version whose checks warned, and one whose files were changed on the robot, are refused
    and the running version drives on."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_drivers import PERIOD_MS, read_log, start_emulator
    from pfc.runtime.drivers import version_id
    robot = tmp_path / "robot"
    assert run_pfc("deploy", str(package), "--to", str(robot)).returncode == 0
    v1 = version_id("quadruped", json.loads((package / "manifest.json").read_text()))
    v2_pkg, v2 = variant(tmp_path, "v2", LEAD, LEAD.replace("within 45: 5", "within 45: 4"))
    warned, warned_manifest = variant(tmp_path, "warned", LEAD, LEAD + "        emit spare\n")
    v3_pkg, v3 = variant(tmp_path, "v3", LEAD, LEAD.replace("within 90: 3", "within 90: 2"))
    assert warned_manifest["checks"] == {"errors": 0, "warnings": 1, "clean": False} and v2["checks"]["clean"]

    emu, profile, mission = start_emulator(tmp_path, max_time=60)
    log = tmp_path / "run.jsonl"
    loop = subprocess.Popen([sys.executable, "-m", "quadruped", "--hardware", str(profile), "--mission", str(mission),
                             "--log", str(log), "--ticks", "140", "--reload-from", str(robot)],
                            cwd=robot / "current", stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(1.5)
        r = run_pfc("deploy", str(v2_pkg), "--to", str(robot), "--reload")
        asked = time.monotonic()
        assert r.returncode == 0 and f"reload: {version_id('quadruped', v2)}" in r.stdout, r.stderr
        time.sleep(1.0)
        r = run_pfc("deploy", str(warned), "--to", str(robot), "--reload")     # deploys: the robot refuses it
        assert r.returncode == 0, r.stderr
        time.sleep(1.0)
        assert run_pfc("deploy", str(v3_pkg), "--to", str(robot)).returncode == 0
        step = robot / "versions" / version_id("quadruped", v3) / "quadruped" / "step.py"
        step.write_text(step.read_text() + "\n# changed on the robot\n")
        r = run_pfc("deploy", str(v3_pkg), "--to", str(robot), "--reload")    # already current: asks again
        assert r.returncode == 0 and "already current" in r.stdout, r.stdout + r.stderr
        _, err = loop.communicate(timeout=60)
    finally:
        if loop.poll() is None:
            loop.kill()
        emu.terminate()
        emu.wait(timeout=30)
    assert loop.returncode == 0, err
    ticks = read_log(log)
    swaps = [i for i, t in enumerate(ticks) if "reloaded" in t]
    assert len(swaps) == 1 and ticks[swaps[0]]["reloaded"] == {"from": v1, "to": version_id("quadruped", v2)}
    at = swaps[0]
    # within one period of the request (the next tick), and the only Stop around it
    assert ticks[at]["t"] - asked <= PERIOD_MS / 1000 + 0.03, (ticks[at]["t"], asked)
    assert ticks[at]["behavior"] == "Stop" and all("decision" in t for t in ticks[at - 5:at] + ticks[at + 1:at + 6])

    def lead_vectors(part):
        return [t["decision"]["vectors"]["Compass"] for t in part
                if "decision" in t and t["decision"]["module_states"]["Compass"] == "Lead"]
    before, after = lead_vectors(ticks[:at]), lead_vectors(ticks[at + 1:])
    assert before and after
    assert all(5 in v.values() for v in before) and not any(5 in v.values() for v in after)
    assert all(4 in v.values() for v in after)                   # v2 drives, to the end
    refused = [t["reload_refused"] for t in ticks if "reload_refused" in t]
    assert len(refused) == 2
    assert "its checks were not clean when it was compiled (0 errors, 1 warnings)" in refused[0]
    assert "its files do not match its manifest: step.py does not match the manifest" in refused[1]
    assert sum("decision" in t for t in ticks[-20:]) == 20       # and the refusals cost no Stop
    assert f"pfc: now running {version_id('quadruped', v2)}" in err and err.count("pfc: not switching:") == 2


def test_deploy_lists_rolls_back_and_asks_for_a_reload_locally_and_over_ssh(package, tmp_path, sshd):
    from pfc.runtime.drivers import version_id
    v1 = version_id("quadruped", json.loads((package / "manifest.json").read_text()))
    v2_pkg, v2m = variant(tmp_path, "v2", LEAD, LEAD.replace("within 45: 5", "within 45: 4"))
    v2 = version_id("quadruped", v2m)
    port, key = sshd
    user = os.environ.get("USER") or "root"
    ssh = ["--port", str(port), "--identity", str(key), "--ssh-option", "StrictHostKeyChecking=no",
           "--ssh-option", "UserKnownHostsFile=/dev/null", "--ssh-option", "BatchMode=yes",
           "--ssh-option", "LogLevel=ERROR"]
    for where, target, extra in (("local", tmp_path / "robot", []),
                                 ("ssh", f"{user}@127.0.0.1:{tmp_path / 'remote'}", ssh)):
        folder = pathlib_of(target)
        assert run_pfc("deploy", str(package), "--to", str(target), *extra).returncode == 0, where
        r = run_pfc("deploy", str(v2_pkg), "--to", str(target), "--reload", *extra)
        assert r.returncode == 0, (where, r.stderr)
        assert (folder / "reload").read_text() == v2 + "\n"
        r = run_pfc("deploy", "--to", str(target), "--list", *extra)
        assert r.returncode == 0, (where, r.stderr)
        assert r.stdout.splitlines() == [f"{v2}  (current)", f"{v1}  (previous)"], (where, r.stdout)   # newest first
        r = run_pfc("deploy", "--to", str(target), "--rollback", "--reload", *extra)
        assert r.returncode == 0, (where, r.stderr)
        assert os.readlink(folder / "current") == f"versions/{v1}" and os.readlink(folder / "previous") == f"versions/{v2}"
        assert (folder / "reload").read_text() == v1 + "\n" and live_decision(folder) == "GoForward"
    r = run_pfc("deploy", "--to", str(tmp_path / "nothing"), "--rollback")
    assert r.returncode == 1 and "no previous version to roll back to" in r.stderr
    r = run_pfc("deploy", str(package), "--to", str(tmp_path / "robot"), "--list")
    assert r.returncode == 2 and "--list takes no PACKAGE" in r.stderr


def pathlib_of(target):
    import pathlib
    return pathlib.Path(str(target).split(":", 1)[1] if "@" in str(target) else target)


def test_the_dry_run_plan_names_exactly_the_files_added_removed_and_changed():
    """Against a live version whose step.py differs, which lacks tables.py and has a notes.txt:
    the unchanged files are not listed, the others each once, in name order."""
    from pfc.deploy import plan
    from pfc.runtime.drivers import version_id

    manifest = json.loads((ROOT / "generated" / "quadruped" / "manifest.json").read_text())
    # the live version's hashes are read apart from the new ones, as a deploy reads them: equal strings, not the same objects
    live = dict(json.loads((ROOT / "generated" / "quadruped" / "manifest.json").read_text())["files"],
                **{"step.py": "0" * 64, "notes.txt": "1" * 64})
    del live["tables.py"]
    vid = version_id("quadruped", manifest)
    for old in ("quadruped-000000000000", "quadruped-ffffffffffff"):      # live ids before and after it
        lines = plan("quadruped", manifest, {"version": old, "files": live})
        assert lines == [f"replace {old} with {vid}", "  remove notes.txt", "  change step.py", "  add tables.py"]
        assert plan("quadruped", manifest, {"version": old, "files": manifest["files"]}) == [f"replace {old} with {vid}"]
    assert plan("quadruped", manifest, {"version": vid, "files": {}}) == [f"{vid} is already current: nothing to do"]


def pfc_with_fake_tools(tmp_path, args, **scripts):
    """`pfc ARGS` with fake commands first on PATH (ssh=..., scp=...: each a shell script's body);
    every call is logged, by name, in tmp_path/calls."""
    from conftest import pfc_command

    fake = tmp_path / "bin"
    fake.mkdir()
    for tool, body in scripts.items():
        (fake / tool).write_text(f"#!/bin/sh\necho {tool} >> {tmp_path / 'calls'}\n{body}\n")
        (fake / tool).chmod(0o755)
    env = dict(os.environ, PATH=f"{fake}{os.pathsep}{os.environ['PATH']}")
    return subprocess.run(pfc_command() + args, env=env, capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("how, code", [("kill -9 $$", -9), ("exit 255", 255)])
def test_an_ssh_that_fails_or_dies_by_a_signal_fails_the_deploy_at_once(package, tmp_path, how, code):
    """ssh's own failure (255) and ssh killed by a signal (a negative code) are failures, and
    nothing is copied after them."""
    r = pfc_with_fake_tools(tmp_path, ["deploy", str(package), "--to", "robot@127.0.0.1:/srv/pfc"], ssh=how, scp=how)
    assert r.returncode == 1 and f"ssh robot@127.0.0.1 failed ({code})" in r.stderr, r.stderr
    assert (tmp_path / "calls").read_text().split() == ["ssh", "ssh"]     # the probe, then the failed mkdir


# a fake ssh whose remote commands all succeed, or all but the removal of a half copy
SSH_SUCCEEDS = "exit 0"
SSH_CANNOT_CLEAN_UP = 'for a; do last=$a; done\ncase "$last" in "rm -rf "*) echo "rm: busy" >&2; exit 1;; esac\nexit 0'


@pytest.mark.parametrize("how, ssh", [("kill -9 $$", SSH_SUCCEEDS), ("exit 1", SSH_SUCCEEDS),
                                      ("exit 1", SSH_CANNOT_CLEAN_UP)],
                         ids=["scp killed", "scp failed", "scp and the removal failed"])
def test_a_copy_that_fails_or_dies_by_a_signal_fails_the_deploy_and_is_cleaned_up(package, tmp_path, how, ssh):
    """scp killed by a signal (a negative code) is a failed copy too: the half copy is removed
    and nothing goes live. The copy's failure is what is said, even when the removal fails too."""
    r = pfc_with_fake_tools(tmp_path, ["deploy", str(package), "--to", "robot@127.0.0.1:/srv/pfc"], ssh=ssh, scp=how)
    assert r.returncode == 1 and "copying to robot@127.0.0.1 failed" in r.stderr, r.stderr
    assert "the live version is unchanged" in r.stderr
    # the probe, mkdir, the copy, then the half copy removed: no hash check, no swap
    assert (tmp_path / "calls").read_text().split() == ["ssh", "ssh", "scp", "ssh"]


@pytest.mark.parametrize("text", ['{"generator": "another tool", "files": {}}', "[1, 2]", '"pfc"'])
def test_a_manifest_pfc_compile_did_not_write_is_refused(package, tmp_path, text):
    (package / "manifest.json").write_text(text)
    target = tmp_path / "robot"
    r = run_pfc("deploy", str(package), "--to", str(target))
    assert r.returncode == 1 and "manifest.json was not written by pfc compile" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and not target.exists()


@pytest.mark.parametrize("target, said", [
    ("-x:/robot", "'-x' is not a host: it starts with `-`"),
    ("-" + "h" * 100 + ":/robot", f"{'-' + 'h' * 59!r} is not a host: it starts with `-`"),
    ("me@-" + "h" * 100 + ":/robot", f"{'me@-' + 'h' * 56!r} is not a host: it starts with `-`"),
    ("robot:-" + "d" * 100, f"{'-' + 'd' * 59!r} is not a folder on the robot: it starts with `-`")])
def test_a_long_hostile_target_is_quoted_cut_at_60_characters(target, said):
    from pfc.deploy import DeployError, parse_target
    with pytest.raises(DeployError) as e:
        parse_target(target)
    assert str(e.value) == said


@pytest.mark.parametrize("how", ["kill -9 $$", "exit 1"])
@pytest.mark.parametrize("action, said", [("--list", "nothing is deployed here"),
                                          ("--rollback", "no previous version to roll back to")])
def test_listing_or_rolling_back_over_an_ssh_that_fails_or_dies_fails(tmp_path, action, said, how):
    """Not an empty list, and not a rollback: an ssh that died said nothing about the robot."""
    r = pfc_with_fake_tools(tmp_path, ["deploy", "--to", "robot@127.0.0.1:/srv/pfc", action], ssh=how)
    assert r.returncode == 1 and f"robot@127.0.0.1:/srv/pfc: {said}" in r.stderr and not r.stdout, r


def test_an_ssh_failure_says_what_the_remote_side_printed(package, tmp_path):
    """ssh's message is on stderr; a remote command may say why on stdout only."""
    r = pfc_with_fake_tools(tmp_path, ["deploy", str(package), "--to", "robot@127.0.0.1:/srv/pfc"],
                            ssh='for a; do last=$a; done\ncase "$last" in mkdir*) echo "disk full"; exit 3;; esac')
    assert r.returncode == 1 and "ssh robot@127.0.0.1 failed (3): disk full" in r.stderr, r.stderr


@pytest.mark.parametrize("live", ["{broken", "{\"version\": 1}", "[1, 2]", "7"])
def test_a_live_manifest_that_cannot_be_read_plans_every_file_as_added(package, tmp_path, live):
    """Over ssh the live version's manifest is read by `cat`: broken, or without its files, the
    plan still replaces the version and lists every file."""
    from pfc.runtime.drivers import version_id
    r = pfc_with_fake_tools(tmp_path, ["deploy", str(package), "--to", "robot@127.0.0.1:/srv/pfc", "--dry-run"],
                            ssh=f"echo versions/quadruped-000000000000\necho '{live}'")
    manifest = json.loads((package / "manifest.json").read_text())
    assert r.returncode == 0, r.stderr
    vid = version_id("quadruped", manifest)
    assert r.stdout.splitlines() == [f"dry run: replace quadruped-000000000000 with {vid}"] + \
        [f"  add {name}" for name in sorted(manifest["files"])]


def test_a_package_file_larger_than_a_package_holds_is_refused_before_the_copy(package, tmp_path):
    """The same limit before the copy and after it (drivers.read_file's): 4 MiB."""
    with open(package / "tables.py", "ab") as f:
        f.write(b"#" * (4 * 2 ** 20))
    r = run_pfc("deploy", str(package), "--to", str(tmp_path / "robot"))
    assert r.returncode == 1 and "tables.py cannot be read: is larger than 4 MiB" in r.stderr, r.stderr
    assert not (tmp_path / "robot").exists()
