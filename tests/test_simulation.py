"""apf_mj.Simulation stepped by hand: the same run as run_scenario, reset with a seed, the Step
it gives, the ends from outside, monitors of one's own, delayed sensors, and misuse."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import apf_mj
from apf_mj import Command, Simulation, Step, load_scenario, make_controller, run_scenario
from apf_mj.sim.config import LoopConfig
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.summary import SUMMARY_KEYS, Summary
from apf_mj.tools.drive import ConstantWheels

ROOT = Path(__file__).resolve().parent.parent
ENV4 = ROOT / "scenarios" / "paper_b_env4.toml"
PERSON = ROOT / "scenarios" / "paper_a_person.toml"
WALL_CLOCK = ("wall_time_s", "real_time_factor")


def by_hand(sim: Simulation, controller) -> Summary:
    obs = sim.reset()
    controller.reset(sim.task)
    while True:
        step = sim.step(controller.step(obs))
        if step.done:
            break
        obs = step.observation
    return sim.summary()


def _figures(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK}


@pytest.mark.parametrize("path", [ENV4, PERSON], ids=lambda p: p.stem)
def test_stepping_by_hand_gives_run_scenarios_summary(path):
    scenario = load_scenario(path, ["seed=1"])
    cache = WorldCache()
    sim = Simulation(scenario, cache=cache)
    mine = by_hand(sim, make_controller(scenario)).to_dict()
    theirs = run_scenario(scenario, cache).summary
    assert _figures(mine) == _figures(theirs)
    assert mine["passed"] and list(mine) == list(SUMMARY_KEYS)


def test_reset_with_a_seed_is_the_scenario_of_that_seed():
    cache = WorldCache()
    sim = Simulation(load_scenario(ENV4), cache=cache)
    controller = make_controller(sim.scenario)
    obs = sim.reset(seed=3)
    assert sim.task.seed == 3 and sim.scenario.seed == 3
    controller.reset(sim.task)
    while not sim.done:
        obs = sim.step(controller.step(obs)).observation
    want = run_scenario(load_scenario(ENV4, ["seed=3"]), cache).summary
    assert _figures(sim.summary().to_dict()) == _figures(want)


def test_a_second_reset_repeats_the_run_exactly():
    sim = Simulation(load_scenario(ENV4, ["duration_s=3"]))
    first = by_hand(sim, make_controller(sim.scenario))
    rows = sim.trace.data.copy()
    again = by_hand(sim, make_controller(sim.scenario))
    np.testing.assert_array_equal(sim.trace.data, rows)
    assert _figures(first.to_dict()) == _figures(again.to_dict())


def test_a_step_gives_the_next_observation_and_time_advances_a_tick():
    sim = Simulation(load_scenario(ENV4))
    obs = sim.reset()
    assert sim.t_s == 0.0 and obs.t_s == 0.0 and not sim.done
    step = sim.step(Command(v_mps=0.1, omega_radps=0.0))
    assert isinstance(step, Step) and not step.done and step.failure is None
    assert step.observation.t_s == pytest.approx(sim.task.ctrl_dt_s) == sim.t_s
    assert len(sim.trace) == 1
    truth = sim.truth
    assert truth.x_m > 0.0 and abs(truth.y_m) < 1e-3  # the base moved forward
    assert obs.pose_est != truth  # the controller's pose is the odometry's, not the truth


def test_a_bad_command_ends_the_run_with_the_controllers_fault():
    sim = Simulation(load_scenario(ENV4))
    sim.reset()
    sim.step(Command(v_mps=0.0, omega_radps=0.0))
    step = sim.step("fast")
    assert step.done and step.observation is None
    assert step.failure["code"] == "controller_error"
    text = step.failure["text"]
    assert "tick 1 " in text and "expected an apf_mj.Command" in text
    assert sim.summary().failure == step.failure and not sim.summary().passed
    with pytest.raises(RuntimeError, match="reset"):
        sim.step(Command(v_mps=0.0, omega_radps=0.0))


def test_an_interrupt_ends_the_run_with_its_outputs():
    sim = Simulation(load_scenario(ENV4))
    obs = sim.reset()
    controller = make_controller(sim.scenario)
    controller.reset(sim.task)
    for _ in range(50):
        obs = sim.step(controller.step(obs)).observation
    sim.interrupt()
    summary = sim.summary()
    assert sim.done and summary.failure["code"] == "interrupted" and len(sim.trace) == 50


class StopAt:
    """A stop rule of one's own: ends the run past x = 0.5 m (true)."""

    def check(self, sim):
        return {"code": "past_half", "text": "past 0.5 m"} if sim.truth.x_m > 0.5 else None


