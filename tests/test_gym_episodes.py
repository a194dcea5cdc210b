"""Random steps over three families and both robots (apf_mj/gym/episodes.py through the env):
observations inside their spaces, no MuJoCo warning; the vectorised and rendered environment."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import apf_mj.gym  # noqa: F401  (registers the environment)
from apf_mj.gym.env import NavigateEnv

CASES = [(family, robot) for family in ("forest", "gaps", "barn")
         for robot in ("ddmr_xl430", "jackal") if (family, robot) != ("barn", "ddmr_xl430")]
CASES.append(("traps", "ddmr_xl430"))  # barn is the Jackal's: a third family for the other robot


def _random_steps(family: str, robot: str, steps: int, seed: int) -> int:
    env = NavigateEnv(family=family, robot=robot, worlds=2, overrides=["duration_s=4"],
                      action="twist" if seed % 2 else "wheels")
    rng = np.random.default_rng(seed)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    done_episodes = 0
    for _ in range(steps):
        assert env.observation_space.contains(obs), obs
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward)
        if terminated or truncated:
            assert info["summary"]["mujoco_warnings"] == 0
            assert info["summary"]["failure"]["code"] != "physics_warning"
            done_episodes += 1
            obs, _ = env.reset(seed=int(rng.integers(1000)))
    assert env.observation_space.contains(obs)
    return done_episodes


@pytest.mark.parametrize(("family", "robot"), CASES)
def test_random_steps_stay_in_the_spaces_without_warnings(family: str, robot: str) -> None:
    assert _random_steps(family, robot, 300, 1) >= 1  # 300 steps > one 4 s episode


@pytest.mark.slow
def test_ten_thousand_random_steps() -> None:
    ends = sum(_random_steps(family, robot, 2000, k) for k, (family, robot) in enumerate(CASES))
    assert ends >= 10


def test_a_vector_of_two_workers_steps() -> None:
    envs = gymnasium.vector.AsyncVectorEnv(
        [lambda: gymnasium.make("apf_mj/Navigate-v0", scenario="scenarios/paper_b_env4.toml",
                                overrides=["duration_s=1"])] * 2)
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs["lidar"].shape == (2, 36)
        for _ in range(5):
            obs, reward, terminated, truncated, _ = envs.step(np.array([[0.2, 0.5], [0.2, -0.5]]))
        assert reward.shape == (2,) and not terminated.any() and not truncated.any()
        assert obs["last_action"][0, 1] == pytest.approx(0.5)
        assert obs["last_action"][1, 1] == pytest.approx(-0.5)
    finally:
        envs.close()


def test_render_gives_a_frame_that_is_not_blank() -> None:
    env = NavigateEnv("scenarios/paper_b_env4.toml", render_mode="rgb_array",
                      render_size=(160, 120), overrides=["duration_s=1"])
    env.reset(seed=0)
    first = env.render()
    for _ in range(20):
        env.step(np.array([0.0, 1.0]))
    frame = env.render()
    for image in (first, frame):
        assert image.shape == (120, 160, 3) and image.dtype == np.uint8
        assert image.std() > 10  # a scene, not one colour
    assert NavigateEnv("scenarios/paper_b_env4.toml").render() is None
