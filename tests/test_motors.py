"""Wheel motors: each shipped motor's servo against closed form, the registry, motors in models."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

import apf_mj
from apf_mj.errors import MotorError, RobotModelError, UsageError
from apf_mj.sim import actuators as act
from apf_mj.sim import motors, names
from apf_mj.sim.actuators import RPM_TO_RADPS
from apf_mj.sim.config import LoopConfig
from apf_mj.sim.odometry import Odometry
from apf_mj.sim.robot import robot_handles
from apf_mj.sim.sensors.encoders import encoder_counts
from apf_mj.sim.sensors.suite import Sensors

SHIPPED = tuple(motors.SHIPPED)
DOCS = Path(__file__).resolve().parent.parent / "docs" / "motors.md"

#: Two wheels on hinges of the world body, nothing else: no gravity, no contact, no base to
#: react on, so each wheel obeys J dw/dt = servo force - c w alone.
_HARNESS = """
<mujoco>
  <option timestep="0.0001" integrator="implicitfast" gravity="0 0 0"/>
  <worldbody>
    <body name="left_wheel_link">
      <joint name="left_wheel" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
    </body>
    <body name="right_wheel_link" pos="0 0.2 0">
      <joint name="right_wheel" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
    </body>
  </worldbody>
  <actuator>
    <general name="left_servo" joint="left_wheel"/>
    <general name="right_servo" joint="right_wheel"/>
  </actuator>
</mujoco>
"""
_WHEEL_INERTIA_KGM2 = 1e-5


def _harness(name: str) -> tuple[mujoco.MjModel, mujoco.MjData, motors.Motor]:
    spec = mujoco.MjSpec.from_string(_HARNESS)
    motor = motors.apply_motor(spec, name)
    model = spec.compile()
    return model, mujoco.MjData(model), motor


def _run(model: mujoco.MjModel, data: mujoco.MjData, ctrl: float, duration_s: float
         ) -> tuple[np.ndarray, float]:
    """The left wheel's speed each step and the largest servo force, for a step to ``ctrl``."""
    data.ctrl[:] = ctrl
    speeds, peak = [], 0.0
    for _ in range(int(round(duration_s / model.opt.timestep))):
        mujoco.mj_step(model, data)
        speeds.append(float(data.qvel[0]))
        peak = max(peak, float(np.abs(data.actuator_force).max()))
    return np.array(speeds), peak


# --- each shipped motor against closed form ------------------------------------------------

@pytest.mark.parametrize("name", SHIPPED)
def test_a_command_beyond_the_limit_turns_the_wheel_at_the_lower_of_limit_and_no_load(name):
    model, data, motor = _harness(name)
    speeds, peak = _run(model, data, 10.0 * motor.limit_radps, 1.0)  # ctrlrange clamps it
    cap = min(motor.limit_radps, motor.wheel_no_load_speed_radps)
    assert speeds[-1] == pytest.approx(cap, rel=1e-3)
    assert motor.top_wheel_radps == pytest.approx(cap, rel=1e-12)
    assert peak <= motor.wheel_stall_torque_nm + 1e-9


@pytest.mark.parametrize("name", SHIPPED)
def test_without_a_command_limit_the_wheel_stops_at_the_no_load_speed(name):
    model, data, motor = _harness(name)
    model.actuator_ctrlrange[:] = [-1e3, 1e3]
    speeds, peak = _run(model, data, 100.0, 1.0)
    assert speeds[-1] == pytest.approx(motor.wheel_no_load_speed_radps, rel=1e-3)
    assert peak == pytest.approx(motor.wheel_stall_torque_nm, rel=1e-12)  # saturated at stall


