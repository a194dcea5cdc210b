"""The spin test (apf_mj.tools.spin): a differential drive turns with its wheels' spacing, a
skid-steer with a wider effective track; bad arguments are refused."""

from __future__ import annotations

import pytest

from apf_mj.sim import names
from apf_mj.sim.robot import robot_handles
from apf_mj.tools.spin import measure_effective_track


def test_a_differential_drive_spins_with_its_wheels_spacing():
    result = measure_effective_track("ddmr_xl430", wheel_radps=3.0, duration_s=3.0,
                                     spin_up_s=1.0)
    assert result.track_m == pytest.approx(0.163)
    assert result.ratio == pytest.approx(1.0, abs=0.005)
    assert result.yaw_rate_radps == pytest.approx(2 * result.wheel_speed_mps / 0.163, rel=0.005)
    assert result.drift_m < 0.005 and result.window_s == pytest.approx(2.0)


def test_the_jackal_spins_with_the_effective_track_its_file_states():
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(names.robot_model_path("jackal")))
    stated = robot_handles(model).effective_track_m
    result = measure_effective_track("jackal")  # 10 rad/s at the wheels, friction 1
    assert result.effective_track_m == pytest.approx(stated, abs=0.001)
    assert 1.45 < result.ratio < 1.52
    # the wheels run under their command while the tyres scrub (a proportional loop)
    assert 0.9 * 10.0 * 0.098 < result.wheel_speed_mps < 10.0 * 0.098
    # on a slippery floor it turns with nearly the same track (Coulomb: independent of mu)
    slippery = measure_effective_track("jackal", friction=0.3, duration_s=4.0)
    assert slippery.effective_track_m == pytest.approx(stated, rel=0.01)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"wheel_radps": 0.0}, "wheel_radps: expected a finite speed > 0"),
    ({"wheel_radps": float("nan")}, "wheel_radps: expected a finite speed > 0"),
    ({"spin_up_s": 6.0}, "spin_up_s: expected 0 <= spin_up_s < duration_s"),
])
def test_bad_arguments_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        measure_effective_track("ddmr_xl430", **kwargs)
