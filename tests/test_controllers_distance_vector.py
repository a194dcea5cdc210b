"""Paper A's controller (``distance_vector``, Eqs. 7-13) through its interface.

Tasks and Observations are built by hand (``helpers``); closed loops use a kinematic unicycle
integrated in the test, with paper A's robot (P 0.4 m ahead of the axle, footprint radius 0.7 m)
and a 0.5 m person walking at 1.5 m/s. Paper A's full-simulation runs are in test_paper_a.py.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers import make_robot, make_task, obs_at, unicycle_run

from apf_mj.control import controllers
from apf_mj.control.controllers import DistanceVectorController, DistanceVectorParams
from apf_mj.control.controllers.distance_vector import PAPER_A_DEFAULTS
from apf_mj.control.factory import make_controller
from apf_mj.control.fields import firas_potential
from apf_mj.control.interface import Command, Controller
from apf_mj.control.registry import controller_spec
from apf_mj.experiments.scenario import load_scenario

#: Paper A's robot and run: P 0.4 m ahead of the axle, footprint radius 0.7 m (b = 0.5 m,
#: a = 1 m), start (-10, -10) heading 3 pi / 2, goal (10, 10), person radius 0.5 m at 1.5 m/s.
D_P = 0.4
ROBOT_RADIUS_M = 0.7
PERSON_RADIUS_M = 0.5
PERSON_SPEED_MPS = 1.5
A_START = (-10.0, -10.0, 3.0 * math.pi / 2.0)
A_GOAL = (10.0, 10.0)
A_TOLERANCE_M = 0.1
#: The defaults with paper A's numbers set (what the keys left unset are on its robot; the
#: tests' robot is a stand-in).
DV = dataclasses.replace(DistanceVectorParams(),
                         **{k: v for k, (v, _) in PAPER_A_DEFAULTS.items()})
A_STOP = DV.stop_fraction * A_TOLERANCE_M  # 0.05 m
DT = 0.02
EVENT_GOAL_REACHED = "goal reached"  # the event's text, as summary.json carries it


def params(**overrides) -> DistanceVectorParams:
    return dataclasses.replace(DV, **overrides)


def task_a(goal=A_GOAL, obstacles=(), d: float = D_P, **kwargs):
    """A task for paper A's robot (its control point ``d`` ahead of the axle)."""
    kwargs.setdefault("tolerance", A_TOLERANCE_M)
    kwargs.setdefault("duration_s", 80.0)
    return make_task(goal, obstacles=obstacles, control_point_offset_m=d, **kwargs)


def controller(task, p: DistanceVectorParams = DV) -> DistanceVectorController:
    c = DistanceVectorController(p)
    c.reset(task)
    return c


# --- the law in closed form -------------------------------------------------------------------


def test_free_space_law_closed_form() -> None:
    task = task_a(goal=(0.0, 0.0))
    c = controller(task)
    rng = np.random.default_rng(3)
    for _ in range(300):
        x, y = rng.uniform(-6.0, 6.0, 2)
        th = rng.uniform(-4.0, 4.0)
        cmd = c.step(obs_at(0.0, x, y, th, task))
        assert isinstance(cmd, Command)
        dg = math.hypot(x, y)
        theta_e = math.atan2(-y, -x) - th
        # Eq. 8: v_max outside the docking radius, linear in |d_g| inside
        expected_v = DV.v_max_mps if dg > DV.docking_radius_m else DV.v_max_mps * dg
        assert cmd.v_mps == pytest.approx(expected_v, rel=1e-12)
        # Eq. 9: omega = omega_max sin(theta_e), whatever the heading error
        assert cmd.omega_radps == pytest.approx(DV.omega_max_radps * math.sin(theta_e),
                                                abs=1e-12)
        assert cmd.force_xy == pytest.approx((-x, -y), rel=1e-15)  # d_res = d_g, no obstacles
        assert cmd.mode == "drive" and cmd.events == () and not cmd.done
        assert cmd.left_radps is None and cmd.right_radps is None


