"""The calibration card (apf_mj/tools/robot_card.py) and ``apf-mj robot check``
(apf_mj/cli/robot_check.py): what it reads, its drives against the closed form, its exit
status."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from robot_files import LEFT_WHEEL_JOINT, SOURCE, write_robot

from apf_mj.cli import main
from apf_mj.errors import RobotModelError, UsageError
from apf_mj.sim.actuators import RPM_TO_RADPS
from apf_mj.sim.scene import build_world
from apf_mj.tools.robot_card import (
    DIFFERENTIAL,
    SKID_STEER,
    TOLERANCE,
    eq7_track_m,
    fit_circle_radius_m,
    robot_card,
)

#: The built-ins' mass, as their files' sources give it (docs/robot.md, castor_wmr/robot.xml).
MASS_KG = {"ddmr_xl430": 0.93, "castor_wmr": 100.0}


@pytest.mark.parametrize("robot", ["ddmr_xl430", "castor_wmr"])
def test_the_built_in_robots_pass_their_card_within_one_percent(robot):
    card = robot_card(robot)
    h = build_world(robot).handles
    assert (card.wheel_radius_m, card.track_m) == (h.wheel_radius_m, h.wheel_separation_m)
    assert (card.footprint_radius_m, card.footprint_offset_m) == (h.footprint_radius_m,
                                                                  h.footprint_offset_m)
    assert card.top_speed_mps == pytest.approx(h.top_wheel_radps * h.wheel_radius_m)
    assert card.top_yaw_rate_radps == pytest.approx(card.top_speed_mps / h.half_track_m)
    assert card.mass_kg == pytest.approx(MASS_KG[robot])
    assert card.kinematics == DIFFERENTIAL and card.sensors.gyro and card.sensors.lidar
    assert card.sensors.control_point == (robot == "castor_wmr")
    assert card.motor.top_wheel_rpm == pytest.approx(h.top_wheel_radps / RPM_TO_RADPS)
    assert [d.name for d in card.drives] == ["straight", "spin", "circle"]
    for d in card.drives:
        assert d.passed and abs(d.error) <= TOLERANCE and d.failure is None, d
    assert card.passed
    assert card.effective_track_m == pytest.approx(card.track_m, rel=TOLERANCE)


def test_each_drive_is_held_to_its_closed_form():
    card = robot_card("ddmr_xl430", speed_fraction=0.4, duration_s=1.5)
    straight, spin, circle = card.drives
    r, track, dt = card.wheel_radius_m, card.track_m, 1.5 - 0.5
    left, right = (v * RPM_TO_RADPS for v in circle.command_rpm)
    assert straight.command_rpm[0] == straight.command_rpm[1] == circle.command_rpm[1]
    assert circle.command_rpm[1] == pytest.approx(0.4 * card.motor.top_wheel_rpm, abs=0.229)
    assert spin.command_rpm == (-straight.command_rpm[0], straight.command_rpm[1])
    assert straight.expected == pytest.approx(right * r * dt)
    assert spin.expected == pytest.approx(2 * right * r / track)
    assert circle.expected == pytest.approx(0.5 * track * (right + left) / (right - left))
    for d in card.drives:
        assert d.error == pytest.approx((d.measured - d.expected) / d.expected)
        assert d.wheel_error < 1e-3  # the XL430's loop holds the commanded speeds


def test_the_circle_fit_and_the_track_eq_7_uses():
    angle = np.linspace(0.0, 0.3, 20)
    assert fit_circle_radius_m(2 + 0.7 * np.cos(angle), 0.7 * np.sin(angle)) \
        == pytest.approx(0.7)
    assert math.isnan(fit_circle_radius_m(np.zeros(5), np.zeros(5)))
    assert eq7_track_m(DIFFERENTIAL, 0.2, 0.21) == 0.2
    assert eq7_track_m(SKID_STEER, 0.2, 0.3) == 0.3
    with pytest.raises(ValueError, match="needs the effective track its spin measured"):
        eq7_track_m(SKID_STEER, 0.2, None)
    with pytest.raises(ValueError, match="expected 'differential' or 'skid-steer'"):
        eq7_track_m("tracked", 0.2, 0.21)


def test_a_skid_steer_is_held_to_eq_7_with_its_effective_track_within_one_percent():
    """The jackal: the spin's yaw rate against its stated effective track and the circle's
    radius against the effective track the spin measured, both from the wheel speeds measured
    (the tyres' scrub loads the motors: the wheels run under their command while turning)."""
    card = robot_card("jackal")
    h = build_world("jackal").handles
    assert card.kinematics == SKID_STEER and card.passed
    straight, spin, circle = card.drives
    for d in card.drives:
        assert abs(d.error) <= TOLERANCE and d.failure is None, d
    assert spin.wheel_error > 0.05 and straight.wheel_error < 1e-3
    r = card.wheel_radius_m
    left, right = (v * RPM_TO_RADPS for v in spin.wheel_rpm)
    assert spin.expected == pytest.approx((right - left) * r / h.effective_track_m)
    assert card.effective_track_m == pytest.approx(h.effective_track_m, rel=TOLERANCE)
    assert card.effective_track_m > 1.45 * card.track_m
    left, right = (v * RPM_TO_RADPS for v in circle.wheel_rpm)
    assert circle.expected == pytest.approx(
        0.5 * card.effective_track_m * (right + left) / (right - left))


def test_robot_check_prints_the_card_and_its_json(capsys):
    assert main(["robot", "check", "ddmr_xl430", "--duration-s", "1"]) == 0
    text = capsys.readouterr().out
    assert "wheel radius   0.0340 m" in text and "track          0.1630 m" in text
    assert re.search(r"straight distance .* error [-+]\d\.\d\d %  PASS", text)
    assert text.rstrip().endswith("PASS: every drive within 1 % of its closed form")

    assert main(["robot", "check", "ddmr_xl430", "--duration-s", "1", "--json"]) == 0
    card = json.loads(capsys.readouterr().out)
    assert card["passed"] is True and card["robot"] == "ddmr_xl430"
    assert card["source"] == "built-in" and card["tolerance"] == 0.01
    assert (card["wheel_radius_m"], card["track_m"], card["mass_kg"]) == (0.034, 0.163, 0.93)
    assert set(card["motor"]) >= {"velocity_unit_rpm", "velocity_limit_units",
                                  "stall_torque_nm", "no_load_rpm", "top_wheel_rpm"}
    assert card["sensors"]["lidar"] is True and card["sensors"]["control_point"] is False
    assert [d["name"] for d in card["drives"]] == ["straight", "spin", "circle"]
    assert all(d["passed"] and abs(d["error"]) <= 0.01 for d in card["drives"])
    assert card["settings"]["duration_s"] == 1.0


def test_a_tolerance_tighter_than_the_drives_makes_them_miss(capsys):
    # the XL430's straight drive is 0.06 % short (the tyres sink a little into the floor)
    assert main(["robot", "check", "ddmr_xl430", "--duration-s", "1", "--tolerance",
                 "0.0001"]) == 1
    out = capsys.readouterr().out
    assert "0.01 %" in out and re.search(r"straight .*  FAIL", out)
    assert main(["robot", "check", "ddmr_xl430", "--tolerance", "1.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["error: apf-mj robot check: --tolerance: expected a fraction in (0, 1) "
                   "(0.01 is 1 %), got 1.5"]


def test_a_bad_robot_file_exits_2_with_the_contract_s_one_line(tmp_path, monkeypatch, capsys):
    write_robot(tmp_path / "no_wheel.xml", (LEFT_WHEEL_JOINT, ""))
    monkeypatch.chdir(tmp_path)
    assert main(["robot", "check", "no_wheel.xml"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == ["error: no_wheel.xml: joint 'left_wheel': expected a hinge joint "
                                "named 'left_wheel' (the left wheel, in the base's subtree), "
                                "got none"]
    with pytest.raises(RobotModelError):
        robot_card("no_wheel.xml")
    assert main(["robot", "check", "ddmr_xl43"]) == 2
    assert capsys.readouterr().err.startswith("error: ROBOT: expected one of 'ddmr_xl430'")
    with pytest.raises(UsageError, match="speed_fraction: expected a fraction"):
        robot_card("ddmr_xl430", speed_fraction=1.5)


def test_tyres_that_slip_fail_the_straight_line_with_exit_1(tmp_path, monkeypatch, capsys):
    # MuJoCo's contact override in the file's <option>: every contact at a friction of 0.01
    option = re.search(r"<option[^>]*/>", SOURCE).group(0)
    write_robot(tmp_path / "ice.xml", (option, option[:-2] + ' o_friction="0.01 0.01 0.005 '
                                       '0.0001 0.0001"><flag override="enable"/></option>'))
    monkeypatch.chdir(tmp_path)
    card = robot_card("ice.xml", duration_s=1.5)
    straight = card.drives[0]
    assert not straight.passed and straight.error < -0.1  # the base far behind its wheels
    assert straight.wheel_error < 1e-3  # which hold their command: slip
    assert main(["robot", "check", "ice.xml", "--duration-s", "1.5"]) == 1
    out = capsys.readouterr().out
    assert re.search(r"straight distance .*: error -\d\d\.\d\d %  FAIL", out)
    assert "the wheels hold their command, the robot slips" in out
    assert out.rstrip().splitlines()[-1].startswith("FAIL: straight")


def test_the_card_in_docs_robots_md_is_the_real_output():
    from apf_mj.cli.robot_check import card_lines

    doc = (Path(__file__).resolve().parent.parent / "docs" / "robots.md").read_text()
    (shown,) = re.findall(r"```\n(ddmr_xl430 \(built-in.*?)```", doc, flags=re.S)
    card = robot_card("ddmr_xl430")
    lines = card_lines(card)
    lines[0] = lines[0].replace(card.file, ".../apf_mj/models/ddmr_xl430/robot.xml")
    assert shown.splitlines() == lines


def test_a_motor_loop_that_misses_its_command_is_told_from_slip(tmp_path, monkeypatch, capsys):
    # the example robot of docs/robots.md: plain <velocity> servos, its wheels 2 / 2.1 of their
    # command
    doc = (Path(__file__).resolve().parent.parent / "docs" / "robots.md").read_text()
    (example,) = re.findall(r"```xml\n(.*?)```", doc, flags=re.S)
    (tmp_path / "my_robot.xml").write_text(example, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    assert main(["robot", "check", "my_robot.xml"]) == 1
    out = capsys.readouterr().out
    assert re.search(r"straight distance .*: error -4\.9\d %  FAIL", out)
    assert "the wheels run up to 4.76 % off their command" in out
    assert out.rstrip().splitlines()[-1] == "FAIL: straight, spin not within 1 % of the closed form"
