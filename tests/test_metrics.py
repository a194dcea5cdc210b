"""Ground-truth measures: clearance, contacts as events, yaw, path length."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from apf_mj.control.fields import ObstacleArrays
from apf_mj.control.interface import MapObstacle
from apf_mj.sim.kinematics import wrap_angle
from apf_mj.sim.metrics import (
    ContactMonitor,
    footprint_clearance,
    path_length_m,
    true_pose,
    yaw_from_quat,
)
from apf_mj.sim.scene import build_world, set_start_pose


def clearance_m(x, y, footprint_radius_m, xy, radii):
    """The footprint clearance to circles of centres ``xy`` and ``radii``."""
    return footprint_clearance(x, y, footprint_radius_m,
                               ObstacleArrays(np.asarray(xy).reshape(-1, 2).tolist(),
                                              np.asarray(radii).tolist()))


def test_clearance_is_footprint_to_surface():
    xy = np.array([[1.0, 0.0], [0.0, 2.0]])
    r = np.array([0.1, 0.5])
    assert clearance_m(0.0, 0.0, 0.2, xy, r) == pytest.approx(0.7)
    assert clearance_m(0.0, 0.0, 0.2, np.zeros((0, 2)), np.zeros(0)) == math.inf
    circles = ObstacleArrays(xy.tolist(), r.tolist())
    assert footprint_clearance(0.0, 0.0, 0.2, circles) == pytest.approx(0.7)
    circles.move(0, 0.25, 0.0)
    assert footprint_clearance(0.0, 0.0, 0.2, circles) == pytest.approx(-0.05)  # overlap
    assert footprint_clearance(0.0, 0.0, 0.2, ObstacleArrays()) == math.inf


def test_clearance_of_a_map_of_obstacles():
    """ObstacleArrays from MapObstacles, as a controller's observation holds them."""
    obstacles = (MapObstacle(3.0, 4.0, 1.0), MapObstacle(-1.0, 0.0, 0.25, index=1))
    circles = ObstacleArrays(obstacles)
    assert len(circles) == 2
    assert footprint_clearance(0.0, 0.0, 0.1, circles) == pytest.approx(0.65)
    assert footprint_clearance(3.0, 0.0, 0.1, circles) == pytest.approx(2.9)


def test_clearance_against_closed_form_for_many_obstacles():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-5, 5, size=(200, 2))
    r = rng.uniform(0, 0.3, size=200)
    for x, y in rng.uniform(-5, 5, size=(20, 2)):
        expected = min(math.dist((x, y), c) - rc for c, rc in zip(xy.tolist(), r, strict=True))
        assert clearance_m(x, y, 0.1, xy, r) == pytest.approx(expected - 0.1, abs=1e-12)


def test_yaw_and_wrap():
    for yaw in (-3.0, -1.0, 0.0, 0.5, 3.1):
        q = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        assert yaw_from_quat(*q) == pytest.approx(yaw)
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert -math.pi < wrap_angle(-7.0) <= math.pi


def test_path_length():
    assert path_length_m(np.array([[0, 0], [3, 4], [3, 5]], dtype=float)) == pytest.approx(6.0)
    assert path_length_m(np.zeros((1, 2))) == 0.0


def test_contact_monitor_counts_onsets_not_steps():
    from types import SimpleNamespace

    world = build_world("ddmr_xl430", [SimpleNamespace(x_m=0.3, y_m=0.0, radius_m=0.05,
                                                       height_m=0.3)])
    data = mujoco.MjData(world.model)
    set_start_pose(world, data, 0.0, 0.0, 0.0)
    monitor = ContactMonitor(world.model, world.handles.robot_geoms, world.obstacle_geoms)
    data.ctrl[:] = 4.0
    onsets = 0
    for _ in range(1500):
        mujoco.mj_step(world.model, data)
        onsets += monitor.check(data, float(data.time))
    # it drives into the post and stays pressed against it: one collision, not hundreds
    assert monitor.collisions == 1 == onsets
    assert monitor.first_collision_time_s is not None
    # reset forgets the contact: still pressed against the post, it is a new onset
    monitor.reset()
    assert monitor.collisions == 0 and monitor.first_collision_time_s is None
    mujoco.mj_step(world.model, data)
    assert monitor.check(data, float(data.time)) and monitor.collisions == 1


def test_true_pose_reads_the_free_joint():
    world = build_world("ddmr_xl430")
    data = mujoco.MjData(world.model)
    set_start_pose(world, data, 1.5, -0.5, 2.0)
    x, y, yaw = true_pose(data, world.handles)
    assert (x, y) == (1.5, -0.5)
    assert yaw == pytest.approx(2.0, abs=1e-12)

