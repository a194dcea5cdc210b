"""Scenario runs: the summary contract, ground-truth verdicts, world reuse, determinism, and
runs whose controller fails (``controller_error``) through run_scenario and run_command."""

from __future__ import annotations

import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from helpers import ControllerFault, FaultyController, mcap_message_count

from apf_mj.cli.run import run_command
from apf_mj.control import registry
from apf_mj.control.factory import make_controller
from apf_mj.control.interface import Command
from apf_mj.control.registry import register_controller
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import ScenarioError, load_scenario, parse_scenario
from apf_mj.outputs.artefacts import ArtefactOptions
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.summary import SUMMARY_KEYS
from apf_mj.sim.trace import MODE_CODES

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"

MINIMAL = """
name = "minimal"
robot = "ddmr_xl430"
duration_s = 40.0
[goal]
x_m = 1.0
y_m = 0.5
"""


@pytest.fixture(scope="module")
def env1():
    return run_scenario(load_scenario("scenarios/paper_b_env1.toml"))


def test_summary_has_the_contract_keys(env1):
    for key in SUMMARY_KEYS:
        assert key in env1.summary
    assert env1.summary["scenario"]["name"] == "paper-b-env1"
    assert env1.summary["scenario"]["controller"]["kind"] == "apf_force"


def test_env1_is_reached_by_ground_truth(env1):
    s = env1.summary
    assert s["reached"] is True
    x, y, _ = s["final_true_pose"]
    assert math.hypot(1.5 - x, y) == pytest.approx(s["final_goal_error_m"])
    assert s["final_goal_error_m"] <= 0.1
    assert s["collisions"] == 0
    assert s["min_clearance_m"] > 0.0
    assert s["time_to_goal_s"] is not None and s["time_to_goal_s"] < s["sim_time_s"] + 1e-9
    assert s["real_time_factor"] == pytest.approx(s["sim_time_s"] / s["wall_time_s"])


def test_env1_needed_the_stall_escape_and_the_robot_stopped(env1):
    events = [e["event"] for e in env1.summary["events"]]
    assert "stall detected" in events and "escape engaged" in events
    assert events[-1] == "goal reached"
    tr = env1.trace
    arrived = tr["mode"] == MODE_CODES["arrived"]
    assert arrived.any()
    # 0 rpm commanded once within the tolerance
    assert np.all(tr["left_cmd_rpm"][arrived] == 0) and np.all(tr["right_cmd_rpm"][arrived] == 0)


def test_clearance_is_measured_from_the_true_footprint(env1):
    tr = env1.trace
    r = env1.world.handles.footprint_radius_m
    centre = np.hypot(tr["x_m"] - 0.5, tr["y_m"] - 0.0)
    expected = centre - r - env1.world.obstacle_radius_m[0]
    np.testing.assert_allclose(tr["clearance_m"], expected)
    assert env1.summary["min_footprint_clearance_m"] == pytest.approx(expected.min())
    # the exact clearance (collision geoms, mj_geomDistance) is never below the footprint's
    assert env1.summary["min_clearance_m"] >= expected.min() - 1e-9


def test_controller_never_sees_ground_truth_estimate_differs_from_truth(env1):
    tr = env1.trace
    assert not np.array_equal(tr["est_x_m"], tr["x_m"])
    assert env1.summary["odometry_error_m"] > 0


def test_a_file_with_only_the_contract_keys_runs_well():
    s = parse_scenario(MINIMAL, "minimal.toml")
    result = run_scenario(s)
    assert result.passed, result.summary["failure"]


def test_wheel_commands_respect_the_servo_limit(env1):
    tr = env1.trace
    assert np.abs(tr["left_cmd_rpm"]).max() <= 265 * 0.229 + 1e-9
    assert env1.summary["max_wheel_rpm"] <= 57.0 + 0.229


def test_driving_into_an_obstacle_is_a_collision_seen_by_mujoco():
    text = MINIMAL.replace("y_m = 0.5", "y_m = 0.0") + """
[controller]
k_rep = 1e-9
safe_distance_m = 0.01
stall_window_s = 100.0
[[obstacles]]
x_m = 0.5
y_m = 0.0
radius_m = 0.05
"""
    result = run_scenario(parse_scenario(text, "crash.toml"))
    assert result.summary["collisions"] >= 1
    assert result.summary["min_clearance_m"] < 0.0
    assert not result.passed
    assert result.summary["failure"]["code"] in ("collision",)


