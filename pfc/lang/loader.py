"""Read a spec file and its imports into one `Spec`.

Imports are resolved relative to the importing file, depth-first, each file once;
a cycle or a missing file is a diagnostic at the `import` line. Declarations
from all files are merged; a name declared twice is an error naming both places.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

from .. import model as m
from ..diagnostics import ERROR, Diagnostic, printable, read_text
from .parser import normalise, parse_text


@dataclass
class Loaded:
    spec: m.Spec | None
    diagnostics: list[Diagnostic]
    sources: dict[str, str] = field(default_factory=dict)
    comments: dict[str, list] = field(default_factory=dict)
    files: list[m.SpecFile] = field(default_factory=list)      # each file's own syntax, as parsed


def load(path: str, text: str | None = None, sources: dict[str, str] | None = None, cached: bool = False) -> Loaded:
    """`text`, when given, is the root file's content in place of what is on disk: an editor's
    unsaved buffer (pfc lsp). Its imports are read from disk, relative to `path`, except those
    `sources` holds (path -> text, as `Loaded.sources` gives them): a spec sent to another
    machine (pfc tune, pfc compare --scheduler) is loaded from `sources` alone. `cached`: each
    file's parse is kept between commands (pfc.cache), for the command line's repeated runs."""
    sources = sources or {}
    loaded = Loaded(None, [])
    files = loaded.files
    # depth first, each file before its imports, in their order; a stack, not recursion, so
    # that a chain of a thousand imports is read like any other
    todo: list[tuple[str, tuple[str, ...], m.Span | None]] = [(path, (), None)]
    while todo:
        file, chain, at = todo.pop()
        spec_file = _load_file(file, loaded, files, chain, at, text if at is None and text is not None
                               else sources.get(file), cached)
        if spec_file is not None:
            base, chain = os.path.dirname(file), chain + (os.path.normpath(file),)
            imports = [item for item in spec_file.items if isinstance(item, m.Import)]
            todo.extend((os.path.join(base, item.path), chain, item.span) for item in reversed(imports))
    if not files or any(d.is_error for d in loaded.diagnostics):
        return loaded
    loaded.spec = _merge(files, loaded.diagnostics)
    return loaded


def _load_file(path: str, loaded: Loaded, files: list[m.SpecFile], chain: tuple[str, ...],
               at: m.Span | None, text: str | None = None, cached: bool = False) -> m.SpecFile | None:
    """Read and parse one file into `files`; None when it is not read (a cycle, read before, or
    broken)."""
    key = os.path.normpath(path)
    if key in chain:
        cycle = " -> ".join(chain[chain.index(key):] + (key,))
        loaded.diagnostics.append(Diagnostic(ERROR, f"import cycle: {cycle}", at, code="E0003"))
        return None
    if any(os.path.normpath(f.path) == key for f in files):
        return None                               # imported twice: once is enough
    text, problem = (text, None) if text is not None else read_text(path, "spec")
    if problem is not None:
        if at is not None:                        # say where it was imported from
            problem = Diagnostic(ERROR, f"cannot import {printable(path)}: {problem.message.split(': ', 1)[-1]}", at,
                                 code=problem.code)
        loaded.diagnostics.append(problem)
        return None
    loaded.sources[path] = normalise(text)     # what the columns of diagnostics count in
    spec_file, diagnostics, comments = _parsed(text, path) if cached else parse_text(text, path)
    loaded.diagnostics.extend(diagnostics)
    loaded.comments[path] = comments
    if spec_file is not None:
        files.append(spec_file)
    return spec_file


def _parsed(text: str, path: str):
    """parse_text's answer, kept between commands for the same path and text and the same pfc."""
    from .. import cache
    return cache.kept({path: text}, lambda: parse_text(text, path), "parse")


_SINGLE = {m.Robot: "robot", m.Arbiter: "arbiter", m.Subsumption: "subsumption",
           m.Table: "table", m.Mission: "mission"}


def _merge(files: list[m.SpecFile], diagnostics: list[Diagnostic]) -> m.Spec:
    single: dict[type, object] = {}
    named: dict[str, object] = {}
    lists: dict[type, list] = {t: [] for t in (m.Const, m.Sensor, m.Group, m.Module, m.Mode)}
    properties: list = []
    for f in files:
        for item in f.items:
            kind = type(item)
            if kind in _SINGLE:
                if kind in single:
                    diagnostics.append(_twice(f"a `{_SINGLE[kind]}` declaration", item, single[kind]))
                else:
                    single[kind] = item
            elif kind in lists:
                # sensors, groups and constants share one namespace (they appear in
                # the same positions); modules and modes each have their own.
                space = "module" if kind is m.Module else "mode" if kind is m.Mode else "value"
                key = f"{space}:{item.name}"
                if key in named:
                    diagnostics.append(_twice(f"`{item.name}`", item, named[key]))
                else:
                    named[key] = item
                    lists[kind].append(item)
            elif isinstance(item, (m.NeverSelects, m.SelectsOnlyWhen)):
                properties.append(item)
    return m.Spec(
        path=files[0].path, files=tuple(files), consts=tuple(lists[m.Const]),
        robot=single.get(m.Robot), sensors=tuple(lists[m.Sensor]), groups=tuple(lists[m.Group]),
        modules=tuple(lists[m.Module]), modes=tuple(lists[m.Mode]), arbiter=single.get(m.Arbiter),
        subsumption=single.get(m.Subsumption), table=single.get(m.Table),
        mission=single.get(m.Mission), properties=tuple(properties),
    )


def _twice(what: str, item, first) -> Diagnostic:
    where = f"{first.span.path}:{first.span.line}" if first.span else "elsewhere"
    return Diagnostic(ERROR, f"{what} is declared twice", item.span, f"the first is at {where}", code="E0211")
