"""Scenario runs: the summary contract, ground-truth verdicts, world reuse, determinism."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from apf_mj.runner import SUMMARY_KEYS, run_scenario
from apf_mj.scenario import ScenarioError, load_scenario, parse_scenario
from apf_mj.scene import WorldCache
from apf_mj.sim import MODE_CODES

MINIMAL = """
name = "minimal"
robot = "ddmr_xl430"
duration_s = 40.0
[goal]
x_m = 1.0
y_m = 0.5
"""


@pytest.fixture(scope="module")
def env1():
    return run_scenario(load_scenario("scenarios/paper_b_env1.toml"))


def test_summary_has_the_contract_keys(env1):
    for key in SUMMARY_KEYS:
        assert key in env1.summary
    assert env1.summary["scenario"]["name"] == "paper-b-env1"
    assert env1.summary["scenario"]["controller"]["kind"] == "apf_force"


def test_env1_is_reached_by_ground_truth(env1):
    s = env1.summary
    assert s["reached"] is True
    x, y, _ = s["final_true_pose"]
    assert math.hypot(1.5 - x, y) == pytest.approx(s["final_goal_error_m"])
    assert s["final_goal_error_m"] <= 0.1
    assert s["collisions"] == 0
    assert s["min_clearance_m"] > 0.0
    assert s["time_to_goal_s"] is not None and s["time_to_goal_s"] < s["sim_time_s"] + 1e-9
    assert s["real_time_factor"] > 10


def test_env1_needed_the_stall_escape_and_the_robot_stopped(env1):
    events = [e["event"] for e in env1.summary["events"]]
    assert "stall detected" in events and "escape engaged" in events
    assert events[-1] == "goal reached"
    tr = env1.trace
    arrived = tr["mode"] == MODE_CODES["arrived"]
    assert arrived.any()
    # 0 rpm commanded once within the tolerance
    assert np.all(tr["left_cmd_rpm"][arrived] == 0) and np.all(tr["right_cmd_rpm"][arrived] == 0)


def test_clearance_is_measured_from_the_true_footprint(env1):
    tr = env1.trace
    r = env1.world.handles.footprint_radius_m
    centre = np.hypot(tr["x_m"] - 0.5, tr["y_m"] - 0.0)
    expected = centre - r - env1.world.obstacle_radius_m[0]
    np.testing.assert_allclose(tr["clearance_m"], expected)
    assert env1.summary["min_clearance_m"] == pytest.approx(expected.min())


def test_controller_never_sees_ground_truth_estimate_differs_from_truth(env1):
    tr = env1.trace
    assert not np.array_equal(tr["est_x_m"], tr["x_m"])
    assert env1.summary["odometry_error_m"] > 0


def test_a_file_with_only_the_contract_keys_runs_well():
    s = parse_scenario(MINIMAL, "minimal.toml")
    result = run_scenario(s)
    assert result.passed, result.summary["failure"]


def test_wheel_commands_respect_the_servo_limit(env1):
    tr = env1.trace
    assert np.abs(tr["left_cmd_rpm"]).max() <= 265 * 0.229 + 1e-9
    assert env1.summary["max_wheel_rpm"] <= 57.0 + 0.229


def test_driving_into_an_obstacle_is_a_collision_seen_by_mujoco():
    text = MINIMAL.replace("y_m = 0.5", "y_m = 0.0") + """
