"""The canonical printer: parse → print → parse gives an equal model; `pfc fmt` is idempotent."""

import random
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pfc import model as m
from pfc.lang.parser import parse_text
from pfc.lang.printer import print_spec

from conftest import EXAMPLES

KEYWORDS = set(re.findall(r'"([a-z_]+)"', open(
    __import__("pfc.lang", fromlist=["x"]).__path__[0] + "/pf.lark").read()))

names = st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,6}", fullmatch=True).filter(lambda s: s not in KEYWORDS)
ints = st.integers(-1000, 1000)
nums = st.one_of(ints, names.map(m.ConstRef))
decimals = st.one_of(st.integers(-100_000, 100_000).map(lambda i: i / 100),
                     st.floats(1e-7, 1e-3), st.floats(1e12, 1e15))     # exponents in repr()
measures = st.one_of(nums, decimals)
maybe = lambda s: st.one_of(st.none(), s)
ops = st.sampled_from(["==", "!=", "<=", ">=", "<", ">"])


@st.composite
def selects(draw):
    lo = draw(maybe(nums))
    hi = draw(maybe(nums)) if lo is not None else None
    return m.Select(draw(names), lo, hi)


atoms = st.one_of(
    st.builds(m.Compare, selects(), ops, names),
    st.builds(m.Quantified, st.sampled_from(["any", "all", "no"]), selects(), ops, names),
    st.builds(m.Counted, selects(), ops, names, ops, nums),
    st.builds(m.InState, names, names),
    st.builds(m.BearingIs, names, st.sampled_from(["==", "!="]), names),
    st.builds(m.Truth, st.booleans()),
)
guards = st.recursive(atoms, lambda inner: st.one_of(
    st.builds(m.Not, inner),
    st.lists(inner, min_size=2, max_size=3).map(lambda xs: m.And(tuple(xs))),
    st.lists(inner, min_size=2, max_size=3).map(lambda xs: m.Or(tuple(xs))),
), max_leaves=6)

entries = st.one_of(
    st.builds(m.DirValue, names, nums, guard=maybe(guards)), st.builds(m.Default, nums), st.builds(m.Peak, names, nums),
    st.builds(m.Within, nums, nums), st.builds(m.Each, selects(), ops, names, nums),
)
tuples = lambda s, lo=0, hi=4: st.lists(s, min_size=lo, max_size=hi).map(tuple)


@st.composite
def transitions(draw, events=True):
    event = draw(maybe(names)) if events else None
    guard = draw(guards if event is None else maybe(guards))
    return m.Transition(draw(names), event, guard, draw(maybe(nums)), draw(maybe(nums)))


states = st.builds(m.State, names, st.booleans(), st.booleans(), tuples(entries),
                   tuples(transitions()), tuples(st.builds(m.Emit, names, maybe(names), maybe(nums))),
                   complete=st.booleans())


@st.composite
def modules(draw):
    name = draw(names)
    if draw(st.booleans()):
        only = m.State(name, True, False, draw(tuples(entries, 1)), (), ())
        return m.Module(name, draw(tuples(names, 1, 3)), draw(tuples(entries)), (only,), (), True)
    return m.Module(name, draw(tuples(names, 1, 3)), draw(tuples(entries)), draw(tuples(states, 1, 3)),
                    draw(tuples(st.builds(m.OnlyTo, names, tuples(names, 1, 3)))), False)


@st.composite
def intervals(draw):
    kind = draw(st.sampled_from(["point", "closed", "from", "upto"]))
    a, b = draw(nums), draw(nums)
    return {"point": m.Interval(a, a), "closed": m.Interval(a, b),
            "from": m.Interval(a, None), "upto": m.Interval(None, b)}[kind]


gaits = st.one_of(
    st.builds(m.Gait, st.just("crawl"), st.sampled_from(["forward", "backward"]), st.none()),
    st.builds(m.Gait, st.just("rotate"), st.sampled_from(["left", "right"]), nums),
    st.just(m.Gait("stop", None, None)),
)
commands = st.builds(m.Command, names, maybe(gaits), tuples(st.builds(
    m.StrideEffect, st.sampled_from(["left", "right", "shorter", "longer"]), st.sampled_from(["+", "="]), nums), 0, 2))


bodies = st.builds(m.Body, maybe(measures), maybe(measures), maybe(measures), maybe(measures)).filter(
    lambda b: any(getattr(b, k) is not None for k in m.BODY_KEYS))   # a `body { }` has an entry


@st.composite
def robots(draw):
    stride = draw(maybe(st.tuples(nums, nums)))
    return m.Robot(draw(names), draw(tuples(st.builds(m.Direction, names, nums))),
                   draw(maybe(st.tuples(nums, nums))), stride,
                   draw(st.tuples(nums, nums)) if stride else None,
                   draw(maybe(st.tuples(nums, st.sampled_from(["ms", "s"])))),
                   draw(tuples(st.builds(m.StrideClass, names, intervals()))), draw(tuples(commands)),
                   body=draw(maybe(bodies)))


@st.composite
def sensors(draw):
    kind = draw(st.sampled_from(["distance", "compass", "landmark"]))
    mounts = draw(tuples(nums))
    guards_ = draw(tuples(tuples(names, 1, 3)))      # `FR+F`: an element may guard several
    levels = draw(tuples(st.builds(m.Level, names, maybe(nums))))
    rng = draw(maybe(st.tuples(nums, nums)))
    return m.Sensor(draw(names), kind, draw(maybe(nums)), draw(maybe(names)), mounts, guards_, levels,
                    rng, draw(maybe(nums)), origins=draw(tuples(st.tuples(measures, measures))))


