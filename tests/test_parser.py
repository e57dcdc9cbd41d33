"""The grammar and the syntax tree → model step, and syntax diagnostics in words."""

import re

import pytest

from pfc import model as m
from pfc.lang.parser import parse_text

from conftest import EXAMPLES, MINI, diagnose, write


def parse(text):
    spec_file, diagnostics, _ = parse_text(text, "t.pf")
    assert diagnostics == [], [d.message for d in diagnostics]
    return spec_file.items


def only(text):
    items = parse(text)
    assert len(items) == 1
    return items[0]


def state_of(body, extra=""):
    mod = only(f"module M uses s {{ state S initial {{ {body} }} {extra} }}")
    return mod.states[0]


# ---------------------------------------------------------------- every construct


def test_import_and_const():
    imp, const = parse('import "common/frame.pf"\nconst VETO = -5')
    assert imp == m.Import("common/frame.pf")
    assert const == m.Const("VETO", -5)


def test_robot_frame():
    r = only("""robot r {
        directions { F 0, L 90 B 180 ; R 270 }
        potential -10 .. 10
        stride 1 .. 10 start 5 4
        period 200 ms
        stride_diff { lm .. -3, ls -2 .. -1, eq 0, rs 1 .., }
        command Go { gait crawl forward, left +1, right -2 }
        command Set { gait crawl backward, left = 3 }
        command Spin { gait rotate left 30 }
        command Halt { gait stop }
    }""")
    assert [(d.name, d.angle) for d in r.directions] == [("F", 0), ("L", 90), ("B", 180), ("R", 270)]
    assert r.potential == (-10, 10) and r.stride == (1, 10) and r.stride_start == (5, 4)
    assert r.period == (200, "ms")
    assert [(c.name, c.interval) for c in r.stride_classes] == [
        ("lm", m.Interval(None, -3)), ("ls", m.Interval(-2, -1)),
        ("eq", m.Interval(0, 0)), ("rs", m.Interval(1, None))]
    go, set_, spin, halt = r.commands
    assert go.gait == m.Gait("crawl", "forward", None)
    assert go.effects == (m.StrideEffect("left", "+", 1), m.StrideEffect("right", "+", -2))
    assert set_.effects == (m.StrideEffect("left", "=", 3),)
    assert spin.gait == m.Gait("rotate", "left", 30)
    assert halt.gait == m.Gait("stop", None, None) and halt.effects == ()


def test_sensors_and_groups():
    d, c, lm, g = parse("""
        sensor dist: distance[3] cm { at 90 0 -90  guards L F R
                                      levels { near < 20, mid < LIMIT, far }  range 10 .. 80 }
        sensor heading: compass deg { resolution 45 }
        sensor ir: landmark[2] { at 10 -10 guards F F }
        group front = dist[0..1]
    """)
    assert d == m.Sensor("dist", "distance", 3, "cm", (90, 0, -90), (("L",), ("F",), ("R",)),
                         (m.Level("near", 20), m.Level("mid", m.ConstRef("LIMIT")), m.Level("far", None)),
                         (10, 80), None)
    assert c.kind == "compass" and c.resolution == 45 and c.count is None and c.unit == "deg"
    assert lm.kind == "landmark" and lm.levels == () and lm.guards == (("F",), ("F",))
    assert g == m.Group("front", m.Select("dist", 0, 1))


def test_vector_entries():
    s = state_of("F 6, else 0, peak at bearing(h): 10, within 45: 5, each dist[1..2] <= near: -5")
    assert s.entries == (m.DirValue("F", 6), m.Default(0), m.Peak("h", 10), m.Within(45, 5),
                         m.Each(m.Select("dist", 1, 2), "<=", "near", -5))
    assert s.initial and not s.final


def test_stateless_module_and_always():
    mod = only("module Compass uses h { always { each d <= near: -1 } peak at bearing(h): 10, else 0 }")
    assert mod.stateless and len(mod.states) == 1
    assert mod.states[0].name == "Compass" and mod.states[0].initial
    assert mod.states[0].entries == (m.Peak("h", 10), m.Default(0))
    assert mod.always == (m.Each(m.Select("d"), "<=", "near", -1),)