def test_speed_is_linear_inside_the_docking_radius() -> None:
    task = task_a(goal=(0.0, 0.0))
    c = controller(task, params(docking_radius_m=2.0, v_max_mps=0.8))
    for dg in np.linspace(0.06, 2.0, 25):
        cmd = c.step(obs_at(0.0, -dg, 0.0, 0.0, task))
        assert cmd.v_mps == pytest.approx(0.8 * dg / 2.0, rel=1e-12)
    assert c.step(obs_at(0.0, -2.0001, 0.0, 0.0, task)).v_mps == 0.8
    # the largest turn at 90 degrees of error, none at 0 and (the paper's law) at 180
    assert c.step(obs_at(0.0, -5.0, 0.0, -math.pi / 2, task)).omega_radps == pytest.approx(
        DV.omega_max_radps, rel=1e-12)
    assert c.step(obs_at(0.0, -5.0, 0.0, math.pi / 2, task)).omega_radps == pytest.approx(
        -DV.omega_max_radps, rel=1e-12)
    assert c.step(obs_at(0.0, -5.0, 0.0, 0.0, task)).omega_radps == 0.0
    assert abs(c.step(obs_at(0.0, -5.0, 0.0, math.pi, task)).omega_radps) < 1e-12
    # the speed does not depend on the heading error: it drives on while turning
    assert c.step(obs_at(0.0, -5.0, 0.0, math.pi, task)).v_mps == 0.8


def test_reaches_paper_a_goal_with_v_max_then_docking() -> None:
    task = task_a()
    run = unicycle_run(DistanceVectorController(DV), task, start=A_START, after_arrival_ticks=20)
    i = run.arrival_index()
    assert run.names == [EVENT_GOAL_REACHED]
    # the base origin stops within the stop radius (the scenario judges the base, not P)
    assert math.hypot(run.x[i] - A_GOAL[0], run.y[i] - A_GOAL[1]) < A_STOP
    assert math.hypot(run.x[i - 1] - A_GOAL[0], run.y[i - 1] - A_GOAL[1]) >= A_STOP
    # along the whole run: v_max while |d_g| > k_r, v_max |d_g| / k_r inside
    dg = np.hypot(A_GOAL[0] - run.x[:i], A_GOAL[1] - run.y[:i])
    v = np.array([cmd.v_mps for cmd in run.commands[:i]])
    outside = dg > DV.docking_radius_m
    assert outside[0] and not outside[-1]
    assert np.all(v[outside] == DV.v_max_mps)
    assert v[~outside] == pytest.approx(DV.v_max_mps * dg[~outside] / DV.docking_radius_m)
    # starting 135 degrees off, it turns left towards the goal while driving at v_max
    assert run.commands[0].omega_radps == pytest.approx(
        DV.omega_max_radps * math.sin(0.75 * math.pi))
    assert 28.3 < run.t[i] < 40.0  # 28.3 m of straight line at 1 m/s, plus turn and docking
    for cmd in run.commands[i:]:
        assert cmd.mode == "arrived" and cmd.v_mps == 0.0 and cmd.omega_radps == 0.0
        assert cmd.done


