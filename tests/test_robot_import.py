"""``apf-mj robot import``: a URDF in the style of ROBOTIS' TurtleBot3 Burger description
(tests/data/tb3_like.urdf) becomes a robot file of the contract that loads, reads right and
drives as Eq. 7 says; a missing or ambiguous wheel is one line and exit status 2."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import mujoco
import numpy as np
import pytest

from apf_mj.cli import main
from apf_mj.cli.options import worded
from apf_mj.errors import UsageError
from apf_mj.sim import names
from apf_mj.sim.robot import robot_handles
from apf_mj.sim.robot_contract import check_robot_file
from apf_mj.tools.urdf import import_urdf

URDF = Path(__file__).parent / "data" / "tb3_like.urdf"
#: The Burger-like numbers of tests/data/tb3_like.urdf.
RADIUS_M, TRACK_M = 0.033, 0.160
BASE_MESH = "meshes/bases/burger_base.stl"


def _box_stl(path: Path, half_mm: tuple[float, float, float]) -> None:
    """A binary STL of a box standing on its origin (mm, as the TurtleBot3 meshes are)."""
    faces = []
    for axis in range(3):
        a, b = [k for k in range(3) if k != axis]
        for side in (-1.0, 1.0):
            corners = []
            for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                c = [0.0, 0.0, 0.0]
                c[axis], c[a], c[b] = side, u, v
                corners.append([c[k] * half_mm[k] + (half_mm[2] if k == 2 else 0.0)
                                for k in range(3)])
            if (side > 0) == (axis == 1):  # counter-clockwise seen from outside
                corners.reverse()
            faces += [(corners[0], corners[1], corners[2]), (corners[0], corners[2], corners[3])]
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(faces)))
        for tri in faces:
            f.write(struct.pack("<3f", 0.0, 0.0, 0.0))
            for p in tri:
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    """The URDF imported with a mesh folder holding the base's mesh only."""
    tmp = tmp_path_factory.mktemp("import")
    meshes = tmp / "tb3_like_description"
    _box_stl(meshes / BASE_MESH, (70.0, 70.0, 71.0))
    out = tmp / "robots" / "tb3_like.xml"
    result = import_urdf(URDF, out, mesh_dir=meshes)
    return result, out


def _variant(tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    text = URDF.read_text()
    assert text.count(old) == count, old
    path = tmp_path / "variant.urdf"
    path.write_text(text.replace(old, new))
    return path


def test_the_import_is_a_robot_file_of_the_contract(imported):
    result, out = imported
    model = check_robot_file(str(out))  # compiled alone, held to the contract, read by PyMJCF
    again = mujoco.MjModel.from_xml_path(str(out))
    assert again.nbody == model.nbody
    h = robot_handles(model)
    assert h.wheel_radius_m == pytest.approx(RADIUS_M)
    assert h.wheel_separation_m == pytest.approx(TRACK_M)
    assert (result.wheel_radius_m, result.track_m) == pytest.approx((RADIUS_M, TRACK_M))
    assert (result.left_wheel, result.right_wheel) == ("wheel_left_joint", "wheel_right_joint")
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.BASE_BODY)
    assert model.body_subtreemass[base] == pytest.approx(1.001)  # the URDF's inertials
    # the base's origin on the axle, its height the wheel radius (the floor at z = 0)
    assert model.body_pos[base] == pytest.approx([0.0, 0.0, RADIUS_M])
    # the servo is the XL430's (no motor given)
    assert result.motor == "xl430_w250_11v1"
    assert h.servo.unit_rpm == pytest.approx(0.229) and h.servo.limit_units == 265


def test_the_gyro_and_the_lidar_sit_where_the_urdf_links_are(imported):
    result, out = imported
    model = mujoco.MjModel.from_xml_path(str(out))
    h = robot_handles(model)
    assert (result.imu_link, result.lidar_link) == ("imu_link", "base_scan")
    gyro = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, names.GYRO_SENSOR)
    assert model.sensor_type[gyro] == mujoco.mjtSensor.mjSENS_GYRO
    site = int(model.sensor_objid[gyro])
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, site) == names.BASE_SITE
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    # imu_link: 0.010 (base_link) + 0.068 above the floor, 0.032 m behind the axle
    assert data.site_xpos[site] == pytest.approx([-0.032, 0.0, 0.078])
    assert h.lidar_site >= 0
    assert h.lidar_mount == pytest.approx((-0.032, 0.0, 0.0))
    assert h.lidar_height_m == pytest.approx(0.182)  # 0.010 + 0.172


