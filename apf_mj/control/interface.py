# cython: annotation_typing=False
"""What a controller sees and returns: :class:`Observation`, :class:`Command`, :class:`Task`.

Every controller, the built-in ones included, is called the same way (docs/controllers.md):
``reset(task)`` once before a run, then ``step(obs) -> Command`` once per control tick. The
observation holds only what the robot's own sensors and its map give (never ground truth).
Compiled by Cython where the extension is built (``Observation`` and ``Command`` are then
extension types the loop reads in C; types in ``interface.pxd``).
"""

from __future__ import annotations

import math
import warnings
from typing import Any, NamedTuple

__all__ = [
    "Pose", "Target", "MapObstacle", "Scan", "RobotInfo", "Task", "Observation", "Command",
    "Controller", "NO_EVENTS"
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
    """One obstacle of the map the controller may know, where it is now: a circle (a post, a
    person) or a box (a box, a wall).

    :meth:`distance_m` and :meth:`closest_point` give the surface distance and the nearest
    surface point for either shape.
    """

    x_m: float
    y_m: float
    """The centre."""
    radius_m: float
    """A circle's radius as the scenario gives it (0 for paper B's point obstacles, built in the
    simulation as posts of 1 cm radius, ``POINT_OBSTACLE_RADIUS_M``); 0 for a box."""
    vx_mps: float = 0.0
    vy_mps: float = 0.0
    moving: bool = False
    index: int = 0
    """Position in the scenario's ``[[obstacles]]`` list."""
    shape: str = "circle"
    """``"circle"`` or ``"box"`` (a scenario's ``wall`` is a box along its segment)."""
    half_x_m: float = 0.0
    half_y_m: float = 0.0
    """A box's half sizes along its own axes."""
    yaw_rad: float = 0.0
    """A box's rotation about z (its x axis from the world's x axis)."""

    def closest_point(self, x_m: float, y_m: float) -> tuple[float, float]:
        """The point of the obstacle's boundary nearest ``(x_m, y_m)`` (for a point inside a
        box, the nearest point of its boundary)."""
        return closest_point(self, x_m, y_m)[:2]

    def distance_m(self, x_m: float, y_m: float) -> float:
        """Signed distance from ``(x_m, y_m)`` to the obstacle's surface (negative inside)."""
        return closest_point(self, x_m, y_m)[2]


def closest_point(o: MapObstacle, x_m: float, y_m: float) -> tuple[float, float, float]:
    """``(qx, qy, signed distance)`` of ``o``'s surface nearest ``(x_m, y_m)``
    (:func:`apf_mj.control.fields.shape_surface`)."""
    from apf_mj.control.fields import shape_surface

    if o.shape == "box":
        d, ux, uy, _, _ = shape_surface(o.x_m, o.y_m, 0.0, o.half_x_m, o.half_y_m,
                                        math.cos(o.yaw_rad), math.sin(o.yaw_rad), x_m, y_m)
    else:
        d, ux, uy, _, _ = shape_surface(o.x_m, o.y_m, o.radius_m, -1.0, 0.0, 1.0, 0.0, x_m, y_m)
        if ux == 0.0 and uy == 0.0:  # at the centre: any direction
            ux = 1.0
    return x_m - d * ux, y_m - d * uy, d


class Scan(NamedTuple):
    """One scan of a range sensor: ranges (m, ``inf`` where nothing was hit within range or the
    beam dropped out) at beam angles (rad, counter-clockwise in the sensor's frame), taken at
    ``t_s``. The sensor sits at ``mount_x_m``, ``mount_y_m`` ahead of and left of the base origin,
    turned by ``mount_yaw_rad``; a hit at range r, angle a is, in the robot's frame,
    ``mount + r (cos(mount_yaw + a), sin(mount_yaw + a))``.

    ``angles_rad`` holds every beam's angle, in beam order, evenly spaced as ROS's ``LaserScan``
    has them (``angle_min_rad``, ``angle_max_rad`` and ``angle_increment_rad`` say so in its
    words): the simulated lidar's full turn (``sensors.lidar.fov_deg = 360``) is ``0, 2 pi / n,
    ..., 2 pi (n - 1) / n``, its last beam next to its first (``full_turn``); a field of view
    short of a turn is ``-fov/2`` to ``+fov/2``, both ends included, ``0`` straight ahead, and
    nothing is seen outside it (``fov_rad``)."""

    t_s: float
    angles_rad: Any
    ranges_m: Any
    range_min_m: float = 0.0
    range_max_m: float = math.inf
    mount_x_m: float = 0.0
    mount_y_m: float = 0.0
    mount_yaw_rad: float = 0.0

    @property
    def angle_min_rad(self) -> float:
        """The first beam's angle (0 without beams)."""
        return float(self.angles_rad[0]) if len(self.angles_rad) else 0.0

    @property
    def angle_max_rad(self) -> float:
        """The last beam's angle (0 without beams)."""
        return float(self.angles_rad[-1]) if len(self.angles_rad) else 0.0

    @property
    def angle_increment_rad(self) -> float:
        """The angle from one beam to the next (0 with fewer than two beams)."""
        n = len(self.angles_rad)
        return (self.angle_max_rad - self.angle_min_rad) / (n - 1) if n > 1 else 0.0

    @property
    def full_turn(self) -> bool:
        """Whether the beams go round the whole turn, the last one a step short of the first
        (so the first and last beams are neighbours)."""
        n = len(self.angles_rad)
        return n > 1 and abs(n * self.angle_increment_rad - 2.0 * math.pi) <= 1e-6

    @property
    def fov_rad(self) -> float:
        """The field of view: a whole turn (``2 pi``) where ``full_turn``, else the span from
        the first beam to the last (0 for one beam)."""
        return 2.0 * math.pi if self.full_turn else self.angle_max_rad - self.angle_min_rad

    def hits_xy(self, pose: Pose) -> list[tuple[float, float]]:
        """The finite hits in the world frame, seen from ``pose`` (the robot's estimate)."""
        return [p for p in self.beam_points(pose) if p is not None]

    def origin_xy(self, pose: Pose) -> tuple[float, float]:
        """Where the sensor is in the world frame, seen from ``pose``."""
        c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
        return (pose.x_m + c * self.mount_x_m - s * self.mount_y_m,
                pose.y_m + s * self.mount_x_m + c * self.mount_y_m)

    def sees(self, bearing_rad: float) -> bool:
        """Whether a bearing in the sensor's frame lies within its field of view (any angle;
        a whole turn sees every one)."""
        if self.full_turn:
            return True
        lo, hi = self.angle_min_rad, self.angle_max_rad
        return abs(math.remainder(bearing_rad - 0.5 * (lo + hi), 2.0 * math.pi)) \
            <= 0.5 * (hi - lo)

    def beam_points(self, pose: Pose) -> list[tuple[float, float] | None]:
        """Each beam's hit in the world frame, seen from ``pose``, in beam order (None where
        the beam hit nothing)."""
        ox, oy = self.origin_xy(pose)
        out: list[tuple[float, float] | None] = []
        for a, r in zip(self.angles_rad, self.ranges_m, strict=True):
            if r < math.inf:
                b = pose.heading_rad + self.mount_yaw_rad + a
                out.append((ox + r * math.cos(b), oy + r * math.sin(b)))
            else:
                out.append(None)
        return out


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
    top_wheel_radps: float
    """The fastest the servos really turn a wheel: the smaller of their velocity limit and the
    motor's no-load speed at the rated voltage (rad/s)."""
    encoder_counts_per_rev: int = 4096
    """The wheel encoders' counts per revolution (:attr:`Observation.encoder_counts`), the
    motor's (4096 for the Dynamixels)."""
    footprint_half_length_m: float = 0.0
    """Half the length of the footprint rectangle, centred where the circle is and aligned with
    the robot (0: not given, :attr:`footprint_half_extents_m` falls back to the circle)."""
    footprint_half_width_m: float = 0.0
    """Half the width of the footprint rectangle (0: not given)."""

    @property
    def has_footprint_rectangle(self) -> bool:
        """Whether the footprint rectangle is given (both half sizes > 0)."""
        return self.footprint_half_length_m > 0.0 and self.footprint_half_width_m > 0.0

    @property
    def footprint_half_extents_m(self) -> tuple[float, float]:
        """``(half_length, half_width)`` of the footprint rectangle; without one given, the
        square round the footprint circle."""
        if self.has_footprint_rectangle:
            return self.footprint_half_length_m, self.footprint_half_width_m
        return self.footprint_radius_m, self.footprint_radius_m

    @property
    def wheel_separation_m(self) -> float:
        """Distance between the wheel contact points."""
        return 2.0 * self.half_track_m

    @property
    def max_wheel_radps(self) -> float:
        """Deprecated: the old name of :attr:`top_wheel_radps` (the same value)."""
        warnings.warn("RobotInfo.max_wheel_radps is deprecated: use top_wheel_radps (the same "
                      "value)", DeprecationWarning, stacklevel=2)
        return self.top_wheel_radps

    @property
    def max_speed_mps(self) -> float:
        """Top forward speed (both wheels at their limit)."""
        return self.top_wheel_radps * self.wheel_radius_m

    @property
    def max_yaw_rate_radps(self) -> float:
        """Top yaw rate (spinning in place, both wheels at their limit)."""
        return self.top_wheel_radps * self.wheel_radius_m / self.half_track_m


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
    map: str = "known"
    """``"known"`` (the obstacles are given, the papers' a-priori map) or ``"sensed"`` (none
    are: the controller has the range sensor's scans)."""
    encoder_bits: int = 32
    """The width of the encoder registers (:attr:`Observation.encoder_counts` wrap at
    ``2**encoder_bits``)."""


_OBSERVATION_FIELDS = ("t_s", "pose_est", "encoder_counts", "gyro_radps", "target", "obstacles",
                       "scan")
_COMMAND_FIELDS = ("v_mps", "omega_radps", "left_radps", "right_radps", "mode", "force_xy",
                   "events", "done")


class Observation:
    """What the controller gets every control tick (fields are read-only).

    ``t_s``: simulated time; ``pose_est``: the dead-reckoned :class:`Pose` (paper B's Eq. 9
    from the encoders and the gyro); ``encoder_counts``: the (left, right) encoder registers,
    raw integers that wrap (``task.robot.encoder_counts_per_rev`` per revolution: 4096 for the
    Dynamixels); ``gyro_radps``: the gyro's yaw-rate reading, bias and noise included;
    ``target``: the current :class:`Target`; ``obstacles``:
    the map the controller may know, a tuple of :class:`MapObstacle` where each is now (the
    same tuple object every tick while nothing moves); ``scan``: the newest :class:`Scan` on
    the ticks a new one exists, else None.
    """

    def __init__(self, t_s: float, pose_est: Pose, encoder_counts: tuple, gyro_radps: float,
                 target: Target, obstacles: tuple, scan: Scan | None = None) -> None:
        self.t_s = t_s
        self.pose_est = pose_est
        self.encoder_counts = encoder_counts
        self.gyro_radps = gyro_radps
        self.target = target
        self.obstacles = obstacles
        self.scan = scan

    def __repr__(self) -> str:
        return _repr(self, _OBSERVATION_FIELDS)

    def __reduce__(self):
        return Observation, tuple(getattr(self, f) for f in _OBSERVATION_FIELDS)


class Command:
    """A controller's answer: ``Command(v_mps=..., omega_radps=...)`` or
    ``Command(left_radps=..., right_radps=...)`` (fields are read-only).

    For (v, omega) the testbed applies Eq. 7 and, where a wheel would exceed what the servos can
    deliver, scales both wheels by the same factor (the turn is kept). The rest is diagnostics
    for the trace, the MCAP log and the plots: ``mode`` (a short name such as ``"drive"``),
    ``force_xy`` (the field the law follows, any units), ``events`` (texts logged at this tick)
    and ``done`` (the controller has arrived and stopped: the run ends once the wheels stop).
    """

    def __init__(self, v_mps: Any = None, omega_radps: Any = None, left_radps: Any = None,
                 right_radps: Any = None, mode: Any = "drive", force_xy: Any = None,
                 events: Any = NO_EVENTS, done: Any = False) -> None:
        self.v_mps = v_mps
        self.omega_radps = omega_radps
        self.left_radps = left_radps
        self.right_radps = right_radps
        self.mode = mode
        self.force_xy = force_xy
        self.events = events
        self.done = done

    def replace(self, **changes: Any) -> Command:
        """A copy with some fields changed."""
        fields = {f: getattr(self, f) for f in _COMMAND_FIELDS}
        fields.update(changes)
        return Command(**fields)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Command):
            return NotImplemented
        return all(getattr(self, f) == getattr(other, f) for f in _COMMAND_FIELDS)

    def __hash__(self) -> int:
        return hash(tuple(getattr(self, f) for f in _COMMAND_FIELDS))

    def __repr__(self) -> str:
        return _repr(self, _COMMAND_FIELDS)

    def __reduce__(self):
        return Command, tuple(getattr(self, f) for f in _COMMAND_FIELDS)


