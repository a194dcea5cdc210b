"""Robot geometry and limits come from the model, not from constants typed twice."""

from __future__ import annotations

import math

import mujoco
import pytest

from apf_mj.sim import names
from apf_mj.sim.actuators import NO_LOAD_SPEED_RPM, RPM_TO_RADPS, servo_parameters
from apf_mj.sim.robot import footprint_radius_m, robot_handles


def test_handles_of_ddmr_xl430(empty_world):
    h = empty_world.handles
    assert h.wheel_radius_m == pytest.approx(0.034)
    assert h.half_track_m == pytest.approx(0.0815)
    assert h.servo_limit_radps == pytest.approx(265 * 0.229 * RPM_TO_RADPS)
    assert h.servo.unit_rpm == pytest.approx(0.229) and h.servo.limit_units == 265
    # the chassis box corner (0.08, 0.065) is the farthest point seen from above
    assert h.footprint_radius_m == pytest.approx(math.hypot(0.08, 0.065), abs=1e-9)
    model = empty_world.model
    names_of = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in h.robot_geoms}
    assert names_of == {"chassis", "front_caster", "rear_caster", "left_wheel_tire",
                        "right_wheel_tire"}


def test_footprint_follows_the_model():
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    chassis = next(g for g in spec.geoms if g.name == "chassis")
    chassis.size = [0.2, 0.065, 0.025]
    model = spec.compile()
    h = robot_handles(model)
    assert h.footprint_radius_m == pytest.approx(math.hypot(0.2, 0.065), abs=1e-9)
    assert footprint_radius_m(model, h.robot_geoms, h.base_body) == h.footprint_radius_m


def test_footprint_of_an_ellipsoid_tyre_is_its_outer_edge():
    """The tyres are ellipsoids lying on their side: their reach is the wheel's centre plus the
    half-width across, or the radius along, whichever corner is farther."""
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    chassis = next(g for g in spec.geoms if g.name == "chassis")
    chassis.size = [0.01, 0.01, 0.01]
    for caster in (g for g in spec.geoms if g.name.endswith("caster")):
        caster.size = [0.001, 0, 0]
    model = spec.compile()
    h = robot_handles(model)
    tyre = model.geom(names.LEFT_WHEEL_GEOM)
    assert tyre.type[0] == mujoco.mjtGeom.mjGEOM_ELLIPSOID
    # the ellipse x^2/a^2 + (y - c)^2/w^2 = 1 (a: radius, w: half-width, c: wheel centre)
    a, w, c = 0.034, 0.002, 0.0815
    reach = max(math.hypot(a * math.cos(t), c + w * math.sin(t))
                for t in (i * math.pi / 20000 for i in range(20001)))
    assert h.footprint_radius_m == pytest.approx(reach, abs=2e-5)
    assert c + w < h.footprint_radius_m < math.hypot(a, c + w)


def test_servo_numerics_are_read_from_the_model():
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    limit = next(n for n in spec.numerics if n.name == names.SERVO_LIMIT_NUMERIC)
    limit.data = [100.0]
    h = robot_handles(spec.compile())
    assert h.servo.limit_units == 100
    assert h.servo_limit_radps == pytest.approx(100 * 0.229 * RPM_TO_RADPS)


def test_top_wheel_speed_is_the_no_load_speed_under_the_register_limit(empty_world):
    h = empty_world.handles
    p = servo_parameters(empty_world.model, h.left_actuator)
    assert h.top_wheel_radps == pytest.approx(p.stall_torque_nm / p.back_emf_damping_nms)
    assert h.top_wheel_radps == pytest.approx(NO_LOAD_SPEED_RPM * RPM_TO_RADPS, rel=1e-3)
    assert h.top_wheel_radps < h.servo_limit_radps
    assert h.top_wheel_radps == min(h.servo_limit_radps, p.no_load_speed_radps)


def test_a_low_register_limit_is_the_top_wheel_speed():
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    limit = next(n for n in spec.numerics if n.name == names.SERVO_LIMIT_NUMERIC)
    limit.data = [100.0]  # 22.9 rev/min, under the motor's 57
    h = robot_handles(spec.compile())
    assert h.top_wheel_radps == h.servo_limit_radps == pytest.approx(100 * 0.229 * RPM_TO_RADPS)


def test_without_back_emf_the_register_limit_is_the_top_wheel_speed():
    model = mujoco.MjModel.from_xml_path(str(names.robot_model_path("ddmr_xl430")))
    model.dof_damping[:] = 0.0
    h = robot_handles(model)
    assert h.top_wheel_radps == h.servo_limit_radps


