"""Model → canonical `.pf` text (what `pfc fmt` writes).

Parsing the output gives a model equal to the input. Comments are not part of the
model: the printer takes them beside it and puts each back before the first
printed line that came from a later source line (or at the end of the line it
trailed), so formatting never loses one. Blank lines in the source survive,
collapsed to one.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

from .. import model as m

INDENT = "    "
WIDTH = 100          # a list of entries longer than this goes one entry per line


@dataclass
class _Line:
    depth: int
    text: str
    src: int | None          # the source line it came from
    closing: bool = False    # a `}`: comments placed before it belong inside the block


def num(n) -> str:
    if isinstance(n, m.ConstRef):
        return n.name
    return decimal(n) if isinstance(n, float) else str(n)


def decimal(x: float) -> str:
    """The shortest decimal that reads back as `x`, never in exponent form (`1e-05` would not parse)."""
    from decimal import Decimal
    text = format(Decimal(repr(x)), "f")
    return text if "." in text else text + ".0"


def signed(n) -> str:
    if isinstance(n, m.ConstRef):
        return n.name
    return f"+{n}" if n >= 0 else str(n)


def fill(depth: int, parts: list[str], sep: str = ", ", first: str = "") -> list[str]:
    """`parts` joined by `sep` into lines of at most WIDTH columns at this depth, each line but
    the last ending with the separator's comma (if it has one); `first` leads the first line."""
    lines, current = [], first
    for part in parts:
        joined = current + (sep if current and current != first else "") + part
        if current and current != first and len(INDENT * depth + joined) > WIDTH:
            lines.append(current + sep.rstrip())
            current = part
        else:
            current = joined
    lines.append(current)
    return lines


def _line(span: m.Span | None) -> int | None:
    return span.line if span else None


def _end(span: m.Span | None) -> int | None:
    return span.end_line if span else None


# ---------------------------------------------------------------- guards

_PRECEDENCE = {m.Or: 1, m.And: 2, m.Not: 3}


def guard(g: m.Guard, outer: int = 0) -> str:
    mine = _PRECEDENCE.get(type(g), 4)
    if isinstance(g, m.Or):
        text = " or ".join(guard(x, mine) for x in g.operands)
    elif isinstance(g, m.And):
        text = " and ".join(guard(x, mine) for x in g.operands)
    elif isinstance(g, m.Not):
        text = "not " + guard(g.operand, mine)
    elif isinstance(g, m.Compare):
        text = f"{select(g.select)} {g.op} {g.level}"
    elif isinstance(g, m.Quantified):
        text = f"{g.quantifier} {select(g.select)} {g.op} {g.level}"
    elif isinstance(g, m.Counted):
        text = f"count({select(g.select)} {g.op} {g.level}) {g.count_op} {num(g.count)}"
    elif isinstance(g, m.BearingIs):
        text = f"bearing({g.sensor}) {g.op} {g.direction}"
    elif isinstance(g, m.InState):
        text = f"{g.module} in {g.state}"
    elif isinstance(g, m.Truth):
        text = "true" if g.value else "false"
    else:
        raise TypeError(g)
    # `not` binds tighter than `and`, so `not (a and b)` needs its parentheses
    return f"({text})" if mine < outer or (mine == outer and mine < 3) else text


def select(s: m.Select) -> str:
    if s.lo is None:
        return s.name
    if s.hi is None:
        return f"{s.name}[{num(s.lo)}]"
    return f"{s.name}[{num(s.lo)}..{num(s.hi)}]"


def emit(e: m.Emit) -> str:
    text = f"emit {e.event}" + (f" with id({e.payload})" if e.payload else "")
    return text + (f" after {num(e.after)} ticks" if e.after is not None else "")


def entry(e: m.Entry) -> str:
    if isinstance(e, m.DirValue):
        return f"{e.direction} {num(e.value)}" + (f" when {guard(e.guard)}" if e.guard is not None else "")
    if isinstance(e, m.Default):
        return f"else {num(e.value)}"
    if isinstance(e, m.Peak):
        return f"peak at bearing({e.sensor}): {num(e.value)}"
    if isinstance(e, m.Within):
        return f"within {num(e.degrees)}: {num(e.value)}"
    if isinstance(e, m.Each):
        return f"each {select(e.select)} {e.op} {e.level}: {num(e.value)}"
    raise TypeError(e)