[controller]
k_rep = 1e-9
safe_distance_m = 0.01
stall_window_s = 100.0
[[obstacles]]
x_m = 0.5
y_m = 0.0
radius_m = 0.05
"""
    result = run_scenario(parse_scenario(text, "crash.toml"))
    assert result.summary["collisions"] >= 1
    assert result.summary["min_clearance_m"] < 0.0
    assert not result.passed
    assert result.summary["failure"]["code"] in ("collision",)


def test_a_start_overlapping_an_obstacle_is_a_scenario_error():
    text = MINIMAL + "[[obstacles]]\nx_m = 0.1\ny_m = 0.0\nradius_m = 0.0\n"
    with pytest.raises(ScenarioError, match="start"):
        run_scenario(parse_scenario(text, "overlap.toml"))


def test_controller_only_changes_reuse_the_compiled_world():
    cache = WorldCache()
    base = load_scenario("scenarios/paper_b_env2.toml", ["duration_s=2"])
    first = run_scenario(base, cache)
    second = run_scenario(base.replace(["controller.k_att=2.0", "floor.friction=0.5",
                                        "seed=3"]), cache)
    assert len(cache) == 1
    assert first.world is second.world
    assert second.world.model.geom_friction[second.world.floor_geom, 0] == 0.5
    third = run_scenario(base.replace(["obstacles.0.y_m=0.05"]), cache)
    assert len(cache) == 2 and third.world is not first.world


def test_same_seed_identical_different_seed_differs():
    s = load_scenario("scenarios/paper_b_env4.toml", ["duration_s=10"])
    a, b = run_scenario(s), run_scenario(s)
    c = run_scenario(s.replace(["seed=9"]))
    np.testing.assert_array_equal(a.trace.data, b.trace.data)
    drop = ("wall_time_s", "real_time_factor")
    assert {k: v for k, v in a.summary.items() if k not in drop} == \
        {k: v for k, v in b.summary.items() if k not in drop}
    assert not np.array_equal(a.trace.data, c.trace.data)


def test_model_xml_is_the_compiled_world_and_loads(env1, tmp_path):
    text = env1.world.to_xml()
    model = mujoco.MjModel.from_xml_string(text)
    assert model.ngeom == env1.world.model.ngeom
    assert model.opt.timestep == pytest.approx(0.005)
    obstacle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle_0")
    assert obstacle >= 0


def test_a_robot_that_stops_moving_ends_the_run_early_as_stuck():
    # nearly no attraction: the robot creeps so slowly it never moves 1 cm in the window
    s = parse_scenario(MINIMAL, "stuck.toml").replace(
        ["duration_s=600", "controller.speed_gain_mps=1e-6", "sim.stuck_timeout_s=5"])
    result = run_scenario(s)
    assert result.summary["failure"]["code"] == "stuck"
    assert result.summary["sim_time_s"] < 10.0
    assert not result.passed


def test_runs_beyond_the_step_limit_are_refused_up_front():
    with pytest.raises(ScenarioError, match="physics steps"):
        parse_scenario(MINIMAL.replace("duration_s = 40.0", "duration_s = 3600.0"), "long.toml",
                       ["sim.physics_dt_s=0.0001", "sim.ctrl_dt_s=0.001"])


def test_the_largest_supported_world_runs():
    """1000 obstacles (the limit) compile and run; the 1001st is refused (tests/test_scenario)."""
    rng = np.random.default_rng(0)
    angle = rng.uniform(0, 2 * np.pi, 1000)
    radius = rng.uniform(3, 30, 1000)
    extra = [f"obstacles.{i}={{x_m = {r * np.cos(a):.3f}, y_m = {r * np.sin(a):.3f}, "
             f"radius_m = 0.05}}" for i, (a, r) in enumerate(zip(angle, radius, strict=True))]
    s = parse_scenario(MINIMAL, "big.toml", ["duration_s=1"] + extra)
    assert len(s.obstacles) == 1000
    result = run_scenario(s)
    assert result.summary["failure"]["code"] == "timeout"
    assert result.summary["min_clearance_m"] > 2.0
    assert result.summary["mujoco_warnings"] == 0
    assert len(result.world.obstacle_geoms) == 1000


@pytest.mark.parametrize("env", [1, 3])
def test_the_symmetric_traps_are_escaped_without_any_noise(env):
    s = load_scenario(f"scenarios/paper_b_env{env}.toml",
                      ["sensors.gyro_noise_std_radps=0.0", "sensors.gyro_bias_radps=0.0"])
    result = run_scenario(s)
    events = [e["event"] for e in result.summary["events"]]
    assert "escape engaged" in events
    assert result.passed, result.summary["failure"]
    assert result.summary["min_clearance_m"] >= 0.02
