"""What pfc worked out about a spec's files, kept between commands.

`pfc check` and then `pfc sim`, `pfc compile` or `pfc check` again on the same spec parse the
same files and run the same checks: more than a second for the paper's spec, most of every such
command. What they find depends only on the files (their paths and texts: a diagnostic names its
file, line and column) and on the code that judges them: pfc's own files and the versions of
Python, lark and jinja2. So each file's parse (pfc.lang.loader) and each spec's check report
(pfc.check) is kept under the SHA-256 of all of those, in this user's own temp folder (jinja2's,
where the compiled templates are kept, which jinja2 creates with mode 0700 and checks is this
user's). A changed file or a changed pfc is a new key, never a stale answer. A cache that cannot
be read or written is only no cache, and `PFC_NO_CACHE=1` turns it off. The newest `KEEP`
entries are kept.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
import tempfile

KEEP = 128          # entries kept, a few kB to 100 kB each: the files and specs a user works on
PREFIX = "pfc-cache-"
_code = None


def _code_digest() -> str:
    """pfc's own files (all of the parse and the checks), once per process: about 2 ms."""
    global _code
    if _code is None:
        import jinja2
        import lark
        root = os.path.dirname(os.path.abspath(__file__))
        digest = hashlib.sha256(f"{sys.version}\0{lark.__version__}\0{jinja2.__version__}\0".encode())
        for folder, dirs, files in os.walk(root):
            dirs.sort()
            for name in sorted(files):
                if name.endswith((".py", ".lark", ".j2", ".yaml", ".pxd", ".json")):
                    path = os.path.join(folder, name)
                    digest.update(os.path.relpath(path, root).encode() + b"\0")
                    with open(path, "rb") as f:
                        digest.update(f.read() + b"\0")
        _code = digest.hexdigest()
    return _code


def key(sources: dict[str, str], *options) -> str:
    """The key of what `options` name (the stage and its settings) for the files `sources`
    (path -> text)."""
    digest = hashlib.sha256(_code_digest().encode())
    digest.update(repr(options).encode())
    for path in sorted(sources):
        digest.update(path.encode() + b"\0" + sources[path].encode("utf-8") + b"\0")
    return digest.hexdigest()


def kept(sources: dict[str, str], compute, *options):
    """compute()'s answer for the files `sources` and the stage and settings `options`: read
    back when it was kept, else worked out and kept. (No answer is None.)"""
    k = key(sources, *options)
    found = load(k)
    if found is None:
        found = compute()
        store(k, found)
    return found


def folder() -> str | None:
    """This user's own cache folder, or None when there is none to be had."""
    if os.environ.get("PFC_NO_CACHE"):
        return None
    import jinja2
    try:
        return jinja2.FileSystemBytecodeCache().directory      # made 0700, and checked to be ours
    except (OSError, RuntimeError):     # no temp folder this user can own
        return None


def load(k: str):
    """What `store` kept under k, or None."""
    where = folder()
    if where is None:
        return None
    path = os.path.join(where, PREFIX + k)
    try:
        with open(path, "rb") as f:
            found = pickle.load(f)
    except Exception:                   # absent, unreadable, truncated, from another pfc: recompute
        return None
    try:
        os.utime(path)                  # used now: the last to be dropped
    except OSError:                     # dropped meanwhile by another pfc: what was read stands
        pass
    return found


def store(k: str, value) -> None:
    where = folder()
    if where is None:
        return
    try:
        # written whole, then renamed: a reader sees the old entry, the new one, or none
        fd, temp = tempfile.mkstemp(dir=where, prefix="." + PREFIX)
        with os.fdopen(fd, "wb") as f:
            pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(temp, os.path.join(where, PREFIX + k))
        entries = [n for n in os.listdir(where) if n.startswith(PREFIX)]
        if len(entries) > KEEP:
            entries.sort(key=lambda n: os.stat(os.path.join(where, n)).st_mtime_ns)
            for n in entries[:len(entries) - KEEP]:
                os.unlink(os.path.join(where, n))
    except OSError:                     # a full disk, a race with another pfc: no entry
        try:
            os.unlink(temp)
        except (OSError, UnboundLocalError):
            pass
