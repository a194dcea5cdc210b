"""The laws' defaults scale with the robot (apf_mj/control/scaling.py and each law's
``for_robot``): exactly the papers' numbers on the papers' robots, the same fractions of another
robot's footprint, top speed and yaw rate, and the controllers run with what ``for_robot``
says."""

from __future__ import annotations

import dataclasses
import functools
import math

import pytest
from helpers import make_robot, make_task, unicycle_run

from apf_mj.control.controllers import (
    ApfForceController,
    ApfForceParams,
    DistanceVectorController,
    DistanceVectorParams,
)
from apf_mj.control.controllers.apf_force import PAPER_B_DEFAULTS
from apf_mj.control.controllers.apf_robust import ApfRobustController, ApfRobustParams
from apf_mj.control.controllers.distance_vector import PAPER_A_DEFAULTS
from apf_mj.control.controllers.dwa import DwaController, DwaParams
from apf_mj.control.scaling import (
    PAPER_A_ROBOT,
    PAPER_B_ROBOT,
    SAME_FIGURE_REL,
    Scale,
    resolved_params,
    scale_of,
)

#: Today's numbers, as the papers' scenarios have always run them (bit for bit).
PAPER_B_NUMBERS = {"safe_distance_m": 0.2, "max_speed_mps": 0.1, "speed_gain_mps": 0.1,
                   "max_yaw_rate_radps": 1.5, "stall_progress_m": 0.03,
                   "escape_progress_m": 0.05, "sensed_spacing_m": 0.05}
PAPER_A_NUMBERS = {"v_max_mps": 1.0, "omega_max_radps": 0.628, "docking_radius_m": 1.0,
                   "influence_m": 3.0, "sensed_spacing_m": 0.25, "control_point_offset_m": 0.4}
LAWS = {"apf_force": (ApfForceParams, ApfForceController),
        "distance_vector": (DistanceVectorParams, DistanceVectorController),
        "apf_robust": (ApfRobustParams, ApfRobustController),
        "dwa": (DwaParams, DwaController)}


@functools.cache
def robot(name: str):
    """The :class:`RobotInfo` a controller is told for a built-in robot."""
    from apf_mj.sim.robots import resolve_robot
    from apf_mj.sim.scene import build_world
    from apf_mj.sim.simulation import robot_info

    return robot_info(build_world(resolve_robot(name)))


@pytest.mark.parametrize("reference", [PAPER_A_ROBOT, PAPER_B_ROBOT], ids=lambda r: r.name)
def test_the_reference_figures_are_the_paper_robots_models(reference):
    assert scale_of(robot(reference.name), reference) == Scale(1.0, 1.0, 1.0)


def test_the_paper_robots_resolve_exactly_todays_numbers():
    b = ApfForceParams().for_robot(robot("ddmr_xl430"))
    assert {k: getattr(b, k) for k in PAPER_B_NUMBERS} == PAPER_B_NUMBERS
    a = DistanceVectorParams().for_robot(robot("castor_wmr"))
    assert {k: getattr(a, k) for k in PAPER_A_NUMBERS} == PAPER_A_NUMBERS
    assert {k: v for k, (v, _) in PAPER_B_DEFAULTS.items()} == PAPER_B_NUMBERS
    # a figure read a hair differently is the same robot; one a little more off is not
    info = robot("ddmr_xl430")
    near = info._replace(footprint_radius_m=info.footprint_radius_m * (1 + SAME_FIGURE_REL / 2))
    assert ApfForceParams().for_robot(near).safe_distance_m == 0.2
    off = info._replace(footprint_radius_m=info.footprint_radius_m * 1.01)
    assert ApfForceParams().for_robot(off).safe_distance_m == pytest.approx(0.202, rel=1e-12)


@pytest.mark.parametrize("name", ["jackal", "waffle_pi"])
def test_paper_b_law_scales_lengths_speeds_and_yaw_rates(name):
    info = robot(name)
    p = ApfForceParams().for_robot(info)
    ref = PAPER_B_ROBOT
    # the same footprint radii, fractions of the top speed and of the top yaw rate as paper B's
    for key in ("safe_distance_m", "stall_progress_m", "escape_progress_m", "sensed_spacing_m"):
        assert getattr(p, key) / info.footprint_radius_m == pytest.approx(
            PAPER_B_NUMBERS[key] / ref.footprint_radius_m, rel=1e-12), key
    for key in ("max_speed_mps", "speed_gain_mps"):
        assert getattr(p, key) / info.max_speed_mps == pytest.approx(
            PAPER_B_NUMBERS[key] / ref.max_speed_mps, rel=1e-12), key
    assert p.max_yaw_rate_radps / info.max_yaw_rate_radps == pytest.approx(
        1.5 / ref.max_yaw_rate_radps, rel=1e-12)
    assert (p.k_att, p.k_rep, p.heading_gain_per_s) == (1.0, 0.05, 2.0)  # gains are not scaled
    assert p.max_speed_mps < info.max_speed_mps and p.max_yaw_rate_radps < info.max_yaw_rate_radps


def test_on_the_jackal_the_figures_make_sense():
    info = robot("jackal")
    b = ApfForceParams().for_robot(info)
    assert b.max_speed_mps == pytest.approx(0.985, abs=1e-3)  # was 0.1 m/s
    assert b.safe_distance_m == pytest.approx(0.646, abs=1e-3)  # 1.94 of its 0.333 m radius
    a = DistanceVectorParams().for_robot(info)
    assert a.v_max_mps == pytest.approx(4.0 / 3.0, rel=1e-4)  # 2/3 of 2 m/s, as 1 of 1.5
    assert a.docking_radius_m == pytest.approx(a.v_max_mps, rel=1e-12)  # one second at v_max
    assert a.influence_m == pytest.approx(3.0 * info.footprint_radius_m
                                          / PAPER_A_ROBOT.footprint_radius_m, rel=1e-12)
    assert a.eta == 250.0 and a.control_point_offset_m == 0.0


