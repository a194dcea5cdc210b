"""World composition: obstacles are real geoms, moving ones mocap; reuse and per-run settings."""

from __future__ import annotations

from types import SimpleNamespace

import mujoco
import pytest

from apf_mj.errors import UsageError
from apf_mj.sim import names
from apf_mj.sim.scene import WorldCache, build_world, configure, set_start_pose


def _obstacle(**kw):
    base = dict(x_m=1.0, y_m=0.0, radius_m=0.0, height_m=0.3)
    base.update(kw)
    return SimpleNamespace(**base)


def test_obstacles_are_named_colliding_geoms_and_points_become_posts():
    world = build_world("ddmr_xl430", [_obstacle(), _obstacle(x_m=2.0, radius_m=0.3)])
    m = world.model
    assert len(world.obstacle_geoms) == 2
    for g in world.obstacle_geoms:
        assert m.geom_contype[g] and m.geom_conaffinity[g]
    assert m.geom_size[world.obstacle_geoms[0], 0] == pytest.approx(names.POINT_OBSTACLE_RADIUS_M)
    assert m.geom_size[world.obstacle_geoms[1], 0] == pytest.approx(0.3)
    assert world.obstacle_mocap == (-1, -1)


def test_moving_obstacles_are_mocap_bodies():
    world = build_world("ddmr_xl430", [_obstacle(), _obstacle(path=((0.0, 1.0),), speed_mps=1.5)])
    assert world.model.nmocap == 1
    assert world.obstacle_mocap == (-1, 0)


def test_configure_sets_friction_on_wheels_and_floor_and_the_time_step():
    world = build_world("ddmr_xl430")
    configure(world, 0.25, 0.004)
    m = world.model
    for name in (names.LEFT_WHEEL_GEOM, names.RIGHT_WHEEL_GEOM, names.FLOOR_GEOM):
        gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        assert m.geom_friction[gid, 0] == 0.25
    assert m.opt.timestep == 0.004
    reloaded = mujoco.MjModel.from_xml_string(world.to_xml())
    assert reloaded.opt.timestep == 0.004
    assert reloaded.geom_friction[world.floor_geom, 0] == 0.25


def test_start_pose():
    world = build_world("ddmr_xl430")
    data = mujoco.MjData(world.model)
    set_start_pose(world, data, 1.0, -2.0, 1.0)
    from apf_mj.sim.metrics import true_pose

    assert true_pose(data, world.handles) == pytest.approx((1.0, -2.0, 1.0))


def test_cache_keys_on_what_needs_a_recompilation():
    cache = WorldCache(max_size=2)
    a = cache.get("ddmr_xl430", [_obstacle()], (1.5, 0.0), 0.1)
    assert cache.get("ddmr_xl430", [_obstacle()], (1.5, 0.0), 0.1) is a
    b = cache.get("ddmr_xl430", [_obstacle(x_m=1.1)], (1.5, 0.0), 0.1)
    assert b is not a and len(cache) == 2
    cache.get("ddmr_xl430", [], (1.5, 0.0), 0.1)
    assert len(cache) == 2  # bounded


def test_unknown_robot():
    builtins = ", ".join(map(repr, names.ROBOT_NAMES))  # 'ddmr_xl430', 'castor_wmr', ...
    with pytest.raises(UsageError, match=f"robot: expected one of {builtins} "
                       "or an MJCF file .*, got 'tank'"):
        build_world("tank")


@pytest.mark.parametrize("robot", names.ROBOT_NAMES)
def test_sleeping_is_on_and_leaves_the_robot_trajectory_bitwise_unchanged(robot):
    """Sleeping spares MuJoCo static geoms; the robot's actuated tree must never sleep, even
    parked: the same commands give the same qpos, bit for bit, with the flag on and off."""
    import numpy as np

    world = build_world(robot, [_obstacle(x_m=3.0, radius_m=0.2)])
    m = world.model
    sleep = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    assert m.opt.enableflags & sleep
    policy = mujoco.mjtSleepPolicy
    never = {int(policy.mjSLEEP_AUTO_NEVER), int(policy.mjSLEEP_NEVER)}
    assert {int(p) for p in m.tree_sleep_policy} <= never
    runs = []
    for flags in (m.opt.enableflags, m.opt.enableflags & ~sleep):
        m.opt.enableflags = flags
        d = mujoco.MjData(m)
        qpos = []
        for k in range(900):  # turn, stand still long enough to fall asleep, then drive
            d.ctrl[:] = (2.0, 1.0) if k < 300 else ((0.0, 0.0) if k < 600 else (3.0, 3.0))
            mujoco.mj_step(m, d)
            qpos.append(d.qpos.copy())
        runs.append(np.array(qpos))
        assert d.ntree_awake == m.ntree
    m.opt.enableflags |= sleep
    assert np.array_equal(runs[0], runs[1])
