"""Ground-truth measures: clearance, contacts as events, yaw, path length."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from apf_mj.metrics import (
    ClearanceMeter,
    ContactMonitor,
    clearance_m,
    path_length_m,
    wrap_angle,
    yaw_from_quat,
)
from apf_mj.scene import build_world, set_start_pose


def test_clearance_is_footprint_to_surface():
    xy = np.array([[1.0, 0.0], [0.0, 2.0]])
    r = np.array([0.1, 0.5])
    assert clearance_m(0.0, 0.0, 0.2, xy, r) == pytest.approx(0.7)
    assert clearance_m(0.0, 0.0, 0.2, np.zeros((0, 2)), np.zeros(0)) == math.inf
    meter = ClearanceMeter(0.2, xy, r)
    assert meter(0.0, 0.0) == pytest.approx(0.7)
    meter.move(0, 0.25, 0.0)
    assert meter(0.0, 0.0) == pytest.approx(-0.05)


def test_many_obstacles_take_the_vectorised_path_with_the_same_answer():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-5, 5, size=(200, 2))
    r = rng.uniform(0, 0.3, size=200)
    meter = ClearanceMeter(0.1, xy, r)
    for x, y in rng.uniform(-5, 5, size=(20, 2)):
        assert meter(x, y) == pytest.approx(clearance_m(x, y, 0.1, xy, r))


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
