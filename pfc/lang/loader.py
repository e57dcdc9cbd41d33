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


def load(path: str) -> Loaded:
    loaded = Loaded(None, [])
    files: list[m.SpecFile] = []
    _load_file(path, loaded, files, stack=[])
    if not files or any(d.is_error for d in loaded.diagnostics):
        return loaded
    loaded.spec = _merge(files, loaded.diagnostics)
    return loaded


def _load_file(path: str, loaded: Loaded, files: list[m.SpecFile], stack: list[str],
               at: m.Span | None = None) -> None:
    key = os.path.normpath(path)
    if key in stack:
        cycle = " -> ".join(stack[stack.index(key):] + [key])
        loaded.diagnostics.append(Diagnostic(ERROR, f"import cycle: {cycle}", at))
        return
    if any(os.path.normpath(f.path) == key for f in files):
        return                                    # imported twice: once is enough
    text, problem = read_text(path, "spec")
    if problem is not None:
        if at is not None:                        # say where it was imported from
            problem = Diagnostic(ERROR, f"cannot import {printable(path)}: {problem.message.split(': ', 1)[-1]}", at)
        loaded.diagnostics.append(problem)
        return
    loaded.sources[path] = normalise(text)     # what the columns of diagnostics count in
    spec_file, diagnostics, comments = parse_text(text, path)
    loaded.diagnostics.extend(diagnostics)
    loaded.comments[path] = comments
    if spec_file is None:
        return
    files.append(spec_file)
    base = os.path.dirname(path)
    for item in spec_file.items:
        if isinstance(item, m.Import):
            _load_file(os.path.join(base, item.path), loaded, files, stack + [key], item.span)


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
    return Diagnostic(ERROR, f"{what} is declared twice", item.span, f"the first is at {where}")