def test_a_start_overlapping_an_obstacle_is_a_scenario_error():
    text = MINIMAL + "[[obstacles]]\nx_m = 0.1\ny_m = 0.0\nradius_m = 0.0\n"
    with pytest.raises(ScenarioError, match="start"):
        run_scenario(parse_scenario(text, "overlap.toml"))


def test_controller_only_changes_reuse_the_compiled_world():
    cache = WorldCache()
    base = load_scenario("scenarios/paper_b_env2.toml", ["duration_s=2"])
    first = run_scenario(base, cache)
    second = run_scenario(base.replace(["controller.k_att=2.0", "floor.friction=0.5",
                                        "seed=3"]), cache)
    assert len(cache) == 1
    assert first.world is second.world
    assert second.world.model.geom_friction[second.world.floor_geom, 0] == 0.5
    third = run_scenario(base.replace(["obstacles.0.y_m=0.05"]), cache)
    assert len(cache) == 2 and third.world is not first.world


def test_same_seed_identical_different_seed_differs():
    s = load_scenario("scenarios/paper_b_env4.toml", ["duration_s=10"])
    a, b = run_scenario(s), run_scenario(s)
    c = run_scenario(s.replace(["seed=9"]))
    np.testing.assert_array_equal(a.trace.data, b.trace.data)
    drop = ("wall_time_s", "real_time_factor")
    assert {k: v for k, v in a.summary.items() if k not in drop} == \
        {k: v for k, v in b.summary.items() if k not in drop}
    assert not np.array_equal(a.trace.data, c.trace.data)


def test_model_xml_is_the_compiled_world_and_loads(env1, tmp_path):
    text = env1.world.to_xml()
    model = mujoco.MjModel.from_xml_string(text)
    assert model.ngeom == env1.world.model.ngeom
    assert model.opt.timestep == pytest.approx(0.005)
    obstacle = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "obstacle_0")
    assert obstacle >= 0


def test_a_robot_that_stops_moving_ends_the_run_early_as_stuck():
    # nearly no attraction: the robot creeps so slowly it never moves 1 cm in the window
    s = parse_scenario(MINIMAL, "stuck.toml").replace(
        ["duration_s=600", "controller.speed_gain_mps=1e-6", "sim.stuck_timeout_s=5"])
    result = run_scenario(s)
    assert result.summary["failure"]["code"] == "stuck"
    assert result.summary["sim_time_s"] < 10.0
    assert not result.passed


def test_runs_beyond_the_step_limit_are_refused_up_front():
    with pytest.raises(ScenarioError, match="physics steps"):
        parse_scenario(MINIMAL.replace("duration_s = 40.0", "duration_s = 3600.0"), "long.toml",
                       ["sim.physics_dt_s=0.0001", "sim.ctrl_dt_s=0.001"])


def test_the_largest_supported_world_runs():
    """1000 obstacles (the limit) compile and run; the 1001st is refused (tests/test_scenario)."""
    rng = np.random.default_rng(0)
    angle = rng.uniform(0, 2 * np.pi, 1000)
    radius = rng.uniform(3, 30, 1000)
    extra = [f"obstacles.{i}={{x_m = {r * np.cos(a):.3f}, y_m = {r * np.sin(a):.3f}, "
             f"radius_m = 0.05}}" for i, (a, r) in enumerate(zip(angle, radius, strict=True))]
    s = parse_scenario(MINIMAL, "big.toml", ["duration_s=1"] + extra)
    assert len(s.obstacles) == 1000
    result = run_scenario(s)
    assert result.summary["failure"]["code"] == "timeout"
    assert result.summary["min_clearance_m"] > 2.0
    assert result.summary["mujoco_warnings"] == 0
    assert len(result.world.obstacle_geoms) == 1000


