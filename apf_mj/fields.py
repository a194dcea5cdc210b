"""Artificial potential fields of paper B (Eqs. 1-8) and paper A's distance vectors (Eqs. 8-11).

Everything here is plain geometry: positions in metres, gains in the units given below, forces
in "field units" (the controller turns a force into a speed with its own gain). Functions take
Python floats and return Python floats or tuples of floats; obstacles may be given as any
``(N, 2)`` array-like of centres with an ``(N,)`` array-like of radii (``0`` = point obstacle,
as in paper B).

Attraction (paper B, Eqs. 2 and 7-8, attractive term)::

    U_att = 1/2 k_att D_g^2               D_g = |p - goal|                       [Eq. 2]
    F_att = -grad U_att = -k_att (p - goal)                                        [Eqs. 7-8]

``k_att`` is in field units per metre (1/m when the force is read as a distance vector).

Repulsion, per obstacle, summed over obstacles (paper B, Eqs. 3-4 and 7-8, repulsive term)::

    D_o   = |p - c| - r_o                 distance to the obstacle *surface*
    U_rep = 1/2 k_rep (1/D_o - 1/r)^2     while D_o <= r (r: safe distance), else 0
    F_rep = -grad U_rep = k_rep (1/D_o - 1/r) / D_o^2 * (p - c) / |p - c|

Paper B prints Eq. 4 without the square, but its force (Eq. 7) is the gradient of Khatib's
squared form above, not of Eq. 4 as printed (see PAPERS.md). We implement the squared form so that
the force is exactly minus the gradient of the potential everywhere. ``k_rep`` is taken
*positive* (paper B calls it the "negative repulsive gain" and carries the sign in the gain) and
the paper's factor 1/2 in Eq. 7 is absorbed into the gain: for a point obstacle the force above is
paper B's ``-1/2 k_rep' (1/D_o - 1/r) (p - c) / D_o^3`` with ``k_rep' = -2 k_rep``. The force is
continuous at the edge of the safe zone (it vanishes at ``D_o = r``) and exactly zero outside.

Singularities. The distance is clamped to ``MIN_DISTANCE_M`` (1 mm): below it (and inside an
obstacle of positive radius, where ``D_o < 0``) the force magnitude stays at its value at
``MIN_DISTANCE_M`` and the potential continues *linearly* in ``D_o`` with that slope, so the
force is still minus the gradient of the potential and nothing is ever NaN or infinite. At an
obstacle centre itself the direction ``(p - c)/|p - c|`` is undefined; we use the deterministic
direction pointing away from the goal when a goal is given (``(c - goal)/|c - goal|``) and
``+x`` otherwise (or when the goal sits on the centre as well).

Vortex field (local-minimum escape, De Luca & Oriolo 1994). :func:`vortex_force` rotates each
obstacle's repulsive force by 90 degrees. The sense is chosen per obstacle from the side of the
obstacle->goal line the point is on: on the left of it (looking from the obstacle towards the
goal), or exactly on it (``|cross| < CROSS_EPS_M2``), the force is turned clockwise, on the right
counter-clockwise. Behind the obstacle (where a stall can happen) the rotated force therefore
pushes the robot further out to the side of the line it is already on, and in general it makes
the robot circle the obstacle towards the goal, passing it on that side. A vortex field is not a
gradient and has no potential.

Distance vectors (paper A, Eqs. 8-11). Paper A does not steer along a force but along a sum of
*distance vectors*, lengths in metres::

    d_g   = (x_f - x, y_f - y)                      goal distance vector              [Eq. 8]
    U_O   = 1/2 eta (1/rho - 1/rho_0)^2             while rho <= rho_0, else 0         [Eq. 10]
    rho   = |c| - r_o                               c: centre -> point, r_o: radius    [Eq. 11]
    d_rep = sum over obstacles of U_O c/|c|         from each obstacle to the point    [Eq. 11]

Khatib's FIRAS function is used as the *length* of a vector pointing away from the obstacle,
not differentiated into a force; ``eta`` is therefore in m^3. An obstacle acts while
``|c| <= rho_0 + r_o`` (``rho <= rho_0``); ``U_O`` vanishes continuously at ``rho = rho_0`` and
is exactly zero beyond. :func:`goal_distance_vector`, :func:`firas_potential` and
:func:`repulsive_distance_vector` are the pure functions; :class:`FirasObstacleSet` holds the
obstacles for a controller. Singularities as above: ``rho`` is clamped to ``MIN_DISTANCE_M``
(the magnitude saturates there, also inside an obstacle) and the direction at a centre is the
same deterministic fallback, so nothing is ever NaN or infinite.

Moving obstacles. Both obstacle sets convert their obstacles once and move them in place with
``set_centres(xy)`` (new ``(N, 2)`` centres, radii kept), which a controller calls every tick.

Speed. These run at the control rate inside the simulation loop. For few obstacles a plain-Python
loop over floats with :mod:`math` beats numpy (whose per-call overhead is several microseconds
per operation on tiny arrays); from ``VECTORISE_MIN_OBSTACLES`` obstacles on, the sums are
vectorised with numpy. Measured on CPython 3.11 / numpy 2.4 (50 random points in a 3 m x 3 m
arena, safe distance 0.2-0.5 m): 16 obstacles take 4.4 us looped vs 12-25 us vectorised, 64 take
15 vs 27 us, 128 take 30 vs 30 us, 256 take 59 vs 37 us; each numpy call on a tiny array costs
about 1 us, so the crossover lies near 128 obstacles. :class:`ObstacleSet` converts the
obstacles once and is what a controller should hold; the module-level functions convert their
arguments on every call.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MIN_DISTANCE_M",
    "CROSS_EPS_M2",
    "VECTORISE_MIN_OBSTACLES",
    "FieldForce",
    "ObstacleSet",
    "FirasObstacleSet",
    "attractive_potential",
    "attractive_force",
    "repulsive_potential",
    "repulsive_force",
    "vortex_force",
    "total_potential",
    "total_force",
    "goal_distance_vector",
    "firas_potential",
    "repulsive_distance_vector",
]

#: Smallest obstacle-surface distance used in the repulsive terms, in metres. Closer (or inside
#: an obstacle) the force saturates and the potential continues linearly; see the module notes.
MIN_DISTANCE_M: float = 1e-3

#: Below this magnitude of the cross product (obstacle->goal) x (obstacle->point), in m^2, a point
#: counts as lying exactly on the obstacle->goal line and the vortex sends it to the left.
CROSS_EPS_M2: float = 1e-9

#: From this many obstacles on, repulsive sums are vectorised with numpy instead of looped.
VECTORISE_MIN_OBSTACLES: int = 128

_Vec = NDArray[np.float64]


class FieldForce(NamedTuple):
    """Total force at a point and its two parts (field units)."""

    fx: float
    fy: float
    fx_att: float
    fy_att: float
    fx_rep: float
    fy_rep: float


def _check_gain(name: str, value: float) -> None:
    if not value >= 0.0 or not math.isfinite(value):
        raise ValueError(
            f"{name}: expected a finite gain >= 0 (positive gain; the sign is built into the "
            f"field), got {value!r}"
        )


def _check_safe_distance(value: float, name: str = "safe_distance_m") -> None:
    if not value > MIN_DISTANCE_M or not math.isfinite(value):
        raise ValueError(
            f"{name}: expected a finite distance > MIN_DISTANCE_M = {MIN_DISTANCE_M} m, "
            f"got {value!r}"
        )


def _fallback_direction(
    cx: float, cy: float, gx: float, gy: float, has_goal: bool
) -> tuple[float, float]:
    """Unit vector used at an obstacle centre: away from the goal, else +x."""
    if has_goal:
        ex = cx - gx
        ey = cy - gy
        e = math.hypot(ex, ey)
        if e > 0.0:
            return ex / e, ey / e
    return 1.0, 0.0


# --- kernels over Python floats (few obstacles) ---------------------------------------------


def _rep_force_loop(
    x: float,
    y: float,
    cxs: Sequence[float],
    cys: Sequence[float],
    ros: Sequence[float],
    k_rep: float,
    safe: float,
    gx: float,
    gy: float,
    has_goal: bool,
) -> tuple[float, float]:
    fx = 0.0
    fy = 0.0
    inv_safe = 1.0 / safe
    hypot = math.hypot
    for cx, cy, ro in zip(cxs, cys, ros, strict=True):
        dx = x - cx
        dy = y - cy
        d = hypot(dx, dy)
        dist = d - ro
        if dist > safe:
            continue
        if dist < MIN_DISTANCE_M:
            dist = MIN_DISTANCE_M
        inv = 1.0 / dist
        mag = k_rep * (inv - inv_safe) * inv * inv
        if d > 0.0:
            fx += mag * dx / d
            fy += mag * dy / d
        else:
            ux, uy = _fallback_direction(cx, cy, gx, gy, has_goal)
            fx += mag * ux
            fy += mag * uy
    return fx, fy


def _vortex_force_loop(
    x: float,
    y: float,
    cxs: Sequence[float],
    cys: Sequence[float],
    ros: Sequence[float],
    k_rep: float,
    safe: float,
    gx: float,
    gy: float,
) -> tuple[float, float]:
    fx = 0.0
    fy = 0.0
    inv_safe = 1.0 / safe
    hypot = math.hypot
    for cx, cy, ro in zip(cxs, cys, ros, strict=True):
        dx = x - cx
        dy = y - cy
        d = hypot(dx, dy)
        dist = d - ro
        if dist > safe:
            continue
        if dist < MIN_DISTANCE_M:
            dist = MIN_DISTANCE_M
        inv = 1.0 / dist
        mag = k_rep * (inv - inv_safe) * inv * inv
        if d > 0.0:
            ux = dx / d
            uy = dy / d
        else:
            ux, uy = _fallback_direction(cx, cy, gx, gy, True)
        if (gx - cx) * dy - (gy - cy) * dx <= -CROSS_EPS_M2:
            # right of the obstacle->goal line: rotate counter-clockwise
            fx -= mag * uy
            fy += mag * ux
        else:
            # left of it or on it: rotate clockwise
            fx += mag * uy
            fy -= mag * ux
    return fx, fy


def _rep_potential_loop(
    x: float,
    y: float,
    cxs: Sequence[float],
    cys: Sequence[float],
    ros: Sequence[float],
    k_rep: float,
    safe: float,
) -> float:
    u = 0.0
    inv_safe = 1.0 / safe
    inv_min = 1.0 / MIN_DISTANCE_M
    hypot = math.hypot
    for cx, cy, ro in zip(cxs, cys, ros, strict=True):
        dist = hypot(x - cx, y - cy) - ro
        if dist > safe:
            continue
        if dist >= MIN_DISTANCE_M:
            b = 1.0 / dist - inv_safe
            u += 0.5 * k_rep * b * b
        else:
            b = inv_min - inv_safe
            slope = k_rep * b * inv_min * inv_min  # |dU/dD| at MIN_DISTANCE_M
            u += 0.5 * k_rep * b * b + slope * (MIN_DISTANCE_M - dist)
    return u


# --- numpy kernels (many obstacles) -----------------------------------------------------------


def _directions_np(
    dx: _Vec,
    dy: _Vec,
    d: _Vec,
    cx: _Vec,
    cy: _Vec,
    gx: float,
    gy: float,
    has_goal: bool,
) -> tuple[_Vec, _Vec]:
    at_centre = d <= 0.0
    if not at_centre.any():
        return dx / d, dy / d
    d1 = np.where(at_centre, 1.0, d)
    ux = dx / d1
    uy = dy / d1
    for i in np.flatnonzero(at_centre):
        ux[i], uy[i] = _fallback_direction(float(cx[i]), float(cy[i]), gx, gy, has_goal)
    return ux, uy


def _rep_terms_np(
    x: float,
    y: float,
    cx: _Vec,
    cy: _Vec,
    ro: _Vec,
    k_rep: float,
    safe: float,
    gx: float,
    gy: float,
    has_goal: bool,
) -> tuple[_Vec, _Vec, _Vec, _Vec, _Vec] | None:
    """Per-obstacle magnitudes (0 if inactive), unit directions and offsets; None if all idle."""
    dx = x - cx
    dy = y - cy
    d = np.hypot(dx, dy)
    dist = d - ro
    if dist.min() > safe:
        return None
    inv = 1.0 / np.maximum(dist, MIN_DISTANCE_M)
    mag = k_rep * (inv - 1.0 / safe) * inv * inv
    mag *= dist <= safe
    if d.min() > 0.0:
        ux = dx / d
        uy = dy / d
    else:
        ux, uy = _directions_np(dx, dy, d, cx, cy, gx, gy, has_goal)
    return mag, ux, uy, dx, dy


def _rep_force_np(
    x: float,
    y: float,
    cx: _Vec,
    cy: _Vec,
    ro: _Vec,
    k_rep: float,
    safe: float,
    gx: float,
    gy: float,
    has_goal: bool,
) -> tuple[float, float]:
    terms = _rep_terms_np(x, y, cx, cy, ro, k_rep, safe, gx, gy, has_goal)
    if terms is None:
        return 0.0, 0.0
    mag, ux, uy = terms[0], terms[1], terms[2]
    return float(mag @ ux), float(mag @ uy)


def _vortex_force_np(
    x: float,
    y: float,
    cx: _Vec,
    cy: _Vec,
    ro: _Vec,
    k_rep: float,
    safe: float,
    gx: float,
    gy: float,
) -> tuple[float, float]:
    terms = _rep_terms_np(x, y, cx, cy, ro, k_rep, safe, gx, gy, True)
    if terms is None:
        return 0.0, 0.0
    mag, ux, uy, dx, dy = terms
    cross = (gx - cx) * dy - (gy - cy) * dx
    sense = np.where(cross <= -CROSS_EPS_M2, -mag, mag)  # +mag: clockwise, -mag: anti-clockwise
    return float(sense @ uy), float(-(sense @ ux))


def _rep_potential_np(
    x: float,
    y: float,
    cx: _Vec,
    cy: _Vec,
    ro: _Vec,
    k_rep: float,
    safe: float,
) -> float:
    dist = np.hypot(x - cx, y - cy) - ro
    dist = dist[dist <= safe]
    if dist.size == 0:
        return 0.0
    inv_safe = 1.0 / safe
    inv_min = 1.0 / MIN_DISTANCE_M
    clamped = np.maximum(dist, MIN_DISTANCE_M)
    b = 1.0 / clamped - inv_safe
    slope = k_rep * (inv_min - inv_safe) * inv_min * inv_min
    linear = slope * np.maximum(MIN_DISTANCE_M - dist, 0.0)
    return float(np.sum(0.5 * k_rep * b * b + linear))


# --- paper A's FIRAS distance vectors: loop and numpy kernels --------------------------------


def _firas_loop(
    x: float,
    y: float,
    cxs: Sequence[float],
    cys: Sequence[float],
    ros: Sequence[float],
    eta: float,
    rho0: float,
    gx: float,
    gy: float,
    has_goal: bool,
) -> tuple[float, float]:
    dx_sum = 0.0
    dy_sum = 0.0
    inv_rho0 = 1.0 / rho0
    hypot = math.hypot
    for cx, cy, ro in zip(cxs, cys, ros, strict=True):
        dx = x - cx
        dy = y - cy
        c = hypot(dx, dy)
        rho = c - ro
        if rho > rho0:
            continue
        if rho < MIN_DISTANCE_M:
            rho = MIN_DISTANCE_M
        b = 1.0 / rho - inv_rho0
        u = 0.5 * eta * b * b
        if c > 0.0:
            dx_sum += u * dx / c
            dy_sum += u * dy / c
        else:
            ux, uy = _fallback_direction(cx, cy, gx, gy, has_goal)
            dx_sum += u * ux
            dy_sum += u * uy
    return dx_sum, dy_sum


def _firas_potential_loop(
    x: float,
    y: float,
    cxs: Sequence[float],
    cys: Sequence[float],
    ros: Sequence[float],
    eta: float,
    rho0: float,
) -> float:
    total = 0.0
    for cx, cy, ro in zip(cxs, cys, ros, strict=True):
        total += firas_potential(math.hypot(x - cx, y - cy) - ro, eta, rho0)
    return total


def _firas_np(
    x: float,
    y: float,
    cx: _Vec,
    cy: _Vec,
    ro: _Vec,
    eta: float,
    rho0: float,
    gx: float,
    gy: float,
    has_goal: bool,
) -> tuple[float, float]:
    dx = x - cx
    dy = y - cy
    c = np.hypot(dx, dy)
    rho = c - ro
    if rho.min() > rho0:
        return 0.0, 0.0
    b = 1.0 / np.maximum(rho, MIN_DISTANCE_M) - 1.0 / rho0
    u = 0.5 * eta * b * b
    u *= rho <= rho0
    if c.min() > 0.0:
        ux = dx / c
        uy = dy / c
    else:
        ux, uy = _directions_np(dx, dy, c, cx, cy, gx, gy, has_goal)
    return float(u @ ux), float(u @ uy)


def _firas_potential_np(
    x: float, y: float, cx: _Vec, cy: _Vec, ro: _Vec, eta: float, rho0: float
) -> float:
    rho = np.hypot(x - cx, y - cy) - ro
    rho = rho[rho <= rho0]
    if rho.size == 0:
        return 0.0
    b = 1.0 / np.maximum(rho, MIN_DISTANCE_M) - 1.0 / rho0
    return float(np.sum(0.5 * eta * b * b))


# --- public API -------------------------------------------------------------------------------


class _Obstacles:
    """Circular obstacles converted once: centres and radii as numpy arrays and float lists.

    The lists feed the plain-Python loops (few obstacles), the arrays the numpy kernels (many;
    their lists are not kept up to date by :meth:`set_centres`, nothing reads them).
    :meth:`set_centres` moves the obstacles in place (moving obstacles), without reallocating.
    """

    __slots__ = ("n", "_cxs", "_cys", "_ros", "_c", "_cx", "_cy", "_ro")

    def __init__(self, obstacles_xy: ArrayLike, radii_m: ArrayLike | None) -> None:
        centres = np.asarray(obstacles_xy, dtype=np.float64)
        if centres.size == 0:
            centres = np.zeros((0, 2))
        if centres.ndim != 2 or centres.shape[1] != 2:
            raise ValueError(
                f"obstacles: expected an array of shape (N, 2), got shape {centres.shape}"
            )
        n = centres.shape[0]
        if radii_m is None:
            radii = np.zeros(n)
        else:
            radii = np.asarray(radii_m, dtype=np.float64).reshape(-1)
            if radii.shape != (n,):
                raise ValueError(
                    f"radii: expected shape ({n},) to match the obstacles, got {radii.shape}"
                )
        if not (np.all(np.isfinite(centres)) and np.all(np.isfinite(radii))):
            raise ValueError("obstacles: centres and radii must be finite")
        if np.any(radii < 0.0):
            raise ValueError(f"radii: expected values >= 0 m, got {radii.tolist()}")
        self.n: int = n
        self._c = np.array(centres, dtype=np.float64)  # (N, 2), updated in place
        self._cx = self._c[:, 0]  # views of it
        self._cy = self._c[:, 1]
        self._ro = np.ascontiguousarray(radii)
        self._cxs: list[float] = self._cx.tolist()
        self._cys: list[float] = self._cy.tolist()
        self._ros: list[float] = self._ro.tolist()

    @property
    def vectorised(self) -> bool:
        """True when the sums use numpy (``n >= VECTORISE_MIN_OBSTACLES``)."""
        return self.n >= VECTORISE_MIN_OBSTACLES

    @property
    def centres(self) -> _Vec:
        """Current centres, a new ``(N, 2)`` array in metres."""
        return self._c.copy()

    def set_centres(self, obstacles_xy: ArrayLike) -> None:
        """Move the obstacles: new centres, shape ``(N, 2)`` in metres, radii unchanged.

        Meant to be called every control tick for moving obstacles; the arrays and lists are
        updated in place. Raises ``ValueError`` on a wrong shape or non-finite values (and then
        leaves the obstacles where they were).
        """
        centres = np.asarray(obstacles_xy, dtype=np.float64)
        n = self.n
        if centres.shape != (n, 2):
            if n == 0 and centres.size == 0:
                return
            raise ValueError(
                f"obstacles: expected an array of shape ({n}, 2), got shape {centres.shape}"
            )
        if n >= VECTORISE_MIN_OBSTACLES:
            if not np.isfinite(centres).all():
                raise ValueError("obstacles: centres must be finite")
            self._c[:] = centres
            return
        # few obstacles: plain floats (a numpy reduction on a tiny array costs several us)
        rows = centres.tolist()
        isfinite = math.isfinite
        for x, y in rows:
            if not (isfinite(x) and isfinite(y)):
                raise ValueError("obstacles: centres must be finite")
        cxs = self._cxs
        cys = self._cys
        for i, (x, y) in enumerate(rows):
            cxs[i] = x
            cys[i] = y
        self._c[:] = centres

    def move(self, index: int, x_m: float, y_m: float) -> None:
        """Move obstacle ``index`` to ``(x_m, y_m)``: :meth:`set_centres` for one obstacle,
        in about a microsecond. Raises ``ValueError`` on non-finite values (nothing moves)."""
        if not (math.isfinite(x_m) and math.isfinite(y_m)):
            raise ValueError("obstacles: centres must be finite")
        self._cxs[index] = x_m
        self._cys[index] = y_m
        c = self._c
        c[index, 0] = x_m
        c[index, 1] = y_m


class ObstacleSet(_Obstacles):
    """Obstacles converted once, with the repulsive terms of one field (for use at 50 Hz).

    Parameters
    ----------
    obstacles_xy:
        Centres, array-like of shape ``(N, 2)`` in metres (``N`` may be 0).
    radii_m:
        Radii, array-like of shape ``(N,)`` in metres, ``>= 0`` (0: point obstacle); ``None``
        means all points.
    k_rep:
        Repulsive gain (positive), field units times m^3 (the force scales as k_rep / D_o^3).
    safe_distance_m:
        Influence distance ``r`` from the obstacle surface, metres, ``> MIN_DISTANCE_M``.

    :meth:`set_centres` moves the obstacles (moving obstacles), keeping their radii.
    """

    __slots__ = ("k_rep", "safe_distance_m")

    def __init__(
        self,
        obstacles_xy: ArrayLike,
        radii_m: ArrayLike | None,
        k_rep: float,
        safe_distance_m: float,
    ) -> None:
        k_rep = float(k_rep)
        safe_distance_m = float(safe_distance_m)
        _check_gain("k_rep", k_rep)
        _check_safe_distance(safe_distance_m)
        super().__init__(obstacles_xy, radii_m)
        self.k_rep: float = k_rep
        self.safe_distance_m: float = safe_distance_m

    def force(
        self, x: float, y: float, goal_xy: tuple[float, float] | None = None
    ) -> tuple[float, float]:
        """Repulsive force ``(fx, fy)`` at ``(x, y)`` m (Eqs. 7-8, repulsive term, summed).

        ``goal_xy`` only fixes the direction used exactly at an obstacle centre.
        """
        if self.n == 0:
            return 0.0, 0.0
        if goal_xy is None:
            gx = gy = 0.0
            has_goal = False
        else:
            gx = float(goal_xy[0])
            gy = float(goal_xy[1])
            has_goal = True
        if self.n >= VECTORISE_MIN_OBSTACLES:
            return _rep_force_np(
                x,
                y,
                self._cx,
                self._cy,
                self._ro,
                self.k_rep,
                self.safe_distance_m,
                gx,
                gy,
                has_goal,
            )
        return _rep_force_loop(
            x,
            y,
            self._cxs,
            self._cys,
            self._ros,
            self.k_rep,
            self.safe_distance_m,
            gx,
            gy,
            has_goal,
        )

    def vortex(self, x: float, y: float, goal_xy: tuple[float, float]) -> tuple[float, float]:
        """Vortex force ``(fx, fy)``: each repulsive force turned 90 degrees (module notes)."""
        if self.n == 0:
            return 0.0, 0.0
        gx = float(goal_xy[0])
        gy = float(goal_xy[1])
        if self.n >= VECTORISE_MIN_OBSTACLES:
            return _vortex_force_np(
                x, y, self._cx, self._cy, self._ro, self.k_rep, self.safe_distance_m, gx, gy
            )
        return _vortex_force_loop(
            x, y, self._cxs, self._cys, self._ros, self.k_rep, self.safe_distance_m, gx, gy
        )

    def potential(self, x: float, y: float) -> float:
        """Repulsive potential ``U_rep`` at ``(x, y)`` m (squared Eq. 4, summed)."""
        if self.n == 0:
            return 0.0
        if self.n >= VECTORISE_MIN_OBSTACLES:
            return _rep_potential_np(
                x, y, self._cx, self._cy, self._ro, self.k_rep, self.safe_distance_m
            )
        return _rep_potential_loop(
            x, y, self._cxs, self._cys, self._ros, self.k_rep, self.safe_distance_m
        )


class FirasObstacleSet(_Obstacles):
    """Circular obstacles with paper A's FIRAS distance vector (Eqs. 10-11), for use at 50 Hz.

    Parameters
    ----------
    obstacles_xy:
        Centres, array-like of shape ``(N, 2)`` in metres (``N`` may be 0).
    radii_m:
        Radii ``r_o``, array-like of shape ``(N,)`` in metres, ``>= 0``; ``None``: all points.
    eta:
        FIRAS gain, m^3 (``U_O`` is a length: ``1/2 eta (1/rho - 1/rho_0)^2``), ``>= 0``.
    influence_m:
        ``rho_0``, the limit of an obstacle's influence measured from its surface, metres,
        ``> MIN_DISTANCE_M``.

    :meth:`set_centres` moves the obstacles (moving obstacles), keeping their radii.
    """

    __slots__ = ("eta", "influence_m")

    def __init__(
        self,
        obstacles_xy: ArrayLike,
        radii_m: ArrayLike | None,
        eta: float,
        influence_m: float,
    ) -> None:
        eta = float(eta)
        influence_m = float(influence_m)
        _check_gain("eta", eta)
        _check_safe_distance(influence_m, "influence_m")
        super().__init__(obstacles_xy, radii_m)
        self.eta: float = eta
        self.influence_m: float = influence_m

    def distance_vector(
        self, x: float, y: float, goal_xy: tuple[float, float] | None = None
    ) -> tuple[float, float]:
        """``d_rep`` at ``(x, y)`` m: the sum of ``U_O`` along obstacle -> point (Eq. 11).

        ``goal_xy`` only fixes the direction used exactly at an obstacle centre.
        """
        if self.n == 0:
            return 0.0, 0.0
        if goal_xy is None:
            gx = gy = 0.0
            has_goal = False
        else:
            gx = float(goal_xy[0])
            gy = float(goal_xy[1])
            has_goal = True
        if self.n >= VECTORISE_MIN_OBSTACLES:
            return _firas_np(
                x, y, self._cx, self._cy, self._ro, self.eta, self.influence_m, gx, gy, has_goal
            )
        return _firas_loop(
            x, y, self._cxs, self._cys, self._ros, self.eta, self.influence_m, gx, gy, has_goal
        )

    def potential(self, x: float, y: float) -> float:
        """Sum of the obstacles' FIRAS potentials ``U_O`` at ``(x, y)`` m (Eq. 10), metres."""
        if self.n == 0:
            return 0.0
        if self.n >= VECTORISE_MIN_OBSTACLES:
            return _firas_potential_np(
                x, y, self._cx, self._cy, self._ro, self.eta, self.influence_m
            )
        return _firas_potential_loop(
            x, y, self._cxs, self._cys, self._ros, self.eta, self.influence_m
        )


