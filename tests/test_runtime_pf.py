"""The PF arithmetic against the paper: eq. 1's laws, selection, and Table 1's worked example."""

from hypothesis import given
from hypothesis import strategies as st

from pfc.runtime.pf import (LEFT, LONGER, RIGHT, SHORTER, combine, combine_all, combine_table, front_order, select,
                            strides_after, table_row)

values = st.integers(-10, 10)


def reference(x, y):
    """Eq. 1 as the paper writes it: order the pair, then add or keep the negative."""
    lo, hi = min(x, y), max(x, y)
    return lo + hi if lo * hi >= 0 else lo


@given(values, values)
def test_matches_eq_1_and_commutes(x, y):
    assert combine(x, y) == reference(x, y) == combine(y, x)


@given(values, values, values)
def test_associative(x, y, z):
    assert combine(combine(x, y), z) == combine(x, combine(y, z))


@given(st.integers(-10, -1), st.integers(0, 10))
def test_a_negative_vetoes(neg, pos):
    assert combine(neg, pos) == neg
    assert combine(pos, neg) == neg


@given(st.lists(st.integers(0, 10), min_size=1), st.lists(st.integers(-10, -1), min_size=1))
def test_same_signs_sum_and_negatives_accumulate(positives, negatives):
    assert combine_all([[p] for p in positives], 1) == (sum(positives),)
    assert combine_all([[n] for n in negatives], 1) == (sum(negatives),)
    assert combine_all([[n] for n in negatives] + [[p] for p in positives], 1) == (sum(negatives),)


@given(st.integers(-40, 0), st.integers(0, 40), st.integers(-10, 0), st.integers(0, 10), st.data())
def test_the_sum_table_indexed_by_the_potentials_themselves_is_eq_1(x_lo, x_hi, y_lo, y_hi, data):
    """step.py's PLUS[x][y], negative x and y included, is x ⊕ y by eq. 1 (the paper's, not combine)."""
    table = combine_table(x_lo, x_hi, y_lo, y_hi)
    assert len(table) == x_hi - x_lo + 1 and {len(row) for row in table} == {y_hi - y_lo + 1}
    x, y = data.draw(st.integers(x_lo, x_hi)), data.draw(st.integers(y_lo, y_hi))
    assert table[x][y] == reference(x, y)


def test_the_sum_table_of_the_paper_s_range_by_hand():
    table = combine_table(-20, 20, -10, 10)
    assert (table[20][10], table[-20][-10], table[-20][10], table[15][-1], table[0][-10], table[-3][0]) == \
        (30, -30, -20, -1, -10, -3)


def test_hand_computed_vectors():
    avoid, compass, lm = (6, 3, 0, -10), (10, 5, 0, 0), (0, -5, 10, 0)
    assert combine_all([avoid, compass, lm], 4) == (16, -5, 10, -10)


def test_a_mode_with_no_module_on_sums_to_zero_everywhere():
    """No vectors (a mode that switches every module off): 0 in each direction, so F is chosen."""
    assert combine_all([], 4) == (0, 0, 0, 0)
    assert select(combine_all([], 8), front_order((0, 45, 90, 135, 180, 225, 270, 315))) == 0


# Stride effects (docs/language.md, `command`), worked by hand: strides 1 .. 10.
def test_stride_effects_add_set_and_clamp():
    assert strides_after([5, 5], [(LEFT, "+", 1), (RIGHT, "+", 1)], 1, 10) == [6, 6]
    assert strides_after([10, 1], [(LEFT, "+", 1), (RIGHT, "+", -1)], 1, 10) == [10, 1]      # clamped
    assert strides_after([5, 5], [(LEFT, "=", 3), (RIGHT, "=", 12)], 1, 10) == [3, 10]
    assert strides_after([5, 5], [(RIGHT, "=", 0), (LEFT, "+", -7)], 1, 10) == [1, 1]
    assert strides_after([1, 10], [(LEFT, "=", 1), (RIGHT, "=", 10)], 1, 10) == [1, 10]      # the ends themselves


