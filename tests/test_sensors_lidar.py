"""The 2D lidar against closed form: a wall's range, open space, a rotated box's shadow; seeded
noise and dropout; scans at their rate, in the observation and the trace."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from apf_mj.control.interface import Command
from apf_mj.experiments.scenario import parse_scenario
from apf_mj.sim.config import loop_config
from apf_mj.sim.driver import run_loop
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.sensors.lidar import LidarSpec, beam_angles

STILL = Command(left_radps=0.0, right_radps=0.0)
LIDAR_X = -0.02  # the ddmr_xl430's lidar site, ahead of the base origin


def _scenario(obstacles: str, extra: str = "") -> object:
    text = f"""
name = "lidar-test"
robot = "ddmr_xl430"
duration_s = 0.5
[goal]
x_m = -3.0
y_m = 3.0
[sensors.lidar]
enabled = true
{extra}
{obstacles}
"""
    return parse_scenario(text, "lidar-test.toml")


def _scans(scenario, spec: LidarSpec | None = None):
    world = WorldCache().get(scenario.robot, scenario.obstacles,
                             (scenario.goal.x_m, scenario.goal.y_m), scenario.goal.tolerance_m)
    config = loop_config(scenario)
    if spec is not None:
        config = dataclasses.replace(config, lidar=spec)
    seen = []

    def still(obs):
        if obs.scan is not None:
            seen.append(obs.scan)
        return STILL

    result = run_loop(world, config, still)
    assert result.measures["failure"] is None
    assert len(seen) == len(result.trace.scans)
    return result.trace.scans


WALL = """
[[obstacles]]
shape = "wall"
x_m = 1.025
y_m = -1.0
x2_m = 1.025
y2_m = 1.0
thickness_m = 0.05
height_m = 0.5
"""


def test_a_wall_ahead_reads_its_distance_within_three_sigma_and_nothing_behind():
    scans = _scans(_scenario(WALL))
    scan = scans[0]
    expected = 1.0 - LIDAR_X  # the wall's near face is at x = 1.0
    sigma = 0.01 + 0.01 * expected
    assert len(scan.ranges_m) == 360 and scan.angles_rad[0] == 0.0
    assert abs(scan.ranges_m[0] - expected) < 3 * sigma
    assert scan.ranges_m[180] == math.inf  # open space behind
    # beams that meet the wall at an angle read the slant distance
    slant = expected / math.cos(scan.angles_rad[20])
    assert abs(scan.ranges_m[20] - slant) < 3 * (0.01 + 0.01 * slant)


def test_scans_come_at_their_rate_stamped_with_their_time():
    scans = _scans(_scenario(WALL))
    assert [round(s.t_s, 6) for s in scans] == [0.0, 0.2, 0.4]  # 5 Hz over 0.5 s


def test_a_rotated_box_shadows_exactly_the_beams_its_corners_predict():
    cx, cy, sx, sy, yaw = 1.2, 0.3, 0.4, 0.2, 0.5
    box = f"""