def attractive_potential(x: float, y: float, gx: float, gy: float, k_att: float) -> float:
    """Attractive potential ``U_att = 1/2 k_att D_g^2`` (paper B, Eq. 2), position in metres."""
    dx = x - gx
    dy = y - gy
    return 0.5 * k_att * (dx * dx + dy * dy)


def attractive_force(x: float, y: float, gx: float, gy: float, k_att: float) -> tuple[float, float]:
    """Attractive force ``-k_att (p - goal)`` (paper B, Eqs. 7-8, first term); zero at the goal."""
    return -k_att * (x - gx), -k_att * (y - gy)


def repulsive_potential(
    x: float,
    y: float,
    obstacles: ArrayLike,
    radii: ArrayLike | None,
    k_rep: float,
    safe_distance_m: float,
) -> float:
    """Repulsive potential ``sum 1/2 k_rep (1/D_o - 1/r)^2`` over obstacles with ``D_o <= r``.

    Paper B's Eq. 4 with Khatib's square (module notes); ``D_o = |p - c| - r_o`` in metres is
    clamped at ``MIN_DISTANCE_M`` below which the potential grows linearly. ``obstacles`` is
    ``(N, 2)`` centres, ``radii`` ``(N,)`` (``None``: points), ``r = safe_distance_m``.
    """
    return ObstacleSet(obstacles, radii, k_rep, safe_distance_m).potential(float(x), float(y))


