"""Potential-field steering laws: field -> (v, omega), local-minimum escape, waypoint routes.

Every controller here has the same interface (:class:`Controller`): built from its parameters,
the goal, the stop radius, the obstacles (centres and radii) and the control period; then
``step(t_s, x, y, heading) -> ControlOutput`` once per control tick from the *estimated* base
pose, ``set_obstacles(xy)`` to move the obstacles to their current centres (moving obstacles;
call it before ``step`` on every tick), ``reset()``, ``mode`` and ``goal_xy``. The two laws,
:class:`ApfForceController` (paper B, ``"apf_force"``) and :class:`DistanceVectorController`
(paper A, ``"distance_vector"``), can also be re-targeted (``set_goal``), which is what
:class:`RouteController` does to follow waypoints. :func:`make_controller` builds the one a
scenario names.

Paper B: :class:`ApfForceController`. Every control tick, from the *estimated*
pose (odometry, never ground truth):

1. ``F = F_att + F_rep`` (:mod:`apf_mj.fields`, paper B Eqs. 7-8), obstacles known a priori.
2. Desired heading ``theta_d = atan2(F_y, F_x)``, heading error ``e = wrap(theta_d - theta)``.
3. ``v = min(max_speed_mps, speed_gain_mps * |F|) * max(0, cos e)``: since ``|F_att| = k_att D_g``
   the speed falls as the goal gets closer, and the robot turns in place while the field points
   more than 90 degrees away from its heading.
   ``omega = clip(heading_gain_per_s * e, -max_yaw_rate_radps, +max_yaw_rate_radps)``.
   Where ``|F|`` vanishes (an exact balance of forces) the heading is held (``e = 0``).
4. Once the estimated goal distance is below ``stop_radius_m`` the robot stops for good: mode
   ``"arrived"``, ``v = omega = 0`` on every later tick, event ``"goal reached"`` once.

Local minima. Pure APF stops where attraction and repulsion cancel, e.g. behind an obstacle on
the start-goal line (paper B's environment 1; the point is a saddle of ``U``, so with zero noise
the robot converges onto it and stays). Detection: the goal distance of every tick goes into a
preallocated ring buffer holding ``stall_window_s`` of history (no allocation per tick). Once
the buffer spans a whole window (``stall_window_s`` after the start or the last escape), a stall
is declared when, over that window, the goal distance fell by less than::

    min(stall_progress_m, STALL_EXPECTED_FRACTION * stall_window_s * v_att)

where ``v_att = min(max_speed_mps, speed_gain_mps * k_att * D_g)`` is the speed the attraction
alone would command now. The second term only matters next to the goal, where the commanded
speed is small by design; without it the slow final approach (the speed is proportional to
``D_g`` there) would be mistaken for a stall. Events ``"stall detected"`` then
``"escape engaged"``, mode ``"escape"``.

Escape (vortex field, De Luca & Oriolo 1994): the repulsive force of every obstacle is turned by
90 degrees, the sense chosen per obstacle so that the robot is pushed further out to the side of
the obstacle->goal line it is already on and goes round the obstacle on that side (exactly on the
line: to the left, looking from the obstacle to the goal); see :func:`apf_mj.fields.vortex_force`.
The rotated field is added to the ordinary repulsion: at the trap, where attraction and
repulsion cancel, what is left is the sideways vortex, so the robot sets off round the obstacle;
the repulsion keeps its outward push, so it circles at a distance instead of being pulled in, and
the attraction carries it on towards the goal. The escape ends (event
``"escape ended"``, mode ``"drive"``, stall history cleared) once the goal distance has dropped
``escape_progress_m`` below its value at the stall, or ``escape_timeout_s`` after the stall. The
whole procedure is deterministic: the symmetric trap is left to the left without any noise.

Obstacle radii are used as given; to keep a robot's footprint (not only its centre) clear, pass
radii inflated by the footprint radius.

Paper A: :class:`DistanceVectorController` (González-Villela et al. 2004, Eqs. 7-13). The robot
steers by the *resultant distance vector* (:mod:`apf_mj.fields`, Eqs. 8-11), lengths in metres::

    P       = (x + d cos(theta), y + d sin(theta))     point on the symmetry axis, d ahead
    d_g     = goal - (x, y)                            goal distance vector           [Eq. 8]
    d_rep   = sum_O U_O(rho) c/|c| at P                FIRAS distance vectors  [Eqs. 10-11]
    d_res   = d_g + d_rep                                                             [Eq. 12]
    theta_e = atan2(d_res) - theta
    v       = v_max                  if |d_res| > k_r                                 [Eq. 12]
            = v_max |d_res| / k_r    otherwise (docking area of radius k_r)
    omega   = omega_max sin(theta_e)                                                   [Eq. 13]

In free space ``d_res = d_g`` and this is Eqs. 8-9. The speed does not depend on the heading
error (the paper's law: the robot turns while driving, never in place), and ``theta_e`` is used
only through its sine. Once the estimated base origin is within ``stop_radius_m`` of the goal the
robot stops for good (mode ``"arrived"``, event ``"goal reached"``), as paper B's controller
does; ``force_x``/``force_y`` of the output carry ``d_res``. There is no stall detection and no
escape: where ``d_rep`` cancels ``d_g`` the robot slows to a stop in front of the obstacle (the
paper's law has the same local minima as any potential field), and with ``theta_e = pi``
exactly it drives on straight away from the target (``sin(pi) = 0``).

Where the law is evaluated. Paper A steers and docks P, a point ``d`` ahead of the wheel axle
(Eq. 7 is P's kinematics). Obstacles are sensed at P here, as in the paper: P leads the robot,
so the repulsion acts a little earlier on the side the robot is turning to. The goal distance
vector and the stop test are taken at the base origin (the axle centre, what odometry
estimates), because the scenario's goal tolerance is judged on the base origin by ground truth:
if P were docked on the goal, the base would settle ``d`` short of it (0.4 m for paper A's robot,
four times a 0.1 m tolerance) and a stop test on the base origin would never fire. Measured with
a unicycle (``d = 0.4`` m, paper A's start, goal and gains): docking P stops it with P 0.05 m and
the base 0.45 m from the goal; steering P but testing the base leaves P on the goal at 36 s with
the base 0.40 m short, and the base only crosses the goal at 43 s by creeping straight on after P
overshoots (``theta_e = pi``); taking ``d_g`` at the base stops the base 0.05 m from the goal at
33.5 s. Equivalently, P is docked on the goal's image ``goal + d (cos(theta), sin(theta))``,
where P is when the base is on the goal. With ``d = 0`` (robots without a ``control_point``
site) P is the base origin and the two readings coincide.

Gains and what they buy. ``eta`` (m^3) is not in the paper. Its default, 250, makes a 0.5 m
person's ``|d_rep|`` equal to a 14 m ``|d_g|`` (half of paper A's 28 m run) at 1.5 m from the
person's surface, about the distance a 1 m/s robot turning at ``omega_max = pi/5`` rad/s needs to
move 1.2 m (person plus a 0.7 m footprint) sideways; see
:class:`apf_mj.scenario.DistanceVectorParams`. Because ``d_g`` is a raw distance (tens of metres
far from the goal) a smaller ``eta`` hardly deflects the robot until it is close. With paper A's
gains the law avoids a 1.5 m/s person who crosses the path obliquely, as in the tests (a person
walking +y across the robot's 45-degree diagonal: 1.49 m centre distance instead of 0.83 m
without the field), but not one on a perpendicular collision course: the robot turns *away*
from the person, which is the way the person walks, at no more than pi/5 rad/s and without
slowing down; for crossings timed within a second of a collision no ``eta`` from 0 to 1000
keeps the centre distance above 1.2 m. That is a limit of the paper's purely reactive law, not of
its gains.

Waypoints: :class:`RouteController`. Paper A proposes splitting a long route into consecutive
goal points, each reached before the next is taken. The route controller re-targets the inner
controller (either law) when the estimated base origin comes within a waypoint's tolerance
(event ``"waypoint <i> reached"``); the robot does not stop at a waypoint, only at the goal. Both
laws still slow down near every target (paper B's speed is proportional to the goal distance,
paper A's inside the docking radius): a larger waypoint tolerance switches earlier and keeps the
robot faster.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple, Protocol

from numpy.typing import ArrayLike

from apf_mj.fields import FirasObstacleSet, ObstacleSet

if TYPE_CHECKING:
    from apf_mj.scenario import ApfForceParams, DistanceVectorParams

__all__ = [
    "MODE_DRIVE",
    "MODE_ESCAPE",
    "MODE_ARRIVED",
    "EVENT_STALL_DETECTED",
    "EVENT_ESCAPE_ENGAGED",
    "EVENT_ESCAPE_ENDED",
    "EVENT_GOAL_REACHED",
    "EVENT_WAYPOINT_REACHED",
    "KINDS",
    "STALL_EXPECTED_FRACTION",
    "ControlOutput",
    "Controller",
    "RetargetableController",
    "ApfForceController",
    "DistanceVectorController",
    "RouteController",
    "make_controller",
    "waypoint_event",
]

MODE_DRIVE = "drive"
MODE_ESCAPE = "escape"
MODE_ARRIVED = "arrived"

EVENT_STALL_DETECTED = "stall detected"
EVENT_ESCAPE_ENGAGED = "escape engaged"
EVENT_ESCAPE_ENDED = "escape ended"
EVENT_GOAL_REACHED = "goal reached"
#: Template of the waypoint events: ``EVENT_WAYPOINT_REACHED.format(index=i)``.
EVENT_WAYPOINT_REACHED = "waypoint {index} reached"

#: Controller kinds :func:`make_controller` builds (``controller.kind`` of a scenario).
KINDS: tuple[str, ...] = ("apf_force", "distance_vector")

#: A window counts as a stall only if its progress is also below this fraction of the progress
#: the attraction alone would produce at the current commanded speed (see the module notes).
STALL_EXPECTED_FRACTION: float = 0.5

#: Below this force magnitude the desired heading is undefined and the current one is held.
_MIN_FORCE: float = 1e-12

_TAU = 2.0 * math.pi
_NO_EVENTS: tuple[str, ...] = ()
_STALL_EVENTS: tuple[str, ...] = (EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED)
_ESCAPE_ENDED_EVENTS: tuple[str, ...] = (EVENT_ESCAPE_ENDED,)
_GOAL_EVENTS: tuple[str, ...] = (EVENT_GOAL_REACHED,)


class ControlOutput(NamedTuple):
    """One control tick's command and what led to it."""

    v_mps: float
    """Commanded forward speed, m/s."""
    omega_radps: float
    """Commanded yaw rate, rad/s, counter-clockwise positive."""
    mode: str
    """``"drive"``, ``"escape"`` or ``"arrived"``."""
    force_x: float
    """x component of the field the robot steered by: ``F`` (field units) for ``apf_force``,
    ``d_res`` (metres) for ``distance_vector``."""
    force_y: float
    """y component of that field."""
    goal_distance_m: float
    """Estimated distance of the base origin to the current target (the goal, or on a route the
    next waypoint), m."""
    events: tuple[str, ...]
    """Events of this tick, in order (usually empty)."""


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not value > 0.0 or not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite value > 0, got {value!r}")
    return value


