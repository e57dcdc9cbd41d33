"""Text → syntax tree → `SpecFile`, with syntax errors as diagnostics.

The grammar is `pf.lark` beside this file, parsed LALR with positions. Syntax
errors are described in words ("expected a direction name or `}`"), never with
lark's terminal names. After an error the parser resynchronises at the next line
that starts a top-level declaration, so one run reports several errors.
No semantic judgement happens here: that is `pfc.check`'s job.
"""

from __future__ import annotations

import functools
import re
from importlib import resources

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken, VisitError

from .. import model as m
from ..diagnostics import ERROR, WARNING, Diagnostic, position

TOP_LEVEL = ("import", "const", "robot", "sensor", "group", "module", "mode",
             "arbiter", "subsumption", "table", "mission", "assert")
MAX_SYNTAX_ERRORS = 20
MAX_DEPTH = 200            # syntax tree levels; every later stage may recurse this deep
MAX_DIGITS = 100           # a longer number is an error: Python refuses to convert 4,300 digits
_DECLARATION_LINE = re.compile(r"^(%s)\b" % "|".join(TOP_LEVEL), re.M)   # unindented: top level


_COMMENTS: list[Token] = []   # filled by the lexer during one parse, for `pfc fmt`


@functools.lru_cache(maxsize=1)
def grammar() -> Lark:
    text = resources.files("pfc.lang").joinpath("pf.lark").read_text(encoding="utf-8")
    # cache=True keeps lark's LALR tables in the temp folder, keyed by the grammar's hash:
    # building them costs more than checking a whole spec.
    return Lark(text, parser="lalr", propagate_positions=True, maybe_placeholders=False,
                lexer_callbacks={"COMMENT": _COMMENTS.append}, cache=True)


def parse_text(text: str, path: str) -> tuple[m.SpecFile | None, list[Diagnostic], list[tuple[int, int, str]]]:
    """Parse one file: its declarations, its syntax errors, and its comments."""
    text = normalise(text)
    diagnostics: list[Diagnostic] = []
    work = text
    tree = None
    while True:
        _COMMENTS.clear()
        try:
            tree = grammar().parse(work)
            comments = [(t.line, t.column, str(t)) for t in _COMMENTS]
            break
        except UnexpectedInput as e:
            diagnostics.append(_syntax_diagnostic(e, work, path, text))
            resume = _resync_offset(work, e)
            if resume is None or len(diagnostics) >= MAX_SYNTAX_ERRORS:
                break
            work = _blank(work, resume)
    if diagnostics:
        return None, diagnostics, []
    warnings = [_bidi_warning(path, text, match) for match in _BIDI.finditer(text)]
    deep, long, keyword = _too_deep(tree)
    if deep is not None:
        return None, [Diagnostic(ERROR, f"this is nested more than {MAX_DEPTH} levels deep", _node_span(path, deep),
                                 "split the guard, or name its parts with groups", code="E0105")], []
    if long is not None:
        return None, [Diagnostic(ERROR, f"this number has {len(long.lstrip('+-')):,} digits", _tok_span(path, long),
                                 f"numbers in a spec have at most {MAX_DIGITS} digits", code="E0105")], []
    # a keyword taken for a direction where the grammar let it be a name: in canonical order
    # the entry would come where it is a keyword, so `pfc fmt` could not print it back
    # (found by bench/fuzz: `... for 10 ticks always 1`)
    if keyword is not None:
        return None, [Diagnostic(ERROR, f"`{keyword}` is a keyword, not a direction", _tok_span(path, keyword),
                                 "direction entries are `NAME value`, with a direction the robot declares",
                                 code="E0107")], []
    try:
        items = _Build(path).transform(tree)
    except VisitError as e:       # a bug in _Build, never the user's input: say so plainly
        raise RuntimeError(f"internal error building the model of {path}: {e.orig_exc!r}") from e
    return m.SpecFile(path=path, items=tuple(items)), warnings, comments


# Characters that reorder how text is displayed ("Trojan Source", CVE-2021-42574). The
# lexer refuses them in names; in a comment or an import path they are legal but can make
# the file read differently from how pfc reads it.
_BIDI = re.compile("[\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]+")


