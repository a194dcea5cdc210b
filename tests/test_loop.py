"""The closed loop (apf_mj.sim.driver.run_loop): ticks, the duration bound, commands to the servos,
the trace, failures (the robot's, the physics', the controller's) and interruption."""

from __future__ import annotations

import math
import signal

import mujoco
import numpy as np
import pytest
from helpers import FAULTS, FaultyController

from apf_mj.control.interface import Command
from apf_mj.sim.actuators import RPM_TO_RADPS, quantize_velocity
from apf_mj.sim.config import LoopConfig
from apf_mj.sim.driver import run_loop
from apf_mj.sim.kinematics import twist_from_wheel_speeds, wheel_speeds
from apf_mj.sim.trace import MODE_CODES, TRACE_COLUMNS
from apf_mj.tools.drive import ConstantWheels


@pytest.fixture()
def world():
    from apf_mj.sim.scene import build_world

    return build_world("ddmr_xl430")


def _wheels(left=3.0, right=3.0):
    return ConstantWheels(left, right)


class Script:
    """Answers ``answer(n, obs)`` at its n-th step (0-based)."""

    def __init__(self, answer) -> None:
        self.answer = answer
        self.n = 0

    def reset(self, task) -> None:
        self.n = 0

    def step(self, obs):
        cmd = self.answer(self.n, obs)
        self.n += 1
        return cmd


# --- ticks and bounds ---


def test_one_row_per_tick_and_the_duration_is_a_hard_bound(world):
    result = run_loop(world, LoopConfig(duration_s=2.0, ctrl_dt_s=0.02), _wheels())
    tr = result.trace
    assert tr.data.shape == (101, len(TRACE_COLUMNS))
    np.testing.assert_allclose(np.diff(tr["t_s"]), 0.02)
    assert result.measures["sim_time_s"] == pytest.approx(2.0)
    assert tr.qpos.shape == (101, world.model.nq)
    assert result.measures["failure"] is None and result.measures["mujoco_warnings"] == 0


def test_a_run_longer_than_the_first_trace_arrays_keeps_every_row(world):
    result = run_loop(world, LoopConfig(duration_s=90.0), _wheels(2.0, 1.8))
    tr = result.trace
    assert len(tr) == 4501 and tr.qpos.shape == (4501, world.model.nq)
    np.testing.assert_allclose(tr["t_s"], np.arange(4501) * 0.02, atol=1e-9)
    assert np.all(tr.qpos[:, 3:7].any(axis=1))  # every row holds a real quaternion
    assert result.measures["mujoco_warnings"] == 0


def test_encoder_columns_are_integers_and_the_estimate_starts_at_the_start(world):
    cfg = LoopConfig(duration_s=1.0, start=(1.0, -2.0, 0.5))
    tr = run_loop(world, cfg, _wheels()).trace
    assert np.all(tr["left_counts"] == np.round(tr["left_counts"]))
    assert tr["est_x_m"][0] == 1.0 and tr["est_y_m"][0] == -2.0
    assert tr["x_m"][0] == pytest.approx(1.0) and tr["heading_rad"][0] == pytest.approx(0.5)


def test_the_tick_hook_sees_every_row(world):
    seen: list[int] = []  # the row each tick recorded
    result = run_loop(world, LoopConfig(duration_s=1.0), _wheels(),
                      on_tick=lambda sim: seen.append(sim.recorder.count - 1))
    assert seen == list(range(len(result.trace)))


def test_a_given_mjdata_is_the_one_stepped(world):
    data = mujoco.MjData(world.model)
    result = run_loop(world, LoopConfig(duration_s=1.0), _wheels(), data=data)
    assert data.time == pytest.approx(1.0) == result.measures["sim_time_s"]
    assert result.measures["true_pose"][0] == pytest.approx(float(data.qpos[0]))


def test_same_seed_identical_different_seed_differs(world):
    config = LoopConfig(duration_s=2.0, gyro_noise_std_radps=0.01, seed=4)
    a = run_loop(world, config, _wheels(3.0, 2.0))
    b = run_loop(world, config, _wheels(3.0, 2.0))
    c = run_loop(world, LoopConfig(duration_s=2.0, gyro_noise_std_radps=0.01, seed=5),
                 _wheels(3.0, 2.0))
    assert np.array_equal(a.trace.data, b.trace.data, equal_nan=True)
    assert a.measures["odometry_pose"] == b.measures["odometry_pose"]
    assert not np.array_equal(a.trace["gyro_radps"], c.trace["gyro_radps"])
    np.testing.assert_array_equal(a.trace["x_m"], c.trace["x_m"])  # noise only in the estimate


