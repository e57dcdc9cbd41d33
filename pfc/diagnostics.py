"""One diagnostic type for every file pfc reads: specs, worlds, hardware profiles.

A diagnostic renders like a compiler's: `file:line:col: error[E0203]: message`, the
source line, a caret under the column (a tilde run under the rest of the span),
and a hint where one helps. The code names the kind of mistake; `pfc explain CODE`
(pfc/errors.yaml) says more. On a terminal the severity, caret and hint are coloured.
"""

from __future__ import annotations

import difflib
import errno
import functools
import os
import sys
from dataclasses import dataclass
from typing import Iterable

from .model import Span
from .runtime.drivers import MAX_TEXT, NotAFile, read_file

ERROR = "error"
WARNING = "warning"


@dataclass(frozen=True)
class Diagnostic:
    severity: str
    message: str
    span: Span | None
    hint: str | None = None
    notes: tuple[str, ...] = ()   # further lines, e.g. a counterexample
    code: str | None = None       # the kind of mistake, e.g. E0203: see pfc/errors.yaml

    @property
    def is_error(self) -> bool:
        return self.severity == ERROR

    def sort_key(self):
        s = self.span
        return (s.path, s.line, s.column) if s else ("", 0, 0)

    def render(self, source: str | None = None, color: bool = False) -> str:
        return self.render_lines(source.splitlines() if source is not None else [], color)

    def render_lines(self, lines: list[str], color: bool = False) -> str:
        """As render(), from the source already split: render_all splits each file once."""
        paint = _paint if color else _plain
        style = _SEVERITY_STYLE.get(self.severity, BOLD)
        label = paint(style, self.severity + (f"[{self.code}]" if self.code else ""))
        hint = f"  {paint(HINT_STYLE, 'hint:')} {self.hint}" if self.hint else None
        if self.span is None:
            head = f"pfc: {label}: {self.message}"
            return head + (f"\n{hint}" if hint else "")
        s = self.span
        out = [f"{paint(BOLD, f'{s.path}:{s.line}:{s.column}:')} {label}: {self.message}"]
        if 1 <= s.line <= len(lines):
            text = lines[s.line - 1].replace("\t", " ")
            if len(text) > 200:      # a huge line: show the part around the column
                start = max(0, s.column - 80)
                text, col = text[start:start + 160], s.column - start
            else:
                col = s.column
            width = (s.end_column - s.column) if s.end_line == s.line else 1
            width = max(1, min(width, len(text) - col + 2))
            out.append(f"  {text}")
            out.append("  " + " " * (col - 1) + paint(style, "^" + "~" * (width - 1)))
        if hint:
            out.append(hint)
        out.extend(f"  note: {n}" for n in self.notes)
        return "\n".join(out)


# ANSI styles (SGR parameters): the severity's colour also marks the caret
BOLD, RED, YELLOW, CYAN = "1", "1;31", "1;33", "1;36"
_SEVERITY_STYLE = {ERROR: RED, WARNING: YELLOW}
HINT_STYLE = CYAN


def _paint(style: str, text: str) -> str:
    return f"\x1b[{style}m{text}\x1b[0m"


def _plain(style: str, text: str) -> str:
    return text


def use_color(stream=None, environ=None) -> bool:
    """Whether diagnostics written to `stream` (stderr) get colour: only on a terminal, never
    with NO_COLOR set to anything (https://no-color.org) or TERM=dumb."""
    stream = sys.stderr if stream is None else stream
    environ = os.environ if environ is None else environ
    if environ.get("NO_COLOR") or environ.get("TERM") == "dumb":
        return False
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty())


def sources_of(diagnostics) -> dict:
    """{path: text} of every file the diagnostics point into (a world and its mission file, a
    scenario file and the worlds it runs), for render_all; bytes that are not UTF-8 are shown
    replaced, and a file that can no longer be read shows no lines."""
    out = {}
    for d in diagnostics:
        if d.span is not None and d.span.path not in out:
            try:
                out[d.span.path] = read_file(d.span.path).decode("utf-8", "replace")
            except OSError:
                out[d.span.path] = ""
    return out


def did_you_mean(name: str, candidates: Iterable[str]) -> str | None:
    """A hint naming the closest candidate, if one is close enough to be a typo.

    A small pool is judged by difflib (it catches transposed and doubled letters); a large one
    (thousands of states, each misspelt: one hint per error) by an index built once per pool,
    so that N errors cost N lookups, not N scans of N names."""
    pool = frozenset(candidates)
    if len(pool) <= DIFFLIB_POOL:
        ordered = sorted(pool)
        close = difflib.get_close_matches(name, [c for c in ordered if len(c) <= LONG_NAME], n=1, cutoff=0.6) \
            if len(name) <= LONG_NAME else []
        if not close:     # short names: one wrong, missing or extra character still counts
            close = [c for c in ordered if c.lower() == name.lower() or _one_edit(name, c)][:1]
    else:
        close = _close_in_index(name, _index(pool))
    return f"did you mean `{shorten(close[0], 60)}`?" if close else None


LONG_NAME = 100
DIFFLIB_POOL = 200


@functools.lru_cache(maxsize=16)
def _index(pool: frozenset) -> tuple[dict, dict, frozenset]:
    """For one pool: names by lower case; names by each one-character deletion of them."""
    lower: dict[str, str] = {}
    deletions: dict[str, list[str]] = {}
    for c in sorted(pool):
        lower.setdefault(c.lower(), c)
        if len(c) <= LONG_NAME:
            for k in range(len(c)):
                deletions.setdefault(c[:k] + c[k + 1:], []).append(c)
    return lower, deletions, pool


