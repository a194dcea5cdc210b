"""The scenario schema: one frozen dataclass per TOML table, one field declaration per key.

The schema is explained in ``docs/scenario-keys.md``; a key is declared with
:func:`apf_mj.control.keys.key` (default, description, accepted range).
"""

from __future__ import annotations

from dataclasses import MISSING, dataclass, field
from typing import Any

from apf_mj.control.keys import key as _key
from apf_mj.experiments.scenario.geometry import OBSTACLE_SHAPES, Footprint, footprint
from apf_mj.experiments.scenario.spec import NOT_A_KEY
from apf_mj.sim.motion import PATH_MODES, PathWalker
from apf_mj.sim.names import POINT_OBSTACLE_RADIUS_M

__all__ = [
    "MAX_PHYSICS_STEPS", "HEADING_SOURCES", "MAP_SOURCES", "OBSTACLE_SHAPES", "DEFAULT_KIND",
    "ControllerConfig", "Expect", "Floor", "Goal", "LidarConfig", "Obstacle", "Pose2",
    "SensorConfig", "SimConfig", "Waypoint"
]

#: Accepted values of ``sensors.heading_source``.
HEADING_SOURCES: tuple[str, ...] = ("gyro", "encoders")
#: Accepted values of ``controller.map``.
MAP_SOURCES: tuple[str, ...] = ("known", "sensed")
#: ``controller.kind`` when the file gives none.
DEFAULT_KIND = "apf_force"

POSITION_LIMIT_M = 1000
MAX_OBSTACLES = 1000
MAX_WAYPOINTS = 1000
MAX_PATH_POINTS = 1000
MAX_OBSTACLE_SPEED_MPS = 20
SEED_MAX = 2**32 - 1
#: Longest run a scenario may ask for, in physics steps (3600 s at 5 ms is 720 000): beyond it a
#: run would take hours and its trace gigabytes, so it is refused up front.
MAX_PHYSICS_STEPS: int = 2_000_000

_REQUIRED: Any = MISSING


@dataclass(frozen=True)
class Pose2:
    """``[start]``: a planar pose in the world frame."""

    x_m: float = _key(
        0.0, "Start x position in the world frame.", ge=-POSITION_LIMIT_M, le=POSITION_LIMIT_M
    )
    y_m: float = _key(
        0.0, "Start y position in the world frame.", ge=-POSITION_LIMIT_M, le=POSITION_LIMIT_M
    )
    heading_rad: float = _key(0.0, "Start heading, counter-clockwise from the world x axis.")


@dataclass(frozen=True)
class Goal:
    """``[goal]``: where the robot should go and how close counts as reached."""

    x_m: float = _key(
        _REQUIRED,
        "Goal x position in the world frame.",
        ge=-POSITION_LIMIT_M,
        le=POSITION_LIMIT_M,
    )
    y_m: float = _key(
        _REQUIRED,
        "Goal y position in the world frame.",
        ge=-POSITION_LIMIT_M,
        le=POSITION_LIMIT_M,
    )
    tolerance_m: float = _key(
        0.1,
        "The goal counts as reached when the true position is within this distance of it.",
        gt=0,
        le=10,
    )
    must_stop: bool = _key(
        True,
        "true: the goal is reached once the robot is at rest within the tolerance (its "
        "controller said done, or its true position has not moved 1 cm there in "
        "sim.stuck_timeout_s), or is within it when duration_s runs out; false: as soon as the "
        "true position is within the tolerance, once every waypoint is passed, which ends the "
        "run (the BARN challenge's rule).",
    )


@dataclass(frozen=True)
class Floor:
    """``[floor]``: the ground the robot drives on."""

    friction: float = _key(
        1.0, "Sliding friction coefficient between the wheels and the floor.", gt=0, le=5
    )


