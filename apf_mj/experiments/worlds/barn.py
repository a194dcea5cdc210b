"""The ``barn`` family: worlds in the manner of the BARN benchmark (Perille et al., 2020) under the
BARN challenge's rules, in metres whatever the robot.

A walled corridor 4.5 m wide runs from behind the start to past the goal, 10 m ahead. Between
2 m and 6.5 m from the start it holds BARN's obstacle field: a square of 30 x 30 cells of
0.15 m, each filled cell a round post of 0.15 m diameter (BARN's cylinders of radius 0.075 m).
The cells are drawn as BARN draws them, by a cellular automaton: each cell filled at random,
then smoothed (a cell with 5 or more filled neighbours of its 8 fills, one with 3 or fewer
empties), four times. The field is drawn again until its fill, the share of its cells filled,
is within 0.025 of its level's (:data:`BARN_FILLS`). The path check of every generated world
then keeps only a field the robot's footprint can cross.

The rules (:data:`BARN_RULES`): the goal is reached on entering a 1 m radius round it, without
stopping (``goal.must_stop = false``); the run lasts 100 s; the lidar scans 270 degrees ahead,
as BARN's Jackal's does. The score's optimal time is the world's shortest path at the robot's
top speed, as in every family. ``docs/worlds.md`` says what differs from BARN's own worlds.
"""

from __future__ import annotations

import math

import numpy as np

from apf_mj.experiments.worlds.families import Draft, Rules, keep_out_m
from apf_mj.experiments.worlds.layout import Layout
from apf_mj.experiments.worlds.robots import RobotFacts

__all__ = ["BARN_CELL_M", "BARN_FIELD_CELLS", "BARN_COURSE_M", "BARN_RUN_UP_M",
           "BARN_FILLS", "BARN_RULES", "POST_RADIUS_M", "barn", "cellular_field"]

#: BARN's cell: the side of a grid cell, and the diameter of its post (m).
BARN_CELL_M = 0.15
#: The obstacle field is this many cells on a side (4.5 m), and so is the corridor wide.
BARN_FIELD_CELLS = 30
#: From the start to the goal (m), straight ahead.
BARN_COURSE_M = 10.0
#: From the start to the obstacle field's near edge (m).
BARN_RUN_UP_M = 2.0
#: The corridor's end walls are at least this far behind the start and past the goal (m).
BARN_END_M = 1.0
#: The field's fill by level (``index % 4``), each within :data:`FILL_BAND`.
BARN_FILLS: tuple[float, ...] = (0.10, 0.15, 0.20, 0.25)
FILL_BAND = 0.025
#: BARN's posts: round, of radius 0.075 m.
POST_RADIUS_M = 0.5 * BARN_CELL_M
#: BARN's rules: a 1 m goal radius entered without stopping, 100 s, a 270-degree lidar.
BARN_RULES = Rules(tolerance_m=1.0, must_stop=False, duration_s=100.0, lidar_fov_deg=270.0)

#: The cellular automaton: the initial fill's range, its smoothing passes and their thresholds.
_SEED_FILL = (0.38, 0.50)
_SMOOTHING = 4
_FILL_AT, _CLEAR_AT = 5, 3
#: Fields drawn for one candidate before the nearest to the level's fill is taken.
_FIELD_TRIES = 100


def cellular_field(rng: np.random.Generator, seed_fill: float, cells: int = BARN_FIELD_CELLS,
                   passes: int = _SMOOTHING) -> np.ndarray:
    """A ``cells`` x ``cells`` field (bool, True: filled): each cell filled with probability
    ``seed_fill``, then ``passes`` smoothing passes (5 or more filled neighbours of 8: filled;
    3 or fewer: empty; cells beyond the edge count as empty)."""
    field = rng.random((cells, cells)) < seed_fill
    for _ in range(passes):
        padded = np.pad(field, 1).astype(np.int8)
        around = sum(padded[1 + di:cells + 1 + di, 1 + dj:cells + 1 + dj]
                     for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj)
        field = np.where(around >= _FILL_AT, True, np.where(around <= _CLEAR_AT, False, field))
    return field


def _field_near(rng: np.random.Generator, fill: float) -> np.ndarray:
    """The first field within :data:`FILL_BAND` of ``fill``, else the nearest of
    :data:`_FIELD_TRIES`."""
    best, gap = None, math.inf
    for _ in range(_FIELD_TRIES):
        field = cellular_field(rng, rng.uniform(*_SEED_FILL))
        off = abs(float(field.mean()) - fill)
        if off < gap:
            best, gap = field, off
        if off <= FILL_BAND:
            break
    assert best is not None
    return best


def barn(rng: np.random.Generator, facts: RobotFacts, index: int) -> Draft:
    """BARN's field at the fill of level ``index % 4`` (:data:`BARN_FILLS`) in a walled
    corridor, the goal :data:`BARN_COURSE_M` ahead, under :data:`BARN_RULES`."""
    keep = keep_out_m(facts)
    half = 0.5 * BARN_FIELD_CELLS * BARN_CELL_M
    end = max(BARN_END_M, keep + 0.5 * facts.width_m)
    layout = Layout(facts.obstacle_height_m)
    layout.room(-end, BARN_COURSE_M + end, half, BARN_CELL_M)
    field = _field_near(rng, BARN_FILLS[index % len(BARN_FILLS)])
    ends = ((0.0, 0.0), (BARN_COURSE_M, 0.0))
    for i, j in zip(*np.nonzero(field), strict=True):
        x = BARN_RUN_UP_M + (i + 0.5) * BARN_CELL_M
        y = -half + (j + 0.5) * BARN_CELL_M
        if all(math.hypot(x - ex, y - ey) - POST_RADIUS_M >= keep for ex, ey in ends):
            layout.circle(x, y, POST_RADIUS_M)
    return Draft(layout, (BARN_COURSE_M, 0.0), rules=BARN_RULES)
