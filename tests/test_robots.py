"""A robot is a file or a name: robot files relative to the scenario, register_robot, the
``apf_mj.robots`` entry points, unknown names; the same run from a copy of a built-in's file."""

from __future__ import annotations

import json
import re
import struct
import sys
from pathlib import Path
from types import SimpleNamespace

import mujoco
import pytest
from robot_files import BUILT_IN, write_robot, write_scenario

import apf_mj
from apf_mj.cli import main
from apf_mj.errors import RobotModelError, ScenarioError, UsageError
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario, parse_scenario
from apf_mj.experiments.sweep.api import sweep_rows
from apf_mj.sim import names, robot_contract, robots
from apf_mj.sim.robots import ENTRY_POINT_GROUP, RobotModel, RobotRegistry, is_robot_file
from apf_mj.sim.scene import WorldCache, build_world
from apf_mj.tools.drive import drive

#: Summary keys that depend on the machine, not on the simulation.
TIMING = ("wall_time_s", "real_time_factor")
#: The built-in names as an unknown name's message lists them: 'ddmr_xl430', 'castor_wmr', ...
BUILT_INS = ", ".join(map(repr, names.ROBOT_NAMES))


@pytest.fixture()
def registry(monkeypatch) -> RobotRegistry:
    """A fresh process registry without entry points (register_robot writes to it)."""
    fresh = RobotRegistry()
    monkeypatch.setattr(robots, "REGISTRY", fresh)
    monkeypatch.setattr(robots, "entry_points", lambda group: [])
    return fresh


def _physical(summary) -> dict:
    out = {k: v for k, v in summary.items() if k not in TIMING}
    out["scenario"] = {k: v for k, v in out["scenario"].items() if k != "robot"}
    return out


def test_a_copy_of_a_built_in_runs_as_the_built_in_does(tmp_path, monkeypatch):
    write_robot(tmp_path / "models" / "my_bot.xml")
    mine = load_scenario(write_scenario(tmp_path / "env.toml", "models/my_bot.xml"))
    theirs = load_scenario(write_scenario(tmp_path / "builtin.toml", BUILT_IN))
    monkeypatch.chdir(tmp_path / "models")  # the run does not depend on the current folder
    a, b = run_scenario(mine), run_scenario(theirs)
    assert a.summary["scenario"]["robot"] == "models/my_bot.xml"  # as the file gives it
    assert a.world.robot == str(tmp_path / "models" / "my_bot.xml")  # resolved, absolute
    assert b.world.robot == BUILT_IN
    assert a.summary["path_length_m"] > 0.01
    assert _physical(a.summary) == _physical(b.summary)


def test_a_relative_robot_file_is_resolved_against_the_scenario_file(tmp_path, monkeypatch):
    robot = write_robot(tmp_path / "scen" / "robots" / "r.xml")
    scenario = write_scenario(tmp_path / "scen" / "env.toml", "robots/r.xml")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    s = load_scenario(scenario)
    assert s.robot == "robots/r.xml"
    assert s.robot_model == RobotModel(str(robot), str(robot), "file")
    assert s.to_dict()["robot"] == "robots/r.xml"
    # an override is a path typed on a command line: relative to the current folder
    other = write_robot(elsewhere / "other.xml")
    assert load_scenario(scenario, ["robot=other.xml"]).robot_model.path == str(other)
    write_robot(tmp_path / "scen" / "beside.xml")
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(scenario, ["robot=beside.xml"])
    # text without a file: relative to the current folder
    write_robot(elsewhere / "robots" / "r.xml")
    text = scenario.read_text(encoding="utf-8")
    assert parse_scenario(text).robot_model.path == str(elsewhere / "robots" / "r.xml")


def test_replace_keeps_the_robot_checked_once(tmp_path, monkeypatch):
    write_robot(tmp_path / "r.xml")
    s = load_scenario(write_scenario(tmp_path / "env.toml", "r.xml"))
    calls = []
    monkeypatch.setattr(robot_contract, "check_robot_file", lambda *a: calls.append(a))
    cell = s.replace(["seed=4", "controller.k_att=2"])
    assert cell.robot_model == s.robot_model and calls == []
    assert s.replace(["robot=ddmr_xl430"]).robot_model.builtin
    s.replace(["robot=r.xml", "seed=1"])  # the same text: the same file
    assert calls == []


