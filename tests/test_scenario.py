"""Tests of apf_mj.experiments.scenario: schema defaults, round trips, error messages, overrides.

The controller registry's part (registered kinds, import paths, --controller) is in
tests/test_scenario_controllers.py.
"""

from __future__ import annotations

import dataclasses
import json
import math
import pickle
import re
from pathlib import Path
from typing import Any, get_args, get_origin, get_type_hints

import pytest
from helpers import builtin_registry

from apf_mj.control.controllers import ApfForceParams, DistanceVectorParams
from apf_mj.control.controllers.distance_vector import PAPER_A_DEFAULTS
from apf_mj.control.registry import controller_kinds, controller_spec
from apf_mj.experiments.scenario import (
    ControllerConfig,
    Expect,
    Floor,
    Goal,
    Obstacle,
    Pose2,
    Scenario,
    ScenarioError,
    SensorConfig,
    SimConfig,
    Waypoint,
    describe_keys,
    load_scenario,
    parse_scenario,
    scenario_from_dict,
)
from apf_mj.experiments.scenario.controller import controller_params
from apf_mj.sim.names import POINT_OBSTACLE_RADIUS_M, ROBOT_NAMES

ROBOT = ROBOT_NAMES[0]
MINIMAL = f"""\
name = "minimal"
robot = "{ROBOT}"
duration_s = 10.0
[goal]
x_m = 1.5
y_m = 0.0
"""

FULL = f"""\
name = "full"
robot = "{ROBOT}"
seed = 7
duration_s = 120
[start]
x_m = -0.5
y_m = 0.25
heading_rad = 0.1
[goal]
x_m = 1.5
y_m = -0.5
tolerance_m = 0.05
[floor]
friction = 0.8
[controller]
kind = "apf_force"
k_att = 2.0
k_rep = 0.05
safe_distance_m = 0.3
max_speed_mps = 0.2
speed_gain_mps = 0.15
heading_gain_per_s = 3.0
max_yaw_rate_radps = 2.0
stop_fraction = 1.0
stall_window_s = 5.0
stall_progress_m = 0.02
escape_progress_m = 0.06
escape_timeout_s = 30.0
[[obstacles]]
x_m = 0.5
y_m = 0.0
[[obstacles]]
x_m = 1.0
y_m = 0.3
radius_m = 0.1
height_m = 0.5
[sim]
physics_dt_s = 0.001
ctrl_dt_s = 0.003
[sensors]
heading_source = "encoders"
gyro_noise_std_radps = 0.01
gyro_bias_radps = -0.001
encoder_bits = 12
[expect]
reached = true
max_goal_error_m = 0.1
min_clearance_m = 0.0
max_collisions = 0
max_time_to_goal_s = 100.0
seeds = [0, 1, 2]
"""


@pytest.fixture
def builtin_kinds(monkeypatch: pytest.MonkeyPatch) -> None:
    """A registry of the built-in kinds only (whatever other tests registered or is installed)."""
    builtin_registry(monkeypatch)


def write(tmp_path: Path, text: str, name: str = "scenario.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def doc(
    top: str = "",
    tables: str = "",
    *,
    drop: tuple[str, ...] = (),
    goal: str | None = "x_m = 1.5\ny_m = 0.0\n",
) -> str:
    """A scenario: the minimal one, some top-level keys dropped or added, tables appended."""
    base = {"name": '"t"', "robot": f'"{ROBOT}"', "duration_s": "10.0"}
    text = "".join(f"{k} = {v}\n" for k, v in base.items() if k not in drop) + top + "\n"
    if goal is not None:
        text += "[goal]\n" + goal + "\n"
    return text + tables


def obstacles(n: int, x: float = 5.0, y: float = 5.0) -> str:
    return f"[[obstacles]]\nx_m = {x}\ny_m = {y}\n" * n


def mover(path: str, speed: str | None = "1.5", x: float = 5.0, y: float = 5.0) -> str:
    """A moving obstacle at (x, y) with ``path = <path>`` (TOML text) and a speed."""
    text = f"[[obstacles]]\nx_m = {x}\ny_m = {y}\npath = {path}\n"
    return text + ("" if speed is None else f"speed_mps = {speed}\n")


def waypoints(*points: tuple[float, float]) -> str:
    return "".join(f"[[waypoints]]\nx_m = {x}\ny_m = {y}\n" for x, y in points)


#: A round obstacle of radius 0.2 m at (1, 0).
ROUND = "[[obstacles]]\nx_m = 1\ny_m = 0\nradius_m = 0.2\n"
#: A [controller] table selecting paper A's law.
DV = '[controller]\nkind = "distance_vector"\n'


# -------------------------------------------------------------------------------------------
# Loading valid files
# -------------------------------------------------------------------------------------------


def test_minimal_file_gets_all_defaults(tmp_path: Path) -> None:
    path = write(tmp_path, MINIMAL)
    s = load_scenario(path)
    # the loader fills the kind's defaults; a ControllerConfig built in Python keeps params=None
    assert s == Scenario(name="minimal", robot=ROBOT, duration_s=10.0, goal=Goal(x_m=1.5, y_m=0.0),
                         controller=ControllerConfig(params=ApfForceParams()))
    assert s.source == str(path)
    assert s.seed == 0
    assert s.start == Pose2()
    assert s.floor == Floor()
    assert s.controller == ControllerConfig("apf_force", ApfForceParams())
    assert ControllerConfig().params is None and controller_params(ControllerConfig()) == \
        ApfForceParams()
    assert s.controller.kind == "apf_force"
    assert s.controller.params == ApfForceParams()
    assert s.obstacles == ()
    assert s.sim == SimConfig()
    assert s.sim.substeps == 4
    assert s.sensors == SensorConfig()
    assert s.expect == Expect()
    assert s.goal.tolerance_m == 0.1


