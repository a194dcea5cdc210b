"""The robot contract: a robot file that lacks a part, or has it wrong, is one line naming the
file, the element and what was expected; through the command line, exit status 2 and nothing
written."""

from __future__ import annotations

import pytest
from robot_files import GYRO, LEFT_ACTUATOR, LEFT_WHEEL_JOINT, write_robot, write_scenario

from apf_mj.cli import main
from apf_mj.errors import RobotModelError, ScenarioError
from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim import names
from apf_mj.sim.robot_contract import CONTRACT, OPTIONAL, check_robot_file
from apf_mj.sim.robots import resolve_robot


def _fault(path, shown="bad.xml") -> str:
    with pytest.raises(RobotModelError) as info:
        check_robot_file(str(path), shown)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{shown}: ")
    return message


@pytest.mark.parametrize("robot", names.ROBOT_NAMES)
def test_the_built_in_robots_keep_the_contract(robot):
    model = check_robot_file(resolve_robot(robot).path)
    assert model.nu == 2


def test_the_contract_names_every_element_the_testbed_reads():
    required = {(p.kind, p.name) for p in CONTRACT}
    assert required == {
        ("body", names.BASE_BODY), ("joint", names.BASE_FREEJOINT),
        ("joint", names.LEFT_WHEEL_JOINT), ("joint", names.RIGHT_WHEEL_JOINT),
        ("geom", names.LEFT_WHEEL_GEOM), ("geom", names.RIGHT_WHEEL_GEOM),
        ("actuator", names.LEFT_ACTUATOR), ("actuator", names.RIGHT_ACTUATOR),
        ("sensor", names.GYRO_SENSOR)}
    assert {(p.kind, p.name) for p in OPTIONAL} == {
        ("site", names.LIDAR_SITE), ("site", names.CONTROL_POINT_SITE),
        ("numeric", names.SERVO_UNIT_NUMERIC), ("numeric", names.SERVO_LIMIT_NUMERIC),
        ("text", names.MOTOR_TEXT), ("numeric", names.EFFECTIVE_TRACK_NUMERIC)}


@pytest.mark.parametrize(("old", "element", "what"), [
    (LEFT_WHEEL_JOINT, "joint 'left_wheel'", "a hinge joint named 'left_wheel' (the left wheel"),
    ('<joint name="right_wheel" class="wheel"/>', "joint 'right_wheel'",
     "a hinge joint named 'right_wheel' (the right wheel"),
    (LEFT_ACTUATOR, "actuator 'left_servo'",
     "an actuator named 'left_servo' driving joint 'left_wheel' as a velocity servo"),
    (GYRO, "sensor 'gyro'", "a gyro sensor named 'gyro' on a site of body 'base'"),
    ('<freejoint name="base_freejoint"/>', "joint 'base_freejoint'",
     "a free joint named 'base_freejoint' on body 'base'"),
    ('<geom name="left_wheel_tire" class="wheel"/>', "geom 'left_wheel_tire'",
     "a collidable sphere, ellipsoid, cylinder or capsule geom named 'left_wheel_tire' on the "
     "body of joint 'left_wheel'"),
])
def test_a_missing_element_is_one_line_naming_it(tmp_path, old, element, what):
    path = write_robot(tmp_path / "bad.xml", (old, ""))
    message = _fault(path)
    assert message.startswith(f"bad.xml: {element}: expected {what}")
    assert message.endswith(", got none")


