# cython: annotation_typing=False, boundscheck=False, wraparound=False, cdivision=True
# cython: allow_none_for_extension_args=False
"""Fox, Burgard and Thrun's dynamic window approach (1997), within the servos' limits.

Every tick the velocities ``(v, omega)`` reachable within one control period from the last
command under the acceleration limits, and inside the wheel limit ``|v +- omega h| <= r w_max``,
are sampled (the dynamic window). Each sample's circular arc over ``horizon_s`` is checked
against the map, moving obstacles predicted along their velocity; a sample is admissible when
the arc keeps clear and the robot can brake before its nearest approach
(``v <= sqrt(2 clearance vdot_b)``, ``|omega| <= sqrt(2 clearance omegadot_b / lever)``). The
admissible sample maximising ``G = alpha heading + beta dist + gamma velocity`` (each term
normalised over the window) is commanded. None admissible, or stuck at rest short of the
target: the robot brakes and turns in place where the footprint's sweep keeps the margin, or
backs up first where no turn does (mode ``"recover"``). The law, its terms and its
defaults are in docs/controllers.md ("The dynamic window approach"). Compiled by Cython where
the extension is built (types in ``dwa.pxd``).
"""

from __future__ import annotations

import dataclasses
import math
from array import array
from dataclasses import dataclass

from cython.cimports.libc.math import atan2, cos, fabs, hypot, remainder, sin

from apf_mj.control import fields
from apf_mj.control.controllers.stop import EVENT_GOAL_REACHED, GoalStop
from apf_mj.control.fields import NEAR_FROM, ObstacleArrays, check_gain, check_positive
from apf_mj.control.interface import Command, Controller, Observation, RobotInfo, Task
from apf_mj.control.keys import key
from apf_mj.control.perception import SensedMap

__all__ = ["DwaParams", "DwaController", "SENSED_SPACING_RADII", "STILL_FRACTION",
           "EVENT_BLOCKED", "EVENT_STUCK", "EVENT_RECOVERY_ENDED", "EVENT_GOAL_REACHED"]

#: With a sensed map and ``sensed_spacing_m`` unset, the scan's points are thinned to this many
#: footprint radii apart.
SENSED_SPACING_RADII: float = 0.25
#: The robot counts as at rest while both commanded speeds are below this fraction of their top.
STILL_FRACTION: float = 0.05

EVENT_BLOCKED = "no admissible velocity"
EVENT_STUCK = "stuck at rest"
EVENT_RECOVERY_ENDED = "recovery ended"
_BLOCKED = (EVENT_BLOCKED,)
_STUCK = (EVENT_STUCK,)
_ENDED = (EVENT_RECOVERY_ENDED,)
_TAU = 2.0 * math.pi
_INF = math.inf
#: ``_recovery``: driving, blocked (no admissible sample), stuck (at rest short of the target)
_DRIVE = 0
_BLOCK = 1
_STICK = 2