def _bidi_warning(path: str, text: str, match: re.Match) -> Diagnostic:
    line, col = position(text, match.start())
    names = ", ".join(f"U+{ord(c):04X}" for c in match.group())
    return Diagnostic(WARNING, f"invisible bidirectional control character{'s' * (len(match.group()) > 1)} {names}",
                      m.Span(path, line, col, line, col + len(match.group())),
                      "it can make this line display in another order than pfc reads it; delete it", code="W0101")


def _too_deep(tree: Tree) -> tuple[Tree | None, Token | None, Token | None]:
    """In one walk without recursion: the first node deeper than MAX_DEPTH, the first number
    longer than MAX_DIGITS (Python will not convert it), and the first keyword parsed as the
    direction of a `NAME value` entry."""
    stack, long, keyword, words = [(tree, 0)], None, None, keywords()
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            return node, None, None
        if keyword is None and node.data == "dir_value" and node.children[0] in words:
            keyword = node.children[0]
        for child in node.children:
            if isinstance(child, Tree):
                stack.append((child, depth + 1))
            elif long is None and child.type in ("INT", "DECIMAL") and len(child) > MAX_DIGITS:
                long = child
    return None, long, keyword


@functools.lru_cache(maxsize=1)
def keywords() -> frozenset[str]:
    """The words the grammar spells out (`always`, `state`, `priority`, ...)."""
    text = resources.files("pfc.lang").joinpath("pf.lark").read_text(encoding="utf-8")
    return frozenset(re.findall(r'"([a-z_]+)"', text))


def _node_span(path: str, node: Tree) -> m.Span | None:
    meta = node.meta
    if getattr(meta, "empty", True):
        return None
    return m.Span(path, meta.line, meta.column, meta.line, meta.column + 1)


def normalise(text: str) -> str:
    """Accept a BOM and CRLF line ends; keep every column where the user sees it."""
    if text.startswith("\ufeff"):
        text = text[1:]
    return text.replace("\r\n", "\n").replace("\r", "\n")


def _blank(text: str, upto: int) -> str:
    """Replace text[:upto] with spaces, keeping newlines so later positions stay true."""
    head = re.sub(r"[^\n]", " ", text[:upto])
    return head + text[upto:]


def _resync_offset(text: str, e: UnexpectedInput) -> int | None:
    """Offset of the next line after the error that starts a top-level declaration."""
    line = getattr(e, "line", None)
    if not isinstance(line, int) or line < 1:
        return None
    start = 0
    for _ in range(line):          # the offset where the line after the error begins
        nl = text.find("\n", start)
        if nl < 0:
            return None
        start = nl + 1
    match = _DECLARATION_LINE.search(text, start)
    return match.start() if match else None


# ---------------------------------------------------------------- syntax errors in words

_WORDS = {"NAME": "a name", "INT": "a number", "STRING": "a quoted file name", "$END": "the end of the file"}

# What a name means inside each kind of block, for "expected a direction name".
_NAME_ROLE = {
    "directions": "a direction name", "levels": "a level name", "stride_diff": "a stride class name",
    "table": "a direction name", "state": "a direction name", "always": "a direction name",
    "module": "a direction name", "subsumption": "a module name", "command": "an effect",
    "body": "`width`, `length`, `track` or `travel`",
}
_NAME_AFTER = {"->": "a state or mode name", "on": "a name", "uses": "a sensor name",
               "import": "a quoted file name", "at": "a number", "guards": "a direction name",
               "from": "a point like `(15, 0)`", "+": "a direction name",
               "fixed": "a direction name", "shift": "a stride class name",
               "mode": "a mode name", "module": "a module name", "sensor": "a sensor name",
               "state": "a state name", "robot": "a robot name", "command": "a command name",
               "group": "a group name", "const": "a constant name", "emit": "an event name"}


def _describe(term: str, parser: Lark, role: str | None) -> str:
    if term == "NAME" and role:
        return role
    if term in _WORDS:
        return _WORDS[term]
    try:
        pattern = parser.get_terminal(term).pattern
    except KeyError:
        return term.lower()
    if pattern.type == "str":
        return f"`{pattern.value}`"
    return term.lower()


