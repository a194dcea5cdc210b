"""The Gymnasium environment :class:`NavigateEnv` (``apf_mj/Navigate-v0``, docs/gym.md): a
policy drives the same :class:`~apf_mj.sim.simulation.Simulation` as ``apf-mj run``.

Each step is one control tick: the action becomes a :class:`~apf_mj.control.interface.Command`
(:mod:`~apf_mj.gym.actions`), the simulation steps it (physics, servos, sensors, Eq. 9
odometry, verdicts) and the next :class:`~apf_mj.control.interface.Observation` is encoded
(:mod:`~apf_mj.gym.features`); the reward (:mod:`~apf_mj.gym.reward`) reads the truth. An
episode is ``terminated`` when the run ends reached, in a collision (at the first contact) or in
another failure, and ``truncated`` when it runs out of time (``timeout``); then ``info["summary"]``
is the run's ``summary.json`` (``Simulation.summary().to_dict()``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np

from apf_mj.gym.actions import action_space, check_mode, clipped, command_of
from apf_mj.gym.episodes import Episodes
from apf_mj.gym.features import Features
from apf_mj.gym.reward import GeodesicDistance, Reward

__all__ = ["NavigateEnv"]

#: Seeds drawn for a first ``reset()`` without one are below this.
_SEED_RANGE = 2**31


class _Policy:
    """The controller a Simulation holds for its bookkeeping: the actions come from the
    environment's caller, so the summary's ``controller`` is ``apf_mj.gym:NavigateEnv``."""

    sensors = ("lidar",)

    def reset(self, task: Any) -> None:
        pass

    def step(self, obs: Any) -> Any:
        raise RuntimeError("a NavigateEnv's simulation is stepped by NavigateEnv.step")


_Policy.__module__ = "apf_mj.gym"
_Policy.__qualname__ = "NavigateEnv"


class _StopAtContact:
    """A stop rule: the episode ends at the first robot-obstacle contact (the verdict is then
    always ``collision``, its text naming ``stopped_at_contact``)."""

    def check(self, sim: Any) -> dict | None:
        if sim.contacts.collisions:
            return {"code": "stopped_at_contact",
                    "text": "the episode ends at the first robot-obstacle contact"}
        return None


def _top_wheel_radps(robot: Any) -> float:
    from apf_mj.sim.robots import resolve_robot
    from apf_mj.sim.scene import build_world

    return float(build_world(resolve_robot(robot)).handles.top_wheel_radps)


class NavigateEnv(gymnasium.Env):
    """Navigation to a goal over apf-mj's closed loop (see the module and docs/gym.md).

    ``scenario`` (a file, a shipped name or a ``Scenario``) or ``family`` (default
    ``"forest"``) with ``robot`` (None: the family's cycle), ``first`` and ``worlds`` choose the
    episodes' worlds (:class:`~apf_mj.gym.episodes.Episodes`); ``map`` (``"known"`` or
    ``"sensed"``) what the underlying observation's map holds; ``beams`` the lidar's sectors;
    ``action`` (``"twist"`` or ``"wheels"``) what an action means; ``reward`` its weights;
    ``overrides`` ``dotted.key=value`` changes of every scenario (``duration_s=10``);
    ``render_mode`` None or ``"rgb_array"`` (``render_size`` = (width, height) pixels).

    ``observation`` is the simulation's raw :class:`~apf_mj.control.interface.Observation` of
    the tick (for a scripted policy), ``task`` the run's ``Task`` and ``sim`` the
    ``Simulation``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(self, scenario: Any = None, *, family: str | None = None, robot: Any = None,
                 first: int = 0, worlds: int | None = None, map: str = "known",
                 beams: int = 36, action: str = "twist", reward: Reward | None = None,
                 overrides: Sequence[str] = (), render_mode: str | None = None,
                 render_size: tuple[int, int] = (480, 360)) -> None:
        from apf_mj.sim.scene import WorldCache

        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        if reward is not None and not isinstance(reward, Reward):
            raise TypeError(f"reward: expected an apf_mj.gym.Reward, got {reward!r}")
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.mode = check_mode(action)
        self.reward_terms = reward if reward is not None else Reward()
        self.episodes = Episodes(scenario, family, robot, first, worlds, map, tuple(overrides))
        self._cache = WorldCache()
        self._policy = _Policy()
        self._sim: Any = None
        self._index: Any = ()
        self._start(self.episodes.index(0))
        self.features = Features(beams, self._scenario.sensors.lidar.range_max_m)
        h = self._sim.world.handles
        top = max([float(h.top_wheel_radps)] + [_top_wheel_radps(r) for r in self.episodes.robots()
                                                if r != self._scenario.robot])
        self.observation_space = self.features.space(_Top(top))
        self.action_space = action_space()
        self._next_seed: int | None = None
        self.observation: Any = None
        self.task: Any = None
        self._obs: dict | None = None
        self._d = 0.0
        self._over = True

    @property
    def sim(self) -> Any:
        """The :class:`~apf_mj.sim.simulation.Simulation` of the episode (None before reset)."""
        return self._sim

    # --- episodes ---

    def reset(self, *, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict, dict]:
        """A new episode: with ``seed``, that seed's world and noise; without, a seed drawn from
        ``np_random`` (seeded by the last seeded reset)."""
        super().reset(seed=seed)
        if seed is not None:
            episode_seed = int(seed)
        elif self._next_seed is None:
            episode_seed = int(self.np_random.integers(_SEED_RANGE))
        else:
            episode_seed = self._next_seed
        # the next unseeded episode's seed, drawn from the seeded generator: reproducible, and
        # vectorised copies seeded s, s+1, ... do not replay each other's episodes
        self._next_seed = int(self.np_random.integers(_SEED_RANGE))
        self._start(self.episodes.index(episode_seed))
        obs = self._sim.reset(seed=episode_seed)
        if obs is None:
            raise RuntimeError(f"{self._scenario.name}: the run ended at its start "
                               f"({self._sim.failure})")
        self.task = self._sim.task
        self.robot = self.task.robot
        self.features.reset(self.task)  # the task gives the encoder registers' width
        self.observation = obs
        self._obs = self.features.encode(obs)
        self._d = self._distance_now()
        self._over = False
        return self._obs, {"seed": episode_seed, "scenario": self._scenario.name}

    def _start(self, index: Any) -> None:
        """The simulation and the reward's distance of world ``index`` (kept while it stays)."""
        from apf_mj.control.fields import ObstacleArrays
        from apf_mj.sim.scene import map_obstacles
        from apf_mj.sim.simulation import Simulation

        if self._sim is not None and index == self._index:
            return
        scenario = self.episodes.scenario(index)
        sim = Simulation(scenario, self._policy, self._cache, monitors=(_StopAtContact(),))
        world = sim.world
        h = world.handles
        points = [(scenario.start.x_m, scenario.start.y_m), (scenario.goal.x_m, scenario.goal.y_m)]
        for x, y in world.obstacle_xy:
            points.append((float(x), float(y)))
        self._distance = GeodesicDistance(ObstacleArrays(map_obstacles(world)),
                                          (scenario.goal.x_m, scenario.goal.y_m),
                                          h.footprint_radius_m, points)
        self._offset = float(h.footprint_offset_m)
        self._sim = sim
        self._scenario = scenario
        self._index = index

    def _distance_now(self) -> float:
        pose = self._sim.truth
        off = self._offset
        return self._distance.distance_m(pose.x_m + off * math.cos(pose.heading_rad),
                                         pose.y_m + off * math.sin(pose.heading_rad))

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict]:
        """One control tick with ``action`` (see the module)."""
        if self._over:
            raise RuntimeError("the episode is over: reset() starts a new one")
        a = clipped(action)  # two floats, once: what act and command_of take as they are
        self.features.act(a)
        sim = self._sim
        result = sim.step(command_of(a, self.robot, self.mode))
        d = self._distance_now()
        reward = self.reward_terms.step(self._d - d, sim.ctrl_dt)
        self._d = d
        if not result.done:
            self.observation = result.observation
            self._obs = self.features.encode(result.observation)
            return self._obs, reward, False, False, {}
        self._over = True
        summary = sim.summary().to_dict()
        failure = summary["failure"]
        code = None if failure is None else failure["code"]
        reward += self.reward_terms.end(bool(summary["reached"]), code == "collision")
        obs = dict(self._obs)
        obs["last_action"] = np.array(a, dtype=np.float32)  # clipped already
        truncated = code in ("timeout", "stuck")  # cut off in time, not an absorbing end
        return obs, reward, not truncated, truncated, {"summary": summary}

    def render(self) -> np.ndarray | None:
        """The frame now (``render_mode="rgb_array"``), else None."""
        if self.render_mode != "rgb_array" or self._sim is None:
            return None
        from apf_mj.gym.render import render_frame

        return render_frame(self._sim, *self.render_size)


class _Top:
    """A robot's top wheel speed, as :meth:`Features.space` reads it."""

    def __init__(self, top_wheel_radps: float) -> None:
        self.top_wheel_radps = top_wheel_radps
