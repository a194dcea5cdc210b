"""The robot in the MCAP log: its body from the model's geoms, the ghost of the estimate."""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from apf_mj.outputs.mcap_log import write_mcap
from apf_mj.outputs.mcap_robot import (
    BASE_FRAME,
    GHOST_ENTITY,
    ODOM_FRAME,
    ROBOT_ENTITY,
    RobotPart,
    add_robot,
    robot_parts,
)
from apf_mj.outputs.record import RunRecord, record_from_run
from apf_mj.sim import names

#: (robot, scenario, duration): both robot models, short runs.
ROBOTS = (
    ("ddmr_xl430", "scenarios/paper_b_env1.toml", 2.0),
    ("castor_wmr", "scenarios/paper_a_person.toml", 1.0),
)


def _protobuf_messages(path: Path) -> dict[str, list[Any]]:
    """The decoded messages of the protobuf topics, per topic, in file order."""
    out: dict[str, list[Any]] = defaultdict(list)
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, decoded in reader.iter_decoded_messages(
            topics=["/tf", "/scene"], log_time_order=False
        ):
            out[channel.topic].append(decoded)
    return dict(out)


@pytest.fixture(scope="module", params=ROBOTS, ids=[r for r, _, _ in ROBOTS])
def robot_log(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
              ) -> tuple[RunRecord, dict[str, list[Any]]]:
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario

    robot, scenario, duration = request.param
    record = record_from_run(run_scenario(load_scenario(scenario, [f"duration_s={duration}"])))
    assert record.world.robot == robot
    path = tmp_path_factory.mktemp("mcap") / "run.mcap"
    counts = write_mcap(path, record)
    assert counts["/scene"] == 1  # the robot is published once, not every tick
    return record, _protobuf_messages(path)


def _rotate(q: Any, v: np.ndarray) -> np.ndarray:
    """``v`` rotated by the quaternion ``q`` (a protobuf Quaternion or (w, x, y, z))."""
    w, x, y, z = (q.w, q.x, q.y, q.z) if hasattr(q, "w") else q
    u = np.array([x, y, z])
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def _primitives(entity: Any) -> list[tuple[str, Any]]:
    return ([("cube", c) for c in entity.cubes] + [("cylinder", c) for c in entity.cylinders]
            + [("sphere", s) for s in entity.spheres])


def test_the_scene_draws_the_robot_in_its_frames(
    robot_log: tuple[RunRecord, dict[str, list[Any]]],
) -> None:
    record, messages = robot_log
    tf_frames = {t.child_frame_id for m in messages["/tf"] for t in m.transforms}
    assert {BASE_FRAME, ODOM_FRAME} <= tf_frames
    drawn = 0
    for update in messages["/scene"]:
        robots = [e for e in update.entities if e.id in (ROBOT_ENTITY, GHOST_ENTITY)]
        if not robots:
            continue
        drawn += 1
        by_id = {e.id: e for e in robots}
        assert set(by_id) == {ROBOT_ENTITY, GHOST_ENTITY}
        body, ghost = by_id[ROBOT_ENTITY], by_id[GHOST_ENTITY]
        assert body.frame_id == BASE_FRAME and ghost.frame_id == ODOM_FRAME
        assert body.frame_locked and ghost.frame_locked
        for entity in (body, ghost):
            assert len(entity.cubes) + len(entity.cylinders) >= 1
            assert {m.key: m.value for m in entity.metadata}["robot"] == record.world.robot
        # the ghost is the same body, translucent
        assert [(k, p.pose, p.size) for k, p in _primitives(ghost)] == [
            (k, p.pose, p.size) for k, p in _primitives(body)]
        assert all(p.color.a < 1.0 for _, p in _primitives(ghost))
        assert all(p.color.a == 1.0 for _, p in _primitives(body))
    assert drawn == 1