def transition(t: m.Transition) -> str:
    text = f"-> {t.target}"
    if t.event is not None:
        text += f" on {t.event}"
    if t.guard is not None:
        text += f" when {guard(t.guard)}"
    if t.ticks is not None:
        text += f" for {num(t.ticks)} ticks"
    if t.priority is not None:
        text += f" priority {num(t.priority)}"
    return text


# ---------------------------------------------------------------- declarations

class _Printer:
    def __init__(self):
        self.lines: list[_Line] = []

    def add(self, depth: int, text: str, src: int | None, closing: bool = False):
        self.lines.append(_Line(depth, text, src, closing))

    def item(self, it: m.Item):
        getattr(self, "p_" + type(it).__name__)(it)

    def p_Import(self, it: m.Import):
        self.add(0, f'import "{it.path}"', _line(it.span))

    def p_Const(self, it: m.Const):
        t = it.tune
        tune = f" tune {t.lo} .. {t.hi}" + (f" step {t.step}" if t.step != 1 else "") if t else ""
        self.add(0, f"const {it.name} = {it.value}{tune}", _line(it.span))

    def p_Robot(self, r: m.Robot):
        at = dict(r.lines).get
        self.add(0, f"robot {r.name} {{", _line(r.span))
        if r.directions:
            dirs = ", ".join(f"{d.name} {num(d.angle)}" for d in r.directions)
            self.add(1, f"directions {{ {dirs} }}", at("directions"))
        if r.potential:
            self.add(1, f"potential {num(r.potential[0])} .. {num(r.potential[1])}", at("potential"))
        if r.stride:
            lo, hi = r.stride
            sl, sr = r.stride_start
            self.add(1, f"stride {num(lo)} .. {num(hi)} start {num(sl)} {num(sr)}", at("stride"))
        if r.period:
            self.add(1, f"period {num(r.period[0])} {r.period[1]}", at("period"))
        if r.stride_classes:
            self.add(1, "stride_diff {", at("stride_diff"))
            for i, c in enumerate(r.stride_classes):
                lo, hi = c.interval.lo, c.interval.hi
                if lo is not None and hi is not None and lo == hi:
                    text = num(lo)
                else:
                    text = " ".join(x for x in (num(lo) if lo is not None else "", "..",
                                                num(hi) if hi is not None else "") if x)
                comma = "," if i < len(r.stride_classes) - 1 else ""
                self.add(2, f"{c.name} {text}{comma}", _line(c.span))
            self.add(1, "}", _end(r.stride_classes[-1].span), closing=True)
        if r.body is not None:
            b = r.body
            self.add(1, "body {", at("body"))
            # as written, unknown and repeated entries too (the checks report them); a body
            # made by code has only its fields
            entries = b.entries or [(k, getattr(b, k)) for k in m.BODY_KEYS if getattr(b, k) is not None]
            spans = [span for _, span in b.spans] if b.entries else [dict(b.spans).get(k) for k, _ in entries]
            for (key, value), span in zip(entries, spans):
                self.add(2, f"{key} {num(value)}", _line(span))
            self.add(1, "}", _end(b.span), closing=True)
        for c in r.commands:
            parts = []
            if c.gait is not None:
                g = c.gait
                parts.append("gait stop" if g.kind == "stop" else
                             f"gait crawl {g.way}" if g.kind == "crawl" else
                             f"gait rotate {g.way} {num(g.yaw)}")
            for e in c.effects:
                parts.append(f"{e.side} = {num(e.amount)}" if e.op == "=" else f"{e.side} {signed(e.amount)}")
            body = " " + ", ".join(parts) + " " if parts else " "
            self.add(1, f"command {c.name} {{{body}}}", _line(c.span))
        self.add(0, "}", _end(r.span), closing=True)

    def p_Sensor(self, s: m.Sensor):
        head = f"sensor {s.name}: {s.kind}"
        if s.count is not None:
            head += f"[{num(s.count)}]"
        if s.unit:
            head += f" {s.unit}"
        body = bool(s.mounts or s.guards or s.levels or s.range or s.origins)
        if not body:
            tail = f" {{ resolution {num(s.resolution)} }}" if s.resolution is not None else ""
            self.add(0, head + tail, _line(s.span))
            return
        at = dict(s.lines).get
        self.add(0, head + " {", _line(s.span))
        cells = [[num(a) for a in s.mounts], ["+".join(g) for g in s.guards],
                 [f"({num(x)}, {num(y)})" for x, y in s.origins]]
        width = max((len(x) for row in cells for x in row), default=1)
        for key, word, row in (("mount", "at    ", cells[0]), ("origin", "from  ", cells[2]),
                               ("guards", "guards", cells[1])):
            if row:
                self.add(1, f"{word} " + " ".join(x.rjust(width) for x in row), at(key))
        if s.levels:
            lv = ", ".join(f"{x.name} < {num(x.below)}" if x.below is not None else x.name for x in s.levels)
            self.add(1, f"levels {{ {lv} }}", at("levels"))
        if s.range:
            self.add(1, f"range {num(s.range[0])} .. {num(s.range[1])}", at("range"))
        if s.resolution is not None:
            self.add(1, f"resolution {num(s.resolution)}", at("resolution"))
        self.add(0, "}", _end(s.span), closing=True)

    def p_Group(self, g: m.Group):
        head = f"group {g.name} = {select(g.select)}"
        if g.guards is None:
            self.add(0, head, _line(g.span))
            return
        lines = fill(0, ["+".join(x) for x in g.guards], " ", head + " guards ")
        self.add(0, lines[0], _line(g.span))
        for line in lines[1:]:
            self.add(1, line, None)

    def _entries(self, depth: int, entries, src):
        if not entries:
            return
        for i, text in enumerate(fill(depth, [entry(e) for e in entries])):
            self.add(depth, text, src if i == 0 else None)

    def p_Module(self, mod: m.Module):
        self.add(0, f"module {mod.name} uses {', '.join(mod.uses)} {{", _line(mod.span))
        if mod.always:
            text = "always { " + ", ".join(entry(e) for e in mod.always) + " }"
            if len(INDENT + text) <= WIDTH:
                self.add(1, text, _line(mod.always[0].span))
            else:
                self.add(1, "always {", _line(mod.always[0].span))
                for i, line in enumerate(fill(2, [entry(e) for e in mod.always])):
                    self.add(2, line, None)
                self.add(1, "}", _end(mod.always[-1].span), closing=True)
        if mod.stateless:
            only = mod.states[0]
            self._entries(1, only.entries, _line(only.entries[0].span) if only.entries else None)
        else:
            for s in mod.states:
                self.state(s)
        for a in mod.asserts:
            self.add(1, f"assert {a.state} only -> {', '.join(a.targets)}", _line(a.span))
        self.add(0, "}", _end(mod.span), closing=True)

    def state(self, s: m.State):
        flags = "".join(f" {f}" for f, on in (("initial", s.initial), ("final", s.final),
                                              ("complete", s.complete)) if on)
        self.add(1, f"state {s.name}{flags} {{", _line(s.span))
        self._entries(2, s.entries, _line(s.entries[0].span) if s.entries else None)
        for e in s.emits:
            self.add(2, emit(e), _line(e.span))
        for t in s.transitions:
            self.add(2, transition(t), _line(t.span))
        self.add(1, "}", _end(s.span), closing=True)

    def p_Mode(self, mode: m.Mode):
        flags = "".join(f" {f}" for f, on in (("initial", mode.initial), ("final", mode.final)) if on)
        self.add(0, f"mode {mode.name}{flags} {{", _line(mode.span))
        if mode.modules:
            self.add(1, "on " + ", ".join(mode.modules), _line(mode.modules_span))
        for t in mode.transitions:
            self.add(1, transition(t), _line(t.span))
        self.add(0, "}", _end(mode.span), closing=True)

    def p_Arbiter(self, a: m.Arbiter):
        self.add(0, f"arbiter {a.kind}", _line(a.span))

    def p_Subsumption(self, s: m.Subsumption):
        self.add(0, "subsumption {", _line(s.span))
        for layer in s.layers:
            text = layer.module + (f" when {guard(layer.guard)}" if layer.guard else "")
            self.add(1, text, _line(layer.span))
        self.add(0, "}", _end(s.span), closing=True)

    def p_Table(self, t: m.Table):
        self.add(0, "table {", _line(t.span))
        for r in t.rows:
            self.add(1, f"{r.direction or '-'} {r.command}", _line(r.span))
        if t.shifts:
            self.add(1, "shift " + ", ".join(f"{s.stride_class} {num(s.rows)}" for s in t.shifts),
                     _line(t.shifts[0].span))
        if t.fixed:
            self.add(1, "fixed " + ", ".join(f"{f.direction} {f.command}" for f in t.fixed),
                     _line(t.fixed[0].span))
        self.add(0, "}", _end(t.span), closing=True)

    def p_Mission(self, mi: m.Mission):
        at = dict(mi.lines).get
        self.add(0, "mission {", _line(mi.span))
        self.add(1, f"landmarks {mi.landmarks}", at("landmarks"))
        self.add(1, f"compass {mi.compass}", at("compass"))
        self.add(1, f"advance on {mi.advance_on}", at("advance"))
        self.add(0, "}", _end(mi.span), closing=True)

    def p_NeverSelects(self, p: m.NeverSelects):
        if p.each is not None:
            target = f"each {select(p.each.select)} {p.each.op} {p.each.level}"
        else:
            target = ", ".join(p.directions)
        self.add(0, f"assert never selects {target}", _line(p.span))

    def p_SelectsOnlyWhen(self, p: m.SelectsOnlyWhen):
        self.add(0, f"assert selects {', '.join(p.directions)} only when {guard(p.guard)}", _line(p.span))


