"""Closed-form checks of the potential fields (paper B, Eqs. 1-8; paper A, Eqs. 8-11).

Every repulsive law goes through one loop, :func:`apf_mj.control.fields.obstacle_sum`, compiled by
Cython where the extension is built: the checks here hold for either build, so they compare
with tolerances, never floating-point bits of transcendental results.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from apf_mj.control import fields
from apf_mj.control.fields import (
    CROSS_EPS_M2,
    FIRAS,
    KHATIB,
    MIN_DISTANCE_M,
    ObstacleArrays,
    attractive_force,
    attractive_potential,
    check_distance,
    check_gain,
    firas_potential,
    obstacle_sum,
    repulsive_distance_vector,
    repulsive_force,
    repulsive_potential,
    vortex_force,
)
from apf_mj.control.interface import MapObstacle

K_ATT = 1.0
K_REP = 0.05
SAFE = 0.2
GOAL = (1.5, 0.0)
ETA = 250.0  # paper A's FIRAS gain (scenario default), m^3
RHO0 = 3.0  # paper A's influence limit, m

OBSTACLES = np.array([[0.5, 0.0], [0.9, 0.25], [0.3, -0.3]])
RADII = np.array([0.0, 0.08, 0.15])

H = 1e-6  # finite-difference step, m


def _magnitude(dist: float, k_rep: float = K_REP, safe: float = SAFE) -> float:
    """|F_rep| of one obstacle at surface distance ``dist`` (closed form)."""
    return k_rep * (1.0 / dist - 1.0 / safe) / dist**2


def _firas(rho: float, eta: float = ETA, rho0: float = RHO0) -> float:
    """Eq. 10 written out."""
    return 0.5 * eta * (1.0 / rho - 1.0 / rho0) ** 2 if rho <= rho0 else 0.0


def _grad(fun, x: float, y: float) -> tuple[float, float]:
    gx = (fun(x + H, y) - fun(x - H, y)) / (2 * H)
    gy = (fun(x, y + H) - fun(x, y - H)) / (2 * H)
    return gx, gy


def _random_points(rng: np.random.Generator, n: int) -> np.ndarray:
    """Points spread over the obstacles' neighbourhood, away from the kinks of the field.

    The potential is C^1 everywhere but its second derivative jumps at ``D_o = r`` and at
    ``D_o = MIN_DISTANCE_M``, and the direction is undefined at a centre; central differences
    straddling those would measure the jump, not the gradient.
    """
    pts = []
    while len(pts) < n:
        p = rng.uniform([-0.2, -0.6], [1.3, 0.6])
        d = np.hypot(*(p - OBSTACLES).T)
        dist = d - RADII
        if np.any(np.abs(dist - SAFE) < 1e-4) or np.any(np.abs(dist - MIN_DISTANCE_M) < 1e-4):
            continue
        if np.any(d < 1e-4):
            continue
        pts.append(p)
    # also points close to every obstacle surface, where the field is steep
    for (cx, cy), ro in zip(OBSTACLES, RADII, strict=True):
        for dist in (0.003, 0.01, 0.05, 0.12, 0.19):
            a = rng.uniform(-math.pi, math.pi)
            pts.append(np.array([cx + (ro + dist) * math.cos(a), cy + (ro + dist) * math.sin(a)]))
    return np.array(pts)


# --- attraction -------------------------------------------------------------------------------


def test_attraction_is_zero_at_goal() -> None:
    assert attractive_force(1.5, -0.25, 1.5, -0.25, 3.0) == (0.0, 0.0)
    assert attractive_potential(1.5, -0.25, 1.5, -0.25, 3.0) == 0.0


@pytest.mark.parametrize(
    ("x", "y", "k_att"), [(0.0, 0.0, 1.0), (2.0, -1.0, 0.5), (-3.5, 4.25, 2.0), (1.5, 1.0, 1.0)]
)
def test_attraction_closed_form(x: float, y: float, k_att: float) -> None:
    gx, gy = GOAL
    fx, fy = attractive_force(x, y, gx, gy, k_att)
    assert fx == pytest.approx(-k_att * (x - gx), abs=1e-15)
    assert fy == pytest.approx(-k_att * (y - gy), abs=1e-15)
    assert attractive_potential(x, y, gx, gy, k_att) == pytest.approx(
        0.5 * k_att * ((x - gx) ** 2 + (y - gy) ** 2)
    )


# --- repulsion: support and closed form -------------------------------------------------------


def test_no_repulsion_beyond_safe_distance() -> None:
    # point obstacle: just outside r, and far away
    for x in (SAFE + 1e-12, SAFE * (1 + 1e-9), 0.25, 3.0):
        assert repulsive_force(x, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE) == (0.0, 0.0)
        assert repulsive_potential(x, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE) == 0.0
        assert vortex_force(x, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE, GOAL) == (0.0, 0.0)
    # obstacle of radius 0.1: the safe zone is measured from the surface
    out = 0.1 + SAFE + 1e-9
    assert repulsive_force(0.0, out, [[0.0, 0.0]], [0.1], K_REP, SAFE) == (0.0, 0.0)
    fx, fy = repulsive_force(0.0, 0.1 + SAFE - 1e-3, [[0.0, 0.0]], [0.1], K_REP, SAFE)
    assert fx == 0.0
    assert fy > 0.0


def test_repulsion_vanishes_continuously_at_safe_distance() -> None:
    fx, fy = repulsive_force(SAFE, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE)
    assert abs(fx) < 1e-12 and fy == 0.0
    assert repulsive_potential(SAFE, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE) < 1e-20
    # slope: |F| ~ k_rep (r - D) / r^4 just inside, U ~ 1/2 k_rep ((r - D) / r^2)^2
    eps = 1e-6
    fx, _ = repulsive_force(SAFE - eps, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE)
    assert fx == pytest.approx(K_REP * eps / SAFE**4, rel=1e-4)
    u = repulsive_potential(SAFE - eps, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE)
    assert u == pytest.approx(0.5 * K_REP * (eps / SAFE**2) ** 2, rel=1e-4)


def test_repulsion_closed_form_value() -> None:
    # point obstacle at (0.5, 0), robot at (0.4, 0): D = 0.1, F = k_rep (10 - 5) / 0.01 along -x
    fx, fy = repulsive_force(0.4, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE)
    assert fx == pytest.approx(-K_REP * 5.0 / 0.01, rel=1e-12)
    assert fy == 0.0
    assert repulsive_potential(0.4, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE) == pytest.approx(
        0.5 * K_REP * 25.0, rel=1e-12)
    # radius 0.05 and the robot 0.15 from the centre: the same surface distance
    fx, fy = repulsive_force(0.5, 0.15, [[0.5, 0.0]], [0.05], K_REP, SAFE)
    assert fx == pytest.approx(0.0, abs=1e-15)
    assert fy == pytest.approx(K_REP * 5.0 / 0.01, rel=1e-12)


def test_repulsion_matches_paper_b_eq7_for_point_obstacles() -> None:
    """Eq. 7's ``-1/2 k' (1/D - 1/r)(p - c)/D^3`` with the paper's negative gain k' = -2 k_rep."""
    k_paper = -2.0 * K_REP
    rng = np.random.default_rng(7)
    c = np.array([0.5, 0.0])
    for _ in range(50):
        a = rng.uniform(-math.pi, math.pi)
        dist = rng.uniform(0.01, SAFE)
        p = c + dist * np.array([math.cos(a), math.sin(a)])
        expect = -0.5 * k_paper * (1 / dist - 1 / SAFE) * (p - c) / dist**3
        got = repulsive_force(p[0], p[1], [c], [0.0], K_REP, SAFE)
        assert got == pytest.approx(tuple(expect), rel=1e-9, abs=1e-12)


def test_repulsion_points_away_and_grows_towards_the_obstacle() -> None:
    rng = np.random.default_rng(3)
    for (cx, cy), ro in zip(OBSTACLES, RADII, strict=True):
        for a in rng.uniform(-math.pi, math.pi, 8):
            ux, uy = math.cos(a), math.sin(a)
            prev = 0.0
            for dist in np.linspace(SAFE - 1e-3, 2 * MIN_DISTANCE_M, 40):
                x, y = cx + (ro + dist) * ux, cy + (ro + dist) * uy
                fx, fy = repulsive_force(x, y, [[cx, cy]], [ro], K_REP, SAFE)
                mag = math.hypot(fx, fy)
                assert mag > prev  # strictly growing as D_o -> 0
                assert (fx * ux + fy * uy) == pytest.approx(mag, rel=1e-12)  # along p - c
                assert mag == pytest.approx(_magnitude(dist), rel=1e-9)
                prev = mag


def test_saturation_below_min_distance() -> None:
    """Closer than MIN_DISTANCE_M, on the surface or inside: the magnitude stays at its value at
    MIN_DISTANCE_M, along p - c, and the potential goes on rising linearly."""
    sat = _magnitude(MIN_DISTANCE_M)
    u_min = repulsive_potential(0.1 + MIN_DISTANCE_M, 0.0, [[0.0, 0.0]], [0.1], K_REP, SAFE)
    assert u_min == pytest.approx(0.5 * K_REP * (1 / MIN_DISTANCE_M - 1 / SAFE) ** 2, rel=1e-12)
    for dist in (0.9 * MIN_DISTANCE_M, 1e-6, 0.0, -0.01, -0.09):
        for a in (0.0, 1.0, -2.5):
            x, y = (0.1 + dist) * math.cos(a), (0.1 + dist) * math.sin(a)
            fx, fy = repulsive_force(x, y, [[0.0, 0.0]], [0.1], K_REP, SAFE)
            assert (fx, fy) == pytest.approx((sat * math.cos(a), sat * math.sin(a)), rel=1e-9,
                                             abs=1e-9 * sat)
            u = repulsive_potential(x, y, [[0.0, 0.0]], [0.1], K_REP, SAFE)
            assert u == pytest.approx(u_min + sat * (MIN_DISTANCE_M - dist), rel=1e-9)


# --- force == -grad potential -----------------------------------------------------------------


def test_attractive_force_is_minus_gradient() -> None:
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-3.0, 3.0, (100, 2)):
        gx, gy = _grad(lambda a, b: attractive_potential(a, b, 1.5, -0.5, 1.7), x, y)
        fx, fy = attractive_force(x, y, 1.5, -0.5, 1.7)
        assert (fx, fy) == pytest.approx((-gx, -gy), rel=1e-7, abs=1e-8)


def test_repulsive_force_is_minus_gradient() -> None:
    rng = np.random.default_rng(1)
    active = 0
    for x, y in _random_points(rng, 400):
        gx, gy = _grad(lambda a, b: repulsive_potential(a, b, OBSTACLES, RADII, K_REP, SAFE),
                       x, y)
        fx, fy = repulsive_force(x, y, OBSTACLES, RADII, K_REP, SAFE, GOAL)
        scale = max(1.0, math.hypot(fx, fy))
        assert fx == pytest.approx(-gx, rel=1e-6, abs=1e-7 * scale)
        assert fy == pytest.approx(-gy, rel=1e-6, abs=1e-7 * scale)
        active += (fx, fy) != (0.0, 0.0)
    assert active > 100  # the check really covered the active zones


def test_total_force_is_minus_gradient() -> None:
    """Attraction plus repulsion, as obstacle_sum gives them to a controller."""
    rng = np.random.default_rng(2)
    m = ObstacleArrays(OBSTACLES, RADII)

    def u(a: float, b: float) -> float:
        return attractive_potential(a, b, *GOAL, K_ATT) + obstacle_sum(
            a, b, m, KHATIB, K_REP, SAFE, *GOAL, True, False)[2]

    for x, y in _random_points(rng, 200):
        gx, gy = _grad(u, x, y)
        ax, ay = attractive_force(x, y, *GOAL, K_ATT)
        rx, ry, _ = obstacle_sum(x, y, m, KHATIB, K_REP, SAFE, *GOAL, True, False)
        fx, fy = ax + rx, ay + ry
        scale = max(1.0, math.hypot(fx, fy))
        assert fx == pytest.approx(-gx, rel=1e-6, abs=1e-7 * scale)
        assert fy == pytest.approx(-gy, rel=1e-6, abs=1e-7 * scale)


def test_force_is_minus_gradient_inside_the_clamp_zone() -> None:
    """Below MIN_DISTANCE_M (and inside a round obstacle) the potential is linear in D_o."""
    sat = _magnitude(MIN_DISTANCE_M)

    def u(a: float, b: float) -> float:
        return repulsive_potential(a, b, [[0.0, 0.0]], [0.1], K_REP, SAFE)

    for r in (0.02, 0.05, 0.0995, 0.1 + 0.5 * MIN_DISTANCE_M):
        for a in (0.3, 2.0, -2.5):
            x, y = r * math.cos(a), r * math.sin(a)
            gx, gy = _grad(u, x, y)
            fx, fy = repulsive_force(x, y, [[0.0, 0.0]], [0.1], K_REP, SAFE)
            assert (fx, fy) == pytest.approx((-gx, -gy), rel=1e-6)
            assert math.hypot(fx, fy) == pytest.approx(sat, rel=1e-12)


# --- robustness -------------------------------------------------------------------------------


def test_no_nan_or_inf_on_dense_grid_including_centres_and_surfaces() -> None:
    centres = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]])
    radii = np.array([0.0, 0.1, 0.25])
    m = ObstacleArrays(centres, radii)
    xs = np.linspace(-0.5, 1.0, 61)  # step 0.025: hits the centres and the surfaces exactly
    pts = [(float(x), float(y)) for x in xs for y in xs]
    pts += [(0.6, 0.0), (0.4, 0.0), (0.5, 0.75), (0.25, 0.5), (0.5, 1e-300), (5e-324, 0.0)]
    for x, y in pts:
        values = (
            *repulsive_force(x, y, centres, radii, K_REP, SAFE, GOAL),
            repulsive_potential(x, y, centres, radii, K_REP, SAFE),
            *vortex_force(x, y, centres, radii, K_REP, SAFE, GOAL),
            *repulsive_force(x, y, centres, radii, K_REP, SAFE),
            *obstacle_sum(x, y, m, FIRAS, ETA, RHO0, *GOAL, True, False),
            *obstacle_sum(x, y, m, KHATIB, K_REP, SAFE, 0.0, 0.0, False, True),
        )
        assert all(math.isfinite(v) for v in values), (x, y, values)


def test_direction_at_an_obstacle_centre_is_deterministic() -> None:
    sat = _magnitude(MIN_DISTANCE_M)
    # away from the goal
    fx, fy = repulsive_force(0.5, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE, goal=GOAL)
    assert (fx, fy) == pytest.approx((-sat, 0.0), rel=1e-12)
    fx, fy = repulsive_force(0.0, 0.0, [[0.0, 0.0]], [0.1], K_REP, SAFE, goal=(0.0, -2.0))
    assert (fx, fy) == pytest.approx((0.0, sat), rel=1e-12)
    fx, fy = repulsive_force(1.0, 1.0, [[1.0, 1.0]], [0.0], K_REP, SAFE, goal=(0.0, 0.0))
    assert (fx, fy) == pytest.approx((sat / math.sqrt(2), sat / math.sqrt(2)), rel=1e-12)
    # no goal (or the goal on the centre): +x
    assert repulsive_force(0.5, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE) == pytest.approx((sat, 0.0))
    fx, fy = repulsive_force(0.5, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE, goal=(0.5, 0.0))
    assert (fx, fy) == pytest.approx((sat, 0.0))
    # the same twice: nothing depends on earlier calls
    again = repulsive_force(0.5, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE, goal=(0.5, 0.0))
    assert again == (fx, fy)


def test_superposition_over_obstacles() -> None:
    rng = np.random.default_rng(4)
    for x, y in _random_points(rng, 100):
        both = repulsive_force(x, y, OBSTACLES, RADII, K_REP, SAFE, GOAL)
        parts = [
            repulsive_force(x, y, [c], [r], K_REP, SAFE, GOAL)
            for c, r in zip(OBSTACLES, RADII, strict=True)
        ]
        assert both == pytest.approx(tuple(np.sum(parts, axis=0)), rel=1e-12, abs=1e-12)
        u = repulsive_potential(x, y, OBSTACLES, RADII, K_REP, SAFE)
        us = [
            repulsive_potential(x, y, [c], [r], K_REP, SAFE)
            for c, r in zip(OBSTACLES, RADII, strict=True)
        ]
        assert u == pytest.approx(sum(us), rel=1e-12, abs=1e-15)


def test_convenience_functions_are_obstacle_sum() -> None:
    """The pure functions are the loop of obstacle_sum with each law, and return floats."""
    m = ObstacleArrays(OBSTACLES, RADII)
    for x, y in [(0.35, 0.05), (0.7, 0.1), (0.2, -0.1), (1.0, 0.4)]:
        fx, fy, u = obstacle_sum(x, y, m, KHATIB, K_REP, SAFE, *GOAL, True, False)
        assert (fx, fy) == pytest.approx(
            repulsive_force(x, y, OBSTACLES, RADII, K_REP, SAFE, GOAL), rel=1e-12, abs=1e-15)
        assert u == pytest.approx(repulsive_potential(x, y, OBSTACLES, RADII, K_REP, SAFE),
                                  rel=1e-12, abs=1e-15)
        vx, vy, _ = obstacle_sum(x, y, m, KHATIB, K_REP, SAFE, *GOAL, True, True)
        assert (vx, vy) == pytest.approx(
            vortex_force(x, y, OBSTACLES, RADII, K_REP, SAFE, GOAL), rel=1e-12, abs=1e-15)
        dx, dy, w = obstacle_sum(x, y, m, FIRAS, ETA, RHO0, *GOAL, True, False)
        assert (dx, dy) == pytest.approx(
            repulsive_distance_vector(x, y, OBSTACLES, RADII, ETA, RHO0, GOAL), rel=1e-12)
        assert w == pytest.approx(sum(_firas(math.hypot(x - c[0], y - c[1]) - r)
                                      for c, r in zip(OBSTACLES, RADII, strict=True)), rel=1e-12)
    values = (*repulsive_force(0.35, 0.05, OBSTACLES, RADII, K_REP, SAFE, GOAL),
              repulsive_potential(0.35, 0.05, OBSTACLES, RADII, K_REP, SAFE),
              *vortex_force(0.35, 0.05, OBSTACLES, RADII, K_REP, SAFE, GOAL),
              *repulsive_distance_vector(0.35, 0.05, OBSTACLES, RADII, ETA, RHO0),
              firas_potential(1.0, ETA, RHO0),
              *attractive_force(0.35, 0.05, *GOAL, K_ATT),
              attractive_potential(0.35, 0.05, *GOAL, K_ATT))
    assert all(type(v) is float for v in values)
    assert repulsive_force(0.35, 0.05, OBSTACLES, RADII, K_REP, SAFE, GOAL)[0] < 0.0  # 0.15 ahead


def test_reach_is_measured_from_the_surface_in_obstacle_sum() -> None:
    m = ObstacleArrays([(0.0, 0.0), (5.0, 0.0)], [0.3, 0.0])
    # 0.3 + SAFE from the first centre: on the edge, nothing; just inside, a push along +y
    assert obstacle_sum(0.0, 0.3 + SAFE + 1e-9, m, KHATIB, K_REP, SAFE, 0, 0, False,
                        False) == (0.0, 0.0, 0.0)
    fx, fy, u = obstacle_sum(0.0, 0.3 + 0.1, m, KHATIB, K_REP, SAFE, 0, 0, False, False)
    assert fx == pytest.approx(0.0, abs=1e-15) and fy == pytest.approx(_magnitude(0.1), rel=1e-12)
    assert u == pytest.approx(0.5 * K_REP * (1 / 0.1 - 1 / SAFE) ** 2, rel=1e-12)
    empty = ObstacleArrays()
    assert len(empty) == 0
    assert obstacle_sum(0.0, 0.0, empty, KHATIB, K_REP, SAFE, 1, 1, True, True) == (0.0, 0.0, 0.0)


# --- vortex (escape) field --------------------------------------------------------------------


def test_vortex_is_the_repulsion_turned_by_90_degrees() -> None:
    rng = np.random.default_rng(6)
    for x, y in _random_points(rng, 100):
        for c, r in zip(OBSTACLES, RADII, strict=True):
            rx, ry = repulsive_force(x, y, [c], [r], K_REP, SAFE, GOAL)
            vx, vy = vortex_force(x, y, [c], [r], K_REP, SAFE, GOAL)
            assert math.hypot(vx, vy) == pytest.approx(math.hypot(rx, ry), rel=1e-12)
            assert abs(vx * rx + vy * ry) <= 1e-9 * (rx * rx + ry * ry) + 1e-300


def test_vortex_has_no_radial_part_and_turns_by_side() -> None:
    """Left of the obstacle->goal line (or on it) the repulsion is turned clockwise, right of
    it counter-clockwise."""
    rng = np.random.default_rng(8)
    c = (0.5, 0.0)
    sides = {1: 0, -1: 0}
    for x, y in _random_points(rng, 150):
        rx, ry = repulsive_force(x, y, [c], [0.0], K_REP, SAFE, GOAL)
        if (rx, ry) == (0.0, 0.0):
            continue
        vx, vy = vortex_force(x, y, [c], [0.0], K_REP, SAFE, GOAL)
        assert abs(vx * rx + vy * ry) <= 1e-9 * (rx * rx + ry * ry)
        cross = (GOAL[0] - c[0]) * (y - c[1]) - (GOAL[1] - c[1]) * (x - c[0])
        turn = rx * vy - ry * vx  # > 0: counter-clockwise from the repulsion
        if cross > CROSS_EPS_M2:
            assert turn < 0.0  # left: clockwise
            sides[1] += 1
        elif cross < -CROSS_EPS_M2:
            assert turn > 0.0  # right: counter-clockwise
            sides[-1] += 1
    assert min(sides.values()) > 5


def test_vortex_sense_on_the_line_goes_left() -> None:
    # behind the obstacle, exactly on the obstacle->goal line: push to +y (left of +x)
    vx, vy = vortex_force(0.35, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE, GOAL)
    assert vx == pytest.approx(0.0, abs=1e-12)
    assert vy == pytest.approx(_magnitude(0.15), rel=1e-12)
    # goal along -y from the obstacle: left of that line is +x
    vx, vy = vortex_force(0.0, 0.1, [[0.0, 0.0]], [0.0], K_REP, SAFE, (0.0, -1.0))
    assert vx > 0.0 and vy == pytest.approx(0.0, abs=1e-12)
    # at the centre itself: still to the left
    vx, vy = vortex_force(0.5, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE, GOAL)
    assert vx == pytest.approx(0.0, abs=1e-9) and vy > 0.0
    # within CROSS_EPS_M2 of the line counts as on it
    vx, vy = vortex_force(0.35, 1e-12, [[0.5, 0.0]], [0.0], K_REP, SAFE, GOAL)
    assert vy > 0.0
    vx, vy = vortex_force(0.35, -1e-12, [[0.5, 0.0]], [0.0], K_REP, SAFE, GOAL)
    assert vy > 0.0


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_vortex_keeps_the_robot_on_its_side_and_leads_round_the_obstacle(side: float) -> None:
    c = (0.5, 0.0)
    # behind the obstacle, slightly off the line: pushed further out to its own side, and on
    vx, vy = vortex_force(0.4, side * 0.05, [c], [0.0], K_REP, SAFE, GOAL)
    assert vy * side > 0.0
    assert vx > 0.0
    # abreast of the obstacle: pushed on towards the goal
    vx, vy = vortex_force(0.5, side * 0.15, [c], [0.0], K_REP, SAFE, GOAL)
    assert vx > 0.0 and vy == pytest.approx(0.0, abs=1e-12)
    assert vx == pytest.approx(_magnitude(0.15), rel=1e-12)


# --- validation -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("obstacles", "radii", "k_rep", "safe"),
    [
        ([[0.0, 0.0]], [0.0, 0.1], K_REP, SAFE),  # radii do not match
        ([[0.0, 0.0]], [-0.1], K_REP, SAFE),  # negative radius
        ([[0.0, 0.0]], [0.0], -K_REP, SAFE),  # the paper's negative-gain convention
        ([[0.0, 0.0]], [0.0], math.nan, SAFE),
        ([[0.0, 0.0]], [0.0], math.inf, SAFE),
        ([[0.0, 0.0]], [0.0], K_REP, MIN_DISTANCE_M),  # safe distance too small
        ([[0.0, 0.0]], [0.0], K_REP, math.inf),
        ([[0.0, 0.0]], [0.0], K_REP, math.nan),
    ],
)
def test_invalid_input_is_rejected(obstacles, radii, k_rep, safe) -> None:
    with pytest.raises(ValueError):
        repulsive_force(0.0, 0.0, obstacles, radii, k_rep, safe)
    with pytest.raises(ValueError):
        repulsive_potential(0.0, 0.0, obstacles, radii, k_rep, safe)
    with pytest.raises(ValueError):
        vortex_force(0.0, 0.0, obstacles, radii, k_rep, safe, GOAL)


def test_obstacles_that_are_not_points_are_rejected() -> None:
    with pytest.raises((TypeError, ValueError)):
        repulsive_force(0.0, 0.0, [0.0, 0.0, 1.0], [0.0], K_REP, SAFE)  # not (N, 2)


def test_check_gain_and_check_distance() -> None:
    assert check_gain("k", 0) == 0.0 and type(check_gain("k", 2)) is float
    assert check_distance("r", 0.5) == 0.5
    for bad in (-1e-9, math.nan, math.inf):
        with pytest.raises(ValueError, match="k_rep"):
            check_gain("k_rep", bad)
    for bad in (MIN_DISTANCE_M, 0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="safe_distance_m"):
            check_distance("safe_distance_m", bad)


def test_no_obstacles_means_no_repulsion() -> None:
    assert repulsive_force(0.1, 0.2, np.zeros((0, 2)), np.zeros(0), K_REP, SAFE) == (0.0, 0.0)
    assert repulsive_force(0.1, 0.2, [], None, K_REP, SAFE) == (0.0, 0.0)
    assert repulsive_potential(0.1, 0.2, [], None, K_REP, SAFE) == 0.0
    assert repulsive_distance_vector(0.1, 0.2, [], None, ETA, RHO0) == (0.0, 0.0)


def test_module_exports() -> None:
    for name in fields.__all__:
        assert hasattr(fields, name)
    assert {KHATIB, FIRAS} == {0, 1}


# --- the obstacles of a controller's map ------------------------------------------------------


def _map(points) -> tuple[MapObstacle, ...]:
    return tuple(MapObstacle(x, y, r, index=i) for i, (x, y, r) in enumerate(points))


def _same_fields(a: ObstacleArrays, b: ObstacleArrays, pts) -> None:
    for x, y in pts:
        for law, gain, reach in ((KHATIB, K_REP, SAFE), (FIRAS, ETA, RHO0)):
            for vortex in (False, True):
                assert obstacle_sum(x, y, a, law, gain, reach, *GOAL, True, vortex) == \
                    pytest.approx(obstacle_sum(x, y, b, law, gain, reach, *GOAL, True, vortex),
                                  rel=1e-12, abs=1e-15)


def test_follow_takes_a_map_and_refills_only_for_a_new_one() -> None:
    rng = np.random.default_rng(7)
    before = [(float(x), float(y), float(r)) for (x, y), r in
              zip(rng.uniform(-1.0, 1.0, (5, 2)), rng.uniform(0.0, 0.1, 5), strict=True)]
    after = [(x + 0.2, y - 0.1, r) for x, y, r in before]
    pts = [tuple(p) for p in rng.uniform(-1.0, 1.0, (30, 2))]
    m = ObstacleArrays(_map(before))
    assert len(m) == 5
    assert list(m.xs) == [o[0] for o in before] and list(m.rs) == [o[2] for o in before]
    _same_fields(m, ObstacleArrays([o[:2] for o in before], [o[2] for o in before]), pts)
    # the same tuple object again costs nothing: the buffers are kept as they are
    seen = _map(before)
    m.follow(seen)
    xs = m.xs
    m.follow(seen)
    assert m.xs is xs
    # a new tuple refills them, whatever its length
    moved = _map(after)
    m.follow(moved)
    assert list(m.xs) == [o[0] for o in after] and list(m.ys) == [o[1] for o in after]
    _same_fields(m, ObstacleArrays(_map(after)), pts)
    m.follow(moved[:2])
    assert len(m) == 2
    m.follow(())
    assert len(m) == 0 and obstacle_sum(0.0, 0.0, m, KHATIB, K_REP, SAFE, *GOAL, True,
                                        False) == (0.0, 0.0, 0.0)


def test_move_moves_one_obstacle_in_place() -> None:
    points = [(0.5, 0.0, 0.0), (0.9, 0.25, 0.08), (0.3, -0.3, 0.15)]
    m = ObstacleArrays(_map(points))
    xs, ys = m.xs, m.ys
    m.move(1, 0.6, 0.05)
    assert m.xs is xs and m.ys is ys  # updated, not replaced
    assert (m.xs[1], m.ys[1], m.rs[1]) == (0.6, 0.05, 0.08)
    fresh = ObstacleArrays(_map([points[0], (0.6, 0.05, 0.08), points[2]]))
    _same_fields(m, fresh, [(0.45, 0.0), (0.55, -0.05), (0.7, 0.1), (0.3, -0.1)])


# --- paper A: distance vectors (Eqs. 8-11) ----------------------------------------------------


@pytest.mark.parametrize(
    ("rho", "eta", "rho0", "expected"),
    [
        (1.0, 2.0, 3.0, 4.0 / 9.0),  # 1/2 * 2 * (1 - 1/3)^2
        (0.5, 1.0, 3.0, 0.5 * (2.0 - 1.0 / 3.0) ** 2),
        (2.0, 250.0, 3.0, 125.0 / 36.0),  # 1/2 * 250 * (1/6)^2
        (0.1, 10.0, 0.2, 0.5 * 10.0 * 25.0),
        (3.0, 250.0, 3.0, 0.0),  # the edge of the influence
        (3.0 + 1e-12, 250.0, 3.0, 0.0),
        (10.0, 250.0, 3.0, 0.0),
    ],
)
def test_firas_potential_closed_form(rho: float, eta: float, rho0: float, expected: float) -> None:
    assert firas_potential(rho, eta, rho0) == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_firas_potential_is_continuous_at_rho0_and_decreasing() -> None:
    rhos = np.linspace(0.01, RHO0, 300)
    u = [firas_potential(r, ETA, RHO0) for r in rhos]
    assert np.all(np.diff(u) < 0.0)
    assert firas_potential(RHO0 - 1e-6, ETA, RHO0) < 1e-9
    assert firas_potential(RHO0 - 1e-6, ETA, RHO0) > 0.0
    assert firas_potential(RHO0 + 1e-9, ETA, RHO0) == 0.0


@pytest.mark.parametrize("rho", [MIN_DISTANCE_M, 1e-6, 0.0, -0.3, -1e9, math.nan])
def test_firas_potential_never_nan_or_inf(rho: float) -> None:
    u = firas_potential(rho, ETA, RHO0)
    assert math.isfinite(u)
    if math.isnan(rho):
        assert u == 0.0  # no distance: no influence
    else:
        assert u == pytest.approx(_firas(MIN_DISTANCE_M), rel=1e-12)


def test_repulsive_distance_vector_points_away_with_magnitude_u_o() -> None:
    centre, r_o = (1.0, -2.0), 0.5
    rng = np.random.default_rng(11)
    for _ in range(200):
        a = rng.uniform(-math.pi, math.pi)
        c = rng.uniform(r_o + 0.01, r_o + RHO0)  # |c|: centre distance, inside the influence
        px, py = centre[0] + c * math.cos(a), centre[1] + c * math.sin(a)
        dx, dy = repulsive_distance_vector(px, py, [centre], [r_o], ETA, RHO0)
        assert math.hypot(dx, dy) == pytest.approx(_firas(c - r_o), rel=1e-9)
        # along centre -> point
        assert dx * math.sin(a) - dy * math.cos(a) == pytest.approx(0.0, abs=1e-9 * (1 + abs(dx)))
        assert dx * math.cos(a) + dy * math.sin(a) > 0.0


def test_repulsive_distance_vector_is_zero_beyond_rho0_plus_radius() -> None:
    centre, r_o = (0.0, 0.0), 0.5
    edge = RHO0 + r_o  # active while |c| <= rho_0 + r_o
    assert repulsive_distance_vector(edge + 1e-9, 0.0, [centre], [r_o], ETA, RHO0) == (0.0, 0.0)
    assert repulsive_distance_vector(0.0, -edge - 0.5, [centre], [r_o], ETA, RHO0) == (0.0, 0.0)
    near = repulsive_distance_vector(edge - 1e-3, 0.0, [centre], [r_o], ETA, RHO0)
    assert 0.0 < near[0] < 1e-3 and near[1] == 0.0
    # a point obstacle: rho is the centre distance
    dx, dy = repulsive_distance_vector(0.0, 2.0, [centre], [0.0], ETA, RHO0)
    assert (dx, dy) == pytest.approx((0.0, _firas(2.0)), rel=1e-12)
    assert repulsive_distance_vector(0.0, 3.01, [centre], None, ETA, RHO0) == (0.0, 0.0)


def test_repulsive_distance_vector_sums_over_obstacles() -> None:
    centres = np.array([[0.0, 0.0], [2.0, 0.5], [-1.0, 2.0], [20.0, 20.0]])
    radii = np.array([0.5, 0.2, 0.0, 1.0])
    m = ObstacleArrays(centres, radii)
    for x, y in [(0.9, 1.0), (1.0, -0.5), (-0.5, 1.0), (3.0, 3.0)]:
        total = np.zeros(2)
        for c, r in zip(centres, radii, strict=True):
            total += repulsive_distance_vector(x, y, [c], [r], ETA, RHO0)
        got = repulsive_distance_vector(x, y, centres, radii, ETA, RHO0)
        assert got == pytest.approx(tuple(total), rel=1e-12)
        u = sum(
            _firas(math.hypot(x - c[0], y - c[1]) - r) for c, r in zip(centres, radii, strict=True)
        )
        assert obstacle_sum(x, y, m, FIRAS, ETA, RHO0, *GOAL, True, False)[2] == \
            pytest.approx(u, rel=1e-12)


def test_no_nan_on_or_inside_an_obstacle() -> None:
    centres = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.5]])
    radii = np.array([0.5, 0.0, 0.25])
    m = ObstacleArrays(centres, radii)
    cap = _firas(MIN_DISTANCE_M)
    xs = np.concatenate([np.linspace(-1.0, 2.0, 61), centres[:, 0], [0.5, -0.5, 0.0, 1.001]])
    ys = np.concatenate([np.linspace(-1.0, 1.5, 51), centres[:, 1], [0.0, 0.0, 0.5, 0.0]])
    for x in xs:
        for y in ys:
            dx, dy, u = obstacle_sum(float(x), float(y), m, FIRAS, ETA, RHO0, *GOAL, True, False)
            assert math.isfinite(dx) and math.isfinite(dy) and math.isfinite(u)
            assert math.hypot(dx, dy) <= 3 * cap * (1 + 1e-12)
    # inside an obstacle the magnitude saturates at U_O(MIN_DISTANCE_M), still pointing outwards
    dx, dy = repulsive_distance_vector(0.2, 0.0, [(0.0, 0.0)], [0.5], ETA, RHO0)
    assert (dx, dy) == pytest.approx((cap, 0.0), rel=1e-12)
    # exactly at a centre: away from the goal, else +x
    dx, dy = repulsive_distance_vector(0.0, 0.0, [(0.0, 0.0)], [0.5], ETA, RHO0, goal=(0.0, 5.0))
    assert (dx, dy) == pytest.approx((0.0, -cap), rel=1e-12)
    dx, dy = repulsive_distance_vector(0.0, 0.0, [(0.0, 0.0)], [0.5], ETA, RHO0)
    assert (dx, dy) == pytest.approx((cap, 0.0), rel=1e-12)


@pytest.mark.parametrize(
    ("eta", "influence"),
    [(-1.0, RHO0), (math.nan, RHO0), (ETA, MIN_DISTANCE_M), (ETA, 0.0), (ETA, math.inf)],
)
def test_invalid_firas_parameters_are_rejected(eta: float, influence: float) -> None:
    with pytest.raises(ValueError):
        repulsive_distance_vector(0.0, 0.0, [(1.0, 0.0)], [0.0], eta, influence)


def test_khatib_distance_inverts_one_obstacles_potential():
    from apf_mj.control.fields import khatib_distance

    for d in (0.01, 0.1, 0.19):
        pot = repulsive_potential(d, 0.0, [(0.0, 0.0)], [0.0], 0.05, 0.2)
        assert khatib_distance(pot, 0.05, 0.2) == pytest.approx(d)
    assert khatib_distance(0.0, 0.05, 0.2) == 0.2


def _rect_distance_brute(ob: MapObstacle, x: float, y: float, heading: float, hl: float,
                         hw: float) -> float:
    """The gap between a rectangle and an obstacle by sampling the rectangle's outline densely
    (outside: the least surface distance of its outline points)."""
    c, s = math.cos(heading), math.sin(heading)
    box = ob.shape == "box"
    shape = ((ob.x_m, ob.y_m, 0.0, ob.half_x_m, ob.half_y_m, math.cos(ob.yaw_rad),
              math.sin(ob.yaw_rad)) if box else (ob.x_m, ob.y_m, ob.radius_m, -1.0, 0.0, 1.0,
                                                   0.0))
    ts = np.linspace(-1.0, 1.0, 2001)
    best = math.inf
    for lx, ly in [*((hl * t, hw) for t in ts), *((hl * t, -hw) for t in ts),
                   *((hl, hw * t) for t in ts), *((-hl, hw * t) for t in ts)]:
        px, py = x + c * lx - s * ly, y + s * lx + c * ly
        best = min(best, fields.shape_surface(*shape, px, py)[0])
    return best


@pytest.mark.parametrize("ob", [
    MapObstacle(1.0, 0.4, 0.1),
    MapObstacle(-0.3, 0.9, 0.0),
    MapObstacle(0.9, -0.7, 0.0, shape="box", half_x_m=0.2, half_y_m=0.05, yaw_rad=0.4),
    MapObstacle(0.0, 1.0, 0.0, shape="box", half_x_m=0.5, half_y_m=0.1, yaw_rad=0.0),
])
@pytest.mark.parametrize("heading", [0.0, 0.7, -2.0])
def test_the_rectangle_distance_is_the_gap_between_the_outlines(ob, heading):
    """rectangle_surface against a dense sampling of the rectangle's outline, and its
    direction is minus the gradient of the gap as the rectangle moves."""
    m = ObstacleArrays((ob,))
    x, y, hl, hw = 0.1, -0.05, 0.3, 0.2
    c, s = math.cos(heading), math.sin(heading)
    d, ux, uy = fields.rectangle_surface(m, 0, x, y, c, s, hl, hw)
    assert d > 0.0
    assert d == pytest.approx(_rect_distance_brute(ob, x, y, heading, hl, hw), abs=1e-3)
    assert math.hypot(ux, uy) == pytest.approx(1.0)
    h = 1e-6  # moving the rectangle along (ux, uy) widens the gap at rate 1
    wider = fields.rectangle_surface(m, 0, x + h * ux, y + h * uy, c, s, hl, hw)[0]
    assert (wider - d) / h == pytest.approx(1.0, abs=1e-3)


def test_obstacle_sum_from_a_rectangle():
    """A post beside a long rectangle repels by Khatib's law of its gap from the side, not from
    the circle round the rectangle (which would hold the post)."""
    m = ObstacleArrays([(0.0, 0.35)], [0.05])
    hl, hw, reach = 0.5, 0.2, 0.3
    sx, sy, pot = fields.obstacle_sum(0.0, 0.0, m, fields.KHATIB, 1.0, reach, 5.0, 0.0, True,
                                      False, 0.0, hl, hw, 0.0)
    gap = 0.35 - 0.05 - hw
    assert sy == pytest.approx(-(1 / gap - 1 / reach) / gap**2)
    assert sx == pytest.approx(0.0, abs=1e-12)
    assert pot == pytest.approx(0.5 * (1 / gap - 1 / reach) ** 2)
    # turned across, the rectangle's end is 0.5 m out: the post is within 0.0 m, inside
    turned = fields.obstacle_sum(0.0, 0.0, m, fields.KHATIB, 1.0, reach, 5.0, 0.0, True, False,
                                 0.0, hl, hw, math.pi / 2)
    assert turned[1] < sy < 0.0


def test_a_thin_wall_across_the_rectangle_is_an_overlap():
    """A wall 0.1 m thick right across a 0.6 x 0.4 m rectangle has no corner inside the other:
    the gap is minus the least overlap (separating axes), not the corners' distance."""
    wall = MapObstacle(0.0, 0.0, 0.0, shape="box", half_x_m=0.05, half_y_m=1.0)
    m = ObstacleArrays((wall,))
    d, ux, uy = fields.rectangle_surface(m, 0, 0.1, 0.0, 1.0, 0.0, 0.3, 0.2)
    assert d == pytest.approx(-(0.3 + 0.05 - 0.1))  # out along +x: 0.25 m to go
    assert (ux, uy) == pytest.approx((1.0, 0.0))
    # turned by 30 degrees, and just clear of the wall: apart again
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    reach = 0.3 * c + 0.2 * s
    d, _, _ = fields.rectangle_surface(m, 0, 0.05 + reach + 0.01, 0.0, c, s, 0.3, 0.2)
    assert d == pytest.approx(0.01, abs=1e-9)
