"""What a controller sees and returns: Observation, Task, MapObstacle, Command, Controller."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from apf_mj.control.factory import make_controller
from apf_mj.control.interface import (
    NO_EVENTS,
    Command,
    Controller,
    MapObstacle,
    Observation,
    Pose,
    RobotInfo,
    Target,
    Task,
)
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim.config import LoopConfig
from apf_mj.sim.driver import run_loop
from apf_mj.sim.scene import WorldCache

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
STOP = Command(v_mps=0.0, omega_radps=0.0)


class Recorder:
    """Wraps a controller (default: standing still) and keeps the task and every observation."""

    def __init__(self, inner=None) -> None:
        self.inner = inner
        self.task: Task | None = None
        self.seen: list[Observation] = []
        self.resets = 0

    def reset(self, task: Task) -> None:
        self.resets += 1
        self.task = task
        if self.inner is not None:
            self.inner.reset(task)

    def step(self, obs: Observation) -> Command:
        self.seen.append(obs)
        return STOP if self.inner is None else self.inner.step(obs)


@pytest.fixture(scope="module")
def cache() -> WorldCache:
    return WorldCache()


@pytest.fixture(scope="module")
def env4(cache):
    scenario = load_scenario(SCENARIOS / "paper_b_env4.toml", ["duration_s=2"])
    recorder = Recorder(make_controller(scenario))
    result = run_scenario(scenario, cache, controller=recorder)
    return scenario, recorder, result


@pytest.fixture(scope="module")
def person(cache):
    scenario = load_scenario(SCENARIOS / "paper_a_person.toml", ["duration_s=12"])
    recorder = Recorder(make_controller(scenario))
    result = run_scenario(scenario, cache, controller=recorder)
    return scenario, recorder, result


# --- the first observation ---


def test_the_first_observation_holds_integer_counts_a_float_gyro_and_the_start(empty_world):
    config = LoopConfig(duration_s=0.1, start=(0.3, -0.2, 1.0), encoder_bits=12,
                        encoder_offset_counts=(2047, -2048), gyro_noise_std_radps=0.0,
                        gyro_bias_radps=0.01, goal_xy=(2.0, 1.0), goal_tolerance_m=0.05)
    recorder = Recorder()
    run_loop(empty_world, config, recorder)
    first = recorder.seen[0]
    assert isinstance(first, Observation)
    assert first.t_s == 0.0
    left, right = first.encoder_counts
    assert type(left) is int and type(right) is int
    assert (left, right) == (2047, -2048)  # the registers' start values, untouched by the wheels
    assert type(first.gyro_radps) is float
    assert first.gyro_radps == pytest.approx(0.01, abs=1e-9)  # at rest: the bias alone
    assert isinstance(first.pose_est, Pose)
    assert first.pose_est == (0.3, -0.2, 1.0)
    assert first.target == Target(2.0, 1.0, 0.05, 0, True)
    assert first.obstacles == () and first.scan is None
    # later observations hold integers too
    assert all(type(c) is int for obs in recorder.seen for c in obs.encoder_counts)
    assert all(type(obs.gyro_radps) is float for obs in recorder.seen)
    assert [obs.t_s for obs in recorder.seen] == pytest.approx(np.arange(6) * 0.02)


def test_env4_observations_hold_the_target_and_all_four_obstacles(env4):
    scenario, recorder, _ = env4
    first = recorder.seen[0]
    assert first.target == Target(1.5, 0.0, 0.1, 0, True)
    assert len(first.obstacles) == 4
    for i, (seen, declared) in enumerate(zip(first.obstacles, scenario.obstacles, strict=True)):
        assert isinstance(seen, MapObstacle)
        assert (seen.x_m, seen.y_m) == (declared.x_m, declared.y_m)
        assert seen.radius_m == declared.radius_m  # the scenario's radii, not the posts'
        assert (seen.vx_mps, seen.vy_mps, seen.moving, seen.index) == (0.0, 0.0, False, i)


def test_a_static_map_is_the_same_tuple_object_on_every_tick(env4):
    _, recorder, _ = env4
    first = recorder.seen[0].obstacles
    assert len(recorder.seen) == 101
    assert all(obs.obstacles is first for obs in recorder.seen)
    assert recorder.task.obstacles is first


def test_the_task_tells_the_route_the_robot_and_the_timing(env4):
    scenario, recorder, result = env4
    task = recorder.task
    assert recorder.resets == 1
    assert task.goal == Target(1.5, 0.0, 0.1, 0, True) and task.route == (task.goal,)
    assert task.ctrl_dt_s == pytest.approx(0.02) and task.duration_s == 2.0
    assert task.seed == scenario.seed
    h = result.world.handles
    robot = task.robot
    assert isinstance(robot, RobotInfo)
    assert robot.wheel_radius_m == h.wheel_radius_m and robot.half_track_m == h.half_track_m
    assert robot.footprint_radius_m == h.footprint_radius_m
    assert robot.top_wheel_radps == h.top_wheel_radps


def test_the_moving_person_is_a_moving_map_obstacle_at_1_5_m_per_s(person):
    scenario, recorder, _ = person
    walker = scenario.obstacles[0].walker()
    seen = recorder.seen
    assert all(len(obs.obstacles) == 1 and obs.obstacles[0].moving for obs in seen)
    assert all(obs.obstacles[0].radius_m == 0.5 for obs in seen)
    standing = [obs.obstacles[0] for obs in seen if obs.t_s < 8.4]
    walking = [obs.obstacles[0] for obs in seen if obs.t_s > 8.6]
    assert standing and walking
    assert all(math.hypot(o.vx_mps, o.vy_mps) == 0.0 for o in standing)
    assert all((o.x_m, o.y_m) == (8.72, -13.69) for o in standing)
    for o in walking:
        assert math.hypot(o.vx_mps, o.vy_mps) == pytest.approx(1.5, rel=1e-9)
    # the position is where the walker is at that tick, and the velocity moves it there
    for obs in seen[::25]:
        assert obs.obstacles[0][:2] == pytest.approx(walker.position(obs.t_s), abs=1e-12)
    a, b = seen[500].obstacles[0], seen[550].obstacles[0]  # t = 10 s and 11 s
    assert (b.x_m - a.x_m, b.y_m - a.y_m) == pytest.approx((a.vx_mps, a.vy_mps), rel=1e-6)


def test_a_moving_map_is_a_new_tuple_each_tick(person):
    _, recorder, _ = person
    maps = [obs.obstacles for obs in recorder.seen]
    assert all(a is not b for a, b in zip(maps, maps[1:], strict=False))


def test_without_a_known_map_the_controller_is_told_no_obstacles(env4):
    from apf_mj.sim.config import loop_config

    scenario, _, result = env4
    recorder = Recorder()
    config = dataclasses.replace(loop_config(scenario), known_map=False, duration_s=0.2)
    run_loop(result.world, config, recorder)
    assert recorder.task.obstacles == ()
    assert all(obs.obstacles == () for obs in recorder.seen)


# --- what the testbed accepts as a controller ---


def test_a_plain_callable_is_a_controller_without_reset(empty_world):
    calls: list[float] = []

    def law(obs: Observation) -> Command:
        calls.append(obs.t_s)
        return Command(v_mps=0.1, omega_radps=0.0)

    result = run_loop(empty_world, LoopConfig(duration_s=1.0), law)
    assert result.measures["failure"] is None
    assert len(calls) == len(result.trace) == 51
    assert result.measures["true_pose"][0] > 0.05

    lam = run_loop(empty_world, LoopConfig(duration_s=0.2),
                   lambda obs: Command(left_radps=1.0, right_radps=1.0))
    assert lam.measures["failure"] is None


def test_an_object_with_step_only_works_and_anything_else_is_refused(empty_world):
    class StepOnly:
        def step(self, obs):
            return STOP

    assert run_loop(empty_world, LoopConfig(duration_s=0.2), StepOnly()).measures[
        "failure"] is None
    with pytest.raises(TypeError, match="controller"):
        run_loop(empty_world, LoopConfig(duration_s=0.2), 42)


def test_the_controller_base_class():
    @dataclass(frozen=True)
    class Gains:
        k: float = 2.0

    class Law(Controller):
        Params = Gains

        def step(self, obs):
            return Command(v_mps=self.params.k, omega_radps=0.0)

    law = Law()
    assert law.params == Gains() and law.task is None
    assert Law(Gains(3.0)).params.k == 3.0
    assert Controller().params is None
    with pytest.raises(NotImplementedError):
        Controller().step(None)


def test_a_controller_whose_step_is_not_implemented_fails_the_run(empty_world):
    result = run_loop(empty_world, LoopConfig(duration_s=0.5), Controller())
    failure = result.measures["failure"]
    assert failure["code"] == "controller_error"
    assert "NotImplementedError" in failure["text"] and "tick 0" in failure["text"]


def test_command_defaults():
    cmd = Command(v_mps=0.1, omega_radps=0.2)
    assert (cmd.left_radps, cmd.right_radps) == (None, None)
    assert cmd.mode == "drive" and cmd.force_xy is None and cmd.done is False
    assert cmd.events is NO_EVENTS == ()
    wheels = Command(left_radps=1.0, right_radps=2.0)
    assert (wheels.v_mps, wheels.omega_radps) == (None, None)


def test_robot_info_derived_limits():
    info = RobotInfo(0.034, 0.0815, 0.1, 0.0, 0.0, 6.0)
    assert info.wheel_separation_m == pytest.approx(0.163)
    assert info.max_speed_mps == pytest.approx(6.0 * 0.034)
    assert info.max_yaw_rate_radps == pytest.approx(6.0 * 0.034 / 0.0815)


def test_the_old_name_of_the_top_wheel_speed_warns_and_gives_the_same_value():
    from apf_mj.control.interface import RobotInfo

    robot = RobotInfo(0.034, 0.08, 0.1, 0.0, 0.0, 5.9)
    with pytest.warns(DeprecationWarning, match="top_wheel_radps"):
        assert robot.max_wheel_radps == robot.top_wheel_radps == 5.9