@dataclass(frozen=True)
class Obstacle:
    """``[[obstacles]]``: an obstacle known to the controller: a cylindrical post (``shape =
    "circle"``, the default), static or moving, or a static box or wall.

    A moving obstacle (non-empty ``path``) stands at ``(x_m, y_m)`` until ``start_time_s``, then
    walks at ``speed_mps`` along straight segments from ``(x_m, y_m)`` through the points of
    ``path`` in order. At the end of the path it stops (``path_mode = "stop"``), walks back to
    ``(x_m, y_m)`` and round again (``"loop"``), or walks the path backwards to ``(x_m, y_m)``
    and forwards again (``"reverse"``). :meth:`position_at` gives its centre at any time.

    A box (``shape = "box"``) is centred at ``(x_m, y_m)``, ``size_x_m`` by ``size_y_m``, turned
    by ``yaw_rad``; a wall (``shape = "wall"``) is a box along the segment from ``(x_m, y_m)``
    to ``(x2_m, y2_m)``, ``thickness_m`` across. Each shape takes only its own keys
    (:data:`apf_mj.experiments.scenario.geometry.SHAPE_KEYS`); :attr:`footprint` is the outline of
    any.
    """

    x_m: float = _key(
        _REQUIRED,
        "Obstacle centre x in the world frame (a moving obstacle's start point, a wall's first "
        "end).",
        ge=-POSITION_LIMIT_M,
        le=POSITION_LIMIT_M,
    )
    y_m: float = _key(
        _REQUIRED,
        "Obstacle centre y in the world frame (a moving obstacle's start point, a wall's first "
        "end).",
        ge=-POSITION_LIMIT_M,
        le=POSITION_LIMIT_M,
    )
    radius_m: float = _key(
        0.0,
        "A circle's radius; 0 is a point obstacle (paper B), built as a thin post of "
        f"radius {POINT_OBSTACLE_RADIUS_M} m.",
        ge=0,
        le=50,
    )
    height_m: float = _key(
        0.3, "Height of the post, box or wall (visual and collision).", gt=0, le=10
    )
    path: tuple[tuple[float, float], ...] = _key(
        (),
        "Points [x_m, y_m] a moving obstacle (a circle) walks through in order, starting from its "
        "x_m, y_m; absent: a static obstacle.",
        ge=-POSITION_LIMIT_M,
        le=POSITION_LIMIT_M,
        min_items=1,
        max_items=MAX_PATH_POINTS,
    )
    speed_mps: float = _key(
        0.0,
        "Walking speed along the path; > 0 with a path, 0 (or absent) without one.",
        ge=0,
        le=MAX_OBSTACLE_SPEED_MPS,
    )
    path_mode: str = _key(
        "stop",
        "At the end of the path: stop there, loop (walk back to x_m, y_m and round again) or "
        "reverse (walk the path backwards and forwards); only with a path.",
        choices=PATH_MODES,
    )
    start_time_s: float = _key(
        0.0,
        "The obstacle stands at x_m, y_m until this time, then walks; only with a path.",
        ge=0,
        le=3600,
    )
    shape: str = _key(
        "circle",
        "circle: a post of radius_m, static or moving; box: a rectangle size_x_m by size_y_m "
        "centred at x_m, y_m, turned by yaw_rad; wall: a box along the segment from x_m, y_m to "
        "x2_m, y2_m, thickness_m across. Boxes and walls do not move; each shape takes only its "
        "own keys.",
        choices=OBSTACLE_SHAPES,
    )
    size_x_m: float | None = _key(
        None,
        'A box\'s full size along its own x axis (shape = "box", required there).',
        gt=0,
        le=2 * POSITION_LIMIT_M,
    )
    size_y_m: float | None = _key(
        None,
        'A box\'s full size along its own y axis (shape = "box", required there).',
        gt=0,
        le=2 * POSITION_LIMIT_M,
    )
    yaw_rad: float = _key(
        0.0,
        'A box\'s rotation about z, counter-clockwise from the world x axis to its own x axis '
        '(shape = "box").',
    )
    x2_m: float | None = _key(
        None,
        'A wall\'s other end x; it runs from x_m, y_m to x2_m, y2_m (shape = "wall", required '
        "there).",
        ge=-POSITION_LIMIT_M,
        le=POSITION_LIMIT_M,
    )
    y2_m: float | None = _key(
        None,
        'A wall\'s other end y (shape = "wall", required there).',
        ge=-POSITION_LIMIT_M,
        le=POSITION_LIMIT_M,
    )
    thickness_m: float = _key(
        0.1,
        'A wall\'s thickness, across its segment (shape = "wall"); the wall is exactly as long as '
        "its segment (to close a corner, run one wall on by half a thickness).",
        gt=0,
        le=10,
    )

    @property
    def moving(self) -> bool:
        """True for a moving obstacle (one with a path)."""
        return bool(self.path)

    @property
    def footprint(self) -> Footprint:
        """The outline on the floor at the start: a circle (a point obstacle as the thin post it
        is built as) or a box (a wall's along its segment), with centre, half sizes and yaw."""
        return footprint(self)

    def position_at(self, t_s: float) -> tuple[float, float]:
        """The obstacle's centre ``(x, y)`` in metres at simulated time ``t_s`` (seconds).

        Constant for a static obstacle (a wall's centre is its segment's midpoint); a moving
        one walks as the class notes describe (:class:`apf_mj.sim.motion.PathWalker`, which the
        simulation loop uses too).
        """
        if not self.path:
            if self.shape == "wall":
                fp = self.footprint
                return fp.x_m, fp.y_m
            return self.x_m, self.y_m
        return self.walker().position(t_s)

    def walker(self) -> PathWalker:
        """The :class:`apf_mj.sim.motion.PathWalker` of a moving obstacle (``ValueError`` if
        static)."""
        if not self.path:
            raise ValueError("a static obstacle (no path) does not walk")
        return PathWalker(
            (self.x_m, self.y_m), self.path, self.speed_mps, self.path_mode, self.start_time_s
        )


