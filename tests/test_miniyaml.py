"""The robot's YAML subset reader reads pfc's profiles, missions and worlds as PyYAML does."""

import math
import re

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from pfc.runtime.miniyaml import YamlSubsetError, loads

from conftest import ROOT

FILES = sorted((ROOT / "specs" / "hardware").glob("*.yaml")) + sorted((ROOT / "specs" / "worlds").glob("*.yaml"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_reads_the_bundled_files_like_pyyaml(path):
    text = path.read_text()
    assert loads(text) == yaml.safe_load(text)


def test_a_flow_mapping_key_alone_has_no_value():
    text = "a: {b: 1, c, d: [2]}\nb: {e}\n"
    assert loads(text) == yaml.safe_load(text) == {"a": {"b": 1, "c": None, "d": [2]}, "b": {"e": None}}


@pytest.mark.parametrize("text", ["a:\n- 1\n- 2\n", "- 1\n- [2, 3]\n", "a:\n  b:\n  - x\n", "a:\n  - 1\nb: 2\n",
                                  "a:\n  [1, 2]\nb:\n  {c: 1}\n",         # a flow collection as a nested block
                                  "a:\n" + " " * 300 + "b: 1\n" + " " * 300 + "c: [2]\n",     # deeper than 256
                                  "a:\n" + " " * 300 + "k:\n" + (" " * 300 + "- 1\n") * 2])
def test_a_block_list_at_the_end_of_the_document_or_of_its_block(text):
    assert loads(text) == yaml.safe_load(text)


def test_a_compact_json_mission():
    """JSON is YAML: a mission written by a JSON encoder without spaces reads the same."""
    import json
    text = json.dumps({"route": [1, 2, 3], "bearings": {"1-2": 0, "2-3": 90.5}}, separators=(",", ":"))
    assert loads(text) == yaml.safe_load(text) == json.loads(text)


def test_a_document_of_300_lines():
    text = "".join(f"k{i}: {i}\n" for i in range(300))
    assert loads(text) == yaml.safe_load(text)


def test_a_key_with_nothing_after_it_is_null_unless_a_block_follows():
    text = "a:\nb: 1\nc:\n  d: 2\ne:\n- 3\nf:\n"
    assert loads(text) == yaml.safe_load(text) == {"a": None, "b": 1, "c": {"d": 2}, "e": [3], "f": None}
    text = "a:\n  b:\nc: 1\n"              # an empty key, then a line less indented
    assert loads(text) == yaml.safe_load(text) == {"a": {"b": None}, "c": 1}


@pytest.mark.parametrize("text, said", [
    ("a:\n  b:\n- 1\n", "line 3: expected `key: value`"),          # a list left of its key is not that key's
    ("a: 1\n# note\n  b: 2\n", "line 3: unexpected indentation"),   # indented where nothing opened a block
])
def test_a_line_out_of_its_block_is_refused_naming_it(text, said):
    with pytest.raises(yaml.YAMLError):
        yaml.safe_load(text)
    with pytest.raises(YamlSubsetError, match=f"^{re.escape(said)}$"):
        loads(text)


def test_a_mission_file():
    text = 'route: [1, 2, 3]   # ids\nbearings: {"1-2": 0, "2-3": 90.5}\n'
    assert loads(text) == yaml.safe_load(text) == {"route": [1, 2, 3], "bearings": {"1-2": 0, "2-3": 90.5}}


keys = st.from_regex(r"[a-z][a-z_]{0,6}", fullmatch=True).filter(lambda k: k not in ("true", "false", "null", "yes", "no", "on", "off", "y", "n"))
# strings PyYAML writes quoted (they would read as another type, or hold `, `, `: `, ` #`, a
# bracket) or plain with a `#` no space precedes: the reader's quoted and comment paths
awkward = st.one_of(st.sampled_from(["yes", "No", "017", "1:30", "1e3", "null", "", "-", " lead", "1-2"]),
                    st.from_regex(r"[a-z]{1,3}(#|# | #|, |: |\[|\]|\{|\}|,)[a-z]{0,3}", fullmatch=True))
scalars = st.one_of(st.integers(-10 ** 6, 10 ** 6), st.booleans(), keys, awkward,
                    st.floats(-1e6, 1e6, allow_nan=False).map(lambda f: round(f, 3)))
flow = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                     st.dictionaries(keys, inner, max_size=3)), max_leaves=6)
# the subset: block mappings of mappings, whose leaves are scalars, lists or flow collections
# non-empty lists drawn apart: hypothesis favours the empty one, which PyYAML writes `[]`, and
# then hardly a document held a block list (1 in 100; the ones at a document's end are tested
# by hand below). A new empty list each time: one shared list would be written as an alias.
documents = st.recursive(st.dictionaries(keys, st.one_of(scalars, st.lists(scalars, min_size=1, max_size=4),
                                                         st.builds(list)), max_size=4),
                         lambda inner: st.dictionaries(keys, st.one_of(inner, scalars), min_size=1, max_size=3),
                         max_leaves=6)