def test_senses_obstacles_at_p_and_stops_on_the_base_origin() -> None:
    # an obstacle point 3.3 m ahead: beyond rho_0 = 3 m from the axle, within it from P
    task = task_a(goal=(10.0, 0.0), obstacles=[(3.3, 0.0, 0.0)])
    cmd = controller(task).step(obs_at(0.0, 0.0, 0.0, 0.0, task))
    u = firas_potential(3.3 - D_P, DV.eta, DV.influence_m)
    assert u > 0.0
    assert cmd.force_xy == pytest.approx((10.0 - u, 0.0), rel=1e-12)
    blind = task_a(goal=(10.0, 0.0), obstacles=[(3.3, 0.0, 0.0)], d=0.0)
    assert controller(blind).step(obs_at(0.0, 0.0, 0.0, 0.0, blind)).force_xy == (10.0, 0.0)
    # P turns with the heading: facing +y, P is at (0, 0.4) and the obstacle 3.3 m off +x
    # is 3.32 m from it, beyond rho_0
    cmd = controller(task).step(obs_at(0.0, 0.0, 0.0, math.pi / 2, task))
    assert cmd.force_xy == pytest.approx((10.0, 0.0), rel=1e-12)
    # P on the goal is not arrival; the base origin within the stop radius is
    task = task_a(goal=(1.0, 0.0))
    c = controller(task)
    cmd = c.step(obs_at(0.0, 1.0 - D_P, 0.0, 0.0, task))
    assert cmd.mode == "drive" and cmd.force_xy == pytest.approx((D_P, 0.0))
    cmd = c.step(obs_at(0.02, 1.0 - 0.04, 0.0, 0.0, task))
    assert cmd.mode == "arrived" and cmd.events == (EVENT_GOAL_REACHED,) and cmd.done
    assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0)
    assert c.mode == "arrived"
    # latched until reset
    cmd = c.step(obs_at(0.04, -5.0, 0.0, 0.0, task))
    assert cmd.mode == "arrived" and cmd.events == () and cmd.v_mps == 0.0 and cmd.done
    c.reset(task)
    assert c.mode == "drive"
    assert c.step(obs_at(0.0, -5.0, 0.0, 0.0, task)).v_mps == DV.v_max_mps


def test_stop_radius_is_stop_fraction_of_the_goal_tolerance() -> None:
    for fraction, tolerance in ((0.5, 0.1), (0.2, 0.5), (1.0, 0.3)):
        task = task_a(goal=(0.0, 0.0), tolerance=tolerance)
        c = controller(task, params(stop_fraction=fraction))
        radius = fraction * tolerance
        assert c.step(obs_at(0.0, -1.01 * radius, 0.0, 0.0, task)).mode == "drive"
        cmd = c.step(obs_at(0.02, -0.99 * radius, 0.0, 0.0, task))
        assert cmd.mode == "arrived" and cmd.events == (EVENT_GOAL_REACHED,)


def test_control_point_comes_from_the_robot_unless_set() -> None:
    task = task_a(d=0.4)
    assert controller(task).control_point_offset_m == 0.4
    assert controller(task, params(control_point_offset_m=0.25)).control_point_offset_m == 0.25
    assert controller(task, params(control_point_offset_m=0.0)).control_point_offset_m == 0.0
    assert controller(task_a(d=0.0)).control_point_offset_m == 0.0
    # the parameter wins over the robot's site, and P follows it
    obstacle_task = make_task((10.0, 0.0), obstacles=[(3.3, 0.0, 0.0)],
                              robot=make_robot(control_point_offset_m=0.0))
    c = controller(obstacle_task, params(control_point_offset_m=D_P))
    u = firas_potential(3.3 - D_P, DV.eta, DV.influence_m)
    cmd = c.step(obs_at(0.0, 0.0, 0.0, 0.0, obstacle_task))
    assert cmd.force_xy == pytest.approx((10.0 - u, 0.0), rel=1e-12)


def test_repulsion_deflects_and_is_summed_into_d_res() -> None:
    # an obstacle ahead and slightly left: the robot turns right, away from it
    task = task_a(goal=(20.0, 0.0), obstacles=[(2.0, 0.3, 0.5)])
    cmd = controller(task).step(obs_at(0.0, 0.0, 0.0, 0.0, task))
    fx, fy = cmd.force_xy
    assert fy < 0.0 and cmd.omega_radps < 0.0
    px, py = D_P, 0.0
    cx, cy = px - 2.0, py - 0.3
    norm = math.hypot(cx, cy)
    u = firas_potential(norm - 0.5, DV.eta, DV.influence_m)
    assert (fx, fy) == pytest.approx((20.0 + u * cx / norm, u * cy / norm), rel=1e-12)
    theta_e = math.atan2(fy, fx)
    assert cmd.omega_radps == pytest.approx(DV.omega_max_radps * math.sin(theta_e), rel=1e-12)
    res = math.hypot(fx, fy)
    assert cmd.v_mps == (DV.v_max_mps if res > DV.docking_radius_m else
                         pytest.approx(DV.v_max_mps * res / DV.docking_radius_m))


