"""The robot's YAML subset reader reads pfc's profiles, missions and worlds as PyYAML does."""

import math

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from pfc.runtime.miniyaml import loads

from conftest import ROOT

FILES = sorted((ROOT / "specs" / "hardware").glob("*.yaml")) + sorted((ROOT / "specs" / "worlds").glob("*.yaml"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_reads_the_bundled_files_like_pyyaml(path):
    text = path.read_text()
    assert loads(text) == yaml.safe_load(text)


def test_a_mission_file():
    text = 'route: [1, 2, 3]   # ids\nbearings: {"1-2": 0, "2-3": 90.5}\n'
    assert loads(text) == yaml.safe_load(text) == {"route": [1, 2, 3], "bearings": {"1-2": 0, "2-3": 90.5}}


keys = st.from_regex(r"[a-z][a-z_]{0,6}", fullmatch=True).filter(lambda k: k not in ("true", "false", "null", "yes", "no", "on", "off", "y", "n"))
scalars = st.one_of(st.integers(-10 ** 6, 10 ** 6), st.booleans(), keys,
                    st.floats(-1e6, 1e6, allow_nan=False).map(lambda f: round(f, 3)))
flow = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                     st.dictionaries(keys, inner, max_size=3)), max_leaves=6)
# the subset: block mappings of mappings, whose leaves are scalars, lists or flow collections
documents = st.recursive(st.dictionaries(keys, st.one_of(scalars, st.lists(scalars, max_size=4)), max_size=4),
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