[[obstacles]]
shape = "box"
x_m = {cx}
y_m = {cy}
size_x_m = {sx}
size_y_m = {sy}
yaw_rad = {yaw}
height_m = 0.5
"""
    exact = LidarSpec(noise_std_m=0.0, noise_range_fraction=0.0)
    scan = _scans(_scenario(box), exact)[0]
    c, s = math.cos(yaw), math.sin(yaw)
    corners = [(cx + c * u - s * v - LIDAR_X, cy + s * u + c * v)
               for u in (-sx / 2, sx / 2) for v in (-sy / 2, sy / 2)]
    bearings = [math.atan2(y, x) for x, y in corners]
    lo, hi = min(bearings), max(bearings)
    margin = math.radians(0.3)
    for a, r in zip(scan.angles_rad, scan.ranges_m, strict=True):
        b = math.remainder(a, 2 * math.pi)
        if lo + margin < b < hi - margin:
            assert math.isfinite(r), math.degrees(b)
        elif b < lo - margin or b > hi + margin:
            assert r == math.inf, math.degrees(b)


def test_noise_is_seeded_and_has_the_stated_spread():
    spec = LidarSpec(noise_std_m=0.02, noise_range_fraction=0.0)
    sc = _scenario(WALL)
    a = np.concatenate([s.ranges_m[:1] for s in _scans(sc.replace(["duration_s=20"]), spec)])
    b = np.concatenate([s.ranges_m[:1] for s in _scans(sc.replace(["duration_s=20"]), spec)])
    assert np.array_equal(a, b)
    assert len(a) == 101 and abs(np.std(a) - 0.02) < 0.006 and abs(np.mean(a) - 1.02) < 0.008


def test_dropout_drops_about_the_stated_fraction():
    spec = LidarSpec(noise_std_m=0.0, noise_range_fraction=0.0, dropout_fraction=0.5)
    scans = _scans(_scenario(WALL).replace(["duration_s=10"]), spec)
    front = np.array([s.ranges_m[i] for s in scans for i in range(-40, 41)])
    assert 0.35 < np.mean(front == math.inf) < 0.65


@pytest.mark.parametrize("far", [3.6, 10.0])
def test_beyond_range_max_is_inf(far):
    wall = WALL.replace("1.025", str(far + 0.025))
    assert _scans(_scenario(wall))[0].ranges_m[0] == math.inf


def test_casting_only_the_beams_that_can_meet_an_obstacle_gives_the_same_scan():
    import mujoco

    from apf_mj.sim.scene import set_start_pose
    from apf_mj.sim.sensors.lidar import Lidar

    scenario = _scenario(WALL + """
