"""`pfc lsp`: a language server for `.pf` specs over stdio, built on pygls.

Each open document is loaded from the editor's text (its imports from disk) into an
`Analysis`, made once per document version. Diagnostics are `pfc check`'s: the parse and
semantic ones are published at once, then the exhaustive checks run on a worker thread and
their full set replaces them, unless the document changed meanwhile. Names are found in the
parse trees of every file the spec reads, each NAME token keyed by what it names (states per
module), so definition, references and hover agree with the loader's scoping. Formatting is
`pfc fmt`'s printer. Completion reads the text before the cursor, which is often unfinished,
with the names of the document's last spec that loaded.
"""

from __future__ import annotations

import asyncio
import os
import queue
import re
import threading
from dataclasses import dataclass
from functools import cached_property

from lark import Token, Tree
from lark.exceptions import LarkError
from lsprotocol import types
from pygls.lsp.server import LanguageServer
from pygls.uris import from_fs_path

from . import __version__
from . import model as m
from .check import check_spec
from .diagnostics import Diagnostic
from .lang.loader import Loaded, load
from .lang.parser import grammar, normalise, parse_text
from .lang.printer import entry, print_spec


# ---------------------------------------------------------------- positions

def _units(text: str, encoding: str | None) -> int:
    """The length of `text` in the code units the client counts positions in (UTF-16 by default)."""
    if encoding == types.PositionEncodingKind.Utf8:
        return len(text.encode("utf-8"))
    if encoding == types.PositionEncodingKind.Utf32:
        return len(text)
    return len(text.encode("utf-16-le")) // 2


class Lines:
    """One file's lines, converting pfc's 1-based (line, column) in characters to LSP
    positions, 0-based in the client's code units, and back."""

    def __init__(self, text: str, encoding: str | None):
        self.lines = normalise(text).split("\n")
        self.encoding = encoding

    def position(self, line: int, column: int) -> types.Position:
        text = self.lines[line - 1] if 0 < line <= len(self.lines) else ""
        return types.Position(line=max(line - 1, 0), character=_units(text[:max(column - 1, 0)], self.encoding))

    def range(self, line: int, column: int, end_line: int, end_column: int) -> types.Range:
        return types.Range(start=self.position(line, column), end=self.position(end_line, end_column))

    def span_range(self, span: m.Span | None) -> types.Range:
        if span is None:
            return self.range(1, 1, 1, 1)
        return self.range(span.line, span.column, span.end_line, span.end_column)

    def column(self, position: types.Position) -> tuple[int, int]:
        """(line, column), from 1, of an LSP position."""
        text = self.lines[position.line] if position.line < len(self.lines) else ""
        units = 0
        for i, ch in enumerate(text):
            if units >= position.character:
                return position.line + 1, i + 1
            units += _units(ch, self.encoding)
        return position.line + 1, len(text) + 1

    def end(self) -> types.Position:
        return self.position(len(self.lines), len(self.lines[-1]) + 1)


# ---------------------------------------------------------------- names

@dataclass(frozen=True)
class Name:
    """One NAME token that names a symbol: `key` is the symbol (("state", module, name),
    ("value", name) for constants, sensors and groups, which share one namespace, ...)."""
    key: tuple
    path: str
    line: int
    column: int
    end_column: int
    declaration: bool


# the rules whose first NAME declares a symbol of this kind; `emit` counts as an event's
_DECLARES = {"const": "value", "sensor": "value", "group": "value", "module": "module", "mode": "mode",
             "command": "command", "robot": "robot", "emit": "event"}


