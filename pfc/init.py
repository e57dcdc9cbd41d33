"""`pfc init`: a new project from one of the bundled robots, ready to check, simulate and run.

The starting spec is the bundled one (pfc/starters links to specs/, so the starter is the spec
the tests check and simulate), renamed after the project; the world is a mission of two legs;
the hardware profile is made from the spec's own sensors, so that it matches them.
"""

from __future__ import annotations

import os
import re
from importlib import resources

ROBOTS = ("quadruped", "wheeled", "hexapod")
STARTERS = resources.files("pfc") / "starters"
MODELINE = "# yaml-language-server: $schema="

# What a distance sensor and a compass need calibrated until the user measures their own: the
# paper's Sharp GP2D02 fit and the RDCM-802's 45-degree sectors (specs/hardware/quadruped.yaml).
DISTANCE = "{a: 2034, b: 50, c: 4.5}     # Sharp GP2D02: cm = a / (count - b) - c; fit your own"


def project_files(name: str, robot: str) -> dict[str, str]:
    """The new project's files, relative path -> text."""
    from .lang.loader import load

    spec_path = STARTERS / f"{robot}.pf"
    files = {}
    with resources.as_file(spec_path) as path:
        loaded = load(str(path))
        root = os.path.dirname(os.path.realpath(path))
        for source, text in loaded.sources.items():     # the spec and every file it imports
            relative = os.path.relpath(os.path.realpath(source), root)
            files[f"{name}.pf" if relative == f"{robot}.pf" else relative] = text
    files[f"{name}.pf"] = re.sub(rf"^robot {robot} \{{", f"robot {name} {{", files[f"{name}.pf"], count=1, flags=re.M)
    files["world.yaml"] = _with_schema((STARTERS / "world.yaml").read_text(encoding="utf-8"), "world")
    files["hardware.yaml"] = _with_schema(hardware_profile(loaded.spec, name), "hardware")
    return files


def hardware_profile(spec, name: str) -> str:
    """A profile for the spec's sensors in declaration order, on USB serial adapters."""
    lines = [f"# {name}'s boards: the sensor board and the servo board, each on a serial port. The",
             "# calibration is a starting point: measure your sensors (docs/hardware.md).",
             f"name: {name}",
             f"period_ms: {spec.period_ms}",
             f"watchdog_ms: {3 * spec.period_ms}       # no valid sensor frame for this long: Stop",
             "sensors:", "  port: /dev/ttyUSB0", "  baud: 38400",
             f"  frame: [{', '.join(s.name for s in spec.sensors)}]     # the S frame's fields, in this order",
             "motors:", "  port: /dev/ttyUSB1", "  baud: 38400"]
    calibration = []
    for s in spec.sensors:
        if s.kind == "distance":
            calibration.append(f"  {s.name}: {DISTANCE}")
        elif s.kind == "compass":
            sector = spec.value(s.resolution)
            calibration.append(f"  {s.name}: {{scale: {sector}, offset: 0}}     # degrees = raw * scale + offset")
    return "\n".join(lines + (["calibration:"] + calibration if calibration else [])) + "\n"


def _with_schema(text: str, kind: str) -> str:
    """The YAML with a modeline pointing editors at the installed JSON Schema for it."""
    schema = STARTERS.parent / "schemas" / f"{kind}.schema.json"
    body = "".join(line for line in text.splitlines(keepends=True) if not line.startswith(MODELINE))
    return f"{MODELINE}{schema}\n{body}" if schema.is_file() else body


def write_project(folder: str, files: dict[str, str]) -> None:
    """Write the files into a new folder, all or nothing: a folder that exists is left alone."""
    import shutil

    from .util import new_mode, scratch

    parent = os.path.dirname(os.path.abspath(folder))
    os.makedirs(parent, exist_ok=True)
    tmp = scratch(parent, "init")
    try:
        for relative, text in sorted(files.items()):
            path = os.path.join(tmp, relative)
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w", encoding="utf-8", newline="\n") as f:
                f.write(text)
        os.chmod(tmp, new_mode(0o777))
        os.rename(tmp, folder)          # fails, and changes nothing, if the folder appeared meanwhile
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