@pytest.mark.parametrize("name", SHIPPED)
def test_the_servo_force_is_the_loop_clamped_at_the_stall_torque(name):
    model, data, motor = _harness(name)
    kv, c = motor.velocity_gain_nms, motor.back_emf_damping_nms
    stall = motor.wheel_stall_torque_nm
    for command, speed in ((0.1, 0.0), (0.5, 0.45), (1.0, 0.0), (1.0, -1.0), (-1.0, 0.2)):
        u, w = command * motor.limit_radps, speed * motor.limit_radps
        data.act[:] = u  # the filter at rest on its command
        data.ctrl[:] = u
        data.qvel[:] = w
        mujoco.mj_forward(model, data)
        want = min(stall, max(-stall, (kv + c) * u - kv * w))
        assert data.actuator_force[0] == pytest.approx(want, rel=1e-9, abs=1e-12)
        assert data.qfrc_passive[0] == pytest.approx(-c * w, rel=1e-9, abs=1e-12)
    data.act[:] = data.ctrl[:] = motor.limit_radps  # a blocked wheel at full command: stall
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)
    assert data.actuator_force[0] == pytest.approx(stall, rel=1e-12)


@pytest.mark.parametrize("name", SHIPPED)
def test_a_small_step_follows_the_loops_first_order_response(name):
    model, data, motor = _harness(name)
    tau1 = motor.time_constant_s
    inertia = motor.reflected_inertia_kgm2 + _WHEEL_INERTIA_KGM2
    tau2 = inertia / (motor.velocity_gain_nms + motor.back_emf_damping_nms)  # the inner loop
    u = 0.2 * motor.top_wheel_radps
    speeds, peak = _run(model, data, u, 6.0 * tau1)
    assert peak < motor.wheel_stall_torque_nm  # unsaturated: the linear closed form holds
    t = (np.arange(len(speeds)) + 1) * model.opt.timestep
    closed = u * (1.0 - (tau1 * np.exp(-t / tau1) - tau2 * np.exp(-t / tau2)) / (tau1 - tau2))
    assert np.max(np.abs(speeds - closed)) <= 0.01 * u
    t63 = t[np.argmax(speeds >= (1 - math.exp(-1)) * u)]
    assert tau1 <= t63 <= tau1 + 2.0 * tau2 + 2 * model.opt.timestep
    assert np.all(speeds <= u * (1 + 1e-6))  # no overshoot


@pytest.mark.parametrize("name", SHIPPED)
def test_the_encoder_counts_its_counts_per_revolution_and_the_command_its_units(name):
    motor = motors.get_motor(name)
    n = motor.counts_per_rev
    assert encoder_counts(2 * math.pi, 32, counts_per_rev=n) == n
    assert encoder_counts(-4 * math.pi, 32, counts_per_rev=n) == -2 * n
    assert encoder_counts(2 * math.pi * (1 - 0.5 / n), 32, counts_per_rev=n) == n - 1
    odometry = Odometry(0.05, 0.3, "encoders", 32, counts_per_rev=n)
    odometry.reset(0.0, 0.0, 0.0, 0, 0)
    assert odometry.update(n, n, 0.0, 0.02) == pytest.approx((2 * math.pi * 0.05,) * 2)
    servo = motor.servo()
    assert servo.command(1e3).units == motor.limit_units
    assert servo.command(-1e3).radps == pytest.approx(-motor.limit_radps)
    assert servo.command(3.4 * motor.unit_radps).units == 3


def test_the_gear_ratio_takes_motor_shaft_figures_to_the_wheel():
    generic = motors.get_motor("generic_dc_geared")
    assert generic.figures_at == "motor"
    assert generic.wheel_no_load_speed_radps == pytest.approx(200 * RPM_TO_RADPS)
    assert generic.wheel_stall_torque_nm == pytest.approx(0.06 * 50 * 0.7)
    assert generic.reflected_inertia_kgm2 == pytest.approx(1e-6 * 50**2)
    assert generic.counts_per_rev == 64 * 50
    same_at_output = dataclasses.replace(
        generic, figures_at="output", stall_torque_nm=generic.wheel_stall_torque_nm,
        no_load_speed_radps=generic.wheel_no_load_speed_radps, gear_efficiency=1.0)
    a, b = motors.servo_gains(same_at_output), motors.servo_gains(generic)
    for field in dataclasses.fields(act.ServoParameters):
        assert getattr(a, field.name) == pytest.approx(getattr(b, field.name), rel=1e-12)