# --- commands to the servos ---


def test_wheel_commands_drive_the_wheels_directly(world):
    h = world.handles
    left, right = 2.0, -1.3
    tr = run_loop(world, LoopConfig(duration_s=1.0),
                  lambda obs: Command(left_radps=left, right_radps=right)).trace
    assert np.all(tr["left_cmd_rpm"] == quantize_velocity(left).rpm)
    assert np.all(tr["right_cmd_rpm"] == quantize_velocity(right).rpm)
    v, omega = twist_from_wheel_speeds(left, right, h.wheel_radius_m, h.half_track_m)
    np.testing.assert_allclose(tr["v_cmd_mps"], v, rtol=1e-12)
    np.testing.assert_allclose(tr["omega_cmd_radps"], omega, rtol=1e-12)
    # the wheels follow: measured speed (Present Velocity) near the command after spin-up
    late = tr["t_s"] > 0.5
    assert np.abs(tr["left_rpm"][late] - left / RPM_TO_RADPS).max() < 0.5
    assert np.abs(tr["right_rpm"][late] - right / RPM_TO_RADPS).max() < 0.5


def test_a_twist_within_the_servos_reach_is_eq_7_quantised(world):
    h = world.handles
    v, omega = 0.05, 0.3
    tr = run_loop(world, LoopConfig(duration_s=0.2),
                  lambda obs: Command(v_mps=v, omega_radps=omega)).trace
    left, right = wheel_speeds(v, omega, h.wheel_radius_m, h.half_track_m)
    assert np.all(tr["left_cmd_rpm"] == quantize_velocity(left).rpm)
    assert np.all(tr["right_cmd_rpm"] == quantize_velocity(right).rpm)
    assert np.all(tr["v_cmd_mps"] == v) and np.all(tr["omega_cmd_radps"] == omega)


@pytest.mark.parametrize(("v", "omega"), [(1.0, 2.0), (0.3, 0.0), (-0.5, 1.0), (0.0, -9.0),
                                          (0.15, -1.5), (1e6, 1e3)])
def test_a_twist_beyond_the_servos_is_scaled_to_the_top_wheel_speed(world, v, omega):
    """Both wheels scaled by one factor (their ratio, hence the path's curvature, kept); the
    faster wheel at top_wheel_radps (the motor's no-load speed, under the register limit)."""
    h = world.handles
    r, b = h.wheel_radius_m, h.half_track_m
    raw_left, raw_right = (v - b * omega) / r, (v + b * omega) / r
    fastest = max(abs(raw_left), abs(raw_right))
    assert fastest > h.top_wheel_radps  # the case really saturates
    tr = run_loop(world, LoopConfig(duration_s=0.1),
                  lambda obs: Command(v_mps=v, omega_radps=omega)).trace
    cmd_l, cmd_r = tr["left_cmd_rpm"], tr["right_cmd_rpm"]
    top_rpm = quantize_velocity(h.top_wheel_radps).rpm
    assert top_rpm == pytest.approx(57.0, abs=0.229)
    assert top_rpm < quantize_velocity(h.servo_limit_radps).rpm  # below the register's limit
    faster, slower, raw_fast, raw_slow = ((cmd_r, cmd_l, raw_right, raw_left)
                                          if abs(raw_right) >= abs(raw_left)
                                          else (cmd_l, cmd_r, raw_left, raw_right))
    assert np.all(faster == math.copysign(top_rpm, raw_fast))
    # the slower wheel keeps the ratio, to within the servo's unit
    expected_slow = raw_slow * h.top_wheel_radps / fastest / RPM_TO_RADPS
    assert np.all(np.abs(slower - expected_slow) <= 0.229 / 2 + 1e-9)
    # the trace's v and omega are what the controller asked for
    assert np.all(tr["v_cmd_mps"] == v) and np.all(tr["omega_cmd_radps"] == omega)