def test_full_file_loads_and_round_trips(tmp_path: Path) -> None:
    s = load_scenario(write(tmp_path, FULL))
    assert s.seed == 7
    assert s.duration_s == 120.0 and isinstance(s.duration_s, float)
    assert s.start == Pose2(x_m=-0.5, y_m=0.25, heading_rad=0.1)
    assert s.goal == Goal(x_m=1.5, y_m=-0.5, tolerance_m=0.05)
    assert s.floor.friction == 0.8
    assert s.controller.params.k_att == 2.0
    assert s.controller.params.stop_fraction == 1.0
    assert s.controller.params.escape_timeout_s == 30.0
    assert s.obstacles == (
        Obstacle(x_m=0.5, y_m=0.0),
        Obstacle(x_m=1.0, y_m=0.3, radius_m=0.1, height_m=0.5),
    )
    assert s.sim.substeps == 3
    assert s.sensors == SensorConfig("encoders", 0.01, -0.001, 12)
    assert s.expect == Expect(True, 0.1, 0.0, 0, 100.0, (0, 1, 2))

    d = s.to_dict()
    assert json.loads(json.dumps(d)) == d
    assert d["controller"]["kind"] == "apf_force"
    assert d["controller"]["k_att"] == 2.0
    assert "apf_force" not in d["controller"]
    assert "source" not in d
    assert d["obstacles"][1] == {
        "shape": "circle",  # only a circle's keys
        "x_m": 1.0,
        "y_m": 0.3,
        "radius_m": 0.1,
        "height_m": 0.5,
        "speed_mps": 0.0,  # a static obstacle: defaults resolved, the empty path left out
        "path_mode": "stop",
        "start_time_s": 0.0,
    }
    again = scenario_from_dict(d)
    assert again == s
    assert again.source == "<dict>"
    assert scenario_from_dict(json.loads(json.dumps(d))) == s
    assert parse_scenario(FULL) == s


def test_to_dict_of_minimal_is_resolved_and_round_trips() -> None:
    s = parse_scenario(MINIMAL, "m.toml")
    d = s.to_dict()
    assert d["sim"] == {"physics_dt_s": 0.005, "ctrl_dt_s": 0.02, "stuck_timeout_s": 30.0,
                        "step_timeout_s": 10.0}
    assert d["expect"] == {"seeds": [], "maps": []}  # unset optional keys are left out
    assert d["controller"]["k_rep"] == 0.05
    assert scenario_from_dict(d) == s
    assert hash(scenario_from_dict(d)) == hash(s)


def test_scenario_from_dict_does_not_mutate_and_accepts_none_for_optional() -> None:
    d = parse_scenario(MINIMAL).to_dict()
    d["expect"]["reached"] = None
    snapshot = json.dumps(d)
    s = scenario_from_dict(d, source="mine")
    assert s.expect.reached is None and s.source == "mine"
    assert json.dumps(d) == snapshot


def test_scenario_from_dict_takes_overrides_and_a_controller_as_load_scenario_does() -> None:
    d = parse_scenario(MINIMAL).to_dict()
    snapshot = json.dumps(d)
    s = scenario_from_dict(d, "mine", overrides=["duration_s=7"], controller="distance_vector")
    assert (s.duration_s, s.controller.kind) == (7.0, "distance_vector")
    assert s.notes and "dropped" in s.notes[0]  # apf_force's keys, as load_scenario says
    assert json.dumps(d) == snapshot
    with pytest.raises(ScenarioError, match=r"mine \(overrides: duration_s=-1\)"):
        scenario_from_dict(d, "mine", overrides=["duration_s=-1"])


def test_int_accepted_for_float_and_converted() -> None:
    s = parse_scenario(doc(tables="[floor]\nfriction = 1\n"))
    assert isinstance(s.floor.friction, float)
    assert isinstance(s.goal.y_m, float)


BOUNDARY_CASES = [
    doc(top="duration_s = 3600", drop=("duration_s",)),
    doc(tables="[floor]\nfriction = 5\n"),
    doc(tables="[sensors]\nencoder_bits = 8\n"),
    doc(tables="[sensors]\ngyro_noise_std_radps = 0\ngyro_bias_radps = 10\n"),
    doc(tables="[sim]\nphysics_dt_s = 0.01\nctrl_dt_s = 1\n"),
    doc(tables="[controller]\nstop_fraction = 1\n"),
    doc(top=f"seed = {2**32 - 1}"),
    doc(tables=obstacles(1000)),
    doc(tables="[[obstacles]]\nx_m = 0.02\ny_m = 0.0\n"),  # point obstacle 2 cm from start
    doc(tables="[[obstacles]]\nx_m = 0.5\ny_m = 0\nradius_m = 0.5\n"),  # start on the surface
    doc(tables="[start]\nx_m = -1000\ny_m = 1000\n"),
    "\ufeff" + MINIMAL,
]


@pytest.mark.parametrize(
    "text", BOUNDARY_CASES, ids=[f"case{i}" for i in range(len(BOUNDARY_CASES))]
)
def test_boundary_values_accepted(text: str) -> None:
    assert isinstance(parse_scenario(text), Scenario)


def test_ctrl_dt_multiple_within_relative_tolerance() -> None:
    s = parse_scenario(doc(tables="[sim]\nphysics_dt_s = 0.001\nctrl_dt_s = 0.007\n"))
    assert s.sim.substeps == 7


# -------------------------------------------------------------------------------------------
# Errors: one line naming the source, the key and what was expected
# -------------------------------------------------------------------------------------------