def test_the_slower_wheel_sets_the_top_wheel_speed():
    model = mujoco.MjModel.from_xml_path(str(names.robot_model_path("ddmr_xl430")))
    h = robot_handles(model)
    right_joint = model.jnt_dofadr[model.actuator_trnid[h.right_actuator, 0]]
    model.dof_damping[right_joint] *= 2.0  # the right motor reaches half the speed
    slow = robot_handles(model)
    assert slow.top_wheel_radps == pytest.approx(h.top_wheel_radps / 2)


def test_castor_wmr_limits():
    from apf_mj.sim.scene import build_world

    h = build_world("castor_wmr").handles
    assert h.top_wheel_radps <= h.servo_limit_radps
    p = servo_parameters(build_world("castor_wmr").model, h.left_actuator)
    assert h.top_wheel_radps == pytest.approx(min(h.servo_limit_radps, p.no_load_speed_radps))


def test_a_missing_element_is_named():
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    spec.delete(next(s for s in spec.sensors if s.name == names.GYRO_SENSOR))
    with pytest.raises(KeyError, match="gyro"):
        robot_handles(spec.compile())


@pytest.mark.parametrize("robot", ["ddmr_xl430", "castor_wmr"])
def test_a_robot_with_one_wheel_a_side_turns_with_its_wheels_spacing(robot):
    """Without the effective_track_m numeric the effective track is the wheels' spacing, the
    same float (the two-wheel robots' runs are bit for bit what they were)."""
    model = mujoco.MjModel.from_xml_path(str(names.robot_model_path(robot)))
    h = robot_handles(model)
    assert not h.skid_steer and h.chained_joints == ()
    assert h.effective_half_track_m == h.half_track_m
    assert h.effective_track_m == h.wheel_separation_m
    tyres = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in h.tyre_geoms}
    assert tyres == {names.LEFT_WHEEL_GEOM, names.RIGHT_WHEEL_GEOM}


def test_the_effective_track_numeric_is_read_and_used_by_the_loop(tmp_path):
    from apf_mj.sim.config import LoopConfig
    from apf_mj.sim.scene import build_world
    from apf_mj.sim.simulation import Simulation

    text = names.robot_model_path("ddmr_xl430").read_text(encoding="utf-8")
    marker = '<numeric name="servo_velocity_unit_rpm"'
    assert marker in text
    path = tmp_path / "wide.xml"
    path.write_text(text.replace(marker, '<numeric name="effective_track_m" data="0.2"/>\n    '
                                 + marker), encoding="utf-8")
    world = build_world(str(path))
    h = world.handles
    assert h.effective_half_track_m == pytest.approx(0.1) and h.half_track_m == pytest.approx(
        0.0815)
    sim = Simulation.from_world(world, LoopConfig(duration_s=0.1))
    sim.reset()
    assert sim.task.robot.half_track_m == pytest.approx(0.1)
    assert sim.adapter.half_track_m == pytest.approx(0.1)


@pytest.mark.parametrize(("robot", "half_length", "half_width"), [
    ("jackal", 0.254, 0.215),  # Clearpath's 0.508 x 0.430 m over the bumpers
    ("ddmr_xl430", 0.080, 0.0835),
])
def test_the_footprint_rectangle_is_the_outline_seen_from_above(robot, half_length, half_width):
    model = mujoco.MjModel.from_xml_path(str(names.robot_model_path(robot)))
    h = robot_handles(model)
    assert h.footprint_half_length_m == pytest.approx(half_length, abs=5e-4)
    assert h.footprint_half_width_m == pytest.approx(half_width, abs=5e-4)
    # both hold the robot: the rectangle lies within the square round the circle
    assert max(half_length, half_width) <= h.footprint_radius_m + 1e-9


def test_the_footprint_rectangle_follows_a_turned_box_and_a_standing_cylinder():
    """A box turned by 30 degrees spans |c| a + |s| b along x; a vertical cylinder its radius."""
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    chassis = next(g for g in spec.geoms if g.name == "chassis")
    chassis.size = [0.3, 0.1, 0.02]
    chassis.quat = [math.cos(math.pi / 12), 0.0, 0.0, math.sin(math.pi / 12)]
    model = spec.compile()
    h = robot_handles(model)
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    pos = model.geom("chassis").pos
    assert h.footprint_half_width_m == pytest.approx(abs(pos[1]) + s * 0.3 + c * 0.1, abs=1e-9)
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    chassis = next(g for g in spec.geoms if g.name == "chassis")
    chassis.type = mujoco.mjtGeom.mjGEOM_CYLINDER
    chassis.size = [0.25, 0.02, 0.0]
    model = spec.compile()
    h = robot_handles(model)
    assert h.footprint_half_width_m == pytest.approx(0.25 + abs(model.geom("chassis").pos[1]),
                                                     abs=1e-9)
