"""The Dynamixel-like servo: quantisation, limits, torque envelope and response."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from apf_mj.sim import actuators as act
from apf_mj.sim import names


def test_quantisation_is_in_units_of_0229_rpm():
    for rpm in (0.0, 0.1, 0.229, 1.0, 15.0, -7.7, 30.3):
        cmd = act.quantize_velocity(rpm * act.RPM_TO_RADPS)
        assert cmd.units == round(rpm / 0.229)
        assert cmd.rpm == pytest.approx(cmd.units * 0.229)
        assert abs(cmd.rpm - rpm) <= 0.229 / 2 + 1e-12


def test_command_above_the_limit_is_capped_at_it():
    for rpm in (60.69, 61.0, 100.0, 1e6):
        assert act.quantize_velocity(rpm * act.RPM_TO_RADPS).units == 265
        assert act.quantize_velocity(-rpm * act.RPM_TO_RADPS).units == -265
    assert act.quantize_velocity(265 * 0.229 * act.RPM_TO_RADPS).rpm == pytest.approx(60.685)
    assert act.quantize_velocity(float("nan")).units == 0


def test_model_carries_the_documented_parameters():
    model = mujoco.MjModel.from_xml_path(str(names.robot_model_path("ddmr_xl430")))
    for name in (names.LEFT_ACTUATOR, names.RIGHT_ACTUATOR):
        aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
        p = act.servo_parameters(model, aid)
        assert p.stall_torque_nm == pytest.approx(act.STALL_TORQUE_NM)
        assert p.back_emf_damping_nms == pytest.approx(act.BACK_EMF_DAMPING_NMS, rel=1e-3)
        assert p.armature_kgm2 == pytest.approx(act.REFLECTED_INERTIA_KGM2, rel=0.01)
        assert p.time_constant_s == pytest.approx(act.SERVO_TIME_CONSTANT_S)
        assert p.velocity_gain_nms == pytest.approx(act.SERVO_VELOCITY_GAIN_NMS)
        assert p.ctrl_limit_radps == pytest.approx(265 * 0.229 * act.RPM_TO_RADPS, rel=1e-3)
        assert p.no_load_speed_radps == pytest.approx(57 * act.RPM_TO_RADPS, rel=1e-3)
        # gain = kv + c: back-EMF feed-forward, no steady-state error without load
        assert model.actuator_gainprm[aid, 0] == pytest.approx(
            p.velocity_gain_nms + p.back_emf_damping_nms, rel=1e-3)


def _lifted_robot():
    """The robot held in the air (base welded to the world): wheels spin without load."""
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    spec.option.gravity = [0, 0, 0]
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_no_load_speed_and_torque_envelope():
    model, data = _lifted_robot()
    data.ctrl[:] = 10.0  # beyond the limit: the model clamps ctrl to its range
    peak = 0.0
    for _ in range(1000):  # 2 s
        mujoco.mj_step(model, data)
        peak = max(peak, float(np.abs(data.actuator_force).max()))
    speed = data.qvel[6:8]
    # a command above the no-load speed saturates at the motor's no-load speed
    assert speed == pytest.approx(act.NO_LOAD_SPEED_RPM * act.RPM_TO_RADPS, rel=0.005)
    assert peak <= act.STALL_TORQUE_NM + 1e-9
    # total torque at speed obeys the speed-torque line: tau_motor - c*omega
    net = data.actuator_force[0] - act.BACK_EMF_DAMPING_NMS * speed[0]
    assert net <= act.STALL_TORQUE_NM * (1 - speed[0] / act.NO_LOAD_SPEED_RPM
                                         / act.RPM_TO_RADPS) + 1e-6


def test_tracks_a_command_below_no_load_speed_without_error_and_with_finite_response():
    model, data = _lifted_robot()
    target = 30 * act.RPM_TO_RADPS
    data.ctrl[:] = target
    speeds = []
    for _ in range(500):
        mujoco.mj_step(model, data)
        speeds.append(data.qvel[6])
    speeds = np.array(speeds)
    assert speeds[-1] == pytest.approx(target, rel=1e-3)
    t63 = (np.argmax(speeds >= 0.632 * target) + 1) * model.opt.timestep
    # first-order filter (15 ms) plus the rotor's inertia: finite, not instantaneous, and fast
    assert act.SERVO_TIME_CONSTANT_S * 0.8 <= t63 <= 0.1
    assert np.all(speeds <= target * 1.02)  # no large overshoot
    assert math.isfinite(speeds.sum())


def test_quantize_units_rounds_ties_away_from_zero_and_clamps():
    unit = act.VELOCITY_UNIT_RPM * act.RPM_TO_RADPS
    assert act.quantize_units(0.0, unit, 265) == 0
    assert act.quantize_units(2.4 * unit, unit, 265) == 2
    assert act.quantize_units(2.6 * unit, unit, 265) == 3
    assert act.quantize_units(-2.6 * unit, unit, 265) == -3
    assert act.quantize_units(2.5 * unit * (1 + 1e-12), unit, 265) == 3
    assert act.quantize_units(-2.5 * unit * (1 + 1e-12), unit, 265) == -3
    assert act.quantize_units(300 * unit, unit, 265) == 265
    assert act.quantize_units(-1e300, unit, 265) == -265
    assert act.quantize_units(50 * unit, unit, 40) == 40
    for stop in (math.nan, math.inf, -math.inf):  # a non-finite command is a stop
        assert act.quantize_units(stop, unit, 265) == 0


def test_the_servo_object_reports_its_unit_limit_and_present_velocity():
    servo = act.VelocityServo()
    assert servo.unit_rpm == 0.229 and servo.limit_units == 265
    assert servo.unit_radps == pytest.approx(0.229 * act.RPM_TO_RADPS)
    assert servo.limit_radps == pytest.approx(265 * 0.229 * act.RPM_TO_RADPS)
    cmd = servo.command(10.0 * act.RPM_TO_RADPS)
    assert cmd == (44, 44 * servo.unit_radps, 44 * 0.229)
    assert servo.units(10.0 * act.RPM_TO_RADPS) == 44
    # Present Velocity: the measured speed to the nearest unit, in rev/min
    assert servo.present_rpm(10.0 * act.RPM_TO_RADPS) == pytest.approx(44 * 0.229)
    assert servo.present_rpm(-0.4 * servo.unit_radps) == 0.0
    assert servo.present_rpm(-0.6 * servo.unit_radps) == pytest.approx(-0.229)
    narrow = act.VelocityServo(unit_rpm=0.5, limit_units=10)
    assert narrow.command(100.0).units == 10 and narrow.command(100.0).rpm == 5.0
