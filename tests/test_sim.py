"""The closed loop: tick bookkeeping, hard duration bound, failures and interruption."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from apf_mj.scene import build_world
from apf_mj.sim import TRACE_COLUMNS, ConstantWheelPolicy, LoopConfig, PolicyOutput, run_loop


@pytest.fixture()
def world():
    return build_world("ddmr_xl430")


def _policy(world, left=3.0, right=3.0):
    h = world.handles
    return ConstantWheelPolicy(left, right, h.wheel_radius_m, h.half_track_m)


def test_one_row_per_tick_and_the_duration_is_a_hard_bound(world):
    result = run_loop(world, LoopConfig(duration_s=2.0, ctrl_dt_s=0.02), _policy(world))
    tr = result.trace
    assert tr.data.shape == (101, len(TRACE_COLUMNS))
    np.testing.assert_allclose(np.diff(tr["t_s"]), 0.02)
    assert result.measures["sim_time_s"] == pytest.approx(2.0)
    assert tr.qpos.shape == (101, world.model.nq)
    assert result.measures["failure"] is None and result.measures["mujoco_warnings"] == 0


def test_encoder_columns_are_integers_and_the_estimate_starts_at_the_start(world):
    cfg = LoopConfig(duration_s=1.0, start=(1.0, -2.0, 0.5))
    tr = run_loop(world, cfg, _policy(world)).trace
    assert np.all(tr["left_counts"] == np.round(tr["left_counts"]))
    assert tr["est_x_m"][0] == 1.0 and tr["est_y_m"][0] == -2.0
    assert tr["x_m"][0] == pytest.approx(1.0) and tr["heading_rad"][0] == pytest.approx(0.5)


def test_a_robot_that_leaves_the_floor_ends_the_run_with_a_failure(world):
    world.model.opt.gravity[:] = (0.0, 0.0, 9.81)  # falls upwards
    try:
        result = run_loop(world, LoopConfig(duration_s=10.0), _policy(world))
    finally:
        world.model.opt.gravity[:] = (0.0, 0.0, -9.81)
    assert result.measures["failure"]["code"] == "left_floor"
    assert result.measures["sim_time_s"] < 10.0


def test_an_interrupt_keeps_the_trace_so_far(world):
    class Interrupting:
        def reset(self):
            self.n = 0

        def __call__(self, t, x, y, th):
            self.n += 1
            if self.n > 50:
                raise KeyboardInterrupt
            return PolicyOutput(2.0, 2.0, 0.0, 0.0)

    result = run_loop(world, LoopConfig(duration_s=100.0), Interrupting())
    assert result.measures["failure"]["code"] == "interrupted"
    assert len(result.trace) == 50
    assert np.all(np.isfinite(result.trace["x_m"]))


def test_nan_commands_are_a_stop_not_a_crash(world):
    class Nan:
        def reset(self):
            pass

        def __call__(self, t, x, y, th):
            return PolicyOutput(math.nan, math.inf, 0.0, 0.0)

    result = run_loop(world, LoopConfig(duration_s=1.0), Nan())
    assert result.measures["failure"] is None
    assert np.all(result.trace["left_cmd_rpm"] == 0.0)


def test_moving_obstacles_reach_a_policy_by_move_obstacle_or_set_obstacles_alike():
    """run_loop tells a policy of each mover with move_obstacle when it has the method, else all
    centres with set_obstacles: both give the same run, bit for bit."""
    from apf_mj.runner import loop_config, make_policy
    from apf_mj.scenario import load_scenario
    from apf_mj.scene import WorldCache

    scenario = load_scenario(Path(__file__).resolve().parent.parent / "scenarios"
                             / "paper_a_person.toml", ["duration_s=12"])
    world = WorldCache().get(scenario.robot, scenario.obstacles,
                             (scenario.goal.x_m, scenario.goal.y_m), scenario.goal.tolerance_m)

    class AllCentres:
        """The policy without move_obstacle."""

        def __init__(self, inner):
            self.inner = inner
            self.calls = 0

        def reset(self):
            self.inner.reset()

        def set_obstacles(self, xy):
            self.calls += 1
            self.inner.set_obstacles(xy)

        def __call__(self, *args):
            return self.inner(*args)

    config = loop_config(scenario)
    direct = run_loop(world, config, make_policy(scenario, world)).trace
    wrapped = AllCentres(make_policy(scenario, world))
    via_all = run_loop(world, config, wrapped).trace
    assert wrapped.calls == len(via_all)
    np.testing.assert_array_equal(direct.data, via_all.data)
    assert np.ptp(direct.mocap_pos[:, 0, :2], axis=0).max() > 1.0  # the person did walk