def repulsive_force(
    x: float,
    y: float,
    obstacles: ArrayLike,
    radii: ArrayLike | None,
    k_rep: float,
    safe_distance_m: float,
    goal: tuple[float, float] | None = None,
) -> tuple[float, float]:
    """Repulsive force ``-grad U_rep`` (paper B, Eqs. 7-8, second term), summed over obstacles.

    Each term is ``k_rep (1/D_o - 1/r) / D_o^2`` along ``(p - c)/|p - c|`` (away from the
    obstacle) while ``D_o <= r``, exactly zero beyond. ``goal`` only fixes the direction used
    exactly at an obstacle centre (away from the goal; ``+x`` without a goal).
    """
    return ObstacleSet(obstacles, radii, k_rep, safe_distance_m).force(float(x), float(y), goal)


def vortex_force(
    x: float,
    y: float,
    obstacles: ArrayLike,
    radii: ArrayLike | None,
    k_rep: float,
    safe_distance_m: float,
    goal: tuple[float, float],
) -> tuple[float, float]:
    """Repulsive forces each turned by 90 degrees towards the goal-side circulation (escape).

    Same magnitude per obstacle as :func:`repulsive_force`; the sense of the rotation is fixed
    per obstacle by the side of the obstacle->goal line the point is on (module notes).
    """
    return ObstacleSet(obstacles, radii, k_rep, safe_distance_m).vortex(float(x), float(y), goal)