def _repr(obj: Any, fields: tuple[str, ...]) -> str:
    return f"{type(obj).__name__}(" + ", ".join(f"{f}={getattr(obj, f)!r}" for f in fields) + ")"


class Controller:
    """Base class of controllers (inheriting is optional: any object with ``step`` works, and
    so does a plain callable ``obs -> Command``).

    A controller with parameters declares them as a dataclass, either ``params=`` at
    registration or a nested ``Params`` class; the testbed fills it from the scenario's
    ``[controller]`` keys and builds the controller as ``Class(params)``. A controller that
    needs a sensor the scenario may leave out declares it in ``sensors`` (``("lidar",)`` for
    one that reads ``obs.scan``): a scenario without it is refused before the run, naming the
    key to set (:mod:`apf_mj.control.needs`).
    """

    #: The parameter dataclass, or None for a controller without parameters.
    Params = None
    #: The sensors this controller needs, of ``"encoders"``, ``"gyro"`` and ``"lidar"`` (only
    #: the lidar can be missing): a class attribute such as ``sensors = ("lidar",)``.
    sensors = ()

    def __init__(self, params: Any = None) -> None:
        if params is None and self.Params is not None:
            params = self.Params()
        self.params = params
        self.task = None

    def reset(self, task: Task) -> None:
        """Forget everything from a previous run; ``task`` says what this run is."""
        self.task = task

    def step(self, obs: Observation) -> Command:
        """The command for this tick."""
        raise NotImplementedError