def test_slows_to_a_stop_where_repulsion_cancels_attraction() -> None:
    # no stall detection, no escape: inside the docking radius of |d_res| the speed falls with it
    task = task_a(goal=(10.0, 0.0), obstacles=[(5.0, 0.0, 0.5)], d=0.0)
    c = controller(task)
    xs = np.linspace(0.0, 4.4, 200)
    res = [math.hypot(*c.step(obs_at(0.0, x, 0.0, 0.0, task)).force_xy) for x in xs]
    k = int(np.argmin(res))
    assert res[k] < DV.docking_radius_m
    cmd = c.step(obs_at(0.0, xs[k], 0.0, 0.0, task))
    assert cmd.mode == "drive" and cmd.v_mps == pytest.approx(DV.v_max_mps * res[k]
                                                              / DV.docking_radius_m)


# --- moving obstacles: the observation's map --------------------------------------------------


def _person_crossing(t_cross_s: float):
    """A person walking +y along x = 0 at 1.5 m/s, at (0, 0) at ``t_cross_s``."""
    return lambda t: [(0.0, PERSON_SPEED_MPS * (t - t_cross_s), PERSON_RADIUS_M, 0.0,
                       PERSON_SPEED_MPS)]


def _gap(run) -> np.ndarray:
    people = np.array([(o[0].x_m, o[0].y_m) for o in run.obstacles])
    return np.hypot(run.x - people[:, 0], run.y - people[:, 1])


@pytest.mark.parametrize("t_cross_s", [16.0, 16.25, 16.5])
def test_keeps_clear_of_a_walking_person(t_cross_s: float) -> None:
    person = _person_crossing(t_cross_s)
    task = task_a(obstacles=person(0.0))
    run = unicycle_run(DistanceVectorController(DV), task, start=A_START, obstacles_at=person,
                       after_arrival_ticks=20)
    assert _gap(run).min() > PERSON_RADIUS_M + ROBOT_RADIUS_M  # positive clearance all along
    assert run.commands[-1].mode == "arrived"
    # the person walks across the robot's path: without the field it would run into them
    blind = unicycle_run(DistanceVectorController(params(eta=1e-9)), task, start=A_START,
                         obstacles_at=person, after_arrival_ticks=20)
    assert _gap(blind).min() < PERSON_RADIUS_M + ROBOT_RADIUS_M
    assert _gap(run).min() > _gap(blind).min() + 0.5


def test_the_observations_obstacles_move_the_distance_vectors() -> None:
    moved_task = task_a(goal=(10.0, 0.0), obstacles=[(5.0, 5.0, 0.5)])
    fresh_task = task_a(goal=(10.0, 0.0), obstacles=[(2.0, 0.3, 0.5)])
    moved, fresh = controller(moved_task), controller(fresh_task)
    far = moved.step(obs_at(0.0, 0.0, 0.0, 0.0, moved_task))
    assert far.force_xy == pytest.approx((10.0, 0.0))
    for x, y, th in [(0.0, 0.0, 0.0), (0.5, -0.2, 0.3), (1.0, 0.5, -1.0)]:
        a = moved.step(obs_at(0.0, x, y, th, moved_task, obstacles=[(2.0, 0.3, 0.5)]))
        b = fresh.step(obs_at(0.0, x, y, th, fresh_task))
        assert a.force_xy == pytest.approx(b.force_xy, rel=1e-12)
        assert (a.v_mps, a.omega_radps) == pytest.approx((b.v_mps, b.omega_radps), rel=1e-12,
                                                         abs=1e-15)


# --- routes: a new target starts afresh -------------------------------------------------------


