"""waffle_pi, the TurtleBot3 Waffle Pi-like robot: its file keeps the contract, is read as the
Waffle Pi's published figures, carries the XM430-W210's servo exactly as apply_motor writes
it, drives as Eq. 7 says, and reaches a paper B world that fits it with apf_robust."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.worlds.assess import NoPathError, assess
from apf_mj.experiments.worlds.families import FAR_COURSE_M
from apf_mj.experiments.worlds.robots import robot_facts
from apf_mj.sim import names
from apf_mj.sim.actuators import servo_parameters
from apf_mj.sim.motors import apply_motor, get_motor, servo_gains
from apf_mj.sim.robot_contract import check_robot_file
from apf_mj.sim.robots import resolve_robot
from apf_mj.sim.scene import build_world
from apf_mj.tools.robot_card import TOLERANCE, robot_card

ROBOT = "waffle_pi"
MOTOR = "xm430_w210_12v"
# ROBOTIS e-Manual, TurtleBot3 specifications (Waffle Pi); turtlebot3_bringup's waffle_pi.yaml
RADIUS_M, TRACK_M, MASS_KG = 0.033, 0.287, 1.8
LENGTH_M, WIDTH_M, HEIGHT_M = 0.281, 0.306, 0.141
TOP_SPEED_MPS, TOP_YAW_RATE_RADPS = 0.26, 1.82
LIDAR_HEIGHT_M, LIDAR_X_M = 0.132, -0.064  # turtlebot3_waffle_pi.urdf.xacro: scan_joint


def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(model, kind, name)
    assert index >= 0, name
    return index


def test_it_is_a_built_in_that_keeps_the_contract():
    assert ROBOT in names.ROBOT_NAMES
    model = resolve_robot(ROBOT)
    assert model.builtin and model.path == str(names.robot_model_path(ROBOT))
    assert check_robot_file(model.path).nu == 2


def test_the_testbed_reads_the_waffle_pi_s_figures():
    world = build_world(ROBOT)
    h, model = world.handles, world.model
    assert h.wheel_radius_m == pytest.approx(RADIUS_M)
    assert h.wheel_separation_m == pytest.approx(TRACK_M)
    assert model.body_subtreemass[h.base_body] == pytest.approx(MASS_KG)
    assert h.lidar_site >= 0 and model.site_bodyid[h.lidar_site] == h.base_body
    assert h.lidar_height_m == pytest.approx(LIDAR_HEIGHT_M)
    assert h.lidar_mount == pytest.approx((LIDAR_X_M, 0.0, 0.0))
    gyro = _id(model, mujoco.mjtObj.mjOBJ_SENSOR, names.GYRO_SENSOR)
    assert model.sensor_objid[gyro] == _id(model, mujoco.mjtObj.mjOBJ_SITE, names.BASE_SITE)
    assert h.motor_name == MOTOR and h.motor == get_motor(MOTOR)
    assert (h.servo.unit_rpm, h.servo.limit_units) == (0.229, 330)
    # the top speeds are the specifications' 0.26 m/s and 1.82 rad/s (the Velocity Limit's)
    top = h.top_wheel_radps * h.wheel_radius_m
    assert top == pytest.approx(TOP_SPEED_MPS, rel=0.01)
    assert top / h.half_track_m == pytest.approx(TOP_YAW_RATE_RADPS, rel=0.01)
    # the footprint: the chassis, centred behind the axle, inside the 281 x 306 mm outline
    assert h.footprint_offset_m == pytest.approx(-0.064)
    assert 0.5 * LENGTH_M < h.footprint_radius_m < 0.5 * math.hypot(LENGTH_M, WIDTH_M)


def test_its_overall_size_is_the_published_one():
    model = mujoco.MjModel.from_xml_path(str(names.scene_model_path(ROBOT)))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    base = _id(model, mujoco.mjtObj.mjOBJ_BODY, names.BASE_BODY)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0:
            continue  # the floor
        # each geom's axis-aligned box in the world (the robot stands unturned)
        rbound = model.geom_aabb[g, 3:]
        centre = data.geom_xpos[g] + data.geom_xmat[g].reshape(3, 3) @ model.geom_aabb[g, :3]
        half = np.abs(data.geom_xmat[g].reshape(3, 3)) @ rbound
        lo, hi = np.minimum(lo, centre - half), np.maximum(hi, centre + half)
    size = hi - lo
    assert size == pytest.approx([LENGTH_M, WIDTH_M, HEIGHT_M], abs=0.003)
    assert model.body_subtreemass[base] == pytest.approx(MASS_KG)


def test_the_servos_are_apply_motor_s_xm430():
    model = mujoco.MjModel.from_xml_path(str(names.robot_model_path(ROBOT)))
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path(ROBOT)))
    apply_motor(spec, MOTOR)
    written = spec.compile()
    want = servo_gains(get_motor(MOTOR))
    for name in (names.LEFT_ACTUATOR, names.RIGHT_ACTUATOR):
        a = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        b = _id(written, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        got = servo_parameters(model, a)
        for field in ("stall_torque_nm", "velocity_gain_nms", "back_emf_damping_nms",
                      "armature_kgm2", "time_constant_s", "ctrl_limit_radps"):
            assert getattr(got, field) == pytest.approx(getattr(want, field), rel=1e-6), field
        for array in ("actuator_gainprm", "actuator_biasprm", "actuator_dynprm",
                      "actuator_ctrlrange", "actuator_forcerange"):
            np.testing.assert_allclose(getattr(model, array)[a], getattr(written, array)[b],
                                       rtol=1e-6, atol=1e-12, err_msg=array)
        for array in ("actuator_dyntype", "actuator_gaintype", "actuator_biastype",
                      "actuator_trntype", "actuator_actearly"):
            assert getattr(model, array)[a] == getattr(written, array)[b], array


def test_the_casters_are_frictionless_and_carry_a_third_of_the_weight():
    model = mujoco.MjModel.from_xml_path(str(names.scene_model_path(ROBOT)))
    casters = [_id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{side}_caster") for side in ("left",
                                                                                    "right")]
    for g in casters:
        assert model.geom_condim[g] == 1 and model.geom_priority[g] >= 1
        assert not model.geom_friction[g].any()
        assert model.geom_pos[g][0] == pytest.approx(-0.177)  # behind the axle
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 400)  # settle
    force, load, total = np.zeros(6), 0.0, 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, force)
        total += force[0]
        if {data.contact[i].geom1, data.contact[i].geom2} & set(casters):
            load += force[0]
    assert total == pytest.approx(MASS_KG * 9.81, rel=1e-3)
    assert 0.3 < load / total < 0.42  # 0.064 / 0.177 of the weight


def test_its_drives_are_within_one_percent_of_eq_7():
    card = robot_card(ROBOT, duration_s=1.5)
    assert [d.name for d in card.drives] == ["straight", "spin", "circle"]
    for d in card.drives:
        assert abs(d.error) <= TOLERANCE and d.passed, d
    straight = card.drives[0]
    assert straight.expected == pytest.approx(
        straight.command_rpm[0] * 2 * math.pi / 60 * RADIUS_M * (1.5 - 0.5))
    assert card.effective_track_m == pytest.approx(TRACK_M, rel=TOLERANCE)


def test_apf_robust_reaches_paper_b_s_first_world_without_touching_the_post():
    from apf_mj.experiments.runner import run_scenario

    scenario = load_scenario("paper_b_env1", [f"robot={ROBOT}", "controller.map=known"],
                             controller="apf_robust")
    summary = run_scenario(scenario).summary
    summary = summary if isinstance(summary, dict) else summary.to_dict()
    assert summary["reached"] and summary["failure"] is None
    assert summary["collisions"] == 0 and summary["min_clearance_m"] > 0.1


def test_the_worlds_size_it_and_tell_which_paper_b_worlds_fit_it():
    facts = robot_facts(ROBOT)
    assert facts.goal_tolerance_m == 0.2 and FAR_COURSE_M[ROBOT] == (6.0, 15.0)
    assert facts.top_speed_mps == pytest.approx(TOP_SPEED_MPS, rel=0.01)
    assert facts.lidar_height_m == pytest.approx(LIDAR_HEIGHT_M)
    assess(load_scenario("paper_b_env1", [f"robot={ROBOT}"]), turn_in_place=True)
    # environment 4's first post, 0.2 m ahead, is inside the chassis' swing
    with pytest.raises(NoPathError, match="start"):
        assess(load_scenario("paper_b_env4", [f"robot={ROBOT}"]), turn_in_place=True)