def declaration(item: m.Item) -> str:
    """The first line of one declaration's canonical text (for messages)."""
    p = _Printer()
    p.item(item)
    return p.lines[0].text


def print_spec(spec_file: m.SpecFile, comments=(), source: str | None = None) -> str:
    """Canonical text of one file; `comments` and `source` come from the parser."""
    p = _Printer()
    for it in spec_file.items:
        p.item(it)
    src_lines = source.split("\n") if source is not None else []
    return _weave(p.lines, list(comments), src_lines)


def _weave(lines: list[_Line], comments: list, src: list[str]) -> str:
    def blank_between(a: int | None, b: int | None) -> bool:
        if a is None or b is None or not src:
            return False
        return any(not src[i - 1].strip() for i in range(a + 1, b) if 0 < i <= len(src))

    trailing: dict[int, list[str]] = {}
    full: list[tuple[int, str]] = []
    for line, col, text in comments:
        code = src[line - 1][:col - 1] if 0 < line <= len(src) else ""
        (trailing.setdefault(line, []).append(text) if code.strip() else full.append((line, text)))

    # each trailing comment goes to the last printed line from its source line or before,
    # unless a whole-line comment lies between them: then it keeps its place as a line of its own
    full.sort()
    full_lines = [line for line, _ in full]
    order = sorted((ln.src, i) for i, ln in enumerate(lines) if ln.src is not None)
    best_of = {False: None, True: None}
    k = 0
    attach: dict[int, list[str]] = {}
    for line, texts in sorted(trailing.items()):
        while k < len(order) and order[k][0] <= line:      # every printed line from `line` or before
            i = order[k][1]
            closing = lines[i].closing
            if best_of[closing] is None or i > best_of[closing]:
                best_of[closing] = i
            k += 1
        # a comment after a lone `}` stays on the brace; any other stays with the code
        on_brace = src[line - 1].split("#", 1)[0].strip().strip("}") == ""
        best = best_of[on_brace]
        if best is not None and bisect.bisect_right(full_lines, lines[best].src) < bisect.bisect_left(full_lines, line):
            best = None
        if best is None:
            full.extend((line, t) for t in texts)
        else:
            attach.setdefault(best, []).extend(texts)
    full.sort()

    out: list[str] = []
    last_src: int | None = 0
    ci = 0

    def emit_blank():
        if out and out[-1] != "" and not out[-1].endswith("{"):
            out.append("")

    for i, ln in enumerate(lines):
        if ln.src is not None:
            while ci < len(full) and full[ci][0] < ln.src:
                cline, text = full[ci]
                if blank_between(last_src, cline):
                    emit_blank()
                depth = ln.depth + 1 if ln.closing else ln.depth
                out.append(INDENT * depth + text)
                last_src = cline
                ci += 1
            if not ln.closing and blank_between(last_src, ln.src):
                emit_blank()
            last_src = max(last_src or 0, ln.src)
        text = INDENT * ln.depth + ln.text
        extra = attach.get(i, [])
        if extra:
            text += "    " + extra[0]
        out.append(text)
        for more in extra[1:]:        # on lines of their own: inside the block this line opens
            out.append(INDENT * (ln.depth + ln.text.endswith("{")) + more)
    for cline, text in full[ci:]:
        if blank_between(last_src, cline):
            emit_blank()
        out.append(text)
        last_src = cline
    while out and out[-1] == "":
        out.pop()
    return "\n".join(out) + "\n"
