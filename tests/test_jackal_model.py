"""jackal, the BARN challenge's skid-steer: its file keeps the contract and carries Clearpath's
figures, it drives as Eq. 7 says (straight with its wheel radius, circles with its effective
track), its odometry uses that track, and apf_robust takes it through a scaled environment 4."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from helpers import fit_circle

from apf_mj.control.interface import Command
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import scenario_from_dict
from apf_mj.experiments.worlds import families
from apf_mj.experiments.worlds.assess import assess
from apf_mj.experiments.worlds.robots import robot_facts
from apf_mj.sim import kinematics, names
from apf_mj.sim.actuators import RPM_TO_RADPS
from apf_mj.sim.config import LoopConfig
from apf_mj.sim.driver import run_loop
from apf_mj.sim.robot_contract import check_robot_file
from apf_mj.sim.scene import build_world
from apf_mj.sim.sensors.encoders import count_delta
from apf_mj.tools.drive import drive

ROBOT = "jackal"
R = 0.098  # wheel radius, m (Clearpath)
A, B = 0.131, 0.187795  # half the wheelbase and half the track, m (jackal_description)
B_EFF = 0.556  # the model's effective track, m (the spin test)
TOP_SPEED_MPS = 2.0


@pytest.fixture(scope="module")
def world():
    return build_world(ROBOT)


def _rpm(radps: float) -> float:
    return radps / RPM_TO_RADPS


def _window(trace, t0: float = 2.0) -> tuple[int, int]:
    t = trace["t_s"]
    return int(np.searchsorted(t, t0)), len(t) - 1


def _travel_m(trace, column: str, first: int, last: int, counts_per_rev: int) -> float:
    counts = trace[column]
    return (count_delta(int(counts[last]), int(counts[first]), 32)
            * 2.0 * math.pi * R / counts_per_rev)


def test_it_is_a_built_in_that_keeps_the_contract(world):
    assert ROBOT in names.ROBOT_NAMES
    model = check_robot_file(str(names.robot_model_path(ROBOT)))
    assert model.nu == 2 and model.neq == 2  # one motor a side, the rear wheels chained
    h = world.handles
    assert h.skid_steer
    chained = {mujoco.mj_id2name(world.model, mujoco.mjtObj.mjOBJ_JOINT, j)
               for j in h.chained_joints}
    assert chained == {"left_wheel_rear", "right_wheel_rear"}
    assert len(h.tyre_geoms) == 4
    assert h.motor_name == "jackal_dc_geared_24v"


def test_geometry_mass_and_speed_are_clearpaths(world):
    h = world.handles
    model = world.model
    assert h.wheel_radius_m == pytest.approx(R)
    assert h.half_track_m == pytest.approx(B)
    assert h.effective_track_m == pytest.approx(B_EFF)
    assert model.body_subtreemass[h.base_body] == pytest.approx(17.0)
    # the footprint: the bumpers' 0.508 x 0.430 m rectangle, its corner the farthest point
    assert h.footprint_offset_m == 0.0
    assert h.footprint_radius_m == pytest.approx(math.hypot(0.254, 0.215), abs=1e-9)
    assert h.top_wheel_radps * h.wheel_radius_m == pytest.approx(TOP_SPEED_MPS, rel=1e-4)
    assert h.motor.wheel_no_load_speed_radps == pytest.approx(TOP_SPEED_MPS / R)
    # the lidar ahead of the middle, above the chassis; the base on the axles at rest
    assert h.lidar_site >= 0
    assert h.lidar_mount[0] == pytest.approx(0.12) and h.lidar_mount[1:] == (0.0, 0.0)
    assert 0.25 < h.lidar_height_m < 0.35
    assert model.body_pos[h.base_body][2] == pytest.approx(R)


def test_the_chain_turns_both_wheels_of_a_side_together():
    res = drive(ROBOT, _rpm(4.0), _rpm(8.0), 4.0)
    model, qpos = res.world.model, res.loop.trace.qpos[-1]
    for front, rear in (("left_wheel", "left_wheel_rear"), ("right_wheel", "right_wheel_rear")):
        a = qpos[model.jnt_qposadr[model.joint(front).id]]
        b = qpos[model.jnt_qposadr[model.joint(rear).id]]
        assert abs(a) > 10.0 and b == pytest.approx(a, abs=1e-3)


@pytest.mark.parametrize("speed_mps", [1.0, -1.0, TOP_SPEED_MPS], ids=["1mps", "-1mps", "top"])
def test_a_straight_drive_matches_eq_7_within_one_percent(speed_mps):
    res = drive(ROBOT, _rpm(speed_mps / R), _rpm(speed_mps / R), 6.0)
    tr = res.loop.trace
    m = tr["t_s"] > 3.0
    speed = np.polyfit(tr["t_s"][m], tr["x_m"][m], 1)[0]
    commanded = res.summary["commanded_rpm"][0] * RPM_TO_RADPS * R
    assert speed == pytest.approx(commanded, rel=0.01)
    assert np.abs(tr["y_m"]).max() < 0.005 * abs(tr["x_m"][-1])
    assert res.summary["failure"] is None and res.summary["mujoco_warnings"] == 0


def test_a_spin_in_place_turns_with_the_effective_track():
    res = drive(ROBOT, _rpm(-6.0), _rpm(6.0), 6.0)
    tr = res.loop.trace
    first, last = _window(tr)
    n = res.world.handles.motor.counts_per_rev
    d_l, d_r = (_travel_m(tr, c, first, last, n) for c in ("left_counts", "right_counts"))
    turn = np.unwrap(tr["heading_rad"])[last] - np.unwrap(tr["heading_rad"])[first]
    assert (d_r - d_l) / turn == pytest.approx(B_EFF, rel=0.01)
    # 1.49 times the track, as Coulomb friction on four equally loaded tyres predicts
    assert (d_r - d_l) / turn == pytest.approx(2 * (A**2 + B**2) / B, rel=0.01)
    assert np.hypot(tr["x_m"], tr["y_m"]).max() < 0.005  # in place


@pytest.mark.parametrize(("left", "right"), [(4.0, 8.0), (8.0, 12.0)], ids=["4-8", "8-12"])
def test_a_circle_matches_eq_7_with_the_effective_track(left, right):
    """Eq. 7 with the effective track, from the wheel speeds the encoders measure (the wheels
    run under their command while the tyres scrub): the radius and the turn within 1 %."""
    res = drive(ROBOT, _rpm(left), _rpm(right), 12.0)
    tr = res.loop.trace
    first, last = _window(tr)
    n = res.world.handles.motor.counts_per_rev
    d_l, d_r = (_travel_m(tr, c, first, last, n) for c in ("left_counts", "right_counts"))
    _, cy, radius = fit_circle(tr["x_m"][first:], tr["y_m"][first:])
    assert radius == pytest.approx(0.5 * B_EFF * (d_r + d_l) / (d_r - d_l), rel=0.01)
    turn = np.unwrap(tr["heading_rad"])[last] - np.unwrap(tr["heading_rad"])[first]
    assert turn == pytest.approx((d_r - d_l) / B_EFF, rel=0.01)
    assert cy > 0  # right wheel faster: counter-clockwise
    # the wheels' spacing would make the circle a third too small
    assert 0.5 * 2 * B * (d_r + d_l) / (d_r - d_l) < 0.75 * radius


class _Square:
    """Open loop: four sides of ``side_s`` at 8 rad/s, each followed by a left turn in place."""

    side_s, turn_s, wheel_radps = 1.2, 1.0, 8.0

    def step(self, obs):
        w = self.wheel_radps
        if obs.t_s % (self.side_s + self.turn_s) < self.side_s:
            return Command(left_radps=w, right_radps=w)
        return Command(left_radps=-0.6 * w, right_radps=0.6 * w)


def test_odometry_of_a_square_with_the_effective_track_is_within_a_few_percent(world):
    """The heading from the encoders alone (Eq. 9 with the effective track): after a square of
    four 1 m sides and four turns in place the estimate is within 3 % of the path; with the
    wheels' spacing the heading would be off by a third of every turn."""
    square = _Square()
    config = LoopConfig(duration_s=4 * (square.side_s + square.turn_s),
                        heading_source="encoders", gyro_noise_std_radps=0.0)
    result = run_loop(world, config, square)
    m, tr = result.measures, result.trace
    path = m["path_length_m"]
    assert 3.0 < path < 6.0
    turned = np.unwrap(tr["heading_rad"])[-1] - tr["heading_rad"][0]
    assert 1.5 * math.pi < turned < 2.5 * math.pi
    assert m["odometry_error_m"] < 0.03 * path
    assert abs(m["heading_error_rad"]) < 0.03 * turned
    # Eq. 9 again from the same counts with the wheels' spacing: the heading a third off
    n = world.handles.motor.counts_per_rev
    d_l = _travel_m(tr, "left_counts", 0, len(tr["t_s"]) - 1, n)
    d_r = _travel_m(tr, "right_counts", 0, len(tr["t_s"]) - 1, n)
    assert (d_r - d_l) / (2 * B) > 1.3 * turned


