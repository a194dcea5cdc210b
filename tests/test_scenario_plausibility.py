"""Values that are valid but almost surely a unit mistake give one warning line each;
``--strict`` makes them exit status 2 with nothing written."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.scenario.plausibility import plausibility_warnings

ROOT = Path(__file__).resolve().parent.parent
ENV4 = ROOT / "scenarios" / "paper_b_env4.toml"
SPEED, YAW = 0.203, 2.49  # the XL430 robot's top speed and yaw rate


def _warnings(*sets: str) -> list[str]:
    return plausibility_warnings(load_scenario(ENV4, list(sets)), SPEED, YAW)


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.toml")), ids=lambda p: p.name)
def test_the_shipped_scenarios_raise_no_warning(path):
    from apf_mj.experiments.runner import unit_warnings
    from apf_mj.sim.scene import WorldCache

    s = load_scenario(path)
    world = WorldCache().get(s.robot, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
    assert unit_warnings(s, world.handles) == []


@pytest.mark.parametrize(("override", "key", "word"), [
    ("start.heading_rad=45", "start.heading_rad", "degrees"),
    ("start.heading_rad=-7", "start.heading_rad", "degrees"),
    ("sensors.lidar.fov_deg=4.71", "sensors.lidar.fov_deg", "radians"),
    ("controller.max_speed_mps=8", "controller.max_speed_mps", "top speed"),
    ("controller.max_yaw_rate_radps=90", "controller.max_yaw_rate_radps", "yaw rate"),
    ("controller.safe_distance_m=200", "controller.safe_distance_m", "arena"),
    ("goal.tolerance_m=0.0005", "goal.tolerance_m", "millimetre"),
    ("obstacles.0.radius_m=0.0002", "obstacles[0].radius_m", "millimetre"),
])
def test_each_rule_names_the_key(override, key, word):
    lines = _warnings(override)
    assert len(lines) == 1, lines
    assert f": {key}: " in lines[0] and word in lines[0] and "\n" not in lines[0]


def test_values_just_inside_every_rule_are_quiet():
    assert _warnings(f"start.heading_rad={2 * math.pi - 1e-6}", "controller.max_speed_mps=0.2",
                     "controller.max_yaw_rate_radps=2.4", "controller.safe_distance_m=9",
                     "goal.tolerance_m=0.001", "obstacles.0.radius_m=0",
                     "sensors.lidar.fov_deg=6.3") == []


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "apf_mj.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_run_warns_and_goes_on_and_strict_exits_2_writing_nothing(tmp_path):
    sets = ["--set", "start.heading_rad=45", "--set", "controller.max_speed_mps=8"]
    out = _cli("run", str(ENV4), *sets, "--out", "ok", "--no-mcap", "--no-plot", cwd=tmp_path)
    warned = [line for line in out.stderr.splitlines() if line.startswith("warning: ")]
    assert out.returncode in (0, 1) and len(warned) == 2
    assert any("start.heading_rad" in w for w in warned)
    assert any("controller.max_speed_mps" in w for w in warned)
    strict = _cli("run", str(ENV4), *sets, "--out", "strict", "--strict", cwd=tmp_path)
    assert strict.returncode == 2
    assert strict.stderr.strip().splitlines()[-1].startswith("error: --strict: ")
    assert not (tmp_path / "strict").exists()


def test_sweep_strict_exits_2_for_a_grid_value(tmp_path):
    out = _cli("sweep", str(ENV4), "--grid", "start.heading_rad=0,90", "--seeds", "0",
               "--out", "sw", "--strict", cwd=tmp_path)
    assert out.returncode == 2 and "start.heading_rad" in out.stderr
    assert not (tmp_path / "sw" / "results.jsonl").exists()


def test_obstacles_lower_than_the_lidar_are_warned_about_once():
    from apf_mj.experiments.runner import unit_warnings
    from apf_mj.sim.scene import WorldCache

    person = ROOT / "scenarios" / "paper_a_person.toml"
    s = load_scenario(person, ["sensors.lidar.enabled=true", "obstacles.0.height_m=0.3"])
    world = WorldCache().get(s.robot, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
    lines = unit_warnings(s, world.handles)
    assert len(lines) == 1 and ": obstacles[0].height_m: 0.3 m is below the lidar" in lines[0]
    tall = s.replace(["obstacles.0.height_m=1.7"])
    assert unit_warnings(tall, world.handles) == []


def test_a_robot_files_own_limits_are_what_the_warnings_hold_to(tmp_path):
    from robot_files import write_robot, write_scenario

    from apf_mj.experiments.runner import unit_warnings
    from apf_mj.sim.scene import WorldCache

    # the built-in's file with its wheels 8 cm farther apart: the same top speed (0.203 m/s),
    # a slower spin (0.203 / 0.1215 = 1.67 rad/s against 2.49)
    write_robot(tmp_path / "wide.xml", ('pos="0 0.0815 0"', 'pos="0 0.1215 0"'),
                ('pos="0 -0.0815 0"', 'pos="0 -0.1215 0"'))
    path = write_scenario(tmp_path / "wide.toml", "wide.xml")
    cache = WorldCache()

    def warnings_for(*sets: str) -> list[str]:
        s = load_scenario(path, list(sets))
        world = cache.get(s.robot_model, s.obstacles, (s.goal.x_m, s.goal.y_m),
                          s.goal.tolerance_m)
        return unit_warnings(s, world.handles)

    lines = warnings_for("controller.max_yaw_rate_radps=2.2")
    assert len(lines) == 1 and "controller.max_yaw_rate_radps" in lines[0]
    assert "top yaw rate 1.67 rad/s" in lines[0]
    assert warnings_for("controller.max_yaw_rate_radps=2.2", "robot=ddmr_xl430") == []
    assert warnings_for("controller.max_speed_mps=0.2") == []  # its top speed is 0.203 m/s
    assert len(warnings_for("controller.max_speed_mps=0.21")) == 1
