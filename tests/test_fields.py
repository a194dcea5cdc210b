"""Closed-form checks of the potential fields (paper B, Eqs. 1-8; paper A, Eqs. 8-11)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apf_mj import fields
from apf_mj.fields import (
    MIN_DISTANCE_M,
    VECTORISE_MIN_OBSTACLES,
    FieldForce,
    FirasObstacleSet,
    ObstacleSet,
    attractive_force,
    attractive_potential,
    firas_potential,
    goal_distance_vector,
    repulsive_distance_vector,
    repulsive_force,
    repulsive_potential,
    total_force,
    total_potential,
    vortex_force,
)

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
    # obstacle of radius 0.1: the safe zone is measured from the surface
    out = 0.1 + SAFE + 1e-9
    assert repulsive_force(0.0, out, [[0.0, 0.0]], [0.1], K_REP, SAFE) == (0.0, 0.0)
    fx, fy = repulsive_force(0.0, 0.1 + SAFE - 1e-3, [[0.0, 0.0]], [0.1], K_REP, SAFE)
    assert fx == 0.0
    assert fy > 0.0


def test_repulsion_vanishes_continuously_at_safe_distance() -> None:
    fx, fy = repulsive_force(SAFE, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE)
    assert abs(fx) < 1e-12 and fy == 0.0
    # slope: |F| ~ k_rep (r - D) / r^4 just inside
    eps = 1e-6
    fx, _ = repulsive_force(SAFE - eps, 0.0, [[0.0, 0.0]], [0.0], K_REP, SAFE)
    assert fx == pytest.approx(K_REP * eps / SAFE**4, rel=1e-4)


def test_repulsion_closed_form_value() -> None:
    # point obstacle at (0.5, 0), robot at (0.4, 0): D = 0.1, F = k_rep (10 - 5) / 0.01 along -x
    fx, fy = repulsive_force(0.4, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE)
    assert fx == pytest.approx(-K_REP * 5.0 / 0.01, rel=1e-12)
    assert fy == 0.0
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


# --- force == -grad potential -----------------------------------------------------------------


def test_attractive_force_is_minus_gradient() -> None:
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-3.0, 3.0, (100, 2)):
        gx, gy = _grad(lambda a, b: attractive_potential(a, b, 1.5, -0.5, 1.7), x, y)
        fx, fy = attractive_force(x, y, 1.5, -0.5, 1.7)
        assert (fx, fy) == pytest.approx((-gx, -gy), rel=1e-7, abs=1e-8)


def test_repulsive_force_is_minus_gradient() -> None:
    rng = np.random.default_rng(1)
    obs = ObstacleSet(OBSTACLES, RADII, K_REP, SAFE)
    active = 0
    for x, y in _random_points(rng, 400):
        gx, gy = _grad(obs.potential, x, y)
        fx, fy = obs.force(x, y, GOAL)
        scale = max(1.0, math.hypot(fx, fy))
        assert fx == pytest.approx(-gx, rel=1e-6, abs=1e-7 * scale)
        assert fy == pytest.approx(-gy, rel=1e-6, abs=1e-7 * scale)
        active += (fx, fy) != (0.0, 0.0)
    assert active > 100  # the check really covered the active zones


def test_total_force_is_minus_gradient() -> None:
    rng = np.random.default_rng(2)

    def u(a: float, b: float) -> float:
        return total_potential(a, b, GOAL, OBSTACLES, RADII, K_ATT, K_REP, SAFE)

    for x, y in _random_points(rng, 200):
        gx, gy = _grad(u, x, y)
        f = total_force(x, y, GOAL, OBSTACLES, RADII, K_ATT, K_REP, SAFE)
        scale = max(1.0, math.hypot(f.fx, f.fy))
        assert f.fx == pytest.approx(-gx, rel=1e-6, abs=1e-7 * scale)
        assert f.fy == pytest.approx(-gy, rel=1e-6, abs=1e-7 * scale)


def test_force_is_minus_gradient_inside_the_clamp_zone() -> None:
    """Below MIN_DISTANCE_M (and inside a round obstacle) the potential is linear in D_o."""
    obs = ObstacleSet([[0.0, 0.0]], [0.1], K_REP, SAFE)
    sat = _magnitude(MIN_DISTANCE_M)
    for r in (0.02, 0.05, 0.0995, 0.1 + 0.5 * MIN_DISTANCE_M):
        for a in (0.3, 2.0, -2.5):
            x, y = r * math.cos(a), r * math.sin(a)
            gx, gy = _grad(obs.potential, x, y)
            fx, fy = obs.force(x, y)
            assert (fx, fy) == pytest.approx((-gx, -gy), rel=1e-6)
            assert math.hypot(fx, fy) == pytest.approx(sat, rel=1e-12)


# --- robustness -------------------------------------------------------------------------------


def test_no_nan_or_inf_on_dense_grid_including_centres_and_surfaces() -> None:
    centres = np.array([[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]])
    radii = np.array([0.0, 0.1, 0.25])
    xs = np.linspace(-0.5, 1.0, 61)  # step 0.025: hits the centres and the surfaces exactly
    pts = [(float(x), float(y)) for x in xs for y in xs]
    pts += [(0.6, 0.0), (0.4, 0.0), (0.5, 0.75), (0.25, 0.5), (0.5, 1e-300), (5e-324, 0.0)]
    obs = ObstacleSet(centres, radii, K_REP, SAFE)
    for x, y in pts:
        values = (
            *total_force(x, y, GOAL, centres, radii, K_ATT, K_REP, SAFE),
            total_potential(x, y, GOAL, centres, radii, K_ATT, K_REP, SAFE),
            *obs.vortex(x, y, GOAL),
            *obs.force(x, y),
        )
        assert all(math.isfinite(v) for v in values), (x, y, values)


def test_direction_at_an_obstacle_centre_is_deterministic() -> None:
    sat = _magnitude(MIN_DISTANCE_M)
    # away from the goal
    fx, fy = repulsive_force(0.5, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE, goal=GOAL)
    assert (fx, fy) == pytest.approx((-sat, 0.0), rel=1e-12)
    fx, fy = repulsive_force(0.0, 0.0, [[0.0, 0.0]], [0.1], K_REP, SAFE, goal=(0.0, -2.0))
    assert (fx, fy) == pytest.approx((0.0, sat), rel=1e-12)
    # no goal (or the goal on the centre): +x
    assert repulsive_force(0.5, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE) == pytest.approx((sat, 0.0))
    fx, fy = repulsive_force(0.5, 0.0, [[0.5, 0.0]], [0.0], K_REP, SAFE, goal=(0.5, 0.0))
    assert (fx, fy) == pytest.approx((sat, 0.0))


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


def test_total_force_is_the_sum_of_its_parts_and_returns_floats() -> None:
    f = total_force(0.35, 0.05, GOAL, OBSTACLES, RADII, K_ATT, K_REP, SAFE)
    assert isinstance(f, FieldForce)
    assert all(type(v) is float for v in f)
    assert (f.fx_att, f.fy_att) == attractive_force(0.35, 0.05, *GOAL, K_ATT)
    assert (f.fx_rep, f.fy_rep) == repulsive_force(0.35, 0.05, OBSTACLES, RADII, K_REP, SAFE, GOAL)
    assert f.fx == f.fx_att + f.fx_rep and f.fy == f.fy_att + f.fy_rep
    assert f.fx_rep < 0.0  # the obstacle at (0.5, 0) is 0.15 m ahead


def test_vectorised_path_matches_the_loop() -> None:
    rng = np.random.default_rng(5)
    n = VECTORISE_MIN_OBSTACLES + 20
    centres = rng.uniform(-1.0, 1.0, (n, 2))
    radii = rng.uniform(0.0, 0.1, n)
    big = ObstacleSet(centres, radii, K_REP, SAFE)
    assert big.vectorised
    singles = [ObstacleSet([c], [r], K_REP, SAFE) for c, r in zip(centres, radii, strict=True)]
    assert not singles[0].vectorised
    pts = [tuple(p) for p in rng.uniform(-1.0, 1.0, (60, 2))] + [tuple(centres[0])]
    for x, y in pts:
        ref_f = np.sum([s.force(x, y, GOAL) for s in singles], axis=0)
        ref_v = np.sum([s.vortex(x, y, GOAL) for s in singles], axis=0)
        ref_u = sum(s.potential(x, y) for s in singles)
        assert big.force(x, y, GOAL) == pytest.approx(tuple(ref_f), rel=1e-9, abs=1e-9)
        assert big.vortex(x, y, GOAL) == pytest.approx(tuple(ref_v), rel=1e-9, abs=1e-9)
        assert big.potential(x, y) == pytest.approx(ref_u, rel=1e-9, abs=1e-12)


# --- vortex (escape) field --------------------------------------------------------------------


def test_vortex_is_the_repulsion_turned_by_90_degrees() -> None:
    rng = np.random.default_rng(6)
    for x, y in _random_points(rng, 100):
        for c, r in zip(OBSTACLES, RADII, strict=True):
            rx, ry = repulsive_force(x, y, [c], [r], K_REP, SAFE, GOAL)
            vx, vy = vortex_force(x, y, [c], [r], K_REP, SAFE, GOAL)
            assert math.hypot(vx, vy) == pytest.approx(math.hypot(rx, ry), rel=1e-12)
            assert abs(vx * rx + vy * ry) <= 1e-9 * (rx * rx + ry * ry) + 1e-300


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


# --- validation -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("obstacles", "radii", "k_rep", "safe"),
    [
        ([[0.0, 0.0]], [0.0, 0.1], K_REP, SAFE),  # radii do not match
        ([0.0, 0.0, 1.0], [0.0], K_REP, SAFE),  # not (N, 2)
        ([[0.0, 0.0]], [-0.1], K_REP, SAFE),  # negative radius
        ([[0.0, math.nan]], [0.0], K_REP, SAFE),  # not finite
        ([[0.0, 0.0]], [0.0], -K_REP, SAFE),  # the paper's negative-gain convention
        ([[0.0, 0.0]], [0.0], K_REP, MIN_DISTANCE_M),  # safe distance too small
    ],
)
def test_invalid_input_is_rejected(obstacles, radii, k_rep, safe) -> None:
    with pytest.raises(ValueError):
        repulsive_force(0.0, 0.0, obstacles, radii, k_rep, safe)


def test_no_obstacles_means_no_repulsion() -> None:
    assert repulsive_force(0.1, 0.2, np.zeros((0, 2)), np.zeros(0), K_REP, SAFE) == (0.0, 0.0)
    assert repulsive_force(0.1, 0.2, [], None, K_REP, SAFE) == (0.0, 0.0)
    f = total_force(0.1, 0.2, GOAL, [], [], K_ATT, K_REP, SAFE)
    assert (f.fx, f.fy) == attractive_force(0.1, 0.2, *GOAL, K_ATT)


def test_module_exports() -> None:
    for name in fields.__all__:
        assert hasattr(fields, name)


# --- moving obstacles -------------------------------------------------------------------------


def _assert_same_fields(moved, fresh, pts) -> None:
    """Moved obstacles act exactly as obstacles built where they now are."""
    for x, y in pts:
        if isinstance(moved, ObstacleSet):
            assert moved.force(x, y, GOAL) == fresh.force(x, y, GOAL)
            assert moved.vortex(x, y, GOAL) == fresh.vortex(x, y, GOAL)
        else:
            assert moved.distance_vector(x, y, GOAL) == fresh.distance_vector(x, y, GOAL)
        assert moved.potential(x, y) == fresh.potential(x, y)


@pytest.mark.parametrize("n", [3, VECTORISE_MIN_OBSTACLES + 5])
def test_set_centres_and_move_move_the_obstacles_in_place(n: int) -> None:
    rng = np.random.default_rng(7)
    before = rng.uniform(-1.0, 1.0, (n, 2))
    after = before + rng.uniform(-0.3, 0.3, (n, 2))
    radii = rng.uniform(0.0, 0.1, n)
    pts = [tuple(p) for p in rng.uniform(-1.0, 1.0, (40, 2))]
    for make in (
        lambda c: ObstacleSet(c, radii, K_REP, SAFE),
        lambda c: FirasObstacleSet(c, radii, ETA, RHO0),
    ):
        moved, fresh = make(before), make(after)
        cx = moved._cx  # the arrays are updated, not replaced
        moved.set_centres(after)
        assert moved._cx is cx
        assert np.array_equal(moved.centres, after)
        _assert_same_fields(moved, fresh, pts)
        # a wrong shape or a NaN is rejected and leaves the obstacles where they were
        with pytest.raises(ValueError, match="shape"):
            moved.set_centres(after[:-1])
        bad = after.copy()
        bad[0, 1] = math.nan
        with pytest.raises(ValueError, match="finite"):
            moved.set_centres(bad)
        assert np.array_equal(moved.centres, after)
        # move() one obstacle at a time ends where set_centres does
        stepwise = make(before)
        for i, (x, y) in enumerate(after.tolist()):
            stepwise.move(i, x, y)
        assert np.array_equal(stepwise.centres, after)
        _assert_same_fields(stepwise, fresh, pts)
        with pytest.raises(ValueError, match="finite"):
            stepwise.move(0, math.inf, 0.0)
        assert np.array_equal(stepwise.centres, after)


def test_set_centres_of_an_empty_set() -> None:
    empty = FirasObstacleSet(np.zeros((0, 2)), None, ETA, RHO0)
    empty.set_centres(np.zeros((0, 2)))
    empty.set_centres([])
    assert empty.distance_vector(0.0, 0.0) == (0.0, 0.0)


# --- paper A: distance vectors (Eqs. 8-11) ----------------------------------------------------


def _firas(rho: float, eta: float = ETA, rho0: float = RHO0) -> float:
    """Eq. 10 written out."""
    return 0.5 * eta * (1.0 / rho - 1.0 / rho0) ** 2 if rho <= rho0 else 0.0


def test_goal_distance_vector_points_to_the_goal() -> None:
    assert goal_distance_vector(-10.0, -10.0, 10.0, 10.0) == (20.0, 20.0)
    assert goal_distance_vector(1.5, 0.25, 1.5, 0.25) == (0.0, 0.0)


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
    assert firas_potential(rho, eta, rho0) == pytest.approx(expected, rel=1e-12, abs=0.0)


def test_firas_potential_is_continuous_at_rho0_and_decreasing() -> None:
    rhos = np.linspace(0.01, RHO0, 300)
    u = [firas_potential(r, ETA, RHO0) for r in rhos]
    assert np.all(np.diff(u) < 0.0)
    assert firas_potential(RHO0 - 1e-6, ETA, RHO0) < 1e-9
    assert firas_potential(RHO0 - 1e-6, ETA, RHO0) > 0.0


@pytest.mark.parametrize("rho", [MIN_DISTANCE_M, 1e-6, 0.0, -0.3, -1e9, math.nan])
def test_firas_potential_never_nan_or_inf(rho: float) -> None:
    u = firas_potential(rho, ETA, RHO0)
    assert math.isfinite(u)
    if not math.isnan(rho):
        assert u == pytest.approx(_firas(MIN_DISTANCE_M), rel=1e-12)


def test_repulsive_distance_vector_points_away_with_magnitude_u_o() -> None:
    centre, r_o = (1.0, -2.0), 0.5
    rng = np.random.default_rng(11)
    for _ in range(200):
        a = rng.uniform(-math.pi, math.pi)
        c = rng.uniform(r_o + 0.01, r_o + RHO0)  # |c|: centre distance, inside the influence
        px, py = centre[0] + c * math.cos(a), centre[1] + c * math.sin(a)
        dx, dy = repulsive_distance_vector(px, py, [centre], [r_o], ETA, RHO0)
        assert math.hypot(dx, dy) == pytest.approx(_firas(c - r_o), rel=1e-12)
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
    for x, y in [(0.9, 1.0), (1.0, -0.5), (-0.5, 1.0), (3.0, 3.0)]:
        total = np.zeros(2)
        for c, r in zip(centres, radii, strict=True):
            total += repulsive_distance_vector(x, y, [c], [r], ETA, RHO0)
        got = repulsive_distance_vector(x, y, centres, radii, ETA, RHO0)
        assert got == pytest.approx(tuple(total), rel=1e-12)
        u = sum(
            _firas(math.hypot(x - c[0], y - c[1]) - r) for c, r in zip(centres, radii, strict=True)
        )
        assert FirasObstacleSet(centres, radii, ETA, RHO0).potential(x, y) == pytest.approx(u)


def test_no_nan_on_or_inside_an_obstacle() -> None:
    centres = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.5]])
    radii = np.array([0.5, 0.0, 0.25])
    field = FirasObstacleSet(centres, radii, ETA, RHO0)
    cap = _firas(MIN_DISTANCE_M)
    xs = np.concatenate([np.linspace(-1.0, 2.0, 61), centres[:, 0], [0.5, -0.5, 0.0, 1.001]])
    ys = np.concatenate([np.linspace(-1.0, 1.5, 51), centres[:, 1], [0.0, 0.0, 0.5, 0.0]])
    for x in xs:
        for y in ys:
            dx, dy = field.distance_vector(float(x), float(y), GOAL)
            assert math.isfinite(dx) and math.isfinite(dy)
            assert math.hypot(dx, dy) <= 3 * cap * (1 + 1e-12)
            assert math.isfinite(field.potential(float(x), float(y)))
    # inside an obstacle the magnitude saturates at U_O(MIN_DISTANCE_M), still pointing outwards
    dx, dy = repulsive_distance_vector(0.2, 0.0, [(0.0, 0.0)], [0.5], ETA, RHO0)
    assert (dx, dy) == pytest.approx((cap, 0.0), rel=1e-12)
    # exactly at a centre: away from the goal, else +x
    dx, dy = repulsive_distance_vector(0.0, 0.0, [(0.0, 0.0)], [0.5], ETA, RHO0, goal=(0.0, 5.0))
    assert (dx, dy) == pytest.approx((0.0, -cap), rel=1e-12)
    dx, dy = repulsive_distance_vector(0.0, 0.0, [(0.0, 0.0)], [0.5], ETA, RHO0)
    assert (dx, dy) == pytest.approx((cap, 0.0), rel=1e-12)


def test_firas_vectorised_path_matches_the_loop() -> None:
    rng = np.random.default_rng(12)
    n = VECTORISE_MIN_OBSTACLES + 30
    centres = rng.uniform(-10.0, 10.0, (n, 2))
    radii = rng.uniform(0.0, 0.6, n)
    big = FirasObstacleSet(centres, radii, ETA, RHO0)
    assert big.vectorised
    singles = [FirasObstacleSet([c], [r], ETA, RHO0) for c, r in zip(centres, radii, strict=True)]
    pts = [tuple(p) for p in rng.uniform(-10.0, 10.0, (60, 2))] + [tuple(centres[0]), (50.0, 50.0)]
    for x, y in pts:
        ref = np.sum([s.distance_vector(x, y, GOAL) for s in singles], axis=0)
        assert big.distance_vector(x, y, GOAL) == pytest.approx(tuple(ref), rel=1e-9, abs=1e-9)
        ref_u = sum(s.potential(x, y) for s in singles)
        assert big.potential(x, y) == pytest.approx(ref_u, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize(
    ("eta", "influence"),
    [(-1.0, RHO0), (math.nan, RHO0), (ETA, MIN_DISTANCE_M), (ETA, 0.0), (ETA, math.inf)],
)
def test_invalid_firas_parameters_are_rejected(eta: float, influence: float) -> None:
    with pytest.raises(ValueError):
        repulsive_distance_vector(0.0, 0.0, [(1.0, 0.0)], [0.0], eta, influence)
