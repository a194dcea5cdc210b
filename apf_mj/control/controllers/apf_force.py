# cython: annotation_typing=False, allow_none_for_extension_args=False
"""Paper B's controller: attraction plus Khatib repulsion, vortex escape from local minima.

``F = F_att + F_rep`` at the estimated pose (``apf_mj.control.fields``); heading ``atan2(F)``, speed
``min(max_speed, speed_gain |F|) max(0, cos e)``, yaw rate ``heading_gain e`` clipped. A stall
(too little progress over a window) switches the vortex on until progress resumes. The
derivation and the escape's rules are in ``docs/laws.md``. Compiled by Cython where the
extension is built (types in ``apf_force.pxd``).
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from cython.cimports.libc.math import atan2, cos, hypot, remainder

from apf_mj.control import fields
from apf_mj.control.controllers.stop import EVENT_GOAL_REACHED, GoalStop
from apf_mj.control.fields import KHATIB, ObstacleArrays, check_distance, check_positive
from apf_mj.control.interface import Command, Controller, Observation, RobotInfo, Task
from apf_mj.control.keys import key
from apf_mj.control.perception import SensedMap
from apf_mj.control.scaling import PAPER_B_ROBOT, resolved_params

__all__ = ["ApfForceParams", "ApfForceController", "PAPER_B_DEFAULTS", "STALL_EXPECTED_FRACTION",
           "MIN_FORCE",
           "EVENT_STALL_DETECTED", "EVENT_ESCAPE_ENGAGED", "EVENT_ESCAPE_ENDED",
           "EVENT_GOAL_REACHED"]

#: The stall threshold near the goal: this fraction of the progress the attraction alone would
#: make over the window (see docs/laws.md).
STALL_EXPECTED_FRACTION: float = 0.5
#: Below this field magnitude the heading is held (an exact balance of forces).
MIN_FORCE: float = 1e-12

EVENT_STALL_DETECTED = "stall detected"
EVENT_ESCAPE_ENGAGED = "escape engaged"
EVENT_ESCAPE_ENDED = "escape ended"
_STALL_EVENTS = (EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED)
_ENDED_EVENTS = (EVENT_ESCAPE_ENDED,)
_TAU = 2.0 * math.pi


#: Paper B's numbers on its own robot (:data:`~apf_mj.control.scaling.PAPER_B_ROBOT`,
#: ``ddmr_xl430``) for the keys left unset, each with what scales it on another robot
#: (:mod:`apf_mj.control.scaling`): a length by the footprint radius, a speed by the top speed,
#: a yaw rate by the top yaw rate.
PAPER_B_DEFAULTS: Mapping[str, tuple[float, str]] = MappingProxyType({
    "safe_distance_m": (0.2, "length"),
    "max_speed_mps": (0.1, "speed"),
    "speed_gain_mps": (0.1, "speed"),
    "max_yaw_rate_radps": (1.5, "yaw_rate"),
    "stall_progress_m": (0.03, "length"),
    "escape_progress_m": (0.05, "length"),
    "sensed_spacing_m": (0.05, "length"),
})


@dataclass(frozen=True)
class ApfForceParams:
    """``[controller]`` keys when ``kind = "apf_force"``: paper B's force-based field.

    The lengths and speeds left unset are paper B's on its robot (``ddmr_xl430``) and scale
    with another robot (:data:`PAPER_B_DEFAULTS`, :meth:`for_robot`); the gains do not.
    """

    k_att: float = key(1.0, "Attractive gain of the goal force.", gt=0)
    k_rep: float = key(0.05, "Repulsive gain of the obstacle forces.", gt=0)
    safe_distance_m: float | None = key(
        None, "Obstacles farther than this from the robot exert no repulsive force (unset: "
        "paper B's 0.2 m on its robot ddmr_xl430, 1.94 footprint radii; as many of another "
        "robot's).", gt=0
    )
    max_speed_mps: float | None = key(
        None, "Upper limit of the commanded forward speed (unset: paper B's 0.1 m/s on "
        "ddmr_xl430, 0.49 of its top speed; the same fraction of another robot's).", gt=0)
    speed_gain_mps: float | None = key(
        None, "Forward speed per unit force: speed = min(max_speed_mps, speed_gain_mps * |F|) "
        "(unset: 0.1 on ddmr_xl430, scaled by the top speed as max_speed_mps is).", gt=0
    )
    heading_gain_per_s: float = key(
        2.0, "Yaw rate per radian of heading error: omega = heading_gain_per_s * error.", gt=0
    )
    max_yaw_rate_radps: float | None = key(
        None, "Upper limit of the commanded yaw rate (unset: 1.5 rad/s on ddmr_xl430, 0.60 of "
        "its top yaw rate; the same fraction of another robot's).", gt=0)
    stop_fraction: float = key(
        0.5,
        "Stop once the estimated goal distance is below stop_fraction * goal.tolerance_m.",
        gt=0,
        le=1,
    )
    stall_window_s: float = key(
        4.0, "Window over which progress towards the goal is measured to detect a stall.", gt=0
    )
    stall_progress_m: float | None = key(
        None, "Less progress than this over stall_window_s counts as a local minimum (unset: "
        "0.03 m on ddmr_xl430, 0.29 footprint radius; as much of another robot's).", gt=0
    )
    escape_progress_m: float | None = key(
        None, "Progress that ends a local-minimum escape manoeuvre (unset: 0.05 m on "
        "ddmr_xl430, 0.49 footprint radius; as much of another robot's).", gt=0
    )
    escape_timeout_s: float = key(20.0, "Longest a local-minimum escape may last.", gt=0)
    sensed_spacing_m: float | None = key(
        None, "With a sensed map (controller.map = \"sensed\"): the lidar's hits become point "
        "obstacles (paper B's equations are written for points), thinned to at least this far "
        "apart (unset: 0.05 m on ddmr_xl430, 0.49 footprint radius; as much of another "
        "robot's).", ge=0, le=1)

    def for_robot(self, robot: RobotInfo) -> ApfForceParams:
        """These keys with each one left unset resolved for ``robot`` (a
        :class:`~apf_mj.control.interface.RobotInfo`): paper B's number scaled from its robot
        (:data:`PAPER_B_DEFAULTS`); exactly paper B's on ``ddmr_xl430``."""
        return resolved_params(self, robot, PAPER_B_ROBOT, PAPER_B_DEFAULTS)