def test_a_monitor_of_ones_own_ends_the_run():
    sim = Simulation(load_scenario(ENV4), monitors=[StopAt()])
    summary = by_hand(sim, make_controller(sim.scenario))
    assert summary.failure == {"code": "past_half", "text": "past 0.5 m"}
    assert 0.5 < summary.final_true_pose[0] < 0.6 and not summary.reached


def test_delayed_sensors_hand_on_the_readings_of_ticks_ago(empty_world):
    wheels = ConstantWheels(3.0, 2.0)
    seen = {}
    for delay in (0, 3):
        sim = Simulation.from_world(empty_world, LoopConfig(duration_s=1.0,
                                                            sensor_delay_ticks=delay), wheels)
        obs = sim.reset()
        counts = []
        while not sim.done:
            counts.append(obs.encoder_counts + (obs.gyro_radps,))
            obs = sim.step(wheels.step(obs)).observation
        seen[delay] = counts
    assert seen[3][3:] == seen[0][:-3] and seen[0][3] != seen[0][0]
    assert seen[3][1] == seen[3][2] == seen[0][0]  # before three ticks: the oldest there is


def test_a_simulation_from_a_world_has_no_summary(empty_world):
    sim = Simulation.from_world(empty_world, LoopConfig(duration_s=0.1), ConstantWheels(1, 1))
    apf_mj.run_simulation(sim)
    assert sim.done and math.isfinite(sim.measures["sim_time_s"])
    with pytest.raises(RuntimeError, match="scenario"):
        sim.summary()


def test_measures_before_the_end_are_refused():
    sim = Simulation(load_scenario(ENV4))
    sim.reset()
    with pytest.raises(RuntimeError, match="not over"):
        _ = sim.measures


def test_the_summary_reads_like_summary_json():
    summary = run_scenario(load_scenario(ENV4)).summary
    record = Simulation(load_scenario(ENV4))
    s = by_hand(record, make_controller(record.scenario))
    assert s["reached"] is s.reached and s.get("nope", 7) == 7 and "failure" in s
    assert set(summary) == set(SUMMARY_KEYS) == set(s.keys())


class ReadsTheScan:
    """A controller object that needs the lidar."""

    sensors = ("lidar",)

    def step(self, obs):  # pragma: no cover - refused before it runs
        return Command(v_mps=0.0, omega_radps=0.0)


def test_a_controller_object_that_needs_a_missing_sensor_is_refused_before_the_run():
    scenario = load_scenario(ENV4, ["duration_s=0.2"])
    with pytest.raises(apf_mj.ScenarioError) as info:
        Simulation(scenario, controller=ReadsTheScan())
    assert str(info.value) == (
        f"{ENV4}: sensors.lidar.enabled: expected true, as the controller "
        f"{__name__}:ReadsTheScan needs the lidar (its sensors = ('lidar',)); set "
        "sensors.lidar.enabled = true, got false")
    with_lidar = scenario.replace(["sensors.lidar.enabled=true"])
    summary = run_scenario(with_lidar, controller=ReadsTheScan()).summary
    assert summary["sim_time_s"] == pytest.approx(0.2)
