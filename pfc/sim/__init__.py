"""The simulator: worlds, sensor and body physics, the tick loop, and its views.

`geometry` and `engine` are compiled by Cython when pfc is installed on a machine that can
(setup.py), from these very sources. `COMPILED` names the modules that run compiled. A module
whose source has changed since its extension was built runs from the source, and so do the
modules after it in `KERNEL`; every module does when the environment sets `PFC_PURE_PYTHON`.
So an edit is never hidden by a stale build, and the two builds can be held to each other
(tests/test_compiled.py).
"""

import importlib.machinery
import importlib.util
import json
import os
import sys

from .digest import source_digest

_HERE = os.path.dirname(os.path.abspath(__file__))
KERNEL = ("geometry", "engine")      # in import order: engine imports geometry


def _load_kernel() -> tuple[str, ...]:
    try:
        with open(os.path.join(_HERE, "compiled.json")) as f:
            built = json.load(f)
    except (OSError, ValueError):
        built = {}
    # once one module runs from its source, so do those after it: engine's extension calls
    # geometry's compiled functions directly, and cannot import a geometry that is not compiled
    pure = bool(os.environ.get("PFC_PURE_PYTHON"))
    compiled = []
    for name in KERNEL:
        if not any(os.path.exists(os.path.join(_HERE, name + s)) for s in importlib.machinery.EXTENSION_SUFFIXES):
            pure = True
            continue                                   # not built: the source is what imports
        source = os.path.join(_HERE, name + ".py")
        current = source_digest(source) == built.get(name)
        if current and not pure:
            compiled.append(name)
            continue
        pure = True
        # the source, under the module's own name, before anything can import the extension
        spec = importlib.util.spec_from_file_location(f"{__name__}.{name}", source)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
    return tuple(compiled)


COMPILED = _load_kernel()