ERROR_CASES: list[tuple[str, str, str]] = [
    # (id, text, dotted key)
    ("unknown-top", doc(top="colour = 1"), "colour"),
    ("unknown-goal", doc(goal="x_m = 1\ny_m = 0\ntolerence_m = 0.1\n"), "goal.tolerence_m"),
    ("unknown-start", doc(tables="[start]\nz_m = 1\n"), "start.z_m"),
    ("unknown-controller", doc(tables="[controller]\nk_atr = 1\n"), "controller.k_atr"),
    ("unknown-obstacle", doc(tables=obstacles(2) + "speed = 1\n"), "obstacles[1].speed"),
    ("unknown-sim-table", doc(tables="[sim.extra]\na = 1\n"), "sim.extra"),
    ("missing-name", doc(drop=("name",)), "name"),
    ("missing-robot", doc(drop=("robot",)), "robot"),
    ("missing-duration", doc(drop=("duration_s",)), "duration_s"),
    ("missing-goal", doc(goal=None), "goal"),
    ("missing-goal-y", doc(goal="x_m = 1\n"), "goal.y_m"),
    ("missing-obstacle-x", doc(tables="[[obstacles]]\ny_m = 3\n"), "obstacles[0].x_m"),
    ("type-name", doc(top="name = 3", drop=("name",)), "name"),
    ("type-duration-str", doc(top='duration_s = "10"', drop=("duration_s",)), "duration_s"),
    ("type-bool-for-float", doc(tables="[floor]\nfriction = true\n"), "floor.friction"),
    ("type-bool-for-int", doc(top="seed = true"), "seed"),
    ("type-float-for-int", doc(top="seed = 1.0"), "seed"),
    ("type-float-for-bits", doc(tables="[sensors]\nencoder_bits = 12.5\n"), "sensors.encoder_bits"),
    ("type-table-scalar", doc(top="start = 5"), "start"),
    ("type-controller-scalar", doc(top='controller = "apf_force"'), "controller"),
    ("type-reached", doc(tables='[expect]\nreached = "yes"\n'), "expect.reached"),
    ("type-date", doc(top="duration_s = 1979-05-27", drop=("duration_s",)), "duration_s"),
    ("nan", doc(top="duration_s = nan", drop=("duration_s",)), "duration_s"),
    ("inf", doc(goal="x_m = inf\ny_m = 0\n"), "goal.x_m"),
    ("neg-inf", doc(tables="[start]\nheading_rad = -inf\n"), "start.heading_rad"),
    ("nan-gain", doc(tables="[controller]\nk_att = nan\n"), "controller.k_att"),
    ("range-duration-0", doc(top="duration_s = 0", drop=("duration_s",)), "duration_s"),
    ("range-duration-big", doc(top="duration_s = 3600.5", drop=("duration_s",)), "duration_s"),
    ("range-tolerance", doc(goal="x_m = 1\ny_m = 0\ntolerance_m = 0\n"), "goal.tolerance_m"),
    ("range-tolerance-big", doc(goal="x_m = 1\ny_m = 0\ntolerance_m = 11\n"), "goal.tolerance_m"),
    ("range-friction", doc(tables="[floor]\nfriction = 5.5\n"), "floor.friction"),
    ("range-friction-0", doc(tables="[floor]\nfriction = 0\n"), "floor.friction"),
    (
        "range-radius",
        doc(tables="[[obstacles]]\nx_m = 5\ny_m = 5\nradius_m = -0.1\n"),
        "obstacles[0].radius_m",
    ),
    (
        "range-radius-big",
        doc(tables="[[obstacles]]\nx_m = 500\ny_m = 500\nradius_m = 51\n"),
        "obstacles[0].radius_m",
    ),
    (
        "range-height",
        doc(tables=obstacles(3) + "height_m = 0\n"),
        "obstacles[2].height_m",
    ),
    ("range-position", doc(goal="x_m = 1000.5\ny_m = 0\n"), "goal.x_m"),
    ("range-position-obstacle", doc(tables=obstacles(1, y=-1001)), "obstacles[0].y_m"),
    ("range-start", doc(tables="[start]\ny_m = 2000\n"), "start.y_m"),
    ("range-physics-dt", doc(tables="[sim]\nphysics_dt_s = 0.02\n"), "sim.physics_dt_s"),
    ("range-ctrl-dt", doc(tables="[sim]\nctrl_dt_s = 2.0\n"), "sim.ctrl_dt_s"),
    ("range-noise", doc(tables="[sensors]\ngyro_noise_std_radps = -1\n"), "sensors.gyro_noise"),
    ("range-bias", doc(tables="[sensors]\ngyro_bias_radps = 10.5\n"), "sensors.gyro_bias_radps"),
    ("range-bits-low", doc(tables="[sensors]\nencoder_bits = 7\n"), "sensors.encoder_bits"),
    ("range-bits-high", doc(tables="[sensors]\nencoder_bits = 33\n"), "sensors.encoder_bits"),
    ("range-gain", doc(tables="[controller]\nk_rep = 0\n"), "controller.k_rep"),
    ("range-speed", doc(tables="[controller]\nmax_speed_mps = -0.1\n"), "controller.max_speed"),
    ("range-stop", doc(tables="[controller]\nstop_fraction = 1.5\n"), "controller.stop_fraction"),
    ("range-seed-neg", doc(top="seed = -1"), "seed"),
    ("range-seed-big", doc(top=f"seed = {2**32}"), "seed"),
    ("range-int-huge", doc(top=f"duration_s = {10**400}", drop=("duration_s",)), "duration_s"),
    ("empty-name", doc(top='name = ""', drop=("name",)), "name"),
    ("blank-name", doc(top='name = "   "', drop=("name",)), "name"),
    ("unknown-robot", doc(top='robot = "turtlebot"', drop=("robot",)), "robot"),
    ("unknown-kind", doc(tables='[controller]\nkind = "pid"\n'), "controller.kind"),
    ("kind-not-str", doc(tables="[controller]\nkind = 1\n"), "controller.kind"),
    (
        "ctrl-not-multiple",
        doc(tables="[sim]\nphysics_dt_s = 0.002\nctrl_dt_s = 0.005\n"),
        "sim.ctrl_dt_s",
    ),
    (
        "ctrl-below-physics",
        doc(tables="[sim]\nphysics_dt_s = 0.004\nctrl_dt_s = 0.002\n"),
        "sim.ctrl_dt_s",
    ),
    ("heading-source", doc(tables='[sensors]\nheading_source = "lidar"\n'), "sensors.heading"),
    ("obstacles-not-list", doc(top="obstacles = 3"), "obstacles"),
    ("obstacles-not-tables", doc(top="obstacles = [1, 2]"), "obstacles[0]"),
    ("obstacles-too-many", doc(tables=obstacles(1001)), "obstacles"),
    (
        "start-in-obstacle",
        doc(tables=obstacles(2) + "[[obstacles]]\nx_m = 0.1\ny_m = 0\nradius_m = 0.2\n"),
        "start",
    ),
    (
        "start-in-point-obstacle",
        doc(tables=f"[[obstacles]]\nx_m = {POINT_OBSTACLE_RADIUS_M / 2}\ny_m = 0\n"),
        "start",
    ),
    ("goal-in-obstacle", doc(tables=obstacles(1, x=1.5, y=0.05) + "radius_m = 0.1\n"), "goal"),
    ("seeds-not-list", doc(tables="[expect]\nseeds = 3\n"), "expect.seeds"),
    ("seeds-negative", doc(tables="[expect]\nseeds = [0, -1]\n"), "expect.seeds[1]"),
    ("seeds-float", doc(tables="[expect]\nseeds = [0, 1.0]\n"), "expect.seeds[1]"),
    ("seeds-bool", doc(tables="[expect]\nseeds = [true]\n"), "expect.seeds[0]"),
    ("seeds-duplicate", doc(tables="[expect]\nseeds = [3, 1, 3]\n"), "expect.seeds[2]"),
    ("expect-collisions", doc(tables="[expect]\nmax_collisions = -1\n"), "expect.max_collisions"),
    ("expect-unknown", doc(tables="[expect]\nreach = true\n"), "expect.reach"),
    # moving obstacles
    ("path-empty", doc(tables=mover("[]")), "obstacles[0].path"),
    ("path-not-array", doc(tables=mover("3")), "obstacles[0].path"),
    ("path-table", doc(tables=mover("{x_m = 1, y_m = 2}")), "obstacles[0].path"),
    ("path-flat", doc(tables=mover("[1, 2]")), "obstacles[0].path[0]"),
    ("path-short-pair", doc(tables=mover("[[1, 2], [3]]")), "obstacles[0].path[1]"),
    ("path-long-pair", doc(tables=mover("[[1, 2, 3]]")), "obstacles[0].path[0]"),
    ("path-bool", doc(tables=mover("[[1, true]]")), "obstacles[0].path[0]"),
    ("path-string", doc(tables=mover('[["1", 2]]')), "obstacles[0].path[0]"),
    ("path-nan", doc(tables=mover("[[nan, 2]]")), "obstacles[0].path[0]"),
    ("path-range", doc(tables=mover("[[5, 5], [0, 1000.5]]")), "obstacles[0].path[1]"),
    ("path-too-many", doc(tables=mover("[" + "[1, 1], " * 1001 + "]")), "obstacles[0].path"),
    ("speed-missing", doc(tables=mover("[[1, 1]]", speed=None)), "obstacles[0].speed_mps"),
    ("speed-zero", doc(tables=mover("[[1, 1]]", speed="0")), "obstacles[0].speed_mps"),
    ("speed-negative", doc(tables=mover("[[1, 1]]", speed="-1.5")), "obstacles[0].speed_mps"),
    ("speed-too-fast", doc(tables=mover("[[1, 1]]", speed="20.5")), "obstacles[0].speed_mps"),
    ("speed-no-path", doc(tables=obstacles(2) + "speed_mps = 1.5\n"), "obstacles[1].speed_mps"),
    (
        "path-mode-unknown",
        doc(tables=mover("[[1, 1]]") + 'path_mode = "bounce"\n'),
        "obstacles[0].path_mode",
    ),
    (
        "path-mode-no-path",
        doc(tables=obstacles(1) + 'path_mode = "loop"\n'),
        "obstacles[0].path_mode",
    ),
    (
        "start-time-negative",
        doc(tables=mover("[[1, 1]]") + "start_time_s = -1\n"),
        "obstacles[0].start_time_s",
    ),
    (
        "start-time-no-path",
        doc(tables=obstacles(1) + "start_time_s = 2\n"),
        "obstacles[0].start_time_s",
    ),
    ("start-in-mover", doc(tables=mover("[[5, 5]]", x=0.0, y=0.05) + "radius_m = 0.1\n"), "start"),
    # waypoints
    ("waypoint-in-obstacle", doc(tables=waypoints((3, 3), (1, 0.1)) + ROUND), "waypoints[1]"),
    (
        "waypoint-in-point-obstacle",
        doc(tables=waypoints((3, 3)) + "[[obstacles]]\nx_m = 3.005\ny_m = 3\n"),
        "waypoints[0]",
    ),
    (
        "waypoint-in-mover-start",
        doc(tables=waypoints((1, 0.1)) + mover("[[5, 5]]", x=1.0, y=0.0) + "radius_m = 0.3\n"),
        "waypoints[0]",
    ),
    ("waypoint-missing-y", doc(tables="[[waypoints]]\nx_m = 1\n"), "waypoints[0].y_m"),
    (
        "waypoint-tolerance-0",
        doc(tables=waypoints((1, 1)) + "tolerance_m = 0\n"),
        "waypoints[0].tol",
    ),
    ("waypoint-unknown", doc(tables=waypoints((1, 1)) + "speed = 1\n"), "waypoints[0].speed"),
    ("waypoint-range", doc(tables=waypoints((1, -1000.5))), "waypoints[0].y_m"),
    ("waypoints-not-tables", doc(top="waypoints = [[1, 2]]"), "waypoints[0]"),
    ("waypoints-too-many", doc(tables=waypoints(*[(1, 1)] * 1001)), "waypoints"),
    # the distance_vector kind
    ("dv-key-under-apf", doc(tables="[controller]\neta = 100\n"), "controller.eta"),
    ("apf-key-under-dv", doc(tables=DV + "k_att = 1\n"), "controller.k_att"),
    ("dv-unknown", doc(tables=DV + "etta = 1\n"), "controller.etta"),
    ("dv-eta", doc(tables=DV + "eta = 0\n"), "controller.eta"),
    ("dv-omega", doc(tables=DV + "omega_max_radps = -0.6\n"), "controller.omega_max_radps"),
    ("dv-influence", doc(tables=DV + "influence_m = 0.001\n"), "controller.influence_m"),
    ("dv-offset", doc(tables=DV + "control_point_offset_m = -0.4\n"), "controller.control_poi"),
    ("dv-stop", doc(tables=DV + "stop_fraction = 0\n"), "controller.stop_fraction"),
]