def test_shorter_and_longer_name_the_side_at_that_moment_and_do_nothing_when_equal():
    assert strides_after([3, 5], [(SHORTER, "+", 1)], 1, 10) == [4, 5]
    assert strides_after([5, 3], [(SHORTER, "+", 1)], 1, 10) == [5, 4]
    assert strides_after([3, 5], [(LONGER, "+", -1)], 1, 10) == [3, 4]
    assert strides_after([5, 3], [(LONGER, "+", -1)], 1, 10) == [4, 3]
    assert strides_after([4, 4], [(SHORTER, "+", 1), (LONGER, "=", 9)], 1, 10) == [4, 4]
    # in order: the left is shorter twice, then the two are equal and a third does nothing
    assert strides_after([3, 5], [(SHORTER, "+", 1)] * 3, 1, 10) == [5, 5]
    # one effect moves one side, even past the other
    assert strides_after([4, 5], [(SHORTER, "+", 3)], 1, 10) == [7, 5]
    assert strides_after([4, 5], [(LONGER, "=", 12)], 1, 10) == [4, 10]
    assert strides_after((2, 6), [], 1, 10) == [2, 6]                           # a copy, as a list
    # an effect that does nothing (equal strides) does not end the command's other effects
    assert strides_after([4, 4], [(SHORTER, "+", 1), (LEFT, "+", 1)], 1, 10) == [5, 4]
    # equal by value, not by identity: strides past the small ints CPython shares
    big = [int("300"), int("300")]
    assert strides_after(big, [(SHORTER, "+", 1)], 1, 1000) == [300, 300]


def test_front_order_over_the_whole_circle():
    """Mounting angles may be negative or near 360: the angular distance from the front is what
    ranks them, ties in declared order."""
    assert front_order((0, 1, 359)) == (0, 1, 2)
    assert front_order((150, -150)) == (0, 1) and front_order((-150, 150)) == (0, 1)
    assert front_order((-90, 90, 0, 180)) == (2, 0, 1, 3)
    assert front_order((-200, 160)) == (0, 1)          # both 160 degrees from the front (-359 .. 359 allowed)


def test_select_compares_values_not_objects():
    """Two equal sums past the small ints CPython shares: the one nearer the front wins."""
    a, b = int("400"), int("400")
    assert a is not b
    assert select((a, b), (1, 0)) == 1


PAPER = (0, 45, 90, 135, 180, 225, 270, 315)      # F FL L BL B BR R FR


def test_ties_go_to_the_front_and_all_negative_stops():
    order = front_order(PAPER)
    assert order[0] == 0 and set(order[1:3]) == {1, 7} and order[-1] == 4
    assert select((5, 5, 0, 0, 0, 0, 0, 5), order) == 0
    assert select((0, 7, 0, 0, 0, 0, 0, 7), order) == 1                 # FL before FR: declared first
    assert select((-1, -2, -5, -1, -3, -1, -1, -1), order) is None


def test_table_1_worked_example():
    # rows: R, -, FR, -, F, -, FL, -, L; F is row 4; right much larger shifts 2 down
    rows = ["RightRotate", "RightRotate", "RightTurn", "GoHold", "GoForward", "GoHold",
            "LeftTurn", "LeftRotate", "LeftRotate"]
    assert rows[table_row(4, +2, len(rows))] == "LeftTurn"
    assert rows[table_row(0, -2, len(rows))] == "RightRotate"          # clamped at the top
    assert rows[table_row(8, +1, len(rows))] == "LeftRotate"           # clamped at the bottom
    # the rows themselves (rows 0 and 1, 7 and 8 hold the same command above)
    assert [table_row(r, s, 9) for r, s in ((0, -2), (1, -1), (8, 1), (7, 2), (4, 2), (4, -2))] == [0, 0, 8, 8, 6, 2]
    assert [table_row(r, s, 6) for r, s in ((5, 3), (0, -1), (2, 3))] == [5, 0, 5]     # an even count
