"""The navigation function: exact clearances, geodesic distances on a grid, the descent."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apf_mj.control.fields import ObstacleArrays
from apf_mj.control.interface import MapObstacle
from apf_mj.control.navfield import NavigationField, clearance_grid, grid_frame, grid_graph

BOX = MapObstacle(1.0, 0.5, 0.0, index=1, shape="box", half_x_m=0.3, half_y_m=0.1, yaw_rad=0.6)
POST = MapObstacle(-0.5, 0.2, 0.25, index=0)


def test_clearance_grid_is_the_surface_distance_capped():
    frame = grid_frame([(-2.0, -2.0), (2.0, 2.0)], 0.0, 0.05)
    grid = clearance_grid(ObstacleArrays((POST, BOX)), frame, 0.4)
    rng = np.random.default_rng(0)
    for row, col in zip(rng.integers(0, frame.ny, 300), rng.integers(0, frame.nx, 300),
                        strict=True):
        x, y = frame.centre(int(row), int(col))
        exact = min(POST.distance_m(x, y), BOX.distance_m(x, y))
        assert grid[row, col] == pytest.approx(min(exact, 0.4), abs=1e-12)


def test_grid_graph_edges():
    free = np.ones((2, 3), dtype=bool)
    graph, ids, cells = grid_graph(free, 0.5)
    assert graph.nnz == 7 + 4  # 7 straight neighbours, 2 x 2 diagonals
    assert ids.tolist() == [[0, 1, 2], [3, 4, 5]] and cells.tolist()[4] == [1, 1]
    assert graph[0, 4] == pytest.approx(0.5 * math.sqrt(2))


def test_open_space_distance_is_the_straight_line_within_the_octile_bound():
    frame = grid_frame([(0.0, 0.0), (4.0, 3.0)], 0.5, 0.05)
    field = NavigationField(ObstacleArrays(), frame, (4.0, 3.0), 0.1, 0.1)
    row, col = frame.cell(0.0, 0.0)
    # 8-connected paths are at most 1 / cos(22.5 deg) / ... 8 % longer than straight
    assert 5.0 <= field.cost_m[row, col] <= 5.0 * 1.083
    x, y, d = field.carrot(0.0, 0.0, 1.0)
    assert math.atan2(y, x) == pytest.approx(math.atan2(3.0, 4.0), abs=0.25)


def test_a_wall_is_gone_round_and_a_closed_box_is_unreachable():
    wall = MapObstacle(1.0, 0.0, 0.0, shape="box", half_x_m=0.05, half_y_m=1.0)
    frame = grid_frame([(0.0, 0.0), (2.0, 0.0)], 1.5, 0.05)
    field = NavigationField(ObstacleArrays((wall,)), frame, (2.0, 0.0), 0.1, 0.1)
    assert field.cost_m[frame.cell(0.0, 0.0)] > 2.0 * math.hypot(1.0, 1.1) * 0.95
    x, y, _ = field.carrot(0.0, 0.0, 0.5)
    assert abs(y) > 0.2  # already heading round an end
    walls = [MapObstacle(2.0 + dx, dy, 0.0, shape="box", half_x_m=hx, half_y_m=hy)
             for dx, dy, hx, hy in ((0.5, 0, 0.05, 0.55), (-0.5, 0, 0.05, 0.55),
                                    (0, 0.5, 0.55, 0.05), (0, -0.5, 0.55, 0.05))]
    shut = NavigationField(ObstacleArrays(walls), frame, (2.0, 0.0), 0.1, 0.1)
    assert shut.carrot(0.0, 0.0, 0.5) is None


def test_the_carrot_moves_smoothly_with_the_point():
    """Blended over the four cells round the point, the carrot moves by about as much as the
    point does: no jump of a cell (0.1 m) where the point crosses a cell's edge."""
    frame = grid_frame([(0.0, 0.0), (4.0, 3.0)], 0.5, 0.1)
    post = MapObstacle(2.0, 1.2, 0.3)
    field = NavigationField(ObstacleArrays((post,)), frame, (4.0, 3.0), 0.1, 0.1)
    xs = np.linspace(0.0, 0.5, 501)  # 1 mm steps over five cells
    aims = np.array([field.carrot(x, 0.3 * x, 0.8)[:2] for x in xs])
    steps = np.hypot(*np.diff(aims, axis=0).T)
    assert steps.max() < 0.02  # a jump of a cell would be 0.1 m
    # on a cell centre the blend is that cell's own carrot, as before
    row, col = frame.cell(1.0, 1.0)
    cx, cy = frame.centre(row, col)
    assert field.carrot(cx, cy, 0.8)[:2] == pytest.approx(field._walk(row, col, 0.8)[:2])


def test_where_the_descents_part_the_carrot_is_not_their_blend():
    """Behind a post, on the line where the descent goes left for some cells and right for
    others, the blend of the four carrots would fall on the post; the carrot is then one cell's
    own, clear of it."""
    frame = grid_frame([(0.0, 0.0), (4.0, 0.0)], 0.5, 0.1)
    post = MapObstacle(2.0, 0.0, 0.3)
    field = NavigationField(ObstacleArrays((post,)), frame, (4.0, 0.0), 0.1, 0.1)
    for y in np.linspace(-0.1, 0.1, 41):
        x_aim, y_aim, _ = field.carrot(1.2, y, 0.8)
        assert math.hypot(x_aim - 2.0, y_aim) > 0.3 + 0.1  # outside the grown post
