"""``apf-mj robot import`` of a skid-steer (:mod:`apf_mj.tools.urdf.skid`): a URDF in the style
of Clearpath's Jackal description (tests/data/jackal_like.urdf, four continuous wheel joints,
two a side) becomes the contract's skid-steer (docs/robots.md): each side's rear wheel chained
1:1 to its front, driven one, one motor a side, the effective track measured by the spin test;
it passes the contract and its calibration card (straight within 1 % of Eq. 7)."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import pytest

from apf_mj.cli import main
from apf_mj.errors import UsageError
from apf_mj.sim import names
from apf_mj.sim.robot import robot_handles
from apf_mj.sim.robot_contract import chained_wheels, check_robot_file
from apf_mj.tools.urdf import import_urdf
from apf_mj.tools.urdf.skid import TYRE_MARGIN_M, TYRE_SOLIMP, chained_names

URDF = Path(__file__).parent / "data" / "jackal_like.urdf"
MOTOR = "jackal_dc_geared_24v"
#: The Jackal's layout (tests/data/jackal_like.urdf): wheels at x = +-A, y = +-B.
RADIUS_M, A_M, B_M = 0.098, 0.131, 0.187795
#: Coulomb friction on four equally loaded tyres: B_eff = 2 (a^2 + b^2) / b (docs/robots.md).
COULOMB_TRACK_M = 2.0 * (A_M ** 2 + B_M ** 2) / B_M


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    out = tmp_path_factory.mktemp("skid") / "jackal_like.xml"
    return import_urdf(URDF, out, motor=MOTOR), out


def _joint(model: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)


def test_four_wheels_become_the_contracts_skid_steer(imported):
    result, out = imported
    model = check_robot_file(str(out))  # compiled alone, held to the contract, read by PyMJCF
    assert (result.left_wheel, result.right_wheel) == ("front_left_wheel", "front_right_wheel")
    assert result.skid_steer and result.chained == (("rear_left_wheel", "left_wheel_rear"),
                                                    ("rear_right_wheel", "right_wheel_rear"))
    assert result.casters == () and result.warnings == ()
    assert [(side, mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j))
            for side, j in chained_wheels(model)] == [("left", "left_wheel_rear"),
                                                     ("right", "right_wheel_rear")]
    # one motor a side, on the driven wheel; the chained wheel free on its bearing
    assert model.nu == 2
    for driven, chained in (("left_wheel", "left_wheel_rear"), ("right_wheel", "right_wheel_rear")):
        d, c = _joint(model, driven), _joint(model, chained)
        assert model.dof_damping[model.jnt_dofadr[d]] > 0.5
        assert model.dof_damping[model.jnt_dofadr[c]] == 0.0
        assert model.dof_armature[model.jnt_dofadr[c]] == 0.0
        eq = [e for e in range(model.neq) if {int(model.eq_obj1id[e]), int(model.eq_obj2id[e])}
              == {d, c}]
        assert len(eq) == 1 and list(model.eq_data[eq[0], :5]) == [0.0, 1.0, 0.0, 0.0, 0.0]
    # the base's origin at the wheels' centre height, in the middle of the four wheels
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.BASE_BODY)
    assert model.body_pos[base] == pytest.approx([0.0, 0.0, RADIUS_M])
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    centres = sorted(tuple(round(float(v), 6) for v in data.xanchor[_joint(model, j)][:2])
                     for j in ("left_wheel", "left_wheel_rear", "right_wheel",
                               "right_wheel_rear"))
    assert centres == sorted((sx * A_M, sy * B_M) for sx in (1, -1) for sy in (1, -1))
    # every tyre the built-in jackal's soft one
    for joint in ("left_wheel", "left_wheel_rear", "right_wheel", "right_wheel_rear"):
        tyre = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, names.tire_geom(joint))
        assert model.geom_size[tyre, 0] == pytest.approx(RADIUS_M)
        assert list(model.geom_solimp[tyre]) == pytest.approx(TYRE_SOLIMP)
        assert model.geom_margin[tyre] == pytest.approx(TYRE_MARGIN_M)


def test_the_effective_track_is_measured_and_stated(imported):
    result, out = imported
    h = robot_handles(mujoco.MjModel.from_xml_path(str(out)))
    assert h.wheel_separation_m == pytest.approx(2 * B_M)
    assert (result.lidar_link, result.imu_link) == ("front_laser", "imu_link")
    assert h.lidar_mount == pytest.approx((0.120, 0.0, 0.0))  # the front mount
    assert h.lidar_height_m == pytest.approx(0.3075)  # the built-in jackal's
    assert h.effective_track_m == pytest.approx(result.effective_track_m)
    # the spin test's figure: about Coulomb's prediction (0.558 m) and the built-in's 0.556 m
    assert result.effective_track_m == pytest.approx(COULOMB_TRACK_M, rel=0.01)
    assert "effective track" in out.read_text()


def test_it_drives_straight_as_eq7_says_and_passes_its_card(imported):
    from apf_mj.tools.robot_card import SKID_STEER, robot_card

    _, out = imported
    card = robot_card(str(out))
    assert card.kinematics == SKID_STEER
    drives = {d.name: d for d in card.drives}
    straight = drives["straight"]
    assert abs(straight.error) < 0.01 and straight.failure is None
    assert straight.expected == pytest.approx(
        RADIUS_M * straight.command_rpm[0] * 2 * math.pi / 60 * (card.settings["duration_s"]
                                                               - card.settings["settle_s"]))
    # the spin is held to the effective track the file states, the circle to Eq. 7 with it
    assert card.passed, [(d.name, d.error) for d in card.drives]


def test_the_flags_pick_the_driven_wheels_and_the_command_says_what_it_chained(tmp_path,
                                                                              capsys):
    out = tmp_path / "rear.xml"
    assert main(["robot", "import", str(URDF), "--out", str(out), "--motor", MOTOR,
                 "--left-wheel", "rear_left_wheel", "--right-wheel", "rear_right_wheel"]) == 0
    said = capsys.readouterr().out
    assert "wheels rear_left_wheel (left) and rear_right_wheel (right)" in said
    assert "skid-steer: front_left_wheel (left_wheel_front), front_right_wheel " \
           "(right_wheel_front) chained" in said
    assert "effective track 0.5" in said
    model = check_robot_file(str(out))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    assert data.xanchor[_joint(model, "left_wheel")][0] == pytest.approx(-A_M)
    assert data.xanchor[_joint(model, "left_wheel_front")][0] == pytest.approx(A_M)


def test_wheels_of_a_side_unlike_in_size_are_one_line(tmp_path, capsys):
    text = URDF.read_text()
    start = text.index('<link name="rear_left_wheel_link">')
    end = text.index("</link>", start)
    part = text[start:end].replace('radius="0.098"', 'radius="0.080"')
    urdf = tmp_path / "odd.urdf"
    urdf.write_text(text[:start] + part + text[end:])
    out = tmp_path / "odd.xml"
    assert main(["robot", "import", str(urdf), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "wheel joint 'rear_left_wheel': radius 0.0800 m" in err
    assert not out.exists()
    with pytest.raises(UsageError, match="alike within 1 %"):
        import_urdf(urdf, out)


def test_a_chained_wheels_name_is_its_urdf_name_less_its_side():
    got = chained_names((("left", "rear_left_wheel"), ("left", "middle_left_wheel_joint"),
                         ("right", "wheel_right_2_joint"), ("right", "right_wheel"),
                         ("right", "Wheel-Right")))
    assert got == {"rear_left_wheel": "left_wheel_rear",
                   "middle_left_wheel_joint": "left_wheel_middle",
                   "wheel_right_2_joint": "right_wheel_2",
                   "right_wheel": "right_wheel_3",  # nothing left, and 2 is taken
                   "Wheel-Right": "right_wheel_4"}
    for name in got.values():
        assert names.chained_wheel_side(name) in ("left", "right")


def test_a_motor_too_weak_to_turn_it_is_one_line_and_writes_nothing(tmp_path, capsys):
    text = URDF.read_text()
    assert text.count('<mass value="16.523"/>') == 1
    urdf = tmp_path / "heavy.urdf"  # two tonnes on the XL430s
    urdf.write_text(text.replace('<mass value="16.523"/>', '<mass value="2000"/>').replace(
        'ixx="0.3136" ixy="0" ixz="0" iyy="0.3922" iyz="0" izz="0.4485"',
        'ixx="40" ixy="0" ixz="0" iyy="50" iyz="0" izz="60"'))
    out = tmp_path / "robots" / "heavy.xml"
    assert main(["robot", "import", str(urdf), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "its spin test did not turn it" in err
    assert "pass a stronger --motor=NAME" in err
    assert not out.parent.exists()