@pytest.mark.parametrize(
    ("text", "key"), [c[1:] for c in ERROR_CASES], ids=[c[0] for c in ERROR_CASES]
)
def test_error_names_source_key_and_expected(tmp_path: Path, text: str, key: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ")
    assert key in message
    assert info.value.key.startswith(key)
    assert ": expected " in message
    assert ", got " in message
    assert "\n" not in message


def test_unknown_key_lists_accepted_keys_and_suggests() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(tables="[controller]\nk_atr = 1\n"), "f.toml")
    message = str(info.value)
    assert "k_att" in message and "kind" in message and "escape_timeout_s" in message
    assert "did you mean 'k_att'" in message


def test_unknown_robot_lists_robot_names() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(top='robot = "x"', drop=("robot",)), "f.toml")
    assert all(repr(name) in str(info.value) for name in ROBOT_NAMES)


def test_unknown_kind_lists_kinds() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(tables='[controller]\nkind = "x"\n'), "f.toml")
    assert all(repr(kind) in str(info.value) for kind in controller_kinds())
    assert str(info.value) == (
        "f.toml: controller.kind: expected one of "
        + ", ".join(map(repr, controller_kinds()))
        + ", got 'x'"
    )


def test_obstacle_overlap_names_both() -> None:
    text = doc(tables=obstacles(2) + "[[obstacles]]\nx_m = 0.0\ny_m = 0.05\nradius_m = 0.1\n")
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "f.toml")
    message = str(info.value)
    assert message.startswith("f.toml: start: expected ")
    assert "obstacles[2]" in message


