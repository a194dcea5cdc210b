"""Scan hits as obstacles: the memory a plan over a sensed map is made from."""

from __future__ import annotations

import math

import pytest

from apf_mj.control.interface import Pose, Scan
from apf_mj.control.perception import ScanMemory


def scan(t_s: float, ranges) -> Scan:
    n = len(ranges)
    return Scan(t_s, [2 * math.pi * i / n for i in range(n)], list(ranges), 0.1, 3.5)


def test_hits_are_kept_one_per_cell_and_forgotten_after_memory_s():
    memory = ScanMemory(cell_m=0.5, memory_s=10.0)
    origin = Pose(0.0, 0.0, 0.0)
    memory.add(scan(0.0, [1.2, math.inf, 1.2, math.inf]), origin)  # hits at +x and -x
    assert memory.changed
    points = memory.points(0.0)
    assert sorted(round(p.x_m, 6) for p in points) == [-1.2, 1.2]
    assert not memory.changed
    memory.add(scan(5.0, [1.3, math.inf, math.inf, math.inf]), origin)  # the same cell again
    assert not memory.changed and len(memory.points(5.0)) == 2
    # at 12 s the hit at -x (last seen at 0 s) is forgotten, the one at +x (5 s) is not
    (kept,) = memory.points(12.0)
    assert kept.x_m == pytest.approx(1.3)


def test_hits_are_placed_from_the_pose_estimate():
    memory = ScanMemory(cell_m=0.1, memory_s=1.0)
    memory.add(scan(0.0, [1.0, math.inf, math.inf, math.inf]), Pose(2.0, 1.0, math.pi / 2))
    (p,) = memory.points(0.0)
    assert (p.x_m, p.y_m) == pytest.approx((2.0, 2.0))


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="cell_m"):
        ScanMemory(0.0, 1.0)


def test_a_field_of_views_hits_lie_along_its_own_beams():
    from apf_mj.control.perception import scan_points
    from apf_mj.sim.sensors.lidar import beam_angles

    # 270 degrees, 5 beams: -135, -67.5, 0, 67.5, 135 degrees from the robot's heading
    fov = Scan(0.0, beam_angles(5, 270.0), [1.0, math.inf, 2.0, math.inf, 1.0], 0.1, 3.5)
    points = scan_points(fov, Pose(1.0, 0.0, math.pi / 2), 0.0)
    c = math.sqrt(0.5)
    assert [(p.x_m, p.y_m) for p in points] == [
        pytest.approx((1.0 + c, -c)), pytest.approx((1.0, 2.0)), pytest.approx((1.0 - c, -c))]


def test_what_a_partial_field_of_view_cannot_see_is_recalled():
    """A 270-degree lidar ahead: a hit remembered behind the robot (in the blind quarter) and
    one nearer than the least range are recalled; one in view (the scan sees it) or beyond the
    reach is not; a whole turn recalls only the near one."""
    memory = ScanMemory(cell_m=0.05, memory_s=3.0)
    memory.add_points([(-0.5, 0.0), (1.0, 0.0), (0.05, 0.0), (-3.0, 0.0)], 0.0)
    fov = math.radians(270.0)
    n = 271
    partial = Scan(1.0, [-fov / 2 + fov * i / (n - 1) for i in range(n)], [math.inf] * n, 0.1,
                   3.5)
    seen = memory.unseen(partial, Pose(0.0, 0.0, 0.0), reach_m=1.5)
    assert sorted((round(p.x_m, 3), round(p.y_m, 3)) for p in seen) == [(-0.5, 0.0), (0.05, 0.0)]
    # turned round, the robot sees behind it and no longer sees ahead
    seen = memory.unseen(partial._replace(t_s=1.0), Pose(0.0, 0.0, math.pi), reach_m=1.5)
    assert sorted(round(p.x_m, 3) for p in seen) == [0.05, 1.0]
    whole = scan(1.0, [math.inf] * 8)
    assert [round(p.x_m, 3) for p in memory.unseen(whole, Pose(0.0, 0.0, 0.0), 1.5)] == [0.05]
    # forgotten after memory_s
    assert memory.unseen(partial._replace(t_s=3.5), Pose(0.0, 0.0, 0.0), 1.5) == ()


def test_a_field_of_view_off_centre_and_a_mounted_sensor():
    """Beams from 0 to 270 degrees (not centred on ahead) and a sensor mounted 0.2 m ahead,
    turned by 90 degrees: what is seen is judged in the sensor's own frame."""
    memory = ScanMemory(cell_m=0.05, memory_s=3.0)
    # seen from the sensor at (0.2, 0) turned to +y: +y is bearing 0, -x bearing 90 degrees,
    # -y bearing 180, +x bearing 270 (= -90): the blind quarter, bearings 270 to 360, is the
    # world's +x +y quarter round the sensor
    memory.add_points([(0.2, 1.0), (1.2, 0.5), (1.2, -0.5)], 0.0)
    fov = math.radians(270.0)
    n = 271
    scan_off = Scan(1.0, [fov * i / (n - 1) for i in range(n)], [math.inf] * n, 0.1, 3.5,
                    mount_x_m=0.2, mount_yaw_rad=math.pi / 2)
    seen = memory.unseen(scan_off, Pose(0.0, 0.0, 0.0), reach_m=2.0)
    # (0.2, 1.0): bearing 0, in view; (1.2, 0.5): bearing -63 degrees, blind; (1.2, -0.5):
    # bearing 243 degrees, in view
    assert [(round(p.x_m, 3), round(p.y_m, 3)) for p in seen] == [(1.2, 0.5)]
    assert scan_off.origin_xy(Pose(1.0, 1.0, math.pi / 2)) == pytest.approx((1.0, 1.2))