def _roles(rule: str, names: list[str], scope: tuple | None):
    """(index of the NAME among the rule's own NAME tokens, key, declares) for a syntax node."""
    module = scope[1] if scope and scope[0] == "module" else None
    if not names:                                            # a num that is an INT
        return
    if rule in _DECLARES:
        yield 0, (_DECLARES[rule], names[0]), True
        if rule == "module":                                 # module M uses S1, S2
            yield from ((i, ("value", n), False) for i, n in enumerate(names[1:], 1))
    elif rule == "state":
        yield 0, ("state", module, names[0]), True
    elif rule == "transition":                               # a state in a module, a mode in a mode
        yield 0, ("state", module, names[0]) if module else ("mode", names[0]), False
    elif rule == "module_assert":
        yield from ((i, ("state", module, n), False) for i, n in enumerate(names))
    elif rule in ("select", "num", "payload", "bearing"):    # a num's NAME is a constant
        yield 0, ("value", names[0]), False
    elif rule == "on_event":
        yield 0, ("event", names[0]), False
    elif rule == "in_state":
        yield 0, ("module", names[0]), False
        yield 1, ("state", names[0], names[1]), False
    elif rule in ("modules_on", "layer"):
        yield from ((i, ("module", n), False) for i, n in enumerate(names))
    elif rule in ("row", "fixed_entry"):                     # DIRECTION COMMAND
        yield 1, ("command", names[1]), False
    elif rule == "gap_row":
        yield 0, ("command", names[0]), False
    elif rule == "mission":                                  # landmarks, compass, advance on EVENT
        yield from ((0, ("value", names[0]), False), (1, ("value", names[1]), False), (2, ("event", names[2]), False))


def names_in(tree: Tree, path: str) -> list[Name]:
    """Every NAME token of one file's syntax tree that names a symbol, in source order."""
    found, stack = [], [(tree, None)]
    while stack:
        node, scope = stack.pop()
        rule = str(node.data)
        tokens = [c for c in node.children if isinstance(c, Token) and c.type == "NAME"]
        if rule in ("module", "mode"):
            scope = (rule, str(tokens[0]))
        for i, key, declares in _roles(rule, [str(t) for t in tokens], scope):
            t = tokens[i]
            found.append(Name(key, path, t.line, t.column, t.end_column, declares))
        stack.extend((c, scope) for c in node.children if isinstance(c, Tree))
    return sorted(found, key=lambda n: (n.line, n.column))


# ---------------------------------------------------------------- one document version

class Analysis:
    """A document version loaded as `pfc check` loads it, with its names found on demand."""

    def __init__(self, path: str, text: str, version: int | None):
        self.path, self.text, self.version = path, text, version
        self.loaded: Loaded = load(path, text)

    @cached_property
    def names(self) -> list[Name]:
        """The names of every file the spec reads; none if the document does not parse."""
        found = []
        for path, source in self.loaded.sources.items():
            try:
                found += names_in(grammar().parse(source), path)
            except LarkError:
                if path == self.path:
                    return []
        return found

    def name_at(self, line: int, column: int) -> Name | None:
        """The name in this document under (line, column); a cursor just after one counts."""
        return next((n for n in self.names if n.path == self.path and n.line == line
                     and n.column <= column <= n.end_column), None)

    def occurrences(self, key: tuple, declarations: bool = True) -> list[Name]:
        return [n for n in self.names if n.key == key and (declarations or not n.declaration)]

    @property
    def root(self) -> m.SpecFile | None:
        files = self.loaded.files
        return files[0] if files and files[0].path == self.path else None


# ---------------------------------------------------------------- hover

def _block(text: str) -> str:
    return f"```pf\n{text.rstrip()}\n```"


def _printed(item) -> str:
    return print_spec(m.SpecFile(path="", items=(item,)))


def describe(spec: m.Spec, key: tuple) -> str | None:
    """Markdown for a symbol: what a reader needs without going to its declaration."""
    kind, name = key[0], key[-1]
    if kind == "state":
        module = spec.module(key[1])
        state = module.state(name) if module else None
        if state is None:
            return None
        flags = "".join(f" {f}" for f, on in (("initial", state.initial), ("final", state.final),
                                              ("complete", state.complete)) if on)
        text = [f"state `{module.name}.{name}`{flags}", _block(", ".join(entry(e) for e in state.entries)
                                                              or "# no entries: 0 everywhere")]
        if module.always:
            text.append("and always: " + _block(", ".join(entry(e) for e in module.always)))
        text += [f"emits `{e.event}`" + (f" after {e.after} ticks" if e.after is not None else "")
                 for e in state.emits]
        return "\n\n".join(text)
    if kind == "value":
        for const in spec.consts:
            if const.name == name:
                return _block(_printed(const))
        group = spec.group(name)
        sensor = spec.resolve(m.Select(name))
        if sensor is None:
            return None
        text = [_block(_printed(group))] if group else []
        text.append(_block(_printed(sensor)))
        if sensor.kind == "landmark":
            text.append("levels: " + ", ".join(f"`{x}`" for x in m.LANDMARK_LEVELS))
        elif sensor.kind == "compass":
            text.append(f"read through `bearing({sensor.name})`")
        return "\n\n".join(text)
    if kind == "module":
        module = spec.module(name)
        if module is None:
            return None
        states = ", ".join(s.name + " (initial)" * s.initial for s in module.states)
        return f"{_block(f'module {name} uses ' + ', '.join(module.uses))}\n\nstates: {states}"
    if kind == "mode":
        mode = spec.mode(name)
        return _block(_printed(mode)) if mode else None
    if kind == "command" and spec.robot is not None:
        line = next((x.strip() for x in _printed(spec.robot).splitlines()
                     if x.strip().startswith(f"command {name} ")), None)
        return _block(line) if line else None
    if kind == "event":
        sources = [f"`{x.name}.{s.name}`" for x in spec.modules for s in x.states
                   if any(e.event == name for e in s.emits)]
        if name in m.MISSION_EVENTS and spec.mission is not None:
            sources.append("the mission")
        return f"event `{name}`, emitted by " + (", ".join(sources) or "nothing")
    return None