def test_wheel_commands_beyond_the_register_are_clamped_to_it(world):
    tr = run_loop(world, LoopConfig(duration_s=0.1),
                  lambda obs: Command(left_radps=100.0, right_radps=-100.0)).trace
    assert np.all(tr["left_cmd_rpm"] == quantize_velocity(100.0).rpm)
    assert np.all(tr["left_cmd_rpm"] == pytest.approx(265 * 0.229))
    assert np.all(tr["right_cmd_rpm"] == pytest.approx(-265 * 0.229))


def test_numpy_and_integer_numbers_are_commands(world):
    result = run_loop(world, LoopConfig(duration_s=0.5), lambda obs: Command(
        v_mps=np.float32(0.05), omega_radps=np.int64(0), force_xy=(1, np.float64(2.5))))
    assert result.measures["failure"] is None
    assert np.all(result.trace["v_cmd_mps"] == np.float64(np.float32(0.05)))
    assert np.all(result.trace["force_x"] == 1.0) and np.all(result.trace["force_y"] == 2.5)


# --- what reaches the trace ---


def test_a_controllers_own_modes_get_codes_in_the_trace(world):
    names = ("cruise", "drive", "turn", "cruise", "hover")

    def law(n, obs):
        return Command(v_mps=0.05, omega_radps=0.0, mode=names[n % len(names)])

    tr = run_loop(world, LoopConfig(duration_s=0.3), Script(law)).trace
    assert tr.modes == (*MODE_CODES, "cruise", "turn", "hover")
    assert tr.modes[:4] == ("open_loop", "drive", "escape", "arrived")
    assert tr.mode_names() == [names[n % len(names)] for n in range(len(tr))]
    assert list(tr["mode"][:5]) == [4, MODE_CODES["drive"], 5, 4, 6]


def test_force_and_events_reach_the_trace(world):
    def law(n, obs):
        events = ("halfway",) if n == 10 else ("a", "b") if n == 20 else ()
        force = None if n % 2 else (0.5 * n, -1.0)
        return Command(v_mps=0.05, omega_radps=0.0, force_xy=force, events=events)

    tr = run_loop(world, LoopConfig(duration_s=0.6), Script(law)).trace
    even = np.arange(len(tr)) % 2 == 0
    np.testing.assert_array_equal(tr["force_x"][even], 0.5 * np.arange(len(tr))[even])
    assert np.all(tr["force_y"][even] == -1.0)
    assert np.isnan(tr["force_x"][~even]).all() and np.isnan(tr["force_y"][~even]).all()
    assert [text for _, text in tr.events] == ["halfway", "a", "b"]
    assert [t for t, _ in tr.events] == pytest.approx([0.2, 0.4, 0.4])


def test_done_ends_the_run_once_the_wheels_stop(world):
    def law(n, obs):
        if obs.t_s >= 0.5:
            return Command(v_mps=0.0, omega_radps=0.0, mode="arrived", done=True)
        return Command(v_mps=0.1, omega_radps=0.0)

    result = run_loop(world, LoopConfig(duration_s=10.0, settle_s=1.0), Script(law))
    m = result.measures
    assert m["arrived"] and m["arrival_time_s"] == pytest.approx(0.5)
    assert 0.5 < m["sim_time_s"] <= 1.5 + 1e-9
    assert m["failure"] is None


def test_waypoints_are_the_target_in_turn(world):
    config = LoopConfig(duration_s=3.0, goal_xy=(2.0, 0.0), waypoints=((0.1, 0.0, 0.02),))
    seen = []

    def law(obs):
        seen.append(obs.target)
        return Command(v_mps=0.1, omega_radps=0.0)

    tr = run_loop(world, config, law).trace
    assert seen[0].index == 0 and not seen[0].is_goal and seen[0][:2] == (0.1, 0.0)
    assert seen[-1].index == 1 and seen[-1].is_goal and seen[-1][:2] == (2.0, 0.0)
    switch = next(i for i, target in enumerate(seen) if target.index == 1)
    assert tr["est_x_m"][switch] > 0.08 and tr["est_x_m"][switch - 1] <= 0.08 + 1e-6
    assert [text for _, text in tr.events] == ["waypoint 0 reached"]
    assert tr.events[0][0] == pytest.approx(tr["t_s"][switch])


# --- failures of the robot and the physics ---


