"""State diagrams of a spec's modules and its mode machine (like the paper's Fig. 7 and 8).

Graphviz dot text and Mermaid text are written here; SVG, PNG and PDF come from Graphviz's
`dot` program when it is installed. Each state shows its potential vector and its events in
the spec's own words (the printer's); edges are labelled with their guards as written in the
spec; initial states have an entry arrow, final states a double border. The machines are
drawn top to bottom in declaration order, with a legend of the notation below them.
"""

from __future__ import annotations

import html
import re
import shutil
import subprocess
import textwrap

from . import model as m
from .lang.printer import emit, entry
from .lang.printer import guard as guard_text
from .lang.printer import num

MODES = "modes"      # the name `--module` takes for the mode machine
FORMATS = ("dot", "mermaid", "svg", "png", "pdf")
WRAP = 44            # characters per line of a vector or a guard in a picture: keeps boxes narrow
COLOURS = {"veto": "#b3261e", "emit": "#1f5fa8"}   # a negative entry, an emitted event

# (notation, meaning) rows of the legend
LEGEND = (
    ("\u25cf\u2192 thick box", "initial state"),
    ("double box", "final state"),
    ("guard [n]", "transition, taken when its guard holds; of those that hold, the highest "
                  "priority n wins (none: 0), then the first written"),
    ("... for N ticks", "the guard has held for N consecutive ticks"),
    ("on E", "on the event E"),
    ("D v, else v", "the potential of direction D; else: of every direction not given"),
    ("D v when g", "v is combined in (\u2295) in the ticks g holds"),
    ("each s <= l: v", "v for each direction guarded by an element of s that reads l or nearer"),
    ("peak at bearing(s): v, within d: w", "v towards the bearing s gives, w to the directions within d degrees"),
    ("red", "a negative value: it vetoes the direction in the combined vector"),
    ("emit E ...", "the event E the state emits"),
    ("on M1, M2 (a mode)", "the modules the mode switches on"),
)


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


def _wrap(text: str, indent: str = "") -> list[str]:
    return textwrap.wrap(text, WRAP, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)


def _vector(spec: m.Spec, entries) -> list[list[tuple[str, str | None]]]:
    """A vector's lines of (text, style) parts: the entries that always apply flowed together,
    each conditional one (`when`, `each`) on a line of its own; negative ones styled "veto"."""
    flow, lines = [], []
    for e in entries:
        style = "veto" if spec.value(e.value) < 0 else None
        part = (entry(e), style)
        if isinstance(e, m.Each) or getattr(e, "guard", None) is not None:
            lines += [[(text, style)] for text in _wrap(part[0], "\u00a0" * 4)]
        elif flow and len(", ".join(t for t, _ in flow[-1] + [part])) <= WRAP:
            flow[-1].append(part)
        else:
            flow.append([part])
    return flow + lines


def machines(spec: m.Spec, only: str | None = None):
    """(title, notes, [(name, initial, final, lines)], [(source, target, label)]) for each
    machine, in declaration order; notes and lines are lists of lines of (text, style) parts."""
    out = []
    for mod in spec.modules:
        if only not in (None, mod.name):
            continue
        notes = [[("in every state:", None)]] + _vector(spec, mod.always) if mod.always else []
        nodes = [(s.name, s.initial, s.final,
                  _vector(spec, s.entries) + [[(emit(e), "emit")] for e in s.emits]) for s in mod.states]
        edges = [(s.name, t.target, _label(t)) for s in mod.states for t in s.transitions]
        out.append((f"module {mod.name}", notes, nodes, edges))
    if spec.modes and only in (None, MODES):
        nodes = [(md.name, md.initial, md.final, [[("on " + ", ".join(md.modules), None)]]) for md in spec.modes]
        edges = [(md.name, t.target, _label(t)) for md in spec.modes for t in md.transitions]
        out.append(("event modes", [], nodes, edges))
    return out


