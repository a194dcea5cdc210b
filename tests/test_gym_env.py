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
