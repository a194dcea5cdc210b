"""The summary of a run (:class:`Summary`): its verdict and figures, the ``summary.json`` contract.

Every key is a field of :class:`Summary`, documented once here; :meth:`Summary.to_dict` is the
file's content, in this order, and :data:`SUMMARY_KEYS` lists the keys. The verdict is decided
once, by :func:`summarise`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apf_mj.control.record import controller_table
from apf_mj.sim.smoothness import smoothness
from apf_mj.sim.trace import Trace

__all__ = ["Summary", "SUMMARY_KEYS", "SWEEP_COLUMNS", "OUTSIDE_TOLERANCE_CODES", "summarise",
           "verdict_failure"]


#: Marks the fields that are also a sweep's columns (:data:`SWEEP_COLUMNS`).
_COLUMN = {"column": True}


@dataclass(frozen=True)
class Summary:
    """A run's verdict and figures, measured from ground truth (see the module)."""

    reached: bool = field(metadata=_COLUMN)
    """The true final position is within the goal's tolerance and the run has no failure (so
    no contact either); the same as ``passed``."""
    final_goal_error_m: float = field(metadata=_COLUMN)
    """True distance from the robot's base to the goal at the end."""
    min_clearance_m: float | None = field(metadata=_COLUMN)
    """Smallest signed distance between the robot's and the obstacles' geoms (exact, MuJoCo's
    ``mj_geomDistance``; negative: they overlapped); None without obstacles."""
    min_footprint_clearance_m: float | None
    """Smallest gap between the footprint circle and an obstacle's outline."""
    collisions: int = field(metadata=_COLUMN)
    """Robot-obstacle contacts, each onset counted once."""
    time_to_goal_s: float | None = field(metadata=_COLUMN)
    """When the controller said done, or else when the robot came within the tolerance for
    good; None unless reached."""
    path_length_m: float = field(metadata=_COLUMN)
    """Length of the true path."""
    odometry_error_m: float = field(metadata=_COLUMN)
    """Distance between the odometry's final estimate and the true final position."""
    heading_error_rad: float = field(metadata=_COLUMN)
    """The odometry's final heading less the true one, wrapped to (-pi, pi]."""
    max_wheel_rpm: float = field(metadata=_COLUMN)
    """Fastest wheel speed the servos reported (rev/min)."""
    omega_cmd_variation_radps_per_s: float | None = field(metadata=_COLUMN)
    """How much the commanded omega varied per second: the sum of ``|omega[k+1] - omega[k]|``
    over the ticks divided by the run's duration (rad/s per s; 0 for a constant command,
    ``2 a / ctrl_dt_s`` for one that alternates between ``+a`` and ``-a`` every tick); None
    without a tick (:mod:`apf_mj.sim.smoothness`)."""
    v_cmd_variation_mps_per_s: float | None = field(metadata=_COLUMN)
    """The same for the commanded v (m/s per s)."""
    wheel_limit_share: float | None = field(metadata=_COLUMN)
    """Share of the run's time during which a wheel was commanded at the robot's top wheel
    speed (``RobotHandles.top_wheel_radps``, as the servo's register quantises it) or beyond;
    None without a tick."""
    sim_time_s: float = field(metadata=_COLUMN)
    """Simulated time at the end."""
    wall_time_s: float
    """Wall-clock time of the run (without compiling the world)."""
    scenario: dict
    """The scenario as run (its file's tables, every default filled in); for a controller given
    as an object, ``controller`` is that object's table: its class's ``module:qualname`` and the
    parameters it exposes (:mod:`apf_mj.control.record`)."""
    passed: bool
    """Reached, no collision, no failure: ``apf-mj run`` exits 0."""
    failure: dict | None
    """None, or ``{"code", "text"}``: ``collision`` (any contact, whatever else went wrong),
    ``timeout``, ``stopped_outside_tolerance`` or ``stuck`` (these three only outside the goal's
    tolerance), ``left_floor``, ``physics_warning``, ``controller_error`` (with ``traceback``,
    the last frames, for an exception), ``controller_timeout`` (a hung or crawling controller,
    :mod:`apf_mj.sim.watchdog`), ``stopped_at_contact`` (the Gymnasium environment's stop rule,
    :mod:`apf_mj.gym.env`: always kept in a ``collision``'s text) or ``interrupted``."""
    real_time_factor: float
    """Simulated time over wall-clock time."""
    final_true_pose: list
    """``[x_m, y_m, heading_rad]`` at the end, true."""
    final_odometry_pose: list
    """``[x_m, y_m, heading_rad]`` at the end, as the odometry (Eq. 9) had it."""
    footprint_radius_m: float
    """Radius of the robot's footprint circle (from its model)."""
    footprint_offset_m: float
    """How far ahead of the base origin the footprint circle is centred."""
    mujoco_warnings: int
    """How many warnings MuJoCo gave (a run with any fails as ``physics_warning``)."""
    events: list = field(default_factory=list)
    """``{"t_s", "event"}`` of each event: waypoints, collisions, the controller's own."""
    controller: str = ""
    """What ran: a registered kind, or ``module:Class`` of a controller given from Python."""

    def to_dict(self) -> dict[str, Any]:
        """The ``summary.json`` content (plain values, in the order of the fields)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def __getitem__(self, key: str) -> Any:
        """``summary["reached"]`` reads a field as the dict of ``summary.json`` would."""
        if key not in _KEY_SET:
            raise KeyError(key)
        return getattr(self, key)

    def get(self, key: str, default: Any = None) -> Any:
        """A field by name, or ``default`` for a name that is not one."""
        return getattr(self, key) if key in _KEY_SET else default

    def keys(self) -> tuple[str, ...]:
        """The keys of ``summary.json``."""
        return SUMMARY_KEYS

    def __iter__(self):
        return iter(SUMMARY_KEYS)

    def __len__(self) -> int:
        return len(SUMMARY_KEYS)

    def __contains__(self, key: object) -> bool:
        return key in _KEY_SET


#: Keys of every summary.json, in order.
SUMMARY_KEYS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Summary))
_KEY_SET = frozenset(SUMMARY_KEYS)
#: The figures a sweep flattens into its table's columns, the verdict first.
SWEEP_COLUMNS: tuple[str, ...] = ("passed", *(f.name for f in dataclasses.fields(Summary)
                                              if f.metadata.get("column")))


def _time_within(trace: Trace, gx: float, gy: float, tolerance_m: float) -> float | None:
    """The time from which the true position stays within the tolerance to the end."""
    if not len(trace):
        return None
    outside = np.hypot(trace["x_m"] - gx, trace["y_m"] - gy) > tolerance_m
    if outside[-1]:
        return None
    last_out = np.flatnonzero(outside)
    return float(trace["t_s"][last_out[-1] + 1]) if len(last_out) else float(trace["t_s"][0])


#: Failures that say the robot is not at its goal: given only outside the goal's tolerance.
OUTSIDE_TOLERANCE_CODES: tuple[str, ...] = ("stuck", "stopped_outside_tolerance", "timeout")


def verdict_failure(measures: dict, goal_error_m: float, tolerance_m: float,
                    duration_s: float) -> dict | None:
    """The run's failure, from the truth; None for a pass.

    In order: the loop's own failure (dropped if it is one of
    :data:`OUTSIDE_TOLERANCE_CODES` and the true position is within the tolerance); else,
    outside the tolerance, ``stopped_outside_tolerance`` (the controller said done) or
    ``timeout``; then any contact makes the run a ``collision``, whatever else went wrong (the
    text names it), except an ``interrupted`` run, which was not finished.
    """
    failure = measures["failure"]
    inside = goal_error_m <= tolerance_m
    if failure is not None and inside and failure.get("code") in OUTSIDE_TOLERANCE_CODES:
        failure = None
    if failure is None and not inside:
        if measures["arrived"]:
            failure = {"code": "stopped_outside_tolerance",
                       "text": f"the controller stopped {goal_error_m:.3f} m from the goal "
                               f"(tolerance {tolerance_m} m): it said done there (odometry "
                               "drift, or a stop short of the goal)"}
        else:
            failure = {"code": "timeout",
                       "text": f"goal not reached within duration_s = {duration_s} s: the "
                               f"robot ended {goal_error_m:.3f} m from it (tolerance "
                               f"{tolerance_m} m)"}
    collisions = measures["collisions"]
    if collisions and (failure is None or failure.get("code") != "interrupted"):
        text = (f"{collisions} robot-obstacle contact(s), first at "
                f"{measures['first_collision_time_s']:.2f} s")
        if failure is not None:
            text += f"; the run then ended as {failure.get('code')}: {failure.get('text')}"
        failure = {"code": "collision", "text": text}
    return failure


def _scenario_as_run(scenario: Any, given: Any) -> dict:
    """``scenario.to_dict()``, its ``controller`` the table of ``given`` where one was given."""
    table = scenario.to_dict()
    if given is not None:
        table["controller"] = controller_table(given, scenario.controller.map)
    return table


def summarise(scenario: Any, world: Any, trace: Trace, measures: dict,
              controller: str | None = None, given: Any = None) -> Summary:
    """The :class:`Summary` of a finished run of ``scenario`` in ``world``; ``given``: the
    controller object that ran in place of the scenario's own (None: the scenario's)."""
    m = measures
    tx, ty, _ = m["true_pose"]
    gx, gy, tolerance = scenario.goal.x_m, scenario.goal.y_m, scenario.goal.tolerance_m
    goal_error = math.hypot(gx - tx, gy - ty)
    failure = verdict_failure(m, goal_error, tolerance, scenario.duration_s)
    reached = goal_error <= tolerance and failure is None
    time_to_goal = m["arrival_time_s"]
    if time_to_goal is None:  # a controller that never says done: when it got there for good
        time_to_goal = _time_within(trace, gx, gy, tolerance)
    h = world.handles
    smooth = smoothness(trace, h.top_wheel_radps, h.servo.unit_radps)
    return Summary(
        reached=reached,
        final_goal_error_m=goal_error,
        min_clearance_m=m["min_clearance_m"],
        min_footprint_clearance_m=m.get("min_footprint_clearance_m"),
        collisions=m["collisions"],
        time_to_goal_s=time_to_goal if reached else None,
        path_length_m=m["path_length_m"],
        odometry_error_m=m["odometry_error_m"],
        heading_error_rad=m["heading_error_rad"],
        max_wheel_rpm=m["max_wheel_rpm"],
        omega_cmd_variation_radps_per_s=smooth.omega_cmd_variation_radps_per_s,
        v_cmd_variation_mps_per_s=smooth.v_cmd_variation_mps_per_s,
        wheel_limit_share=smooth.wheel_limit_share,
        sim_time_s=m["sim_time_s"],
        wall_time_s=m["wall_time_s"],
        scenario=_scenario_as_run(scenario, given),
        passed=failure is None,
        failure=failure,
        real_time_factor=m["real_time_factor"],
        final_true_pose=m["true_pose"],
        final_odometry_pose=m["odometry_pose"],
        footprint_radius_m=h.footprint_radius_m,
        footprint_offset_m=h.footprint_offset_m,
        mujoco_warnings=m["mujoco_warnings"],
        events=[{"t_s": t, "event": text} for t, text in trace.events],
        controller=controller or scenario.controller.kind,
    )