# ---------------------------------------------------------------- completion

_TOKEN = re.compile(r'#[^\n]*|"[^"\n]*"?|[A-Za-z_]\w*|->|\.\.|[<>=!]=|[-+]?\d+(?:\.\d+)?|\S')
_COMPARE = ("==", "!=", "<=", ">=", "<", ">")
_GUARD_START = ("when", "and", "or", "not", "any", "all", "no", "(", "each")
_KINDS = {"state": types.CompletionItemKind.EnumMember, "mode": types.CompletionItemKind.Module,
          "module": types.CompletionItemKind.Module, "sensor": types.CompletionItemKind.Variable,
          "level": types.CompletionItemKind.Value, "event": types.CompletionItemKind.Event,
          "direction": types.CompletionItemKind.Value}


def _enclosing(tokens: list[str]) -> tuple[str | None, str | None]:
    """The kind (`module`, `mode`, ...) and name of the top-level block the tokens end inside,
    or of the top-level declaration still being written when they end outside every block."""
    stack: list[list[str]] = []
    current: list[str] = []
    for tok in tokens:
        if tok == "{":
            stack.append(current)
            current = []
        elif tok == "}":
            if stack:
                stack.pop()
            current = []
        else:
            current.append(tok)
    header = stack[0] if stack else current
    starts = [i for i, t in enumerate(header) if t in ("module", "mode", "sensor", "group", "robot", "mission",
                                                       "subsumption", "table", "assert", "const")]
    if not starts:
        return None, None
    i = starts[-1]
    return header[i], header[i + 1] if i + 1 < len(header) else None


def completions(spec: m.Spec, before: str) -> list[tuple[str, str]]:
    """(label, kind) of the names the grammar takes where `before` (the document up to the
    cursor, without the word being typed) ends."""
    tokens = [t for t in _TOKEN.findall(before) if not t.startswith(("#", '"'))]
    if not tokens:
        return []
    block, name = _enclosing(tokens)
    module = spec.module(name) if block == "module" and name else None
    prev = tokens[-1]
    if prev == ",":                  # a list: complete as after the word that started it
        i = len(tokens) - 1
        while i >= 2 and tokens[i] == "," and re.fullmatch(r"\w+", tokens[i - 1]):
            i -= 2
        prev = tokens[i] if tokens[i] in ("uses", "on", "->") else ""
        tokens = tokens[:i + 1]
    if prev == "->":
        if module is not None:
            return [(s.name, "state") for s in module.states]
        return [(x.name, "mode") for x in spec.modes] if block == "mode" else []
    if prev == "uses":
        return [(s.name, "sensor") for s in spec.sensors]
    if prev == "on":
        # `-> T on EVENT` and `advance on EVENT`; a mode's own `on M1, M2` lists modules
        if len(tokens) >= 3 and tokens[-3] == "->" or len(tokens) >= 2 and tokens[-2] == "advance":
            events = {e.event for x in spec.modules for s in x.states for e in s.emits}
            events.update(m.MISSION_EVENTS if spec.mission else ())
            return [(e, "event") for e in sorted(events)]
        return [(x.name, "module") for x in spec.modules] if block == "mode" else []
    if prev == "in" and len(tokens) >= 2 and spec.module(tokens[-2]):
        return [(s.name, "state") for s in spec.module(tokens[-2]).states]
    if prev in _COMPARE and len(tokens) >= 2:
        i = len(tokens) - 2
        if tokens[i] == "]":                 # dist[3] <=, dist[1..5] <=
            while i > 0 and tokens[i] != "[":
                i -= 1
            i -= 1
        sensor = spec.resolve(m.Select(tokens[i]))
        if tokens[i] == ")" and tokens[max(i - 3, 0)] == "bearing":
            return [(d, "direction") for d in spec.direction_names]
        if sensor is None:
            return []
        levels = m.LANDMARK_LEVELS if sensor.kind == "landmark" else [x.name for x in sensor.levels]
        return [(x, "level") for x in levels]
    if prev in _GUARD_START:
        readable = [s for s in spec.sensors if module is None or s.name in module.uses]
        groups = [g for g in spec.groups if spec.resolve(m.Select(g.name)) in readable]
        found = [(x.name, "sensor") for x in readable + groups]
        if module is None:               # a mode's or a layer's guard may ask `M in STATE`
            found += [(x.name, "module") for x in spec.modules]
        return found
    return []