def _goal_point(goal_xy: tuple[float, float]) -> tuple[float, float, tuple[float, float]]:
    gx = float(goal_xy[0])
    gy = float(goal_xy[1])
    if not (math.isfinite(gx) and math.isfinite(gy)):
        raise ValueError(f"goal_xy: expected finite coordinates, got {goal_xy!r}")
    return gx, gy, (gx, gy)


def _non_negative(name: str, value: float) -> float:
    value = float(value)
    if not value >= 0.0 or not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite value >= 0, got {value!r}")
    return value


class ApfForceController:
    """Paper B's artificial-potential-field controller with vortex escape (module notes).

    Parameters
    ----------
    params:
        An :class:`apf_mj.scenario.ApfForceParams` or any object with its attributes:
        ``k_att`` (1/m), ``k_rep`` (m^3 in the same field units), ``safe_distance_m``,
        ``max_speed_mps``, ``speed_gain_mps`` (m/s per unit of force), ``heading_gain_per_s``,
        ``max_yaw_rate_radps``, ``stall_window_s``, ``stall_progress_m``, ``escape_progress_m``,
        ``escape_timeout_s``. They are read once, here.
    goal_xy:
        Goal position ``(x, y)``, metres.
    stop_radius_m:
        The robot stops for good once its estimated goal distance is below this, metres.
    obstacles_xy:
        Obstacle centres, shape ``(N, 2)``, metres (``N`` may be 0).
    obstacle_radii:
        Obstacle radii, shape ``(N,)``, metres (0: point obstacle).
    ctrl_dt_s:
        Control period, seconds: :meth:`step` is expected once per period.
    """

    __slots__ = (
        "_gx",
        "_gy",
        "_goal",
        "_stop_radius",
        "_active_stop_radius",
        "_obstacles",
        "_k_att",
        "_max_speed",
        "_speed_gain",
        "_heading_gain",
        "_max_yaw",
        "_stall_progress",
        "_escape_progress",
        "_escape_timeout",
        "_stall_speed_to_progress",
        "_history",
        "_history_len",
        "_head",
        "_count",
        "_mode",
        "_escape_t0",
        "_escape_dg0",
        "ctrl_dt_s",
    )

    def __init__(
        self,
        params: ApfForceParams,
        goal_xy: tuple[float, float],
        stop_radius_m: float,
        obstacles_xy: ArrayLike,
        obstacle_radii: ArrayLike,
        ctrl_dt_s: float,
    ) -> None:
        self._gx, self._gy, self._goal = _goal_point(goal_xy)
        self._stop_radius = _positive("stop_radius_m", stop_radius_m)
        self._active_stop_radius = self._stop_radius
        self.ctrl_dt_s: float = _positive("ctrl_dt_s", ctrl_dt_s)
        self._k_att = _non_negative("k_att", params.k_att)
        self._obstacles = ObstacleSet(
            obstacles_xy,
            obstacle_radii,
            _non_negative("k_rep", params.k_rep),
            params.safe_distance_m,
        )
        self._max_speed = _positive("max_speed_mps", params.max_speed_mps)
        self._speed_gain = _positive("speed_gain_mps", params.speed_gain_mps)
        self._heading_gain = _positive("heading_gain_per_s", params.heading_gain_per_s)
        self._max_yaw = _positive("max_yaw_rate_radps", params.max_yaw_rate_radps)
        window_s = _positive("stall_window_s", params.stall_window_s)
        self._stall_progress = _positive("stall_progress_m", params.stall_progress_m)
        self._escape_progress = _positive("escape_progress_m", params.escape_progress_m)
        self._escape_timeout = _positive("escape_timeout_s", params.escape_timeout_s)
        window_ticks = max(1, math.ceil(window_s / self.ctrl_dt_s - 1e-9))
        self._stall_speed_to_progress = STALL_EXPECTED_FRACTION * window_ticks * self.ctrl_dt_s
        # ring buffer of goal distances: window_ticks + 1 samples span the window
        self._history_len = window_ticks + 1
        self._history: list[float] = [0.0] * self._history_len
        self._head = 0
        self._count = 0
        self._mode = MODE_DRIVE
        self._escape_t0 = 0.0
        self._escape_dg0 = 0.0

    @property
    def mode(self) -> str:
        """Current mode: ``"drive"``, ``"escape"`` or ``"arrived"``."""
        return self._mode

    @property
    def stall_window_ticks(self) -> int:
        """Number of control ticks the stall window spans."""
        return self._history_len - 1

    @property
    def goal_xy(self) -> tuple[float, float]:
        """The current goal ``(x, y)``, metres."""
        return self._goal

    def reset(self) -> None:
        """Forget the stall history, any escape and the arrival: back to ``"drive"``."""
        self._head = 0
        self._count = 0
        self._mode = MODE_DRIVE
        self._escape_t0 = 0.0
        self._escape_dg0 = 0.0

    def set_goal(self, goal_xy: tuple[float, float], *, stop: bool = True) -> None:
        """Re-target: a new goal ``(x, y)`` m; the stall history and any escape are forgotten.

        With ``stop=False`` the goal is a point to pass (a waypoint): the robot does not stop
        there. Back to mode ``"drive"``; allocates nothing but the goal tuple.
        """
        self._gx, self._gy, self._goal = _goal_point(goal_xy)
        self._active_stop_radius = self._stop_radius if stop else -1.0
        self.reset()

    def set_obstacles(self, obstacles_xy: ArrayLike) -> None:
        """The obstacles' current centres, shape ``(N, 2)`` m (moving obstacles), every tick.

        ``N`` and the radii are those given to the constructor. The escape logic is unchanged:
        a stall is still judged on the goal distance alone.
        """
        self._obstacles.set_centres(obstacles_xy)

    def move_obstacle(self, index: int, x_m: float, y_m: float) -> None:
        """Obstacle ``index`` is now centred at ``(x_m, y_m)``: :meth:`set_obstacles` for one."""
        self._obstacles.move(index, x_m, y_m)

    def step(self, t_s: float, x: float, y: float, heading_rad: float) -> ControlOutput:
        """One control tick at time ``t_s`` (s) from the estimated pose (m, m, rad).

        Call once per ``ctrl_dt_s``: the stall window is counted in ticks of ``ctrl_dt_s``, the
        escape timeout in ``t_s``.
        """
        gx = self._gx
        gy = self._gy
        dgx = gx - x
        dgy = gy - y
        dg = math.hypot(dgx, dgy)
        k_att = self._k_att
        mode = self._mode

        if mode == MODE_ARRIVED or dg < self._active_stop_radius:
            rx, ry = self._obstacles.force(x, y, self._goal)
            events = _NO_EVENTS
            if mode != MODE_ARRIVED:
                self._mode = MODE_ARRIVED
                events = _GOAL_EVENTS
            return ControlOutput(
                0.0, 0.0, MODE_ARRIVED, k_att * dgx + rx, k_att * dgy + ry, dg, events
            )

        events = _NO_EVENTS
        if mode == MODE_DRIVE:
            history = self._history
            n = self._history_len
            head = self._head
            history[head] = dg
            head += 1
            if head == n:
                head = 0
            self._head = head
            count = self._count + 1
            self._count = count
            if count >= n:
                # history[head] is the oldest sample, window_ticks ticks ago
                progress = history[head] - dg
                v_att = self._speed_gain * k_att * dg
                if v_att > self._max_speed:
                    v_att = self._max_speed
                expected = self._stall_speed_to_progress * v_att
                threshold = self._stall_progress if self._stall_progress < expected else expected
                if progress < threshold:
                    mode = self._mode = MODE_ESCAPE
                    self._escape_t0 = t_s
                    self._escape_dg0 = dg
                    events = _STALL_EVENTS
        elif (
            dg <= self._escape_dg0 - self._escape_progress
            or t_s - self._escape_t0 >= self._escape_timeout
        ):
            mode = self._mode = MODE_DRIVE
            events = _ESCAPE_ENDED_EVENTS
            self._history[0] = dg
            self._head = 1 % self._history_len
            self._count = 1

        rx, ry = self._obstacles.force(x, y, self._goal)
        if mode == MODE_ESCAPE:
            # the vortex is added to the repulsion, which keeps its outward push
            vx, vy = self._obstacles.vortex(x, y, self._goal)
            rx += vx
            ry += vy
        fx = k_att * dgx + rx
        fy = k_att * dgy + ry

        f = math.hypot(fx, fy)
        if f > _MIN_FORCE:
            e = math.remainder(math.atan2(fy, fx) - heading_rad, _TAU)
            if e <= -math.pi:
                e += _TAU
        else:
            e = 0.0
        speed = self._speed_gain * f
        if speed > self._max_speed:
            speed = self._max_speed
        c = math.cos(e)
        v = speed * c if c > 0.0 else 0.0
        omega = self._heading_gain * e
        max_yaw = self._max_yaw
        if omega > max_yaw:
            omega = max_yaw
        elif omega < -max_yaw:
            omega = -max_yaw
        return ControlOutput(v, omega, mode, fx, fy, dg, events)