@pytest.mark.parametrize(("old", "new", "element", "got"), [
    (LEFT_WHEEL_JOINT, '<joint name="left_wheel" class="wheel" type="slide"/>',
     "joint 'left_wheel'", "a slide joint"),
    (LEFT_ACTUATOR, '<motor name="left_servo" joint="left_wheel"/>', "actuator 'left_servo'",
     "an actuator without velocity feedback (a torque motor?)"),
    (LEFT_ACTUATOR, '<general name="left_servo" class="servo" joint="right_wheel"/>',
     "actuator 'left_servo'", "an actuator driving joint 'right_wheel'"),
    (GYRO, '<accelerometer name="gyro" site="imu"/>', "sensor 'gyro'", "an accelerometer sensor"),
    ('<geom name="left_wheel_tire" class="wheel"/>',
     '<geom name="left_wheel_tire" class="wheel" type="box" size="0.03 0.03 0.03"/>',
     "geom 'left_wheel_tire'", "a box geom"),
    ('<numeric name="servo_velocity_limit_units" data="265"/>',
     '<numeric name="servo_velocity_limit_units" data="26.5"/>',
     "numeric 'servo_velocity_limit_units'", "26.5"),
    ('<site name="lidar"', '<geom name="floor" type="sphere" size="0.01"/><site name="lidar"',
     "geom 'floor'", "one"),
])
def test_an_element_of_the_wrong_kind_is_one_line_saying_what_it_is(tmp_path, old, new, element,
                                                                    got):
    message = _fault(write_robot(tmp_path / "bad.xml", (old, new)))
    assert message.startswith(f"bad.xml: {element}: expected ")
    assert message.endswith(f", got {got}")


def test_a_file_that_is_not_mjcf_gives_mujoco_s_error_on_one_line(tmp_path):
    path = tmp_path / "bad.xml"
    path.write_text("<mujoco><worldbody><bod/></worldbody></mujoco>", encoding="utf-8")
    assert _fault(path) == ("bad.xml: expected valid MJCF, got MuJoCo's error: XML Error: "
                            "Schema violation: unrecognized element; Element 'bod', line 1")
    path.write_text("<mujoco", encoding="utf-8")
    assert _fault(path).startswith("bad.xml: expected valid MJCF, got MuJoCo's error: ")


def test_a_mesh_the_file_names_must_exist_beside_it(tmp_path):
    path = write_robot(tmp_path / "bad.xml", ("<asset>", '<asset><mesh name="m" file="m.stl"/>'))
    message = _fault(path)
    assert message.startswith("bad.xml: expected valid MJCF, got MuJoCo's error: ")
    assert "m.stl" in message


@pytest.mark.parametrize(("old", "element"), [
    (LEFT_WHEEL_JOINT, "joint 'left_wheel'"),
    (LEFT_ACTUATOR, "actuator 'left_servo'"),
    (GYRO, "sensor 'gyro'"),
])
def test_apf_mj_run_exits_2_naming_the_element_and_writes_nothing(tmp_path, capsys, old,
                                                                  element):
    write_robot(tmp_path / "models" / "bad.xml", (old, ""))
    scenario = write_scenario(tmp_path / "env.toml", "models/bad.xml")
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith(f"error: {scenario}: robot: expected ")
    assert f"named {element.split()[1]}" in err and err.endswith(
        " in models/bad.xml, got none")
    assert not out.exists()