def _close_in_index(name: str, index) -> list[str]:
    """The first (in sorted order) name equal but for case, one edit, or two adjacent letters swapped."""
    lower, deletions, pool = index
    if name.lower() in lower:
        return [lower[name.lower()]]
    if len(name) > LONG_NAME:
        return []
    found = set(deletions.get(name, ()))                           # the candidate has one more character
    for k in range(len(name)):
        shorter = name[:k] + name[k + 1:]
        if shorter in pool:                                        # ... one fewer
            found.add(shorter)
        found.update(c for c in deletions.get(shorter, ()) if _one_edit(name, c))    # ... one other
        if k + 1 < len(name):
            swapped = name[:k] + name[k + 1] + name[k] + name[k + 2:]
            if swapped != name and swapped in pool:
                found.add(swapped)
    found.discard(name)
    return [min(found)] if found else []


def _one_edit(a: str, b: str) -> bool:
    """a and b differ by one substituted, missing or extra character."""
    if abs(len(a) - len(b)) > 1 or a == b:
        return False
    short, long_ = sorted((a, b), key=len)
    i = next((k for k, (x, y) in enumerate(zip(short, long_)) if x != y), len(short))
    return short[i + (len(a) == len(b)):] == long_[i + 1:]


def render_all(diagnostics: Iterable[Diagnostic], sources: dict[str, str], color: bool | None = None) -> str:
    """Every diagnostic in source order; coloured when `color`, by default when stderr,
    where pfc prints them, is a terminal that wants colour (use_color)."""
    color = use_color() if color is None else color
    ordered = sorted(diagnostics, key=Diagnostic.sort_key)
    split: dict[str, list[str]] = {}
    for d in ordered:
        if d.span and d.span.path not in split and sources.get(d.span.path) is not None:
            split[d.span.path] = sources[d.span.path].splitlines()
    return "\n".join(d.render_lines(split.get(d.span.path, []) if d.span else [], color) for d in ordered)


def position(text: str, offset: int) -> tuple[int, int]:
    """(line, column), both from 1, of a character offset in text."""
    return text.count("\n", 0, offset) + 1, offset - (text.rfind("\n", 0, offset) + 1) + 1


def shorten(text, width: int = 40) -> str:
    """A value quoted in a message, cut to `width` characters."""
    text = str(text)
    return text if len(text) <= width else text[:width - 3] + "..."


def listing(items, most: int = 12) -> str:
    """`a, b, c` for a hint, cut after `most` items: one hint per error must not repeat a
    thousand names (1,000 errors would print a million)."""
    items = [str(x) for x in items]
    shown = ", ".join(shorten(x, 40) for x in items[:most])
    return shown + (f" and {len(items) - most} more" if len(items) > most else "")


def printable(text: str) -> str:
    """Text fit for a terminal: control and other invisible characters shown as escapes."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def read_text(path: str, what: str, limit: int = MAX_TEXT) -> tuple[str | None, Diagnostic | None]:
    """A UTF-8 file's text, or a diagnostic saying why it cannot be read: a bad byte's
    position, no position when the file cannot be opened at all. Only a regular file of at
    most `limit` bytes is read (see read_file)."""
    try:
        data = read_file(path, limit)
    except FileNotFoundError:
        return None, Diagnostic(ERROR, f"{printable(path)}: no such file", None, code="E0001")
    except IsADirectoryError:
        return None, Diagnostic(ERROR, f"{printable(path)}: is a directory, not a {what} file", None, code="E0001")
    except NotAFile as e:
        more = f", the most pfc reads as a {what}" if e.errno == errno.EFBIG else ""
        return None, Diagnostic(ERROR, f"{printable(path)}: {e.strerror}{more}", None, code="E0001")
    except OSError as e:
        return None, Diagnostic(ERROR, f"{printable(path)}: cannot read: {e.strerror}", None, code="E0001")
    except ValueError:                 # open() refuses a NUL in the name
        return None, Diagnostic(ERROR, f"{printable(path)}: cannot read: the name holds a NUL byte", None, code="E0001")
    try:
        return data.decode("utf-8"), None
    except UnicodeDecodeError as e:
        before = data[:e.start].decode("utf-8", "replace")
        line, col = position(before, len(before))
        return None, Diagnostic(ERROR, f"the file is not UTF-8 text (byte 0x{data[e.start]:02x})",
                                Span(path, line, col, line, col + 1), f"save the {what} as UTF-8", code="E0002")


@functools.lru_cache(maxsize=1)
def explanations() -> dict:
    """pfc/errors.yaml, the one place each code's meaning is written: `prelude` (the spec the
    examples are checked on, by tests/test_explain.py) and `codes`."""
    import yaml
    from importlib import resources
    return yaml.safe_load(resources.files("pfc").joinpath("errors.yaml").read_text(encoding="utf-8"))


def explanation(code: str) -> str | None:
    """What `pfc explain CODE` prints, as `rustc --explain` does: the meaning, an example that
    gets the diagnostic, the example fixed. None for an unknown code."""
    entry = explanations()["codes"].get(code)
    if entry is None:
        return None
    kind = {"world": "world file", "hardware": "hardware profile", "scenario": "scenario file",
            "trace": "log"}.get(entry.get("kind"), "spec")
    parts = [f"{code}: {entry['title']}", entry["text"],
             f"For example, this {kind} gets {code}:", _indent(entry["error"]),
             "and this is it fixed:", _indent(entry["fix"])]
    if entry.get("note"):
        parts.append(entry["note"])
    return "\n\n".join(parts)


def _indent(text: str) -> str:
    return "\n".join("    " + printable(line) if line else "" for line in text.rstrip("\n").split("\n"))
