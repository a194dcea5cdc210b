"""What a controller sees and returns: :class:`Observation`, :class:`Command`, :class:`Task`.

Every controller, the built-in ones included, is called the same way (docs/controllers.md):
``reset(task)`` once before a run, then ``step(obs) -> Command`` once per control tick. The
observation holds only what the robot's own sensors and its map give (never ground truth).
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

__all__ = [
    "Pose",
    "Target",
    "MapObstacle",
    "Scan",
    "RobotInfo",
    "Task",
    "Observation",
    "Command",
    "Controller",
    "ControllerLike",
    "NO_EVENTS",
]

#: An empty event tuple (a command with no events shares it).
NO_EVENTS: tuple[str, ...] = ()


class Pose(NamedTuple):
    """A planar pose: position (m) and heading (rad, counter-clockwise from world x)."""

    x_m: float
    y_m: float
    heading_rad: float


class Target(NamedTuple):
    """The point the robot is to reach now: a waypoint of the route, or the goal (the last)."""

    x_m: float
    y_m: float
    tolerance_m: float
    """The testbed moves on to the next waypoint once the estimate is this close (the goal's
    tolerance is judged on ground truth at the end)."""
    index: int
    """0, 1, ... along the route; the goal is the last."""
    is_goal: bool
    """True for the goal: the robot should stop there (and may report ``done``)."""


class MapObstacle(NamedTuple):
    """One obstacle of the map the controller may know, where it is now."""

    x_m: float
    y_m: float
    radius_m: float
    """Radius of the circle, as the scenario gives it (0 for paper B's point obstacles, whose
    posts in the simulation are 5 mm thick)."""
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    moving: bool = False
    index: int = 0
    """Position in the scenario's ``[[obstacles]]`` list."""


class Scan(NamedTuple):
    """One scan of a range sensor: ranges (m, ``inf`` beyond range) at beam angles (rad, in the
    sensor's frame), taken at ``t_s``."""

    t_s: float
    angles_rad: Any
    ranges_m: Any


class RobotInfo(NamedTuple):
    """The robot's geometry and limits, as read from its compiled model."""

    wheel_radius_m: float
    half_track_m: float
    footprint_radius_m: float
    """Radius of the circle round the robot's collision geoms (seen from above)."""
    footprint_offset_m: float
    """How far ahead of the base origin that circle's centre lies."""
    control_point_offset_m: float
    """The ``control_point`` site's distance ahead of the axle (0 without one)."""
    max_wheel_radps: float
    """The fastest the servos can turn a wheel (no-load speed at the rated voltage)."""

    @property
    def wheel_separation_m(self) -> float:
        """Distance between the wheel contact points."""
        return 2.0 * self.half_track_m

    @property
    def max_speed_mps(self) -> float:
        """Top forward speed (both wheels at their limit)."""
        return self.max_wheel_radps * self.wheel_radius_m

    @property
    def max_yaw_rate_radps(self) -> float:
        """Top yaw rate (spinning in place, both wheels at their limit)."""
        return self.max_wheel_radps * self.wheel_radius_m / self.half_track_m


class Task(NamedTuple):
    """What a controller is told before a run (:meth:`Controller.reset`)."""

    goal: Target
    route: tuple[Target, ...]
    """Every target in order, the goal last (just the goal without waypoints)."""
    robot: RobotInfo
    ctrl_dt_s: float
    duration_s: float
    obstacles: tuple[MapObstacle, ...]
    """The map at the start (empty for a sensed map)."""
    seed: int


class Observation(NamedTuple):
    """What the controller gets every control tick."""

    t_s: float
    pose_est: Pose
    """Dead-reckoned pose (paper B's Eq. 9 from the encoders and the gyro)."""
    encoder_counts: tuple[int, int]
    """(left, right) encoder registers, raw (they wrap; 4096 counts per revolution)."""
    gyro_radps: float
    """The gyro's yaw-rate reading (bias and noise included)."""
    target: Target
    obstacles: tuple[MapObstacle, ...]
    """The map the controller may know, where each obstacle is now. The same tuple object
    comes back every tick while nothing moves."""
    scan: Scan | None = None
    """The newest range scan, on the ticks a new one exists; None otherwise."""


class Command(NamedTuple):
    """A controller's answer: ``Command(v_mps=..., omega_radps=...)`` or
    ``Command(left_radps=..., right_radps=...)``.

    For (v, omega) the testbed applies Eq. 7 and, where a wheel would exceed what the servo can
    deliver, scales both wheels by the same factor (the turn is kept). The rest is diagnostics
    for the trace, the MCAP log and the plots: ``mode`` (a short name such as ``"drive"``),
    ``force_xy`` (the field the law follows, any units), ``events`` (texts logged at this tick)
    and ``done`` (the controller has arrived and stopped: the run ends once the wheels stop).
    """

    v_mps: float | None = None
    omega_radps: float | None = None
    left_radps: float | None = None
    right_radps: float | None = None
    mode: str = "drive"
    force_xy: tuple[float, float] | None = None
    events: tuple[str, ...] = NO_EVENTS
    done: bool = False


class Controller:
    """Base class of controllers (inheriting is optional: any object with ``step`` works, and
    so does a plain callable ``obs -> Command``).

    A controller with parameters declares them as a dataclass, either ``params=`` at
    registration or a nested ``Params`` class; the testbed fills it from the scenario's
    ``[controller]`` keys and builds the controller as ``Class(params)``.
    """

    Params: ClassVar[type | None] = None

    def __init__(self, params: Any = None) -> None:
        if params is None and self.Params is not None:
            params = self.Params()
        self.params = params
        self.task: Task | None = None

    def reset(self, task: Task) -> None:
        """Forget everything from a previous run; ``task`` says what this run is."""
        self.task = task

    def step(self, obs: Observation) -> Command:
        """The command for this tick."""
        raise NotImplementedError


@runtime_checkable
class ControllerLike(Protocol):
    """What the testbed accepts as a controller: ``step(obs)`` (``reset(task)`` optional)."""

    def step(self, obs: Observation) -> Command:
        """The command for this tick."""