[[obstacles]]
x_m = -1.0
y_m = 1.0
radius_m = 0.1
height_m = 0.5
[[obstacles]]
shape = "box"
x_m = -0.5
y_m = -2.0
size_x_m = 1.0
size_y_m = 0.3
yaw_rad = 0.7
""")
    world = WorldCache().get(scenario.robot, scenario.obstacles,
                             (scenario.goal.x_m, scenario.goal.y_m), 0.1)
    h = world.handles
    data = mujoco.MjData(world.model)
    from apf_mj.control.fields import ObstacleArrays
    from apf_mj.sim.scene import map_obstacles

    truth = ObstacleArrays(map_obstacles(world))
    for x, y, heading in [(0.0, 0.0, 0.0), (0.3, -0.4, 2.0), (-0.6, 0.5, -1.0),
                          (0.8, 0.0, 3.0)]:
        set_start_pose(world, data, x, y, heading)
        scans = []
        for cull in (False, True):
            lidar = Lidar(world.model, h.lidar_site, h.base_body, h.lidar_mount, LidarSpec(),
                          0.02, np.random.default_rng(7))
            lidar.attach(data)
            scans.append(lidar.scan(data, 0.0, truth if cull else None))
            if cull:
                assert lidar.beams_cast < 360  # the shortcut did something
        np.testing.assert_array_equal(scans[0].ranges_m, scans[1].ranges_m)


# --- a field of view short of a turn -----------------------------------------------------------

EXACT = """
noise_std_m = 0.0
noise_range_fraction = 0.0
"""
POST_BEHIND = """
[[obstacles]]
x_m = -1.0
y_m = 0.0
radius_m = 0.1
height_m = 0.5
"""


def test_fov_270_with_an_odd_count_has_its_middle_beam_ahead_and_its_ends_at_135_degrees():
    scan = _scans(_scenario(WALL, EXACT + "fov_deg = 270\nbeams = 271\n"))[0]
    a = np.asarray(scan.angles_rad)
    assert len(a) == len(scan.ranges_m) == 271
    assert a[135] == 0.0 and a[0] == -0.75 * math.pi and a[-1] == 0.75 * math.pi
    np.testing.assert_allclose(np.diff(a), math.radians(1.0), rtol=0, atol=1e-12)
    expected = 1.0 - LIDAR_X  # the wall's near face, straight ahead
    assert abs(scan.ranges_m[135] - expected) < 1e-6
    slant = expected / math.cos(a[155])  # 20 degrees to the left
    assert abs(scan.ranges_m[155] - slant) < 1e-6
    assert scan.ranges_m[0] == scan.ranges_m[-1] == math.inf  # the ends look back, at nothing
    assert (scan.angle_min_rad, scan.angle_max_rad) == (-0.75 * math.pi, 0.75 * math.pi)
    assert abs(scan.angle_increment_rad - math.radians(1.0)) < 1e-12
    assert not scan.full_turn and abs(scan.fov_rad - 1.5 * math.pi) < 1e-12


@pytest.mark.parametrize(("fov", "seen"), [(270, False), (360, True)])
def test_a_post_behind_is_seen_only_by_a_full_turn(fov, seen):
    scan = _scans(_scenario(POST_BEHIND, EXACT + f"fov_deg = {fov}\n"))[0]
    ranges = np.asarray(scan.ranges_m)
    assert bool(np.isfinite(ranges).any()) is seen
    if seen:  # the beam straight behind reads the post's near face
        assert abs(ranges[180] - (1.0 + LIDAR_X - 0.1)) < 1e-6


def test_a_full_turn_keeps_todays_angles_and_no_beam_twice():
    for beams in (360, 7):
        a = beam_angles(beams, 360.0)
        assert np.array_equal(a, np.arange(beams) * (2.0 * math.pi / beams))
    scan = _scans(_scenario(WALL))[0]  # fov_deg left at its default
    assert np.array_equal(scan.angles_rad, np.arange(360) * (2.0 * math.pi / 360))
    assert scan.full_turn and scan.fov_rad == 2.0 * math.pi and scan.angle_min_rad == 0.0
    assert abs(scan.angle_increment_rad - math.radians(1.0)) < 1e-12


def test_beam_angles_of_a_field_of_view():
    a = beam_angles(4, 90.0)  # an even count: no beam straight ahead, symmetric about it
    np.testing.assert_allclose(a, np.radians([-45.0, -15.0, 15.0, 45.0]), rtol=0, atol=1e-15)
    assert np.array_equal(a, -a[::-1])
    assert np.array_equal(beam_angles(1, 270.0), [0.0])
    for bad in (0.0, 361.0):
        with pytest.raises(ValueError, match="fov_deg"):
            beam_angles(10, bad)


@pytest.mark.parametrize(("fov", "beams"), [(270.0, 271), (90.0, 31), (350.0, 351), (200.0, 2)])
def test_the_shortcut_gives_the_same_scan_with_a_field_of_view(fov, beams):
    import mujoco

    from apf_mj.control.fields import ObstacleArrays
    from apf_mj.sim.scene import map_obstacles, set_start_pose
    from apf_mj.sim.sensors.lidar import Lidar

    scenario = _scenario(WALL + POST_BEHIND + """
[[obstacles]]
shape = "box"
x_m = -0.5
y_m = -2.0
size_x_m = 1.0
size_y_m = 0.3
yaw_rad = 0.7
""")
    world = WorldCache().get(scenario.robot, scenario.obstacles,
                             (scenario.goal.x_m, scenario.goal.y_m), 0.1)
    h = world.handles
    data = mujoco.MjData(world.model)
    truth = ObstacleArrays(map_obstacles(world))
    spec = LidarSpec(beams=beams, fov_deg=fov)
    culled = 0
    # headings that put the post and the box across the view's back edge (+-pi) and its sides
    for x, y, heading in [(0.0, 0.0, 0.0), (0.3, -0.4, 2.0), (-0.6, 0.5, -1.0),
                          (0.0, 0.0, 3.0), (0.0, -0.5, -2.4), (-0.3, 0.0, 1.6)]:
        set_start_pose(world, data, x, y, heading)
        scans = []
        for cull in (False, True):
            lidar = Lidar(world.model, h.lidar_site, h.base_body, h.lidar_mount, spec, 0.02,
                          np.random.default_rng(7))
            lidar.attach(data)
            scans.append(lidar.scan(data, 0.0, truth if cull else None))
            culled += beams - lidar.beams_cast if cull else 0
        np.testing.assert_array_equal(scans[0].ranges_m, scans[1].ranges_m)
    assert culled > 0 or beams < 10  # the shortcut did something (two beams: each may hit)
