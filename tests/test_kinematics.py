"""Differential-drive kinematics against paper A's Eq. 7 in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apf_mj.sim.kinematics import twist_from_wheel_speeds, wheel_speeds, wrap_angle

R = 0.034  # paper B: wheel diameter 0.068 m
B = 0.0815  # paper B: 0.163 m between the wheels
MAX = 57.0 * 2.0 * math.pi / 60.0  # XL430 no-load speed, rad/s


def test_eq7_values() -> None:
    left, right = wheel_speeds(0.1, 0.5, R, B)
    assert right == pytest.approx((0.1 + B * 0.5) / R, rel=1e-15)
    assert left == pytest.approx((0.1 - B * 0.5) / R, rel=1e-15)
    # paper A's robot: b = 0.5 m, r = 0.075 m
    left, right = wheel_speeds(1.0, -1.0, 0.075, 0.5)
    assert (left, right) == pytest.approx((1.5 / 0.075, 0.5 / 0.075), rel=1e-15)


def test_straight_line_and_spin_in_place() -> None:
    left, right = wheel_speeds(0.1, 0.0, R, B)
    assert left == right == pytest.approx(0.1 / R)
    left, right = wheel_speeds(0.0, 1.0, R, B)
    assert right == pytest.approx(B / R) and left == -right


def test_below_the_limit_nothing_is_scaled() -> None:
    assert wheel_speeds(0.1, 0.5, R, B, MAX) == wheel_speeds(0.1, 0.5, R, B)


@pytest.mark.parametrize(
    ("v", "omega"), [(0.3, 0.0), (0.2, 1.5), (0.1, -2.5), (-0.25, 0.7), (0.0, 4.0), (0.05, -3.0)]
)
def test_scaling_keeps_the_ratio_and_caps_the_faster_wheel_exactly(v: float, omega: float) -> None:
    raw_left, raw_right = wheel_speeds(v, omega, R, B)
    assert max(abs(raw_left), abs(raw_right)) > MAX  # the case really saturates
    left, right = wheel_speeds(v, omega, R, B, MAX)
    assert max(abs(left), abs(right)) == MAX
    assert min(abs(left), abs(right)) < MAX or abs(left) == abs(right)
    scale = MAX / max(abs(raw_left), abs(raw_right))
    assert (left, right) == pytest.approx((raw_left * scale, raw_right * scale), rel=1e-14)
    assert math.copysign(1.0, left) == math.copysign(1.0, raw_left)
    assert math.copysign(1.0, right) == math.copysign(1.0, raw_right)
    # the curvature omega / v of the path is kept
    v_s, omega_s = twist_from_wheel_speeds(left, right, R, B)
    assert omega_s * v == pytest.approx(omega * v_s, abs=1e-12)
    assert abs(v_s) <= abs(v) + 1e-15 and abs(omega_s) <= abs(omega) + 1e-15


def test_round_trip() -> None:
    rng = np.random.default_rng(0)
    for v, omega in rng.uniform([-0.3, -3.0], [0.3, 3.0], (200, 2)):
        left, right = wheel_speeds(v, omega, R, B)
        assert twist_from_wheel_speeds(left, right, R, B) == pytest.approx((v, omega), abs=1e-13)
    for left, right in rng.uniform(-6.0, 6.0, (200, 2)):
        v, omega = twist_from_wheel_speeds(left, right, R, B)
        assert wheel_speeds(v, omega, R, B) == pytest.approx((left, right), abs=1e-12)


def test_circle_radius() -> None:
    # constant wheel speeds drive a circle of radius b (w_r + w_l) / (w_r - w_l)
    v, omega = twist_from_wheel_speeds(2.0, 4.0, R, B)
    assert v / omega == pytest.approx(B * 6.0 / 2.0, rel=1e-14)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0.1, 0.0, 0.0, B), "wheel_radius_m"),
        ((0.1, 0.0, R, -B), "half_track_m"),
        ((0.1, 0.0, R, B, 0.0), "max_wheel_radps"),
    ],
)
def test_invalid_geometry_is_rejected(args: tuple[float, ...], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        wheel_speeds(*args)


@pytest.mark.parametrize(
    ("angle", "expected"),
    [
        (0.0, 0.0),
        (1.0, 1.0),
        (-1.0, -1.0),
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (2.0 * math.pi, 0.0),
        (1.5 * math.pi, -0.5 * math.pi),
        (-1.5 * math.pi, 0.5 * math.pi),
        (7.0, 7.0 - 2.0 * math.pi),
        (-7.0, -7.0 + 2.0 * math.pi),
        (100.0 * math.pi + 0.5, 0.5),
    ],
)
def test_wrap_angle_values(angle: float, expected: float) -> None:
    assert wrap_angle(angle) == pytest.approx(expected, abs=1e-12)


def test_wrap_angle_range_and_equivalence() -> None:
    rng = np.random.default_rng(1)
    for a in rng.uniform(-1e3, 1e3, 2000):
        w = wrap_angle(float(a))
        assert -math.pi < w <= math.pi
        assert math.cos(w) == pytest.approx(math.cos(a), abs=1e-9)
        assert math.sin(w) == pytest.approx(math.sin(a), abs=1e-9)
    assert wrap_angle(-math.pi) == math.pi  # the open end of the interval


def test_the_faster_wheel_sits_exactly_at_a_limit_of_any_size() -> None:
    for limit in (0.5, MAX, 20.0, 366.0):
        left, right = wheel_speeds(10.0, 30.0, R, B, limit)
        assert max(abs(left), abs(right)) == limit
        assert abs(right) > abs(left)


@pytest.mark.parametrize(("v", "omega"), [(1e308, 0.0), (-1e308, 0.0), (0.0, 1e308)])
def test_huge_finite_twists_are_scaled_like_any_other(v: float, omega: float) -> None:
    left, right = wheel_speeds(v, omega, R, B, MAX)
    assert math.isfinite(left) and math.isfinite(right)
    assert max(abs(left), abs(right)) == MAX
    if omega == 0.0:
        assert left == right == math.copysign(MAX, v)
    else:
        assert right == MAX and left == pytest.approx(-MAX, rel=1e-12)
