"""Steps per second of the Gymnasium environment against the closed loop's own per-tick cost.

    .venv/bin/python benchmarks/bench_gym.py [--scenario scenarios/paper_b_env4.toml]
        [--seed 0] [--duration-s 20] [--repeats 5]

One core, the lidar on (the observation's). The environment replays the actions of a scripted
``apf_force`` (the same trajectory as ``apf-mj run``, tests/test_gym_env.py), so both sides step
the same physics; the env's figure leaves the policy out, the loop's includes the law. Prints the
median of ``repeats`` for each, measured interleaved (the machine's load drifts), and their ratio
(the issue's target: at most 1.3).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from apf_mj import load_scenario, run_scenario
from apf_mj.control.controllers.apf_force import ApfForceController
from apf_mj.gym.env import NavigateEnv
from apf_mj.sim.driver import COMPILED
from apf_mj.sim.scene import WorldCache

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "paper_b_env4.toml"


def scripted_actions(env: NavigateEnv, seed: int) -> list[np.ndarray]:
    """The actions of ``apf_force`` through ``env`` from ``reset(seed)`` (float64: exact)."""
    law = ApfForceController(env.sim.scenario.controller.params)
    env.reset(seed=seed)
    law.reset(env.task)
    robot = env.task.robot
    actions = []
    while True:
        command = law.step(env.observation)
        actions.append(np.array([command.v_mps / robot.max_speed_mps,
                                 command.omega_radps / robot.max_yaw_rate_radps]))
        *_, terminated, truncated, _ = env.step(actions[-1])
        if terminated or truncated:
            return actions


def env_seconds(env: NavigateEnv, seed: int, actions: list[np.ndarray]) -> float:
    """Wall seconds of ``env``'s steps replaying ``actions`` (the reset left out)."""
    env.reset(seed=seed)
    step = env.step
    start = time.perf_counter()
    for a in actions:
        step(a)
    return time.perf_counter() - start


def measure(scenario_path: str, seed: int, duration_s: float, repeats: int) -> dict:
    """The medians (µs per tick) of the env's steps and of ``run_scenario``'s ticks."""
    overrides = [f"duration_s={duration_s}", "controller.kind=apf_force"]
    env = NavigateEnv(scenario_path, overrides=overrides)
    actions = scripted_actions(env, seed)
    scenario = load_scenario(scenario_path, [*overrides, "sensors.lidar.enabled=true",
                                             f"seed={seed}"])
    cache = WorldCache()
    run_scenario(scenario, cache)  # compiled once, warm
    env_us, loop_us = [], []
    ticks = 0
    for _ in range(repeats):
        env_us.append(1e6 * env_seconds(env, seed, actions) / len(actions))
        start = time.perf_counter()
        result = run_scenario(scenario, cache)
        ticks = len(result.trace)
        loop_us.append(1e6 * (time.perf_counter() - start) / ticks)
    e, lo = statistics.median(env_us), statistics.median(loop_us)
    return {"best_ratio": min(env_us) / min(loop_us), "scenario": scenario.name, "ticks": ticks,
            "env_steps": len(actions),
            "env_us_per_step": e, "loop_us_per_tick": lo, "env_steps_per_s": 1e6 / e,
            "ratio": e / lo, "repeats": repeats, "compiled": COMPILED}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(SCENARIO))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration-s", type=float, default=20.0)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    f = measure(args.scenario, args.seed, args.duration_s, args.repeats)
    print(f"{f['scenario']}: {f['ticks']} ticks (env {f['env_steps']} steps), lidar on, "
          f"{f['repeats']} repeats (medians), loop "
          f"{'compiled' if f['compiled'] else 'interpreted'}")
    print(f"env {f['env_us_per_step']:.1f} us/step ({f['env_steps_per_s']:.0f} steps/s), "
          f"loop {f['loop_us_per_tick']:.1f} us/tick, env/loop {f['ratio']:.2f} (target <= 1.3; "
          f"fastest of each {f['best_ratio']:.2f})")


if __name__ == "__main__":
    main()
