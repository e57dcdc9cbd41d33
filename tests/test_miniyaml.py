"""The robot's YAML subset reader reads pfc's profiles, missions and worlds as PyYAML does."""

import pytest
import yaml
from hypothesis import given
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