@st.composite
def tables(draw):
    return m.Table(draw(tuples(st.builds(m.Row, maybe(names), names), 1, 5)),
                   draw(tuples(st.builds(m.Shift, names, nums), 1, 3)),
                   draw(tuples(st.builds(m.Fixed, names, names))))


items = st.one_of(
    st.builds(m.Import, st.from_regex(r'[a-z/._]{1,12}', fullmatch=True)),
    st.builds(m.Const, names, ints, tune=maybe(st.builds(m.Tune, ints, ints, st.integers(1, 50)))), robots(), sensors(), st.builds(m.Group, names, selects(), guards=maybe(tuples(tuples(names, 1, 3), 1, 4))),
    modules(),
    st.builds(m.Mode, names, st.booleans(), st.booleans(), tuples(names), tuples(transitions())),
    st.builds(m.Arbiter, st.sampled_from(["potential", "subsumption"])),
    st.builds(m.Subsumption, tuples(st.builds(m.Layer, names, maybe(guards)), 1, 3)),
    tables(), st.builds(m.Mission, names, names, names),
    st.builds(m.NeverSelects, tuples(names, 1, 3), st.none()),
    st.builds(lambda s, o, lv: m.NeverSelects((), m.Each(s, o, lv, 0)), selects(), ops, names),
    st.builds(m.SelectsOnlyWhen, tuples(names, 1, 3), guards),
)


def reparse(text):
    spec_file, diagnostics, comments = parse_text(text, "t.pf")
    assert diagnostics == [], (text, [d.render(text) for d in diagnostics])
    return spec_file, comments


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tuples(items, 1, 6))
def test_print_then_parse_gives_the_same_model(generated):
    original = m.SpecFile("t.pf", generated)
    text = print_spec(original)
    again, _ = reparse(text)
    assert again == original, text
    assert print_spec(again, (), text) == text


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_are_canonical_and_round_trip(path):
    text = path.read_text()
    spec_file, comments = reparse(text)
    assert print_spec(spec_file, comments, text) == text, "run `pfc fmt` on it"
    # the model alone (no comments, no source to keep the layout of) prints to a text that
    # parses back to the same model
    bare = print_spec(spec_file)
    again, kept = reparse(bare)
    assert again == spec_file and kept == []


def _scramble(text: str, rnd: random.Random) -> str:
    """The same spec laid out differently: other indentation and spacing, comments untouched."""
    out = []
    for line in text.split("\n"):
        code, hash_, comment = line.partition("#")
        code = " " * rnd.randint(0, 9) + re.sub(r"(?<=\S) +(?=\S)", lambda _: " " * rnd.randint(1, 3),
                                                 code.strip())
        out.append(code + ("  " + hash_ + comment if hash_ else ""))
    return "\n".join(out)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
@pytest.mark.parametrize("seed", range(5))
def test_fmt_restores_canonical_layout_and_keeps_every_comment(path, seed):
    canonical = path.read_text()
    scrambled = _scramble(canonical, random.Random(seed))
    spec_file, comments = reparse(scrambled)
    formatted = print_spec(spec_file, comments, scrambled)
    assert formatted == canonical
    assert sorted(c for *_, c in comments) == sorted(re.findall(r"#[^\n]*", canonical))


def test_comments_inside_blocks_keep_their_place():
    text = ("robot r {\n    # frame\n    directions { F 0 }    # one\n    stride_diff {\n"
            "        neg .. -1,\n        pos 0 ..    # last\n    }\n}\n")
    spec_file, comments = reparse(text)
    assert print_spec(spec_file, comments, text) == text


def test_a_comment_trailing_a_continued_statement_stays_after_the_comment_inside_it():
    # fuzzing found it: one statement over three lines, a whole-line comment inside, a comment
    # trailing its last line; fmt put the trailing one first
    text = "group A = A\n# inside\n[0]    # after\n"
    spec_file, comments = reparse(text)
    formatted = print_spec(spec_file, comments, text)
    again, kept = reparse(formatted)
    assert [c for *_, c in kept] == ["# inside", "# after"]
    assert again == spec_file
    assert print_spec(again, kept, formatted) == formatted


def test_two_comments_on_a_line_that_opens_a_block_print_the_same_twice():
    # fuzzing found it: `mode A # one` then `{} # two`: both trail the block's first line; the
    # second went on a line of its own at the block's depth, and the next fmt indented it
    text = "mode A    # one\n{}    # two\n"
    spec_file, comments = reparse(text)
    formatted = print_spec(spec_file, comments, text)
    again, kept = reparse(formatted)
    assert [c for *_, c in kept] == ["# one", "# two"]
    assert print_spec(again, kept, formatted) == formatted


def test_fmt_keeps_unknown_and_repeated_body_entries_for_the_checks_to_report():
    """Found by the grammar fuzzer: `robot A { body { A 0.0 } }` printed as `body { }`, which
    does not parse, and a misspelt key vanished from the file instead of being reported."""
    text = ("robot r {\n    body {\n        widht 20    # a typo\n        width 20\n        width 21\n"
            "        length 30\n    }\n}\n")
    spec_file, comments = reparse(text)
    printed = print_spec(spec_file, comments, text)
    assert printed == text
    assert reparse(printed)[0] == spec_file
    only_unknown = "robot A {\n    body {\n        A 0.0\n    }\n}\n"
    spec_file, comments = reparse("robotA{body{A 0.0}}")
    assert print_spec(spec_file, comments, "robotA{body{A 0.0}}") == only_unknown
    reparse(only_unknown)