class DistanceVectorController:
    """Paper A's distance-vector controller (Eqs. 7-13); see the module notes.

    Parameters
    ----------
    params:
        An :class:`apf_mj.scenario.DistanceVectorParams` or any object with its attributes:
        ``v_max_mps``, ``omega_max_radps``, ``docking_radius_m`` (``k_r``), ``eta`` (m^3) and
        ``influence_m`` (``rho_0``). They are read once, here. (``stop_fraction`` and
        ``control_point_offset_m`` are the caller's: they come in as ``stop_radius_m`` and
        ``control_point_offset_m``.)
    goal_xy:
        Goal position ``(x, y)``, metres.
    stop_radius_m:
        The robot stops for good once the estimated distance of its base origin to the goal is
        below this, metres.
    obstacles_xy:
        Obstacle centres, shape ``(N, 2)``, metres (``N`` may be 0); moved with
        :meth:`set_obstacles`.
    obstacle_radii:
        Obstacle radii ``r_o``, shape ``(N,)``, metres (0: point obstacle).
    ctrl_dt_s:
        Control period, seconds (the law is static; kept for the common interface).
    control_point_offset_m:
        ``d``: how far the point P, where the obstacles are sensed, lies ahead of the base
        origin (the wheel axle centre) along the heading, metres; 0 makes P the base origin.
    """

    __slots__ = (
        "_gx",
        "_gy",
        "_goal",
        "_stop_radius",
        "_active_stop_radius",
        "_obstacles",
        "_v_max",
        "_omega_max",
        "_k_r",
        "_d",
        "_mode",
        "ctrl_dt_s",
    )

    def __init__(
        self,
        params: DistanceVectorParams,
        goal_xy: tuple[float, float],
        stop_radius_m: float,
        obstacles_xy: ArrayLike,
        obstacle_radii: ArrayLike,
        ctrl_dt_s: float,
        control_point_offset_m: float = 0.0,
    ) -> None:
        self._gx, self._gy, self._goal = _goal_point(goal_xy)
        self._stop_radius = _positive("stop_radius_m", stop_radius_m)
        self._active_stop_radius = self._stop_radius
        self.ctrl_dt_s: float = _positive("ctrl_dt_s", ctrl_dt_s)
        self._v_max = _positive("v_max_mps", params.v_max_mps)
        self._omega_max = _positive("omega_max_radps", params.omega_max_radps)
        self._k_r = _positive("docking_radius_m", params.docking_radius_m)
        self._obstacles = FirasObstacleSet(
            obstacles_xy, obstacle_radii, _non_negative("eta", params.eta), params.influence_m
        )
        d = float(control_point_offset_m)
        if not math.isfinite(d):
            raise ValueError(f"control_point_offset_m: expected a finite value, got {d!r}")
        self._d = d
        self._mode = MODE_DRIVE

    @property
    def mode(self) -> str:
        """Current mode: ``"drive"`` or ``"arrived"``."""
        return self._mode

    @property
    def goal_xy(self) -> tuple[float, float]:
        """The current goal ``(x, y)``, metres."""
        return self._goal

    @property
    def control_point_offset_m(self) -> float:
        """``d``, the offset of P ahead of the base origin, metres."""
        return self._d

    def control_point(self, x: float, y: float, heading_rad: float) -> tuple[float, float]:
        """P for a base pose: ``(x + d cos(theta), y + d sin(theta))``, metres."""
        return x + self._d * math.cos(heading_rad), y + self._d * math.sin(heading_rad)

    def reset(self) -> None:
        """Forget the arrival: back to ``"drive"``."""
        self._mode = MODE_DRIVE

    def set_goal(self, goal_xy: tuple[float, float], *, stop: bool = True) -> None:
        """Re-target: a new goal ``(x, y)`` m, back to mode ``"drive"``.

        With ``stop=False`` the goal is a point to pass (a waypoint): the robot does not stop
        there (the docking slow-down of Eq. 12 still applies near it).
        """
        self._gx, self._gy, self._goal = _goal_point(goal_xy)
        self._active_stop_radius = self._stop_radius if stop else -1.0
        self._mode = MODE_DRIVE

    def set_obstacles(self, obstacles_xy: ArrayLike) -> None:
        """The obstacles' current centres, shape ``(N, 2)`` m (moving obstacles), every tick."""
        self._obstacles.set_centres(obstacles_xy)

    def move_obstacle(self, index: int, x_m: float, y_m: float) -> None:
        """Obstacle ``index`` is now centred at ``(x_m, y_m)``: :meth:`set_obstacles` for one."""
        self._obstacles.move(index, x_m, y_m)

    def step(self, t_s: float, x: float, y: float, heading_rad: float) -> ControlOutput:
        """One control tick at time ``t_s`` (s) from the estimated base pose (m, m, rad).

        ``force_x``/``force_y`` of the output are ``d_res`` (metres), ``goal_distance_m`` is the
        base origin's distance to the goal.
        """
        dgx = self._gx - x
        dgy = self._gy - y
        dg = math.hypot(dgx, dgy)
        d = self._d
        px = x + d * math.cos(heading_rad)
        py = y + d * math.sin(heading_rad)
        rx, ry = self._obstacles.distance_vector(px, py, self._goal)
        resx = dgx + rx
        resy = dgy + ry

        if self._mode == MODE_ARRIVED or dg < self._active_stop_radius:
            events = _NO_EVENTS
            if self._mode != MODE_ARRIVED:
                self._mode = MODE_ARRIVED
                events = _GOAL_EVENTS
            return ControlOutput(0.0, 0.0, MODE_ARRIVED, resx, resy, dg, events)

        res = math.hypot(resx, resy)
        k_r = self._k_r
        v = self._v_max if res > k_r else self._v_max * res / k_r
        if res > _MIN_FORCE:
            omega = self._omega_max * math.sin(math.atan2(resy, resx) - heading_rad)
        else:
            omega = 0.0
        return ControlOutput(v, omega, MODE_DRIVE, resx, resy, dg, _NO_EVENTS)


