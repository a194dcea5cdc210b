"""The barn family's cellular automaton: BARN's smoothing rule, and fields near their level's
fill (the worlds themselves: tests/test_worlds_generate.py)."""

from __future__ import annotations

import numpy as np
import pytest

from apf_mj.experiments.worlds.barn import BARN_FILLS, FILL_BAND, _field_near, cellular_field


class _Fixed:
    """An rng whose ``random`` returns a given field (1 where filled)."""

    def __init__(self, field: np.ndarray) -> None:
        self.field = field

    def random(self, shape):
        assert shape == self.field.shape
        return np.where(self.field, 0.0, 1.0)


def _smoothed(field: np.ndarray) -> np.ndarray:
    """One pass of the rule, cell by cell: 5 or more filled neighbours of 8 fill, 3 or fewer
    empty, 4 keep; beyond the edge is empty."""
    n = field.shape[0]
    out = field.copy()
    for i in range(n):
        for j in range(n):
            around = sum(field[a, b] for a in range(i - 1, i + 2) for b in range(j - 1, j + 2)
                         if (a, b) != (i, j) and 0 <= a < n and 0 <= b < n)
            out[i, j] = True if around >= 5 else False if around <= 3 else field[i, j]
    return out


def test_the_smoothing_is_barns_rule():
    seed = np.random.default_rng(3).random((12, 12)) < 0.45
    for passes in (1, 2, 4):
        want = seed
        for _ in range(passes):
            want = _smoothed(want)
        got = cellular_field(_Fixed(seed), 0.45, cells=12, passes=passes)
        assert (got == want).all()
    lone = np.zeros((5, 5), dtype=bool)
    lone[2, 2] = True
    assert not cellular_field(_Fixed(lone), 0.5, cells=5, passes=1).any()  # a lone post goes
    block = np.zeros((5, 5), dtype=bool)
    block[1:4, 1:4] = True  # a 3 x 3 block: its corners have 3 filled neighbours, its sides 5
    plus = np.zeros((5, 5), dtype=bool)
    plus[2, 1:4] = plus[1:4, 2] = True
    assert (cellular_field(_Fixed(block), 0.5, cells=5, passes=1) == plus).all()


@pytest.mark.parametrize("fill", BARN_FILLS)
def test_fields_are_drawn_near_their_level_s_fill(fill):
    rng = np.random.default_rng(7)
    for _ in range(5):
        field = _field_near(rng, fill)
        assert field.shape == (30, 30)
        assert abs(field.mean() - fill) <= FILL_BAND