def test_worlds_are_cached_per_resolved_file(tmp_path):
    a = write_robot(tmp_path / "a" / "robot.xml")
    b = write_robot(tmp_path / "b" / "robot.xml")
    cache = WorldCache()
    wa = cache.get(load_scenario(write_scenario(tmp_path / "a" / "env.toml", "robot.xml"))
                   .robot_model, [], (1.5, 0.0), 0.1)
    wb = cache.get(str(b), [], (1.5, 0.0), 0.1)
    assert wa is not wb and (wa.robot, wb.robot) == (str(a), str(b))
    assert cache.get(a, [], (1.5, 0.0), 0.1) is wa  # the same file, however it is named


def test_a_robot_file_s_meshes_are_read_relative_to_it(tmp_path, monkeypatch):
    folder = tmp_path / "bot"
    (folder / "meshes").mkdir(parents=True)
    _write_stl(folder / "meshes" / "deck.stl")
    robot = write_robot(
        folder / "robot.xml",
        ('autolimits="true"/>', 'autolimits="true" meshdir="meshes"/>'),
        ("<asset>", '<asset>\n    <mesh name="deck_mesh" file="deck.stl"/>'),
        ('<site name="imu"', '<geom name="deck_shell" class="visual" type="mesh" '
                             'mesh="deck_mesh" pos="0 0 0.06"/>\n      <site name="imu"'))
    monkeypatch.chdir(tmp_path)
    world = build_world("bot/robot.xml")
    assert world.model.nmesh == 1 and world.robot == str(robot)
    xml = world.to_xml()  # model.xml: the mesh named by its absolute path
    assert f'file="{folder / "meshes" / "deck.stl"}"' in xml
    monkeypatch.chdir(folder / "meshes")
    assert mujoco.MjModel.from_xml_string(xml).nmesh == 1


def _write_stl(path) -> None:
    """A binary STL of a 4 cm cube."""
    v = [(x, y, z) for x in (-0.02, 0.02) for y in (-0.02, 0.02) for z in (0.0, 0.02)]
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1), (2, 3, 7),
             (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    data = b"\0" * 80 + struct.pack("<I", len(faces))
    for face in faces:
        data += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *v[i]) for i in face)
        data += b"\0\0"
    path.write_bytes(data)


# --- names: the built-ins, register_robot, entry points ---


def test_a_text_is_a_file_when_it_ends_in_xml_or_holds_a_separator():
    assert is_robot_file("my.xml") and is_robot_file("a/b") and is_robot_file("R.XML")
    assert not is_robot_file("ddmr_xl430") and not is_robot_file("my_bot")


def test_register_robot_is_apf_mj_s_and_names_a_file_for_scenarios(tmp_path, registry):
    path = write_robot(tmp_path / "my_bot.xml")
    assert apf_mj.register_robot is robots.register_robot
    model = apf_mj.register_robot("my_bot", path)
    assert model == RobotModel("my_bot", str(path), "registered")
    assert apf_mj.robot_names() == (*names.ROBOT_NAMES, "my_bot")
    s = parse_scenario(write_scenario(tmp_path / "env.toml", "my_bot").read_text())
    assert s.robot == "my_bot" and s.robot_model is model
    assert build_world("my_bot").robot == "my_bot"
    assert robots.register_robot("my_bot", path) == model  # the same file again: no change