class Controller(Protocol):
    """What the simulation loop needs of a controller (every class of this module has it)."""

    @property
    def mode(self) -> str:
        """``"drive"``, ``"escape"`` or ``"arrived"``."""
        ...

    @property
    def goal_xy(self) -> tuple[float, float]:
        """The point the controller is steering to now, metres."""
        ...

    def reset(self) -> None:
        """Back to the state after construction (the obstacles stay where they are)."""
        ...

    def set_obstacles(self, obstacles_xy: ArrayLike) -> None:
        """The obstacles' current centres, shape ``(N, 2)``, metres."""
        ...

    def move_obstacle(self, index: int, x_m: float, y_m: float) -> None:
        """One obstacle's new centre, metres (what :meth:`set_obstacles` does for one)."""
        ...

    def step(self, t_s: float, x: float, y: float, heading_rad: float) -> ControlOutput:
        """One control tick from the estimated pose."""
        ...


class RetargetableController(Controller, Protocol):
    """A controller whose goal can be changed (what :class:`RouteController` wraps)."""

    def set_goal(self, goal_xy: tuple[float, float], *, stop: bool = True) -> None:
        """Steer to ``goal_xy`` from now on; ``stop=False``: pass it without stopping."""
        ...


def waypoint_event(index: int) -> str:
    """The event of reaching waypoint ``index`` (counted from 0): ``"waypoint <index> reached"``."""
    return EVENT_WAYPOINT_REACHED.format(index=index)