@dataclass(frozen=True)
class DwaParams:
    """``[controller]`` keys when ``kind = "dwa"``: Fox et al.'s dynamic window approach.

    Distances are in footprint radii and speeds default to the robot's own limits, so that the
    same defaults suit paper B's 0.1 m robot at 0.2 m/s and paper A's 1 m robot at 1.5 m/s.
    ``alpha_heading``, ``beta_dist`` and ``gamma_velocity`` are Fox et al.'s (2, 0.2, 0.2).
    """

    alpha_heading: float = key(
        2.0, "alpha: weight of the heading term (pi minus the angle between the robot's heading "
        "and the direction to the target, at the pose where the sample held for one control "
        "period and then braked would stop), normalised over the window; Fox et al.: 2.",
        ge=0)
    beta_dist: float = key(
        0.2, "beta: weight of the dist term (the arc's clearance, capped at dist_cap_radii), "
        "normalised over the window; Fox et al.: 0.2.", ge=0)
    gamma_velocity: float = key(
        0.2, "gamma: weight of the velocity term (v over the top speed), normalised over the "
        "window; Fox et al.: 0.2.", ge=0)
    horizon_s: float = key(
        2.0, "Each sample's arc is predicted this far ahead (the unicycle's closed form).",
        gt=0, le=60)
    accel_time_s: float = key(
        0.5, "Acceleration limits: the time to reach the top speed (or the top yaw rate) from "
        "rest, and to brake from it; the dynamic window is what these reach within one "
        "control period.", gt=0, le=60)
    v_samples: int = key(5, "Forward speeds sampled across the dynamic window.", ge=1, le=101)
    omega_samples: int = key(
        11, "Yaw rates sampled across the dynamic window at each speed.", ge=1, le=201)
    arc_points: int = key(
        10, "Points along each arc (after the start) where the footprint's clearance is "
        "measured.", ge=1, le=200)
    margin_radii: float = key(
        0.2, "Safety margin in footprint radii: the footprint is inflated by it before the "
        "clearances are measured.", ge=0, le=10)
    dist_cap_radii: float = key(
        1.0, "The dist term's cap in footprint radii: clearances beyond it score alike.",
        gt=0, le=100)
    stall_time_s: float = key(
        1.0, "Stuck: this long at rest (both commanded speeds under 5 % of their top) short of "
        "the target; the robot then turns in place, where the footprint's sweep keeps the "
        "margin, until driving straight on would come no closer to the obstacles (or for a "
        "whole turn); where no turn keeps it, it first backs up.", gt=0, le=600)
    allow_reverse: bool = key(
        False, "Allow negative forward speeds in the dynamic window (Fox et al.'s robot drove "
        "forwards only; the stuck recovery backs up where no turn will do either way).")
    max_speed_mps: float | None = key(
        None, "Top forward speed; unset: the robot's (both wheels at the servos' real top "
        "speed).", gt=0)
    max_yaw_rate_radps: float | None = key(
        None, "Top yaw rate; unset: the robot's (spinning in place at the wheels' top speed).",
        gt=0)
    stop_fraction: float = key(
        0.5,
        "Stop once the estimated goal distance is below stop_fraction * goal.tolerance_m.",
        gt=0,
        le=1,
    )
    sensed_spacing_m: float | None = key(
        None, "With a sensed map (controller.map = \"sensed\"): the lidar's hits become point "
        "obstacles, thinned to at least this far apart; unset: a quarter of the footprint "
        "radius.", ge=0, le=5)

    def __post_init__(self) -> None:
        if self.alpha_heading == 0 and self.beta_dist == 0 and self.gamma_velocity == 0:
            raise ValueError("alpha_heading, beta_dist, gamma_velocity: expected one of them "
                             "> 0, got all 0")

    def for_robot(self, robot: RobotInfo) -> DwaParams:
        """These keys with each one left unset resolved for ``robot`` (a
        :class:`~apf_mj.control.interface.RobotInfo`), as :meth:`DwaController.reset` takes
        them: its top speed and yaw rate, a quarter of its footprint radius."""
        changes: dict = {}
        if self.max_speed_mps is None:
            changes["max_speed_mps"] = robot.max_speed_mps
        if self.max_yaw_rate_radps is None:
            changes["max_yaw_rate_radps"] = robot.max_speed_mps / robot.half_track_m
        if self.sensed_spacing_m is None:
            changes["sensed_spacing_m"] = SENSED_SPACING_RADII * robot.footprint_radius_m
        return dataclasses.replace(self, **changes) if changes else self