@dataclass(frozen=True)
class Waypoint:
    """``[[waypoints]]``: a point of the route, reached in turn before the goal."""

    x_m: float = _key(
        _REQUIRED, "Waypoint x in the world frame.", ge=-POSITION_LIMIT_M, le=POSITION_LIMIT_M
    )
    y_m: float = _key(
        _REQUIRED, "Waypoint y in the world frame.", ge=-POSITION_LIMIT_M, le=POSITION_LIMIT_M
    )
    tolerance_m: float | None = _key(
        None,
        "The route moves on to the next waypoint once the estimated position is within this "
        "distance (the robot does not stop); unset: goal.tolerance_m.",
        gt=0,
        le=10,
    )


@dataclass(frozen=True)
class ControllerConfig:
    """``[controller]``: the control law, ``kind`` (a registered name, see
    :mod:`apf_mj.control.registry`) and ``params``, an instance of that kind's parameter dataclass
    (None for a controller without parameters), and ``map``, what the controller is told of
    the obstacles (for every kind). The table's other keys fill ``params``; ``params=None``
    stands for the kind's defaults. A plain record: the loader fills ``params`` from the
    registry (:func:`apf_mj.experiments.scenario.controller.controller_params`), building one
    imports no law.
    """

    kind: str = _key(
        DEFAULT_KIND,
        "Control law: apf_force is paper B's force-based field, distance_vector paper A's "
        "distance-vector field; other kinds are registered controllers "
        "(apf_mj.register_controller, entry points), and from the command line "
        "(--controller) or Python an import path module:Class.",
    )
    params: Any = field(default=None, metadata={NOT_A_KEY: True})
    map: str = _key(
        "known",
        "What the controller knows of the obstacles: known is the a-priori map (every obstacle "
        "where it is, the papers' assumption); sensed is an empty map, the obstacles seen only "
        "in the lidar's scans (needs sensors.lidar.enabled = true). Any kind; kept by "
        "--controller.",
        choices=MAP_SOURCES,
    )


@dataclass(frozen=True)
class SimConfig:
    """``[sim]``: simulation rates."""

    physics_dt_s: float = _key(
        0.005,
        "MuJoCo physics time step (0.005 s: the largest at which the physics tests hold; see the"
        " README).",
        ge=1e-4,
        le=0.01,
    )
    ctrl_dt_s: float = _key(
        0.02,
        "Control period (sensors read, controller run); an integer multiple of physics_dt_s.",
        ge=1e-3,
        le=1,
    )
    stuck_timeout_s: float = _key(
        30.0,
        "A run ends as failed ('stuck') once the robot's true position has not moved 1 cm in "
        "this long before it arrives, outside the goal's tolerance; inside it, the robot is at "
        "rest there and the run ends with the goal reached.",
        gt=0,
        le=3600,
    )
    step_timeout_s: float = _key(
        10.0,
        "Wall-clock seconds one controller call may take; a longer one ends the run as failed "
        "('controller_timeout', naming the tick).",
        gt=0,
        le=86400,
    )
    wall_timeout_s: float | None = _key(
        None,
        "Wall-clock seconds the whole run may take; past them it ends as failed "
        "('controller_timeout'). Unset: 60 s plus ten times duration_s.",
        gt=0,
        le=864000,
    )

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return round(self.ctrl_dt_s / self.physics_dt_s)


