"""Small helpers shared by the stages that write files."""

from __future__ import annotations

import errno
import os
import re
import shutil
import stat
import tempfile


def write_atomic(path: str, text: str) -> None:
    """Write a text file so that a crash leaves either the old or the new content, never half."""
    write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: str, data: bytes) -> None:
    """A regular file (or a new one) is replaced in one step; a device, FIFO or socket is written
    to, never replaced (as root, a rename over /dev/full would put a file in its place)."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        mode = None
    if mode is not None and stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "is a directory", path)
    if mode is not None and not stat.S_ISREG(mode):
        with open_output(path, binary=True) as f:   # /dev/stdout, a FIFO
            f.write(data)
        return
    path = os.path.realpath(path)                 # through a symlink, not over it
    folder = os.path.dirname(path)
    fd, tmp = tempfile.mkstemp(prefix=".pfc-", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file 0600: keep the mode of the file replaced, or give a new one the
        # mode the user's umask gives new files, as other tools' files have
        os.chmod(tmp, os.stat(path).st_mode & 0o7777 if os.path.exists(path) else new_mode(0o666))
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def new_mode(mode: int) -> int:
    """`mode` (0o666 for a file, 0o777 for a folder) less the process's umask: what open() or
    mkdir() would have given, for a file or folder that mkstemp or mkdtemp made private."""
    try:                            # Linux says it without changing it (other threads may be writing)
        with open("/proc/self/status", encoding="ascii") as f:
            mask = next(int(line.split()[1], 8) for line in f if line.startswith("Umask:"))
    except (OSError, StopIteration, ValueError, IndexError):
        mask = os.umask(0o022)      # elsewhere the only way to read it is to set it, and put it back
        os.umask(mask)
    return mode & ~mask


def open_output(path: str, binary: bool = False):
    """A file to stream output into (a trace, /dev/stdout, a FIFO): a FIFO nobody reads is an
    error at once rather than a hang."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NONBLOCK, 0o644)
    except OSError as e:
        if e.errno == errno.ENXIO:
            raise OSError(e.errno, "a FIFO that nobody reads", path) from None
        raise
    os.set_blocking(fd, True)                     # a reader is there: wait for it as a pipe does
    return os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8")


# ---------------------------------------------------------------- work in progress, and its leftovers

def scratch(parent: str, label: str) -> str:
    """A new hidden folder in `parent` for work in progress, named after this process so that a
    later run can tell it was abandoned (the process was killed before it cleaned up)."""
    return tempfile.mkdtemp(prefix=f".{label}.pfc{os.getpid()}.", dir=parent)


def abandoned(parent: str, label: str) -> list[str]:
    """The scratch folders or files of `label` in `parent` whose process is gone."""
    pattern = re.compile(rf"\.{re.escape(label)}\.pfc(\d+)\..*")
    found = []
    for name in sorted(os.listdir(parent)) if os.path.isdir(parent) else []:
        match = pattern.fullmatch(name)
        if match and not _alive(int(match.group(1))):
            found.append(os.path.join(parent, name))
    return found


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:        # someone else's process
        return True
    return True


def remove(path: str) -> None:
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path, ignore_errors=True)
    elif os.path.lexists(path):
        os.unlink(path)


def exchange(a: str, b: str) -> bool:
    """Swap two paths in one step where the system can (Linux's renameat2 RENAME_EXCHANGE), so
    that no moment exists when neither is in place; False where it cannot."""
    import ctypes               # here: 10 ms of every command's start-up, for compile and deploy only

    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EPERM):
        return False
    raise OSError(err, os.strerror(err), a)