def total_potential(
    x: float,
    y: float,
    goal: tuple[float, float],
    obstacles: ArrayLike,
    radii: ArrayLike | None,
    k_att: float,
    k_rep: float,
    safe_distance_m: float,
) -> float:
    """Total potential ``U = U_att + U_rep`` (paper B, Eq. 1)."""
    gx = float(goal[0])
    gy = float(goal[1])
    u_rep = ObstacleSet(obstacles, radii, k_rep, safe_distance_m).potential(float(x), float(y))
    return attractive_potential(x, y, gx, gy, k_att) + u_rep


def total_force(
    x: float,
    y: float,
    goal: tuple[float, float],
    obstacles: ArrayLike,
    radii: ArrayLike | None,
    k_att: float,
    k_rep: float,
    safe_distance_m: float,
) -> FieldForce:
    """Total force ``F = F_att + F_rep = -grad U`` (paper B, Eqs. 7-8) and its two parts."""
    _check_gain("k_att", float(k_att))
    gx = float(goal[0])
    gy = float(goal[1])
    fxa, fya = attractive_force(float(x), float(y), gx, gy, float(k_att))
    fxr, fyr = ObstacleSet(obstacles, radii, k_rep, safe_distance_m).force(
        float(x), float(y), (gx, gy)
    )
    return FieldForce(fxa + fxr, fya + fyr, fxa, fya, fxr, fyr)