# ---------------------------------------------------------------- the server

class _Worker:
    """One daemon thread that runs the exhaustive checks in turn, off the event loop. Not a
    thread pool: at exit the interpreter joins a pool's threads, so `exit` would wait for a
    check that nobody needs any more."""

    def __init__(self):
        self.jobs: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(target=self._serve, name="pfc-check", daemon=True).start()

    def run(self, job) -> asyncio.Future:
        loop = asyncio.get_running_loop()
        future = loop.create_future()
        self.jobs.put((job, loop, future))
        return future

    def _serve(self):
        while True:
            job, loop, future = self.jobs.get()
            try:
                outcome, value = future.set_result, job()
            except Exception as e:     # a bug in a check: the awaiting handler raises it, pygls logs it
                outcome, value = future.set_exception, e
            loop.call_soon_threadsafe(_settle, future, outcome, value)


def _settle(future: asyncio.Future, outcome, value):
    if not future.done():         # not cancelled meanwhile
        outcome(value)


server = LanguageServer("pfc", __version__)
_documents: dict[str, Analysis] = {}
_last_spec: dict[str, m.Spec] = {}           # per document: the names completion offers
_checks = _Worker()


def analysis(ls: LanguageServer, uri: str) -> Analysis:
    """The document's current version, loaded (once per version)."""
    doc = ls.workspace.get_text_document(uri)
    current = _documents.get(uri)
    if current is None or current.version != doc.version or current.text != doc.source:
        current = _documents[uri] = Analysis(doc.path or uri, doc.source, doc.version)
        if current.loaded.spec is not None:
            _last_spec[uri] = current.loaded.spec
    return current


def _lines(ls: LanguageServer, a: Analysis, path: str) -> Lines:
    text = a.text if path == a.path else a.loaded.sources.get(path, "")
    return Lines(text, ls.workspace.position_encoding)


def _uri(a: Analysis, uri: str, path: str) -> str:
    return uri if path == a.path else from_fs_path(os.path.normpath(path))


def _importers(files: list[m.SpecFile]) -> dict[str, tuple[str, m.Span]]:
    """For each imported file (normalised path): the file that first imports it and where."""
    found: dict[str, tuple[str, m.Span]] = {}
    for f in files:
        for item in f.items:
            if isinstance(item, m.Import):
                found.setdefault(os.path.normpath(os.path.join(os.path.dirname(f.path), item.path)),
                                 (f.path, item.span))
    return found


