"""Telling moving obstacles from scans: a walking person becomes a mover with its velocity; a
post and a wall stay static hits."""

from __future__ import annotations

import math

import pytest

from apf_mj.control.interface import Pose, Scan
from apf_mj.control.tracker import ScanTracker

BEAMS = [2 * math.pi * i / 360 for i in range(360)]


def ray_circle(a: float, cx: float, cy: float, r: float) -> float:
    """Range along the beam at angle ``a`` from the origin to a circle (inf if missed)."""
    dx, dy = math.cos(a), math.sin(a)
    b = dx * cx + dy * cy
    disc = b * b - (cx * cx + cy * cy - r * r)
    if disc < 0 or b - math.sqrt(disc) <= 0:
        return math.inf
    return b - math.sqrt(disc)


def scan_at(t: float, circles) -> Scan:
    ranges = []
    for a in BEAMS:
        hits = [ray_circle(a, *c) for c in circles]
        r = min(hits)
        ranges.append(r if r <= 3.5 else math.inf)
    return Scan(t, BEAMS, ranges, 0.12, 3.5)


def person(t: float) -> tuple[float, float, float]:
    return (2.0, -1.0 + 0.8 * t, 0.3)


POST = (-1.5, 0.5, 0.2)


def test_a_walking_person_is_a_mover_and_a_post_is_not():
    tracker = ScanTracker(join_m=0.2)
    pose = Pose(0.0, 0.0, 0.0)
    found = []
    for k in range(6):
        t = 0.2 * k
        static, movers = tracker.update(scan_at(t, [person(t), POST]), pose)
        found.append(movers)
    assert found[0] == () and found[1] == ()  # two moving scans are needed
    (m,) = found[-1]
    px, py, _ = person(1.0)
    assert m.moving and m.vy_mps == pytest.approx(0.8, abs=0.15)
    assert m.vx_mps == pytest.approx(0.0, abs=0.15)
    assert math.hypot(m.x_m - px, m.y_m - py) < 0.2 and 0.15 < m.radius_m < 0.45
    assert all(math.hypot(x - POST[0], y - POST[1]) < POST[2] + 0.01 for x, y in static)


def test_a_still_person_and_a_wide_wall_stay_static():
    tracker = ScanTracker(join_m=0.2)
    pose = Pose(0.0, 0.0, 0.0)
    for k in range(5):
        wall = (0.0, 3.0 + 0.5 * k * 0.2 - 100.0, 100.0)  # a huge circle: a wall ahead, "moving"
        _, movers = tracker.update(scan_at(0.2 * k, [(2.0, -1.0, 0.3), wall]), pose)
        assert movers == ()


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="ScanTracker"):
        ScanTracker(join_m=0.0)


@pytest.mark.parametrize(("fov", "clusters"), [(360.0, 1), (270.0, 2)])
def test_only_a_full_turn_joins_its_last_beams_to_its_first(fov, clusters):
    from apf_mj.sim.sensors.lidar import beam_angles

    # hits on the first and last three beams only, 0.1 m off: a full turn's ends are one
    # object seen across beam 0; a 270 degree view's ends, 0.14 m apart at +-135 degrees, are
    # two (a view does not wrap round)
    angles = beam_angles(271 if fov < 360 else 360, fov)
    ranges = [math.inf] * len(angles)
    for i in (0, 1, 2, -3, -2, -1):
        ranges[i] = 0.1
    scan = Scan(0.0, angles, ranges, 0.05, 3.5)
    assert scan.full_turn is (fov == 360.0)
    assert len(ScanTracker(join_m=0.2)._cluster(scan, Pose(0.0, 0.0, 0.0))) == clusters
