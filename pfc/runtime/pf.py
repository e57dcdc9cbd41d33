"""The PF method's arithmetic (paper sec. 3.2 and 3.4), in integers only.

The robot's main board has no FPU, so nothing here uses floating point. These functions
take plain tuples and ints so a compiled controller can carry this file unchanged.
"""

from __future__ import annotations


def combine(x: int, y: int) -> int:
    """x ⊕ y of eq. 1: same signs (zero counts as either) add; a negative vetoes a positive."""
    if x * y >= 0:
        return x + y
    return min(x, y)


def combine_all(vectors, size: int) -> tuple[int, ...]:
    """F(i) = f_1(i) ⊕ f_2(i) ⊕ ...; with no vectors every direction is 0 (0 ⊕ y = y, so
    starting from the first vector changes nothing). The table interpreter's sum, by `combine`;
    step.py unrolls the same per mode."""
    if not vectors:
        return (0,) * size
    out = tuple(vectors[0])
    for v in vectors[1:]:
        out = tuple(map(combine, out, v))
    return out


def combine_table(x_lo: int, x_hi: int, y_lo: int, y_hi: int) -> list[list[int]]:
    """`combine(x, y)` as T[x][y], for x_lo <= 0 <= x_hi and y_lo <= 0 <= y_hi: a negative x or
    y is at the end of its row or column, where Python's negative indices find it, so step.py
    indexes the table with the potentials themselves. Lists: indexed faster than tuples."""
    rows, cols = x_hi - x_lo + 1, y_hi - y_lo + 1
    return [[combine(x if x <= x_hi else x - rows, y if y <= y_hi else y - cols) for y in range(cols)]
            for x in range(rows)]


def front_order(angles) -> tuple[int, ...]:
    """Direction indices nearest the front first (angular distance from 0, then declared order)."""
    return tuple(sorted(range(len(angles)), key=lambda i: (min(angles[i] % 360, 360 - angles[i] % 360), i)))


def select(potentials, order) -> int | None:
    """The index of the largest F(i), ties to the one nearest the front; None if all are negative."""
    top = max(potentials, default=-1)
    if top < 0:
        return None
    for i in order:
        if potentials[i] == top:
            return i


def table_row(row: int, shift: int, rows: int) -> int:
    """Table 1: move `shift` rows (negative: up) from the direction's row, clamped to the table."""
    return min(max(row + shift, 0), rows - 1)


LEFT, RIGHT, SHORTER, LONGER = 0, 1, 2, 3     # the side a stride effect changes


def strides_after(strides, effects, lo: int, hi: int) -> list[int]:
    """The (left, right) strides after a command's effects, each clamped to lo .. hi.

    An effect is (side, "+" or "=", amount); `shorter` and `longer` name the side whose stride
    is shorter or longer at that moment, and change nothing while the two are equal."""
    out = list(strides)
    for side, op, amount in effects:
        if side >= SHORTER:
            if out[0] == out[1]:
                continue
            side = (LEFT if out[0] < out[1] else RIGHT) if side == SHORTER else (LEFT if out[0] > out[1] else RIGHT)
        x = out[side] + amount if op == "+" else amount
        out[side] = lo if x < lo else hi if x > hi else x
    return out