def test_the_body_is_every_visible_geom_of_the_robot(
    robot_log: tuple[RunRecord, dict[str, list[Any]]],
) -> None:
    """Wheels on the axle (the base frame), at the track's half-width; casters and the chassis
    from the model, hidden geoms left out, material colours shown."""
    record, messages = robot_log
    model, handles = record.world.model, record.world.handles
    parts = robot_parts(model, handles.base_body)
    (update,) = messages["/scene"]
    body = next(e for e in update.entities if e.id == ROBOT_ENTITY)
    assert len(_primitives(body)) == len(parts)
    by_name = defaultdict(list)
    for part in parts:
        by_name[mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, part.geom)].append(part)
    assert "floor" not in by_name and not any(n.startswith("obstacle_") for n in by_name)
    assert all(int(model.geom_group[p.geom]) <= 2 for p in parts)
    for side, sign in ((names.LEFT_WHEEL_GEOM, 1.0), (names.RIGHT_WHEEL_GEOM, -1.0)):
        (tyre,) = by_name[side]  # an ellipsoid: a scaled sphere
        radius = handles.wheel_radius_m
        assert tyre.shape == "sphere" and sorted(tyre.size)[1:] == pytest.approx([2 * radius] * 2)
        x, y, z = tyre.position
        assert (x, z) == pytest.approx((0.0, 0.0), abs=1e-9)
        assert y == pytest.approx(sign * handles.half_track_m)
        # its flat axis lies along the axle (y)
        axis = _rotate(tyre.orientation, np.eye(3)[int(np.argmin(tyre.size))])
        assert abs(axis[1]) == pytest.approx(1.0)
    (chassis,) = by_name["chassis"]
    chassis_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "chassis")
    assert chassis.shape == "cube"
    assert chassis.size == pytest.approx(2 * model.geom_size[chassis_geom])
    material = int(model.geom_matid[chassis_geom])
    expected = model.mat_rgba[material] if material >= 0 else model.geom_rgba[chassis_geom]
    assert chassis.rgba == pytest.approx(expected.tolist())
    if record.world.robot == "castor_wmr":
        assert chassis.rgba[:3] != (0.5, 0.5, 0.5)  # the material's yellow, not the default grey
        assert "castor_wheel_contact" not in by_name  # group 3: hidden in MuJoCo too
        assert by_name["castor_wheel_tread"][0].shape == "cylinder"
    else:
        assert {"front_caster", "rear_caster"} <= set(by_name)
        assert by_name["front_caster"][0].shape == "sphere"
    # every primitive stays inside the footprint circle, seen from above
    reach = handles.footprint_radius_m + 1e-6
    for part in parts:
        assert math.hypot(part.position[0] - handles.footprint_offset_m, part.position[1]) < reach


_MODEL = """
<mujoco>
  <asset>
    <mesh name="slab" vertex="0 0 0  0.2 0 0  0 0.1 0  0.2 0.1 0
                              0 0 0.05  0.2 0 0.05  0 0.1 0.05  0.2 0.1 0.05"/>
    <material name="red" rgba="1 0 0 1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="elsewhere" pos="1 1 0"><geom type="box" size=".1 .1 .1"/></body>
    <body name="base" pos="0.3 -0.2 0.1" euler="0 0 90">
      <freejoint/>
      <geom name="box" type="box" size="0.1 0.05 0.02" material="red"/>
      <geom name="own_colour" type="box" size="0.1 0.05 0.02" material="red" rgba="0 0 1 1"
            pos="0 0 0.1"/>
      <geom name="capsule" type="capsule" size="0.02 0.05" pos="0.1 0 0" euler="90 0 0"/>
      <geom name="hidden" type="sphere" size="0.01" group="3"/>
      <geom name="clear" type="sphere" size="0.01" rgba="1 1 1 0"/>
      <body name="wheel" pos="0 0.1 0" euler="90 0 0">
        <joint type="hinge"/>
        <geom name="ellipsoid" type="ellipsoid" size="0.03 0.03 0.01"/>
        <geom name="mesh" type="mesh" mesh="slab" pos="0 0 0.2"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def toy() -> tuple[mujoco.MjModel, dict[str, list[RobotPart]]]:
    model = mujoco.MjModel.from_xml_string(_MODEL)
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")
    parts: dict[str, list[RobotPart]] = defaultdict(list)
    for part in robot_parts(model, base):
        parts[mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, part.geom)].append(part)
    return model, dict(parts)


def test_geoms_map_to_primitives_in_the_base_frame(
    toy: tuple[mujoco.MjModel, dict[str, list[RobotPart]]],
) -> None:
    """The base's own pose in the world cancels: poses are relative to the base body."""
    _, parts = toy
    assert list(parts) == ["box", "own_colour", "capsule", "ellipsoid", "mesh"]
    (box,) = parts["box"]
    assert box.shape == "cube" and box.size == pytest.approx((0.2, 0.1, 0.04))
    assert box.position == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert box.orientation == pytest.approx((1.0, 0.0, 0.0, 0.0), abs=1e-12)
    assert box.rgba == (1.0, 0.0, 0.0, 1.0)  # the material's colour
    assert parts["own_colour"][0].rgba == (0.0, 0.0, 1.0, 1.0)  # the geom's own colour wins
    cylinder, end_a, end_b = parts["capsule"]
    assert cylinder.shape == "cylinder" and cylinder.size == pytest.approx((0.04, 0.04, 0.1))
    assert cylinder.position == pytest.approx((0.1, 0.0, 0.0), abs=1e-12)
    assert _rotate(cylinder.orientation, np.array([0.0, 0.0, 1.0])) == pytest.approx(
        [0.0, -1.0, 0.0], abs=1e-12)
    assert (end_a.shape, end_b.shape) == ("sphere", "sphere")
    assert end_a.size == end_b.size == pytest.approx((0.04,) * 3)
    ends = np.array(sorted([end_a.position, end_b.position], key=lambda p: p[1]))
    np.testing.assert_allclose(ends, [(0.1, -0.05, 0.0), (0.1, 0.05, 0.0)], atol=1e-12)
    (ellipsoid,) = parts["ellipsoid"]  # in the wheel body, turned 90 degrees about x
    assert ellipsoid.shape == "sphere" and ellipsoid.size == pytest.approx((0.06, 0.06, 0.02))
    assert ellipsoid.position == pytest.approx((0.0, 0.1, 0.0), abs=1e-12)
    assert _rotate(ellipsoid.orientation, np.array([0.0, 0.0, 1.0])) == pytest.approx(
        [0.0, -1.0, 0.0], abs=1e-12)


