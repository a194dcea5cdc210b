"""Scenario files: the TOML schema, its validation with one-line messages, and dotted overrides.

A scenario is a TOML file describing one run: which robot, where it starts, where the goal is,
the floor, the obstacles known a priori, the controller and its gains, the simulation rates, the
sensor noise and (for the pytest plugin) what the run is expected to achieve. Units are part of
every key name. Example::

    name = "paper-b-env4"
    robot = "ddmr_xl430"        # one of apf_mj.names.ROBOT_NAMES
    seed = 0
    duration_s = 120.0          # the run ends, not reached, after this
    [start]
    x_m = 0.0
    y_m = 0.0
    heading_rad = 0.0
    [goal]
    x_m = 1.5
    y_m = 0.0
    tolerance_m = 0.1
    [floor]
    friction = 1.0
    [controller]
    kind = "apf_force"          # selects the parameter set; its keys sit flat in this table
    k_att = 1.0
    [[obstacles]]               # repeatable
    x_m = 0.2
    y_m = 0.0
    radius_m = 0.0              # 0: a point obstacle, as in paper B
    [[obstacles]]               # a moving one: walks from x_m, y_m through the path
    x_m = 1.0
    y_m = -1.0
    radius_m = 0.1
    path = [[1.0, 1.0], [0.5, 1.0]]
    speed_mps = 0.2
    path_mode = "reverse"       # at the end: "stop" (default), "loop" or "reverse"
    start_time_s = 2.0          # stands still until then
    [[waypoints]]               # repeatable: a route, each point reached in turn before [goal]
    x_m = 0.8
    y_m = 0.4
    tolerance_m = 0.2           # unset: goal.tolerance_m
    [sim]
    physics_dt_s = 0.005
    ctrl_dt_s = 0.02            # an integer multiple of physics_dt_s
    [sensors]
    heading_source = "gyro"     # or "encoders"
    [expect]                    # only read by the pytest plugin
    reached = true
    seeds = [0, 1, 2]

Only ``name``, ``robot``, ``duration_s``, ``goal.x_m`` and ``goal.y_m`` are required; every other
key has a default. :func:`describe_keys` lists every key with its default, its description and
its accepted range (durations in (0, 3600] s, positions within +-1000 m, at most 1000
obstacles, ...).

Validation is strict. Unknown keys (at any level), missing required keys, wrong types (a bool is
not a number; an integer is accepted where a float is expected, but a float is never accepted
where an integer is), NaN and infinities, and out-of-range values are all errors. A start, goal
or waypoint inside an obstacle (at its initial position, for a moving one), a control period that
is not an integer multiple of the physics step, a path with no speed, and motion keys
(``speed_mps``, ``path_mode``, ``start_time_s``) on an obstacle without a path are errors too, as
is a controller key of another kind than the selected one. Every error is a
:class:`ScenarioError` whose message is one line::

    <source>: <dotted.key>: expected <what>, got <value>

for instance ``env4.toml: controller.k_att: expected a finite number > 0, got -1.0``. Items of
``[[obstacles]]`` are written ``obstacles[<i>].x_m`` (counted from 0), points of a path
``obstacles[<i>].path[<j>]``.

Moving obstacles: an obstacle with a non-empty ``path`` (an array of ``[x_m, y_m]`` points)
walks at ``speed_mps`` from its ``x_m, y_m`` through the points in order, from ``start_time_s``
on, and at the end stops, loops back to its start or reverses (``path_mode``);
:meth:`Obstacle.position_at` is that motion. ``path = []`` is an error (leave the key out).
Routes: ``[[waypoints]]`` are reached in turn before the goal; :attr:`Scenario.route` lists them
with resolved tolerances.

Overrides (``apf-mj run --set KEY=VALUE``) are strings ``dotted.key=value``. The value is read as
a TOML value (``2``, ``1.5``, ``true``, ``"text"``, ``[0, 1]``, ``{x_m = 1, y_m = 0}``) and, when
that fails, taken as a bare string, so ``robot=ddmr_xl430`` works (quote strings that look like
TOML values: ``name='"true"'``). Array-of-table items are addressed by index:
``obstacles.1.x_m=0.3``; the index one past the last item appends a new item. Overrides are
applied in order to the raw data before validation, then the whole scenario is validated as if it
had been written in the file; an error caused by an override names it in its source, e.g.
``env4.toml (--set controller.k_att=abc): controller.k_att: expected ..., got 'abc'``.

Adding a key is one field declaration with :func:`_key` (default, description, range). Adding a
controller kind is one parameter dataclass plus one field of :class:`ControllerConfig` named after
the kind; :data:`CONTROLLER_KINDS` is derived from those fields (``apf_force``: paper B,
``distance_vector``: paper A). Parameters that several kinds share (``stop_fraction``) are
listed once by :func:`describe_keys`.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import functools
import json
import math
import os
import re
import sys
import types
from collections.abc import Mapping, Sequence
from dataclasses import MISSING, dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Union, get_args, get_origin, get_type_hints

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from apf_mj.errors import ScenarioError
from apf_mj.motion import PATH_MODES, PathWalker
from apf_mj.names import POINT_OBSTACLE_RADIUS_M, ROBOT_NAMES

__all__ = [
    "CONTROLLER_KINDS",
    "MAX_PHYSICS_STEPS",
    "HEADING_SOURCES",
    "ApfForceParams",
    "ControllerConfig",
    "ControllerParams",
    "DistanceVectorParams",
    "Expect",
    "Floor",
    "Goal",
    "Obstacle",
    "Pose2",
    "Scenario",
    "ScenarioError",
    "SensorConfig",
    "SimConfig",
    "Waypoint",
    "describe_keys",
    "load_scenario",
    "parse_scenario",
    "scenario_from_dict",
]

#: Accepted values of ``sensors.heading_source``.
HEADING_SOURCES: tuple[str, ...] = ("gyro", "encoders")

_POSITION_LIMIT_M = 1000
_MAX_OBSTACLES = 1000
_MAX_WAYPOINTS = 1000
_MAX_PATH_POINTS = 1000
_MAX_OBSTACLE_SPEED_MPS = 20
_SEED_MAX = 2**32 - 1
#: Longest run a scenario may ask for, in physics steps (3600 s at 5 ms is 720 000): beyond it a
#: run would take hours and its trace gigabytes, so it is refused up front.
MAX_PHYSICS_STEPS: int = 2_000_000

#: Relative tolerance of the "ctrl_dt_s is an integer multiple of physics_dt_s" check.
_MULTIPLE_RTOL = 1e-9
#: Key of the :class:`_Spec` in a dataclass field's metadata.
_SPEC = "apf_mj.scenario.spec"
#: Longest ``repr`` of a value quoted in an error message.
_MAX_REPR = 80
_REQUIRED: Any = MISSING


# --------------------------------------------------------------------------------------------
# Field specs: one declaration per key (default, description, range)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Spec:
    """Constraints and description of one scenario key (kept in the field's metadata)."""

    doc: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[str, ...] = ()
    nonempty: bool = False
    min_items: int | None = None
    max_items: int | None = None
    unique: bool = False


def _key(
    default: Any,
    doc: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    choices: tuple[str, ...] = (),
    nonempty: bool = False,
    min_items: int | None = None,
    max_items: int | None = None,
    unique: bool = False,
) -> Any:
    """Declare a scenario key: a dataclass field carrying its description and constraints.

    The field's type annotation gives the key's type; ``gt``/``ge``/``lt``/``le`` bound numbers
    (and the items of number arrays, the coordinates of point arrays), ``choices`` lists accepted
    strings, ``min_items``/``max_items`` bound array lengths (an array with ``min_items`` is left
    out of :meth:`Scenario.to_dict` while empty, since it cannot be written empty), ``unique``
    forbids repeated array items.
    """
    spec = _Spec(
        doc=doc,
        gt=gt,
        ge=ge,
        lt=lt,
        le=le,
        choices=choices,
        nonempty=nonempty,
        min_items=min_items,
        max_items=max_items,
        unique=unique,
    )
    return field(default=default, metadata={_SPEC: spec})


# --------------------------------------------------------------------------------------------
# The schema
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Pose2:
    """``[start]``: a planar pose in the world frame."""

    x_m: float = _key(
        0.0, "Start x position in the world frame.", ge=-_POSITION_LIMIT_M, le=_POSITION_LIMIT_M
    )
    y_m: float = _key(
        0.0, "Start y position in the world frame.", ge=-_POSITION_LIMIT_M, le=_POSITION_LIMIT_M
    )
    heading_rad: float = _key(0.0, "Start heading, counter-clockwise from the world x axis.")


@dataclass(frozen=True)
class Goal:
    """``[goal]``: where the robot should go and how close counts as reached."""

    x_m: float = _key(
        _REQUIRED,
        "Goal x position in the world frame.",
        ge=-_POSITION_LIMIT_M,
        le=_POSITION_LIMIT_M,
    )
    y_m: float = _key(
        _REQUIRED,
        "Goal y position in the world frame.",
        ge=-_POSITION_LIMIT_M,
        le=_POSITION_LIMIT_M,
    )
    tolerance_m: float = _key(
        0.1,
        "The goal counts as reached when the true position is within this distance of it.",
        gt=0,
        le=10,
    )


@dataclass(frozen=True)
class Floor:
    """``[floor]``: the ground the robot drives on."""

    friction: float = _key(
        1.0, "Sliding friction coefficient between the wheels and the floor.", gt=0, le=5
    )


@dataclass(frozen=True)
class Obstacle:
    """``[[obstacles]]``: a cylindrical post known to the controller, static or moving.

    A moving obstacle (non-empty ``path``) stands at ``(x_m, y_m)`` until ``start_time_s``, then
    walks at ``speed_mps`` along straight segments from ``(x_m, y_m)`` through the points of
    ``path`` in order. At the end of the path it stops (``path_mode = "stop"``), walks back to
    ``(x_m, y_m)`` and round again (``"loop"``), or walks the path backwards to ``(x_m, y_m)``
    and forwards again (``"reverse"``). :meth:`position_at` gives its centre at any time.
    """

    x_m: float = _key(
        _REQUIRED,
        "Obstacle centre x in the world frame (a moving obstacle's start point).",
        ge=-_POSITION_LIMIT_M,
        le=_POSITION_LIMIT_M,
    )
    y_m: float = _key(
        _REQUIRED,
        "Obstacle centre y in the world frame (a moving obstacle's start point).",
        ge=-_POSITION_LIMIT_M,
        le=_POSITION_LIMIT_M,
    )
    radius_m: float = _key(
        0.0,
        "Obstacle radius; 0 is a point obstacle (paper B), built as a thin post of "
        f"radius {POINT_OBSTACLE_RADIUS_M} m.",
        ge=0,
        le=50,
    )
    height_m: float = _key(0.3, "Height of the post (visual and collision).", gt=0, le=10)
    path: tuple[tuple[float, float], ...] = _key(
        (),
        "Points [x_m, y_m] a moving obstacle walks through in order, starting from its x_m, y_m; "
        "absent: a static obstacle.",
        ge=-_POSITION_LIMIT_M,
        le=_POSITION_LIMIT_M,
        min_items=1,
        max_items=_MAX_PATH_POINTS,
    )
    speed_mps: float = _key(
        0.0,
        "Walking speed along the path; > 0 with a path, 0 (or absent) without one.",
        ge=0,
        le=_MAX_OBSTACLE_SPEED_MPS,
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

    @property
    def moving(self) -> bool:
        """True for a moving obstacle (one with a path)."""
        return bool(self.path)

    def position_at(self, t_s: float) -> tuple[float, float]:
        """The obstacle's centre ``(x, y)`` in metres at simulated time ``t_s`` (seconds).

        Constant for a static obstacle; a moving one walks as the class notes describe
        (:class:`apf_mj.motion.PathWalker`, which the simulation loop uses too).
        """
        if not self.path:
            return self.x_m, self.y_m
        return self.walker().position(t_s)

    def walker(self) -> PathWalker:
        """The :class:`apf_mj.motion.PathWalker` of a moving obstacle (``ValueError`` if static)."""
        if not self.path:
            raise ValueError("a static obstacle (no path) does not walk")
        return PathWalker(
            (self.x_m, self.y_m), self.path, self.speed_mps, self.path_mode, self.start_time_s
        )


@dataclass(frozen=True)
class Waypoint:
    """``[[waypoints]]``: a point of the route, reached in turn before the goal."""

    x_m: float = _key(
        _REQUIRED, "Waypoint x in the world frame.", ge=-_POSITION_LIMIT_M, le=_POSITION_LIMIT_M
    )
    y_m: float = _key(
        _REQUIRED, "Waypoint y in the world frame.", ge=-_POSITION_LIMIT_M, le=_POSITION_LIMIT_M
    )
    tolerance_m: float | None = _key(
        None,
        "The route moves on to the next waypoint once the estimated position is within this "
        "distance (the robot does not stop); unset: goal.tolerance_m.",
        gt=0,
        le=10,
    )


@dataclass(frozen=True)
class ApfForceParams:
    """``[controller]`` keys when ``kind = "apf_force"``: paper B's force-based field."""

    k_att: float = _key(1.0, "Attractive gain of the goal force.", gt=0)
    k_rep: float = _key(0.05, "Repulsive gain of the obstacle forces.", gt=0)
    safe_distance_m: float = _key(
        0.2, "Obstacles farther than this from the robot exert no repulsive force.", gt=0
    )
    max_speed_mps: float = _key(0.1, "Upper limit of the commanded forward speed.", gt=0)
    speed_gain_mps: float = _key(
        0.1, "Forward speed per unit force: speed = min(max_speed_mps, speed_gain_mps * |F|).", gt=0
    )
    heading_gain_per_s: float = _key(
        2.0, "Yaw rate per radian of heading error: omega = heading_gain_per_s * error.", gt=0
    )
    max_yaw_rate_radps: float = _key(1.5, "Upper limit of the commanded yaw rate.", gt=0)
    stop_fraction: float = _key(
        0.5,
        "Stop once the estimated goal distance is below stop_fraction * goal.tolerance_m.",
        gt=0,
        le=1,
    )
    stall_window_s: float = _key(
        4.0, "Window over which progress towards the goal is measured to detect a stall.", gt=0
    )
    stall_progress_m: float = _key(
        0.03, "Less progress than this over stall_window_s counts as a local minimum.", gt=0
    )
    escape_progress_m: float = _key(
        0.05, "Progress that ends a local-minimum escape manoeuvre.", gt=0
    )
    escape_timeout_s: float = _key(20.0, "Longest a local-minimum escape may last.", gt=0)


@dataclass(frozen=True)
class DistanceVectorParams:
    """``[controller]`` keys when ``kind = "distance_vector"``: paper A's distance-vector field.

    The law (Eqs. 7-13, :class:`apf_mj.controllers.DistanceVectorController`): ``d_res = d_g +
    d_rep``, ``v = v_max`` outside the docking radius ``k_r`` of ``|d_res|`` and
    ``v_max |d_res| / k_r`` inside, ``omega = omega_max sin(heading error of d_res)``.

    Defaults are paper A's where it gives them (``v_max = 1 m/s``, ``rho_0 = 3 m``). Its
    ``omega_max`` is garbled in the text ("5 1/s"); read as pi/5 = 0.628 rad/s, the only reading
    with a 5 that suits a 1 m/s robot (turning circle radius 1.6 m). ``k_r`` is not given;
    1 m (one second at v_max). ``eta`` is not given either; 250 m^3 makes a 0.5 m person's
    distance vector as long as a 14 m goal vector (half of paper A's 28 m run) at 1.5 m from
    its surface (``eta = 2 * 14 / (1/1.5 - 1/3)^2 = 252``): 1.5 m is about what a 1 m/s robot
    turning at pi/5 rad/s travels while it moves 1.2 m (person radius 0.5 m plus a 0.7 m
    footprint) sideways, so the turn is well under way by then.
    """

    v_max_mps: float = _key(1.0, "Forward speed outside the docking area (paper A: 1 m/s).", gt=0)
    omega_max_radps: float = _key(
        0.628,
        "Largest yaw rate: omega = omega_max_radps * sin(heading error); paper A's value is "
        "garbled ('5 1/s'), read as pi/5 rad/s.",
        gt=0,
    )
    docking_radius_m: float = _key(
        1.0,
        "k_r: once the resultant distance vector is shorter than this, the speed falls in "
        "proportion to its length (v = v_max_mps * |d_res| / k_r); not given in paper A.",
        gt=0,
    )
    eta: float = _key(
        250.0,
        "FIRAS gain in m^3: an obstacle's distance vector has length 1/2 eta (1/rho - 1/rho_0)^2 "
        "at surface distance rho; not given in paper A (chosen so that a 0.5 m person deflects "
        "a 1 m/s robot in time).",
        gt=0,
    )
    influence_m: float = _key(
        3.0,
        "rho_0: obstacles farther than this from P, measured from their surface, have no effect "
        "(paper A: 3 m).",
        gt=0.001,
    )
    stop_fraction: float = _key(
        0.5,
        "Stop once the estimated goal distance is below stop_fraction * goal.tolerance_m.",
        gt=0,
        le=1,
    )
    control_point_offset_m: float | None = _key(
        None,
        "d: how far ahead of the wheel axle the point P lies where obstacles are sensed; unset: "
        "the robot model's control_point site (0 for a robot without one).",
        ge=0,
        le=10,
    )


#: The parameters of one controller kind.
ControllerParams = ApfForceParams | DistanceVectorParams


@dataclass(frozen=True)
class ControllerConfig:
    """``[controller]``: the control law.

    ``kind`` selects the law; the table's other keys are that kind's parameters and populate the
    field named after the kind. Every field besides ``kind`` is one kind (its type is the kind's
    parameter dataclass): adding a kind is one parameter dataclass and one field here.
    """

    kind: str = _key(
        "apf_force",
        "Control law: apf_force is paper B's force-based field, distance_vector paper A's "
        "distance-vector field.",
    )
    apf_force: ApfForceParams = _key(ApfForceParams(), "Parameters of the apf_force law (paper B).")
    distance_vector: DistanceVectorParams = _key(
        DistanceVectorParams(), "Parameters of the distance_vector law (paper A)."
    )

    @property
    def params(self) -> ControllerParams:
        """The parameters of the selected kind."""
        params: ControllerParams = getattr(self, self.kind)
        return params


#: Accepted values of ``controller.kind``: the fields of :class:`ControllerConfig` but ``kind``.
CONTROLLER_KINDS: tuple[str, ...] = tuple(
    f.name for f in dataclasses.fields(ControllerConfig) if f.name != "kind"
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
        "this long before it arrives.",
        gt=0,
        le=3600,
    )

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return round(self.ctrl_dt_s / self.physics_dt_s)


@dataclass(frozen=True)
class SensorConfig:
    """``[sensors]``: what the odometry sees."""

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


@dataclass(frozen=True)
class Expect:
    """``[expect]``: assertions the pytest plugin checks; an absent key is not checked."""

    reached: bool | None = _key(None, "Whether the run must reach the goal (or must not).")
    max_goal_error_m: float | None = _key(
        None, "Largest accepted final distance between the robot and the goal.", ge=0
    )
    min_clearance_m: float | None = _key(
        None, "Smallest accepted clearance between the robot footprint and any obstacle."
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
        le=_SEED_MAX,
        unique=True,
    )


@dataclass(frozen=True)
class Scenario:
    """One validated scenario. Build it with :func:`load_scenario` or :func:`parse_scenario`.

    ``source`` (where it came from) is not a TOML key and does not take part in ``==``.
    """

    name: str = _key(_REQUIRED, "Name of the scenario, used in reports.", nonempty=True)
    robot: str = _key(_REQUIRED, "Robot model, models/<robot>.xml.", choices=ROBOT_NAMES)
    duration_s: float = _key(
        _REQUIRED, "Simulated time after which the run ends, not reached.", gt=0, le=3600
    )
    goal: Goal = _key(_REQUIRED, "The goal.")
    seed: int = _key(0, "Seed of the sensor noise.", ge=0, le=_SEED_MAX)
    start: Pose2 = _key(Pose2(), "Start pose of the robot.")
    floor: Floor = _key(Floor(), "The floor.")
    controller: ControllerConfig = _key(
        ControllerConfig(), "The controller: kind and its parameters (flat)."
    )
    obstacles: tuple[Obstacle, ...] = _key(
        (), "Obstacles known a priori, one [[obstacles]] table each.", max_items=_MAX_OBSTACLES
    )
    waypoints: tuple[Waypoint, ...] = _key(
        (),
        "Route: points reached in turn before the goal, one [[waypoints]] table each.",
        max_items=_MAX_WAYPOINTS,
    )
    sim: SimConfig = _key(SimConfig(), "Simulation rates.")
    sensors: SensorConfig = _key(SensorConfig(), "Sensor models.")
    expect: Expect = _key(Expect(), "Expectations checked by the pytest plugin.")
    source: str = field(default="<string>", compare=False)

    @property
    def route(self) -> tuple[tuple[float, float, float], ...]:
        """The waypoints as ``(x_m, y_m, tolerance_m)``, unset tolerances resolved to the goal's.

        What :func:`apf_mj.controllers.make_controller` takes as ``waypoints``.
        """
        tol = self.goal.tolerance_m
        return tuple(
            (w.x_m, w.y_m, tol if w.tolerance_m is None else w.tolerance_m) for w in self.waypoints
        )

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario (defaults filled in) as a TOML-shaped, JSON-able dict.

        The controller table is flat (``kind`` plus the selected kind's parameters); unset
        optional keys are left out; ``source`` is not included.
        """
        return _dump_table(self)

    def replace(self, overrides: Sequence[str]) -> Scenario:
        """A copy with ``dotted.key=value`` overrides applied, validated as a file is.

        The copy starts from :meth:`to_dict`, where every parameter of the selected controller
        kind is written out; an override ``controller.kind=<another kind>`` therefore first
        drops them, so the new kind starts from its defaults (override its parameters after
        the kind, e.g. ``["controller.kind=distance_vector", "controller.eta=100"]``).
        """
        data = self.to_dict()
        if not isinstance(overrides, str):
            for text in overrides:
                key, sep, value = text.partition("=")
                if sep and key.strip() == "controller.kind":
                    kind = _override_value(value.strip())
                    if kind != self.controller.kind and kind in CONTROLLER_KINDS:
                        data["controller"] = {"kind": self.controller.kind}
                    break
        return _build(data, self.source, overrides)


# --------------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------------

_PathT = tuple[str | int, ...]


def _fmt_path(path: _PathT) -> str:
    """``("obstacles", 2, "x_m")`` -> ``"obstacles[2].x_m"``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else part
    return out


def _got(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= _MAX_REPR else text[: _MAX_REPR - 3] + "..."


def _num(x: float) -> str:
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def _toml_fields(cls: type) -> list[tuple[dataclasses.Field[Any], _Spec]]:
    """The fields of a schema dataclass that are scenario keys, with their specs."""
    return [(f, f.metadata[_SPEC]) for f in dataclasses.fields(cls) if _SPEC in f.metadata]


def _unwrap_optional(hint: Any) -> tuple[Any, bool]:
    if get_origin(hint) in (Union, types.UnionType):
        args = [a for a in get_args(hint) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return hint, False


def _range_text(spec: _Spec) -> str:
    parts = []
    if spec.gt is not None:
        parts.append(f"> {_num(spec.gt)}")
    if spec.ge is not None:
        parts.append(f">= {_num(spec.ge)}")
    if spec.lt is not None:
        parts.append(f"< {_num(spec.lt)}")
    if spec.le is not None:
        parts.append(f"<= {_num(spec.le)}")
    return " and ".join(parts)


def _is_point(hint: Any) -> bool:
    """``tuple[float, float]``: a fixed-length ``[x_m, y_m]`` pair (an item of a point array)."""
    return get_origin(hint) is tuple and get_args(hint) == (float, float)


def _point_what(spec: _Spec) -> str:
    bounds = _range_text(spec)
    return "an [x_m, y_m] pair of finite numbers" + (f" {bounds}" if bounds else "")


def _what(hint: Any, spec: _Spec) -> str:
    """What a key accepts, in words (the 'expected ...' of error messages)."""
    hint, _ = _unwrap_optional(hint)
    if get_origin(hint) is tuple:
        item = get_args(hint)[0]
        if dataclasses.is_dataclass(item):
            text = "an array of tables"
        elif _is_point(item):
            bounds = _range_text(spec)
            text = "an array of [x_m, y_m] pairs of finite numbers" + (
                f" {bounds}" if bounds else ""
            )
        else:
            noun = {int: "integers", float: "finite numbers", str: "strings", bool: "booleans"}
            text = "an array of " + ("distinct " if spec.unique else "") + noun[item]
            bounds = _range_text(spec)
            text += f" {bounds}" if bounds else ""
        counts = []
        if spec.min_items is not None:
            counts.append(f"at least {spec.min_items}")
        if spec.max_items is not None:
            counts.append(f"at most {spec.max_items}")
        if counts:
            text += f" ({', '.join(counts)})"
        return text
    if dataclasses.is_dataclass(hint):
        return "a table"
    if spec.choices:
        return "one of " + ", ".join(repr(c) for c in spec.choices)
    if hint is bool:
        return "true or false"
    if hint is str:
        return "a non-empty string" if spec.nonempty else "a string"
    base = {float: "a finite number", int: "an integer"}[hint]
    bounds = _range_text(spec)
    return f"{base} {bounds}" if bounds else base


def _in_range(value: float, spec: _Spec) -> bool:
    return not (
        (spec.gt is not None and not value > spec.gt)
        or (spec.ge is not None and not value >= spec.ge)
        or (spec.lt is not None and not value < spec.lt)
        or (spec.le is not None and not value <= spec.le)
    )


def _parse_scalar(hint: Any, spec: _Spec, value: Any, path: _PathT, source: str) -> Any:
    def fail() -> ScenarioError:
        return ScenarioError(source, _fmt_path(path), _what(hint, spec), _got(value))

    if hint is bool:
        if not isinstance(value, bool):
            raise fail()
        return value
    if hint is str:
        if not isinstance(value, str):
            raise fail()
        if spec.nonempty and not value.strip():
            raise fail()
        if spec.choices and value not in spec.choices:
            raise fail()
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise fail()
    if hint is int:
        if not isinstance(value, int):
            raise fail()
        number: float = value
    else:
        try:
            number = float(value)
        except OverflowError:
            raise fail() from None
        if not math.isfinite(number):
            raise fail()
    if not _in_range(number, spec):
        raise fail()
    return number


def _check_keys(raw: Mapping[Any, Any], accepted: Sequence[str], path: _PathT, source: str) -> None:
    for k in raw:
        if k in accepted:
            continue
        near = difflib.get_close_matches(k, accepted, n=1) if isinstance(k, str) else []
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise ScenarioError(
            source,
            _fmt_path((*path, str(k))),
            "one of the keys " + ", ".join(accepted),
            f"unknown key {k!r}{hint}",
        )


@functools.cache
def _hints(cls: type) -> Mapping[str, Any]:
    """The resolved type hints of a schema dataclass (fixed classes: resolved once, read-only)."""
    return MappingProxyType(get_type_hints(cls))


def _parse_table(
    cls: type, raw: Any, path: _PathT, source: str, extra_keys: Sequence[str] = ()
) -> Any:
    """Validate a TOML table against schema dataclass ``cls`` and build it."""
    if not isinstance(raw, Mapping):
        what = "a table of scenario keys" if not path else "a table"
        raise ScenarioError(source, _fmt_path(path), what, _got(raw))
    hints = _hints(cls)
    specs = _toml_fields(cls)
    _check_keys(raw, [*extra_keys, *(f.name for f, _ in specs)], path, source)
    values: dict[str, Any] = {}
    for f, spec in specs:
        sub = (*path, f.name)
        if f.name in raw:
            values[f.name] = _parse_value(hints[f.name], spec, raw[f.name], sub, source)
        elif f.default is MISSING:
            what = _what(hints[f.name], spec)
            raise ScenarioError(source, _fmt_path(sub), f"{what} (required)", "nothing")
    return cls(**values)


def _parse_value(hint: Any, spec: _Spec, value: Any, path: _PathT, source: str) -> Any:
    hint_base, optional = _unwrap_optional(hint)
    if optional and value is None:
        return None
    if hint_base is ControllerConfig:
        return _parse_controller(value, path, source)
    if dataclasses.is_dataclass(hint_base):
        return _parse_table(hint_base, value, path, source)  # type: ignore[arg-type]
    if get_origin(hint_base) is tuple:
        return _parse_array(hint_base, spec, value, path, source)
    return _parse_scalar(hint_base, spec, value, path, source)


def _parse_point(spec: _Spec, value: Any, path: _PathT, source: str) -> tuple[float, float]:
    """An ``[x_m, y_m]`` pair of finite numbers within the spec's bounds."""
    ok = isinstance(value, (list, tuple)) and len(value) == 2
    if ok:
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                ok = False
                break
            try:
                number = float(v)
            except OverflowError:
                ok = False
                break
            if not (math.isfinite(number) and _in_range(number, spec)):
                ok = False
                break
    if not ok:
        raise ScenarioError(source, _fmt_path(path), _point_what(spec), _got(value))
    return float(value[0]), float(value[1])


def _parse_array(hint: Any, spec: _Spec, value: Any, path: _PathT, source: str) -> tuple[Any, ...]:
    item = get_args(hint)[0]
    if not isinstance(value, (list, tuple)) or (
        spec.max_items is not None and len(value) > spec.max_items
    ):
        got = f"{len(value)} items" if isinstance(value, (list, tuple)) else _got(value)
        raise ScenarioError(source, _fmt_path(path), _what(hint, spec), got)
    if spec.min_items is not None and len(value) < spec.min_items:
        noun = "point" if _is_point(item) else "item"
        count = "one" if spec.min_items == 1 else str(spec.min_items)
        plural = "" if spec.min_items == 1 else "s"
        raise ScenarioError(
            source,
            _fmt_path(path),
            f"at least {count} {noun}{plural} (leave the key out for none)",
            f"{len(value)} items" if value else "an empty array",
        )
    if dataclasses.is_dataclass(item):
        items = tuple(_parse_table(item, v, (*path, i), source) for i, v in enumerate(value))  # type: ignore[arg-type]
    elif _is_point(item):
        items = tuple(_parse_point(spec, v, (*path, i), source) for i, v in enumerate(value))
    else:
        items = tuple(_parse_scalar(item, spec, v, (*path, i), source) for i, v in enumerate(value))
    if spec.unique:
        seen: set[Any] = set()
        for i, v in enumerate(items):
            if v in seen:
                raise ScenarioError(
                    source,
                    _fmt_path((*path, i)),
                    f"a value not already in {_fmt_path(path)}",
                    f"{_got(v)} again",
                )
            seen.add(v)
    return items


def _parse_controller(raw: Any, path: _PathT, source: str) -> ControllerConfig:
    if not isinstance(raw, Mapping):
        raise ScenarioError(source, _fmt_path(path), "a table", _got(raw))
    kind_field = {f.name: f for f in dataclasses.fields(ControllerConfig)}["kind"]
    kind = raw.get("kind", kind_field.default)
    if not isinstance(kind, str) or kind not in CONTROLLER_KINDS:
        raise ScenarioError(
            source,
            _fmt_path((*path, "kind")),
            "one of " + ", ".join(repr(k) for k in CONTROLLER_KINDS),
            _got(kind),
        )
    hints = _hints(ControllerConfig)
    params_cls = hints[kind]
    rest = {k: v for k, v in raw.items() if k != "kind"}
    own = {f.name for f, _ in _toml_fields(params_cls)}
    for k in rest:
        if k in own:
            continue
        others = [
            other
            for other in CONTROLLER_KINDS
            if other != kind and k in {f.name for f, _ in _toml_fields(hints[other])}
        ]
        if others:
            accepted = ", ".join(["kind", *(f.name for f, _ in _toml_fields(params_cls))])
            err = ScenarioError(
                source,
                _fmt_path((*path, k)),
                f"one of the keys of kind {kind!r}: {accepted}",
                f"{k!r}, a key of kind " + " and ".join(repr(o) for o in others),
            )
            err.related = (_fmt_path((*path, "kind")),)
            raise err
    params = _parse_table(params_cls, rest, path, source, extra_keys=("kind",))
    return ControllerConfig(kind=kind, **{kind: params})


def _check_motion(ob: Obstacle, key: str, source: str) -> None:
    """A moving obstacle needs a speed; a static one takes no motion keys."""
    if ob.path:
        if not ob.speed_mps > 0:
            err = ScenarioError(
                source,
                f"{key}.speed_mps",
                f"a speed > 0 and <= {_MAX_OBSTACLE_SPEED_MPS} for an obstacle with a path",
                _got(ob.speed_mps),
            )
            err.related = (f"{key}.path",)
            raise err
        return
    defaults = {f.name: f.default for f in dataclasses.fields(Obstacle)}
    for name in ("speed_mps", "path_mode", "start_time_s"):
        value = getattr(ob, name)
        if value != defaults[name]:
            err = ScenarioError(
                source,
                f"{key}.{name}",
                f"{_got(defaults[name])} (the default) for an obstacle without a path; give "
                f"{key}.path to make it move",
                _got(value),
            )
            err.related = (f"{key}.path",)
            raise err


def _cross_check(s: Scenario, source: str) -> None:
    """Checks that involve more than one key."""
    ratio = s.sim.ctrl_dt_s / s.sim.physics_dt_s
    if round(ratio) < 1 or abs(ratio - round(ratio)) > _MULTIPLE_RTOL * ratio:
        err = ScenarioError(
            source,
            "sim.ctrl_dt_s",
            f"an integer multiple of sim.physics_dt_s = {_num(s.sim.physics_dt_s)}",
            _got(s.sim.ctrl_dt_s),
        )
        err.related = ("sim.physics_dt_s",)
        raise err
    steps = s.duration_s / s.sim.physics_dt_s
    if steps > MAX_PHYSICS_STEPS:
        err = ScenarioError(
            source,
            "duration_s",
            f"at most {MAX_PHYSICS_STEPS:,} physics steps (duration_s / sim.physics_dt_s)",
            f"{_num(s.duration_s)} s at {_num(s.sim.physics_dt_s)} s, {steps:,.0f} steps",
        )
        err.related = ("sim.physics_dt_s",)
        raise err
    for i, ob in enumerate(s.obstacles):
        _check_motion(ob, f"obstacles[{i}]", source)
    points = [("start", s.start.x_m, s.start.y_m), ("goal", s.goal.x_m, s.goal.y_m)]
    points += [(f"waypoints[{j}]", w.x_m, w.y_m) for j, w in enumerate(s.waypoints)]
    for i, ob in enumerate(s.obstacles):
        radius = max(ob.radius_m, POINT_OBSTACLE_RADIUS_M)
        for key, x, y in points:
            distance = math.hypot(x - ob.x_m, y - ob.y_m)
            if distance < radius:
                err = ScenarioError(
                    source,
                    key,
                    f"a point outside obstacles[{i}] (centre x_m = {_num(ob.x_m)}, "
                    f"y_m = {_num(ob.y_m)}, radius {_num(radius)} m)",
                    f"x_m = {_num(x)}, y_m = {_num(y)}, {distance:.3g} m from its centre",
                )
                err.related = (f"obstacles[{i}]",)
                raise err


# --------------------------------------------------------------------------------------------
# Overrides
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Applied:
    """One override as applied: its label (for messages), the key it set, what it created."""

    label: str
    key: str
    created: str | None


def _override_value(text: str) -> Any:
    try:
        doc = tomllib.loads("v = " + text)
    except tomllib.TOMLDecodeError:
        return text
    return doc["v"] if set(doc) == {"v"} else text


def _is_index(part: str) -> bool:
    return re.fullmatch(r"[0-9]+", part) is not None


def _apply_override(data: dict[str, Any], text: str, source: str) -> _Applied:
    label = f"{source} (--set {text})"
    key_text, sep, value_text = text.partition("=")
    parts = [p.strip() for p in key_text.split(".")]
    if not sep or not key_text.strip():
        raise ScenarioError(label, "", "an override dotted.key=value", _got(text))
    if not all(parts):
        raise ScenarioError(label, key_text.strip(), "a dotted key without empty parts", _got(text))
    value = _override_value(value_text.strip())
    cur: Any = data
    path: list[str | int] = []
    created: str | None = None
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(cur, list):
            if not _is_index(part) or int(part) > len(cur):
                raise ScenarioError(
                    label,
                    _fmt_path(tuple(path)),
                    f"an item index from 0 to {len(cur)} ({len(cur)} appends an item)",
                    _got(part),
                )
            index = int(part)
            path.append(index)
            if index == len(cur):
                cur.append(value if last else {})
                created = created or _fmt_path(tuple(path))
            elif last:
                cur[index] = value
            cur = cur[index]
        elif isinstance(cur, dict):
            path.append(part)
            if last:
                cur[part] = value
            else:
                if part not in cur:
                    cur[part] = [] if _is_index(parts[i + 1]) else {}
                    created = created or _fmt_path(tuple(path))
                cur = cur[part]
        else:
            raise ScenarioError(
                label,
                _fmt_path(tuple(path)),
                f"a table or array to set {key_text.strip()} in",
                _got(cur),
            )
    return _Applied(label=label, key=_fmt_path(tuple(path)), created=created)


def _under(key: str, prefix: str) -> bool:
    return bool(prefix) and (
        key == prefix or key.startswith(prefix + ".") or key.startswith(prefix + "[")
    )


def _attribute(err: ScenarioError, applied: Sequence[_Applied]) -> str | None:
    """The label of the (last) override that an error is about, if any."""
    keys = [k for k in (err.key, *err.related) if k]
    for a in reversed(applied):
        for k in keys:
            if _under(k, a.key) or _under(a.key, k) or (a.created and _under(k, a.created)):
                return a.label
    return None


# --------------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------------


def _build(data: Any, source: str, overrides: Sequence[str]) -> Scenario:
    if isinstance(overrides, str):
        raise TypeError("overrides must be a sequence of 'dotted.key=value' strings, not a str")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", "a table of scenario keys", _got(data))
    raw: dict[str, Any] = copy.deepcopy(dict(data))
    applied = [_apply_override(raw, text, source) for text in overrides]
    try:
        scenario: Scenario = _parse_table(Scenario, raw, (), source)
        _cross_check(scenario, source)
    except ScenarioError as err:
        label = _attribute(err, applied)
        if label is None:
            raise
        raise ScenarioError(label, err.key, err.expected, err.got) from None
    return dataclasses.replace(scenario, source=source)


def _toml_error(err: tomllib.TOMLDecodeError, text: str, source: str) -> ScenarioError:
    message = str(err)
    match = re.search(r"\(at line (\d+), column \d+\)", message)
    if match:
        line: int | None = int(match.group(1))
    elif "end of document" in message:
        line = max(1, len(text.splitlines()))
    else:
        line = None
    return ScenarioError(source, "", "valid TOML", message, line=line)


def parse_scenario(text: str, source: str = "<string>", overrides: Sequence[str] = ()) -> Scenario:
    """Parse and validate scenario TOML ``text``; ``source`` names it in error messages."""
    text = text.removeprefix("\ufeff")  # tolerate a byte order mark
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise _toml_error(err, text, source) from None
    return _build(data, source, overrides)


def load_scenario(path: str | os.PathLike[str], overrides: Sequence[str] = ()) -> Scenario:
    """Read, validate and return the scenario file at ``path``, with ``overrides`` applied."""
    source = os.fspath(path)
    file = Path(path)
    if file.is_dir():
        raise ScenarioError(source, "", "a scenario file", "a directory")
    try:
        data = file.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(source, "", "an existing scenario file", "no such file") from None
    except OSError as err:
        raise ScenarioError(
            source, "", "a readable scenario file", f"{type(err).__name__}: {err.strerror}"
        ) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise ScenarioError(
            source, "", "UTF-8 text", f"byte 0x{data[err.start]:02x}", line=line
        ) from None
    return parse_scenario(text, source, overrides)


def scenario_from_dict(data: dict[str, Any], source: str = "<dict>") -> Scenario:
    """Validate a TOML-shaped dict (as from :meth:`Scenario.to_dict` or ``tomllib``)."""
    return _build(data, source, ())


# --------------------------------------------------------------------------------------------
# Serialisation and documentation
# --------------------------------------------------------------------------------------------


def _dump_value(value: Any) -> Any:
    if isinstance(value, ControllerConfig):
        return {"kind": value.kind, **_dump_table(value.params)}
    if dataclasses.is_dataclass(value):
        return _dump_table(value)
    if isinstance(value, tuple):
        return [_dump_value(v) for v in value]
    return value


def _dump_table(obj: Any) -> dict[str, Any]:
    """A schema dataclass as a dict: plain values first, then tables (as TOML writes them)."""
    plain: dict[str, Any] = {}
    tables: dict[str, Any] = {}
    for f, spec in _toml_fields(type(obj)):
        value = getattr(obj, f.name)
        if value is None or (spec.min_items and value == ()):
            continue
        dumped = _dump_value(value)
        is_table = isinstance(dumped, dict) or (
            isinstance(dumped, list) and bool(dumped) and isinstance(dumped[0], dict)
        )
        (tables if is_table else plain)[f.name] = dumped
    return {**plain, **tables}


def _default_text(f: dataclasses.Field[Any]) -> str:
    if f.default is MISSING:
        return "(required)"
    value = f.default
    if value is None:
        return "(unset)"
    if dataclasses.is_dataclass(value):
        return "(table)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return json.dumps(list(value))
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def _describe(cls: type, prefix: str, note: str, rows: list[tuple[str, str, str]]) -> None:
    hints = _hints(cls)
    for f, spec in _toml_fields(cls):
        key = f"{prefix}.{f.name}" if prefix else f.name
        hint, _ = _unwrap_optional(hints[f.name])
        if hint is ControllerConfig:
            rows.append((key, _default_text(f), note + spec.doc))
            _describe_controller(key, rows)
        elif dataclasses.is_dataclass(hint):
            rows.append((key, _default_text(f), note + spec.doc))
            _describe(hint, key, note, rows)  # type: ignore[arg-type]
        elif get_origin(hint) is tuple and dataclasses.is_dataclass(get_args(hint)[0]):
            rows.append((key, _default_text(f), f"{note}{spec.doc} Expected: {_what(hint, spec)}."))
            _describe(get_args(hint)[0], key + "[]", note, rows)
        else:
            rows.append((key, _default_text(f), f"{note}{spec.doc} Expected: {_what(hint, spec)}."))


def _describe_controller(prefix: str, rows: list[tuple[str, str, str]]) -> None:
    hints = _hints(ControllerConfig)
    kind_field = {f.name: (f, spec) for f, spec in _toml_fields(ControllerConfig)}["kind"]
    kinds_text = ", ".join(repr(k) for k in CONTROLLER_KINDS)
    rows.append(
        (
            f"{prefix}.kind",
            _default_text(kind_field[0]),
            f"{kind_field[1].doc} Expected: one of {kinds_text}.",
        )
    )
    # a key shared by several kinds is listed once (dotted keys are unique)
    entries: dict[str, list[tuple[str, str, str]]] = {}
    for f, _ in _toml_fields(ControllerConfig):
        if f.name == "kind":
            continue
        kind_rows: list[tuple[str, str, str]] = []
        _describe(hints[f.name], prefix, "", kind_rows)
        for key, default, text in kind_rows:
            entries.setdefault(key, []).append((f.name, default, text))
    for key, per_kind in entries.items():
        kinds = " or ".join(f'"{kind}"' for kind, _, _ in per_kind)
        if len({(default, text) for _, default, text in per_kind}) == 1:
            _, default, text = per_kind[0]
            rows.append((key, default, f"(kind = {kinds}) {text}"))
        else:
            text = " ".join(f'(kind = "{k}", default {d}) {t}' for k, d, t in per_kind)
            rows.append((key, "(per kind)", text))


def describe_keys() -> list[tuple[str, str, str]]:
    """Every scenario key as ``(dotted key, default, description)``, in schema order.

    Defaults are written as in TOML (``0.1``, ``"gyro"``, ``true``, ``[]``), or ``(required)``,
    ``(unset)`` (optional, not checked when absent) and ``(table)``. Keys of array-of-table
    items are written ``obstacles[].x_m``. Controller parameters are listed once per kind, each
    description starting with ``(kind = "<kind>")``. Descriptions end with the accepted values.
    """
    rows: list[tuple[str, str, str]] = []
    _describe(Scenario, "", "", rows)
    return rows
