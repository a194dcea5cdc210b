"""The worlds' path check on closed-form cases: an empty world, a closed room, doorways, the
narrowest gap, routes through waypoints, clearance at the start and the goal."""

from __future__ import annotations

import math

import pytest

from apf_mj.experiments.scenario import scenario_from_dict
from apf_mj.experiments.worlds import NoPathError, difficulty
from apf_mj.experiments.worlds.assess import assess
from apf_mj.experiments.worlds.freespace import GAP_CAP_GROWS
from apf_mj.experiments.worlds.robots import robot_facts

SMALL = "ddmr_xl430"


def scenario(obstacles=(), robot=SMALL, start=(-0.5, -0.3), goal=(2.5, 0.3), waypoints=(),
             heading=0.0):
    data = {"name": "t", "robot": robot, "duration_s": 60.0,
            "start": {"x_m": start[0], "y_m": start[1], "heading_rad": heading},
            "goal": {"x_m": goal[0], "y_m": goal[1]}, "obstacles": list(obstacles),
            "waypoints": [{"x_m": x, "y_m": y} for x, y in waypoints]}
    return scenario_from_dict(data)


def wall(x, y, x2, y2, thickness=0.1):
    return {"shape": "wall", "x_m": x, "y_m": y, "x2_m": x2, "y2_m": y2,
            "thickness_m": thickness}


def room(door_m=None, door_centre_y=0.2):
    """A closed 4 m by 2 m room (inner faces at x = -0.95, 2.95, y = -0.95, 0.95) with a wall
    across at x = 1: closed, or with a doorway ``door_m`` wide."""
    walls = [wall(-1.0, -1.0, 3.0, -1.0), wall(-1.0, 1.0, 3.0, 1.0),
             wall(-1.0, -1.05, -1.0, 1.05), wall(3.0, -1.05, 3.0, 1.05)]
    if door_m is None:
        return [*walls, wall(1.0, -1.0, 1.0, 1.0)]
    lo, hi = door_centre_y - door_m / 2.0, door_centre_y + door_m / 2.0
    return [*walls, wall(1.0, -1.0, 1.0, lo), wall(1.0, hi, 1.0, 1.0)]


@pytest.mark.parametrize("robot,goal", [(SMALL, (2.7, 1.3)), ("castor_wmr", (20.0, 7.0))])
def test_empty_world_shortest_path_is_the_straight_line(robot, goal):
    figures = difficulty(scenario(robot=robot, start=(0.0, 0.0), goal=goal))
    facts = robot_facts(robot)
    straight = math.hypot(*goal)
    assert abs(figures["shortest_path_m"] - straight) <= facts.cell_m
    assert figures["path_ratio"] == pytest.approx(1.0, abs=facts.cell_m / straight)
    assert figures["optimal_time_s"] == pytest.approx(
        figures["shortest_path_m"] / facts.top_speed_mps, rel=1e-3)
    # nothing near: the gap reads as its cap
    assert figures["narrowest_gap_m"] == pytest.approx(2 * GAP_CAP_GROWS * facts.grow_m,
                                                       abs=1e-3)
    assert set(figures) == {"narrowest_gap_m", "shortest_path_m", "path_ratio",
                            "optimal_time_s"}
    assert all(isinstance(v, float) for v in figures.values())


def test_a_wall_fully_across_a_closed_room_leaves_no_path():
    with pytest.raises(NoPathError, match="from start to goal"):
        difficulty(scenario(room()))


def test_a_doorway_narrower_than_the_footprint_leaves_no_path():
    width = robot_facts(SMALL).width_m  # 0.206 m
    with pytest.raises(NoPathError):
        difficulty(scenario(room(0.9 * width)))
    with pytest.raises(NoPathError):  # wider than the robot, narrower than it plus the margin
        difficulty(scenario(room(width + 0.02)))