def _count(name: str, value: int, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{name}: expected an integer >= {low} and <= {high}, got {value!r}")
    return value


def _optional_positive(name: str, value: float | None) -> float:
    """``value`` checked as :func:`check_positive`; None (unset) as infinity."""
    return _INF if value is None else check_positive(name, value)


def _non_negative(name: str, value: float) -> float:
    value = float(value)
    if not (value >= 0.0 and value < _INF):
        raise ValueError(f"{name}: expected a finite value >= 0, got {value!r}")
    return value


class DwaController(Controller):
    """Fox, Burgard and Thrun's dynamic window approach with the servos' limits (``dwa``)."""

    Params = DwaParams

    def __init__(self, params: DwaParams | None = None) -> None:
        super().__init__(params)
        p = self.params
        self._alpha = check_gain("alpha_heading", p.alpha_heading)
        self._beta = check_gain("beta_dist", p.beta_dist)
        self._gamma = check_gain("gamma_velocity", p.gamma_velocity)
        self._horizon = check_positive("horizon_s", p.horizon_s)
        self._accel_time = check_positive("accel_time_s", p.accel_time_s)
        self._nv = _count("v_samples", p.v_samples, 1, 101)
        self._nw = _count("omega_samples", p.omega_samples, 1, 201)
        self._np = _count("arc_points", p.arc_points, 1, 200)
        self._margin_radii = _non_negative("margin_radii", p.margin_radii)
        self._cap_radii = check_positive("dist_cap_radii", p.dist_cap_radii)
        self._stall_time = check_positive("stall_time_s", p.stall_time_s)
        self._reverse = bool(p.allow_reverse)
        self._v_key = _optional_positive("max_speed_mps", p.max_speed_mps)
        self._w_key = _optional_positive("max_yaw_rate_radps", p.max_yaw_rate_radps)
        if p.sensed_spacing_m is not None:
            _non_negative("sensed_spacing_m", p.sensed_spacing_m)
        self._stop = GoalStop(p.stop_fraction)
        self._sensed = SensedMap(0.0)
        self._map = ObstacleArrays()
        self._near_from = NEAR_FROM
        self._dt = 0.02
        n = self._nv * self._nw
        self._samples = [array("d", [0.0] * n) for _ in range(5)]
        self._sv, self._sw, self._sh, self._sd, self._svel = self._samples
        self._seen = None
        self._follow(())
        self._rest()

    def reset(self, task: Task) -> None:
        """Start a run: the robot's limits, the map, the stop radius; the robot at rest."""
        super().reset(task)
        p = self.params
        robot = task.robot
        self._wheel_mps = check_positive("wheel speed limit", robot.max_speed_mps)
        self._half_track = check_positive("half_track_m", robot.half_track_m)
        self._v_max = min(self._wheel_mps, self._v_key)
        self._w_max = min(self._wheel_mps / self._half_track, self._w_key)
        self._a_v = self._v_max / self._accel_time
        self._a_w = self._w_max / self._accel_time
        radius = check_positive("footprint_radius_m", robot.footprint_radius_m)
        self._offset = float(robot.footprint_offset_m)
        self._r_eff = radius * (1.0 + self._margin_radii)
        self._cap = self._cap_radii * radius
        self._lever = fabs(self._offset)  # the footprint circle swings by lever * angle
        self._dt = check_positive("ctrl_dt_s", task.ctrl_dt_s)
        # the clearance that matters: up to the cap, or the most braking needs
        self._care = max(self._cap, 0.5 * self._accel_time
                         * max(self._v_max, self._w_max * self._lever))
        # the farthest the inflated footprint reaches on any arc, plus that: the candidates
        self._reach = ((self._v_max + fabs(self._offset) * self._w_max) * self._horizon
                       + self._r_eff + self._care)
        spacing = (SENSED_SPACING_RADII * radius if p.sensed_spacing_m is None
                   else p.sensed_spacing_m)
        self._sensed = SensedMap(spacing)
        self._sensed.reset(task.map == "sensed")
        self._map = ObstacleArrays()
        self._seen = None
        self._follow(tuple(task.obstacles))
        self._stop.reset(task)
        self._rest()

    def _rest(self) -> None:
        """At rest, driving, no recovery side chosen."""
        self._v = 0.0
        self._w = 0.0
        self._recovery = _DRIVE
        self._side = 0.0
        self._still = 0.0
        self._turned = 0.0
        self._backed = 0.0

    @property
    def mode(self) -> str:
        """``"drive"``, ``"recover"`` or ``"arrived"``."""
        if self._stop.arrived:
            return "arrived"
        return "drive" if self._recovery == _DRIVE else "recover"

    @property
    def velocity(self) -> tuple[float, float]:
        """The last command ``(v_mps, omega_radps)``: the dynamic window's centre next tick."""
        return self._v, self._w

    def step(self, obs: Observation) -> Command:
        """One control tick from the estimated pose (``force_xy`` is None)."""
        target = obs.target
        stop = self._stop
        if stop.new_target(target):
            self._side = 0.0
            self._still = 0.0
        pose = obs.pose_est
        self._follow(self._sensed.update(obs.obstacles, obs.scan, pose))
        x = pose.x_m
        y = pose.y_m
        th = pose.heading_rad
        tx = target.x_m
        ty = target.y_m
        if stop.arrives(hypot(tx - x, ty - y)):
            self._rest()
            return stop.command(None)
        if self._recovery == _STICK:  # until clear ahead, a whole turn, or no turn will do
            if self._v >= 0.0 and (self._clear_ahead(x, y, th) or self._turned >= _TAU
                                   or (self._v == 0.0 and self._w == 0.0)):
                self._recovery = _DRIVE
                self._still = 0.0
                if self._search(x, y, th, tx, ty):
                    return Command(v_mps=self._v, omega_radps=self._w, mode="drive",
                                   events=_ENDED)
                return self._recover(x, y, th, tx, ty, _BLOCK, _ENDED + _BLOCKED)
            return self._recover(x, y, th, tx, ty, _STICK, ())
        v0 = self._v
        w0 = self._w
        if self._search(x, y, th, tx, ty):
            events = () if self._recovery == _DRIVE else _ENDED
            self._recovery = _DRIVE
            still = (fabs(self._v) < STILL_FRACTION * self._v_max
                     and fabs(self._w) < STILL_FRACTION * self._w_max)
            self._still = self._still + self._dt if still else 0.0
            if self._still >= self._stall_time - 1e-9:
                self._turned = 0.0
                self._backed = 0.0
                self._v = v0  # the recovery starts from the last command
                self._w = w0
                return self._recover(x, y, th, tx, ty, _STICK, events + _STUCK)
            return Command(v_mps=self._v, omega_radps=self._w, mode="drive", events=events)
        return self._recover(x, y, th, tx, ty, _BLOCK, () if self._recovery else _BLOCKED)

    def _recover(self, x: float, y: float, th: float, tx: float, ty: float, kind: int,
                 events: tuple) -> Command:
        """Brake as hard as allowed and turn towards the recovery side (the target's side, kept
        for the target), or the other if only that one will do; else brake the turn too.
        Blocked, a turn will do if it is admissible (in practice the robot brakes: the window's
        turns were not). Stuck at rest, if its sweep keeps the margin (:meth:`_turn_keeps`);
        where neither side's does, the robot backs up (:meth:`_back_up`)."""
        self._recovery = kind
        dv = self._a_v * self._dt
        dw = self._a_w * self._dt
        v = self._v
        backing = v < 0.0 and kind == _STICK
        v = max(0.0, v - dv) if v > 0.0 else min(0.0, v + dv)
        wl = min(self._w_max, (self._wheel_mps - fabs(v)) / self._half_track)
        if self._side == 0.0:
            e = remainder(atan2(ty - y, tx - x) - th, _TAU)
            self._side = 1.0 if e >= 0.0 else -1.0
        ch = cos(th)
        sh = sin(th)
        floor = 0.0
        if kind == _STICK:  # the candidates within reach of a whole turn or backing up
            self._candidates(x + self._offset * ch, y + self._offset * sh,
                             self._v_max * self._horizon + 2.0 * self._lever)
            floor = min(0.0, self._arc(x, y, ch, sh, 0.0, 0.0, -_INF, _INF))
        if backing:  # on until a turn at the top rate would keep the margin
            b = self._back_up(x, y, th, floor, dv)
            if b < 0.0:
                return self._recovered(b, 0.0, events)
            if v < 0.0:  # braking the back-up; the turn starts at rest
                return self._recovered(v, 0.0, events)
        if kind == _STICK:  # at rest: a turn whose sweep keeps the margin, on one side
            w = min(wl, max(-wl, min(self._w + dw, max(self._w - dw, 0.0))))  # else: brake
            for turn in (self._side, -self._side):
                wt = min(wl, max(-wl, min(self._w + dw, max(self._w - dw, turn * wl))))
                if self._turn_keeps(x, y, ch, sh, wt, floor):
                    w = wt
                    self._side = turn  # the side that will do, kept for the recovery
                    break
                if self._turned > 0.0:  # turning already: no turning back
                    break
            if w == 0.0 and v == 0.0:  # no turn will do: back up if it can
                v = self._back_up(x, y, th, floor, dv)
            return self._recovered(v, w, events)
        for turn in (self._side, -self._side, 0.0):
            w = min(self._w + dw, max(self._w - dw, turn * wl))
            w = min(wl, max(-wl, w))
            if turn == 0.0:
                break
            if self._admissible(x, y, th, v, w):
                break
        return self._recovered(v, w, events)

    def _recovered(self, v: float, w: float, events: tuple) -> Command:
        """Command the recovery's ``(v, w)``."""
        self._v = v
        self._w = w
        self._turned += fabs(w) * self._dt
        self._backed -= min(v, 0.0) * self._dt
        return Command(v_mps=v, omega_radps=w, mode="recover", events=events)

    def _turn_keeps(self, x: float, y: float, ch: float, sh: float, w: float,
                    floor: float) -> bool:
        """Whether turning in place at ``w`` keeps the safety margin: the inflated footprint's
        clearance along the swept arc (over ``horizon_s``, the circle's centre swinging round
        the axle) stays at least ``floor`` (0; inside the margin: the clearance standing still)
        plus the braking need ``w^2 lever / (2 omegadot_b)``."""
        thr = floor + w * w * self._lever / (2.0 * self._a_w) - 1e-12
        return self._arc(x, y, ch, sh, 0.0, w, thr, thr + 1e-9) > thr

    def _back_up(self, x: float, y: float, th: float, floor: float, dv: float) -> float:
        """The back-up's speed this tick, straight back: faster by ``dv`` up to the top speed,
        or as fast as now, whichever is admissible; 0 (stop backing) once a turn at the top yaw
        rate to either side keeps the margin, once it has backed the footprint's swing radius
        (``|footprint_offset_m|`` + the inflated radius), or where neither is admissible."""
        ch = cos(th)
        sh = sin(th)
        top = self._w_max
        if (self._backed >= self._lever + self._r_eff
                or self._turn_keeps(x, y, ch, sh, top, floor)
                or self._turn_keeps(x, y, ch, sh, -top, floor)):
            return 0.0
        v = min(self._v, 0.0)
        faster = max(-self._v_max, v - dv)
        if self._admissible(x, y, th, faster, 0.0):
            return faster
        return v if v < 0.0 and self._admissible(x, y, th, v, 0.0) else 0.0

    def _follow(self, obstacles: tuple):
        """Take this tick's map: the arrays, and the obstacles' velocities beside them."""
        self._map.follow(obstacles)
        seen = self._seen
        if obstacles is seen:
            return None
        n = len(obstacles)
        if seen is None or len(seen) != n:
            self._vx_buf = array("d", [float(o.vx_mps) for o in obstacles])
            self._vy_buf = array("d", [float(o.vy_mps) for o in obstacles])
            self._vx = self._vx_buf
            self._vy = self._vy_buf
            self._cand_d_buf = array("d", [0.0] * n)
            self._cand_i_buf = array("q", [0] * n)
            self._cand_d = self._cand_d_buf
            self._cand_i = self._cand_i_buf
        else:  # the same map but for a few moved obstacles: only those are read
            for i in range(n):
                o = obstacles[i]
                if o is not seen[i]:
                    self._vx[i] = o.vx_mps
                    self._vy[i] = o.vy_mps
        for i in range(n):
            if not (fields.is_finite(self._vx[i]) and fields.is_finite(self._vy[i])):
                raise ValueError(f"obstacles: velocities must be finite, got "
                                 f"{(self._vx[i], self._vy[i])!r}")
        self._seen = obstacles
        return None

    def _candidates(self, fx: float, fy: float, s_max: float) -> int:
        """The obstacles that may come within ``_care`` of an arc whose footprint moves at most
        ``s_max``, sorted by their surface distance from the footprint's centre ``(fx, fy)``
        now (``_cand_i``, ``_cand_d``); their number. Sets the clearance now ``_c0``, its
        ``_floor``, the fastest candidate's speed ``_vobs`` and ``_fx``, ``_fy``."""
        m = self._map
        n = len(m._xs)
        use_near = n >= self._near_from
        if use_near:
            n = fields.near(m, fx, fy, self._reach)
        limit = s_max + self._r_eff + self._care
        k = 0
        vobs = 0.0
        for q in range(n):
            i = m._near[q] if use_near else q
            d = fields.surface(m, i, fx, fy)[0]
            speed = hypot(self._vx[i], self._vy[i])
            if d - speed * self._horizon > limit:
                continue
            j = k  # insertion sort: a few tens at most
            while j > 0 and self._cand_d[j - 1] > d:
                self._cand_d[j] = self._cand_d[j - 1]
                self._cand_i[j] = self._cand_i[j - 1]
                j -= 1
            self._cand_d[j] = d
            self._cand_i[j] = i
            k += 1
            if speed > vobs:
                vobs = speed
        self._ncand = k
        self._vobs = vobs
        self._fx = fx
        self._fy = fy
        self._c0 = self._cand_d[0] - self._r_eff if k > 0 else _INF
        # already inside the margin: admissible arcs are those that get no deeper into it
        self._floor = min(0.0, self._c0)
        return k

    def _arc(self, x: float, y: float, ch: float, sh: float, v: float, w: float, thr: float,
             best: float) -> float:
        """The smallest clearance (inflated footprint to the candidates, moving ones where
        they will be) at the points of the arc ``(v, w)`` from ``(x, y)`` heading ``(ch, sh)``
        (cosine, sine), if below ``best`` (else ``best``); early once it is ``<= thr``."""
        m = self._map
        off = self._offset
        r_eff = self._r_eff
        vobs = self._vobs
        ncand = self._ncand
        npts = self._np
        step_t = self._horizon / npts
        half = 0.5 * w * step_t
        sd = sin(half)
        cd = cos(half)
        chord = v * step_t  # each step's chord (the closed form), turning by w step_t
        if fabs(half) > 1e-9:
            chord *= sd / half
        ux = ch * cd - sh * sd  # the first chord's direction, th + half
        uy = sh * cd + ch * sd
        tmp = 2.0 * sd * cd  # the turn of each step, 2 half
        cd = 1.0 - 2.0 * sd * sd
        sd = tmp
        hx = ch
        hy = sh
        bx = x
        by = y
        for p in range(1, npts + 1):
            bx += chord * ux
            by += chord * uy
            tmp = ux * cd - uy * sd
            uy = ux * sd + uy * cd
            ux = tmp
            tmp = hx * cd - hy * sd
            hy = hx * sd + hy * cd
            hx = tmp
            t = p * step_t
            px = bx + off * hx
            py = by + off * hy
            disp = hypot(px - self._fx, py - self._fy)
            for q in range(ncand):
                # a lower bound for the rest: sorted by distance now, moved by <= disp
                if self._cand_d[q] - disp - vobs * t - r_eff >= best:
                    break
                i = self._cand_i[q]
                d = fields.surface(m, i, px - self._vx[i] * t, py - self._vy[i] * t)[0] - r_eff
                if d < best:
                    best = d
            if best <= thr:
                return best
        return best

    def _admissible(self, x: float, y: float, th: float, v: float, w: float) -> bool:
        """Whether ``(v, w)`` is admissible from ``(x, y, th)`` (candidates listed there)."""
        need = max(v * v / (2.0 * self._a_v), w * w * self._lever / (2.0 * self._a_w))
        thr = self._floor + need
        return self._arc(x, y, cos(th), sin(th), v, w, thr, thr + 1e-9) > thr

    def _clear_ahead(self, x: float, y: float, th: float) -> bool:
        """Whether driving straight on at the top speed would come no closer to the obstacles
        than the robot is now (or than the cap)."""
        v = self._v_max
        self._candidates(x + self._offset * cos(th), y + self._offset * sin(th),
                         v * self._horizon + 2.0 * fabs(self._offset))
        thr = min(self._c0, self._cap) - 1e-9
        return self._arc(x, y, cos(th), sin(th), v, 0.0, thr, thr + 1e-9) > thr

    def _search(self, x: float, y: float, th: float, tx: float, ty: float) -> bool:
        """Sample the dynamic window from pose ``(x, y, th)`` towards ``(tx, ty)``; the best
        admissible sample becomes ``_v``, ``_w`` (False: none is admissible)."""
        pi = math.pi
        dv = self._a_v * self._dt
        dw = self._a_w * self._dt
        v_lo = max(-self._v_max if self._reverse else 0.0, self._v - dv)
        v_hi = min(self._v_max, self._v + dv)
        w_lo = self._w - dw
        w_hi = self._w + dw
        off = self._offset
        cap = self._cap
        lever = self._lever
        two_av = 2.0 * self._a_v
        two_aw = 2.0 * self._a_w
        ch = cos(th)
        sh = sin(th)
        self._candidates(x + off * ch, y + off * sh,
                         (max(fabs(v_lo), fabs(v_hi)) + fabs(off)
                          * min(self._w_max, max(fabs(w_lo), fabs(w_hi)))) * self._horizon)
        floor = self._floor
        nv = self._nv
        nw = self._nw
        n = 0
        sum_h = 0.0
        sum_d = 0.0
        sum_vel = 0.0
        for j in range(nv):
            v = 0.5 * (v_lo + v_hi) if nv == 1 else v_lo + (v_hi - v_lo) * j / (nv - 1)
            wl = min(self._w_max, (self._wheel_mps - fabs(v)) / self._half_track)
            lo = max(w_lo, -wl)
            hi = min(w_hi, wl)
            if lo > hi:
                continue
            for k in range(nw):
                w = 0.5 * (lo + hi) if nw == 1 else lo + (hi - lo) * k / (nw - 1)
                # braking: v^2 / (2 vdot_b) and omega^2 lever / (2 omegadot_b) of clearance
                need = max(v * v / two_av, w * w * lever / two_aw)
                thr = floor + need
                best = self._arc(x, y, ch, sh, v, w, thr, max(cap, thr) + 1e-9)
                if best <= thr:
                    continue
                # heading: at Fox et al.'s predicted pose, (v, w) held for one period, then
                # braked at the top deceleration (along the same arc): time tau on the arc
                tau = self._dt + 0.5 * max(fabs(v) / self._a_v, fabs(w) / self._a_w)
                half = 0.5 * w * tau
                sn = sin(half)
                cs = cos(half)
                chord = v * tau
                if fabs(half) > 1e-9:
                    chord *= sn / half
                ex = tx - (x + chord * (ch * cs - sh * sn))  # the chord along th + half
                ey = ty - (y + chord * (sh * cs + ch * sn))
                tmp = 2.0 * sn * cs  # the heading there, th + 2 half
                cs = 1.0 - 2.0 * sn * sn
                hx = ch * cs - sh * tmp
                hy = sh * cs + ch * tmp
                self._sv[n] = v
                self._sw[n] = w
                self._sh[n] = pi - fabs(atan2(hx * ey - hy * ex, hx * ex + hy * ey))
                self._sd[n] = min(best, cap) - floor
                self._svel[n] = max(v, 0.0) / self._v_max
                sum_h += self._sh[n]
                sum_d += self._sd[n]
                sum_vel += self._svel[n]
                n += 1
        if n == 0:
            return False
        sum_h = self._alpha / sum_h if sum_h > 0.0 else 0.0
        sum_d = self._beta / sum_d if sum_d > 0.0 else 0.0
        sum_vel = self._gamma / sum_vel if sum_vel > 0.0 else 0.0
        pick = 0
        g_best = -_INF
        for i in range(n):
            g = sum_h * self._sh[i] + sum_d * self._sd[i] + sum_vel * self._svel[i]
            if g > g_best:
                g_best = g
                pick = i
        self._v = self._sv[pick]
        self._w = self._sw[pick]
        return True