class RouteController:
    """Waypoint sequencing: a route of waypoints, each reached in turn, then the goal.

    Wraps a field controller (either kind) and re-targets it: it starts steering to waypoint 0;
    once the estimated distance of the base origin to the current waypoint is below that
    waypoint's tolerance, the event ``"waypoint <i> reached"`` is emitted and the inner
    controller is re-targeted (:meth:`set_goal`, which also clears its stall history) to the
    next waypoint, or finally to the goal. The robot does not stop at a waypoint; only the goal
    keeps the inner controller's stop behaviour (``stop_radius_m``, mode ``"arrived"``). Several
    waypoints reached on the same tick are all announced on that tick, in order. Nothing is
    allocated per tick except on the ticks that switch.

    Parameters
    ----------
    inner:
        The controller to drive (built with the final goal; re-targeted here).
    waypoints:
        ``(x, y, tolerance)`` per waypoint, metres, in route order (may be empty).
    goal_xy:
        The final goal, metres.
    """

    __slots__ = ("inner", "_points", "_tolerances", "_goal", "_n", "_index", "_events")

    def __init__(
        self,
        inner: RetargetableController,
        waypoints: Sequence[tuple[float, float, float]],
        goal_xy: tuple[float, float],
    ) -> None:
        points: list[tuple[float, float]] = []
        tolerances: list[float] = []
        for i, wp in enumerate(waypoints):
            if len(wp) != 3:
                raise ValueError(f"waypoints[{i}]: expected (x, y, tolerance), got {wp!r}")
            _, _, point = _goal_point((wp[0], wp[1]))
            points.append(point)
            tolerances.append(_positive(f"waypoints[{i}] tolerance", wp[2]))
        self.inner: RetargetableController = inner
        self._points: tuple[tuple[float, float], ...] = tuple(points)
        self._tolerances: tuple[float, ...] = tuple(tolerances)
        _, _, self._goal = _goal_point(goal_xy)
        self._n = len(points)
        self._events: tuple[tuple[str, ...], ...] = tuple(
            (waypoint_event(i),) for i in range(self._n)
        )
        self._index = 0
        self.reset()

    @property
    def mode(self) -> str:
        """The inner controller's mode."""
        return self.inner.mode

    @property
    def goal_xy(self) -> tuple[float, float]:
        """The current target: the next waypoint, or the goal once all are reached."""
        return self._points[self._index] if self._index < self._n else self._goal

    @property
    def target_index(self) -> int:
        """Index of the current target: ``0 .. n_waypoints - 1``, ``n_waypoints`` for the goal."""
        return self._index

    @property
    def n_waypoints(self) -> int:
        """Number of waypoints on the route (the goal not counted)."""
        return self._n

    def _retarget(self) -> None:
        if self._index < self._n:
            self.inner.set_goal(self._points[self._index], stop=False)
        else:
            self.inner.set_goal(self._goal, stop=True)

    def reset(self) -> None:
        """Back to waypoint 0 (or the goal without waypoints); the inner controller is reset."""
        self._index = 0
        self._retarget()
        self.inner.reset()

    def set_obstacles(self, obstacles_xy: ArrayLike) -> None:
        """The obstacles' current centres, passed on to the inner controller."""
        self.inner.set_obstacles(obstacles_xy)

    def move_obstacle(self, index: int, x_m: float, y_m: float) -> None:
        """One obstacle's new centre, passed on to the inner controller."""
        self.inner.move_obstacle(index, x_m, y_m)

    def step(self, t_s: float, x: float, y: float, heading_rad: float) -> ControlOutput:
        """One control tick: switch targets if a waypoint was reached, then the inner step."""
        i = self._index
        n = self._n
        if i < n:
            events = _NO_EVENTS
            points = self._points
            tolerances = self._tolerances
            while i < n:
                wx, wy = points[i]
                if not math.hypot(wx - x, wy - y) < tolerances[i]:
                    break
                events += self._events[i]
                i += 1
            if events:
                self._index = i
                self._retarget()
                out = self.inner.step(t_s, x, y, heading_rad)
                return out._replace(events=events + out.events)
        return self.inner.step(t_s, x, y, heading_rad)


