# cython: annotation_typing=False, allow_none_for_extension_args=False
"""Potential fields: paper B's attraction, Khatib repulsion and vortex, paper A's FIRAS vectors.

One loop over obstacles (:func:`obstacle_sum`) serves every repulsive law; the derivations,
units and singularity handling are in ``docs/laws.md``. Obstacles are circles given as three
equal-length buffers of floats (``array('d')`` or numpy): centres ``xs``, ``ys`` and radii
``rs`` (metres). :class:`ObstacleArrays` holds them for a controller and follows the map of an
:class:`~apf_mj.control.interface.Observation`. Compiled by Cython where the extension is built (the
same text runs interpreted otherwise; types in ``fields.pxd``).
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Sequence

import cython
from cython.cimports.libc.math import cos, fabs, hypot, isfinite, sin

__all__ = [
    "MIN_DISTANCE_M", "CROSS_EPS_M2", "KHATIB", "FIRAS", "ObstacleArrays", "obstacle_sum",
    "shape_surface", "rectangle_surface", "attractive_force", "attractive_potential",
    "repulsive_force", "repulsive_potential", "vortex_force", "firas_potential",
    "repulsive_distance_vector", "khatib_distance",
    "is_finite", "check_gain", "check_positive", "check_distance"
]

#: Smallest obstacle-surface distance used in the repulsive terms, in metres. Closer (or inside
#: an obstacle) the magnitude saturates and paper B's potential continues linearly.
MIN_DISTANCE_M: float = 1e-3

#: Below this magnitude of the cross product (obstacle->goal) x (obstacle->point), in m^2, a
#: point counts as lying on the obstacle->goal line and the vortex sends it to the left.
CROSS_EPS_M2: float = 1e-9

#: :func:`obstacle_sum` laws: paper B's force ``k (1/D - 1/r) / D^2`` (gradient of Khatib's
#: squared potential) and paper A's FIRAS length ``1/2 eta (1/rho - 1/rho_0)^2``.
KHATIB: int = 0
FIRAS: int = 1


def is_finite(x: float) -> bool:
    """True for a finite number (neither NaN nor infinite)."""
    return isfinite(x)


def check_positive(name: str, value: float) -> float:
    """``value`` as a float if it is finite and > 0, else ``ValueError`` naming ``name``."""
    value = float(value)
    if not (value > 0.0 and value < float("inf")):
        raise ValueError(f"{name}: expected a finite value > 0, got {value!r}")
    return value


def check_gain(name: str, value: float) -> float:
    """``value`` as a float if it is a finite gain >= 0, else ``ValueError`` naming ``name``."""
    value = float(value)
    if not (value >= 0.0 and value < float("inf")):
        raise ValueError(f"{name}: expected a finite gain >= 0, got {value!r}")
    return value


def check_distance(name: str, value: float) -> float:
    """``value`` as a float if it is a finite distance > :data:`MIN_DISTANCE_M`."""
    value = float(value)
    if not (value > MIN_DISTANCE_M and value < float("inf")):
        raise ValueError(
            f"{name}: expected a finite distance > MIN_DISTANCE_M = {MIN_DISTANCE_M} m, "
            f"got {value!r}")
    return value


class ObstacleArrays:
    """Obstacles as float buffers (metres), rebuilt only when the map changes: centres ``xs``,
    ``ys``, circle radii ``rs``, and for boxes their half sizes ``hxs``, ``hys`` and the cosine and
    sine of their yaw (``hxs[i] < 0`` marks a circle).

    :meth:`follow` takes an observation's ``obstacles`` (a tuple of
    :class:`~apf_mj.control.interface.MapObstacle`): the same tuple object as last time costs
    nothing; one in which a few obstacles moved rewrites those; another refills the buffers.
    ``ObstacleArrays(centres, radii)`` takes ``(N, 2)`` centres and ``(N,)`` radii of circles
    instead; :meth:`move` moves one obstacle.
    """

    def __init__(self, obstacles: Sequence = (), radii: Sequence | None = None) -> None:
        self._seen = None
        if radii is None:
            self.follow(tuple(obstacles))
        else:
            n = len(radii)
            self._fill([float(p[0]) for p in obstacles], [float(p[1]) for p in obstacles],
                       [float(r) for r in radii], [-1.0] * n, [0.0] * n, [0.0] * n)

    def _fill(self, xs: list, ys: list, rs: list, hxs: list, hys: list, yaws: list) -> None:
        for v in (*xs, *ys, *rs, *hxs, *hys, *yaws):
            if not is_finite(v):
                raise ValueError(f"obstacles: centres and sizes must be finite, got {v!r}")
        self.xs = array("d", xs)
        self.ys = array("d", ys)
        self.rs = array("d", rs)
        self.hxs = array("d", hxs)
        self.hys = array("d", hys)
        self.cos_yaw = array("d", [math.cos(a) for a in yaws])
        self.sin_yaw = array("d", [math.sin(a) for a in yaws])
        self._xs = self.xs
        self._ys = self.ys
        self._rs = self.rs
        self._hxs = self.hxs
        self._hys = self.hys
        self._cs = self.cos_yaw
        self._ss = self.sin_yaw
        self._near = array("q", [0] * len(xs))
        self._mobile = array("b", [0] * len(xs))
        self._near_reach = -1.0  # no candidates yet

    def follow(self, obstacles: Sequence) -> None:
        """Take the map ``obstacles`` (:class:`~apf_mj.control.interface.MapObstacle`)."""
        seen = self._seen
        if obstacles is seen:
            return
        if seen is not None and len(obstacles) == len(seen):
            # the same map but for a few moved obstacles: only those are written
            for i in range(len(obstacles)):
                o = obstacles[i]
                if o is not seen[i]:
                    x, y, r = o.x_m, o.y_m, o.radius_m
                    if not (is_finite(x) and is_finite(y) and is_finite(r)):
                        raise ValueError(f"obstacles: centres and sizes must be finite, got "
                                         f"{(x, y, r)!r}")
                    self._xs[i] = x
                    self._ys[i] = y
                    self._rs[i] = r
                    if o.shape == "box" or self._hxs[i] >= 0.0:
                        self._set_box(i, o)
                    if not self._mobile[i]:  # an obstacle that moves is always a candidate
                        self._mobile[i] = 1
                        self._near_reach = -1.0
            self._seen = obstacles
            return
        self._seen = obstacles
        box = [o.shape == "box" for o in obstacles]
        self._fill([o.x_m for o in obstacles], [o.y_m for o in obstacles],
                   [0.0 if b else o.radius_m for o, b in zip(obstacles, box, strict=True)],
                   [o.half_x_m if b else -1.0 for o, b in zip(obstacles, box, strict=True)],
                   [o.half_y_m for o in obstacles], [o.yaw_rad for o in obstacles])

    def _set_box(self, i: int, o) -> None:
        box = o.shape == "box"
        self._hxs[i] = o.half_x_m if box else -1.0
        self._hys[i] = o.half_y_m
        self._cs[i] = math.cos(o.yaw_rad)
        self._ss[i] = math.sin(o.yaw_rad)
        if box:
            self._rs[i] = 0.0

    def move(self, index: int, x_m: float, y_m: float) -> None:
        """Obstacle ``index`` is now centred at ``(x_m, y_m)``."""
        self._xs[index] = x_m
        self._ys[index] = y_m
        if not self._mobile[index]:  # an obstacle that moves is always a candidate
            self._mobile[index] = 1
            self._near_reach = -1.0

    def __len__(self) -> int:
        return len(self.xs)


def shape_surface(cx: float, cy: float, r: float, hx: float, hy: float, c: float, s: float,
                  x: float, y: float) -> tuple[float, float, float, float, float]:
    """``(distance, ux, uy, rx, ry)`` of a circle (centre, radius ``r``, ``hx < 0``) or a box
    (centre, half sizes ``hx``, ``hy``, yaw cosine ``c`` and sine ``s``) seen from ``(x, y)``:
    the signed distance to its surface (negative inside), the unit vector from the surface to
    the point (0 at a circle's centre) and the reference point the vortex turns about (a
    circle's centre, a box's nearest boundary point)."""
    dx = x - cx
    dy = y - cy
    if hx < 0.0:  # a circle
        d = hypot(dx, dy)
        if d > 0.0:
            return d - r, dx / d, dy / d, cx, cy
        return d - r, 0.0, 0.0, cx, cy
    lx = c * dx + s * dy  # the point in the box's frame
    ly = -s * dx + c * dy
    qx = min(hx, max(-hx, lx))
    qy = min(hy, max(-hy, ly))
    if qx != lx or qy != ly:  # outside: the nearest boundary point
        nx = lx - qx
        ny = ly - qy
        d = hypot(nx, ny)
        nx /= d
        ny /= d
    elif hx - fabs(lx) <= hy - fabs(ly):  # inside (or on it): the nearest face
        qx = hx if lx >= 0.0 else -hx
        d = -(hx - fabs(lx))
        nx = 1.0 if lx >= 0.0 else -1.0
        ny = 0.0
    else:
        qy = hy if ly >= 0.0 else -hy
        d = -(hy - fabs(ly))
        nx = 0.0
        ny = 1.0 if ly >= 0.0 else -1.0
    return d, c * nx - s * ny, s * nx + c * ny, cx + c * qx - s * qy, cy + s * qx + c * qy


def surface(m: ObstacleArrays, i: int, x: float, y: float
            ) -> tuple[float, float, float, float, float]:
    """:func:`shape_surface` of obstacle ``i`` of ``m``."""
    return shape_surface(m._xs[i], m._ys[i], m._rs[i], m._hxs[i], m._hys[i], m._cs[i],
                         m._ss[i], x, y)


def rectangle_surface(m: ObstacleArrays, i: int, x: float, y: float, c: float, s: float,
                      hl: float, hw: float) -> tuple[float, float, float]:
    """``(distance, ux, uy)`` between obstacle ``i`` of ``m`` and a rectangle centred at
    ``(x, y)``, of half sizes ``hl`` (along its heading, cosine ``c`` and sine ``s``) and
    ``hw``: the signed gap between their outlines (a circle's: its centre's distance from the
    rectangle less its radius; a box's: the least of the eight corner-to-outline distances,
    exact for two convex outlines apart) and the unit vector, from the obstacle towards the
    rectangle, along which the gap grows fastest. Two boxes that cross with no corner inside
    the other read minus their least overlap along the four axes (separating axes)."""
    if m._hxs[i] < 0.0:  # a circle: its centre seen from the rectangle
        d, ux, uy, _, _ = shape_surface(x, y, 0.0, hl, hw, c, s, m._xs[i], m._ys[i])
        return d - m._rs[i], -ux, -uy
    best = math.inf
    bx = 0.0
    by = 0.0
    for k in range(4):
        sx = 1.0 if k & 1 else -1.0
        sy = 1.0 if k & 2 else -1.0
        # a corner of the rectangle against the box
        px = x + c * sx * hl - s * sy * hw
        py = y + s * sx * hl + c * sy * hw
        d, ux, uy, _, _ = surface(m, i, px, py)
        if d < best:
            best, bx, by = d, ux, uy
        # a corner of the box against the rectangle
        px = m._xs[i] + m._cs[i] * sx * m._hxs[i] - m._ss[i] * sy * m._hys[i]
        py = m._ys[i] + m._ss[i] * sx * m._hxs[i] + m._cs[i] * sy * m._hys[i]
        d, ux, uy, _, _ = shape_surface(x, y, 0.0, hl, hw, c, s, px, py)
        if d < best:
            best, bx, by = d, -ux, -uy
    if best > 0.0:  # no corner inside the other: apart, unless they cross (separating axes)
        depth = math.inf
        dx = dy = 0.0
        for k in range(4):
            if k == 0:  # the rectangle's axes, then the box's
                ax, ay = c, s
            elif k == 1:
                ax, ay = -s, c
            elif k == 2:
                ax, ay = m._cs[i], m._ss[i]
            else:
                ax, ay = -m._ss[i], m._cs[i]
            gap = (x - m._xs[i]) * ax + (y - m._ys[i]) * ay
            overlap = (hl * fabs(c * ax + s * ay) + hw * fabs(-s * ax + c * ay)
                       + m._hxs[i] * fabs(m._cs[i] * ax + m._ss[i] * ay)
                       + m._hys[i] * fabs(-m._ss[i] * ax + m._cs[i] * ay) - fabs(gap))
            if overlap <= 0.0:
                return best, bx, by  # a separating axis
            if overlap < depth:
                depth = overlap
                dx = ax if gap >= 0.0 else -ax
                dy = ay if gap >= 0.0 else -ay
        return -depth, dx, dy
    return best, bx, by


#: From this many obstacles on, the sums visit only candidates: the obstacles within their reach
#: (plus :data:`NEAR_SLACK_M`) of the point where the candidates were last listed, and every
#: obstacle that moves; the list is redone once the point has moved ``NEAR_SLACK_M``.
NEAR_FROM: int = 32
NEAR_SLACK_M: float = 0.5


@cython.boundscheck(False)
@cython.wraparound(False)
def near(m: ObstacleArrays, x: float, y: float, reach_m: float) -> int:
    """The number of candidates for a sum within ``reach_m`` of ``(x, y)``, listed at the start
    of ``m._near`` (see :data:`NEAR_FROM`)."""
    if reach_m == m._near_reach and hypot(x - m._near_x, y - m._near_y) <= NEAR_SLACK_M:
        return m._near_n
    k = 0
    for i in range(len(m._xs)):
        if m._mobile[i] or surface(m, i, x, y)[0] <= reach_m + NEAR_SLACK_M:
            m._near[k] = i
            k += 1
    m._near_n = k
    m._near_x = x
    m._near_y = y
    m._near_reach = reach_m
    return k


@cython.boundscheck(False)
@cython.wraparound(False)
def obstacle_sum(
    x: float, y: float, m: ObstacleArrays, law: int, gain: float, reach_m: float, gx: float,
    gy: float, has_goal: bool, vortex: bool, shrink_m: float = 0.0,
    half_length_m: float = 0.0, half_width_m: float = 0.0, heading_rad: float = 0.0,
) -> tuple[float, float, float]:
    """Sum over the obstacles of ``m`` within ``reach_m`` of their surface:
    ``(sx, sy, potential)``.

    ``shrink_m`` is subtracted from every surface distance: the distance from a circle of that
    radius round ``(x, y)`` (a footprint) instead of from the point. With ``half_length_m`` >
    0 the distances are from a rectangle round ``(x, y)`` instead (:func:`rectangle_surface`:
    half sizes ``half_length_m`` along ``heading_rad`` and ``half_width_m`` across), then
    less ``shrink_m``.

    Each term has the law's magnitude (:data:`KHATIB` or :data:`FIRAS`) along the unit vector
    from the obstacle's surface to ``(x, y)``, turned by 90 degrees with ``vortex`` (clockwise
    left of the line from the obstacle's reference point to the goal or on it,
    counter-clockwise right of it). At a circle's centre the direction is away from the goal
    (``+x`` without one). The potential is paper B's squared Eq. 4 (continued linearly below
    :data:`MIN_DISTANCE_M`) or the FIRAS length.
    """
    sx = 0.0
    sy = 0.0
    pot = 0.0
    inv_reach = 1.0 / reach_m
    inv_min = 1.0 / MIN_DISTANCE_M
    n = len(m._xs)
    use_near = n >= NEAR_FROM
    rect = half_length_m > 0.0
    ch = cos(heading_rad)
    sh = sin(heading_rad)
    if use_near:
        n = near(m, x, y, reach_m + shrink_m + (hypot(half_length_m, half_width_m) if rect
                                                else 0.0))
    for k in range(n):
        i = m._near[k] if use_near else k
        if rect:
            dist, ux, uy = rectangle_surface(m, i, x, y, ch, sh, half_length_m, half_width_m)
            cx = m._xs[i]
            cy = m._ys[i]
            if vortex:  # the reference point the vortex turns about
                _, _, _, cx, cy = surface(m, i, x, y)
        else:
            dist, ux, uy, cx, cy = surface(m, i, x, y)
        dist -= shrink_m
        if dist > reach_m:
            continue
        if law == KHATIB:
            if dist >= MIN_DISTANCE_M:
                b = 1.0 / dist - inv_reach
                mag = gain * b / (dist * dist)
                pot += 0.5 * gain * b * b
            else:
                b = inv_min - inv_reach
                mag = gain * b * inv_min * inv_min
                pot += 0.5 * gain * b * b + mag * (MIN_DISTANCE_M - dist)
        else:
            b = (1.0 / dist if dist >= MIN_DISTANCE_M else inv_min) - inv_reach
            mag = 0.5 * gain * b * b
            pot += mag
        if ux == 0.0 and uy == 0.0:  # at a circle's centre
            ux = 1.0
            if has_goal:
                e = hypot(cx - gx, cy - gy)
                if e > 0.0:
                    ux = (cx - gx) / e
                    uy = (cy - gy) / e
        if not vortex:
            sx += mag * ux
            sy += mag * uy
        elif (gx - cx) * (y - cy) - (gy - cy) * (x - cx) <= -CROSS_EPS_M2:
            sx -= mag * uy  # right of the obstacle->goal line: counter-clockwise
            sy += mag * ux
        else:
            sx += mag * uy  # left of it or on it: clockwise
            sy -= mag * ux
    return sx, sy, pot


def _arrays(obstacles, radii) -> ObstacleArrays:
    """Centres ``(N, 2)`` and radii ``(N,)`` (None: points) as :class:`ObstacleArrays`."""
    pts = []
    for p in obstacles:
        if len(p) != 2:
            raise ValueError(f"obstacles: expected centres (x_m, y_m), got {p!r}")
        pts.append((float(p[0]), float(p[1])))
    rs = [0.0] * len(pts) if radii is None else [float(r) for r in radii]
    if len(rs) != len(pts):
        raise ValueError(f"radii: expected {len(pts)} values to match the obstacles, got {len(rs)}")
    if any(r < 0.0 for r in rs):
        raise ValueError(f"radii: expected values >= 0 m, got {rs}")
    return ObstacleArrays(pts, rs)


def _goal(goal) -> tuple[float, float, bool]:
    return (0.0, 0.0, False) if goal is None else (float(goal[0]), float(goal[1]), True)


def attractive_potential(x: float, y: float, gx: float, gy: float, k_att: float) -> float:
    """``U_att = 1/2 k_att D_g^2`` (paper B, Eq. 2)."""
    return 0.5 * k_att * ((x - gx) ** 2 + (y - gy) ** 2)


def attractive_force(x: float, y: float, gx: float, gy: float, k_att: float) -> tuple[float, float]:
    """``F_att = -k_att (p - goal)`` (paper B, Eqs. 7-8, first term)."""
    return -k_att * (x - gx), -k_att * (y - gy)


def repulsive_force(x: float, y: float, obstacles, radii, k_rep: float, safe_distance_m: float,
                    goal=None) -> tuple[float, float]:
    """Paper B's repulsive force ``-grad U_rep`` summed over circular obstacles (Eqs. 7-8)."""
    m = _arrays(obstacles, radii)
    gx, gy, has_goal = _goal(goal)
    fx, fy, _ = obstacle_sum(x, y, m, KHATIB, check_gain("k_rep", k_rep),
                             check_distance("safe_distance_m", safe_distance_m), gx, gy,
                             has_goal, False)
    return fx, fy