@pytest.mark.parametrize("env", [1, 3])
def test_the_symmetric_traps_are_escaped_without_any_noise(env):
    s = load_scenario(f"scenarios/paper_b_env{env}.toml",
                      ["sensors.gyro_noise_std_radps=0.0", "sensors.gyro_bias_radps=0.0"])
    result = run_scenario(s)
    events = [e["event"] for e in result.summary["events"]]
    assert "escape engaged" in events
    assert result.passed, result.summary["failure"]
    assert result.summary["min_clearance_m"] >= 0.02


# --- controllers given from Python, and controllers that fail ---


class Late(FaultyController):
    """Registered controller (no parameters): raises at its 50th step."""

    def __init__(self) -> None:
        super().__init__("raise", at=50)


class Garbage(FaultyController):
    """Registered controller: returns None at its 50th step."""

    def __init__(self) -> None:
        super().__init__("none", at=50)


class Unbuildable:
    """Registered controller whose constructor raises."""

    def __init__(self) -> None:
        raise ControllerFault("cannot be built")

    def step(self, obs):  # pragma: no cover - never built
        return Command(v_mps=0.0, omega_radps=0.0)


class ResetRaises(FaultyController):
    """Registered controller whose reset raises."""

    def __init__(self) -> None:
        super().__init__("reset")


KINDS = {"test_runner_late": Late, "test_runner_garbage": Garbage,
         "test_runner_unbuildable": Unbuildable, "test_runner_reset_raises": ResetRaises}


@pytest.fixture(autouse=True)
def _registered(monkeypatch):
    """KINDS registered, in a registry of this test's own (nothing leaks to other tests)."""
    monkeypatch.setattr(registry, "REGISTRY", registry.ControllerRegistry())
    for name, cls in KINDS.items():
        register_controller(name, cls, replace=True)


@pytest.fixture()
def minimal_file(tmp_path) -> Path:
    path = tmp_path / "minimal.toml"
    path.write_text(MINIMAL.replace("40.0", "2.0"))
    return path


def test_a_controller_object_replaces_the_scenarios():
    s = parse_scenario(MINIMAL, "minimal.toml", ["duration_s=3"])

    class Ahead:
        def step(self, obs):
            return Command(v_mps=0.1, omega_radps=0.0, events=("go",) if obs.t_s == 0 else ())

    result = run_scenario(s, controller=Ahead())
    assert result.summary["controller"].endswith(":" + Ahead.__qualname__)
    assert result.summary["events"] == [{"t_s": 0.0, "event": "go"}]
    assert result.summary["failure"]["code"] == "timeout"
    assert result.summary["final_true_pose"][0] > 0.2

    def law(obs):
        return Command(v_mps=0.0, omega_radps=0.0)

    still = run_scenario(s, controller=law)
    assert still.summary["controller"] == f"{__name__}:{law.__qualname__}"
    assert still.summary["final_goal_error_m"] == pytest.approx(math.hypot(1.0, 0.5), abs=1e-3)


def test_the_summary_records_the_controller_object_that_ran_and_redoes_it():
    from apf_mj.control.controllers import ApfForceController, ApfForceParams
    from apf_mj.experiments.scenario import scenario_from_dict

    s = parse_scenario(MINIMAL, "minimal.toml", ["duration_s=2", "controller.k_att=1.5"])
    ran = run_scenario(s, controller=ApfForceController(ApfForceParams(k_att=3.0, k_rep=0.2)))
    table = ran.summary["scenario"]["controller"]
    path = "apf_mj.control.controllers.apf_force:ApfForceController"
    assert ran.summary["controller"] == path
    assert table["kind"] == path and table["map"] == "known"
    assert table["k_att"] == 3.0 and table["k_rep"] == 0.2  # the object's, not the file's 1.5
    written = s.replace(["controller.k_att=3.0", "controller.k_rep=0.2"]).to_dict()["controller"]
    assert table == {**written, "kind": path}  # every parameter, as the file would write them
    # the recorded scenario redoes the run
    again = run_scenario(scenario_from_dict(ran.summary["scenario"], allow_import=True))
    assert again.summary["final_true_pose"] == ran.summary["final_true_pose"]
    assert again.summary["scenario"]["controller"] == table
    # the scenario's own controller: its file's table, as before
    own = run_scenario(s)
    assert own.summary["scenario"]["controller"]["kind"] == "apf_force"
    assert own.summary["scenario"]["controller"]["k_att"] == 1.5


