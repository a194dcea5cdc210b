"""``[sensors.lidar]`` and ``controller.map``: defaults, ranges, the cross checks, and how they
survive ``--controller``, ``Scenario.replace`` and reach the loop's settings."""

from __future__ import annotations

import pytest

from apf_mj.experiments.scenario import (
    LidarConfig,
    ScenarioError,
    describe_keys,
    load_scenario,
    parse_scenario,
)
from apf_mj.sim.config import loop_config

BASE = """\
name = "lidar"
robot = "ddmr_xl430"
duration_s = 10.0
[goal]
x_m = 1.5
y_m = 0.0
"""

SENSED = BASE + """\
[controller]
kind = "apf_force"
map = "sensed"
k_att = 2.0
[sensors.lidar]
enabled = true
beams = 180
"""


def _error(text: str, overrides=()) -> str:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "f.toml", overrides)
    assert "\n" not in str(info.value)
    return str(info.value)


def test_defaults_are_the_lds01_and_the_known_map():
    s = parse_scenario(BASE)
    assert s.sensors.lidar == LidarConfig()
    lidar = s.sensors.lidar
    assert (lidar.enabled, lidar.beams, lidar.range_min_m, lidar.range_max_m, lidar.rate_hz) == \
        (False, 360, 0.12, 3.5, 5.0)
    assert lidar.fov_deg == 360.0  # a full turn
    assert (lidar.noise_std_m, lidar.noise_range_fraction, lidar.dropout_fraction) == \
        (0.01, 0.01, 0.0)
    assert s.controller.map == "known"
    d = s.to_dict()
    assert d["controller"]["map"] == "known" and d["sensors"]["lidar"]["beams"] == 360
    config = loop_config(s)
    assert config.known_map and config.lidar is None


def test_a_sensed_map_with_the_lidar_reaches_the_loop():
    s = parse_scenario(SENSED)
    assert s.controller.map == "sensed" and s.controller.params.k_att == 2.0
    config = loop_config(s)
    assert not config.known_map
    assert config.lidar is not None and config.lidar.beams == 180
    assert config.lidar.range_max_m == 3.5 and config.lidar.dropout_fraction == 0.0
    assert config.lidar.fov_deg == 360.0
    assert loop_config(s.replace(["sensors.lidar.fov_deg=270"])).lidar.fov_deg == 270.0


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("sensors.lidar.beams=0",
         "sensors.lidar.beams: expected an integer >= 1 and <= 4096, got 0"),
        ("sensors.lidar.beams=4097",
         "sensors.lidar.beams: expected an integer >= 1 and <= 4096, got 4097"),
        ("sensors.lidar.beams=360.0",
         "sensors.lidar.beams: expected an integer >= 1 and <= 4096, got 360.0"),
        ("sensors.lidar.fov_deg=0",
         "sensors.lidar.fov_deg: expected a finite number > 0 and <= 360, got 0"),
        ("sensors.lidar.fov_deg=361",
         "sensors.lidar.fov_deg: expected a finite number > 0 and <= 360, got 361"),
        ("sensors.lidar.rate_hz=0",
         "sensors.lidar.rate_hz: expected a finite number > 0 and <= 1000, got 0"),
        ("sensors.lidar.dropout_fraction=1.0",
         "sensors.lidar.dropout_fraction: expected a finite number >= 0 and < 1, got 1.0"),
        ("sensors.lidar.noise_std_m=-0.1",
         "sensors.lidar.noise_std_m: expected a finite number >= 0 and <= 1, got -0.1"),
        ("sensors.lidar.range_min_m=3.5",
         "sensors.lidar.range_min_m: expected a range < sensors.lidar.range_max_m = 3.5, "
         "got 3.5"),
        ("sensors.lidar.enable=true",
         "sensors.lidar.enable: expected one of the keys enabled, beams, fov_deg, range_min_m, "
         "range_max_m, rate_hz, noise_std_m, noise_range_fraction, dropout_fraction, got "
         "unknown key 'enable' (did you mean 'enabled'?)"),
        ("controller.map=seen",
         "controller.map: expected one of 'known', 'sensed', got 'seen'"),
    ],
)
def test_lidar_and_map_errors_are_one_line(override, message):
    assert _error(BASE, [override]) == f"f.toml (overrides: {override}): {message}"


def test_a_sensed_map_needs_the_lidar():
    assert _error(BASE + '[controller]\nmap = "sensed"\n') == (
        "f.toml: controller.map: expected 'known' unless sensors.lidar.enabled = true (a sensed "
        "map is what the lidar sees), got 'sensed'"
    )
    message = _error(SENSED, ["sensors.lidar.enabled=false"])
    assert message.startswith("f.toml (overrides: sensors.lidar.enabled=false): controller.map: ")


@pytest.mark.parametrize("kind", ["apf_force", "distance_vector"])
def test_the_map_is_accepted_for_every_kind_and_survives_a_change_of_kind(kind, tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SENSED)
    s = load_scenario(path, controller=kind)
    assert s.controller.kind == kind and s.controller.map == "sensed"
    if kind != "apf_force":
        assert s.notes[0].endswith("; its key k_att is dropped")  # not map
    other = "distance_vector" if kind == "apf_force" else "apf_force"
    again = s.replace([f"controller.kind={other}"])
    assert again.controller.kind == other and again.controller.map == "sensed"
    assert parse_scenario(SENSED.replace("apf_force", kind).replace("k_att = 2.0\n", "")) \
        .controller.map == "sensed"


def test_the_keys_are_described():
    table = {key: (default, text) for key, default, text in describe_keys()}
    assert table["controller.map"][0] == '"known"'
    assert "Expected: one of 'known', 'sensed'." in table["controller.map"][1]
    assert table["sensors.lidar"][0] == "(table)"
    assert table["sensors.lidar.beams"][0] == "360"
    assert table["sensors.lidar.fov_deg"][0] == "360.0"
    assert "LDS-01" in table["sensors.lidar"][1]
    assert table["obstacles[].shape"][0] == '"circle"'
    assert table["obstacles[].size_x_m"][0] == "(unset)"
    keys = list(table)
    assert keys.index("controller.map") == keys.index("controller.kind") + 1
