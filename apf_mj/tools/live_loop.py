"""What the live tools share (``apf-mj view``'s window, :mod:`apf_mj.tools.viewer`, and its
Foxglove stream, :mod:`apf_mj.tools.foxglove_live`): the controller whose law is swapped between
ticks when a gain changes, and the pacing of simulated time to the wall clock.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

__all__ = ["Pacer", "SwitchableController"]


class SwitchableController:
    """The controller a live tool steps; the law inside is swapped when a parameter changes.

    :meth:`swap` takes effect from the next ``step``: the new law is reset to the run's task
    (a law's memory, a stall history or a scan memory, starts afresh), and the run goes on.
    ``estimate`` is the pose estimate of the last observation, for drawing.
    """

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.task: Any = None
        self.estimate: tuple[float, float] | None = None

    def reset(self, task: Any) -> None:
        self.task = task
        reset = getattr(self.inner, "reset", None)
        if reset is not None:
            reset(task)

    def swap(self, inner: Any) -> None:
        """Steer with ``inner`` from the next tick on (reset to the run's task)."""
        self.inner = inner
        if self.task is not None:
            self.reset(self.task)

    def step(self, obs: Any) -> Any:
        self.estimate = (obs.pose_est.x_m, obs.pose_est.y_m)
        step = getattr(self.inner, "step", None)
        return step(obs) if step is not None else self.inner(obs)


class Pacer:
    """Keeps simulated time to the wall clock: ``t_s`` simulated seconds are reached
    ``t_s / speed`` wall seconds after :meth:`start` (``speed`` 2: twice as fast as real time),
    plus the time spent paused (:meth:`shift`). ``clock`` and ``sleep`` are injectable for
    tests."""

    def __init__(self, speed: float = 1.0, clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be > 0, got {speed!r}")
        self.speed = float(speed)
        self.clock = clock
        self.sleep = sleep
        self.wall0 = clock()

    def start(self) -> None:
        """Simulated time 0 is now."""
        self.wall0 = self.clock()

    def shift(self, wall_s: float) -> None:
        """Push the schedule back by ``wall_s`` (the wall time of a pause)."""
        self.wall0 += wall_s

    def ahead_s(self, t_s: float) -> float:
        """How long until simulated time ``t_s`` is due, s (negative: overdue)."""
        return self.wall0 + t_s / self.speed - self.clock()

    def wait(self, t_s: float, longest_s: float = float("inf")) -> bool:
        """Sleep until simulated time ``t_s`` is due, at most ``longest_s``; True when it is
        due (a caller that must check something meanwhile waits in pieces)."""
        ahead = self.ahead_s(t_s)
        if ahead > 0:
            self.sleep(min(ahead, longest_s))
            return ahead <= longest_s
        return True