def _context(e: UnexpectedToken) -> tuple[str | None, list[Token], list]:
    """The keyword of the innermost open block, the tokens before the error, and the parser's
    value stack (tokens and reduced trees)."""
    try:
        stack = e.interactive_parser.parser_state.value_stack
    except AttributeError:
        return None, [], []
    flat: list[Token] = []
    for v in stack:
        if isinstance(v, Token):
            flat.append(v)
        elif isinstance(v, Tree):
            flat.extend(t for t in v.scan_values(lambda x: isinstance(x, Token)))
    depth = 0
    for i in range(len(flat) - 1, -1, -1):
        tok = str(flat[i])
        if tok == "}":
            depth += 1
        elif tok == "{":
            if depth == 0:
                for j in range(i - 1, -1, -1):
                    if str(flat[j]) in _NAME_ROLE or str(flat[j]) in ("robot", "sensor", "mode"):
                        return str(flat[j]), flat, stack
                return None, flat, stack
            depth -= 1
    return None, flat, stack


def _syntax_diagnostic(e: UnexpectedInput, text: str, path: str, original: str) -> Diagnostic:
    """`text` is what was parsed (earlier errors blanked out), `original` the whole file."""
    parser = grammar()
    if isinstance(e, UnexpectedCharacters):
        ch = text[e.pos_in_stream] if e.pos_in_stream < len(text) else ""
        shown = ch if ch.isprintable() and not ch.isspace() else repr(ch)
        hint = None
        if ch == "'":
            hint = "file names are written in double quotes"
        elif ch == "/":
            hint = "comments start with `#`"
        elif not ch.isascii():
            hint = "names are ASCII letters, digits and `_`"
        return Diagnostic(ERROR, f"unexpected character `{shown}`",
                          m.Span(path, e.line, e.column, e.line, e.column + 1), hint, code="E0102")
    assert isinstance(e, UnexpectedToken)
    tok = e.token
    unclosed = _unclosed_block(text, tok)
    if unclosed is not None:
        line, keyword, opened = unclosed
        return Diagnostic(ERROR, f"`{keyword}` starts a new declaration, but the `{{` opened at line "
                                 f"{opened} is not closed", m.Span(path, line, 1, line, len(keyword) + 1),
                          f"add the missing `}}` before line {line}", code="E0104")
    block, before, stack = _context(e)
    previous = str(before[-1]) if before else None
    compared = _compared(stack)
    role = "a level name" if compared else _NAME_AFTER.get(previous or "") or _NAME_ROLE.get(block or "")
    try:
        acceptable = e.interactive_parser.accepts()   # exact, unlike LALR's merged `expected`
    except Exception:   # lark may fail to replay a broken state; fall back to its estimate
        acceptable = e.expected
    # `}` first: when it is expected, a missing brace is the likeliest mistake
    expected = sorted({_describe(t, parser, role) for t in acceptable},
                      key=lambda w: (w != "`}`", not w.startswith("a"), w))
    if len(expected) > 8:
        expected = expected[:8] + ["..."]
    words = " or ".join(expected) if len(expected) <= 2 else ", ".join(expected[:-1]) + " or " + expected[-1]
    if tok.type == "$END":
        line, col = _end_position(text)
        hint = None
        opened = text.count("{") - text.count("}")
        if opened > 0:
            hint = f"{opened} `{{` still open: is a `}}` missing?"
        return Diagnostic(ERROR, f"unexpected end of file: expected {words}",
                          m.Span(path, line, col, line, col + 1), hint, code="E0103")
    shown = str(tok)
    end = (tok.end_column or tok.column + len(shown)) if tok.end_line == tok.line else tok.column + 1
    hint = None
    if tok.type == "NAME" and shown in TOP_LEVEL:
        hint = "is a `}` missing before it?"
    elif shown in ("initial", "final") and block:
        hint = "`initial` and `final` go after the state's name: `state Name initial {`"
    elif compared:
        levels = _levels_of(original, compared)
        hint = (f"`{compared}` is compared with its levels, not with numbers: "
                + (", ".join(levels) if levels else "the names in its `levels { ... }`"))
    elif shown == ":" and before and before[-1].type == "NAME" and block in _VALUE_BLOCKS:
        hint = f"there is no colon between a name and its value: `{previous} 3`, not `{previous}: 3`"
    return Diagnostic(ERROR, f"unexpected `{shown[:40]}`: expected {words}",
                      m.Span(path, tok.line, tok.column, tok.line, end), hint, code="E0101")