def goal_distance_vector(px: float, py: float, gx: float, gy: float) -> tuple[float, float]:
    """Paper A's goal distance vector ``d_g = (x_f - x, y_f - y)`` from ``(px, py)`` (Eq. 8)."""
    return gx - px, gy - py


def firas_potential(rho: float, eta: float, rho0: float) -> float:
    """Khatib's FIRAS function ``U_O = 1/2 eta (1/rho - 1/rho_0)^2`` for ``rho <= rho_0``, else 0.

    Paper A, Eq. 10: ``rho`` is the shortest distance to the obstacle (metres), ``rho_0`` the
    limit of its influence, ``eta`` the gain (m^3, so that ``U_O`` is a length). ``rho`` is
    clamped to ``MIN_DISTANCE_M`` (also inside an obstacle, ``rho < 0``), so the value is always
    finite; it is exactly 0 from ``rho_0`` on and continuous there.
    """
    rho = float(rho)
    rho0 = float(rho0)
    if not rho <= rho0:  # also NaN
        return 0.0
    if rho < MIN_DISTANCE_M:
        rho = MIN_DISTANCE_M
    b = 1.0 / rho - 1.0 / rho0
    return 0.5 * float(eta) * b * b


def repulsive_distance_vector(
    px: float,
    py: float,
    obstacles: ArrayLike,
    radii: ArrayLike | None,
    eta: float,
    influence_m: float,
    goal: tuple[float, float] | None = None,
) -> tuple[float, float]:
    """Paper A's ``d_rep`` at ``(px, py)``: summed FIRAS distance vectors of circular obstacles.

    Per obstacle (Eq. 11): ``c`` is the centre vector, ``rho = |c| - r_o``; while
    ``|c| <= rho_0 + r_o`` the term points from the centre to the point with magnitude
    ``U_O(rho)`` (:func:`firas_potential`), beyond it is exactly zero. ``obstacles`` is ``(N, 2)``
    centres, ``radii`` ``(N,)`` (``None``: points), ``influence_m`` is ``rho_0``. ``goal`` only
    fixes the direction used exactly at a centre (away from the goal; ``+x`` without a goal).
    """
    field = FirasObstacleSet(obstacles, radii, eta, influence_m)
    return field.distance_vector(float(px), float(py), goal)