def test_the_xm430_is_the_e_manuals():
    xm = motors.get_motor("xm430_w210_12v")
    assert (xm.stall_torque_nm, xm.no_load_speed_radps / RPM_TO_RADPS, xm.voltage_v) == (
        3.0, pytest.approx(77.0), 12.0)
    assert (xm.gear_ratio, xm.unit_rpm, xm.limit_units, xm.counts_per_rev) == (
        212.6, 0.229, 330, 4096)
    # its Velocity Limit (75.6 rev/min) is under the no-load speed: the register caps it
    assert xm.top_wheel_radps == xm.limit_radps == pytest.approx(330 * 0.229 * RPM_TO_RADPS)


# --- the built-in robots are unchanged -----------------------------------------------------

def test_the_xl430_motor_is_todays_servo_exactly():
    xl = motors.get_motor("xl430_w250_11v1")
    assert motors.DEFAULT_MOTOR == "xl430_w250_11v1"
    assert xl.stall_torque_nm == act.STALL_TORQUE_NM == 1.4
    assert xl.no_load_speed_radps == act.NO_LOAD_SPEED_RPM * RPM_TO_RADPS
    assert xl.gear_ratio == act.GEAR_RATIO and xl.figures_at == "output"
    assert (xl.unit_rpm, xl.limit_units) == (act.VELOCITY_UNIT_RPM, act.VELOCITY_LIMIT_UNITS)
    assert xl.counts_per_rev == 4096
    assert xl.time_constant_s == act.SERVO_TIME_CONSTANT_S
    assert xl.velocity_gain_nms == act.SERVO_VELOCITY_GAIN_NMS
    assert xl.back_emf_damping_nms == act.BACK_EMF_DAMPING_NMS
    assert xl.reflected_inertia_kgm2 == act.REFLECTED_INERTIA_KGM2


@pytest.mark.parametrize("robot,motor,figures", [
    ("ddmr_xl430", "xl430_w250_11v1", (1.4, 2.0, 0.2345, 0.005, 0.015, 6.355, 2.2345)),
    ("castor_wmr", "castor_drive_24v", (15.0, 20.0, 0.75, 0.045, 0.04, 20.420352248333657,
                                        20.75)),
])
def test_the_built_in_robots_name_their_motor_and_keep_their_figures(robot, motor, figures):
    model = mujoco.MjModel.from_xml_path(str(names.robot_model_path(robot)))
    h = robot_handles(model)
    assert (h.motor_name, h.motor) == (motor, motors.get_motor(motor))
    motors.check_model_motor(model, command_limit_radps=h.servo_limit_radps)  # within 1 %
    for actuator in (h.left_actuator, h.right_actuator):
        p = act.servo_parameters(model, actuator)
        got = (p.stall_torque_nm, p.velocity_gain_nms, p.back_emf_damping_nms, p.armature_kgm2,
               p.time_constant_s, p.ctrl_limit_radps, float(model.actuator_gainprm[actuator, 0]))
        assert got == figures  # the file's own numbers, bit for bit (tests/test_golden.py)


def test_a_robot_file_without_a_motor_gets_the_xl430():
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    spec.delete(spec.text(names.MOTOR_TEXT))
    model = spec.compile()
    assert motors.model_motor_name(model) is None
    h = robot_handles(model)
    assert h.motor_name == motors.DEFAULT_MOTOR
    motors.check_model_motor(model)  # nothing to hold it to


# --- motors in robot files -----------------------------------------------------------------

def _ddmr_naming(motor: str) -> mujoco.MjSpec:
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    spec.text(names.MOTOR_TEXT).data = motor
    return spec


def test_an_unknown_motor_is_one_line_naming_the_file_and_the_element():
    model = _ddmr_naming("xm430_w21_12v").compile()
    with pytest.raises(RobotModelError) as caught:
        robot_handles(model, source="my_robot.xml")
    text = str(caught.value)
    assert isinstance(caught.value, UsageError) and "\n" not in text
    assert text.startswith("my_robot.xml: text 'motor': expected the name of a motor (one of "
                           "'xl430_w250_11v1', 'xm430_w210_12v', ")
    assert text.endswith("got 'xm430_w21_12v' (did you mean 'xm430_w210_12v'?)")


