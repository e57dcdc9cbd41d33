"""State diagrams of a spec's modules and its mode machine (like the paper's Fig. 7 and 8).

Graphviz dot text and Mermaid text are written here; SVG and PNG come from Graphviz's
`dot` program when it is installed. Edges are labelled with their guards as written in
the spec; initial states have an entry arrow, final states a double border.
"""

from __future__ import annotations

import shutil
import subprocess

from . import model as m
from .lang.printer import guard as guard_text
from .lang.printer import num

MODES = "modes"      # the name `--module` takes for the mode machine


class DotMissing(Exception):
    """Graphviz's `dot` is not installed."""


def _label(t: m.Transition) -> str:
    parts = []
    if t.event is not None:
        parts.append(f"on {t.event}")
    if t.guard is not None:
        parts.append(guard_text(t.guard))
    text = " when ".join(parts) if len(parts) == 2 else (parts[0] if parts else "")
    if t.ticks is not None:
        text += f" for {num(t.ticks)} ticks"
    if t.priority is not None:
        text += f" [{num(t.priority)}]"
    return text


def machines(spec: m.Spec, only: str | None = None):
    """(title, [(name, initial, final, note)], [(source, target, label)]) for each machine."""
    out = []
    for mod in spec.modules:
        if only not in (None, mod.name):
            continue
        nodes = [(s.name, s.initial, s.final, "") for s in mod.states]
        edges = [(s.name, t.target, _label(t)) for s in mod.states for t in s.transitions]
        out.append((f"module {mod.name}", nodes, edges))
    if spec.modes and only in (None, MODES):
        nodes = [(md.name, md.initial, md.final, "on " + ", ".join(md.modules)) for md in spec.modes]
        edges = [(md.name, t.target, _label(t)) for md in spec.modes for t in md.transitions]
        out.append(("event modes", nodes, edges))
    return out


def _q(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(spec: m.Spec, only: str | None = None) -> str:
    lines = [f"digraph {_q(spec.robot.name if spec.robot else 'spec')} {{",
             '    graph [rankdir=LR, fontname="Helvetica", nodesep=0.5, ranksep=0.9];',
             '    node [shape=box, style="rounded", fontname="Helvetica"];',
             '    edge [fontname="Helvetica", fontsize=10];']
    for k, (title, nodes, edges) in enumerate(machines(spec, only)):
        lines.append(f"    subgraph cluster_{k} {{")
        lines.append(f"        label={_q(title)}; fontsize=14; style=dashed;")
        for name, initial, final, note in nodes:
            label = name + (f"\\n{note}" if note else "")
            attrs = [f'label="{label}"'] + (["peripheries=2"] if final else []) + (["penwidth=2"] if initial else [])
            lines.append(f"        {_q(f'{k}:{name}')} [{', '.join(attrs)}];")
            if initial:
                lines.append(f"        {_q(f'{k}:start')} [shape=point, width=0.12, label=\"\"];")
                lines.append(f"        {_q(f'{k}:start')} -> {_q(f'{k}:{name}')};")
        for src, dst, label in edges:
            lines.append(f"        {_q(f'{k}:{src}')} -> {_q(f'{k}:{dst}')} [label={_q(label)}];")
        lines.append("    }")
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_mermaid(spec: m.Spec, only: str | None = None) -> str:
    lines = ["stateDiagram-v2"]
    for k, (title, nodes, edges) in enumerate(machines(spec, only)):
        lines.append(f"    state \"{title}\" as m{k} {{")
        for name, initial, final, note in nodes:
            lines.append(f"        state \"{name}{(' — ' + note) if note else ''}\" as m{k}_{name}")
            if initial:
                lines.append(f"        [*] --> m{k}_{name}")
            if final:
                lines.append(f"        m{k}_{name} --> [*]")
        for src, dst, label in edges:
            safe = label.replace(":", " ").replace(";", ",")
            lines.append(f"        m{k}_{src} --> m{k}_{dst}" + (f" : {safe}" if safe else ""))
        lines.append("    }")
    return "\n".join(lines) + "\n"


def render(dot_text: str, fmt: str) -> bytes:
    """SVG or PNG bytes from dot text, through Graphviz."""
    exe = shutil.which("dot")
    if exe is None:
        raise DotMissing("Graphviz's `dot` is not installed: install it (Debian: apt-get install graphviz), "
                         "or use `-f dot` or `-f mermaid`")
    done = subprocess.run([exe, f"-T{fmt}"], input=dot_text.encode(), capture_output=True, timeout=60)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.decode(errors="replace"))
    return done.stdout