def test_a_mesh_is_drawn_as_its_bounding_box(
    toy: tuple[mujoco.MjModel, dict[str, list[RobotPart]]],
) -> None:
    (mesh,) = parts = toy[1]["mesh"]
    assert mesh.shape == "cube" and len(parts) == 1
    signs = np.array(list(np.ndindex(2, 2, 2))) * 2 - 1
    half = 0.5 * np.array(mesh.size)
    corners = np.array([mesh.position + _rotate(mesh.orientation, half * s) for s in signs])
    # the slab's vertices, 0.2 m along the wheel body's z (the base's -y), turned with it
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    assert lo == pytest.approx([0.0, 0.1 - 0.2 - 0.05, 0.0], abs=1e-6)  # float32 vertices
    assert hi == pytest.approx([0.2, 0.1 - 0.2, 0.1], abs=1e-6)


def test_hidden_geoms_and_other_bodies_are_left_out(
    toy: tuple[mujoco.MjModel, dict[str, list[RobotPart]]],
) -> None:
    model, parts = toy
    assert not {"hidden", "clear", "floor"} & set(parts)
    elsewhere = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "elsewhere")
    assert all(int(model.geom_bodyid[p.geom]) != elsewhere for ps in parts.values() for p in ps)


def test_add_robot_and_its_ghost(
    toy: tuple[mujoco.MjModel, dict[str, list[RobotPart]]],
) -> None:
    parts = [p for ps in toy[1].values() for p in ps]
    scene = SceneUpdate()
    body = add_robot(scene, parts, BASE_FRAME, ROBOT_ENTITY, "toy")
    ghost = add_robot(scene, parts, ODOM_FRAME, GHOST_ENTITY, "toy", ghost=True)
    assert [e.id for e in scene.entities] == [ROBOT_ENTITY, GHOST_ENTITY]
    assert (len(body.cubes), len(body.cylinders), len(body.spheres)) == (3, 1, 3)
    (cylinder,) = body.cylinders
    assert cylinder.bottom_scale == cylinder.top_scale == 1.0
    cube = body.cubes[0]
    assert (cube.color.r, cube.color.g, cube.color.b, cube.color.a) == (1.0, 0.0, 0.0, 1.0)
    assert 0.0 < ghost.cubes[0].color.a < 1.0
    assert ghost.frame_id == ODOM_FRAME and ghost.frame_locked
    assert SceneUpdate.FromString(scene.SerializeToString()) == scene