def test_register_robot_refuses_taken_names_bad_names_and_bad_files(tmp_path, registry):
    good = write_robot(tmp_path / "good.xml")
    with pytest.raises(UsageError, match="'ddmr_xl430' is already registered .*replace=True"):
        robots.register_robot(BUILT_IN, good)
    robots.register_robot("mine", good)
    with pytest.raises(UsageError, match="'mine' is already registered"):
        robots.register_robot("mine", write_robot(tmp_path / "other.xml"))
    assert robots.register_robot("mine", tmp_path / "other.xml", replace=True).path == str(
        tmp_path / "other.xml")
    for bad in ("my.xml", "a/b", "", 3):
        with pytest.raises(UsageError, match="^name: expected a name of letters"):
            robots.register_robot(bad, good)  # type: ignore[arg-type]
    with pytest.raises(RobotModelError, match="^nope.xml: expected an existing MJCF file"):
        robots.register_robot("nope", "nope.xml")
    broken = write_robot(tmp_path / "broken.xml", ('<gyro name="gyro" site="imu"/>', ""))
    with pytest.raises(RobotModelError, match="sensor 'gyro': expected a gyro sensor"):
        robots.register_robot("broken", broken)
    assert "broken" not in robots.REGISTRY


class FakeEntryPoint:
    def __init__(self, name: str, value: str, dist: str | None = "user-robots") -> None:
        self.name = name
        self.value = value
        self.dist = None if dist is None else SimpleNamespace(name=dist)