def test_a_robot_file_is_held_to_the_motor_it_names():
    spec = _ddmr_naming("xm430_w210_12v")  # the XL430's actuators still
    with pytest.raises(RobotModelError, match=r"^my_robot\.xml: actuator 'left_servo': expected "
                                              r"motor 'xm430_w210_12v''s servo .*: force range "
                                              r"\(the stall torque\) 3, got 1\.4$"):
        motors.check_model_motor(spec.compile(), source="my_robot.xml")
    motors.apply_motor(spec, "xm430_w210_12v")
    model = spec.compile()
    motors.check_model_motor(model, source="my_robot.xml")
    h = robot_handles(model)
    assert h.motor_name == "xm430_w210_12v"
    assert h.servo.limit_units == 265  # the file's register numeric is the robot's setting
    spec.delete(next(n for n in spec.numerics if n.name == names.SERVO_LIMIT_NUMERIC))
    assert robot_handles(spec.compile()).servo.limit_units == 330  # else the motor's default


def test_a_world_with_a_motor_of_its_own_counts_and_drives_by_it():
    """The generic motor (3200 counts per revolution) on paper B's robot: the encoders count
    its counts, the odometry and the controller's RobotInfo use them."""
    from apf_mj.sim.scene import build_world
    from apf_mj.sim.simulation import robot_info
    from apf_mj.tools.drive import ConstantWheels, encoder_path_length_m, run_loop

    world = build_world("ddmr_xl430")
    spec = mujoco.MjSpec.from_string(world.xml)
    spec.delete(next(n for n in spec.numerics if n.name == names.SERVO_LIMIT_NUMERIC))
    spec.delete(next(n for n in spec.numerics if n.name == names.SERVO_UNIT_NUMERIC))
    motors.apply_motor(spec, "generic_dc_geared")
    model = spec.compile()
    world = dataclasses.replace(world, model=model, handles=robot_handles(model))
    assert robot_info(world).encoder_counts_per_rev == 3200
    assert world.handles.servo.unit_rpm == 0.1
    speed = 20 * RPM_TO_RADPS
    loop = run_loop(world, LoopConfig(duration_s=1.0), ConstantWheels(speed, speed))
    tr, m = loop.trace, loop.measures
    s_enc = encoder_path_length_m(tr["left_counts"], tr["right_counts"], 32,
                                  world.handles.wheel_radius_m, 3200)
    # a hard start slips a little (0.9 %); 4096 counts per revolution would claim 28 % more
    assert s_enc == pytest.approx(m["path_length_m"], rel=0.02)
    assert m["odometry_error_m"] < 0.02 * m["path_length_m"]
    assert int(tr["left_counts"][-1]) == pytest.approx(speed * 0.95 * 3200 / (2 * math.pi),
                                                       rel=0.05)


def test_sensors_read_the_motors_counts():
    spec = mujoco.MjSpec.from_file(str(names.robot_model_path("ddmr_xl430")))
    motors.apply_motor(spec, "generic_dc_geared")
    model = spec.compile()
    h = robot_handles(model)
    data = mujoco.MjData(model)
    data.qpos[h.left_qpos], data.qpos[h.right_qpos] = 2 * math.pi, -math.pi
    sensors = Sensors(model, h, LoopConfig(duration_s=1.0), 0.02)
    sensors.start(data, 0.0)
    assert (sensors.left_counts, sensors.right_counts) == (3200, -1600)


def test_apply_motor_names_a_registered_motor_in_the_spec():
    spec = mujoco.MjSpec.from_string(_HARNESS)
    assert spec.text(names.MOTOR_TEXT) is None
    motors.apply_motor(spec, "xm430_w210_12v")
    assert motors.model_motor_name(spec.compile()) == "xm430_w210_12v"
    motors.apply_motor(spec, motors.get_motor("generic_dc_geared"))  # a Motor: no name to write
    model = spec.compile()
    assert motors.model_motor_name(model) == "xm430_w210_12v"
    assert model.actuator_forcerange[0, 1] == pytest.approx(2.1)
    with pytest.raises(MotorError, match="apply_motor: the spec has no joint named 'left_wheel'"):
        motors.apply_motor(mujoco.MjSpec(), "xm430_w210_12v")