@pytest.mark.parametrize(("old", "element"), [
    (LEFT_WHEEL_JOINT, "joint 'left_wheel'"),
    (LEFT_ACTUATOR, "actuator 'left_servo'"),
    (GYRO, "sensor 'gyro'"),
])
def test_apf_mj_drive_exits_2_naming_the_element_and_writes_nothing(tmp_path, capsys,
                                                                    monkeypatch, old, element):
    write_robot(tmp_path / "bad.xml", (old, ""))
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    assert main(["drive", "--robot", "bad.xml", "--rpm", "10", "10", "--duration-s", "0.1",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: bad.xml: {element}: expected ") and err.endswith("got none")
    assert len(err.splitlines()) == 1 and not out.exists()


def test_a_missing_robot_file_names_the_path_it_looked_for(tmp_path, capsys):
    scenario = write_scenario(tmp_path / "env.toml", "models/none.xml")
    assert main(["run", str(scenario), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"error: {scenario}: robot: expected an existing MJCF file, got no such "
                   f"file: {tmp_path / 'models' / 'none.xml'}")
    assert not (tmp_path / "out").exists()


def test_a_folder_or_a_name_too_long_is_one_line_too(tmp_path):
    (tmp_path / "models.xml").mkdir()
    scenario = write_scenario(tmp_path / "env.toml", "models.xml")
    with pytest.raises(ScenarioError, match=r"robot: expected an existing MJCF file, got a "
                                            r"folder: .*models\.xml$"):
        load_scenario(scenario)
    with pytest.raises(ScenarioError) as info:
        load_scenario(scenario, ["robot=" + "a" * 990 + ".xml"])
    message = str(info.value)
    assert "\n" not in message and len(message) < 1500 and "File name too long" in message


# --- a skid-steer: the wheels chained to each side's driven wheel ---------------------------

_JACKAL = names.robot_model_path("jackal").read_text(encoding="utf-8")
_REAR_JOINT = '<joint name="left_wheel_rear" class="wheel"/>'
_REAR_TYRE = '<geom name="left_wheel_rear_tire" class="wheel"/>'
_LEFT_CHAIN = ('<joint name="left_chain" class="chain" joint1="left_wheel_rear" '
               'joint2="left_wheel"\n           polycoef="0 1 0 0 0"/>')


def _jackal_fault(tmp_path, old: str, new: str) -> str:
    assert old in _JACKAL, old
    path = tmp_path / "skid.xml"
    path.write_text(_JACKAL.replace(old, new), encoding="utf-8")
    return _fault(path, "skid.xml")


_CHAIN = ("joint 'left_wheel_rear': expected a joint equality chaining it 1:1 to 'left_wheel' "
          "(<joint joint1='left_wheel_rear' joint2='left_wheel' polycoef=\"0 1 0 0 0\"/>, "
          "active), got ")
_TYRE = ("geom 'left_wheel_rear_tire': expected a collidable sphere, ellipsoid, cylinder or "
         "capsule geom named 'left_wheel_rear_tire' on the body of joint 'left_wheel_rear', of "
         "the radius of 'left_wheel_tire' within 1 %, got ")


@pytest.mark.parametrize(("old", "new", "message"), [
    (_LEFT_CHAIN, "", _CHAIN + "no joint equality holding it"),
    (_LEFT_CHAIN, _LEFT_CHAIN.replace("0 1 0 0 0", "0 2 0 0 0"),
     _CHAIN + "equality 'left_chain' with polycoef 0 2 0 0 0"),
    (_LEFT_CHAIN, _LEFT_CHAIN.replace('joint2="left_wheel"', 'joint2="right_wheel"'),
     _CHAIN + "equality 'left_chain' holding it to joint 'right_wheel'"),
    (_LEFT_CHAIN, _LEFT_CHAIN.replace('class="chain"', 'class="chain" active="false"'),
     _CHAIN + "equality 'left_chain' inactive"),
    ('<general name="right_servo" class="motor" joint="right_wheel"/>',
     '<general name="right_servo" class="motor" joint="right_wheel"/>\n'
     '    <general name="rear_servo" class="motor" joint="left_wheel_rear"/>',
     "joint 'left_wheel_rear': expected a wheel driven through its chain to 'left_wheel', by no "
     "actuator of its own (a side's wheels share its one motor), got actuator 'rear_servo'"),
    (_REAR_TYRE, "", _TYRE + "none"),
    (_REAR_TYRE, '<geom name="left_wheel_rear_tire" class="wheel" size="0.09 0.09 0.002"/>',
     _TYRE + "radius 0.09 (the driven tyre's 0.098)"),
    (_REAR_TYRE, '<geom name="left_wheel_rear_tire" class="wheel" type="box"/>',
     _TYRE + "a box geom"),
    (_REAR_JOINT, '<joint name="left_wheel_rear" type="slide"/>',
     "joint 'left_wheel_rear': expected a hinge joint (a wheel of the left side chained to "
     "'left_wheel', in the base's subtree), got a slide joint on body 'left_wheel_rear_link'"),
    ('<numeric name="effective_track_m" data="0.556"/>',
     '<numeric name="effective_track_m" data="-0.5"/>',
     "numeric 'effective_track_m': expected one finite number > 0 (the track the robot turns "
     "as if it had, m; absent: the wheels' spacing), got -0.5"),
])
def test_a_skid_steers_chained_wheel_that_breaks_the_contract_is_one_line(tmp_path, old, new,
                                                                         message):
    assert _jackal_fault(tmp_path, old, new) == f"skid.xml: {message}"
