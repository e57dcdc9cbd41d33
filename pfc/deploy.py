"""`pfc deploy`: copy a compiled package to a robot (a local folder, or user@host:/path over ssh).

The target holds versioned folders and a `current` link:

    TARGET/versions/<package>-<spec sha256, 12 hex>/<package>/...
    TARGET/current -> versions/<...>
    TARGET/previous -> versions/<...>     what was current before (`--rollback` goes back to it)
    TARGET/reload                         with `--reload`: the version a running loop should switch to

A new version is copied beside the live one under a temporary name, its files are checked
against the manifest's hashes where they landed, and only then is it renamed into place and
`current` swapped with a single rename. Until that last step the previous version stays live,
so an interrupted or failed deploy changes nothing the robot runs.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess

from .codegen import MANIFEST, package_name_problem, read_manifest
from .runtime.drivers import RELOAD, file_problems, read_file, version_id
from .util import abandoned, new_mode, remove, scratch


class DeployError(Exception):
    """Why a deploy was refused or failed; nothing live was changed."""


def _sha(path: str) -> str:
    """A regular file's SHA-256, read as `file_problems` reads it before the copy (the same size
    limit); a FIFO or device put in a package is refused, not read forever."""
    return hashlib.sha256(read_file(path)).hexdigest()


def verified_package(folder: str) -> tuple[str, dict]:
    """(package name, manifest) of a compiled package whose files match its manifest."""
    folder = os.path.normpath(folder)
    try:
        manifest = read_manifest(folder)
    except (OSError, ValueError) as e:
        raise DeployError(f"{folder} is not a compiled package (no readable {MANIFEST}: {e})") from None
    if not isinstance(manifest, dict) or manifest.get("generator") != "pfc" \
            or not isinstance(manifest.get("files"), dict):
        raise DeployError(f"{folder}/{MANIFEST} was not written by pfc compile")
    _check_names(folder, manifest)
    problems = file_problems(folder, manifest)       # the same test a reloading robot makes
    if problems:
        raise DeployError(f"refusing to deploy {folder}: " + "; ".join(problems))
    return os.path.basename(folder), manifest


_SHA = re.compile(r"[0-9a-f]{64}")
_FILE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")      # one plain name: no folder, no `..`, no `-x`


def _check_names(folder: str, manifest: dict) -> None:
    """Every manifest field that becomes a path on the robot, or a word of a remote command, is
    checked before anything is copied: a hand-edited manifest must not write outside the target."""
    problem = package_name_problem(os.path.basename(folder))
    if problem:
        raise DeployError(problem)
    if not isinstance(manifest.get("spec_sha256"), str) or not _SHA.fullmatch(manifest["spec_sha256"]):
        raise DeployError(f"{folder}/{MANIFEST}: `spec_sha256` is not a SHA-256 in hex; recompile the package")
    for name, digest in manifest["files"].items():
        if not isinstance(name, str) or not _FILE.fullmatch(name) or name == MANIFEST:
            raise DeployError(f"{folder}/{MANIFEST}: {str(name)[:60]!r} is not a file name of a package")
        if not isinstance(digest, str) or not _SHA.fullmatch(digest):
            raise DeployError(f"{folder}/{MANIFEST}: the hash of {name} is not a SHA-256 in hex")


def parse_target(target: str):
    """(None, path) for a local folder; ((user@)host, path) for `[user@]host:/path`. A user or
    host that starts with `-` is refused: ssh would read it as an option (`-oProxyCommand=...`)."""
    m = re.match(r"^((?:[^@/:\s]+@)?[^@/:\s]+):(.+)$", target)
    if m and not os.path.exists(target):
        if m.group(1).startswith("-") or "@-" in m.group(1):
            raise DeployError(f"{m.group(1)[:60]!r} is not a host: it starts with `-`")
        if m.group(2).startswith("-"):
            raise DeployError(f"{m.group(2)[:60]!r} is not a folder on the robot: it starts with `-`")
        return m.group(1), m.group(2)
    return None, target


def plan(package: str, manifest: dict, current: dict | None) -> list[str]:
    """What a deploy would change, as lines (for --dry-run)."""
    vid = version_id(package, manifest)
    if current is None:
        return [f"install {vid} (nothing is deployed yet)"] + [f"  add {f}" for f in sorted(manifest["files"])]
    if current.get("version") == vid:
        return [f"{vid} is already current: nothing to do"]
    lines = [f"replace {current.get('version')} with {vid}"]
    old = current.get("files", {})
    for name in sorted(set(old) | set(manifest["files"])):
        if name not in old:
            lines.append(f"  add {name}")
        elif name not in manifest["files"]:
            lines.append(f"  remove {name}")
        elif old[name] != manifest["files"][name]:
            lines.append(f"  change {name}")
    return lines


def _live(version: str, load) -> dict:
    """The live version and its files' hashes, as `plan` compares them; no files when its
    manifest (`load()`) cannot be read, is not JSON, not a mapping, or lists no files."""
    try:
        return {"version": version, "files": dict(load()["files"])}
    except (OSError, ValueError, KeyError, TypeError):
        return {"version": version, "files": {}}


# ---------------------------------------------------------------- a local folder

def _local_current(root: str) -> dict | None:
    link = os.path.join(root, "current")
    if not os.path.islink(link):
        return None
    version = os.path.basename(os.readlink(link))
    package = version.rsplit("-", 1)[0]
    return _live(version, lambda: read_manifest(os.path.join(root, "versions", version, package)))


def _link(root: str, name: str, target: str) -> None:
    """root/name -> target, swapped in with one rename."""
    tmp = os.path.join(scratch(root, name), "link")
    os.symlink(target, tmp)
    os.replace(tmp, os.path.join(root, name))
    os.rmdir(os.path.dirname(tmp))


def request_reload(root: str, vid: str) -> str:
    """Name `vid` in root/reload, in one rename: a loop started with --reload-from picks it up."""
    from .util import write_bytes_atomic
    write_bytes_atomic(os.path.join(root, RELOAD), (vid + "\n").encode())
    return f"{root}/{RELOAD}: {vid} (a loop running with --reload-from {root} switches to it once it verifies)"


def versions_local(root: str) -> list[str]:
    """The deployed versions, newest first, which is current and which previous."""
    names = {}
    for name in ("current", "previous"):
        link = os.path.join(root, name)
        names[name] = os.path.basename(os.readlink(link)) if os.path.islink(link) else None
    folder = os.path.join(root, "versions")
    if not os.path.isdir(folder):
        raise DeployError(f"{root}: nothing is deployed here (no versions/)")
    found = sorted((v for v in os.listdir(folder) if not v.startswith(".")),
                   key=lambda v: -os.stat(os.path.join(folder, v)).st_mtime_ns)
    return _marked(found, names)


def _marked(versions: list[str], names: dict) -> list[str]:
    """Each version, followed by the links (current, previous) that name it."""
    return [v + "".join(f"  ({k})" for k, x in names.items() if x == v) for v in versions]


def rollback_local(root: str, reload: bool = False) -> list[str]:
    """current back to the previous version (and previous to what was current)."""
    current, previous = (os.path.join(root, n) for n in ("current", "previous"))
    if not os.path.islink(previous):
        raise DeployError(f"{root}: no previous version to roll back to")
    was, back = os.readlink(current), os.readlink(previous)
    _link(root, "current", back)
    _link(root, "previous", was)
    steps = [f"{root}/current -> {back} (was {was})"]
    return steps + ([request_reload(root, os.path.basename(back))] if reload else [])


def deploy_local(folder: str, root: str, dry_run: bool = False, reload: bool = False) -> list[str]:
    package, manifest = verified_package(folder)
    real_root, real_package = os.path.realpath(root), os.path.realpath(folder)
    if os.path.commonpath([real_root, real_package]) == real_package:
        # copying a folder into itself never ends (and would leave the package unlike its manifest)
        raise DeployError(f"{root} is inside the package {folder}: deploy to a folder outside it")
    vid = version_id(package, manifest)
    steps = plan(package, manifest, _local_current(root))
    if dry_run:
        return steps
    versions = os.path.join(root, "versions")
    for leftover in abandoned(versions, "copy") + abandoned(root, "current"):
        remove(leftover)                   # what a deploy killed midway left behind
    if steps[0].endswith("nothing to do"):
        return steps + ([request_reload(root, vid)] if reload else [])
    os.makedirs(versions, exist_ok=True)
    final = os.path.join(versions, vid)
    if not os.path.isdir(final):
        tmp = scratch(versions, "copy")
        try:
            shutil.copytree(folder, os.path.join(tmp, package), ignore=shutil.ignore_patterns("__pycache__"))
            for name, digest in manifest["files"].items():              # check where it landed
                if _sha(os.path.join(tmp, package, name)) != digest:
                    raise DeployError(f"{name} changed while it was copied; nothing was changed")
            os.chmod(tmp, new_mode(0o777))    # mkdtemp made it 0700: others on the robot run it too
            os.rename(tmp, final)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    current = os.path.join(root, "current")
    if os.path.islink(current):
        _link(root, "previous", os.readlink(current))               # what --rollback goes back to
    _link(root, "current", os.path.join("versions", vid))          # the one step that goes live
    steps.append(f"{root}/current -> versions/{vid}")
    return steps + ([request_reload(root, vid)] if reload else [])


# ---------------------------------------------------------------- over ssh

def _ssh(host, options, command: str, check=True) -> subprocess.CompletedProcess:
    done = subprocess.run(["ssh", *options, "--", host, command], capture_output=True, text=True, timeout=120)
    if check and done.returncode != 0:
        raise DeployError(f"ssh {host} failed ({done.returncode}): {done.stderr.strip() or done.stdout.strip()}")
    return done


def _ssh_reload(host, options, root: str, vid: str) -> str:
    q = shlex.quote
    _ssh(host, options, f"printf '%s\\n' {q(vid)} > {q(root)}/.{RELOAD}.new && mv -f {q(root)}/.{RELOAD}.new "
                        f"{q(root)}/{RELOAD}")
    return f"{host}:{root}/{RELOAD}: {vid} (a loop running with --reload-from {root} switches to it once it verifies)"


def versions_ssh(host, root: str, options=()) -> list[str]:
    q = shlex.quote
    done = _ssh(host, options, f"cd {q(root)} && readlink current; echo; readlink previous; echo; "
                               f"ls -t versions", check=False)
    if done.returncode != 0:
        raise DeployError(f"{host}:{root}: nothing is deployed here ({done.stderr.strip()})")
    current, _, rest = done.stdout.partition("\n\n")
    previous, _, listing = rest.partition("\n\n")
    names = {"current": os.path.basename(current.strip()), "previous": os.path.basename(previous.strip())}
    return _marked(listing.split(), names)


def rollback_ssh(host, root: str, options=(), reload: bool = False) -> list[str]:
    q = shlex.quote
    done = _ssh(host, options, f"cd {q(root)} && was=$(readlink current) && back=$(readlink previous) && "
                               f"ln -sfn \"$back\" .current.new && mv -T .current.new current && "
                               f"ln -sfn \"$was\" .previous.new && mv -T .previous.new previous && "
                               f"echo \"$back\" && echo \"$was\"", check=False)
    if done.returncode != 0 or len(done.stdout.split()) != 2:
        raise DeployError(f"{host}:{root}: no previous version to roll back to")
    back, was = done.stdout.split()
    steps = [f"{host}:{root}/current -> {back} (was {was})"]
    return steps + ([_ssh_reload(host, options, root, os.path.basename(back))] if reload else [])


def deploy_ssh(folder: str, host: str, root: str, options=(), dry_run: bool = False, reload: bool = False) -> list[str]:
    package, manifest = verified_package(folder)
    vid = version_id(package, manifest)
    q = shlex.quote
    probe = _ssh(host, options, f"readlink {q(root + '/current')} 2>/dev/null; "
                               f"cat {q(root)}/current/{q(package)}/{MANIFEST} 2>/dev/null", check=False)
    current = None
    if probe.stdout.strip():
        first, _, rest = probe.stdout.partition("\n")
        current = _live(os.path.basename(first.strip()), lambda: json.loads(rest))
    steps = plan(package, manifest, current)
    if dry_run:
        return steps
    if steps[0].endswith("nothing to do"):
        return steps + ([_ssh_reload(host, options, root, vid)] if reload else [])
    tmp = f"{root}/versions/.{vid}.tmp"
    _ssh(host, options, f"mkdir -p {q(root)}/versions && rm -rf {q(tmp)} && mkdir -p {q(tmp)}")
    port_options = [o.replace("-p", "-P", 1) if o.startswith("-p") else o for o in options]
    files = [os.path.join(folder, name) for name in sorted(manifest["files"])] + [os.path.join(folder, MANIFEST)]
    done = subprocess.run(["scp", "-q", *port_options, "--", *files, f"{host}:{tmp}/"], capture_output=True,
                          text=True, timeout=300)
    if done.returncode != 0:
        _ssh(host, options, f"rm -rf {q(tmp)}", check=False)
        raise DeployError(f"copying to {host} failed: {done.stderr.strip()}; the live version is unchanged")
    sums = _ssh(host, options, f"cd {q(tmp)} && sha256sum " + " ".join(q(n) for n in sorted(manifest["files"])))
    landed = {line.split()[1].lstrip("*"): line.split()[0] for line in sums.stdout.splitlines() if line.strip()}
    if landed != manifest["files"]:
        _ssh(host, options, f"rm -rf {q(tmp)}", check=False)
        raise DeployError(f"the files on {host} do not match the manifest; the live version is unchanged")
    final = f"{root}/versions/{vid}"
    _ssh(host, options,
         f"set -e; if [ ! -d {q(final)} ]; then mkdir {q(tmp)}.pkg && mv {q(tmp)} {q(tmp)}.pkg/{q(package)} "
         f"&& mv {q(tmp)}.pkg {q(final)}; else rm -rf {q(tmp)}; fi; "
         f"if [ -L {q(root)}/current ]; then ln -sfn \"$(readlink {q(root)}/current)\" {q(root)}/.previous.new "
         f"&& mv -T {q(root)}/.previous.new {q(root)}/previous; fi; "
         f"ln -sfn versions/{q(vid)} {q(root)}/.current.new && mv -T {q(root)}/.current.new {q(root)}/current")
    steps.append(f"{host}:{root}/current -> versions/{vid}")
    return steps + ([_ssh_reload(host, options, root, vid)] if reload else [])