@pytest.mark.parametrize(
    ("value", "got"),
    [("nan", "nan"), ("inf", "inf"), ("-inf", "-inf"), ("true", "True"), ("false", "False")],
)
def test_non_finite_and_bool_rejected_for_every_float(
    value: str, got: str, builtin_kinds: None
) -> None:
    base = parse_scenario(MINIMAL, "m.toml")
    float_keys = [
        (key, description)
        for key, _, description in describe_keys()
        if "finite number" in description and "[]" not in key
    ]
    assert len(float_keys) > 30
    for key, description in float_keys:
        kind = _kind_of(description)
        sets = [f"controller.kind={kind}"] if kind else []
        with pytest.raises(ScenarioError) as info:
            base.replace([*sets, f"{key}={value}"])
        assert str(info.value).endswith(f", got {got}"), key
        assert info.value.key == key


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(str(path)) and "expected" in message and "no such file" in message


def test_directory(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    message = str(info.value)
    assert message.startswith(str(tmp_path)) and "expected" in message and "directory" in message


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(MINIMAL.replace('"minimal"', '"caf\xe9"').encode("latin-1"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value).startswith(f"{path}:1: expected UTF-8")
    assert info.value.line == 1


@pytest.mark.parametrize(
    ("text", "line"),
    [
        (MINIMAL + "[goal]\nx_m = 2\n", 7),
        ('name = "a"\nrobot = \nduration_s = 1\n', 2),
        ('name = "a\n', 1),
        (MINIMAL + "x_m = [1,\n", 7),
    ],
)
def test_toml_syntax_error_names_file_and_line(tmp_path: Path, text: str, line: int) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert message.startswith(f"{path}:{line}: expected valid TOML, got ")
    assert info.value.line == line
    assert "\n" not in message


def test_top_level_not_a_table() -> None:
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict([1, 2], "d")  # type: ignore[arg-type]
    assert str(info.value).startswith("d: expected a table")


def test_error_pickles() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(top="seed = -1"), "f.toml")
    again = pickle.loads(pickle.dumps(info.value))
    assert str(again) == str(info.value)
    assert again.key == "seed"


# -------------------------------------------------------------------------------------------
# Overrides
# -------------------------------------------------------------------------------------------


def test_overrides_numbers_strings_bools_and_indexed_obstacles(tmp_path: Path) -> None:
    path = write(tmp_path, FULL)
    s = load_scenario(
        path,
        [
            "controller.k_att=3",
            "seed = 11",
            "robot=" + ROBOT,
            'name="a b"',
            "sensors.heading_source=gyro",
            "expect.reached=false",
            "obstacles.1.x_m=0.9",
            "obstacles.2={x_m = 4, y_m = 4}",
            "obstacles.3.x_m=6",
            "obstacles.3.y_m=6",
            "expect.seeds=[5, 6]",
            "start={x_m = 0.1}",
            "duration_s=1e3",
        ],
    )
    assert s.controller.params.k_att == 3.0
    assert s.seed == 11
    assert s.robot == ROBOT
    assert s.name == "a b"
    assert s.sensors.heading_source == "gyro"
    assert s.expect.reached is False
    assert s.obstacles[1].x_m == 0.9 and s.obstacles[1].radius_m == 0.1
    assert s.obstacles[2] == Obstacle(4.0, 4.0)
    assert s.obstacles[3] == Obstacle(6.0, 6.0)
    assert len(s.obstacles) == 4
    assert s.expect.seeds == (5, 6)
    assert s.start == Pose2(x_m=0.1)
    assert s.duration_s == 1000.0
    assert s.source == str(path)


def test_overrides_create_missing_tables_and_arrays() -> None:
    s = parse_scenario(
        MINIMAL, overrides=["floor.friction=0.5", "obstacles.0.x_m=3", "obstacles.0.y_m=3"]
    )
    assert s.floor.friction == 0.5
    assert s.obstacles == (Obstacle(3.0, 3.0),)


def test_replace_revalidates_and_keeps_source() -> None:
    s = parse_scenario(FULL, "full.toml")
    t = s.replace(["controller.k_rep=0.1", "obstacles.0.radius_m=0.05"])
    assert t.controller.params.k_rep == 0.1
    assert t.obstacles[0].radius_m == 0.05
    assert t.source == "full.toml"
    assert s.controller.params.k_rep == 0.05  # the original is untouched
    assert s.replace([]) == s
    with pytest.raises(ScenarioError) as info:
        s.replace(["controller.k_rep=-1"])
    assert str(info.value).startswith(
        "full.toml (overrides: controller.k_rep=-1): controller.k_rep: ")
    with pytest.raises(TypeError):
        s.replace("seed=1")


BAD_OVERRIDES: list[tuple[str, str]] = [
    # (override, dotted key that the message names)
    ("controller.k_att=abc", "controller.k_att"),
    ("controller.k_atr=1", "controller.k_atr"),
    ("colour=red", "colour"),
    ("goal.z_m=1", "goal.z_m"),
    ("nothing.here=1", "nothing"),
    ("robot=turtlebot", "robot"),
    ("seed=1.5", "seed"),
    ("seed=-3", "seed"),
    ("duration_s=nan", "duration_s"),
    ("floor.friction=true", "floor.friction"),
    ("obstacles.5.x_m=1", "obstacles"),
    ("obstacles.x.x_m=1", "obstacles"),
    ("obstacles.0.speed=1", "obstacles[0].speed"),
    ("obstacles.0={x_m = -0.5, y_m = 0.25}", "start"),
    ("obstacles.1={x_m = 1.5, y_m = -0.45, radius_m = 0.1}", "goal"),
    ("obstacles.1=3", "obstacles[1]"),
    ("name.first=a", "name"),
    ("name=", "name"),
    ("sim.ctrl_dt_s=0.0025", "sim.ctrl_dt_s"),
    ("sim.physics_dt_s=0.0007", "sim.ctrl_dt_s"),
    ("expect.seeds=[1, 1]", "expect.seeds[1]"),
    ("controller.kind=distance_vector", "controller.k_att"),  # FULL's keys are apf_force's
    ("sensors.encoder_bits=16.0", "sensors.encoder_bits"),
    ("obstacles.2.x_m=9", "obstacles[2].y_m"),
]


@pytest.mark.parametrize(("override", "key"), BAD_OVERRIDES)
def test_bad_override_names_override_and_key(tmp_path: Path, override: str, key: str) -> None:
    path = write(tmp_path, FULL)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["seed=1", override, "sensors.gyro_bias_radps=0"])
    message = str(info.value)
    assert message.startswith(f"{path} (overrides: {override}): {key}")
    assert ": expected " in message
    assert "\n" not in message