@given(documents, st.booleans())
def test_pyyaml_output_round_trips(doc, flow_style):
    text = yaml.safe_dump(doc, default_flow_style=None if flow_style else False, sort_keys=False)
    assert loads(text) == doc


@given(st.dictionaries(keys, flow, min_size=1, max_size=4))
def test_flow_documents_round_trip(doc):
    text = yaml.safe_dump(doc, default_flow_style=True, sort_keys=False, width=10 ** 6)
    assert loads(text) == doc


comment = st.from_regex(r"[ -~]{0,12}", fullmatch=True)


@given(documents, st.data())
def test_comments_where_yaml_allows_them(doc, data):
    """A `#` after a space, or at a line's start, begins a comment, whatever its column."""
    lines = []
    for line in yaml.safe_dump(doc, default_flow_style=None, sort_keys=False).splitlines():
        if data.draw(st.booleans()):
            lines.append(" " * data.draw(st.integers(0, 5)) + "#" + data.draw(comment))
        if data.draw(st.booleans()):
            line += " " * data.draw(st.integers(1, 4)) + "#" + data.draw(comment)
        lines.append(line)
    text = "\n".join(lines) + "\n"
    assert loads(text) == yaml.safe_load(text) == doc


@pytest.mark.parametrize("text, said", [
    ("a: [1, 2", "unclosed `[`"), ("a: {b: 1", "unclosed `{`"), ("a: [1, {b: [2]", "unclosed `{`"),
    ("- [x, y", "unclosed `[`"), ("a: 'x", "unclosed `'`"), ('a: [1, "x]', 'unclosed `"`'),
    ("'a\": 1", "unclosed `'`"), ("a: {'b: 1}", "unclosed `'`"), ("a: {'b\": 1}", "unclosed `'`"),
    ("a: {\"b': 1}", 'unclosed `"`'), ("a: [" + "1, " * 100, "unclosed `[`"),    # past 256 characters
    ("a: {b:", "unclosed `{`"), ("a: {': 1}", "unclosed `'`"), ("a: {" + "k" * 300, "unclosed `{`"),
    ("a: [1, 2] 3", "unexpected `3` after '[1, 2]'"), ("a: 'x' y", "unexpected `y` after \"'x'\"")])
def test_a_broken_value_is_refused_naming_its_line(text, said):
    with pytest.raises(yaml.YAMLError):
        yaml.safe_load(text)
    with pytest.raises(YamlSubsetError) as e:
        loads("# first\n" + text)
    assert str(e.value).startswith(f"line 2: {said}"), e.value


TRICKY = ["017", "0x1f", "-0x1F", "1_000", "1:30", "190:20:30", "1:30.5", "1e3", "1.5e+3", "1.5e3", ".inf", "-.inf",
          "+.inf", ".nan", "+5", "-0", "0", "00", "08", "0b101", "0o17", "1.", ".5", "-1_0.5", "3.14_15", "yes", "No",
          "off", "ON", "True", "null", "~", "abc", "9" * 30]


def _same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b and type(a) is type(b)


@settings(max_examples=400, deadline=None)
@given(st.one_of(st.sampled_from(TRICKY), st.from_regex(r"\A[-+]?[0-9_]{0,4}[.:]?[0-9_:]{0,4}([eE][-+]?[0-9]{1,2})?\Z"),
                 st.from_regex(r"\A[-+]?0[bxo]?[0-9a-fA-F_]{1,5}\Z")))
def test_plain_scalars_resolve_as_pyyaml_resolves_them(text):
    """Found in review: the robot read `017` as 17 where pfc (PyYAML) validated 15."""
    from pfc.runtime.miniyaml import _scalar
    tag = yaml.resolver.Resolver().resolve(yaml.ScalarNode, text, (True, False))     # as PyYAML reads a plain scalar

    def outcome(read):
        try:
            return read()
        except ValueError:            # `0b_`: both refuse it
            return ValueError
    assert _same(outcome(lambda: _scalar(text)),
                 outcome(lambda: yaml.SafeLoader("").construct_object(yaml.ScalarNode(tag, text)))), text