# --- the registry --------------------------------------------------------------------------

def _own_motor(**changes) -> motors.Motor:
    return dataclasses.replace(motors.get_motor("generic_dc_geared"), **changes)


def test_register_motor_adds_ones_own_and_a_robot_file_names_it():
    own = _own_motor(stall_torque_nm=0.08, description="my gearmotor")
    assert apf_mj.register_motor("test_motors_own", own) is own
    assert apf_mj.register_motor("test_motors_own", own) is own  # the same again: fine
    assert "test_motors_own" in apf_mj.motor_names()
    assert apf_mj.motor_names()[:len(SHIPPED)] == SHIPPED
    assert isinstance(own, apf_mj.Motor)
    spec = _ddmr_naming("test_motors_own")
    motors.apply_motor(spec, "test_motors_own")
    model = spec.compile()
    motors.check_model_motor(model)
    assert robot_handles(model).motor is own
    with pytest.raises(MotorError, match="'test_motors_own' is already registered "
                                         r"\(registered\); pass replace=True"):
        apf_mj.register_motor("test_motors_own", _own_motor(stall_torque_nm=0.09))


def test_the_registry_refuses_bad_names_and_values_and_replaces_on_request():
    registry = motors.MotorRegistry()
    with pytest.raises(MotorError, match="'xl430_w250_11v1' is already registered "
                                         r"\(shipped\)"):
        registry.register("xl430_w250_11v1", _own_motor())
    registry.register("xl430_w250_11v1", _own_motor(), replace=True)
    assert registry.get("xl430_w250_11v1") == _own_motor()
    assert motors.get_motor("xl430_w250_11v1") == motors.SHIPPED["xl430_w250_11v1"]
    with pytest.raises(MotorError, match="expected a name of letters"):
        registry.register("my motor", _own_motor())
    with pytest.raises(MotorError, match=r"register_motor\('m'\): expected an apf_mj.Motor, "
                                         "got dict"):
        registry.register("m", {"stall_torque_nm": 1.0})  # type: ignore[arg-type]
    with pytest.raises(MotorError, match=r"^motor: expected the name of a motor .*got 'genric_dc_"
                                         r"geared' \(did you mean 'generic_dc_geared'\?\)$"):
        registry.get("genric_dc_geared")


@pytest.mark.parametrize("change,message", [
    ({"stall_torque_nm": -1.0}, "Motor: stall_torque_nm: expected a finite number > 0, got -1.0"),
    ({"no_load_speed_radps": math.inf}, "no_load_speed_radps: expected a finite number > 0"),
    ({"limit_units": 0}, "Motor: limit_units: expected a whole number >= 1, got 0"),
    ({"counts_per_rev": 2.5}, "counts_per_rev: expected a whole number >= 1, got 2.5"),
    ({"figures_at": "motr"}, "figures_at: expected one of 'output', 'motor', got 'motr' "
                             "(did you mean 'motor'?)"),
    ({"gear_efficiency": 1.5}, "gear_efficiency: expected a share in (0, 1], got 1.5"),
    ({"rotor_inertia_kgm2": -1e-7}, "rotor_inertia_kgm2: expected a finite number >= 0"),
])
def test_a_motor_with_impossible_figures_is_refused(change, message):
    with pytest.raises(MotorError) as caught:
        _own_motor(**change)
    assert message in str(caught.value)