def test_transitions_with_ticks_priority_and_emit():
    s = state_of("else -1  emit goal with id(ir) after 2 ticks  "
                 "-> T when count(ir == short) >= 3 for 2 ticks priority 1  -> U when true")
    assert s.emits == (m.Emit("goal", "ir", 2),)
    t, u = s.transitions
    assert t == m.Transition("T", None, m.Counted(m.Select("ir"), "==", "short", ">=", 3), 2, 1)
    assert u.guard == m.Truth(True) and u.ticks is None and u.priority is None


@pytest.mark.parametrize("text, expected", [
    ("dist[0] <= mid", m.Compare(m.Select("dist", 0), "<=", "mid")),
    ("any ir != none", m.Quantified("any", m.Select("ir"), "!=", "none")),
    ("all front5 == danger", m.Quantified("all", m.Select("front5"), "==", "danger")),
    ("no ir == short", m.Quantified("no", m.Select("ir"), "==", "short")),
    ("Avoid in Urgent", m.InState("Avoid", "Urgent")),
    ("not a == b", m.Not(m.Compare(m.Select("a"), "==", "b"))),
    ("a < b or c > d and e == f",
     m.Or((m.Compare(m.Select("a"), "<", "b"),
           m.And((m.Compare(m.Select("c"), ">", "d"), m.Compare(m.Select("e"), "==", "f")))))),
    ("(a < b or c > d) and not (e == f)",
     m.And((m.Or((m.Compare(m.Select("a"), "<", "b"), m.Compare(m.Select("c"), ">", "d"))),
            m.Not(m.Compare(m.Select("e"), "==", "f"))))),
], ids=["element", "any", "all-group", "no", "in-state", "not", "precedence", "parentheses"])
def test_guards(text, expected):
    assert state_of(f"-> S when {text}").transitions[0].guard == expected


def test_modes_arbiter_subsumption_table_mission_properties():
    items = parse("""
        mode Blind initial final { on A, B  -> Found when any ir != none  -> Done on goal }
        arbiter subsumption
        subsumption { A when any d <= near  B }
        table { R Spin - Hold F Go  shift lm -1, eq 0  fixed B Back }
        mission { landmarks ir compass h advance on goal }
        assert never selects each dist <= near
        assert never selects B, BL
        assert selects B only when A in Urgent
    """)
    mode, arb, sub, table, mission, p1, p2, p3 = items
    assert mode.initial and mode.final and mode.modules == ("A", "B")
    assert mode.transitions[1] == m.Transition("Done", "goal", None, None, None)
    assert arb == m.Arbiter("subsumption")
    assert sub.layers == (m.Layer("A", m.Quantified("any", m.Select("d"), "<=", "near")), m.Layer("B", None))
    assert table.rows == (m.Row("R", "Spin"), m.Row(None, "Hold"), m.Row("F", "Go"))
    assert table.shifts == (m.Shift("lm", -1), m.Shift("eq", 0))
    assert table.fixed == (m.Fixed("B", "Back"),)
    assert mission == m.Mission("ir", "h", "goal")
    assert p1.each.select == m.Select("dist") and p1.each.level == "near"
    assert p2 == m.NeverSelects(("B", "BL"), None)
    assert p3 == m.SelectsOnlyWhen(("B",), m.InState("A", "Urgent"))


def test_module_assert_only_to():
    mod = only("module M uses d { state U initial { else 0 -> R when true } assert U only -> R, S }")
    assert mod.asserts == (m.OnlyTo("U", ("R", "S")),)


def test_spans_point_at_the_source():
    items = parse("const A = 1\n\nmodule M uses d {\n  state S initial {\n    else 0\n    -> Typo when true\n  }\n}\n")
    t = items[1].states[0].transitions[0]
    assert (t.target_span.line, t.target_span.column, t.target_span.end_column) == (6, 8, 12)
    assert (items[1].span.line, items[1].span.column) == (3, 1)


def test_comments_are_collected_not_parsed():
    _, _, comments = parse_text("# head\nconst A = 1  # tail\n", "t.pf")
    assert comments == [(1, 1, "# head"), (2, 14, "# tail")]