@pytest.mark.parametrize("name", ["jackal", "waffle_pi"])
def test_paper_a_law_scales_from_its_robot(name):
    info = robot(name)
    p = DistanceVectorParams().for_robot(info)
    s = scale_of(info, PAPER_A_ROBOT)
    assert p.v_max_mps == 1.0 * s.speed and p.docking_radius_m == 1.0 * s.speed
    assert p.omega_max_radps == 0.628 * s.yaw_rate
    assert (p.influence_m, p.sensed_spacing_m) == (3.0 * s.length, 0.25 * s.length)
    assert s.length != 1.0 and s.speed != 1.0 and s.yaw_rate != 1.0


@pytest.mark.parametrize("name", ["jackal", "waffle_pi", "ddmr_xl430"])
def test_dwa_and_apf_robust_take_the_robots_limits(name):
    info = robot(name)
    d = DwaParams().for_robot(info)
    assert (d.max_speed_mps, d.max_yaw_rate_radps) == (info.max_speed_mps,
                                                        info.max_yaw_rate_radps)
    assert d.sensed_spacing_m == 0.25 * info.footprint_radius_m
    r = ApfRobustParams().for_robot(info)
    assert r.max_speed_mps == 0.9 * info.max_speed_mps
    assert r.max_yaw_rate_radps == 0.4 * info.max_yaw_rate_radps
    assert r.conic_distance_m == 2.0 * info.footprint_radius_m
    assert r.omega_smoothing_s is None  # measured during the run


@pytest.mark.parametrize("kind", sorted(LAWS))
def test_a_key_set_is_never_scaled(kind):
    params, _ = LAWS[kind]
    unset = [f.name for f in dataclasses.fields(params) if getattr(params(), f.name) is None
             and f.name != "omega_smoothing_s"]
    assert unset
    given = params(**{k: 0.123 for k in unset})
    assert given.for_robot(robot("jackal")) == given


def test_a_robot_without_a_footprint_or_speed_is_refused():
    with pytest.raises(ValueError, match="robot.footprint_radius_m"):
        scale_of(make_robot(footprint_radius_m=0.0), PAPER_B_ROBOT)
    with pytest.raises(ValueError, match="robot.max_speed_mps"):
        resolved_params(ApfForceParams(), make_robot(top_wheel_radps=math.nan), PAPER_B_ROBOT,
                        PAPER_B_DEFAULTS)
    assert resolved_params(ApfForceParams(**PAPER_B_NUMBERS), make_robot(footprint_radius_m=0.0),
                           PAPER_B_ROBOT, PAPER_B_DEFAULTS) == ApfForceParams(**PAPER_B_NUMBERS)
    assert PAPER_A_DEFAULTS["docking_radius_m"] == (1.0, "speed")


@pytest.mark.parametrize("name", ["jackal", "waffle_pi"])
@pytest.mark.parametrize("kind", sorted(LAWS))
def test_reset_runs_the_law_with_what_for_robot_says(kind, name):
    """Left unset or set to what ``for_robot`` resolves: the same commands, tick for tick."""
    params, cls = LAWS[kind]
    info = robot(name)
    r = info.footprint_radius_m
    task = make_task(goal=(12 * r, 0.0), tolerance=r, robot=info, duration_s=8.0,
                     obstacles=[(5 * r, 0.4 * r, 0.5 * r)])
    unset = unicycle_run(cls(params()), task)
    resolved = unicycle_run(cls(params().for_robot(info)), task)
    assert len(unset.commands) == len(resolved.commands) > 10
    assert [(c.v_mps, c.omega_radps) for c in unset.commands] == [
        (c.v_mps, c.omega_radps) for c in resolved.commands]
    q = params().for_robot(info)
    top = getattr(q, "max_speed_mps", None) or q.v_max_mps
    assert 0.5 * top < max(c.v_mps for c in unset.commands) <= top  # the robot's own speeds


def test_paper_b_law_brings_the_jackal_to_a_goal_it_could_not_reach_at_paper_b_speed(tmp_path):
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario

    path = tmp_path / "jackal.toml"
    path.write_text('name = "jackal-open"\nrobot = "jackal"\nduration_s = 12.0\n'
                    "[goal]\nx_m = 5.0\ny_m = 0.0\ntolerance_m = 0.25\n"
                    '[controller]\nkind = "apf_force"\n'
                    "[[obstacles]]\nx_m = 2.5\ny_m = 0.5\nradius_m = 0.15\nheight_m = 0.5\n",
                    encoding="utf-8")
    result = run_scenario(load_scenario(path))
    s = result.summary
    assert s["reached"] and s["collisions"] == 0 and s["min_clearance_m"] > 0, s["failure"]
    assert s["sim_time_s"] < 8.0
    assert max(result.trace["v_cmd_mps"]) == pytest.approx(0.985, abs=2e-3)
    assert max(abs(result.trace["y_m"])) > 0.03  # the post's repulsion (0.65 m) turned it
    # paper B's numbers as they were, set: 0.1 m/s does not get there in the time
    old = run_scenario(load_scenario(path, [f"controller.{k}={v}"
                                            for k, v in PAPER_B_NUMBERS.items()])).summary
    assert not old["reached"] and old["failure"]["code"] == "timeout"