def lsp_diagnostics(ls: LanguageServer, a: Analysis, found: list[Diagnostic]) -> list[types.Diagnostic]:
    """pfc's diagnostics for this document; one in an imported file is shown at the `import`
    that reads it, with its own place in the message."""
    root, importers = os.path.normpath(a.path), _importers(a.loaded.files)
    lines = _lines(ls, a, a.path)
    out = []
    for d in found:
        span, where = d.span, ""
        if span is not None and os.path.normpath(span.path) != root:
            where = f"{os.path.relpath(span.path, os.path.dirname(a.path))}:{span.line}:{span.column}: "
            seen = set()
            while span is not None and os.path.normpath(span.path) != root and span.path not in seen:
                seen.add(span.path)
                span = importers.get(os.path.normpath(span.path), (None, None))[1]
            if span is not None and os.path.normpath(span.path) != root:
                span = None                  # no chain of imports from this document: its top
        message = "\n".join([where + d.message] + [f"hint: {d.hint}"] * bool(d.hint) + [f"note: {n}" for n in d.notes])
        out.append(types.Diagnostic(
            range=lines.span_range(span), message=message, code=d.code, source="pfc",
            severity=types.DiagnosticSeverity.Error if d.is_error else types.DiagnosticSeverity.Warning))
    return out


def _publish(ls: LanguageServer, uri: str, a: Analysis, found: list[Diagnostic]):
    ls.text_document_publish_diagnostics(types.PublishDiagnosticsParams(
        uri=uri, version=a.version, diagnostics=lsp_diagnostics(ls, a, found)))


async def validate(ls: LanguageServer, uri: str):
    """Publish the fast diagnostics now, the exhaustive checks' when they are done."""
    a = analysis(ls, uri)
    found = list(a.loaded.diagnostics)
    spec = a.loaded.spec
    clean = spec is not None and not any(d.is_error for d in found)
    fast = check_spec(spec, exhaustive=False) if clean else []
    _publish(ls, uri, a, found + fast)
    if not clean or any(d.is_error for d in fast):
        return

    def exhaustive():
        # a newer version came while this waited: its own check is queued behind
        return check_spec(spec) if _documents.get(uri) is a else None

    full = await _checks.run(exhaustive)
    if full is not None and _documents.get(uri) is a:
        _publish(ls, uri, a, found + full)


@server.feature(types.TEXT_DOCUMENT_DID_OPEN)
async def did_open(ls: LanguageServer, params: types.DidOpenTextDocumentParams):
    await validate(ls, params.text_document.uri)


@server.feature(types.TEXT_DOCUMENT_DID_CHANGE)
async def did_change(ls: LanguageServer, params: types.DidChangeTextDocumentParams):
    await validate(ls, params.text_document.uri)


@server.feature(types.TEXT_DOCUMENT_DID_SAVE)
async def did_save(ls: LanguageServer, params: types.DidSaveTextDocumentParams):
    """A saved file may be imported by the other open documents: check them all again."""
    for uri in list(_documents):
        _documents.pop(uri, None)
        await validate(ls, uri)


@server.feature(types.TEXT_DOCUMENT_DID_CLOSE)
def did_close(ls: LanguageServer, params: types.DidCloseTextDocumentParams):
    uri = params.text_document.uri
    _documents.pop(uri, None)
    _last_spec.pop(uri, None)
    ls.text_document_publish_diagnostics(types.PublishDiagnosticsParams(uri=uri, diagnostics=[]))


def _name_at(ls: LanguageServer, uri: str, position: types.Position) -> tuple[Analysis, Name | None]:
    a = analysis(ls, uri)
    return a, a.name_at(*_lines(ls, a, a.path).column(position))


def _location(ls: LanguageServer, a: Analysis, uri: str, n: Name) -> types.Location:
    return types.Location(uri=_uri(a, uri, n.path),
                          range=_lines(ls, a, n.path).range(n.line, n.column, n.line, n.end_column))


@server.feature(types.TEXT_DOCUMENT_HOVER)
def hover(ls: LanguageServer, params: types.HoverParams) -> types.Hover | None:
    a, name = _name_at(ls, params.text_document.uri, params.position)
    text = describe(a.loaded.spec, name.key) if name is not None and a.loaded.spec is not None else None
    if text is None:
        return None
    return types.Hover(contents=types.MarkupContent(kind=types.MarkupKind.Markdown, value=text),
                       range=_lines(ls, a, a.path).range(name.line, name.column, name.line, name.end_column))


@server.feature(types.TEXT_DOCUMENT_DEFINITION)
def definition(ls: LanguageServer, params: types.DefinitionParams) -> list[types.Location] | None:
    uri = params.text_document.uri
    a, name = _name_at(ls, uri, params.position)
    if name is None:
        return None
    return [_location(ls, a, uri, n) for n in a.occurrences(name.key) if n.declaration] or None