def test_a_robot_that_leaves_the_floor_ends_the_run_with_a_failure(world):
    world.model.opt.gravity[:] = (0.0, 0.0, 9.81)  # falls upwards
    try:
        result = run_loop(world, LoopConfig(duration_s=10.0), _wheels())
    finally:
        world.model.opt.gravity[:] = (0.0, 0.0, -9.81)
    assert result.measures["failure"]["code"] == "left_floor"
    assert result.measures["sim_time_s"] < 10.0


def test_a_physics_warning_ends_the_run(world):
    world.model.opt.gravity[:] = (0.0, 0.0, -1e30)  # diverges at once
    try:
        result = run_loop(world, LoopConfig(duration_s=2.0), _wheels())
    finally:
        world.model.opt.gravity[:] = (0.0, 0.0, -9.81)
    failure = result.measures["failure"]
    assert failure["code"] == "physics_warning"
    assert "mjWARN_BADQACC" in failure["text"]
    assert result.measures["mujoco_warnings"] >= 1


def test_an_interrupt_from_the_controller_keeps_the_trace_so_far(world):
    def law(n, obs):
        if n >= 50:
            raise KeyboardInterrupt
        return Command(left_radps=2.0, right_radps=2.0)

    result = run_loop(world, LoopConfig(duration_s=100.0), Script(law))
    assert result.measures["failure"]["code"] == "interrupted"
    assert len(result.trace) == 50
    assert np.all(np.isfinite(result.trace["x_m"]))


def test_an_interrupt_between_ticks_keeps_the_trace_so_far(world):
    """SIGINT's KeyboardInterrupt (here from an alarm) reaches the loop mid-run."""

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 0.3)
    try:
        result = run_loop(world, LoopConfig(duration_s=5000.0), _wheels(3.0, 2.0))
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
    assert result.measures["failure"]["code"] == "interrupted"
    rows = len(result.trace)
    assert 0 < rows < 250_001
    assert np.all(np.isfinite(result.trace.data[:, :16]))
    assert np.all(result.trace.qpos[:, 3:7].any(axis=1))


# --- the controller's faults ---


@pytest.mark.parametrize("fault", FAULTS)
def test_a_faulty_controller_ends_the_run_naming_the_tick(world, fault):
    result = run_loop(world, LoopConfig(duration_s=2.0), FaultyController(fault, at=50))
    failure = result.measures["failure"]
    assert failure["code"] == "controller_error"
    text = failure["text"]
    assert "tick 49" in text and "t = 0.98 s" in text  # the 50th step is tick 49
    assert "\n" not in text
    if fault == "raise":
        assert "ControllerFault: deliberate fault" in text
    if fault == "raise_key_error":
        assert "KeyError" in text
    # the trace holds every tick before the fault, and only those
    tr = result.trace
    assert len(tr) == 49 and tr.qpos.shape[0] == 49
    assert tr["t_s"][-1] == pytest.approx(0.96)
    assert np.all(np.isfinite(tr.data[:, :16]))
    assert result.measures["sim_time_s"] == pytest.approx(0.98)


@pytest.mark.parametrize("fault", ["raise", "none", "nan_v"])
def test_a_fault_at_the_first_step_leaves_an_empty_trace(world, fault):
    result = run_loop(world, LoopConfig(duration_s=2.0), FaultyController(fault, at=1))
    assert result.measures["failure"]["code"] == "controller_error"
    assert "tick 0 " in result.measures["failure"]["text"]
    assert len(result.trace) == 0
    assert result.measures["path_length_m"] == 0.0 and result.measures["max_wheel_rpm"] == 0.0


def test_a_controller_whose_reset_raises_fails_at_tick_0(world):
    result = run_loop(world, LoopConfig(duration_s=2.0), FaultyController("reset"))
    failure = result.measures["failure"]
    assert failure["code"] == "controller_error"
    assert "reset(task) raised ControllerFault: reset refused" in failure["text"]
    assert "tick 0 " in failure["text"]
    assert len(result.trace) == 0 and result.measures["sim_time_s"] == 0.0


def test_a_fault_after_the_last_tick_is_never_seen(world):
    result = run_loop(world, LoopConfig(duration_s=0.5), FaultyController("raise", at=27))
    assert result.measures["failure"] is None and len(result.trace) == 26
