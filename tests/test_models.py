"""The MJCF files: they load alone, name every element, and match paper B's dimensions."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from helpers import unnamed_elements

from apf_mj.sim import names
from apf_mj.sim.robot import robot_handles

ROBOT_XML = names.robot_model_path("ddmr_xl430")
SCENE_XML = names.scene_model_path("ddmr_xl430")
#: Every robot file and every scene: each must open alone and name every element.
MODEL_FILES = sorted(names.MODELS_DIR.glob("*/*.xml"))



def test_every_robot_has_its_file():
    for robot in names.ROBOT_NAMES:
        assert names.robot_model_path(robot) in MODEL_FILES


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_file_loads_alone_without_warnings(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 100)
    assert data.warning.number.sum() == 0


@pytest.mark.parametrize("path", MODEL_FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_element_is_named(path):
    assert unnamed_elements(path) == []


def test_dimensions_match_paper_b():
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    h = robot_handles(model)
    assert h.wheel_radius_m * 2 == pytest.approx(0.068)
    assert h.wheel_separation_m == pytest.approx(0.163)
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.BASE_BODY)
    assert model.body_subtreemass[base] == pytest.approx(1.0, abs=0.1)
    # the footprint holds the chassis corners and the wheels
    assert 0.09 < h.footprint_radius_m < 0.12


def test_casters_are_frictionless_and_symmetric():
    model = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    front = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "front_caster")
    rear = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "rear_caster")
    for g in (front, rear):
        assert model.geom_condim[g] == 1  # normal force only: no bias on turning
        assert model.geom_priority[g] >= 1  # its condim wins over the floor's
    assert model.geom_pos[front][0] == pytest.approx(-model.geom_pos[rear][0])
    assert model.geom_pos[front][1] == 0.0 and model.geom_pos[rear][1] == 0.0


def test_ten_seconds_of_any_commands_raise_no_warning():
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    lim = model.actuator_ctrlrange[0, 1]
    for _ in range(int(10.0 / 0.05)):
        data.ctrl[:] = rng.uniform(-3 * lim, 3 * lim, size=2)  # beyond the range on purpose
        mujoco.mj_step(model, data, round(0.05 / model.opt.timestep))
    assert data.warning.number.sum() == 0
    assert np.all(np.isfinite(data.qpos))
    # still upright on the floor
    assert abs(data.qpos[2] - 0.034) < 0.005
    quat = data.qpos[3:7]
    tilt = 2 * math.asin(min(1.0, math.hypot(quat[1], quat[2])))
    assert tilt < math.radians(10)


def test_integrator_is_implicitfast_for_the_stiff_servo_damping():
    model = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


@pytest.mark.parametrize("path", sorted(names.MODELS_DIR.glob("*/scene.xml")),
                         ids=lambda p: p.parent.name)
def test_contacts_creep_little_under_a_sideways_push(path):
    """Elliptic cones with a high impratio: at rest the robot does not drift, and a sideways push
    of a fifth of its friction limit moves it less than half a millimetre in 2 s (pyramidal
    cones creep twice as far for the same cost)."""
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.impratio >= 5
    base = model.body(names.BASE_BODY).id
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 400)  # settle on the floor
    start = data.qpos[:2].copy()
    mujoco.mj_step(model, data, 400)
    assert np.linalg.norm(data.qpos[:2] - start) < 1e-6
    weight_n = float(model.body_subtreemass[base]) * 9.81
    data.xfrc_applied[base, 1] = 0.2 * weight_n  # friction coefficient 1: a fifth of the limit
    start = data.qpos[:2].copy()
    mujoco.mj_step(model, data, 400)
    assert abs(data.qpos[1] - start[1]) < 5e-4