@pytest.mark.parametrize("door_m,centre_y", [(0.4, 0.2), (0.5, -0.3), (0.8, 0.0)])
def test_a_doorway_wider_than_the_footprint_is_passed_and_its_width_measured(door_m, centre_y):
    facts = robot_facts(SMALL)
    found = assess(scenario(room(door_m, centre_y)))
    assert abs(found.difficulty["narrowest_gap_m"] - door_m) <= facts.cell_m
    assert found.difficulty["path_ratio"] >= 1.0
    # the path crosses the wall inside the doorway
    pts = found.path_m
    k = next(i for i in range(len(pts) - 1) if (pts[i, 0] - 1.0) * (pts[i + 1, 0] - 1.0) <= 0)
    (x0, y0), (x1, y1) = pts[k], pts[k + 1]
    y_cross = y0 + (1.0 - x0) * (y1 - y0) / (x1 - x0)
    assert abs(y_cross - centre_y) <= door_m / 2.0 - facts.footprint_radius_m


def test_a_box_in_the_way_is_gone_round():
    box = {"shape": "box", "x_m": 1.0, "y_m": 0.0, "size_x_m": 0.4, "size_y_m": 1.0,
           "yaw_rad": 0.3}
    figures = difficulty(scenario([box], start=(0.0, 0.0), goal=(2.0, 0.0)))
    assert figures["path_ratio"] > 1.05
    assert figures["shortest_path_m"] < 3.0


def test_a_route_goes_through_its_waypoints_in_turn():
    figures = difficulty(scenario(start=(0.0, 0.0), goal=(2.0, 0.0), waypoints=[(1.0, 1.0)]))
    assert figures["shortest_path_m"] == pytest.approx(2 * math.sqrt(2), abs=0.01)
    assert figures["path_ratio"] == pytest.approx(1.0, abs=0.01)  # against the route's line


def test_a_start_or_goal_hard_by_an_obstacle_is_refused():
    post = {"x_m": 0.0, "y_m": 0.16, "radius_m": 0.05}  # 0.11 m off
    with pytest.raises(NoPathError, match="start"):
        difficulty(scenario([post], start=(0.0, 0.0), goal=(2.0, 0.0)))
    post = {"x_m": 2.0, "y_m": -0.16, "radius_m": 0.05}
    with pytest.raises(NoPathError, match="goal"):
        difficulty(scenario([post], start=(0.0, 0.0), goal=(2.0, 0.0)))


def test_the_castor_footprint_ahead_of_the_base_is_checked_at_the_start():
    facts = robot_facts("castor_wmr")
    assert facts.footprint_offset_m > 0.3
    # a post the base clears but the footprint, centred 0.36 m ahead, would hit
    post = {"x_m": facts.footprint_offset_m + facts.grow_m + 0.05, "y_m": 0.0, "radius_m": 0.1}
    with pytest.raises(NoPathError, match="start pose"):
        difficulty(scenario([post], robot="castor_wmr", start=(0.0, 0.0), goal=(0.0, 8.0)))
    # facing away from it, the start is fine
    difficulty(scenario([post], robot="castor_wmr", start=(0.0, 0.0), goal=(0.0, 8.0),
                        heading=math.pi))
    # the generators' stricter rule wants room to turn in place
    with pytest.raises(NoPathError, match="turn in place"):
        assess(scenario([post], robot="castor_wmr", start=(0.0, 0.0), goal=(0.0, 8.0),
                        heading=math.pi), turn_in_place=True)


def test_robot_facts_come_from_the_models():
    small, big = robot_facts(SMALL), robot_facts("castor_wmr")
    assert small.footprint_radius_m == pytest.approx(0.103, abs=1e-3)
    assert small.footprint_offset_m == pytest.approx(0.0, abs=1e-6)
    assert small.top_speed_mps == pytest.approx(0.203, abs=1e-3)
    assert big.footprint_radius_m == pytest.approx(0.785, abs=1e-3)
    assert big.footprint_offset_m == pytest.approx(0.363, abs=1e-3)
    assert big.top_speed_mps == pytest.approx(1.5, abs=1e-3)
    assert small.cell_m == 0.05 and 0.1 <= big.cell_m <= 0.15