@pytest.fixture()
def robot_package(tmp_path, monkeypatch):
    """A package ``apf_test_robots`` holding ``models/my_bot.xml`` and ``ROBOT_XML`` naming
    it (relative to the module), on ``sys.path`` for this test only."""
    package = tmp_path / "site" / "apf_test_robots"
    write_robot(package / "models" / "my_bot.xml")
    write_robot(package / "wheels" / "robot.xml")
    (package / "__init__.py").write_text('ROBOT_XML = "models/my_bot.xml"\n'
                                         'def robot_file():\n    return ROBOT_XML\n'
                                         'NOT_A_PATH = 3\n')
    (package / "wheels" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    yield package
    for name in [m for m in sys.modules if m.startswith("apf_test_robots")]:
        del sys.modules[name]


def _entry_points(monkeypatch, *eps: FakeEntryPoint) -> list[str]:
    groups: list[str] = []

    def fake(group):
        groups.append(group)
        return list(eps)

    monkeypatch.setattr(robots, "entry_points", fake)
    return groups


def test_entry_points_are_listed_and_imported_on_first_use(monkeypatch, robot_package):
    groups = _entry_points(
        monkeypatch, FakeEntryPoint("ep_bot", "apf_test_robots:ROBOT_XML"),
        FakeEntryPoint("ep_call", "apf_test_robots:robot_file", dist=None),
        FakeEntryPoint("ep_module", "apf_test_robots.wheels"),
        FakeEntryPoint(BUILT_IN, "apf_test_robots:ROBOT_XML"))
    fresh = RobotRegistry()
    assert fresh.names() == (*names.ROBOT_NAMES, "ep_bot", "ep_call", "ep_module")
    assert groups == [ENTRY_POINT_GROUP] and "apf_test_robots" not in sys.modules
    model = fresh.get("ep_bot")
    assert model == RobotModel("ep_bot", str(robot_package / "models" / "my_bot.xml"),
                               "entry point user-robots")
    assert fresh.get("ep_call").path == model.path and fresh.get("ep_call").source == \
        "entry point ?"
    assert fresh.get("ep_module").path == str(robot_package / "wheels" / "robot.xml")
    assert fresh.get(BUILT_IN).builtin  # an entry point does not shadow a built-in
    assert groups == [ENTRY_POINT_GROUP]


def test_a_scenario_names_an_entry_point_s_robot(tmp_path, monkeypatch, robot_package):
    _entry_points(monkeypatch, FakeEntryPoint("ep_bot", "apf_test_robots:ROBOT_XML"),
                  FakeEntryPoint("ep_bad", "apf_test_robots:NOT_A_PATH"))
    monkeypatch.setattr(robots, "REGISTRY", RobotRegistry())
    s = load_scenario(write_scenario(tmp_path / "env.toml", "ep_bot"))
    assert s.robot_model.source == "entry point user-robots"
    with pytest.raises(ScenarioError) as info:
        load_scenario(write_scenario(tmp_path / "bad.toml", "ep_bad"))
    assert str(info.value) == (
        f"{tmp_path / 'bad.toml'}: robot: expected a robot that loads, got robot 'ep_bad' "
        "(entry point 'apf_test_robots:NOT_A_PATH'): expected a path to an MJCF file, got 3")
    assert "ep_bad" in robots.REGISTRY  # still listed, fails again when used


def test_an_unknown_robot_name_lists_the_names_and_the_nearest(tmp_path, registry, capsys):
    with pytest.raises(ScenarioError) as info:
        load_scenario(write_scenario(tmp_path / "env.toml", "ddmr_xl43"))
    assert str(info.value) == (
        f"{tmp_path / 'env.toml'}: robot: expected one of {BUILT_INS} or an "
        "MJCF file (a path ending in .xml), got 'ddmr_xl43' (did you mean 'ddmr_xl430'?)")
    out = tmp_path / "out"
    assert main(["drive", "--robot", "castor", "--rpm", "1", "1", "--duration-s", "0.1",
                 "--out", str(out)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"error: --robot: expected one of {BUILT_INS} or an MJCF file (a path "
        "ending in .xml), got 'castor' (did you mean 'castor_wmr'?)")
    assert not out.exists()


def test_apf_mj_drive_takes_a_robot_file(tmp_path, monkeypatch, capsys):
    robot = write_robot(tmp_path / "my_bot.xml")
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    assert main(["drive", "--robot", "my_bot.xml", "--rpm", "20", "20", "--duration-s", "0.5",
                 "--out", str(out), "--no-mcap", "--no-plot"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["robot"] == str(robot) and summary["true_pose"][0] > 0.02
    assert capsys.readouterr().out.startswith("drive my_bot.xml ")


def test_a_lidar_needs_a_robot_with_a_lidar_site(tmp_path):
    write_robot(tmp_path / "blind.xml", ('<site name="lidar" pos="-0.02 0 0.075" size="0.005"/>',
                                         ""))
    scenario = write_scenario(tmp_path / "env.toml", "blind.xml")
    assert load_scenario(scenario).robot_model.path == str(tmp_path / "blind.xml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(scenario, ["sensors.lidar.enabled=true"])
    assert str(info.value) == (
        f"{scenario} (overrides: sensors.lidar.enabled=true): sensors.lidar.enabled: expected "
        "false for a robot without a 'lidar' site (blind.xml; docs/robots.md), got true")


def test_the_example_of_docs_robots_md_keeps_the_contract_and_drives(tmp_path, monkeypatch):
    doc = (Path(__file__).resolve().parent.parent / "docs" / "robots.md").read_text()
    (example,) = re.findall(r"```xml\n(.*?)```", doc, flags=re.S)
    (tmp_path / "my_robot.xml").write_text(example, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    world = build_world("my_robot.xml")
    h = world.handles
    assert (h.wheel_radius_m, h.half_track_m, h.lidar_height_m) == (0.05, 0.1, 0.13)
    # the no-load speed, 1 N m over 0.1 N m s/rad, under the Velocity Limit (955 units of 0.1)
    assert h.top_wheel_radps == pytest.approx(10.0)
    straight = drive("my_robot.xml", 60.0, 60.0, 1.0).summary
    assert straight["failure"] is None and 0.25 < straight["true_pose"][0] < 0.3142
    spin = drive("my_robot.xml", -30.0, 30.0, 0.5).summary
    assert spin["true_pose"][2] > 0.6 and abs(spin["true_pose"][0]) < 1e-3


def test_a_sweep_runs_a_robot_file_relative_to_its_scenario(tmp_path, monkeypatch):
    write_robot(tmp_path / "models" / "my_bot.xml")
    scenario = write_scenario(tmp_path / "env.toml", "models/my_bot.xml", duration_s=0.5)
    monkeypatch.chdir(tmp_path / "models")
    rows = sweep_rows(scenario, {"controller.k_att": [0.5, 2.0]}, seeds=[0], workers=1)
    assert [r["summary"]["scenario"]["robot"] for r in rows] == ["models/my_bot.xml"] * 2
    assert all(r["summary"]["path_length_m"] > 0.005 for r in rows)