def test_casters_are_frictionless_and_tyres_are_one_contact_each(imported):
    result, out = imported
    model = mujoco.MjModel.from_xml_path(str(out))
    assert result.casters == ("caster_back_link",)
    caster = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "caster_back_link_collision")
    assert model.geom_condim[caster] == 1 and model.geom_priority[caster] >= 1
    assert model.geom_friction[caster][0] == 0.0
    for name in (names.LEFT_WHEEL_GEOM, names.RIGHT_WHEEL_GEOM):
        tyre = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
        assert model.geom_type[tyre] == mujoco.mjtGeom.mjGEOM_ELLIPSOID
        body = int(model.geom_bodyid[tyre])
        others = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body and g != tyre]
        assert all(model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
                   for g in others)  # the URDF's cylinder is kept as a look only
    # at rest on a floor: the tyres' and the caster's contacts hold it up, level
    spec = mujoco.MjSpec.from_file(str(out))
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 200)
    assert data.warning.number.sum() == 0
    assert data.qpos[2] == pytest.approx(RADIUS_M, abs=0.002)
    assert abs(data.qpos[4]) < 0.05 and abs(data.qpos[5]) < 0.05


def test_meshes_resolve_through_the_mesh_folder_or_warn_once(imported):
    result, out = imported
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nmesh == 1  # the base's, found in the mesh folder
    visual = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "base_link_visual")
    assert model.geom_type[visual] == mujoco.mjtGeom.mjGEOM_MESH
    assert model.geom_contype[visual] == 0 and model.geom_group[visual] == 2
    # the three others are missing: one warning naming them and the flag to pass
    assert len(result.warnings) == 1
    warning = result.warnings[0]
    assert "3 mesh file(s)" in warning and "lds.stl" in warning
    assert "mesh_dir" in warning and "--mesh-dir" in worded(warning)
    assert {m.uri.rsplit("/", 1)[1] for m in result.missing_meshes} == {
        "left_tire.stl", "right_tire.stl", "lds.stl"}


