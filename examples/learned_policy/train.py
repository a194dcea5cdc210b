"""Train a small numpy policy with CMA-ES on generated forest and gaps worlds (README.md here).

The policy is a :class:`apf_mj.gym.MlpPolicy`: one tanh layer (or one hidden layer with
``--hidden H``) from the :class:`apf_mj.gym.features.Features` observation (12 min-pooled
lidar sectors within 1 m, the target's distance and bearing from the odometry, the wheel
speeds, the last action) to the action (v, omega) as fractions of the robot's top speed and
yaw rate. Each candidate runs through the real loop (``run_scenario`` with a
``PolicyController``) on every training world of ``forest`` and ``gaps`` (worlds 0 ..
``--worlds`` - 1 of each, robot ``ddmr_xl430``, the lidar on, noise seed 0; the held-out worlds
are 1000 and up) and its fitness is the mean BARN score plus a small bonus for the share of the
way to the goal it covered (a third of it after a contact), which tells failures apart.

    python examples/learned_policy/train.py --minutes 4 --workers 2

prints the budget and a line per generation, and writes the best candidate so far to
``weights.npz`` beside this file (``--out``). Needs ``pip install cma`` (or ``.[learn]``).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import sys
import time
from pathlib import Path

import numpy as np

from apf_mj import run_scenario
from apf_mj.experiments.benchmark.score import barn_score
from apf_mj.experiments.scenario import scenario_from_dict
from apf_mj.experiments.worlds import generate_world
from apf_mj.gym import MlpPolicy, PolicyController
from apf_mj.sim.scene import WorldCache

HERE = Path(__file__).resolve().parent
FAMILIES = ("forest", "gaps")
ROBOT = "ddmr_xl430"
BEAMS = 12
RANGE_MAX_M = 1.0
TOP_WHEEL_RADPS = 6.0  # about the XL430's (57 rev/min): a scale for the wheel speeds only
N_IN = BEAMS + 6
#: Shaping: the weight of the share of the way covered (a success scores 0.125 - 0.5).
PROGRESS_WEIGHT = 0.05
#: Training runs end sooner than the benchmark's: stuck after 5 s still, at most 5 OT.
STUCK_TIMEOUT_S = 5.0
DURATION_OT = 5.0


def normalisation() -> tuple[np.ndarray, np.ndarray]:
    """The policy's input offset and scale: lidar sectors to [-1, 0] (-1 touching), the target
    distance in metres, its bearing in half turns, wheel speeds and the last action in units."""
    offset = np.zeros(N_IN)
    scale = np.ones(N_IN)
    offset[:BEAMS], scale[:BEAMS] = RANGE_MAX_M, RANGE_MAX_M
    scale[BEAMS + 1] = math.pi
    scale[BEAMS + 2:BEAMS + 4] = TOP_WHEEL_RADPS
    return offset, scale


def n_params(hidden: int) -> int:
    return 2 * (N_IN + 1) if hidden == 0 else hidden * (N_IN + 1) + 2 * (hidden + 1)


def make_policy(theta: np.ndarray, hidden: int) -> MlpPolicy:
    """The policy of the flat parameter vector ``theta``."""
    theta = np.asarray(theta, dtype=np.float64)
    sizes = [N_IN, 2] if hidden == 0 else [N_IN, hidden, 2]
    layers, at = [], 0
    for n_in, n_out in zip(sizes[:-1], sizes[1:], strict=True):
        w = theta[at:at + n_in * n_out].reshape(n_out, n_in)
        at += n_in * n_out
        layers.append((w, theta[at:at + n_out]))
        at += n_out
    offset, scale = normalisation()
    return MlpPolicy(layers, beams=BEAMS, range_max_m=RANGE_MAX_M, action="twist",
                     obs_offset=offset, obs_scale=scale, obs_clip=3.0)


def initial_theta(hidden: int) -> np.ndarray:
    """The search's start: go to the target (v = tanh(0.7), omega = tanh(3 bearing / pi)),
    turning away from what is near ahead (sectors 0, 1 on the left, 10, 11 on the right) and
    slowing for it, as a Braitenberg vehicle would."""
    theta = np.zeros(n_params(hidden))
    if hidden == 0:
        w = theta[:2 * N_IN].reshape(2, N_IN)
        w[1, BEAMS + 1] = 3.0
        w[1, [0, 1, BEAMS - 2, BEAMS - 1]] = 1.5, 0.8, -0.8, -1.5
        w[0, [0, BEAMS - 1]] = 0.8
        theta[2 * N_IN] = 0.7
    return theta


def training_worlds(count: int) -> list[tuple[object, dict]]:
    """``(scenario, difficulty)`` of the training worlds 0 .. count - 1 of each family."""
    worlds = []
    for family in FAMILIES:
        for index in range(count):
            world = generate_world(family, index, ROBOT)
            ot = float(world.difficulty["optimal_time_s"])
            duration = min(float(world.scenario["duration_s"]),
                           5.0 * math.ceil(DURATION_OT * ot / 5.0))
            scenario = scenario_from_dict(world.scenario, world.name, overrides=[
                "sensors.lidar.enabled=true", f"sim.stuck_timeout_s={STUCK_TIMEOUT_S}",
                f"duration_s={duration}", "seed=0"])
            worlds.append((scenario, dict(world.difficulty)))
    return worlds


_WORKER: dict = {}  # this worker process's world cache and training worlds (set by _init)


def _init(worlds: list, hidden: int) -> None:
    _WORKER.update(cache=WorldCache(), worlds=worlds, hidden=hidden)


def _episode(task: tuple[np.ndarray, int]) -> tuple[float, float]:
    """(score, fitness) of one candidate on one training world."""
    theta, i = task
    scenario, difficulty = _WORKER["worlds"][i]
    controller = PolicyController(make_policy(theta, _WORKER["hidden"]))
    summary = run_scenario(scenario, _WORKER["cache"], controller=controller).summary
    score = barn_score({"summary": summary, "difficulty": difficulty})
    start = math.hypot(scenario.goal.x_m - scenario.start.x_m,
                       scenario.goal.y_m - scenario.start.y_m)
    covered = min(1.0, max(0.0, 1.0 - summary["final_goal_error_m"] / max(start, 1e-6)))
    clean = 1.0 if summary["collisions"] == 0 else 0.3
    return score, score + PROGRESS_WEIGHT * covered * clean


def main(argv: list[str] | None = None) -> int:
    import cma  # the optional dependency: pip install cma

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=4.0, help="wall-clock budget")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--worlds", type=int, default=4, help="training worlds per family")
    parser.add_argument("--popsize", type=int, default=10)
    parser.add_argument("--sigma", type=float, default=0.3)
    parser.add_argument("--hidden", type=int, default=0, help="hidden units (0: linear)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default=str(HERE / "weights.npz"))
    args = parser.parse_args(argv)

    worlds = training_worlds(args.worlds)
    n = n_params(args.hidden)
    print(f"budget: {args.minutes:g} min on {args.workers} workers; {len(worlds)} training "
          f"worlds ({', '.join(FAMILIES)} 0-{args.worlds - 1}, {ROBOT}, seed 0); {n} "
          f"parameters, population {args.popsize}", flush=True)
    es = cma.CMAEvolutionStrategy(initial_theta(args.hidden), args.sigma,
                                  {"popsize": args.popsize, "seed": args.seed,
                                   "verbose": -9})
    best, best_theta = -math.inf, None
    started = time.monotonic()
    deadline = started + 60.0 * args.minutes
    context = multiprocessing.get_context("fork")
    with context.Pool(args.workers, _init, (worlds, args.hidden)) as pool:
        generation = 0
        while time.monotonic() < deadline:
            candidates = es.ask()
            tasks = [(np.asarray(c), i) for c in candidates for i in range(len(worlds))]
            results = np.array(pool.map(_episode, tasks, chunksize=1)).reshape(
                len(candidates), len(worlds), 2)
            fitness = results[:, :, 1].mean(axis=1)
            es.tell(candidates, list(-fitness))  # cma minimises
            generation += 1
            k = int(np.argmax(fitness))
            if fitness[k] > best:
                best, best_theta = float(fitness[k]), np.asarray(candidates[k])
                best_score = results[k, :, 0]
                make_policy(best_theta, args.hidden).save(args.out + ".tmp")
                os.replace(args.out + ".tmp", args.out)
            print(f"gen {generation:3d}  {time.monotonic() - started:6.0f} s  fitness best "
                  f"{fitness.max():.3f} mean {fitness.mean():.3f}  | best so far {best:.3f}"
                  f" (score {best_score.mean():.3f}, {int((best_score > 0).sum())}/"
                  f"{len(worlds)} reached)", flush=True)
    print(f"wrote {args.out} ({generation} generations, "
          f"{generation * args.popsize * len(worlds)} runs, "
          f"{time.monotonic() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