@pytest.mark.parametrize("override", ["seed", "=3", "a..b=1", ".a=1"])
def test_malformed_override(override: str) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(MINIMAL, "m.toml", [override])
    assert str(info.value).startswith(f"m.toml (overrides: {override}): ")
    assert "expected" in str(info.value)


def test_error_in_file_is_not_blamed_on_unrelated_override() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(top="seed = -1"), "f.toml", ["floor.friction=0.5"])
    assert str(info.value).startswith("f.toml: seed: expected ")


def test_override_unknown_key_message_equals_file_message(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as from_file:
        parse_scenario(doc(tables="[controller]\nk_atr = 1\n"), "f.toml")
    with pytest.raises(ScenarioError) as from_override:
        parse_scenario(MINIMAL, "f.toml", ["controller.k_atr=1"])
    prefix = "f.toml (overrides: controller.k_atr=1)"
    assert str(from_override.value) == prefix + str(from_file.value).removeprefix("f.toml")


# -------------------------------------------------------------------------------------------
# describe_keys
# -------------------------------------------------------------------------------------------


def _schema_keys(cls: type, prefix: str) -> list[str]:
    """Every dotted key of a schema dataclass, walked independently of the module."""
    keys = []
    hints = get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.name in ("source", "notes", "allow_import", "resolved_robot"):
            continue
        key = f"{prefix}.{f.name}" if prefix else f.name
        hint = hints[f.name]
        if hint is ControllerConfig:
            keys += [key, key + ".kind", key + ".map"]
            for kind in controller_kinds():
                params = controller_spec(kind).params
                keys += [] if params is None else _schema_keys(params, key)
        elif dataclasses.is_dataclass(hint):
            keys += [key, *_schema_keys(hint, key)]  # type: ignore[arg-type]
        elif get_origin(hint) is tuple and dataclasses.is_dataclass(get_args(hint)[0]):
            keys += [key, *_schema_keys(get_args(hint)[0], key + "[]")]
        else:
            keys.append(key)
    return keys


def test_describe_keys_covers_every_field(builtin_kinds: None) -> None:
    rows = describe_keys()
    keys = [key for key, _, _ in rows]
    assert len(keys) == len(set(keys))
    assert set(keys) == set(_schema_keys(Scenario, ""))
    for key, default, description in rows:
        assert default and description, key
        assert description.strip()
    table = {key: (default, description) for key, default, description in rows}
    assert table["name"][0] == "(required)"
    assert table["goal.tolerance_m"][0] == "0.1"
    assert table["sensors.heading_source"][0] == '"gyro"'
    assert table["expect.seeds"][0] == "[]"
    assert table["expect.reached"][0] == "(unset)"
    assert "<= 3600" in table["duration_s"][1]
    assert "kind" in table["controller.k_att"][1]


def _kind_of(description: str) -> str | None:
    """The (first) controller kind a describe_keys description starts with, if any."""
    match = re.match(r'\(kind = "(\w+)"', description)
    return match.group(1) if match else None


def test_describe_keys_defaults_match_dataclasses(builtin_kinds: None) -> None:
    s = parse_scenario(MINIMAL)
    dicts = {kind: s.replace([f"controller.kind={kind}"]).to_dict() for kind in controller_kinds()}
    for key, default, description in describe_keys():
        if default.startswith("(") or "[]" in key:
            continue
        value: Any = dicts[_kind_of(description) or "apf_force"]
        for part in key.split("."):
            value = value[part]
        assert json.loads(default) == value, key
        if isinstance(value, float):
            assert math.isfinite(value)


# -------------------------------------------------------------------------------------------
# Moving obstacles, waypoints and the distance_vector kind
# -------------------------------------------------------------------------------------------

MOVING = doc(
    tables=ROUND
    + """[[obstacles]]
x_m = 3.0
y_m = -1.0
radius_m = 0.5
path = [[3, 2], [0, 2]]
speed_mps = 1.5
path_mode = "reverse"
start_time_s = 2
[[waypoints]]
x_m = 2.0
y_m = 1.0
tolerance_m = 0.3
[[waypoints]]
x_m = 2.5
y_m = 0.0
"""
)


def test_moving_obstacle_and_waypoints_parse_and_round_trip() -> None:
    s = parse_scenario(MOVING, "m.toml")
    static, person = s.obstacles
    assert not static.moving and static.path == () and static.speed_mps == 0.0
    assert person.moving
    assert person == Obstacle(3.0, -1.0, 0.5, 0.3, ((3.0, 2.0), (0.0, 2.0)), 1.5, "reverse", 2.0)
    assert all(isinstance(c, float) for point in person.path for c in point)
    assert s.waypoints == (Waypoint(2.0, 1.0, 0.3), Waypoint(2.5, 0.0))
    assert s.route == ((2.0, 1.0, 0.3), (2.5, 0.0, s.goal.tolerance_m))
    d = s.to_dict()
    assert json.loads(json.dumps(d)) == d
    assert d["obstacles"][1]["path"] == [[3.0, 2.0], [0.0, 2.0]]
    assert d["obstacles"][1]["path_mode"] == "reverse"
    assert "path" not in d["obstacles"][0]  # cannot be written empty: left out
    assert d["waypoints"] == [
        {"x_m": 2.0, "y_m": 1.0, "tolerance_m": 0.3},
        {"x_m": 2.5, "y_m": 0.0},
    ]
    assert scenario_from_dict(d) == s
    assert scenario_from_dict(json.loads(json.dumps(d))) == s
    assert hash(scenario_from_dict(d)) == hash(s)
    assert parse_scenario(MINIMAL).to_dict()["waypoints"] == []


def test_empty_path_says_at_least_one_point() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(tables=mover("[]")), "f.toml")
    assert str(info.value).startswith("f.toml: obstacles[0].path: expected at least one point")
    assert str(info.value).endswith("got an empty array")