def repulsive_potential(x: float, y: float, obstacles, radii, k_rep: float,
                        safe_distance_m: float) -> float:
    """Paper B's repulsive potential (Eq. 4 with Khatib's square), summed over obstacles."""
    m = _arrays(obstacles, radii)
    return obstacle_sum(x, y, m, KHATIB, check_gain("k_rep", k_rep),
                        check_distance("safe_distance_m", safe_distance_m), 0.0, 0.0, False,
                        False)[2]


def vortex_force(x: float, y: float, obstacles, radii, k_rep: float, safe_distance_m: float,
                 goal) -> tuple[float, float]:
    """Each obstacle's repulsive force turned by 90 degrees towards the goal side (escape)."""
    m = _arrays(obstacles, radii)
    gx, gy, _ = _goal(goal)
    fx, fy, _ = obstacle_sum(x, y, m, KHATIB, check_gain("k_rep", k_rep),
                             check_distance("safe_distance_m", safe_distance_m), gx, gy, True,
                             True)
    return fx, fy


def khatib_distance(potential: float, gain: float, reach_m: float) -> float:
    """The surface distance at which a single obstacle has Khatib's potential ``potential``
    (the inverse of ``1/2 gain (1/D - 1/reach)^2``): of a sum over obstacles, never more than
    the nearest's distance; ``reach_m`` for 0."""
    if not potential > 0.0:
        return reach_m
    return 1.0 / (math.sqrt(2.0 * potential / gain) + 1.0 / reach_m)


def firas_potential(rho: float, eta: float, rho0: float) -> float:
    """Khatib's FIRAS function ``1/2 eta (1/rho - 1/rho_0)^2`` for ``rho <= rho_0``, else 0
    (paper A, Eq. 10); ``rho`` clamped to :data:`MIN_DISTANCE_M`."""
    if not rho <= rho0:  # beyond the influence, or NaN
        return 0.0
    # one obstacle of radius -rho seen from its centre: its surface distance is rho
    return obstacle_sum(0.0, 0.0, ObstacleArrays([(0.0, 0.0)], [-float(rho)]), FIRAS,
                        float(eta), float(rho0), 0.0, 0.0, False, False)[2]


def repulsive_distance_vector(px: float, py: float, obstacles, radii, eta: float,
                              influence_m: float, goal=None) -> tuple[float, float]:
    """Paper A's ``d_rep`` at ``(px, py)``: FIRAS distance vectors summed (Eq. 11)."""
    m = _arrays(obstacles, radii)
    gx, gy, has_goal = _goal(goal)
    sx, sy, _ = obstacle_sum(px, py, m, FIRAS, check_gain("eta", eta),
                             check_distance("influence_m", influence_m), gx, gy, has_goal, False)
    return sx, sy
