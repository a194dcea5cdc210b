"""Moving obstacles walk their paths at their speed, in each path mode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apf_mj.sim.motion import PathWalker


def test_walks_at_speed_and_stops_at_the_end():
    w = PathWalker((0.0, 0.0), [(3.0, 0.0), (3.0, 4.0)], 1.5)
    assert w.length_m == pytest.approx(7.0)
    assert w.position(0.0) == (0.0, 0.0)
    assert w.position(1.0) == pytest.approx((1.5, 0.0))
    assert w.position(3.0) == pytest.approx((3.0, 1.5))
    assert w.position(100.0) == pytest.approx((3.0, 4.0))
    ts = np.linspace(0.0, 4.0, 401)
    xy = np.array([w.position(t) for t in ts])
    speed = np.hypot(*np.diff(xy, axis=0).T) / np.diff(ts)
    assert speed == pytest.approx(1.5, rel=1e-9, abs=1e-9)


def test_start_time_holds_it_still():
    w = PathWalker((1.0, 1.0), [(2.0, 1.0)], 1.0, start_time_s=5.0)
    assert w.position(4.9) == (1.0, 1.0)
    assert w.position(5.5) == pytest.approx((1.5, 1.0))


def test_loop_returns_to_the_start_and_repeats():
    w = PathWalker((0.0, 0.0), [(1.0, 0.0)], 1.0, mode="loop")
    assert w.length_m == pytest.approx(2.0)
    assert w.position(1.0) == pytest.approx((1.0, 0.0))
    assert w.position(1.5) == pytest.approx((0.5, 0.0))
    assert w.position(2.25) == pytest.approx((0.25, 0.0))


def test_reverse_walks_back_and_forth():
    w = PathWalker((0.0, 0.0), [(2.0, 0.0)], 1.0, mode="reverse")
    assert w.position(1.0) == pytest.approx((1.0, 0.0))
    assert w.position(3.0) == pytest.approx((1.0, 0.0))
    assert w.position(4.0) == pytest.approx((0.0, 0.0))
    assert w.position(5.0) == pytest.approx((1.0, 0.0))


def test_a_single_point_path_and_bad_arguments():
    w = PathWalker((0.0, 0.0), [(0.0, 2.0)], 0.5)
    assert w.position(2.0) == pytest.approx((0.0, 1.0))
    with pytest.raises(ValueError, match="speed"):
        PathWalker((0.0, 0.0), [(1.0, 0.0)], 0.0)
    with pytest.raises(ValueError, match="mode"):
        PathWalker((0.0, 0.0), [(1.0, 0.0)], 1.0, mode="wander")
    assert math.isfinite(PathWalker((0.0, 0.0), [(0.0, 0.0)], 1.0).position(3.0)[0])
