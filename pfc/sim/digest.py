"""The fingerprint of a compiled module's source: setup.py records it beside the extensions it
builds, and `pfc.sim` compares it before it trusts one. Standard library only: setup.py loads
this file by its path, before pfc is built."""

import hashlib
import os


def source_digest(path: str) -> str:
    """SHA-256 of a module's source and of its .pxd, if it has one."""
    digest = hashlib.sha256()
    for p in (path, path[:-3] + ".pxd"):
        if os.path.exists(p):
            with open(p, "rb") as f:
                digest.update(f.read())
    return digest.hexdigest()
