"""A world of walls and boxes with a sensed map: the controller is told no obstacles and steers
by the lidar; the run writes /scan and reaches its goal without contact."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from apf_mj.cli.run import run_command
from apf_mj.control.interface import Command
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim.config import loop_config
from apf_mj.sim.driver import run_loop
from apf_mj.sim.scene import WorldCache

ROOT = Path(__file__).resolve().parent.parent
CORRIDOR = ROOT / "scenarios" / "corridor_box.toml"
ENV4 = ROOT / "scenarios" / "paper_b_env4.toml"
SENSED = ["sensors.lidar.enabled=true", "controller.map=sensed"]


def test_a_sensed_world_of_walls_and_boxes_writes_its_scans_and_reaches_the_goal(tmp_path):
    out = tmp_path / "run"
    assert run_command(str(CORRIDOR), str(out), 0, SENSED) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reached"] and summary["collisions"] == 0 and summary["min_clearance_m"] > 0
    with open(out / "run.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        scans = [(m.log_time, channel.topic, schema.name, msg)
                 for schema, channel, m, msg in reader.iter_decoded_messages(topics=["/scan"])]
    assert scans and all(name == "foxglove.LaserScan" for _, _, name, _ in scans)
    assert all(msg.frame_id == "lidar" and len(msg.ranges) == 360 for *_, msg in scans)
    times = [t for t, *_ in scans]
    assert all(b - a == 200_000_000 for a, b in zip(times, times[1:], strict=False))  # 5 Hz
    sim_s = summary["sim_time_s"]
    assert len(scans) == int(sim_s / 0.2 + 1e-9) + 1


def test_the_controller_gets_no_obstacles_only_scans():
    s = load_scenario(CORRIDOR, SENSED + ["duration_s=1"])
    world = WorldCache().get(s.robot, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
    seen = []

    class Watch:
        def reset(self, task):
            seen.append(task)

        def step(self, obs):
            seen.append(obs)
            return Command(v_mps=0.0, omega_radps=0.0)

    run_loop(world, loop_config(s), Watch())
    task, observations = seen[0], seen[1:]
    assert task.map == "sensed" and task.obstacles == ()
    assert all(o.obstacles == () for o in observations)
    with_scan = [o for o in observations if o.scan is not None]
    assert [round(o.t_s, 6) for o in with_scan] == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    assert any(r < float("inf") for r in with_scan[0].scan.ranges_m)  # the corridor's walls


@pytest.mark.parametrize("kind", ["apf_robust", "dwa"])
def test_a_270_degree_lidar_is_enough_to_turn_round_and_reach_the_goal(kind):
    # facing away from the goal: the posts on its way are behind, outside the view, at first
    overrides = SENSED + ["sensors.lidar.fov_deg=270", "start.heading_rad=3.14159"]
    result = run_scenario(load_scenario(ENV4, overrides, controller=kind))
    summary = result.summary
    assert summary["reached"] and summary["collisions"] == 0 and summary["failure"] is None
    assert summary["min_clearance_m"] > 0.02
    scan = result.trace.scans[0]
    assert not scan.full_turn and scan.fov_rad == pytest.approx(1.5 * math.pi)