def test_path_speed_errors_name_the_speed_and_the_path() -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(tables=mover("[[1, 1]]", speed=None)), "f.toml")
    assert str(info.value) == (
        "f.toml: obstacles[0].speed_mps: expected a speed > 0 and <= 20 for an obstacle with a "
        "path, got 0.0"
    )
    with pytest.raises(ScenarioError) as info:
        parse_scenario(doc(tables=obstacles(1) + "speed_mps = 1.5\n"), "f.toml")
    message = str(info.value)
    assert message.startswith("f.toml: obstacles[0].speed_mps: expected 0.0 ")
    assert "obstacles[0].path" in message and message.endswith("got 1.5")


def test_overrides_make_an_obstacle_move_and_blame_the_override() -> None:
    base = parse_scenario(doc(tables=obstacles(1)), "f.toml")
    s = base.replace(["obstacles.0.path=[[1, 1], [2, 2]]", "obstacles.0.speed_mps=0.5"])
    assert s.obstacles[0].path == ((1.0, 1.0), (2.0, 2.0)) and s.obstacles[0].moving
    with pytest.raises(ScenarioError) as info:
        base.replace(["obstacles.0.path=[[1, 1]]"])
    assert str(info.value).startswith(
        "f.toml (overrides: obstacles.0.path=[[1, 1]]): obstacles[0].")
    with pytest.raises(ScenarioError) as info:
        base.replace(["waypoints.0={x_m = 5, y_m = 5}"])
    assert str(info.value).startswith(
        "f.toml (overrides: waypoints.0={x_m = 5, y_m = 5}): waypoints[0]")


BOUNDARY_MOVING = [
    doc(tables=mover("[[1, 1]]", speed="20")),
    doc(tables=mover("[[1, 1]]", speed="0.001") + 'path_mode = "loop"\nstart_time_s = 0\n'),
    doc(tables=mover("[[5, 5]]")),  # a path of zero length
    doc(tables=mover("[" + "[1, 1], " * 1000 + "]")),
    doc(tables=obstacles(1) + 'speed_mps = 0\npath_mode = "stop"\nstart_time_s = 0.0\n'),
    # start and waypoints on the later path of a mover: only the initial position counts
    doc(tables=mover("[[0, 0], [2, 2]]", x=0.0, y=2.0) + "radius_m = 0.5\n" + waypoints((2, 2))),
    doc(tables=waypoints((1, 0.2)) + ROUND),  # on the surface
    doc(tables=waypoints(*[(1, 1)] * 1000)),
    doc(tables=DV + "control_point_offset_m = 0.4\neta = 1\n"),
]


@pytest.mark.parametrize(
    "text", BOUNDARY_MOVING, ids=[f"case{i}" for i in range(len(BOUNDARY_MOVING))]
)
def test_moving_and_route_boundaries_accepted(text: str) -> None:
    assert isinstance(parse_scenario(text), Scenario)


def _person(mode: str, start_time_s: float = 0.0) -> Obstacle:
    # a 3-4-5 route: (0, 0) -> (3, 0) -> (3, 4), 7 m long, walked at 2 m/s
    return Obstacle(0.0, 0.0, 0.5, 0.3, ((3.0, 0.0), (3.0, 4.0)), 2.0, mode, start_time_s)


@pytest.mark.parametrize(
    ("mode", "t_s", "expected"),
    [
        ("stop", 0.0, (0.0, 0.0)),
        ("stop", 1.0, (2.0, 0.0)),
        ("stop", 1.5, (3.0, 0.0)),
        ("stop", 2.5, (3.0, 2.0)),
        ("stop", 3.5, (3.0, 4.0)),
        ("stop", 100.0, (3.0, 4.0)),
        # loop: back along the 5 m closing segment, then round again (12 m per lap)
        ("loop", 3.5, (3.0, 4.0)),
        ("loop", 4.75, (1.5, 2.0)),
        ("loop", 6.0, (0.0, 0.0)),
        ("loop", 7.0, (2.0, 0.0)),
        ("loop", 6.0 * 10 + 2.5, (3.0, 2.0)),
        # reverse: back along the path (14 m per round trip)
        ("reverse", 4.5, (3.0, 2.0)),
        ("reverse", 6.0, (2.0, 0.0)),
        ("reverse", 7.0, (0.0, 0.0)),
        ("reverse", 8.0, (2.0, 0.0)),
        ("reverse", 7.0 * 10 + 2.5, (3.0, 2.0)),
    ],
)
def test_position_at_walks_the_path(mode: str, t_s: float, expected: tuple[float, float]) -> None:
    assert _person(mode).position_at(t_s) == pytest.approx(expected, abs=1e-9)
    # with a start time the whole motion is delayed
    delayed = _person(mode, start_time_s=5.0)
    assert delayed.position_at(5.0 + t_s) == pytest.approx(expected, abs=1e-9)
    assert delayed.position_at(min(t_s, 5.0)) == (0.0, 0.0)


def test_position_at_of_static_and_degenerate_obstacles() -> None:
    assert Obstacle(1.0, 2.0).position_at(50.0) == (1.0, 2.0)
    stuck = Obstacle(1.0, 2.0, path=((1.0, 2.0),), speed_mps=1.0, path_mode="loop")
    assert stuck.position_at(50.0) == (1.0, 2.0)
    with pytest.raises(ValueError, match="static"):
        Obstacle(1.0, 2.0).walker()
    assert _person("loop").walker().position(4.75) == _person("loop").position_at(4.75)
    # constant speed along the path: equal steps in time are equal steps in arc length
    person = _person("stop")
    points = [person.position_at(0.05 * i) for i in range(70)]
    steps = [math.dist(a, b) for a, b in zip(points[:-1], points[1:], strict=True)]
    corner = 30  # the step across the corner at t = 1.5 s is a chord
    assert all(step == pytest.approx(0.1, abs=1e-9) for i, step in enumerate(steps) if i != corner)