def test_an_installed_package_adds_motors_through_its_entry_points(monkeypatch):
    own = _own_motor(description="from a package")
    module = SimpleNamespace(MY_MOTOR=own, NOT_A_MOTOR=3)
    monkeypatch.setitem(__import__("sys").modules, "test_motors_package", module)
    eps = [SimpleNamespace(name="pkg_motor", value="test_motors_package:MY_MOTOR",
                           dist=SimpleNamespace(name="pkg")),
           SimpleNamespace(name="pkg_bad", value="test_motors_package:NOT_A_MOTOR",
                           dist=SimpleNamespace(name="pkg"))]
    monkeypatch.setattr(motors, "entry_points",
                        lambda group: eps if group == motors.ENTRY_POINT_GROUP else [])
    registry = motors.MotorRegistry()
    assert registry.names()[-2:] == ("pkg_motor", "pkg_bad")
    assert registry.get("pkg_motor") is own
    with pytest.raises(MotorError, match=r"motor 'pkg_bad' \(entry point pkg, "
                                         r"'test_motors_package:NOT_A_MOTOR'\): expected an "
                                         "apf_mj.Motor, got int"):
        registry.get("pkg_bad")


def test_the_docs_give_every_shipped_motor_and_the_xm430s_actuator():
    text = DOCS.read_text()
    for name in SHIPPED:
        assert f"`{name}`" in text
    assert "https://emanual.robotis.com/docs/en/dxl/x/xm430-w210/" in text
    snippet = text[text.index('<default class="wheel">'):]
    snippet = snippet[:snippet.index("```")]
    xml = f"<mujoco><default>{snippet}" + _HARNESS.split("<mujoco>")[1].replace(
        "<joint name=", '<joint class="wheel" name=').replace(
        "<general name=", '<general class="servo" name=')
    model = mujoco.MjModel.from_xml_string(xml)
    got = act.servo_parameters(model, 0)
    want = motors.servo_gains(motors.get_motor("xm430_w210_12v"))
    for field in dataclasses.fields(act.ServoParameters):
        assert getattr(got, field.name) == pytest.approx(getattr(want, field.name), rel=1e-4)


# --- through a robot file: the contract, a scenario, the command line -----------------------

_MOTOR_TEXT = '<text name="motor" data="xl430_w250_11v1"/>'


def _robot_file(path: Path, motor: str) -> Path:
    text = names.robot_model_path("ddmr_xl430").read_text(encoding="utf-8")
    assert _MOTOR_TEXT in text
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text.replace(_MOTOR_TEXT, f'<text name="motor" data="{motor}"/>'),
                    encoding="utf-8")
    return path


def test_a_robot_file_naming_an_unknown_motor_or_another_motor_breaks_the_contract(tmp_path):
    from apf_mj.sim.robot_contract import check_robot_file

    path = _robot_file(tmp_path / "bad.xml", "xm430_w21_12v")
    with pytest.raises(RobotModelError) as caught:
        check_robot_file(str(path), "bad.xml")
    assert str(caught.value).startswith("bad.xml: text 'motor': expected the name of a "
                                        "registered motor")
    assert str(caught.value).endswith("got 'xm430_w21_12v' (did you mean 'xm430_w210_12v'?)")
    path = _robot_file(tmp_path / "other.xml", "xm430_w210_12v")  # the XL430's actuators
    with pytest.raises(RobotModelError, match=r"^other\.xml: actuator 'left_servo': expected "
                                              r"motor 'xm430_w210_12v''s servo"):
        check_robot_file(str(path), "other.xml")


def test_apf_mj_run_exits_2_on_an_unknown_motor_and_writes_nothing(tmp_path, capsys):
    from apf_mj.cli import main

    _robot_file(tmp_path / "models" / "bad.xml", "generic_dc_gear")
    scenario = tmp_path / "env.toml"
    scenario.write_text('name = "motor"\nrobot = "models/bad.xml"\nduration_s = 0.5\n'
                        '[goal]\nx_m = 1.0\ny_m = 0.0\n[controller]\nkind = "apf_force"\n',
                        encoding="utf-8")
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and not out.exists()
    assert err.startswith(f"error: {scenario}: robot: expected the name of a registered motor")
    assert err.endswith("in models/bad.xml, got 'generic_dc_gear' (did you mean "
                        "'generic_dc_geared'?)")
