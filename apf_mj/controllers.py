"""Potential-field steering laws: field -> (v, omega), with local-minimum escape.

:class:`ApfForceController` is paper B's controller. Every control tick, from the *estimated*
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
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

from numpy.typing import ArrayLike

from apf_mj.fields import ObstacleSet

if TYPE_CHECKING:
    from apf_mj.scenario import ApfForceParams

__all__ = [
    "MODE_DRIVE",
    "MODE_ESCAPE",
    "MODE_ARRIVED",
    "EVENT_STALL_DETECTED",
    "EVENT_ESCAPE_ENGAGED",
    "EVENT_ESCAPE_ENDED",
    "EVENT_GOAL_REACHED",
    "STALL_EXPECTED_FRACTION",
    "ControlOutput",
    "ApfForceController",
]

MODE_DRIVE = "drive"
MODE_ESCAPE = "escape"
MODE_ARRIVED = "arrived"

EVENT_STALL_DETECTED = "stall detected"
EVENT_ESCAPE_ENGAGED = "escape engaged"
EVENT_ESCAPE_ENDED = "escape ended"
EVENT_GOAL_REACHED = "goal reached"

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
    """x component of the field the robot steered by (field units)."""
    force_y: float
    """y component of that field (field units)."""
    goal_distance_m: float
    """Estimated distance to the goal, m."""
    events: tuple[str, ...]
    """Events of this tick, in order (usually empty)."""


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not value > 0.0 or not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite value > 0, got {value!r}")
    return value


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
        self._gx = float(goal_xy[0])
        self._gy = float(goal_xy[1])
        if not (math.isfinite(self._gx) and math.isfinite(self._gy)):
            raise ValueError(f"goal_xy: expected finite coordinates, got {goal_xy!r}")
        self._goal = (self._gx, self._gy)
        self._stop_radius = _positive("stop_radius_m", stop_radius_m)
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

    def reset(self) -> None:
        """Forget the stall history, any escape and the arrival: back to ``"drive"``."""
        self._head = 0
        self._count = 0
        self._mode = MODE_DRIVE
        self._escape_t0 = 0.0
        self._escape_dg0 = 0.0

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

        if mode == MODE_ARRIVED or dg < self._stop_radius:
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