def test_distance_vector_kind_parses_with_its_defaults() -> None:
    assert controller_kinds()[:2] == ("apf_force", "distance_vector")  # built-ins first
    s = parse_scenario(doc(tables=DV))
    assert s.controller.kind == "distance_vector"
    assert s.controller.params == DistanceVectorParams()
    assert s.controller == ControllerConfig("distance_vector", DistanceVectorParams())
    assert controller_params(ControllerConfig("distance_vector")) == DistanceVectorParams()
    p = s.controller.params
    # unset: paper A's numbers on its robot, scaled on another (test_scaling.py)
    assert (p.v_max_mps, p.omega_max_radps, p.docking_radius_m, p.influence_m) == (None,) * 4
    paper = {k: v for k, (v, _) in PAPER_A_DEFAULTS.items()}
    assert (paper["v_max_mps"], paper["omega_max_radps"], paper["docking_radius_m"]) == (
        1.0, 0.628, 1.0)
    assert (paper["influence_m"], p.stop_fraction, p.control_point_offset_m) == (3.0, 0.5, None)
    assert p.eta > 0
    assert paper["omega_max_radps"] == pytest.approx(math.pi / 5, abs=5e-4)
    t = parse_scenario(doc(tables=DV + "eta = 100\ncontrol_point_offset_m = 0.4\n"))
    assert t.controller.params == DistanceVectorParams(eta=100.0, control_point_offset_m=0.4)
    d = t.to_dict()
    assert d["controller"]["kind"] == "distance_vector" and "k_att" not in d["controller"]
    assert scenario_from_dict(d) == t
    # the unset offset is left out and comes back unset
    assert "control_point_offset_m" not in s.to_dict()["controller"]
    assert scenario_from_dict(s.to_dict()) == s


def test_resolved_defaults_lists_each_unset_key_as_it_resolves_for_a_robot(
    builtin_kinds: None,
) -> None:
    from helpers import make_robot

    from apf_mj.experiments.scenario.describe import resolved_defaults

    robot = make_robot()
    rows = resolved_defaults(robot)
    kinds = [r.kind for r in rows]
    assert [k for i, k in enumerate(kinds) if i == 0 or kinds[i - 1] != k] == [
        "apf_force", "distance_vector", "apf_robust", "dwa"]  # kind by kind, built-ins' order
    got = {(r.kind, r.key): r.value for r in rows}
    assert got[("apf_force", "max_speed_mps")] == ApfForceParams().for_robot(robot).max_speed_mps
    assert got[("distance_vector", "influence_m")] == pytest.approx(
        3.0 * robot.footprint_radius_m / 0.7847854102999978)
    assert got[("dwa", "max_speed_mps")] == robot.max_speed_mps
    assert got[("apf_robust", "omega_smoothing_s")] is None  # measured during a run
    assert ("apf_force", "k_att") not in got  # a key with a default of its own is not listed
    assert {r.kind for r in resolved_defaults(robot, ["dwa"])} == {"dwa"}


def test_replace_switches_the_kind_to_its_defaults() -> None:
    s = parse_scenario(FULL, "full.toml")
    t = s.replace(["controller.kind=distance_vector", "controller.eta=100"])
    assert t.controller.kind == "distance_vector"
    assert t.controller.params == DistanceVectorParams(eta=100.0)
    back = t.replace(["controller.kind=apf_force"])
    assert back.controller.params == ApfForceParams()
    assert s.replace(["controller.kind=apf_force"]) == s  # same kind: parameters kept
    # but a file that gives the other kind's keys is an error naming key and kind
    with pytest.raises(ScenarioError) as info:
        parse_scenario(FULL, "full.toml", ["controller.kind=distance_vector"])
    message = str(info.value)
    assert message.startswith(
        "full.toml (overrides: controller.kind=distance_vector): controller.k_att")
    assert "of kind 'distance_vector'" in message and "a key of kind 'apf_force'" in message


def test_describe_keys_covers_moving_obstacles_waypoints_and_both_kinds(
    builtin_kinds: None,
) -> None:
    table = {key: (default, description) for key, default, description in describe_keys()}
    for key in (
        "obstacles[].path",
        "obstacles[].speed_mps",
        "obstacles[].path_mode",
        "obstacles[].start_time_s",
        "waypoints",
        "waypoints[].x_m",
        "waypoints[].y_m",
        "waypoints[].tolerance_m",
        "controller.v_max_mps",
        "controller.omega_max_radps",
        "controller.docking_radius_m",
        "controller.eta",
        "controller.influence_m",
        "controller.control_point_offset_m",
    ):
        assert key in table, key
    assert table["obstacles[].path"][0] == "[]"
    assert "[x_m, y_m] pairs" in table["obstacles[].path"][1]
    assert table["obstacles[].path_mode"][0] == '"stop"'
    assert "'stop', 'loop', 'reverse'" in table["obstacles[].path_mode"][1]
    assert "<= 20" in table["obstacles[].speed_mps"][1]
    assert table["waypoints[].tolerance_m"][0] == "(unset)"
    assert table["controller.omega_max_radps"][0] == "(unset)"
    assert "unset: 0.628 rad/s on castor_wmr" in table["controller.omega_max_radps"][1]
    assert table["controller.eta"][1].startswith('(kind = "distance_vector") ')
    assert table["controller.speed_gain_mps"][1].startswith('(kind = "apf_force") ')
    assert table["controller.k_att"][1].startswith('(kind = "apf_force", default 1.0) ')
    # a key both kinds have is listed once, naming both
    assert table["controller.stop_fraction"][0] == "0.5"
    assert table["controller.stop_fraction"][1].startswith(
        '(kind = "apf_force" or "distance_vector" or "apf_robust" or "dwa") '
    )
    assert "'apf_force', 'distance_vector'" in table["controller.kind"][1]
