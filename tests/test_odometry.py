"""Paper B's Eq. 9 against closed form: straight lines, arcs, spins, both heading sources."""

from __future__ import annotations

import math

import pytest

from apf_mj.sim.odometry import Odometry
from apf_mj.sim.sensors import COUNTS_PER_REV

R = 0.034
SEP = 0.163
M_PER_COUNT = 2 * math.pi * R / COUNTS_PER_REV


def _drive(odom: Odometry, dl_counts: int, dr_counts: int, ticks: int, rate: float, dt: float):
    left = right = 0
    odom.reset(0.0, 0.0, 0.0, 0, 0, rate)
    for _ in range(ticks):
        left += dl_counts
        right += dr_counts
        odom.update(left, right, rate, dt)
    return odom.pose


def test_straight_line():
    odom = Odometry(R, SEP, "encoders")
    x, y, th = _drive(odom, 100, 100, 50, 0.0, 0.02)
    assert x == pytest.approx(5000 * M_PER_COUNT)
    assert y == 0.0 and th == 0.0


@pytest.mark.parametrize("source", ["encoders", "gyro"])
def test_constant_arc_matches_the_circle_to_second_order(source):
    dl, dr, ticks, dt = 80, 120, 200, 0.02
    ddl, ddr = dl * M_PER_COUNT, dr * M_PER_COUNT
    dtheta = (ddr - ddl) / SEP
    rate = dtheta / dt  # what a perfect gyro would read
    odom = Odometry(R, SEP, source)
    x, y, th = _drive(odom, dl, dr, ticks, rate, dt)
    radius = SEP / 2 * (ddr + ddl) / (ddr - ddl)
    theta = ticks * dtheta
    assert th == pytest.approx(theta)
    # counter-clockwise positive: the right wheel faster turns left, towards +y
    # the midpoint rule moves along the chord's direction by the arc length: its relative error
    # is dtheta^2 / 24 per tick
    tol = radius * theta * dtheta**2 / 24 * 1.01 + 1e-12
    assert x == pytest.approx(radius * math.sin(theta), abs=tol)
    assert y == pytest.approx(radius * (1 - math.cos(theta)), abs=tol)
    assert y > 0


def test_spin_in_place_has_no_translation():
    odom = Odometry(R, SEP, "encoders")
    x, y, th = _drive(odom, -50, 50, 100, 0.0, 0.02)
    assert x == 0.0 and y == 0.0
    assert th == pytest.approx(100 * 100 * M_PER_COUNT / SEP)


def test_gyro_heading_ignores_the_encoder_difference():
    odom = Odometry(R, SEP, "gyro")
    x, y, th = _drive(odom, 50, 150, 10, 0.0, 0.02)  # wheels disagree, gyro says straight
    assert th == 0.0 and y == 0.0
    assert x == pytest.approx(10 * 100 * M_PER_COUNT)


def test_counts_across_a_register_wrap():
    bits = 16
    odom = Odometry(R, SEP, "encoders", encoder_bits=bits)
    start = (1 << 15) - 20
    odom.reset(0.0, 0.0, 0.0, start, start)
    wrapped = start + 100 - (1 << 16)
    odom.update(wrapped, wrapped, 0.0, 0.02)
    assert odom.x_m == pytest.approx(100 * M_PER_COUNT)


def test_unknown_heading_source_is_rejected():
    with pytest.raises(ValueError, match="heading_source"):
        Odometry(R, SEP, "compass")


def test_update_returns_the_wheel_travel_and_the_heading_is_not_wrapped():
    odom = Odometry(R, SEP, "gyro")
    odom.reset(1.0, 2.0, 3.0, 10, -10)
    assert odom.pose == (1.0, 2.0, 3.0)
    dd = odom.update(30, -20, 1.0, 0.5)  # +20 and -10 counts; heading +0.5 rad from the gyro
    assert dd == pytest.approx((20 * M_PER_COUNT, -10 * M_PER_COUNT))
    assert odom.heading_rad == pytest.approx(3.5)  # beyond pi: not wrapped
    ds = 0.5 * (20 - 10) * M_PER_COUNT
    assert odom.x_m == pytest.approx(1.0 + ds * math.cos(3.25))
    assert odom.y_m == pytest.approx(2.0 + ds * math.sin(3.25))
    assert odom.heading_source == "gyro"


def test_a_full_turn_by_the_gyro_returns_to_the_start():
    odom = Odometry(R, SEP, "gyro")
    ticks, dt = 400, 0.02
    rate = 2 * math.pi / (ticks * dt)  # one turn
    x, y, th = _drive(odom, 40, 40, ticks, rate, dt)
    assert th == pytest.approx(2 * math.pi)
    # equal steps along equally spaced headings over a whole turn: a closed polygon
    assert math.hypot(x, y) < 1e-12
