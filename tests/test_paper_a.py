"""Paper A through the full simulation, checked from the trace: Eqs. 7-9 and 12-13, the walking
person's speed and the clearance kept from them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apf_mj.control.controllers import DistanceVectorParams
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim.actuators import RPM_TO_RADPS
from apf_mj.sim.simulation import robot_info

PERSON = "scenarios/paper_a_person.toml"
ROUTE = "scenarios/paper_a_warehouse_route.toml"


@pytest.fixture(scope="module")
def free_space():
    """Paper A's start and goal with nobody about."""
    s = load_scenario(PERSON, ["duration_s=45"])
    s = s.replace(["obstacles=[]"]) if s.obstacles else s
    return run_scenario(s)


@pytest.fixture(scope="module")
def person():
    return run_scenario(load_scenario(PERSON))


def _params(result):
    """The run's parameters, the keys left unset as they resolve for its robot (paper A's)."""
    return result.scenario.controller.params.for_robot(robot_info(result.world))


def _driving(tr):
    return np.array(tr.mode_names()) == "drive"


def test_speed_is_v_max_outside_the_docking_radius_and_linear_inside(free_space):
    params = _params(free_space)
    tr = free_space.trace
    gx, gy = free_space.scenario.goal.x_m, free_space.scenario.goal.y_m
    d_g = np.hypot(gx - tr["est_x_m"], gy - tr["est_y_m"])  # from the estimate, never the truth
    drive = _driving(tr)
    outside = drive & (d_g > params.docking_radius_m)
    inside = drive & (d_g <= params.docking_radius_m)
    assert outside.sum() > 100 and inside.sum() > 10
    np.testing.assert_allclose(tr["v_cmd_mps"][outside], params.v_max_mps)
    np.testing.assert_allclose(tr["v_cmd_mps"][inside],
                               params.v_max_mps * d_g[inside] / params.docking_radius_m)


def test_yaw_rate_is_omega_max_sin_theta_e(free_space):
    params = _params(free_space)
    tr = free_space.trace
    gx, gy = free_space.scenario.goal.x_m, free_space.scenario.goal.y_m
    theta_e = np.arctan2(gy - tr["est_y_m"], gx - tr["est_x_m"]) - tr["est_heading_rad"]
    drive = _driving(tr)
    np.testing.assert_allclose(tr["omega_cmd_radps"][drive],
                               params.omega_max_radps * np.sin(theta_e[drive]), atol=1e-12)
    assert np.abs(tr["omega_cmd_radps"]).max() <= params.omega_max_radps + 1e-12


def test_wheel_commands_follow_eq_7_within_the_servo_resolution(free_space):
    h = free_space.world.handles
    tr = free_space.trace
    v, w = tr["v_cmd_mps"], tr["omega_cmd_radps"]
    right = (v + h.half_track_m * w) / h.wheel_radius_m
    left = (v - h.half_track_m * w) / h.wheel_radius_m
    within = np.maximum(np.abs(left), np.abs(right)) <= h.servo_limit_radps
    assert within.mean() > 0.9
    half_unit = 0.5 * h.servo.unit_rpm + 1e-9
    assert np.all(np.abs(tr["right_cmd_rpm"][within] - right[within] / RPM_TO_RADPS) <= half_unit)
    assert np.all(np.abs(tr["left_cmd_rpm"][within] - left[within] / RPM_TO_RADPS) <= half_unit)
    # and the real robot follows: true speed close to the command once under way
    t = tr["t_s"]
    speed = np.hypot(np.gradient(tr["x_m"], t), np.gradient(tr["y_m"], t))
    steady = (t > 5) & (np.abs(w) < 0.05) & _driving(tr)
    assert steady.sum() > 50
    assert np.median(np.abs(speed[steady] - v[steady])) < 0.02


def test_free_space_run_reaches_the_goal(free_space):
    assert free_space.passed, free_space.summary["failure"]
    assert isinstance(free_space.scenario.controller.params, DistanceVectorParams)
    assert free_space.summary["controller"] == "distance_vector"
    assert [e["event"] for e in free_space.summary["events"]] == ["goal reached"]
    modes = free_space.trace.mode_names()
    assert modes[-1] == "arrived" and "escape" not in modes  # paper A's law has no escape


def test_the_person_walks_at_speed_mps(person):
    tr = person.trace
    xy = tr.mocap_pos[:, person.world.obstacle_mocap[0], :2]
    t = tr["t_s"]
    step = np.hypot(*np.diff(xy, axis=0).T) / np.diff(t)
    o = person.scenario.obstacles[0]
    end = o.start_time_s + o.walker().length_m / o.speed_mps
    walking = (t[:-1] >= o.start_time_s) & (t[1:] <= end)
    assert walking.sum() > 100
    np.testing.assert_allclose(step[walking], o.speed_mps, rtol=1e-6)


def test_the_robot_keeps_positive_clearance_from_the_walking_person(person):
    s = person.summary
    assert s["collisions"] == 0
    assert s["min_clearance_m"] > 0.0
    assert s["reached"]


def test_without_the_repulsive_field_the_person_walks_into_the_robot():
    result = run_scenario(load_scenario(PERSON, ["controller.eta=1e-6"]))
    assert result.summary["collisions"] >= 1
    assert result.summary["min_clearance_m"] < 0.0


def test_either_controller_runs_on_either_robot():
    b_on_a = load_scenario("scenarios/paper_b_env1.toml",
                           ["robot=castor_wmr", "duration_s=5", "obstacles=[]"])
    a_on_b = load_scenario(PERSON, ["robot=ddmr_xl430", "duration_s=5", "obstacles=[]",
                                    "controller.v_max_mps=0.15"])
    for s in (b_on_a, a_on_b):
        r = run_scenario(s)
        assert r.summary["failure"] is None or r.summary["failure"]["code"] == "timeout"
        assert r.summary["path_length_m"] > 0.1
        assert r.summary["mujoco_warnings"] == 0
    assert math.isfinite(r.summary["final_goal_error_m"])


def test_waypoint_route_is_followed_in_order_without_stopping():
    """Paper A's proposal: a long route as consecutive goal points; the testbed switches the
    target once the estimate is within a waypoint's tolerance, the robot stops at the goal only."""
    result = run_scenario(load_scenario(ROUTE))
    assert result.passed, result.summary["failure"]
    s = result.scenario
    events = result.summary["events"]
    n = len(s.waypoints)
    assert [e["event"] for e in events] == [f"waypoint {i} reached" for i in range(n)] + [
        "goal reached"]
    tr = result.trace
    t = tr["t_s"]
    for (wx, wy, tol), e in zip(s.route, events[:n], strict=True):
        row = int(np.argmin(np.abs(t - e["t_s"])))
        assert np.hypot(tr["est_x_m"][row] - wx, tr["est_y_m"][row] - wy) < tol
        assert np.hypot(tr["est_x_m"][row - 1] - wx, tr["est_y_m"][row - 1] - wy) >= tol
        assert tr["v_cmd_mps"][row] > 0.0  # drives on
    modes = np.array(tr.mode_names())
    first_stop = int(np.argmax(modes == "arrived"))
    assert t[first_stop] == pytest.approx(events[-1]["t_s"])
    assert np.all(modes[:first_stop] == "drive")