class ApfForceController(Controller):
    """Paper B's artificial-potential-field controller with vortex escape (``apf_force``)."""

    Params = ApfForceParams

    def __init__(self, params: ApfForceParams | None = None) -> None:
        super().__init__(params)
        p = self.params
        self._k_att = check_positive("k_att", p.k_att)
        self._k_rep = check_positive("k_rep", p.k_rep)
        self._heading_gain = check_positive("heading_gain_per_s", p.heading_gain_per_s)
        self._stall_window = check_positive("stall_window_s", p.stall_window_s)
        self._escape_timeout = check_positive("escape_timeout_s", p.escape_timeout_s)
        self._stop = GoalStop(p.stop_fraction)
        self._map = ObstacleArrays()
        self._sensed = SensedMap(0.0 if p.sensed_spacing_m is None else p.sensed_spacing_m)
        self._resolve(p)  # the keys set; those left unset are the robot's, at reset()
        self._ctrl_dt = 0.02
        self.reset_state()

    def _resolve(self, p: ApfForceParams) -> None:
        """The keys that scale with the robot, from ``p``, each checked (an unset one stays 0
        until :meth:`reset`)."""
        self._safe = 0.0 if p.safe_distance_m is None else check_distance(
            "safe_distance_m", p.safe_distance_m)
        self._max_speed = 0.0 if p.max_speed_mps is None else check_positive(
            "max_speed_mps", p.max_speed_mps)
        self._speed_gain = 0.0 if p.speed_gain_mps is None else check_positive(
            "speed_gain_mps", p.speed_gain_mps)
        self._max_yaw = 0.0 if p.max_yaw_rate_radps is None else check_positive(
            "max_yaw_rate_radps", p.max_yaw_rate_radps)
        self._stall_progress = 0.0 if p.stall_progress_m is None else check_positive(
            "stall_progress_m", p.stall_progress_m)
        self._escape_progress = 0.0 if p.escape_progress_m is None else check_positive(
            "escape_progress_m", p.escape_progress_m)

    def reset(self, task: Task) -> None:
        """Start a run: the keys left unset for the robot (:meth:`ApfForceParams.for_robot`),
        the map, the control period and the goal's stop radius."""
        super().reset(task)
        p = self.params.for_robot(task.robot)
        self._resolve(p)
        self._map = ObstacleArrays(task.obstacles)
        self._sensed = SensedMap(p.sensed_spacing_m)
        self._sensed.reset(task.map == "sensed")
        self._stop.reset(task)
        self._ctrl_dt = check_positive("ctrl_dt_s", task.ctrl_dt_s)
        self.reset_state()

    def reset_state(self) -> None:
        """Forget the stall history and any escape (a new run or target)."""
        window_ticks = max(1, math.ceil(self._stall_window / self._ctrl_dt - 1e-9))
        self._stall_speed_to_progress = STALL_EXPECTED_FRACTION * window_ticks * self._ctrl_dt
        self._history = array("d", [0.0] * (window_ticks + 1))  # ring buffer: goal distances
        self._ring = self._history
        self._head = 0
        self._count = 0
        self._mode = "drive"
        self._escape_t0 = 0.0
        self._escape_dg0 = 0.0

    @property
    def mode(self) -> str:
        """``"drive"``, ``"escape"`` or ``"arrived"``."""
        return "arrived" if self._stop.arrived else self._mode

    def step(self, obs: Observation) -> Command:
        """One control tick from the estimated pose."""
        target = obs.target
        stop = self._stop
        if stop.new_target(target):  # the next waypoint: a fresh stall history
            self.reset_state()
        pose = obs.pose_est
        self._map.follow(self._sensed.update(obs.obstacles, obs.scan, pose))
        x = pose.x_m
        y = pose.y_m
        heading = pose.heading_rad
        t = obs.t_s
        gx = target.x_m
        gy = target.y_m
        dgx = gx - x
        dgy = gy - y
        dg = hypot(dgx, dgy)
        k_att = self._k_att
        mode = self._mode
        events = ()
        if stop.arrives(dg):
            fx, fy = self._field(x, y, gx, gy, False)
            return stop.command((k_att * dgx + fx, k_att * dgy + fy))
        if mode == "drive":
            history = self._ring
            n = len(history)
            head = self._head
            history[head] = dg
            head += 1
            if head == n:
                head = 0
            self._head = head
            count = self._count + 1
            self._count = count
            if count >= n:
                progress = history[head] - dg  # history[head]: a whole window ago
                v_att = self._speed_gain * k_att * dg
                if v_att > self._max_speed:
                    v_att = self._max_speed
                threshold = min(self._stall_progress, self._stall_speed_to_progress * v_att)
                if progress < threshold:
                    mode = self._mode = "escape"
                    self._escape_t0 = t
                    self._escape_dg0 = dg
                    events = _STALL_EVENTS
        elif (dg <= self._escape_dg0 - self._escape_progress
              or t - self._escape_t0 >= self._escape_timeout):
            mode = self._mode = "drive"
            events = _ENDED_EVENTS
            self._ring[0] = dg
            self._head = 1 % len(self._ring)
            self._count = 1
        fx, fy = self._field(x, y, gx, gy, mode == "escape")
        fx += k_att * dgx
        fy += k_att * dgy
        f = hypot(fx, fy)
        e = 0.0
        if f > MIN_FORCE:
            e = remainder(atan2(fy, fx) - heading, _TAU)
            if e <= -math.pi:
                e += _TAU
        speed = min(self._max_speed, self._speed_gain * f)
        c = cos(e)
        v = speed * c if c > 0.0 else 0.0
        omega = max(-self._max_yaw, min(self._max_yaw, self._heading_gain * e))
        return Command(v_mps=v, omega_radps=omega, mode=mode, force_xy=(fx, fy), events=events)

    def _field(self, x: float, y: float, gx: float, gy: float, escape: bool) -> tuple:
        """Repulsion at ``(x, y)``, plus the vortex while escaping."""
        m = self._map
        rx, ry, _ = fields.obstacle_sum(x, y, m, KHATIB, self._k_rep, self._safe,
                                        gx, gy, True, False)
        if escape:
            vx, vy, _ = fields.obstacle_sum(x, y, m, KHATIB, self._k_rep, self._safe,
                                            gx, gy, True, True)
            rx += vx
            ry += vy
        return rx, ry
