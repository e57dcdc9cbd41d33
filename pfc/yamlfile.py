"""YAML files pfc reads besides specs (worlds, hardware profiles), with positioned errors.

The YAML is composed into nodes rather than loaded into plain values, so every check can name
the file, the line and column, and the key path (`obstacles[2].box`).
"""

from __future__ import annotations

import math

import yaml

from .diagnostics import ERROR, WARNING, Diagnostic, did_you_mean, listing, read_text, shorten
from .model import Span


# The codes of the mistakes the typed getters find, whatever file they read (pfc/errors.yaml);
# the checks of each kind of file give their own, or none.
UNKNOWN_KEY, KEY_TWICE, MISSING_KEY = "Y0201", "Y0202", "Y0203"
WRONG_TYPE, OUT_OF_RANGE = "Y0301", "Y0302"


class YamlError(Exception):
    def __init__(self, diagnostics: list[Diagnostic]):
        super().__init__("; ".join(d.message for d in diagnostics))
        self.diagnostics = diagnostics


class Reader:
    def __init__(self, path: str):
        self.path = path
        self.out: list[Diagnostic] = []
        self.warnings: list[Diagnostic] = []

    def span(self, node) -> Span:
        mark = node.start_mark
        end = node.end_mark if node.end_mark.line == mark.line else None
        return Span(self.path, mark.line + 1, mark.column + 1, mark.line + 1,
                    (end.column + 1) if end else mark.column + 2)

    def error(self, node, where: str, message: str, hint: str | None = None, code: str | None = None):
        self.out.append(Diagnostic(ERROR, f"{where}: {message}" if where else message, self.span(node), hint,
                                   code=code))

    def warn(self, node, where: str, message: str, hint: str | None = None, code: str | None = None):
        self.warnings.append(Diagnostic(WARNING, f"{where}: {message}" if where else message, self.span(node), hint,
                                        code=code))

    # ------------------------------------------------------------ typed getters
    def mapping(self, node, where, keys: dict[str, bool]) -> dict | None:
        """{key: value node} of a mapping, reporting unknown and missing keys (keys: name → required)."""
        if not isinstance(node, yaml.MappingNode):
            self.error(node, where, "expected a mapping of keys to values", code=WRONG_TYPE)
            return None
        found = {}
        for k, v in node.value:
            name = k.value if isinstance(k, yaml.ScalarNode) else None
            if name not in keys:
                self.error(k, where, f"unknown key `{name}`", did_you_mean(str(name), keys) or
                           f"the keys here are {listing(keys)}", UNKNOWN_KEY)
            elif name in found:
                self.error(k, where, f"`{name}` is given twice", code=KEY_TWICE)
            else:
                found[name] = v
        for name, required in keys.items():
            if required and name not in found:
                self.error(node, where, f"missing key `{name}`", code=MISSING_KEY)
        return found

    def text(self, node, where, expected: str, strings_only: bool = False) -> str | None:
        """A scalar's text, not blank (with strings_only, a YAML string: `5` is not), or the
        error `expected`."""
        if isinstance(node, yaml.ScalarNode) and str(node.value).strip() and \
                (not strings_only or node.tag == "tag:yaml.org,2002:str"):
            return str(node.value)
        self.error(node, where, expected, code=WRONG_TYPE)
        return None

    def number(self, node, where, positive=False) -> float | None:
        if not isinstance(node, yaml.ScalarNode) or node.tag not in (
                "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"):
            self.error(node, where, f"expected a number, not `{getattr(node, 'value', '...')}`"
                       if isinstance(node, yaml.ScalarNode) else "expected a number", code=WRONG_TYPE)
            return None
        value = _construct(node)
        if value is None:
            self.error(node, where, f"expected a number, not `{shorten(node.value)}`", code=WRONG_TYPE)
            return None
        value = float(value)
        if not math.isfinite(value):
            self.error(node, where, f"`{shorten(node.value)}` is not a finite number", code=OUT_OF_RANGE)
            return None
        if positive and value <= 0:
            self.error(node, where, f"must be positive, not {shorten(node.value)}", code=OUT_OF_RANGE)
            return None
        return value

    def integer(self, node, where) -> int | None:
        value = _construct(node) if isinstance(node, yaml.ScalarNode) and node.tag == "tag:yaml.org,2002:int" else None
        if value is None:
            self.error(node, where, f"expected a whole number, not `{shorten(getattr(node, 'value', '...'))}`",
                       code=WRONG_TYPE)
        return value

    def sequence(self, node, where, min_len=0) -> list | None:
        if not isinstance(node, yaml.SequenceNode):
            self.error(node, where, "expected a list", code=WRONG_TYPE)
            return None
        if len(node.value) < min_len:
            self.error(node, where, f"expected at least {min_len} entries, not {len(node.value)}", code=OUT_OF_RANGE)
            return None
        return node.value

    def point(self, node, where) -> tuple[float, float] | None:
        items = self.sequence(node, where)
        if items is None:
            return None
        if len(items) != 2:
            self.error(node, where, f"a point is [x, y], not {len(items)} numbers", code=WRONG_TYPE)
            return None
        x, y = (self.number(v, where) for v in items)
        return None if x is None or y is None else (x, y)



MAX_DIGITS = 100       # longer numbers are rejected before Python is asked to convert them


def _construct(node) -> int | float | None:
    """A number scalar's value, in any form YAML allows (0x1f, 1_000, 1:30, .inf), or None."""
    if len(node.value) > MAX_DIGITS:
        return None
    try:
        value = yaml.SafeLoader("").construct_object(node)
    except (ValueError, TypeError, yaml.YAMLError):
        return None
    return value if isinstance(value, (int, float)) and not isinstance(value, bool) else None


class _NoAliases(yaml.SafeLoader):
    """Refuses `*alias`: pfc's files never need one, the robot's reader has none, and a few
    lines of nested aliases can stand for millions of points."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, f"an alias (*{event.anchor}) is not allowed here; "
                                              "write the value out", event.start_mark)
        return super().compose_node(parent, index)


def compose(path: str, text: str | None, what: str):
    """The root node of a YAML file; raises YamlError for an unreadable, broken or empty file."""
    if text is None:
        text, problem = read_text(path, what)
        if problem is not None:
            raise YamlError([problem])
    try:
        root = yaml.compose(text, Loader=_NoAliases)
    except RecursionError:
        raise YamlError([Diagnostic(ERROR, "nested too deeply to read", Span(path, 1, 1, 1, 2),
                                    f"a {what} file needs only a few levels", code="Y0101")]) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None) or getattr(e, "context_mark", None)
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        raise YamlError([Diagnostic(ERROR, f"not valid YAML: {getattr(e, 'problem', None) or e}",
                                    Span(path, line, col, line, col + 1), code="Y0101")]) from None
    if root is None:
        raise YamlError([Diagnostic(ERROR, f"the {what} file is empty", Span(path, 1, 1, 1, 2), code="Y0102")])
    return root