def test_the_command_line_imports_and_says_what_it_read(tmp_path, capsys):
    out = tmp_path / "tb3.xml"
    assert main(["robot", "import", str(URDF), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "radius 0.0330 m, track 0.1600 m" in captured.out
    assert f'robot = "{out}"' in captured.out
    warnings = [line for line in captured.err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1 and "4 mesh file(s)" in warnings[0]
    assert "--mesh-dir=DIR" in warnings[0]
    assert mujoco.MjModel.from_xml_path(str(out)).nmesh == 0


def test_a_missing_wheel_is_one_line_and_exit_2(tmp_path, capsys):
    urdf = _variant(tmp_path, 'name="wheel_right_joint" type="continuous"',
                    'name="wheel_right_joint" type="fixed"')
    out = tmp_path / "robot.xml"
    assert main(["robot", "import", str(urdf), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert str(urdf) in err and "no right wheel" in err and "--right-wheel=JOINT" in err
    assert not out.exists()
    # the library names the argument, not the flag
    with pytest.raises(UsageError) as info:
        import_urdf(urdf, out)
    assert "right_wheel=JOINT" in str(info.value) and "--" not in str(info.value)
    assert not out.exists()


def _second_left_wheel(tmp_path: Path, xyz: str) -> Path:
    """The URDF with a second left wheel, ``rear_wheel_left_joint``, its axle at ``xyz``."""
    text = URDF.read_text()
    start = text.index('  <joint name="wheel_left_joint"')
    end = text.index('  <joint name="wheel_right_joint"')
    rear = (text[start:end].replace("wheel_left", "rear_wheel_left")
            .replace('xyz="0.0 0.080 0.023"', f'xyz="{xyz}"'))
    urdf = tmp_path / "six.urdf"
    urdf.write_text(text[:end] + rear + text[end:])
    return urdf


def test_a_second_wheel_a_side_is_chained_to_the_front_most(tmp_path, capsys):
    urdf = _second_left_wheel(tmp_path, "-0.09 0.080 0.023")
    out = tmp_path / "robot.xml"
    assert main(["robot", "import", str(urdf), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "wheels wheel_left_joint (left)" in said
    assert "skid-steer: rear_wheel_left_joint (left_wheel_rear) chained" in said
    assert "rear_wheel_left_link" not in said.split("casters:")[1]  # not a caster now
    model = check_robot_file(str(out))
    h = robot_handles(model)
    assert h.wheel_separation_m == pytest.approx(TRACK_M) and h.chained_joints
    assert h.effective_track_m > TRACK_M  # it scrubs as it turns


def test_wheels_a_side_with_none_ahead_ask_for_the_joint_and_take_it(tmp_path, capsys):
    urdf = _second_left_wheel(tmp_path, "0.0 0.100 0.023")  # a twin beside it
    out = tmp_path / "robot.xml"
    assert main(["robot", "import", str(urdf), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "2 continuous joints could be the left wheel" in err
    assert "wheel_left_joint, rear_wheel_left_joint" in err and "--left-wheel=JOINT" in err
    assert not out.exists()
    assert main(["robot", "import", str(urdf), "--out", str(out),
                 "--left-wheel", "rear_wheel_left_joint"]) == 0
    # the given one is driven, the other chained to it
    assert "skid-steer: wheel_left_joint (left_wheel_2) chained" in capsys.readouterr().out
    assert main(["robot", "import", str(urdf), "--out", str(out),
                 "--left-wheel", "wheel_left_jiont"]) == 2
    assert "did you mean 'wheel_left_joint'" in capsys.readouterr().err


def test_a_wheel_whose_axis_points_right_is_turned_round(tmp_path):
    # the right wheel mounted the other way round: its joint axis points to -y
    urdf = _variant(tmp_path, '<origin xyz="0.0 -0.080 0.023" rpy="-1.57 0 0"/>',
                    '<origin xyz="0.0 -0.080 0.023" rpy="1.57 0 0"/>')
    out = tmp_path / "robot.xml"
    import_urdf(urdf, out)
    model = mujoco.MjModel.from_xml_path(str(out))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for joint in (names.LEFT_WHEEL_JOINT, names.RIGHT_WHEEL_JOINT):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
        assert data.xaxis[j] == pytest.approx([0.0, 1.0, 0.0], abs=1e-3)


def test_it_drives_straight_as_eq7_says(imported):
    from apf_mj.tools.drive import drive

    _, out = imported
    rpm, duration_s = 30.0, 4.0
    result = drive(str(out), rpm, rpm, duration_s)
    x, y, heading = result.summary["true_pose"]
    commanded = result.summary["commanded_rpm"][0] * 2.0 * math.pi / 60.0
    expected = RADIUS_M * commanded * duration_s  # Eq. 7: v = r (w_l + w_r) / 2
    assert x == pytest.approx(expected, rel=0.02)
    assert abs(y) < 0.005 and abs(heading) < 0.01


def test_it_reaches_paper_b_env4s_goal_with_apf_robust(imported):
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario

    _, out = imported
    scenario = load_scenario("paper_b_env4", [f"robot={out}"], controller="apf_robust")
    summary = run_scenario(scenario).summary
    assert summary["reached"] and summary["collisions"] == 0
    assert summary["footprint_radius_m"] == pytest.approx(
        robot_handles(mujoco.MjModel.from_xml_path(str(out))).footprint_radius_m)
    assert np.isfinite(summary["time_to_goal_s"])


def test_missing_collision_meshes_stand_in_as_boxes_and_the_footprint_gives_the_radius(
        tmp_path):
    text = URDF.read_text()
    for old, new in (('<box size="0.140 0.140 0.143"/>',
                      '<mesh filename="package://tb3_like_description/meshes/bases/hull.stl"/>'),
                     ('<cylinder length="0.018" radius="0.033"/>',
                      '<mesh filename="package://tb3_like_description/meshes/wheels/tyre.stl"/>')):
        text = text.replace(old, new)
    urdf = tmp_path / "meshy.urdf"
    urdf.write_text(text)
    result = import_urdf(urdf, tmp_path / "robot.xml")
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "robot.xml"))
    h = robot_handles(model)
    # no tyre geometry: the axle's height above base_footprint (on the floor) is the radius
    assert h.wheel_radius_m == pytest.approx(RADIUS_M)
    assert h.wheel_separation_m == pytest.approx(TRACK_M)
    # the hull collides as the box of base_link's inertia: about the 0.14 m box it was
    hull = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "base_link_collision")
    assert model.geom_type[hull] == mujoco.mjtGeom.mjGEOM_BOX
    assert 2 * model.geom_size[hull] == pytest.approx([0.14, 0.14, 0.14], abs=0.025)
    assert 0.08 < h.footprint_radius_m < 0.12
    assert len(result.warnings) == 1 and "hull.stl" in result.warnings[0]


def test_a_joint_that_is_neither_a_wheel_nor_a_casters_is_told(tmp_path):
    # the IMU on a revolute joint (a massless link: MuJoCo's bound mass holds it)
    urdf = _variant(tmp_path, '<joint name="imu_joint" type="fixed">',
                    '<joint name="imu_joint" type="revolute"><axis xyz="0 0 1"/>'
                    '<limit lower="-1" upper="1" effort="1" velocity="1"/>')
    result = import_urdf(urdf, tmp_path / "robot.xml")
    loose = [w for w in result.warnings if "not driven" in w]
    assert len(loose) == 1 and loose[0].endswith(
        "imu_joint: not driven and carrying no caster, it moves only as the robot's motion "
        "moves it")


@pytest.mark.parametrize("args, needle", [
    (["--motor", "xm43O_w210_12v"], "got 'xm43O_w210_12v' (did you mean 'xm430_w210_12v'?)"),
    (["--mesh-dir", "no/such/folder"], "--mesh-dir: expected a folder, got 'no/such/folder'"),
    (["--lidar-link", "lasr"], "--lidar-link: expected a link, got 'lasr'"),
    (["--imu-link", "imu_lnk"], "--imu-link: expected a link, got 'imu_lnk' (did you mean "
                                "'imu_link'?)"),
])
def test_a_bad_option_is_one_line_naming_its_flag(tmp_path, capsys, args, needle):
    out = tmp_path / "robot.xml"
    assert main(["robot", "import", str(URDF), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err
    assert not out.exists()


def test_the_output_and_the_urdf_must_be_files(tmp_path, capsys):
    assert main(["robot", "import", str(URDF), "--out", str(tmp_path / "robot.txt")]) == 2
    assert "--out: expected a file name ending in .xml" in capsys.readouterr().err
    assert main(["robot", "import", str(tmp_path / "none.urdf"), "--out",
                 str(tmp_path / "robot.xml")]) == 2
    assert "none.urdf: expected a URDF file, got no such file" in capsys.readouterr().err
    (tmp_path / "not.urdf").write_text("<mujoco/>")
    assert main(["robot", "import", str(tmp_path / "not.urdf"), "--out",
                 str(tmp_path / "robot.xml")]) == 2
    assert "a <robot> root element" in capsys.readouterr().err
    assert list(tmp_path.glob("*.xml")) == []


def test_a_motor_of_the_registry_drives_the_imported_wheels(tmp_path):
    """``--motor`` takes any registered motor; the wheels get its servo (the registry's one
    text of it, checked by the robot contract) and the file names it."""
    import mujoco

    from apf_mj.sim.motors import get_motor, model_motor_name, servo_gains
    from apf_mj.tools.urdf import import_urdf

    out = tmp_path / "tb3_xm.xml"
    result = import_urdf(URDF, out, motor="XM430-W210-12V")
    assert result.motor == "xm430_w210_12v"
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model_motor_name(model) == "xm430_w210_12v"
    gains = servo_gains(get_motor("xm430_w210_12v"))
    servo = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, "left_servo")
    assert model.actuator_forcerange[servo][1] == pytest.approx(gains.stall_torque_nm)