_CMP_TOKENS = ("==", "!=", "<=", ">=", "<", ">")
_VALUE_BLOCKS = ("state", "always", "module", "directions", "body")   # `NAME value` entries


def _compared(stack: list) -> str | None:
    """The sensor or group that the comparison the error follows reads: `sonar` in `sonar[1] >`.
    None unless the parser's stack ends in a selection and an operator (`bearing(x) ==`
    compares a direction)."""
    if len(stack) < 2 or str(stack[-1] if isinstance(stack[-1], Token) else
                             next(stack[-1].scan_values(lambda v: isinstance(v, Token)), "")) not in _CMP_TOKENS:
        return None
    select = stack[-2]
    return str(select.children[0]) if isinstance(select, Tree) and select.data == "select" else None


def _levels_of(text: str, name: str) -> list[str]:
    """The level names of sensor `name` (through a group of that name) as this file declares
    them, read from the text: the file did not parse, so there is no model yet."""
    group = re.search(r"^group\s+%s\s*=\s*([A-Za-z_]\w*)" % re.escape(name), text, re.M)
    sensor = re.search(r"^sensor\s+%s\s*:\s*(\w+)" % re.escape(group.group(1) if group else name), text, re.M)
    if sensor is None:
        return []
    if sensor.group(1) == "landmark":
        return list(m.LANDMARK_LEVELS)
    end = _DECLARATION_LINE.search(text, sensor.end())
    body = re.sub(r"#[^\n]*", "", text[sensor.end():end.start() if end else len(text)])
    levels = re.search(r"\blevels\s*\{([^}]*)\}", body)
    return re.findall(r"([A-Za-z_]\w*)(?:\s*<\s*[\w+-]+)?", levels.group(1)) if levels else []


def _unclosed_block(text: str, tok: Token) -> tuple[int, str, int] | None:
    """A top-level keyword at column 1 inside an open block before the error: a lost `}`."""
    end = tok.start_pos if tok.type != "$END" and tok.start_pos is not None else len(text)
    opened: list[int] = []
    line, i, at_line_start = 1, 0, True
    while i < end:
        ch = text[i]
        if at_line_start and opened:
            found = _DECLARATION_LINE.match(text, i)
            if found:
                return line, found.group(1), opened[-1]
        at_line_start = False
        if ch == "#":
            nl = text.find("\n", i)
            i = end if nl < 0 else nl
            continue
        if ch == '"':
            close = text.find('"', i + 1)
            i = end if close < 0 else close + 1
            continue
        if ch == "{":
            opened.append(line)
        elif ch == "}" and opened:
            opened.pop()
        elif ch == "\n":
            line += 1
            at_line_start = True
        i += 1
    return None


def _end_position(text: str) -> tuple[int, int]:
    stripped = text.rstrip()
    return position(stripped, len(stripped))


# ---------------------------------------------------------------- syntax tree → model

def _tok_span(path: str, t: Token) -> m.Span:
    return m.Span(path, t.line, t.column, t.end_line or t.line, t.end_column or t.column + len(t))


