"""The keys the studio offers: from the controller's parameters and the scenario's tables."""

from __future__ import annotations

from pathlib import Path

import pytest

from apf_mj import load_scenario
from apf_mj.studio.keys import studio_keys, unit_of

ROOT = Path(__file__).resolve().parents[1]


def test_paper_b_keys_come_with_their_limits_units_and_values():
    keys = {k.key: k for k in studio_keys(load_scenario(ROOT / "scenarios/paper_b_env4.toml"))}
    k_att = keys["controller.k_att"]
    assert (k_att.kind, k_att.value, k_att.low, k_att.low_open) == ("float", 1.0, 0.0, True)
    assert keys["controller.safe_distance_m"].unit == "m"
    assert keys["controller.safe_distance_m"].label == "controller.safe_distance_m (m)"
    assert keys["controller.stop_fraction"].high == 1.0
    assert keys["floor.friction"].value == 1.0 and keys["floor.friction"].high == 5.0
    assert {"start.x_m", "start.y_m", "start.heading_rad", "sensors.gyro_noise_std_radps"} <= set(
        keys)
    assert "sensors.lidar.noise_std_m" not in keys  # no lidar in this scenario
    assert list(keys)[0].startswith("controller.")


def test_unset_keys_resolve_for_the_robot_and_choices_are_offered():
    from apf_mj.sim.scene import WorldCache
    from apf_mj.sim.simulation import robot_info

    s = load_scenario(ROOT / "scenarios/paper_b_env4.toml", controller="apf_robust")
    world = WorldCache().get(s.robot_model, s.obstacles, (s.goal.x_m, s.goal.y_m),
                             s.goal.tolerance_m)
    keys = {k.key: k for k in studio_keys(s, robot_info(world))}
    influence = keys["controller.influence_m"]
    assert influence.unset and influence.value is not None and influence.value > 0
    assert keys["controller.footprint"].kind == "choice"
    assert "rectangle" in keys["controller.footprint"].choices
    assert keys["controller.escape"].kind == "bool"


@pytest.mark.parametrize("value, low, high, want", [
    (1.0, 0.0, None, (0.0, 3.0)), (0.5, 0.0, 1.0, (0.0, 1.0)), (0.0, -10.0, 10.0, (-1.0, 1.0)),
    (-2.0, None, None, (-6.0, 6.0)),
])
def test_a_sliders_soft_range_stays_within_the_limits(value, low, high, want):
    from apf_mj.studio.keys import StudioKey

    k = StudioKey("controller.x", "float", value, "", low=low, high=high)
    assert k.soft_range() == pytest.approx(want)
    lo, hi = k.soft_range()
    step = k.step()
    assert 100 <= (hi - lo) / step <= 400
    assert f"{step:.0e}"[0] in "125"


def test_units_by_suffix():
    assert [unit_of(n) for n in ("k_att", "safe_distance_m", "max_speed_mps",
                                 "max_yaw_rate_radps", "heading_gain_per_s", "stall_window_s",
                                 "brake_decel_mps2", "fov_deg")] == [
        "", "m", "m/s", "rad/s", "1/s", "s", "m/s^2", "deg"]
