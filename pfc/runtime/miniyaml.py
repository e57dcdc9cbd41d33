"""The YAML subset of hardware profiles and missions, for a robot that has no PyYAML.

Block mappings by indentation, flow mappings `{a: 1, b: [2, 3]}` and flow lists, `- item`
block lists whose items are scalars or flow collections, plain and quoted scalars, `#`
comments. In a block, a plain scalar runs to the end of its line (`a: x, y]` is "x, y]"), and
nothing may follow a flow collection or a quoted scalar. Plain scalars resolve as YAML 1.1 and
PyYAML resolve them (`017` is 15, `1e3` a string, `yes` true), anything else is a string. Where
PyYAML is installed the run loop uses it instead; the tests check that both read pfc's files
the same.
"""

from __future__ import annotations

import re

# YAML 1.1's plain scalars, as PyYAML resolves them (yaml/resolver.py), so that the robot
# reads `017`, `0x1f`, `1_000`, `1:30`, `1e3` and `yes` exactly as pfc and PyYAML do
_INT = re.compile(r"""^(?:[-+]?0b[0-1_]+|[-+]?0[0-7_]+|[-+]?(?:0|[1-9][0-9_]*)|[-+]?0x[0-9a-fA-F_]+
                    |[-+]?[1-9][0-9_]*(?::[0-5]?[0-9])+)$""", re.X)
_FLOAT = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+][0-9]+)?|\.[0-9_]+(?:[eE][-+][0-9]+)?
                    |[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+\.[0-9_]*|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""", re.X)
_WORDS = {**dict.fromkeys(["yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"], True),
          **dict.fromkeys(["no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"], False),
          **dict.fromkeys(["null", "Null", "NULL", "~", ""], None)}


class YamlSubsetError(ValueError):
    pass


def _scalar(text: str):
    text = text.strip()
    if text[:1] in ("'", '"'):
        if len(text) < 2 or text[-1] != text[0]:
            raise YamlSubsetError(f"unclosed `{text[0]}` in {text!r}")
        return text[1:-1]
    if text in _WORDS:
        return _WORDS[text]
    if _INT.match(text):
        return _sexagesimal(text, int) if ":" in text else _integer(text)
    if _FLOAT.match(text):
        return _float(text)
    return text


def _sign(text: str):
    text = text.replace("_", "")
    return (-1, text[1:]) if text[0] == "-" else (1, text[1:] if text[0] == "+" else text)


def _integer(text: str) -> int:
    sign, digits = _sign(text)
    if digits == "0":
        return 0
    if digits.startswith("0b"):
        return sign * int(digits[2:], 2)
    if digits.startswith("0x"):
        return sign * int(digits[2:], 16)
    if digits.startswith("0"):
        return sign * int(digits, 8)
    return sign * int(digits)


def _float(text: str) -> float:
    sign, digits = _sign(text)
    if digits.lower() == ".inf":
        return sign * float("inf")
    if digits.lower() == ".nan":
        return float("nan")
    return _sexagesimal(text, float) if ":" in digits else sign * float(digits)


def _sexagesimal(text: str, kind):
    sign, digits = _sign(text)
    value = 0
    for part in digits.split(":"):
        value = value * 60 + kind(part)
    return sign * value


def _strip_comment(line: str) -> str:
    quote = None
    for i, ch in enumerate(line):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1] in " \t"):
            return line[:i].rstrip()
    return line.rstrip()


def _flow(text: str, pos: int = 0):
    """Parse a flow value starting at text[pos]; returns (value, next position)."""
    while pos < len(text) and text[pos] == " ":
        pos += 1
    if pos < len(text) and text[pos] in "[{":
        opening = text[pos]
        closing = "]" if opening == "[" else "}"
        items, pos = ([] if closing == "]" else {}), pos + 1
        while True:
            while pos < len(text) and text[pos] in " ,":
                pos += 1
            if pos >= len(text):
                raise YamlSubsetError(f"unclosed `{opening}` in {text!r}")
            if text[pos] == closing:
                return items, pos + 1
            if closing == "]":
                value, pos = _flow(text, pos)
                items.append(value)
            else:
                end = pos
                while end < len(text) and text[end] not in ":,}":
                    end += 1
                key = _scalar(text[pos:end])
                if text[end:end + 1] == ":":
                    items[key], pos = _flow(text, end + 1)
                else:                   # `{a, b: 1}`: a key alone has no value
                    items[key], pos = None, end
    end = pos
    quote = text[pos] if pos < len(text) and text[pos] in "\"'" else None
    if quote:
        end = text.find(quote, pos + 1) + 1
        if not end:
            raise YamlSubsetError(f"unclosed `{quote}` in {text!r}")
    else:
        while end < len(text) and text[end] not in ",]}":
            end += 1
    return _scalar(text[pos:end]), end


def loads(text: str):
    lines = []
    for number, raw in enumerate(text.splitlines(), 1):
        line = _strip_comment(raw)
        if line.strip():
            lines.append((len(line) - len(line.lstrip(" ")), line.strip(), number))
    value, rest = _block(lines, 0, 0)
    if rest != len(lines):
        raise YamlSubsetError(f"line {lines[rest][2]}: unexpected indentation")
    return value


def _value(text: str, number: int):
    """The value after `key:` or `- ` on line `number`, its errors naming the line: a flow
    collection or a quoted scalar, nothing after it, or else a plain scalar to the line's end
    (in a block, `,` and brackets are part of it: `a: x, y]` is "x, y]")."""
    try:
        if text[0] not in "[{\"'":
            return _scalar(text)
        value, end = _flow(text)
        if text[end:].strip():
            raise YamlSubsetError(f"unexpected `{text[end:].strip()}` after {text[:end]!r}")
        return value
    except YamlSubsetError as e:
        raise YamlSubsetError(f"line {number}: {e}") from None


def _block(lines, i, indent):
    if i >= len(lines):
        return None, i
    if lines[i][1].startswith("- "):
        out = []
        while i < len(lines) and lines[i][0] == indent and lines[i][1].startswith("- "):
            out.append(_value(lines[i][1][2:], lines[i][2]))
            i += 1
        return out, i
    if lines[i][1][0] in "[{":
        return _value(lines[i][1], lines[i][2]), i + 1
    out = {}
    while i < len(lines) and lines[i][0] == indent:
        col, text, number = lines[i]
        if ":" not in text:
            raise YamlSubsetError(f"line {number}: expected `key: value`")
        key, _, rest = text.partition(":")
        key = _value(key, number) if key.lstrip()[:1] in ("'", '"') else _scalar(key)
        i += 1
        if rest.strip():
            out[key] = _value(rest.strip(), number)
        elif i < len(lines) and (lines[i][0] > indent or
                                 (lines[i][0] == indent and lines[i][1].startswith("- "))):
            # a nested block, or a list at the key's own indentation (as PyYAML writes them)
            out[key], i = _block(lines, i, lines[i][0])
        else:
            out[key] = None
    return out, i