def test_a_controller_object_without_parameters_records_its_class_only():
    s = parse_scenario(MINIMAL, "minimal.toml", ["duration_s=0.2"])

    class Still:
        def step(self, obs):
            return Command(v_mps=0.0, omega_radps=0.0)

    table = run_scenario(s, controller=Still()).summary["scenario"]["controller"]
    assert table == {"kind": f"{__name__}:{Still.__qualname__}", "map": "known"}


def test_make_controller_builds_the_scenarios_kind():
    s = load_scenario(SCENARIOS / "paper_b_env4.toml")
    a, b = make_controller(s), make_controller(s)
    assert a is not b and type(a).__name__ == "ApfForceController"
    assert a.params == s.controller.params


@pytest.mark.parametrize("fault", ["raise", "none", "nan_v", "string", "neither", "both",
                                   "events_str", "mode_int"])
def test_a_faulty_controller_fails_the_run_with_controller_error(fault):
    s = parse_scenario(MINIMAL, "minimal.toml", ["duration_s=2"])
    result = run_scenario(s, controller=FaultyController(fault, at=50))
    summary = result.summary
    assert summary["failure"]["code"] == "controller_error"
    assert "tick 49" in summary["failure"]["text"]
    if fault == "raise":
        assert "ControllerFault: deliberate fault" in summary["failure"]["text"]
    assert not result.passed and summary["reached"] is False and summary["passed"] is False
    assert len(result.trace) == 49
    assert summary["sim_time_s"] == pytest.approx(0.98)
    assert summary["final_true_pose"][0] > 0.03  # it did creep ahead until then
    json.dumps(summary)  # JSON-ready


@pytest.mark.parametrize(("kind", "tick", "needle"), [
    ("test_runner_unbuildable", 0, "ControllerFault: cannot be built"),
    ("test_runner_reset_raises", 0, "reset refused"),
    ("test_runner_late", 49, "ControllerFault: deliberate fault"),
    ("test_runner_garbage", 49, "NoneType"),
])
def test_a_registered_controller_that_fails_fails_its_run(minimal_file, kind, tick, needle):
    s = load_scenario(minimal_file, [f"controller.kind={kind}"])
    assert s.controller.kind == kind
    result = run_scenario(s)  # never raises, the constructor's error included
    failure = result.summary["failure"]
    assert failure["code"] == "controller_error"
    assert f"tick {tick} " in failure["text"] and needle in failure["text"]
    assert len(result.trace) == tick
    assert result.summary["controller"] == kind


@pytest.mark.parametrize(("kind", "rows"), [("test_runner_late", 49),
                                            ("test_runner_unbuildable", 0),
                                            ("test_runner_reset_raises", 0)])
def test_run_command_writes_the_outputs_of_a_failed_run_and_exits_1(minimal_file, tmp_path,
                                                                   kind, rows):
    out = tmp_path / "out"
    lines: list[str] = []
    code = run_command(str(minimal_file), str(out), None, [f"controller.kind={kind}"],
                       ArtefactOptions(plots=rows == 0), echo=lines.append)
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failure"]["code"] == "controller_error"
    assert f"tick {rows} " in summary["failure"]["text"]
    assert summary["passed"] is False
    assert mcap_message_count(out / "run.mcap") > 0
    assert (out / "model.xml").is_file()
    if rows == 0:
        assert (out / "plots.png").is_file()
    assert len(lines) == 1 and lines[0].startswith("FAIL") and "controller_error" in lines[0]


def test_run_command_with_a_controller_name_replaces_the_files(tmp_path):
    out = tmp_path / "out"
    notes: list[str] = []
    code = run_command(str(SCENARIOS / "paper_b_env4.toml"), str(out), None, ["duration_s=2"],
                       ArtefactOptions(plots=False), warn=notes.append,
                       controller="test_runner_late")
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failure"]["code"] == "controller_error" and summary["controller"] == \
        "test_runner_late"
    assert mcap_message_count(out / "run.mcap") > 0
    assert len(notes) == 2 and "dropped" in notes[0]
    assert notes[1].startswith("the controller's exception, its last frames")
    assert 'raise ControllerFault("deliberate fault")' in notes[1]
