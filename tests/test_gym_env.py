"""apf_mj.gym's environment (apf_mj/gym/env.py): registration, gymnasium's own checker, the
episode's ends and its summary."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import apf_mj.gym
from apf_mj.gym.env import NavigateEnv
from apf_mj.gym.reward import Reward

SCENARIO = "scenarios/paper_b_env4.toml"


@pytest.fixture(scope="module")
def env() -> NavigateEnv:
    return gymnasium.make("apf_mj/Navigate-v0", scenario=SCENARIO,
                          overrides=["duration_s=1"]).unwrapped


def test_importing_registers_the_environment() -> None:
    assert apf_mj.gym.ENV_ID == "apf_mj/Navigate-v0" in gymnasium.registry
    made = gymnasium.make("apf_mj/Navigate-v0", scenario=SCENARIO, overrides=["duration_s=1"])
    assert isinstance(made.unwrapped, NavigateEnv)
    obs, info = made.reset(seed=3)
    assert info == {"seed": 3, "scenario": "paper-b-env4"}
    assert set(obs) == {"lidar", "target", "wheels", "last_action"}


def test_gymnasium_s_checker_passes(env: NavigateEnv) -> None:
    with pytest.warns(UserWarning, match="infinity"):  # the target's distance is unbounded
        check_env(env)


def test_an_episode_times_out_as_truncated_with_the_summary(env: NavigateEnv) -> None:
    obs, _ = env.reset(seed=0)
    assert obs["target"][0] == pytest.approx(1.5)  # the goal from the start, by odometry
    steps, total = 0, 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 1.0], np.float32))
        steps += 1
        total += reward
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            break
        assert info == {}
    assert (terminated, truncated, steps) == (False, True, 51)  # ticks 0 .. 50: 1 s at 50 Hz
    summary = info["summary"]
    assert summary["failure"]["code"] == "timeout"
    assert summary["controller"] == "apf_mj.gym:NavigateEnv"
    assert summary["scenario"]["sensors"]["lidar"]["enabled"] is True
    np.testing.assert_array_equal(obs["last_action"], [0.0, 1.0])
    # turning on the spot: no progress (but the footprint centre's few mm), 1.02 s of time cost
    assert summary["path_length_m"] < 0.02
    assert total == pytest.approx(-0.1 * 51 * 0.02, abs=0.01)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, np.float32))


def test_a_collision_ends_the_episode_terminated_with_the_penalty() -> None:
    # env 4's first post stands 0.2 m ahead of the start, on the way to the goal
    env = NavigateEnv(SCENARIO, reward=Reward(time_per_s=0.0, collision=-7.0))
    env.reset(seed=0)
    gained = 0.0
    while True:
        _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
        if terminated or truncated:
            break
        gained += reward
    assert gained > 0.02  # straight at the goal: progress
    assert terminated and not truncated and reward == pytest.approx(-7.0, abs=0.02)
    assert info["summary"]["failure"]["code"] == "collision"
    assert "stopped_at_contact" in info["summary"]["failure"]["text"]
    assert info["summary"]["collisions"] == 1


def test_bad_arguments_name_the_parameter() -> None:
    for kwargs, match in ((dict(map="guessed"), "^map: "), (dict(action="torque"), "^action: "),
                          (dict(family="moon"), "^family: "), (dict(first=-1), "^first: "),
                          (dict(worlds=0), "^worlds: "), (dict(render_mode="human"),
                                                          "^render_mode: ")):
        with pytest.raises(ValueError, match=match):
            NavigateEnv(SCENARIO if "family" not in kwargs and "first" not in kwargs
                        and "worlds" not in kwargs else None, **kwargs)
    with pytest.raises(ValueError, match="^reward.success: "):
        Reward(success=float("nan"))


def _episode(env: NavigateEnv, seed: int, actions: np.ndarray) -> list:
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        seen.append((obs, reward))
        if terminated or truncated:
            break
    return seen


def test_two_environments_with_one_seed_give_identical_episodes() -> None:
    actions = np.random.default_rng(5).uniform(-1, 1, (60, 2)).astype(np.float32)
    a, b = (NavigateEnv(family="gaps", robot="jackal", overrides=["duration_s=1"])
            for _ in range(2))
    first, second = _episode(a, 7, actions), _episode(b, 7, actions)
    assert len(first) == len(second) == 52
    for x, y in zip(first[1:], second[1:], strict=True):
        assert x[1] == y[1]
        for key in x[0]:
            np.testing.assert_array_equal(x[0][key], y[0][key])
    other = _episode(a, 8, actions)  # another seed: another world (and noise)
    assert a.sim.scenario.name == "gaps-008"
    assert not np.array_equal(other[-1][0]["lidar"], first[-1][0]["lidar"])


def test_a_scripted_apf_force_drives_the_trajectory_of_apf_mj_run() -> None:
    from apf_mj import load_scenario, run_scenario
    from apf_mj.control.controllers.apf_force import ApfForceController
    from apf_mj.gym.actions import to_action

    env = NavigateEnv(SCENARIO, overrides=["duration_s=4", "controller.kind=apf_force"])
    scenario = env.sim.scenario
    law = ApfForceController(scenario.controller.params)
    env.reset(seed=2)
    law.reset(env.task)
    top_v, top_w = env.task.robot.max_speed_mps, env.task.robot.max_yaw_rate_radps
    while True:
        command = law.step(env.observation)
        # the action in float64 (a float32 one would round the command by ~1e-7)
        action = np.array([command.v_mps / top_v, command.omega_radps / top_w])
        assert np.all(np.abs(action) <= 1.0)
        np.testing.assert_allclose(action, to_action(command, env.task.robot), rtol=1e-6)
        *_, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    ran = run_scenario(load_scenario(SCENARIO, ["duration_s=4", "controller.kind=apf_force",
                                                "sensors.lidar.enabled=true", "seed=2"]))
    ours = env.sim.trace
    assert len(ours) == len(ran.trace) == 201
    for column in ("x_m", "y_m", "heading_rad", "est_x_m", "est_y_m", "left_cmd_rpm"):
        np.testing.assert_allclose(ours[column], ran.trace[column], rtol=0, atol=1e-9)
    assert info["summary"]["final_true_pose"] == pytest.approx(ran.summary["final_true_pose"],
                                                               abs=1e-9)