def test_stops_at_the_goal_only() -> None:
    task = task_a(goal=(5.0, 0.0), waypoints=[(0.0, 0.0, 0.1)])
    c = controller(task)
    # on the waypoint: not an arrival, and d_res = d_g = 0 holds the heading
    cmd = c.step(obs_at(0.0, 0.0, 0.0, 0.3, task, target_index=0))
    assert cmd.mode == "drive" and cmd.events == () and not cmd.done
    assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0)
    cmd = c.step(obs_at(0.02, 0.0, 0.0, 0.0, task, target_index=1))
    assert cmd.mode == "drive" and cmd.v_mps == DV.v_max_mps
    assert cmd.force_xy == pytest.approx((5.0, 0.0))
    cmd = c.step(obs_at(0.04, 4.99, 0.0, 0.0, task, target_index=1))
    assert cmd.mode == "arrived" and cmd.events == (EVENT_GOAL_REACHED,) and cmd.done


def test_route_reaches_waypoints_in_order_without_stopping() -> None:
    points = [(-5.0, -12.0, 0.1), (0.0, -5.0, 0.3), (5.0, 5.0, 0.1)]
    task = task_a(waypoints=points, duration_s=200.0)
    run = unicycle_run(DistanceVectorController(DV), task, start=A_START, after_arrival_ticks=10)
    assert run.names == ["waypoint 0 reached", "waypoint 1 reached", "waypoint 2 reached",
                         EVENT_GOAL_REACHED]
    for k, ((t, _, x, y), (wx, wy, tol)) in enumerate(zip(run.events[:3], points, strict=True)):
        assert math.hypot(x - wx, y - wy) < tol
        j = int(round(t / DT))
        assert math.hypot(run.x[j - 1] - wx, run.y[j - 1] - wy) >= tol  # the first tick within
        cmd = run.commands[j]
        assert cmd.mode == "drive" and cmd.v_mps > 0.0  # passes, does not stop
        nxt = points[k + 1][:2] if k + 1 < len(points) else A_GOAL
        assert cmd.force_xy == pytest.approx((nxt[0] - x, nxt[1] - y))
    i = run.arrival_index()
    assert math.hypot(run.x[i] - A_GOAL[0], run.y[i] - A_GOAL[1]) < A_STOP
    assert all(cmd.mode != "arrived" for cmd in run.commands[:i])  # no stop before the goal


def test_a_route_straight_onto_the_goal_stops_there_in_the_same_tick() -> None:
    task = task_a(goal=(0.0, 0.02), waypoints=[(0.0, 0.0, 0.1)])
    run = unicycle_run(DistanceVectorController(DV), task, duration_s=0.1, after_arrival_ticks=0)
    assert run.names == ["waypoint 0 reached", EVENT_GOAL_REACHED]
    assert run.events[0][0] == run.events[1][0] == 0.0


# --- construction -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"v_max_mps": 0.0}, "v_max_mps"),
        ({"omega_max_radps": -1.0}, "omega_max_radps"),
        ({"docking_radius_m": math.nan}, "docking_radius_m"),
        ({"eta": -1.0}, "eta"),
        ({"eta": math.inf}, "eta"),
        ({"influence_m": 0.0}, "influence_m"),
        ({"influence_m": math.inf}, "influence_m"),
        ({"stop_fraction": 0.0}, "stop_fraction"),
    ],
)
def test_invalid_params_are_rejected(overrides, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        DistanceVectorController(params(**overrides))


def test_built_from_its_params_and_registered() -> None:
    assert DistanceVectorController.Params is DistanceVectorParams
    assert isinstance(DistanceVectorController(), Controller)
    assert DistanceVectorController().params == DistanceVectorParams()
    assert controllers.BUILTIN["distance_vector"] is DistanceVectorController
    spec = controller_spec("distance_vector")
    assert spec.params is DistanceVectorParams
    built = spec.build(params(eta=10.0))
    assert isinstance(built, DistanceVectorController) and built.params.eta == 10.0
    scenario = load_scenario("scenarios/paper_a_person.toml")
    law = make_controller(scenario)
    assert isinstance(law, DistanceVectorController)
    assert isinstance(scenario.controller.params, DistanceVectorParams)
    assert law.params == scenario.controller.params


def test_module_exports() -> None:
    from apf_mj.control.controllers import distance_vector

    for name in distance_vector.__all__:
        assert hasattr(distance_vector, name)
