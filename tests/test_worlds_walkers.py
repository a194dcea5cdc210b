"""The timing rule for moving obstacles: a walker that cannot be avoided is refused, one that
can is kept, and one that can be avoided by waiting gives the delay that does it."""

from __future__ import annotations

import numpy as np
import pytest

from apf_mj.experiments.scenario import scenario_from_dict
from apf_mj.experiments.worlds import NoPathError, difficulty
from apf_mj.experiments.worlds.assess import assess
from apf_mj.experiments.worlds.robots import robot_facts
from apf_mj.experiments.worlds.walkers import START_DELAYS_S, clear_start_delay_s

SMALL = "ddmr_xl430"


def corridor(*walkers):
    """A corridor 0.8 m wide from x = -0.5 to 6.5, start at the origin, goal at (3, 0)."""
    walls = [{"shape": "wall", "x_m": -0.5, "y_m": y, "x2_m": 6.5, "y2_m": y}
             for y in (-0.45, 0.45)]
    return scenario_from_dict({
        "name": "corridor", "robot": SMALL, "duration_s": 100.0,
        "goal": {"x_m": 3.0, "y_m": 0.0}, "obstacles": [*walls, *walkers]})


def person(x, y, path, speed, start_time=0.0):
    return {"x_m": x, "y_m": y, "radius_m": 0.25, "path": path, "speed_mps": speed,
            "start_time_s": start_time}


def test_a_fast_walker_head_on_in_a_corridor_is_refused():
    with pytest.raises(NoPathError, match="start delay"):
        difficulty(corridor(person(6.0, 0.0, [[-0.4, 0.0]], 1.5)))


def test_the_same_walker_walking_away_ahead_is_kept():
    found = assess(corridor(person(0.7, 0.0, [[6.0, 0.0]], 1.5)))
    assert found.start_delay_s == 0.0
    assert found.difficulty["shortest_path_m"] == pytest.approx(3.0, abs=0.01)


def test_a_crossing_timed_to_hit_is_avoided_by_waiting():
    facts = robot_facts(SMALL)
    # the robot at top speed is at x = 1.5 at t = 1.5 / v; the person crosses there then
    t_hit = 1.5 / facts.top_speed_mps
    walker = person(1.5, -3.0, [[1.5, 3.0]], 1.0, start_time=t_hit - 3.0)
    data = {"name": "cross", "robot": SMALL, "duration_s": 100.0,
            "goal": {"x_m": 3.0, "y_m": 0.0}, "obstacles": [walker]}
    found = assess(scenario_from_dict(data))
    assert found.start_delay_s is not None and found.start_delay_s > 0.0
    # with no delay allowed, it is refused
    poly = np.array([[0.0, 0.0], [3.0, 0.0]])
    kw = {"footprint_radius_m": facts.footprint_radius_m, "footprint_offset_m": 0.0,
          "speed_mps": facts.top_speed_mps, "margin_m": facts.margin_m}
    obstacle = scenario_from_dict(data).obstacles[0]
    assert clear_start_delay_s([obstacle], poly, delays_s=(0.0,), **kw) is None
    assert clear_start_delay_s([obstacle], poly, **kw) == found.start_delay_s
    assert found.start_delay_s in START_DELAYS_S


def test_a_walker_that_stops_on_the_goal_is_refused():
    data = {"name": "stand", "robot": SMALL, "duration_s": 100.0,
            "goal": {"x_m": 3.0, "y_m": 0.0},
            "obstacles": [person(3.0, -3.0, [[3.0, 0.1]], 1.0, start_time=40.0)]}
    with pytest.raises(NoPathError):
        difficulty(scenario_from_dict(data))


def test_a_looping_walker_is_checked_over_its_period():
    # it loops across the goal every few seconds: the robot standing there is hit
    walker = person(3.0, -2.0, [[3.0, 2.0]], 1.0) | {"path_mode": "loop"}
    data = {"name": "loop", "robot": SMALL, "duration_s": 100.0,
            "goal": {"x_m": 3.0, "y_m": 0.6}, "obstacles": [walker]}
    with pytest.raises(NoPathError):
        difficulty(scenario_from_dict(data))
