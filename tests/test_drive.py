"""Physics against closed form through the full sensing loop (``apf-mj drive``)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from helpers import fit_circle

from apf_mj.cli import main
from apf_mj.control.interface import Command
from apf_mj.sim.actuators import NO_LOAD_SPEED_RPM, RPM_TO_RADPS
from apf_mj.tools.drive import ConstantWheels, drive, encoder_path_length_m

R = 0.034  # wheel radius, m (paper B: 0.068 m diameter)
B = 0.0815  # half the wheel separation, m (paper B: 0.163 m)


def _after_spin_up(trace, t0=1.0):
    return trace["t_s"] > t0


@pytest.mark.parametrize("rpm", [10.0, 30.0, 50.0])
def test_equal_speeds_drive_straight_at_rpm_times_r(rpm):
    res = drive("ddmr_xl430", rpm, rpm, 6.0)
    tr = res.loop.trace
    m = _after_spin_up(tr)
    speed = np.polyfit(tr["t_s"][m], tr["x_m"][m], 1)[0]
    commanded = res.summary["commanded_rpm"][0]  # after quantisation to 0.229 rev/min
    assert speed == pytest.approx(commanded * RPM_TO_RADPS * R, rel=0.02)
    assert np.abs(tr["y_m"]).max() < 1e-3
    assert abs(res.summary["true_pose"][2]) < 1e-3
    assert res.summary["failure"] is None and res.summary["mujoco_warnings"] == 0


def test_constant_wheels_is_an_open_loop_controller():
    law = ConstantWheels(1.5, -2.0)
    cmd = law.step(None)
    assert cmd == Command(left_radps=1.5, right_radps=-2.0, mode="open_loop")
    assert law.step(None) == cmd
    res = drive("ddmr_xl430", 20.0, -20.0, 0.5)
    tr = res.loop.trace
    assert set(tr.mode_names()) == {"open_loop"}
    assert res.summary["command_units"] == [round(20.0 / 0.229), -round(20.0 / 0.229)]
    assert np.all(tr["left_cmd_rpm"] == res.summary["commanded_rpm"][0])
    assert np.all(tr["right_cmd_rpm"] == res.summary["commanded_rpm"][1])


def test_encoder_path_length_is_wrap_safe():
    counts = np.array([2040, 2047, -2046, -2040])  # 12-bit registers: +7, +3 (wrapped), +6
    m_per_count = 2 * math.pi * R / 4096
    assert encoder_path_length_m(counts, counts, 12, R) == pytest.approx(16 * m_per_count)
    # a spin in place: the base centre does not travel
    assert encoder_path_length_m(counts, -counts, 32, R) == 0.0


def test_opposite_speeds_spin_in_place_without_translation():
    res = drive("ddmr_xl430", -30.0, 30.0, 6.0)
    tr = res.loop.trace
    assert np.hypot(tr["x_m"], tr["y_m"]).max() < 0.002
    m = _after_spin_up(tr)
    rate = np.polyfit(tr["t_s"][m], np.unwrap(tr["heading_rad"])[m], 1)[0]
    expected = 30.0 * RPM_TO_RADPS * R / B  # Eq. 7 with v = 0
    assert rate == pytest.approx(expected, rel=0.02)
    assert rate > 0  # right wheel forward: counter-clockwise


@pytest.mark.parametrize(("left", "right"), [(20.0, 40.0), (40.0, 25.0)])
def test_unequal_speeds_trace_the_circle_of_eq_7(left, right):
    res = drive("ddmr_xl430", left, right, 20.0)
    tr = res.loop.trace
    m = _after_spin_up(tr)
    _, cy, radius = fit_circle(tr["x_m"][m], tr["y_m"][m])
    wl, wr = res.summary["commanded_rpm"]
    expected = B * (wr + wl) / abs(wr - wl)  # R = b (phi_r + phi_l) / (phi_r - phi_l)
    assert radius == pytest.approx(expected, rel=0.03)
    # the centre lies on the side of the slower wheel
    assert math.copysign(1.0, cy) == math.copysign(1.0, wr - wl)


def test_command_above_the_limit_runs_at_the_motors_no_load_speed():
    res = drive("ddmr_xl430", 200.0, 200.0, 3.0)
    assert res.summary["command_units"] == [265, 265]
    assert res.summary["commanded_rpm"][0] == pytest.approx(60.685)
    assert res.summary["max_wheel_rpm"] <= NO_LOAD_SPEED_RPM + 0.229


def test_encoder_odometry_tracks_on_carpet_and_drifts_on_a_slippery_floor():
    duration = 1.0 / (NO_LOAD_SPEED_RPM * RPM_TO_RADPS * R)  # about 1 m at full speed
    grippy = drive("ddmr_xl430", 60.7, 60.7, duration, friction=1.0,
                   heading_source="encoders").summary
    slippery = drive("ddmr_xl430", 60.7, 60.7, duration, friction=0.1,
                     heading_source="encoders").summary  # a hard start from rest
    assert grippy["path_length_m"] > 0.95
    assert grippy["odometry_error_m"] < 0.01
    assert slippery["odometry_error_m"] >= 5 * grippy["odometry_error_m"]
    assert slippery["slip_ratio"] > 5 * abs(grippy["slip_ratio"])


def test_gyro_heading_beats_encoder_heading_on_a_slippery_turn():
    kw = dict(left_rpm=60.7, right_rpm=20.0, duration_s=4.0, friction=0.1)
    enc = drive("ddmr_xl430", heading_source="encoders", **kw).summary
    gyr = drive("ddmr_xl430", heading_source="gyro", **kw).summary
    assert abs(enc["heading_error_rad"]) > 0.05  # slip corrupts the encoder difference
    assert abs(gyr["heading_error_rad"]) < abs(enc["heading_error_rad"]) / 5
    assert gyr["odometry_error_m"] < enc["odometry_error_m"]


def test_same_seed_same_summary_different_seed_differs():
    kw = dict(left_rpm=30.0, right_rpm=35.0, duration_s=3.0, gyro_noise_std_radps=0.01)
    a = drive("ddmr_xl430", seed=1, **kw)
    b = drive("ddmr_xl430", seed=1, **kw)
    c = drive("ddmr_xl430", seed=2, **kw)
    strip = lambda s: {k: v for k, v in s.items() if k not in ("wall_time_s", "real_time_factor")}  # noqa: E731
    assert strip(a.summary) == strip(b.summary)
    assert np.array_equal(a.loop.trace.data, b.loop.trace.data, equal_nan=True)
    assert strip(a.summary)["odometry_pose"] != strip(c.summary)["odometry_pose"]
    assert a.summary["true_pose"] == c.summary["true_pose"]  # noise only enters the estimate


def test_drive_command_writes_the_summary(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["drive", "--rpm", "30", "20", "--duration-s", "2", "--out", str(out)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("true_pose", "odometry_pose", "odometry_error_m", "heading_error_rad",
                "path_length_m", "slip_ratio", "sim_time_s", "wall_time_s"):
        assert key in summary
    assert len(summary["true_pose"]) == 3 and len(summary["odometry_pose"]) == 3
    assert summary["sim_time_s"] == pytest.approx(2.0)
    line = capsys.readouterr().out.strip()
    assert line.count("\n") == 0 and "odometry" in line


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--robot", "tank", "--rpm", "1", "1", "--duration-s", "1"], "--robot"),
        (["--rpm", "1", "abc", "--duration-s", "1"], "--rpm"),
        (["--rpm", "1", "nan", "--duration-s", "1"], "--rpm"),
        (["--rpm", "1", "1", "--duration-s", "0"], "--duration-s"),
        (["--rpm", "1", "1", "--duration-s", "-3"], "--duration-s"),
        (["--rpm", "1", "1", "--duration-s", "1", "--floor-friction", "0"], "--floor-friction"),
        (["--rpm", "1", "1", "--duration-s", "1", "--floor-friction", "-1"], "--floor-friction"),
        (["--rpm", "1", "1", "--duration-s", "1", "--heading-source", "x"], "--heading-source"),
        (["--rpm", "1", "1", "--duration-s", "1", "--seed", "-1"], "--seed"),
    ],
)
def test_bad_drive_input_exits_2_with_one_message_and_writes_nothing(tmp_path, capsys, argv,
                                                                      needle):
    out = tmp_path / "never"
    assert main(["drive", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "expected" in err or "invalid choice" in err
    assert err.count("\n") == 0
    assert not out.exists()


def test_odometry_is_the_same_whether_the_encoder_registers_wrap_or_not():
    kw = dict(left_rpm=55.0, right_rpm=40.0, duration_s=6.0, heading_source="encoders")
    wide = drive("ddmr_xl430", encoder_bits=32, **kw)
    narrow = drive("ddmr_xl430", encoder_bits=12, **kw)  # wraps every revolution
    counts = narrow.loop.trace["left_counts"]
    assert counts.min() >= -2048 and counts.max() < 2048
    assert np.any(np.diff(counts) < -2000)  # it did wrap, several times
    assert narrow.summary["odometry_pose"] == wide.summary["odometry_pose"]