@dataclass(frozen=True)
class LidarConfig:
    """``[sensors.lidar]``: a planar scanning range finder on the robot, by default like the
    TurtleBot3's LDS-01 (360 beams a degree apart, 0.12 to 3.5 m, about 5 scans a second)."""

    enabled: bool = _key(False, "Whether the robot carries the lidar (the scans are simulated).")
    beams: int = _key(
        360, "Beams per scan, evenly spaced over the field of view (fov_deg; 360 beams over a "
        "full turn: one per degree).", ge=1, le=4096,
    )
    fov_deg: float = _key(
        360.0, "Field of view, centred on the lidar's forward axis (the site's x): 360 is a full "
        "turn, beam i at i * 360 / beams degrees; less spreads the beams from -fov_deg/2 to "
        "+fov_deg/2, both ends included (270: a Jackal's front lidar).", gt=0, le=360,
    )
    range_min_m: float = _key(
        0.12, "Shortest range the lidar measures; a nearer hit reads as no hit.", ge=0, le=100
    )
    range_max_m: float = _key(
        3.5, "Longest range the lidar measures; beyond it a beam reads as no hit.", gt=0,
        le=1000,
    )
    rate_hz: float = _key(5.0, "Scans per second (the LDS-01 turns at about 5 Hz).", gt=0,
                          le=1000)
    noise_std_m: float = _key(
        0.01, "Standard deviation of a range's Gaussian noise, the part independent of the "
        "range.", ge=0, le=1,
    )
    noise_range_fraction: float = _key(
        0.01, "The part of a range's noise standard deviation proportional to the range (0.01: "
        "1 % of it), added to noise_std_m.", ge=0, le=1,
    )
    dropout_fraction: float = _key(
        0.0, "Fraction of beams that return nothing, at random (read as no hit).", ge=0, lt=1
    )


@dataclass(frozen=True)
class SensorConfig:
    """``[sensors]``: what the odometry sees, and the lidar."""

    heading_source: str = _key(
        "gyro",
        "Heading of the odometry from the integrated gyro or from the wheel encoders.",
        choices=HEADING_SOURCES,
    )
    gyro_noise_std_radps: float = _key(
        0.002, "Standard deviation of the gyro's white noise.", ge=0, le=10
    )
    gyro_bias_radps: float = _key(0.0, "Constant bias of the gyro.", ge=-10, le=10)
    encoder_bits: int = _key(
        32, "Width of the encoder count registers; counts wrap at 2**encoder_bits.", ge=8, le=32
    )
    lidar: LidarConfig = _key(
        LidarConfig(),
        "A planar scanning lidar on the robot, off by default; the defaults are the TurtleBot3's "
        "LDS-01 (360 beams at 1 degree, 0.12 to 3.5 m, about 5 Hz).",
    )


@dataclass(frozen=True)
class Expect:
    """``[expect]``: assertions the pytest plugin checks; an absent key is not checked."""

    reached: bool | None = _key(None, "Whether the run must reach the goal (or must not).")
    max_goal_error_m: float | None = _key(
        None, "Largest accepted final distance between the robot and the goal.", ge=0
    )
    min_clearance_m: float | None = _key(
        None, "Smallest accepted clearance (summary.json's min_clearance_m: the robot's "
        "collision geoms to the obstacles' geoms)."
    )
    max_collisions: int | None = _key(
        None, "Largest accepted number of robot-obstacle contacts.", ge=0
    )
    max_time_to_goal_s: float | None = _key(
        None, "Latest accepted time at which the goal is reached.", gt=0
    )
    seeds: tuple[int, ...] = _key(
        (),
        "Seeds the plugin runs the scenario with (distinct); empty: just the scenario's seed.",
        ge=0,
        le=SEED_MAX,
        unique=True,
    )
    maps: tuple[str, ...] = _key(
        (),
        "Maps the plugin checks the scenario with, each with every seed: \"known\" (the "
        "a-priori map) and \"sensed\" (the lidar on, the controller told no obstacles); "
        "empty: the scenario's own controller.map.",
        choices=("known", "sensed"),
        unique=True,
    )