def test_apf_robust_takes_it_through_environment_4_scaled_for_it():
    """Paper B's environment 4 scaled by 4 for a robot 3.2 times as wide (posts at 0.8, 2.0,
    3.2 and 4.8 m, the goal at 6 m), the map known: reached without a contact."""
    posts = [(0.8, 0.0), (2.0, 0.8), (3.2, 0.4), (4.8, 0.0)]
    scenario = scenario_from_dict({
        "name": "jackal-env4", "robot": ROBOT, "duration_s": 20.0,
        "goal": {"x_m": 6.0, "y_m": 0.0, "tolerance_m": 0.25},
        "controller": {"kind": "apf_robust"},
        "obstacles": [{"x_m": x, "y_m": y, "radius_m": 0.0, "height_m": 0.7}
                      for x, y in posts]})
    s = run_scenario(scenario).summary
    assert s["reached"] and s["failure"] is None and s["collisions"] == 0
    assert s["min_footprint_clearance_m"] > 0.05
    assert s["time_to_goal_s"] < 15.0  # the straight line takes 3 s at the top speed


def test_the_world_families_size_themselves_to_it():
    facts = robot_facts(ROBOT)
    assert facts.goal_tolerance_m == 0.25
    assert facts.top_speed_mps == pytest.approx(TOP_SPEED_MPS, rel=1e-4)
    assert facts.width_m == pytest.approx(2 * math.hypot(0.254, 0.215))
    assert facts.obstacle_height_m > facts.lidar_height_m + 0.3
    rng = np.random.default_rng(0)
    draft = families.forest(rng, facts, 0)
    data = draft.layout.scenario("forest-jackal", ROBOT, draft.goal_xy, facts.goal_tolerance_m,
                                 0.0, draft.friction)
    found = assess(scenario_from_dict(data, "forest-jackal"), turn_in_place=True)
    assert found.difficulty["shortest_path_m"] > 0.0
    lo, hi = families.FAR_COURSE_M[ROBOT]
    assert (lo, hi) == (10.0, 30.0)


def test_the_command_adapter_and_the_laws_turn_with_the_effective_track(world):
    from apf_mj.sim.simulation import robot_info

    info = robot_info(world)
    assert info.half_track_m == pytest.approx(B_EFF / 2)
    assert info.max_yaw_rate_radps == pytest.approx(2 * TOP_SPEED_MPS / B_EFF, rel=1e-4)
    left, right = kinematics.wheel_speeds(0.0, 1.0, R, info.half_track_m)
    assert right - left == pytest.approx(B_EFF / R)
