"""castor_wmr, paper A's robot: its files load alone, name every element, carry paper A's
geometry, and drive as Eq. 7 says (straight, in place, on circles) with the free castor trailing."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from helpers import fit_circle

from apf_mj.sim import names
from apf_mj.sim.actuators import RPM_TO_RADPS, servo_parameters
from apf_mj.sim.robot import robot_handles
from apf_mj.sim.scene import build_world
from apf_mj.tools.drive import drive

ROBOT = "castor_wmr"
ROBOT_XML = names.robot_model_path(ROBOT)
SCENE_XML = names.scene_model_path(ROBOT)

R = 0.075  # wheel radius, m (paper A)
B = 0.50  # wheel to symmetry axis, m (paper A's b)
D = 0.4  # axle to the control point P, m (paper A's d)
A = 1.0  # axle to the castor's ground contact, m (paper A's a)
V_MAX = 1.0  # m/s (paper A)
OMEGA_MAX = 0.63  # rad/s (paper A, as read in the brief)
RPM_1_MPS = V_MAX / R / RPM_TO_RADPS  # 127.3 rev/min

def _id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(model, kind, name)
    assert index >= 0, name
    return index


def _swivel_qpos(world) -> int:
    return int(
        world.model.jnt_qposadr[_id(world.model, mujoco.mjtObj.mjOBJ_JOINT, "castor_swivel")]
    )


def _after_spin_up(trace, t0=2.0):
    return trace["t_s"] > t0


# loading alone and naming every element: tests/test_models.py checks every model file


def test_robot_is_registered():
    assert ROBOT in names.ROBOT_NAMES


def test_geometry_matches_paper_a():
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    h = robot_handles(model)
    assert h.wheel_radius_m == pytest.approx(R)
    assert h.half_track_m == pytest.approx(B)
    site = _id(model, mujoco.mjtObj.mjOBJ_SITE, names.CONTROL_POINT_SITE)
    assert model.site_bodyid[site] == h.base_body
    np.testing.assert_allclose(model.site_pos[site], [D, 0.0, 0.0], atol=1e-12)
    # the base origin sits on the axle at wheel-centre height
    assert model.body_pos[h.base_body][2] == pytest.approx(R)
    # the castor's wheel touches the floor a ahead of the axle, behind its swivel axis (trail)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    castor = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "castor_wheel_contact")
    swivel = _id(model, mujoco.mjtObj.mjOBJ_JOINT, "castor_swivel")
    assert data.geom_xpos[castor][0] == pytest.approx(A)
    assert data.geom_xpos[castor][2] == pytest.approx(model.geom_size[castor][0])
    np.testing.assert_allclose(model.jnt_axis[swivel], [0, 0, 1])
    trail = data.xanchor[swivel][0] - data.geom_xpos[castor][0]
    assert 0.03 <= trail <= 0.07


def test_mass_and_weight_on_the_castor():
    model = mujoco.MjModel.from_xml_path(str(SCENE_XML))
    data = mujoco.MjData(model)
    base = _id(model, mujoco.mjtObj.mjOBJ_BODY, names.BASE_BODY)
    assert 80.0 <= model.body_subtreemass[base] <= 120.0
    mujoco.mj_step(model, data, 500)  # settle
    castor = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "castor_wheel_contact")
    force = np.zeros(6)
    total = castor_load = 0.0
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, force)
        total += force[0]
        if castor in (data.contact[i].geom1, data.contact[i].geom2):
            castor_load += force[0]
    weight = model.body_subtreemass[base] * -model.opt.gravity[2]
    assert total == pytest.approx(weight, rel=1e-3)
    assert 0.25 <= castor_load / weight <= 0.35
    # centre of mass between the axle and the castor
    assert 0.0 < data.subtree_com[base][0] < A


def test_servo_numerics_and_parameters():
    model = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    h = robot_handles(model)
    assert h.servo.unit_rpm == pytest.approx(0.1)
    assert h.servo.limit_units == 1950
    assert h.servo_limit_radps == pytest.approx(1950 * 0.1 * RPM_TO_RADPS)
    for act in (h.left_actuator, h.right_actuator):
        p = servo_parameters(model, act)
        assert p.ctrl_limit_radps == pytest.approx(h.servo_limit_radps)
        # fast enough for v_max plus turning at omega_max (Eq. 7), limit just above no-load
        assert p.no_load_speed_radps >= (V_MAX + B * OMEGA_MAX) / R
        assert p.no_load_speed_radps == pytest.approx(20.0)
        assert p.no_load_speed_radps < h.servo_limit_radps < 1.05 * p.no_load_speed_radps
        assert p.stall_torque_nm == pytest.approx(15.0)
        assert p.back_emf_damping_nms == pytest.approx(p.stall_torque_nm / 20.0)
        assert 0.03 <= p.time_constant_s <= 0.05
        assert p.armature_kgm2 > 0.0
        # gain = kv + c, bias = -kv on velocity
        assert model.actuator_gainprm[act, 0] == pytest.approx(
            p.velocity_gain_nms + p.back_emf_damping_nms
        )
    # stall torque on both wheels gives a sensible acceleration for the mass
    base = _id(model, mujoco.mjtObj.mjOBJ_BODY, names.BASE_BODY)
    accel = 2 * p.stall_torque_nm / R / model.body_subtreemass[base]
    assert 0.3 * 9.81 <= accel <= 0.5 * 9.81


def test_integrator_time_step_and_contacts():
    model = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    assert model.opt.timestep == pytest.approx(0.005)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    for name in (names.LEFT_WHEEL_GEOM, names.RIGHT_WHEEL_GEOM, "castor_wheel_contact"):
        g = _id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
        assert model.geom_priority[g] == 1
        assert model.geom_condim[g] == 3


@pytest.mark.parametrize("rpm", [50.0, RPM_1_MPS, -RPM_1_MPS], ids=["50rpm", "1mps", "-1mps"])
def test_equal_speeds_drive_straight_with_the_castor_trailing(rpm):
    res = drive(ROBOT, rpm, rpm, 8.0)
    tr = res.loop.trace
    m = _after_spin_up(tr)
    speed = np.polyfit(tr["t_s"][m], tr["x_m"][m], 1)[0]
    commanded = res.summary["commanded_rpm"][0]  # after quantisation to 0.1 rev/min
    assert speed == pytest.approx(commanded * RPM_TO_RADPS * R, rel=0.03)
    distance = abs(tr["x_m"][-1])
    assert np.abs(tr["y_m"]).max() < 0.02 * distance
    assert abs(res.summary["true_pose"][2]) < 0.01
    assert res.summary["failure"] is None
    # the castor swivels to trail its swivel axis: 0 forward, pi backward
    swivel = res.loop.trace.qpos[-1, _swivel_qpos(res.world)]
    trailing = 0.0 if rpm > 0 else math.pi
    assert abs(math.remainder(swivel - trailing, 2 * math.pi)) < 0.02


def test_one_metre_per_second_is_reached():
    res = drive(ROBOT, RPM_1_MPS, RPM_1_MPS, 3.0)
    tr = res.loop.trace
    m = tr["t_s"] > 1.0
    speed = np.polyfit(tr["t_s"][m], tr["x_m"][m], 1)[0]
    assert speed == pytest.approx(V_MAX, rel=0.01)


def test_opposite_speeds_spin_nearly_in_place():
    res = drive(ROBOT, -30.0, 30.0, 8.0)
    tr = res.loop.trace
    assert np.hypot(tr["x_m"], tr["y_m"]).max() < 0.02
    m = _after_spin_up(tr)
    rate = np.polyfit(tr["t_s"][m], np.unwrap(tr["heading_rad"])[m], 1)[0]
    expected = res.summary["commanded_rpm"][1] * RPM_TO_RADPS * R / B  # Eq. 7 with v = 0
    assert rate == pytest.approx(expected, rel=0.03)
    assert rate > 0  # right wheel forward: counter-clockwise


@pytest.mark.parametrize(
    ("left", "right"), [(40.0, 80.0), (RPM_1_MPS, 60.0)], ids=["40-80rpm", "1mps-60rpm"]
)
def test_unequal_speeds_trace_the_circle_of_eq_7(left, right):
    res = drive(ROBOT, left, right, 20.0)
    tr = res.loop.trace
    m = _after_spin_up(tr)
    _, cy, radius = fit_circle(tr["x_m"][m], tr["y_m"][m])
    wl, wr = res.summary["commanded_rpm"]
    expected = B * (wr + wl) / abs(wr - wl)  # R = b (phi_r + phi_l) / (phi_r - phi_l)
    assert radius == pytest.approx(expected, rel=0.05)
    assert math.copysign(1.0, cy) == math.copysign(1.0, wr - wl)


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
    assert abs(data.qpos[2] - R) < 0.005
    quat = data.qpos[3:7]
    tilt = 2 * math.asin(min(1.0, math.hypot(quat[1], quat[2])))
    assert tilt < math.radians(2)


def test_scene_builder_composes_a_world_around_it():
    world = build_world(ROBOT)
    h = world.handles
    assert h.wheel_radius_m == pytest.approx(R)
    assert h.half_track_m == pytest.approx(B)
    castor = _id(world.model, mujoco.mjtObj.mjOBJ_GEOM, "castor_wheel_contact")
    assert castor in h.robot_geoms
    # the circle is centred mid-length, ahead of the axle, and reaches the castor (a = 1 m), the
    # fork tips and the rear body
    assert 0.2 < h.footprint_offset_m < 0.5
    assert 1.0 - h.footprint_offset_m < h.footprint_radius_m < 0.9
    assert h.footprint_radius_m > math.hypot(h.footprint_offset_m, 0.54)  # the tyres' outer edge