def make_controller(
    kind: str,
    params: ApfForceParams | DistanceVectorParams,
    goal_xy: tuple[float, float],
    stop_radius_m: float,
    obstacles_xy: ArrayLike,
    obstacle_radii: ArrayLike,
    ctrl_dt_s: float,
    waypoints: Sequence[tuple[float, float, float]] = (),
    control_point_offset_m: float = 0.0,
) -> Controller:
    """The controller of ``kind`` (one of :data:`KINDS`), on a route when there are waypoints.

    ``params`` are that kind's parameters (``controller.params`` of a scenario);
    ``stop_radius_m`` is ``params.stop_fraction * goal.tolerance_m``; ``waypoints`` are
    ``(x, y, tolerance)`` with the tolerances resolved (``Scenario.route``); with waypoints the
    controller is wrapped in a :class:`RouteController`. ``control_point_offset_m`` (``d``) is
    used by ``"distance_vector"`` only (``"apf_force"`` steers the base origin and ignores it).
    """
    inner: ApfForceController | DistanceVectorController
    if kind == "apf_force":
        inner = ApfForceController(
            params,  # type: ignore[arg-type]
            goal_xy,
            stop_radius_m,
            obstacles_xy,
            obstacle_radii,
            ctrl_dt_s,
        )
    elif kind == "distance_vector":
        inner = DistanceVectorController(
            params,  # type: ignore[arg-type]
            goal_xy,
            stop_radius_m,
            obstacles_xy,
            obstacle_radii,
            ctrl_dt_s,
            control_point_offset_m,
        )
    else:
        expected = ", ".join(repr(k) for k in KINDS)
        raise ValueError(f"kind: expected one of {expected}, got {kind!r}")
    if waypoints:
        return RouteController(inner, waypoints, goal_xy)
    return inner
