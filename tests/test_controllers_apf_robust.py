"""The robust field (``apf_robust``): each fix against its closed form, switched on and off,
in closed loop with a kinematic unicycle, and through the registry and a scenario table."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers import make_robot, make_task, obs_at, unicycle_run

from apf_mj.control.controllers import ApfRobustController, ApfRobustParams
from apf_mj.control.interface import MapObstacle
from apf_mj.control.registry import controller_kinds
from apf_mj.experiments.scenario import ScenarioError, parse_scenario

P = ApfRobustParams()
ROBOT = make_robot(footprint_radius_m=0.1, top_wheel_radps=6.0)  # top speed 0.198 m/s


def controller(task, **overrides) -> ApfRobustController:
    c = ApfRobustController(dataclasses.replace(P, **overrides))
    c.reset(task)
    return c


def test_registered_with_its_parameters():
    assert "apf_robust" in controller_kinds()
    with pytest.raises(ScenarioError, match="controller.guide"):
        parse_scenario('name = "x"\nrobot = "ddmr_xl430"\nduration_s = 5.0\n[goal]\nx_m = 1.0\n'
                       'y_m = 0.0\n[controller]\nkind = "apf_robust"\nguide = "astar"\n')


@pytest.mark.parametrize("bounded", [True, False])
def test_attraction_is_quadratic_then_conic(bounded):
    """Without obstacles the field is k_att min(d, d*) towards the goal (k_att d unbounded)."""
    task = make_task(goal=(20.0, 0.0), robot=ROBOT)
    for d in (0.05, 0.1, 0.3, 5.0, 19.0):
        c = controller(task, bounded_attraction=bounded, guide="direct")
        fx, fy = c.step(obs_at(0.0, 20.0 - d, 0.0, 0.0, task)).force_xy
        conic = 2 * ROBOT.footprint_radius_m
        assert fx == pytest.approx(P.k_att * (min(d, conic) if bounded else d))
        assert fy == pytest.approx(0.0, abs=1e-12)


def test_distances_are_measured_from_the_footprint():
    """An obstacle 0.3 m from the centre is 0.2 m from a 0.1 m footprint: inside a 0.25 m
    influence with footprint distances, outside it from the point."""
    task = make_task(goal=(5.0, 0.0), obstacles=[(0.0, 0.3, 0.0)], robot=ROBOT)
    kw = dict(guide="direct", influence_m=0.25, escape=False, goal_safe_repulsion=False)
    on = controller(task, **kw).step(obs_at(0.0, 0.0, 0.0, 0.0, task)).force_xy
    off = controller(task, footprint_distances=False, **kw).step(
        obs_at(0.0, 0.0, 0.0, 0.0, task)).force_xy
    rho, rho0 = 0.2, 0.25
    assert on[1] == pytest.approx(-P.k_rep * (1 / rho - 1 / rho0) / rho**2)
    assert off[1] == pytest.approx(0.0, abs=1e-12)


def test_repulsion_vanishes_at_the_goal():
    """Ge and Cui: near the goal the obstacle's push is scaled by (rho_g / rho0)^2 and its
    goal-ward part n U (rho_g / rho0)^(n-1) / rho0 is added: the field turns to the goal."""
    task = make_task(goal=(1.0, 0.0), obstacles=[(1.0, 0.25, 0.0)], robot=ROBOT)
    kw = dict(guide="direct", escape=False, influence_m=0.3)
    x = 1.0 - 0.06  # 6 cm short of the goal, the obstacle beside it
    safe = controller(task, **kw).step(obs_at(0.0, x, 0.0, 0.0, task)).force_xy
    plain = controller(task, goal_safe_repulsion=False, **kw).step(
        obs_at(0.0, x, 0.0, 0.0, task)).force_xy
    assert abs(math.atan2(safe[1], safe[0])) < abs(math.atan2(plain[1], plain[0]))
    ratio = 0.06 / 0.3
    rho = math.hypot(0.06, 0.25) - ROBOT.footprint_radius_m
    push = P.k_rep * (1 / rho - 1 / 0.3) / rho**2
    pot = 0.5 * P.k_rep * (1 / rho - 1 / 0.3) ** 2
    uy = -0.25 / math.hypot(0.06, 0.25)
    assert safe[1] == pytest.approx(ratio**2 * push * uy)
    assert safe[0] == pytest.approx(P.k_att * 0.06 - ratio**2 * push * 0.06
                                    / math.hypot(0.06, 0.25) + 2 * pot * ratio / 0.3)


def test_a_mover_repels_from_where_it_will_be():
    """A person walking at the robot along its line: predicted, the repulsion starts far
    earlier than from where the person is now."""
    walker = MapObstacle(3.0, 0.0, 0.3, -1.5, 0.0, True, 0)
    task = make_task(goal=(10.0, 0.0), obstacles=[walker], robot=ROBOT)
    kw = dict(guide="direct")
    on = controller(task, **kw).step(obs_at(0.0, 0.0, 0.0, 0.0, task)).force_xy
    off = controller(task, predict_movers=False, **kw).step(
        obs_at(0.0, 0.0, 0.0, 0.0, task)).force_xy
    assert off == pytest.approx((P.k_att * 2 * ROBOT.footprint_radius_m, 0.0))
    assert on[0] < off[0]  # pushed back
    assert abs(on[1]) > 0  # and to a side: the vortex tie-break


def test_the_speed_falls_with_the_clearance():
    task = make_task(goal=(5.0, 0.0), obstacles=[(0.2, 0.2, 0.0)], robot=ROBOT)
    kw = dict(guide="direct", influence_m=0.25, slow_clearance_m=0.3, k_rep=0.001,
              accel_time_s=1e-6)
    fast = controller(task, slow_near_obstacles=False, **kw)
    slow = controller(task, **kw)
    v_fast = fast.step(obs_at(0.0, 0.0, 0.0, 0.0, task)).v_mps
    v_slow = slow.step(obs_at(0.0, 0.0, 0.0, 0.0, task)).v_mps
    assert 0 < v_slow < v_fast <= 0.9 * ROBOT.max_speed_mps + 1e-12


def _trap_task():
    """A U-shaped trap open towards the start, across the straight line to the goal."""
    walls = [MapObstacle(2.0, 0.0, 0.0, index=0, shape="box", half_x_m=0.05, half_y_m=0.8),
             MapObstacle(1.6, 0.75, 0.0, index=1, shape="box", half_x_m=0.4, half_y_m=0.05),
             MapObstacle(1.6, -0.75, 0.0, index=2, shape="box", half_x_m=0.4, half_y_m=0.05)]
    return make_task(goal=(3.5, 0.0), obstacles=walls, robot=ROBOT, duration_s=80.0)


@pytest.mark.parametrize("guide", ["wavefront", "direct"])
def test_a_u_trap(guide):
    """The wavefront goes round the trap to the goal; the direct guide with the escape alone
    (no map-wide plan) is left to its vortex. Neither touches a wall."""
    task = _trap_task()
    run = unicycle_run(ApfRobustController(dataclasses.replace(P, guide=guide)), task)
    walls = task.obstacles
    clear = min(min(o.distance_m(x, y) for o in walls) for x, y in zip(run.x, run.y,
                                                                       strict=True))
    assert clear > ROBOT.footprint_radius_m
    if guide == "wavefront":
        assert run.commands[-1].mode == "arrived"
        assert math.hypot(run.x[-1] - 3.5, run.y[-1]) < 0.05


def test_a_forest_in_closed_loop():
    rng = np.random.default_rng(3)
    posts = [(float(x), float(y), 0.1) for x, y in
             zip(rng.uniform(0.8, 4.2, 14), rng.uniform(-1.0, 1.0, 14), strict=True)
             if math.hypot(x - 5.0, y) > 0.4]
    task = make_task(goal=(5.0, 0.0), obstacles=posts, robot=ROBOT, duration_s=80.0)
    run = unicycle_run(ApfRobustController(P), task)
    assert run.commands[-1].mode == "arrived"
    d = np.hypot(run.x[:, None] - np.array([p[0] for p in posts]),
                 run.y[:, None] - np.array([p[1] for p in posts])) - 0.1
    assert d.min() > ROBOT.footprint_radius_m


def test_deterministic():
    task = _trap_task()
    a = unicycle_run(ApfRobustController(P), task)
    b = unicycle_run(ApfRobustController(P), task)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.y, b.y)


def test_the_speed_ramps_up():
    """From rest the speed rises by max_speed * ctrl_dt / accel_time_s a tick."""
    task = make_task(goal=(5.0, 0.0), robot=ROBOT)
    c = controller(task, guide="direct")
    v_max = 0.9 * ROBOT.max_speed_mps
    vs = [c.step(obs_at(0.02 * k, 0.0, 0.0, 0.0, task)).v_mps for k in range(150)]
    step = v_max * 0.02 / P.accel_time_s
    assert vs[:3] == pytest.approx([step, 2 * step, 3 * step])
    assert vs[-1] == pytest.approx(v_max)


@pytest.mark.parametrize("guide", ["wavefront", "direct"])
def test_a_trap_with_a_sensed_map(guide):
    """Seeing only its lidar, the law plans over the hits it remembers and leaves a U-trap;
    steering straight at the goal with the vortex alone, it stays in the trap (no contact
    either way)."""
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import scenario_from_dict
    from apf_mj.experiments.worlds import generate_world

    world = generate_world("traps", 0)
    data = {**world.scenario, "controller": {"kind": "apf_robust", "map": "sensed",
                                             "guide": guide},
            "sensors": {"lidar": {"enabled": True}}}
    summary = run_scenario(scenario_from_dict(data)).summary
    assert summary["collisions"] == 0
    assert summary["reached"] == (guide == "wavefront")


def test_the_yaw_rate_is_low_passed_at_the_scan_period():
    """With smooth_omega and a sensed map the commanded yaw rate follows a step of the heading
    error through a first-order low-pass whose time constant is the scan period, as measured
    (here 0.2 s); with a known map (no scans), or by default, it steps at once."""
    from apf_mj.control.interface import Observation, Pose, Scan

    task = make_task(goal=(5.0, 0.0), robot=ROBOT)
    w_max = 0.4 * ROBOT.max_yaw_rate_radps
    known = controller(task, guide="direct", smooth_omega=True)
    assert known.step(obs_at(0.0, 0.0, 0.0, -math.pi / 2, task)).omega_radps == \
        pytest.approx(w_max)
    sensed_task = task._replace(map="sensed")
    c = controller(sensed_task, guide="direct", smooth_omega=True)
    empty = np.full(16, np.inf)
    angles = np.linspace(-math.pi, math.pi, 16, endpoint=False)

    def obs(t, heading, scan):
        return Observation(t, Pose(0.0, 0.0, heading), (0, 0), 0.0, sensed_task.route[0], (),
                           Scan(t, angles, empty, 0.1, 10.0) if scan else None)

    for k in range(11):  # scans at 0 and 0.2 s, heading at the goal: no turn
        assert c.step(obs(0.02 * k, 0.0, k % 10 == 0)).omega_radps == pytest.approx(0.0)
    alpha = 0.02 / (0.2 + 0.02)
    w = [c.step(obs(0.02 * k, -math.pi / 2, False)).omega_radps for k in range(11, 14)]
    assert w == pytest.approx([w_max * (1 - (1 - alpha) ** n) for n in (1, 2, 3)])
    off = controller(sensed_task, guide="direct")
    assert off.step(obs(0.0, -math.pi / 2, True)).omega_radps == pytest.approx(w_max)


def _rect_robot(offset_m: float = 0.0):
    """A robot 0.5 m long and 0.3 m wide: its footprint circle has radius hypot(0.25, 0.15)."""
    from apf_mj.control.interface import RobotInfo

    return RobotInfo(0.05, 0.14, math.hypot(0.25, 0.15), offset_m, 0.0, 6.0, 4096, 0.25, 0.15)


@pytest.mark.parametrize(("footprint", "offset_m", "gap"), [
    ("auto", 0.0, 0.30 - 0.15),              # the rectangle: its side is 0.15 m out
    ("rectangle", 0.0, 0.30 - 0.15),
    ("circle", 0.0, 0.30 - math.hypot(0.25, 0.15)),
    ("auto", 0.1, 0.30 - math.hypot(0.25, 0.15)),  # off the axle: the circle
])
def test_the_footprint_outline(footprint, offset_m, gap):
    """A post 0.3 m to the left of the footprint's centre repels by Khatib's law of its gap from
    the outline: the rectangle's side for a robot that turns about its centre, else the
    circle."""
    robot = _rect_robot(offset_m)
    task = make_task(goal=(5.0, 0.0), obstacles=[(offset_m, 0.3, 0.0)], robot=robot)
    kw = dict(guide="direct", influence_m=0.25, escape=False, goal_safe_repulsion=False,
              footprint=footprint, shield_s=0.0)
    fy = controller(task, **kw).step(obs_at(0.0, 0.0, 0.0, 0.0, task)).force_xy[1]
    assert fy == pytest.approx(-P.k_rep * (1 / gap - 1 / 0.25) / gap**2)


def test_the_shield_turns_in_place_rather_than_drive_into_a_post():
    """A post 0.02 m ahead of the footprint: driving on for shield_s would close the gap below
    the shield's clearance, so the command gives way to a turn in place (which keeps the gap of
    a circle round the axle)."""
    task = make_task(goal=(5.0, 0.0), obstacles=[(0.12, 0.0, 0.0)], robot=ROBOT)
    c = controller(task, shield_s=0.2)
    x, y, heading = 0.0, 0.0, 0.0
    c.step(obs_at(0.0, x, y, heading, task))  # takes the map
    assert c._shielded(x, y, heading, 0.1, 0.0) == (0.0, pytest.approx(0.5 * c._w_max))
    assert c._shielded(x, y, heading, 0.1, -0.3) == (0.0, -0.3)
    assert c._shielded(x, y, heading, 0.0, 0.2) == (0.0, 0.2)  # already safe: unchanged
    # driving away from the post is let through
    assert c._shielded(x, y, math.pi, 0.1, 0.0) == (0.1, 0.0)


def test_a_target_behind_keeps_the_turn_going_its_way():
    """The target straight behind, a little to the right: a robot already turning left goes on
    turning left (the heading error is taken the long way round), rather than flipping each
    tick between full left and full right."""
    task = make_task(goal=(-5.0, -0.3), robot=ROBOT)
    c = controller(task, guide="direct", shield_s=0.0)
    assert c.step(obs_at(0.0, 0.0, 0.0, 0.0, task)).omega_radps < 0.0  # from rest: right
    c = controller(task, guide="direct", shield_s=0.0)
    c._w_cmd = 0.5  # turning left
    assert c.step(obs_at(0.0, 0.0, 0.0, 0.0, task)).omega_radps > 0.0


def test_after_a_back_up_the_speed_ramps_up_from_rest():
    """The shield backed up last tick (a negative speed): in free space the next command goes
    forward at once, ramped from rest, rather than carrying the reverse on down the ramp."""
    task = make_task(goal=(5.0, 0.0), robot=ROBOT)
    c = controller(task, guide="direct")
    c._v_cmd = -0.25 * c._v_max  # as a back-up leaves it
    v = c.step(obs_at(0.0, 0.0, 0.0, 0.0, task)).v_mps
    ramp = c._v_max / P.accel_time_s * task.ctrl_dt_s
    assert v == pytest.approx(ramp)