@v_args(meta=True)
class _Build(Transformer):
    def __init__(self, path: str):
        super().__init__()
        self.path = path
        # lark wraps each rule method anew every time a node looks it up (`v_args`' descriptor,
        # with functools.update_wrapper): bound once here, a large spec parses about 15 % faster
        for name, value in vars(_Build).items():
            if hasattr(value, "visit_wrapper"):
                setattr(self, name, getattr(self, name))

    def _span(self, meta) -> m.Span | None:
        if getattr(meta, "empty", True):
            return None
        return m.Span(self.path, meta.line, meta.column, meta.end_line, meta.end_column)

    # numbers and names
    def num(self, meta, c):
        t = c[0]
        if t.type == "INT":
            return int(t)
        return m.ConstRef(str(t), _tok_span(self.path, t))

    def measure(self, meta, c):
        t = c[0]
        return float(t) if isinstance(t, Token) and t.type == "DECIMAL" else t

    def start(self, meta, c):
        return c

    def import_(self, meta, c):
        return m.Import(str(c[0])[1:-1], self._span(meta))

    def const(self, meta, c):
        return m.Const(str(c[0]), int(c[1]), self._span(meta), c[2] if len(c) > 2 else None)

    def tune_range(self, meta, c):
        return m.Tune(int(c[0]), int(c[1]), int(c[2]) if len(c) > 2 else 1, self._span(meta))

    # robot frame
    def robot(self, meta, c):
        bodies = [v for k, v, _ in c[1:] if k == "body"]
        parts = {k: v for k, v, _ in c[1:] if k != "command"}
        spans = tuple((k, span) for k, _, span in c[1:] if k != "command")
        return m.Robot(
            name=str(c[0]),
            directions=parts.get("directions", ()),
            potential=parts.get("potential"),
            stride=parts.get("stride", (None, None))[0] if "stride" in parts else None,
            stride_start=parts["stride"][1] if "stride" in parts else None,
            period=parts.get("period"),
            stride_classes=parts.get("stride_diff", ()),
            commands=tuple(v for k, v, _ in c[1:] if k == "command"),
            span=self._span(meta),
            lines=tuple((k, span.line) for k, span in spans if span is not None),
            spans=spans,
            body=bodies[0] if bodies else None,
        )

    def body(self, meta, c):
        # several entries for one key, or unknown keys, are the semantic checks' to report:
        # the body keeps the first of each and every entry's span
        values = {}
        for key, value, _ in c:
            values.setdefault(key, value)
        body = m.Body(*(values.get(k) for k in m.BODY_KEYS), self._span(meta),
                      tuple((k, span) for k, _, span in c), tuple((k, v) for k, v, _ in c))
        return ("body", body, self._span(meta))

    def body_entry(self, meta, c):
        return (str(c[0]), c[1], self._span(meta))

    def directions(self, meta, c):
        return ("directions", tuple(c), self._span(meta))

    def direction(self, meta, c):
        return m.Direction(str(c[0]), c[1], self._span(meta))

    def potential(self, meta, c):
        return ("potential", (c[0], c[1]), self._span(meta))

    def stride(self, meta, c):
        return ("stride", ((c[0], c[1]), (c[2], c[3])), self._span(meta))

    def period(self, meta, c):
        return ("period", (c[0], str(c[1])), self._span(meta))

    def stride_diff(self, meta, c):
        return ("stride_diff", tuple(c), self._span(meta))

    def stride_class(self, meta, c):
        return m.StrideClass(str(c[0]), c[1], self._span(meta))

    def point(self, meta, c):
        return m.Interval(c[0], c[0])

    def closed(self, meta, c):
        return m.Interval(c[0], c[1])

    def from_(self, meta, c):
        return m.Interval(c[0], None)

    def upto(self, meta, c):
        return m.Interval(None, c[0])

    def command(self, meta, c):
        gait = next((x for x in c[1:] if isinstance(x, m.Gait)), None)
        effects = tuple(x for x in c[1:] if isinstance(x, m.StrideEffect))
        return ("command", m.Command(str(c[0]), gait, effects, self._span(meta)), meta.line)

    def crawl(self, meta, c):
        return m.Gait("crawl", c[0], None, self._span(meta))

    def rotate(self, meta, c):
        return m.Gait("rotate", c[0], c[1], self._span(meta))

    def halt(self, meta, c):
        return m.Gait("stop", None, None, self._span(meta))

    def way(self, meta, c):
        return str(c[0])

    side = way
    stride_side = way
    sensor_kind = way
    state_flag = way
    mode_flag = way
    quant = way
    cmp = way
    arbiter_kind = way

    def stride_delta(self, meta, c):
        return m.StrideEffect(c[0], "+", c[1], self._span(meta))

    def stride_set(self, meta, c):
        return m.StrideEffect(c[0], "=", c[1], self._span(meta))

    # sensors
    def sensor(self, meta, c):
        name, kind, rest = str(c[0]), c[1], c[2:]
        count = unit = None
        body: dict = {}
        spans: tuple = ()
        for x in rest:
            if isinstance(x, tuple) and x[0] == "count":
                count = x[1]
            elif isinstance(x, Token):
                unit = str(x)
            elif isinstance(x, list):
                body = {k: v for k, v, _ in x}
                spans = tuple((k, span) for k, _, span in x)
        guards, guards_span = body.get("guards", ((), None))
        return m.Sensor(name, kind, count, unit, body.get("mount", ()), guards,
                        body.get("levels", ()), body.get("range"), body.get("resolution"),
                        self._span(meta), guards_span, tuple((k, span.line) for k, span in spans if span), spans,
                        origins=body.get("origin", ()))

    def count(self, meta, c):
        return ("count", c[0])

    def sensor_body(self, meta, c):
        return list(c)

    def mount(self, meta, c):
        return ("mount", tuple(c), self._span(meta))

    def origin(self, meta, c):
        return ("origin", tuple(c), self._span(meta))

    def xy(self, meta, c):
        return (c[0], c[1])

    def guards(self, meta, c):
        return ("guards", (tuple(c), self._span(meta)), self._span(meta))

    def guard_set(self, meta, c):
        return tuple(str(t) for t in c)

    def levels(self, meta, c):
        return ("levels", tuple(c), self._span(meta))

    def level(self, meta, c):
        return m.Level(str(c[0]), c[1] if len(c) > 1 else None, self._span(meta))

    def range_(self, meta, c):
        return ("range", (c[0], c[1]), self._span(meta))

    def resolution(self, meta, c):
        return ("resolution", c[0], self._span(meta))

    def group(self, meta, c):
        guards = c[2][1] if len(c) > 2 else (None, None)
        return m.Group(str(c[0]), c[1], self._span(meta), guards[0], guards[1])

    def select(self, meta, c):
        lo = c[1] if len(c) > 1 else None
        hi = c[2] if len(c) > 2 else None
        return m.Select(str(c[0]), lo, hi, self._span(meta))

    # modules
    def module(self, meta, c):
        uses = tuple(str(x) for x in c[1:] if isinstance(x, Token))
        items = [x for x in c[1:] if not isinstance(x, Token)]
        always: tuple = ()
        states, entries, asserts = [], [], []
        for x in items:
            if isinstance(x, tuple) and x and x[0] == "always":
                always = always + x[1]
            elif isinstance(x, m.State):
                states.append(x)
            elif isinstance(x, m.OnlyTo):
                asserts.append(x)
            else:
                entries.append(x)
        stateless = not states
        if stateless:
            states = [m.State(str(c[0]), True, False, tuple(entries), (), (), self._span(meta))]
        elif entries:
            # Entries beside states apply in every state, like `always`.
            always = always + tuple(entries)
        return m.Module(str(c[0]), uses, always, tuple(states), tuple(asserts), stateless,
                        self._span(meta), tuple(_tok_span(self.path, x) for x in c[1:] if isinstance(x, Token)))

    def always(self, meta, c):
        return ("always", tuple(c))

    def state(self, meta, c):
        flags = [x for x in c[1:] if isinstance(x, str) and x in ("initial", "final", "complete")]
        items = [x for x in c[1:] if not isinstance(x, str)]
        return m.State(
            complete="complete" in flags,
            name=str(c[0]),
            initial="initial" in flags,
            final="final" in flags,
            entries=tuple(x for x in items if not isinstance(x, (m.Transition, m.Emit))),
            transitions=tuple(x for x in items if isinstance(x, m.Transition)),
            emits=tuple(x for x in items if isinstance(x, m.Emit)),
            span=self._span(meta),
        )

    def dir_value(self, meta, c):
        return m.DirValue(str(c[0]), c[1], self._span(meta), c[2] if len(c) > 2 else None)

    def default(self, meta, c):
        return m.Default(c[0], self._span(meta))

    def peak(self, meta, c):
        return m.Peak(c[0], c[1], self._span(meta))

    def within(self, meta, c):
        return m.Within(c[0], c[1], self._span(meta))

    def each(self, meta, c):
        return m.Each(c[0], c[1], str(c[2]), c[3], self._span(meta))

    def bearing(self, meta, c):
        return str(c[0])

    def transition(self, meta, c):
        target = c[0]
        parts = dict(x for x in c[1:])
        event = parts.get("on")              # the event's name token
        return m.Transition(str(target), event and str(event), parts.get("when"), parts.get("for"),
                            parts.get("priority"), self._span(meta), _tok_span(self.path, target),
                            event and _tok_span(self.path, event))

    def on_event(self, meta, c):
        return ("on", c[0])

    def when(self, meta, c):
        return ("when", c[0])

    def for_ticks(self, meta, c):
        return ("for", c[0])

    def priority(self, meta, c):
        return ("priority", c[0])

    def emit(self, meta, c):
        parts = dict(x for x in c[1:])
        return m.Emit(str(c[0]), parts.get("payload"), parts.get("after"), self._span(meta))

    def payload(self, meta, c):
        return ("payload", str(c[0]))

    def after(self, meta, c):
        return ("after", c[0])

    def module_assert(self, meta, c):
        return m.OnlyTo(str(c[0]), tuple(str(x) for x in c[1:]), self._span(meta))

    # guards
    def or_guard(self, meta, c):
        return m.Or(tuple(c), self._span(meta))

    def and_guard(self, meta, c):
        return m.And(tuple(c), self._span(meta))

    def negation(self, meta, c):
        return m.Not(c[0], self._span(meta))

    def compare(self, meta, c):
        return m.Compare(c[0], c[1], str(c[2]), self._span(meta))

    def quantified(self, meta, c):
        return m.Quantified(c[0], c[1], c[2], str(c[3]), self._span(meta))

    def counted(self, meta, c):
        return m.Counted(c[0], c[1], str(c[2]), c[3], c[4], self._span(meta))

    def in_state(self, meta, c):
        return m.InState(str(c[0]), str(c[1]), self._span(meta))

    def bearing_is(self, meta, c):
        return m.BearingIs(c[0], c[1], str(c[2]), self._span(meta))

    def truth(self, meta, c):
        return m.Truth(c[0] == "true", self._span(meta))

    # modes
    def mode(self, meta, c):
        flags = [x for x in c[1:] if isinstance(x, str)]
        ons = [x for x in c[1:] if isinstance(x, tuple)]
        modules = tuple(n for _, names, _ in ons for n in names)
        return m.Mode(str(c[0]), "initial" in flags, "final" in flags, modules,
                      tuple(x for x in c[1:] if isinstance(x, m.Transition)), self._span(meta),
                      ons[0][2] if ons else None)

    def modules_on(self, meta, c):
        return ("on", tuple(str(x) for x in c), self._span(meta))

    # arbitration, table, mission, properties
    def arbiter(self, meta, c):
        return m.Arbiter(c[0], self._span(meta))

    def subsumption(self, meta, c):
        return m.Subsumption(tuple(c), self._span(meta))

    def layer(self, meta, c):
        return m.Layer(str(c[0]), c[1] if len(c) > 1 else None, self._span(meta))

    def table(self, meta, c):
        rows = tuple(x for x in c if isinstance(x, m.Row))
        shifts = next((x[1] for x in c if isinstance(x, tuple) and x[0] == "shift"), ())
        fixed = next((x[1] for x in c if isinstance(x, tuple) and x[0] == "fixed"), ())
        return m.Table(rows, shifts, fixed, self._span(meta))

    def row(self, meta, c):
        return m.Row(str(c[0]), str(c[1]), self._span(meta))

    def gap_row(self, meta, c):
        return m.Row(None, str(c[0]), self._span(meta))

    def shift(self, meta, c):
        return ("shift", tuple(c))

    def shift_entry(self, meta, c):
        return m.Shift(str(c[0]), c[1], self._span(meta))

    def fixed(self, meta, c):
        return ("fixed", tuple(c))

    def fixed_entry(self, meta, c):
        return m.Fixed(str(c[0]), str(c[1]), self._span(meta))

    def mission(self, meta, c):
        lines = tuple((k, t.line) for k, t in zip(("landmarks", "compass", "advance"), c))
        return m.Mission(str(c[0]), str(c[1]), str(c[2]), self._span(meta), lines,
                         tuple(_tok_span(self.path, t) for t in c[:3]))

    def assert_never(self, meta, c):
        target = c[0]
        if isinstance(target, m.Each):
            return m.NeverSelects((), target, self._span(meta))
        return m.NeverSelects(target, None, self._span(meta))

    def each_target(self, meta, c):
        return m.Each(c[0], c[1], str(c[2]), 0, self._span(meta))

    def dir_list(self, meta, c):
        return tuple(str(x) for x in c)

    def assert_only(self, meta, c):
        return m.SelectsOnlyWhen(tuple(str(x) for x in c[:-1]), c[-1], self._span(meta))