def test_bom_and_crlf_are_accepted():
    assert parse("\ufeffconst A = 1\r\nconst B = 2\r\n") == (m.Const("A", 1), m.Const("B", 2))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_every_example_spec_parses(path):
    """Into one item per declaration: in these files each starts a line at column 0 with its
    keyword, and the keyword names the item's kind (`assert` one of the assertions)."""
    spec_file, diagnostics, _ = parse_text(path.read_text(), str(path))
    assert diagnostics == []
    keywords = [line.split()[0] for line in path.read_text().splitlines() if re.match(r"[A-Za-z]", line)]
    kinds = [type(item).__name__ for item in spec_file.items]
    assert len(kinds) == len(keywords) > 0
    for keyword, kind in zip(keywords, kinds):
        assert kind in ("NeverSelects", "SelectsOnlyWhen") if keyword == "assert" else kind == keyword.capitalize()


# ---------------------------------------------------------------- syntax errors, in words

LARK_NAMES = re.compile(r"\b(NAME|INT|STRING|LBRACE|RBRACE|__ANON_\d+|_SEP|COMMA|\$END)\b")


def syntax(tmp_path, text):
    ds = diagnose(tmp_path, text)
    assert ds, "expected a syntax error"
    for d in ds:
        assert not LARK_NAMES.search(d[3]), d[3]
    return ds


def test_stray_character(tmp_path):
    text = MINI.replace("F GO, B -10", "F GO, @ B -10")
    [(sev, line, col, msg, _)] = syntax(tmp_path, text)
    assert (sev, line, col, msg) == ("error", 34, 15, "unexpected character `@`")


def test_truncated_file_points_at_its_end_and_counts_open_braces(tmp_path):
    text = MINI[:MINI.index("    state Blocked")]
    [(_, line, col, msg, hint)] = syntax(tmp_path, text)
    assert line == 36 and col == 6
    assert msg.startswith("unexpected end of file: expected `}`")
    assert hint == "1 `{` still open: is a `}` missing?"


def test_expected_words_name_the_role(tmp_path):
    text = MINI.replace("directions { F 0, L 90", "directions { F 0, 90")
    [(_, line, col, msg, _)] = syntax(tmp_path, text)
    assert (line, col) == (4, 23)
    assert msg == "unexpected `90`: expected `}` or a direction name"


def test_missing_brace_before_next_declaration(tmp_path):
    text = MINI.replace("        -> Clear when dist[1] >= far\n    }\n}", "        -> Clear when dist[1] >= far\n    }\n")
    [(_, line, col, msg, hint)] = syntax(tmp_path, text)
    assert (line, col) == (43, 1)
    assert msg == "`mode` starts a new declaration, but the `{` opened at line 31 is not closed"
    assert hint == "add the missing `}` before line 43"


def test_several_syntax_errors_in_one_run(tmp_path):
    text = MINI.replace("potential -10 .. 10", "potential -10 ... 10").replace("on Avoid", "on Avoid,")
    ds = syntax(tmp_path, text)
    assert [(d[1], d[2]) for d in ds] == [(5, 21), (45, 1)]    # the third `.`; the `}` after `,`


def test_nul_byte_and_non_utf8(tmp_path):
    [(_, line, col, msg, _)] = syntax(tmp_path, "const A = 1\nconst B\x00 = 2\n")
    assert (line, col, msg) == (2, 8, "unexpected character `'\\x00'`")
    path = tmp_path / "latin.pf"
    path.write_bytes(b"const A = 1\n# caf\xe9\n")
    from pfc.lang.loader import load
    [d] = load(str(path)).diagnostics
    assert (d.span.line, d.span.column) == (2, 6) and "UTF-8" in d.message


def test_a_keyword_is_a_name_where_no_keyword_fits():
    # the contextual lexer only looks for keywords where the grammar allows one
    assert parse("const state = 1") == (m.Const("state", 1),)


def test_a_keyword_in_the_place_of_a_direction_is_an_error(tmp_path):
    """Found by bench/fuzz (seed 4242): `... for 10 ticks always 1` parsed, `always` taken as a
    direction; `pfc fmt` moved the entry where `always` is a keyword and printed text that did
    not parse."""
    from pfc.lang.loader import load
    text = MINI.replace("-> Blocked when dist[1] <= near", "-> Blocked when dist[1] <= near for 2 ticks always 1")
    [d] = load(write(tmp_path, text)).diagnostics
    line = text.splitlines().index(next(x for x in text.splitlines() if "always 1" in x)) + 1
    assert d.message == "`always` is a keyword, not a direction" and d.span.line == line