def _q(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _html(head: str, lines) -> str:
    """A Graphviz HTML label: `head` in bold, then the lines left-aligned and smaller."""
    out = [f"<B>{html.escape(head)}</B><BR/>"]
    for line in lines:
        parts = (f'<FONT COLOR="{COLOURS[style]}">{html.escape(text)}</FONT>' if style else html.escape(text)
                 for text, style in line)
        out.append('<FONT POINT-SIZE="10">' + ", ".join(parts) + '</FONT><BR ALIGN="LEFT"/>')
    return "<" + "".join(out) + ">"


def _legend(spec: m.Spec) -> str:
    rows = list(LEGEND)
    if spec.consts:
        rows.append(("constants", ", ".join(f"{c.name} = {c.value}" for c in spec.consts)))
    cells = []
    for notation, meaning in rows:
        shown = html.escape(notation)
        if notation == "red":
            shown = f'<FONT COLOR="{COLOURS["veto"]}">{shown}</FONT>'
        elif notation.startswith("emit"):
            shown = f'<FONT COLOR="{COLOURS["emit"]}">{shown}</FONT>'
        cells.append(f'<TR><TD ALIGN="LEFT">{shown}</TD><TD ALIGN="LEFT">{html.escape(meaning)}</TD></TR>')
    return ('<<TABLE BORDER="1" COLOR="grey" CELLBORDER="0" CELLSPACING="0" CELLPADDING="3">'
            '<TR><TD COLSPAN="2"><B>legend</B></TD></TR>' + "".join(cells) + "</TABLE>>")


def to_dot(spec: m.Spec, only: str | None = None) -> str:
    lines = [f"digraph {_q(spec.robot.name if spec.robot else 'spec')} {{",
             '    graph [rankdir=LR, fontname="Helvetica", nodesep=0.4, ranksep=0.8];',
             '    node [shape=box, style="rounded", fontname="Helvetica"];',
             '    edge [fontname="Helvetica", fontsize=10];',
             f"    label={_legend(spec)}; labelloc=b; labeljust=l; fontsize=11;"]
    # Graphviz stacks the clusters of a left-to-right graph bottom to top in the order they
    # are written: written last to first, the first machine is drawn at the top.
    drawn = list(enumerate(machines(spec, only)))
    for k, (title, notes, nodes, edges) in reversed(drawn):
        lines.append(f"    subgraph cluster_{k} {{")
        lines.append(f"        label={_html(title, notes)}; labelloc=t; labeljust=l; fontsize=14; style=dashed;")
        for name, initial, final, body in nodes:
            attrs = [f"label={_html(name, body)}"] + (["peripheries=2"] if final else []) + \
                (["penwidth=2"] if initial else [])
            lines.append(f"        {_q(f'{k}:{name}')} [{', '.join(attrs)}];")
            if initial:
                lines.append(f"        {_q(f'{k}:start')} [shape=point, width=0.12, label=\"\"];")
                lines.append(f"        {_q(f'{k}:start')} -> {_q(f'{k}:{name}')};")
        for src, dst, label in edges:
            wrapped = "\n".join(_wrap(label))
            lines.append(f"        {_q(f'{k}:{src}')} -> {_q(f'{k}:{dst}')} [label={_q(wrapped)}];")
        lines.append("    }")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _mermaid_text(text: str) -> str:
    """Mermaid ends a label at `:` or `;`."""
    return text.replace(":", " ").replace(";", ",")


def to_mermaid(spec: m.Spec, only: str | None = None) -> str:
    lines = ["stateDiagram-v2"]
    for k, (title, notes, nodes, edges) in enumerate(machines(spec, only)):
        head = ", ".join(", ".join(t for t, _ in line) for line in notes)
        lines.append(f"    state \"{title}{(' — ' + _mermaid_text(head)) if head else ''}\" as m{k} {{")
        for name, initial, final, body in nodes:
            lines.append(f"        state \"{name}\" as m{k}_{name}")
            for line in body:
                lines.append(f"        m{k}_{name} : " + _mermaid_text(", ".join(t for t, _ in line)))
            if initial:
                lines.append(f"        [*] --> m{k}_{name}")
            if final:
                lines.append(f"        m{k}_{name} --> [*]")
        for src, dst, label in edges:
            safe = _mermaid_text(label)
            lines.append(f"        m{k}_{src} --> m{k}_{dst}" + (f" : {safe}" if safe else ""))
        lines.append("    }")
    return "\n".join(lines) + "\n"


def render(dot_text: str, fmt: str) -> bytes:
    """SVG, PNG or PDF bytes from dot text, through Graphviz."""
    exe = shutil.which("dot")
    if exe is None:
        raise DotMissing("Graphviz's `dot` is not installed: install it (Debian: apt-get install graphviz), "
                         "or use `-f dot` or `-f mermaid`")
    done = subprocess.run([exe, f"-T{fmt}"], input=dot_text.encode(), capture_output=True, timeout=60)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.decode(errors="replace"))
    # cairo stamps a PDF with the time it was made: a fixed one of the same length (the
    # cross-reference table counts bytes), so the same spec gives the same file
    return re.sub(rb"/CreationDate \(D:\d{14}", b"/CreationDate (D:19700101000000", done.stdout)