@server.feature(types.TEXT_DOCUMENT_REFERENCES)
def references(ls: LanguageServer, params: types.ReferenceParams) -> list[types.Location] | None:
    uri = params.text_document.uri
    a, name = _name_at(ls, uri, params.position)
    if name is None:
        return None
    return [_location(ls, a, uri, n) for n in a.occurrences(name.key, params.context.include_declaration)]


@server.feature(types.TEXT_DOCUMENT_COMPLETION)
def completion(ls: LanguageServer, params: types.CompletionParams) -> list[types.CompletionItem]:
    uri = params.text_document.uri
    a = analysis(ls, uri)
    spec = _last_spec.get(uri)
    if spec is None:
        return []
    line, column = _lines(ls, a, a.path).column(params.position)
    lines = normalise(a.text).split("\n")
    before = "\n".join(lines[:line - 1] + [lines[line - 1][:column - 1] if line <= len(lines) else ""])
    before = re.sub(r"\w+$", "", before)       # the word being typed: the client filters by it
    return [types.CompletionItem(label=label, kind=_KINDS[kind], detail=kind)
            for label, kind in completions(spec, before)]


@server.feature(types.TEXT_DOCUMENT_FORMATTING)
def formatting(ls: LanguageServer, params: types.DocumentFormattingParams) -> list[types.TextEdit]:
    """`pfc fmt`'s text as one edit; none when the text is canonical or does not parse."""
    a = analysis(ls, params.text_document.uri)
    spec_file, _, comments = parse_text(a.text, a.path)
    if spec_file is None:
        return []
    canonical = print_spec(spec_file, comments, normalise(a.text))
    if canonical == a.text:
        return []
    whole = Lines(a.text, ls.workspace.position_encoding)
    # the end of the editor's own text: CRLF line ends count as one line end each, as in Lines
    return [types.TextEdit(range=types.Range(start=types.Position(line=0, character=0), end=whole.end()),
                           new_text=canonical)]


_SYMBOL_KINDS = {m.Const: types.SymbolKind.Constant, m.Robot: types.SymbolKind.Class,
                 m.Sensor: types.SymbolKind.Variable, m.Group: types.SymbolKind.Array,
                 m.Module: types.SymbolKind.Module, m.Mode: types.SymbolKind.Namespace,
                 m.Mission: types.SymbolKind.Object, m.Table: types.SymbolKind.Struct}


@server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
def document_symbols(ls: LanguageServer, params: types.DocumentSymbolParams) -> list[types.DocumentSymbol]:
    """The outline: robot (its commands), sensors, groups, modules (their states), modes,
    mission and table, in source order."""
    a = analysis(ls, params.text_document.uri)
    root = a.root
    if root is None:
        return []
    lines = _lines(ls, a, a.path)
    # each declaration's name token, found by its place: the first declaring name in the span
    declared = [n for n in a.names if n.path == a.path and n.declaration]

    def symbol(item, kind, name: str | None, children=()) -> types.DocumentSymbol:
        """`name` None: a declaration without one (`mission`, `table`), shown by its keyword."""
        s = item.span
        token = next((n for n in declared if n.key[-1] == name and (s.line, s.column) <= (n.line, n.column)
                      and n.line <= s.end_line), None) if name else None
        pick = lines.range(token.line, token.column, token.line, token.end_column) if token else \
            lines.range(s.line, s.column, s.line, s.column + len(type(item).__name__))
        return types.DocumentSymbol(name=name or type(item).__name__.lower(), kind=kind, range=lines.span_range(s),
                                    selection_range=pick, children=list(children))

    out = []
    for item in root.items:
        kind = _SYMBOL_KINDS.get(type(item))
        if kind is None or item.span is None:
            continue
        children = []
        if isinstance(item, m.Module) and not item.stateless:
            children = [symbol(s, types.SymbolKind.EnumMember, s.name) for s in item.states]
        elif isinstance(item, m.Robot):
            children = [symbol(c, types.SymbolKind.Method, c.name) for c in item.commands]
        out.append(symbol(item, kind, getattr(item, "name", None), children))
    return out


def serve():
    """Serve one client on stdin and stdout until it exits."""
    server.start_io()