def test_the_body_mounting_points_and_several_guarded_directions(tmp_path):
    from pfc import model as m
    from pfc.lang.parser import parse_text
    text = MINI.replace("        travel 0.5\n", "        travel 0.125\n").replace(
        "    guards  L  F   R", "    from   (0, 8.5) (10, 0) (-0.25, -8.5)\n    guards  L  F+L+R   R").replace(
        "command Back { gait crawl backward }", "command Back { gait crawl backward, shorter +1, longer = 2 }").replace(
        "        L 4, R 3, F -5, B -10\n", "        L 4, R 3, F -5, B -10, L 2 when dist[0] >= far\n"
        "        -> Clear when bearing(dist) == F\n").replace(
        "module Avoid", "group sides = dist[0..2] guards L+F F R+F\n\nmodule Avoid")
    spec_file, diagnostics, _ = parse_text(text, "t.pf")
    assert diagnostics == [], [d.message for d in diagnostics]
    robot = next(x for x in spec_file.items if isinstance(x, m.Robot))
    assert robot.body == m.Body(20, 20, 16, 0.125)
    dist = next(x for x in spec_file.items if isinstance(x, m.Sensor))
    assert dist.origins == ((0, 8.5), (10, 0), (-0.25, -8.5)) and isinstance(dist.origins[2][0], float)
    assert dist.guards == (("L",), ("F", "L", "R"), ("R",))
    back = next(c for c in robot.commands if c.name == "Back")
    assert [(e.side, e.op, e.amount) for e in back.effects] == [("shorter", "+", 1), ("longer", "=", 2)]
    group = next(x for x in spec_file.items if isinstance(x, m.Group))
    assert group.guards == (("L", "F"), ("F",), ("R", "F"))
    blocked = next(x for x in spec_file.items if isinstance(x, m.Module)).state("Blocked")
    [conditional] = [e for e in blocked.entries if isinstance(e, m.DirValue) and e.guard is not None]
    assert conditional.direction == "L" and conditional.value == 2 and \
        conditional.guard == m.Compare(m.Select("dist", 0), ">=", "far")
    assert blocked.transitions[0].guard == m.BearingIs("dist", "==", "F")


def test_a_decimal_in_a_place_for_a_whole_number_is_a_syntax_error(tmp_path):
    from pfc.lang.parser import parse_text
    _, diagnostics, _ = parse_text(MINI.replace("potential -10 .. 10", "potential -10 .. 10.5"), "t.pf")
    [d] = diagnostics
    assert d.span.line == 5 and d.message.startswith("unexpected")


# issue 16: a number compared with a sensor gets the sensor's levels; `F: 3` gets the syntax
SONAR = """\
sensor sonar: distance[3] cm {
    at 90 0 -90
    guards L F R
    levels { close < 20, ok < 50, far }   # near to far
}
group middle = sonar[1..2]
module Avoid uses sonar {
    state Blocked initial {
        F 3, else 0
        -> Free when GUARD
    }
}
"""


@pytest.mark.parametrize("guard, sensor", [("sonar[1] > 20", "sonar"), ("any sonar > 20", "sonar"),
                                           ("all middle <= 20", "middle"), ("count(sonar == 20) >= 2", "sonar")])
def test_a_number_compared_with_a_sensor_names_its_levels(guard, sensor):
    _, diagnostics, _ = parse_text(SONAR.replace("GUARD", guard), "t.pf")
    [d] = diagnostics
    assert (d.code, d.message) == ("E0101", "unexpected `20`: expected a level name")
    assert (d.span.line, d.span.column) == (10, 22 + guard.index("20"))
    assert d.hint == f"`{sensor}` is compared with its levels, not with numbers: close, ok, far"


def test_a_bearing_compared_with_a_number_still_wants_a_direction():
    _, [d], _ = parse_text(SONAR.replace("GUARD", "bearing(ir) == 20"), "t.pf")
    assert d.message == "unexpected `20`: expected a direction name" and d.hint is None


def test_a_colon_after_a_direction_gets_the_syntax():
    _, [d], _ = parse_text(SONAR.replace("F 3, else 0", "F: 3, else 0").replace("GUARD", "sonar[1] >= far"), "t.pf")
    assert (d.span.line, d.span.column, d.code) == (9, 10, "E0101")
    assert d.hint == "there is no colon between a name and its value: `F 3`, not `F: 3`"
