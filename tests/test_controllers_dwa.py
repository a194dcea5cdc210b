"""Fox et al.'s dynamic window approach (``dwa``): the window within the servos' and the
acceleration limits, admissibility and the objective, moving obstacles, the recoveries and the
stop at the goal.

Driven through its interface with Tasks and Observations built by hand (``helpers``), in closed
loop with a kinematic unicycle, and once through the full simulation.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers import make_robot, make_task, map_obstacles, obs_at, unicycle_run

from apf_mj.control import controllers
from apf_mj.control.controllers import DwaController, DwaParams
from apf_mj.control.controllers.dwa import (
    EVENT_BLOCKED,
    EVENT_GOAL_REACHED,
    EVENT_RECOVERY_ENDED,
    EVENT_STUCK,
)
from apf_mj.control.factory import make_controller
from apf_mj.control.interface import Controller, MapObstacle, Observation, Pose, Scan
from apf_mj.control.registry import controller_kinds, controller_spec
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import ScenarioError, load_scenario, parse_scenario

P = DwaParams()
DT = 0.02
#: paper B's 0.1 m robot (0.203 m/s) and paper A's 1 m castor robot (1.5 m/s), as the loop
#: tells a controller of them
TURTLE = make_robot(wheel_radius_m=0.034, half_track_m=0.0815, footprint_radius_m=0.103,
                    top_wheel_radps=5.97)
CASTOR = make_robot(control_point_offset_m=0.4, wheel_radius_m=0.075, half_track_m=0.5,
                    footprint_radius_m=0.785, footprint_offset_m=0.363, top_wheel_radps=20.0)
#: waffle_pi as the loop tells a controller of it: its footprint circle centred behind the axle
WAFFLE = make_robot(wheel_radius_m=0.033, half_track_m=0.1435, footprint_radius_m=0.188,
                    footprint_offset_m=-0.064, top_wheel_radps=7.915)
ENV4 = [(0.2, 0.0, 0.0), (0.5, 0.2, 0.0), (0.8, 0.1, 0.0), (1.2, 0.0, 0.0)]  # paper B, Table 1
BASE = 'name = "t"\nrobot = "ddmr_xl430"\nduration_s = 10.0\n[goal]\nx_m = 1.5\ny_m = 0.0\n'


def params(**overrides) -> DwaParams:
    return dataclasses.replace(P, **overrides)


def scaled(robot, obstacles) -> list:
    """``obstacles`` (paper B's, for the 0.1 m robot) scaled to ``robot``'s footprint."""
    k = robot.footprint_radius_m / TURTLE.footprint_radius_m
    return [(k * x, k * y, k * r) for x, y, r in obstacles]


def footprint_clearance(run, robot) -> float:
    """The smallest distance from the footprint circle to the obstacles over the run (each
    tick's map, so moving obstacles where they were)."""
    best = math.inf
    for x, y, th, obstacles in zip(run.x, run.y, run.heading, run.obstacles, strict=True):
        cx = x + robot.footprint_offset_m * math.cos(th)
        cy = y + robot.footprint_offset_m * math.sin(th)
        for o in obstacles:
            best = min(best, o.distance_m(cx, cy) - robot.footprint_radius_m)
    return best


def cruise(task, ticks: int = 60):
    """A controller driven straight on from rest at the origin for ``ticks`` ticks, and the
    pose and time it has reached."""
    c = DwaController(P)
    c.reset(task)
    x = y = th = 0.0
    for i in range(ticks):
        cmd = c.step(obs_at(i * DT, x, y, th, task))
        x += cmd.v_mps * math.cos(th) * DT
        y += cmd.v_mps * math.sin(th) * DT
        th += cmd.omega_radps * DT
    return c, (ticks * DT, x, y, th)


# --- free space -------------------------------------------------------------------------------


@pytest.mark.parametrize(("robot", "goal"), [(TURTLE, (1.5, 0.0)), (CASTOR, (20.0, 0.0))])
def test_free_space_straight_line_reaches_the_goal_at_top_speed(robot, goal) -> None:
    task = make_task(goal, robot=robot)
    run = unicycle_run(DwaController(P), task, duration_s=60.0)
    i = run.arrival_index()
    assert math.hypot(run.x[i] - goal[0], run.y[i] - goal[1]) < P.stop_fraction * 0.1
    assert {c.mode for c in run.commands[:i]} == {"drive"}
    assert all(abs(c.omega_radps) < 1e-12 for c in run.commands)
    assert max(c.v_mps for c in run.commands) == pytest.approx(robot.max_speed_mps)
    assert run.names == [EVENT_GOAL_REACHED]


def test_first_commands_climb_the_window_from_rest() -> None:
    # Fox et al.'s window: what the accelerations reach in one period; the target on the left
    task = make_task((0.0, 1.0), robot=TURTLE)
    c = DwaController(P)
    c.reset(task)
    a_v = TURTLE.max_speed_mps / P.accel_time_s
    a_w = TURTLE.max_yaw_rate_radps / P.accel_time_s
    first = c.step(obs_at(0.0, 0.0, 0.0, 0.0, task))
    assert 0.0 <= first.v_mps <= a_v * DT * (1 + 1e-12)
    assert first.omega_radps == pytest.approx(a_w * DT, rel=1e-12)  # the sharpest left turn
    second = c.step(obs_at(DT, 0.0, 0.0, 0.0, task))
    assert second.omega_radps == pytest.approx(2 * a_w * DT, rel=1e-12)
    assert c.velocity == (second.v_mps, second.omega_radps)


# --- the dynamic window: the servos' and the acceleration limits ------------------------------


@pytest.mark.parametrize(
    ("robot", "overrides"),
    [(TURTLE, {}), (TURTLE, {"max_speed_mps": 0.1, "accel_time_s": 1.0, "v_samples": 4}),
     (CASTOR, {}), (TURTLE, {"allow_reverse": True}),
     (TURTLE, {"accel_time_s": 4.0})],  # braking needs beyond the dist term's cap
)
def test_the_window_keeps_the_wheel_and_acceleration_limits(robot, overrides) -> None:
    p = params(**overrides)
    task = make_task((1.5 * robot.footprint_radius_m / 0.103, 0.0),
                     obstacles=scaled(robot, ENV4), robot=robot)
    run = unicycle_run(DwaController(p), task, duration_s=120.0)
    i = run.arrival_index()
    v_max = min(robot.max_speed_mps, p.max_speed_mps or math.inf)
    w_max = robot.max_yaw_rate_radps
    a_v, a_w = v_max / p.accel_time_s, w_max / p.accel_time_s
    wheel = robot.max_speed_mps
    v0 = w0 = 0.0
    at_limit = 0
    for c in run.commands[:i]:  # the stop at the goal is GoalStop's, at once
        assert p.allow_reverse or c.v_mps >= 0.0
        assert abs(c.v_mps) <= v_max * (1 + 1e-12)
        # Eq. 7: each wheel's rim speed v -+ omega h within r w_max
        assert abs(c.v_mps) + abs(c.omega_radps) * robot.half_track_m <= wheel * (1 + 1e-12)
        assert abs(c.v_mps - v0) <= a_v * DT * (1 + 1e-9)
        assert abs(c.omega_radps - w0) <= a_w * DT * (1 + 1e-9)
        at_limit += abs(c.v_mps) + abs(c.omega_radps) * robot.half_track_m > 0.99 * wheel
        v0, w0 = c.v_mps, c.omega_radps
    if p.max_speed_mps is None:
        assert at_limit > 0  # the wheel limit is met, not just kept
    assert footprint_clearance(run, robot) > 0.0


# --- obstacles --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "obstacle",
    [(0.7, 0.0, 0.0), (0.7, 0.0, 0.1), (0.7, 0.01, 0.05),
     MapObstacle(0.7, 0.0, 0.0, shape="box", half_x_m=0.1, half_y_m=0.15, yaw_rad=0.3)],
)
def test_an_obstacle_straight_ahead_is_avoided(obstacle) -> None:
    task = make_task((1.5, 0.0), obstacles=[obstacle], robot=TURTLE)
    run = unicycle_run(DwaController(P), task, duration_s=60.0)
    assert run.commands[-1].mode == "arrived"
    # the margin is kept but for the arcs' sampling between their points
    assert footprint_clearance(run, TURTLE) > 0.5 * P.margin_radii * TURTLE.footprint_radius_m


@pytest.mark.parametrize("robot", [TURTLE, CASTOR])
def test_paper_b_environment_4_at_either_scale(robot) -> None:
    goal = (1.5 * robot.footprint_radius_m / 0.103, 0.0)
    task = make_task(goal, obstacles=scaled(robot, ENV4), robot=robot)
    run = unicycle_run(DwaController(P), task, duration_s=60.0)
    assert run.commands[-1].mode == "arrived"
    assert footprint_clearance(run, robot) > 0.1 * robot.footprint_radius_m


def test_a_moving_obstacles_prediction_changes_the_choice() -> None:
    task = make_task((3.0, 0.0), robot=TURTLE)
    _, (t, x, y, th) = cruise(task)
    free = cruise(task)[0].step(obs_at(t, x, y, th, task))
    assert (free.v_mps, free.omega_radps) == pytest.approx((TURTLE.max_speed_mps, 0.0))
    # off the path where it is now: as good as no obstacle ...
    still = map_obstacles([(x + 0.6, -0.25, 0.03, 0.0, 0.0)])
    cmd = cruise(task)[0].step(obs_at(t, x, y, th, task, obstacles=still))
    assert (cmd.v_mps, cmd.omega_radps, cmd.mode) == (free.v_mps, free.omega_radps, "drive")
    # ... but walking onto it: the straight arc would meet it, so the choice changes
    walking = map_obstacles([(x + 0.6, -0.25, 0.03, 0.0, 0.1)])
    cmd = cruise(task)[0].step(obs_at(t, x, y, th, task, obstacles=walking))
    assert cmd.mode == "drive"
    assert cmd.v_mps < free.v_mps and cmd.omega_radps > 0.0


def test_a_crossing_obstacle_is_let_pass() -> None:
    def crossing(t: float) -> list:  # crosses the path 0.8 m ahead at 0.15 m/s
        return [(0.8, -0.6 + 0.15 * t, 0.05, 0.0, 0.15)]

    task = make_task((1.5, 0.0), robot=TURTLE, obstacles=crossing(0.0))
    run = unicycle_run(DwaController(P), task, duration_s=60.0, obstacles_at=crossing)
    assert run.commands[-1].mode == "arrived"
    assert footprint_clearance(run, TURTLE) > 0.0


def test_the_observations_obstacles_are_the_map() -> None:
    # a task without obstacles, an obstacle in the observation (a sensed map): it acts
    task = make_task((3.0, 0.0), robot=TURTLE)
    _, (t, x, y, th) = cruise(task)
    free = cruise(task)[0].step(obs_at(t, x, y, th, task))
    c = cruise(task)[0]
    seen = c.step(obs_at(t, x, y, th, task, obstacles=[(x + 0.35, 0.0, 0.02)]))
    assert (seen.v_mps, seen.omega_radps) != (free.v_mps, free.omega_radps)


@pytest.mark.parametrize("map_", ["known", "sensed"])
def test_a_sensed_map_is_the_last_scans_points(map_: str) -> None:
    task = make_task((3.0, 0.0), robot=TURTLE)._replace(map=map_)
    _, (t, x, y, th) = cruise(task)
    free = cruise(task)[0].step(obs_at(t, x, y, th, task))
    angles = np.linspace(-0.4, 0.4, 41)  # a wall 0.3 m ahead, then a scan that sees nothing
    wall = Scan(t, angles, 0.3 / np.cos(angles))
    empty = Scan(t + 2 * DT, angles, np.full_like(angles, np.inf))
    c = cruise(task)[0]
    cmds = [c.step(Observation(t + k * DT, Pose(x, y, th), (0, 0), 0.0, task.route[0], (), scan))
            for k, scan in enumerate((wall, None, empty))]
    v = [cmd.v_mps for cmd in cmds]
    if map_ == "known":  # the scans are ignored: top speed straight on, as without them
        assert [(cmd.v_mps, cmd.omega_radps) for cmd in cmds] == [(free.v_mps, 0.0)] * 3
    else:  # the wall acts, and stays until the next scan, which clears it
        assert v[0] < free.v_mps and v[1] < v[0] and v[2] > v[1]


# --- recoveries -------------------------------------------------------------------------------


def test_no_admissible_velocity_brakes_and_turns_only_where_admissible() -> None:
    task = make_task((0.0, 1.0), robot=TURTLE)  # the goal on the left
    c = DwaController(P)
    c.reset(task)
    rushing = map_obstacles([(0.4, 0.0, 0.05, -1.0, 0.0)])  # through the robot within 1 s
    cmds = [c.step(obs_at(i * DT, 0.0, 0.0, 0.0, task, obstacles=rushing)) for i in range(3)]
    assert [cmd.mode for cmd in cmds] == ["recover"] * 3 and c.mode == "recover"
    assert [cmd.events for cmd in cmds] == [(EVENT_BLOCKED,), (), ()]
    # no turn keeps clear of it either: the robot stays stopped
    assert [(cmd.v_mps, cmd.omega_radps) for cmd in cmds] == [(0.0, 0.0)] * 3
    cmd = c.step(obs_at(3 * DT, 0.0, 0.0, 0.0, task, obstacles=()))
    assert cmd.mode == "drive" and cmd.events == (EVENT_RECOVERY_ENDED,)


def test_recovery_brakes_within_the_acceleration_limit() -> None:
    task = make_task((3.0, 0.0), robot=TURTLE)
    c, (t, x, y, th) = cruise(task)
    v0 = c.velocity[0]
    wall = (MapObstacle(x + 0.2, 0.0, 0.0, shape="box", half_x_m=0.01, half_y_m=1.0),)
    a_v = TURTLE.max_speed_mps / P.accel_time_s
    for k in range(1, 4):
        cmd = c.step(obs_at(t, x, y, th, task, obstacles=wall))
        assert cmd.mode == "recover" and cmd.events == ((EVENT_BLOCKED,) if k == 1 else ())
        assert cmd.v_mps == pytest.approx(v0 - k * a_v * DT) and cmd.omega_radps == 0.0


def test_stuck_at_rest_turns_in_place_towards_the_goal_side() -> None:
    # a wall just beyond the margin across the way to the goal: Fox et al.'s heading term
    # keeps the robot facing it, no arc towards it is admissible, the robot stays at rest
    r_eff = TURTLE.footprint_radius_m * (1.0 + P.margin_radii)
    wall = [MapObstacle(r_eff + 0.023, 0.0, 0.0, shape="box", half_x_m=0.02, half_y_m=1.0)]
    task = make_task((1.5, 0.0), obstacles=wall, robot=TURTLE)
    c = DwaController(P)
    c.reset(task)
    ticks = round(P.stall_time_s / DT)
    cmds = [c.step(obs_at(i * DT, 0.0, 0.0, 0.0, task)) for i in range(ticks + 60)]
    stuck = [cmd.events for cmd in cmds].index((EVENT_STUCK,))
    assert stuck == ticks - 1  # after stall_time_s at rest
    assert all(cmd.mode == "drive" and abs(cmd.v_mps) < 0.05 * TURTLE.max_speed_mps
               for cmd in cmds[:stuck])
    a_w = TURTLE.max_yaw_rate_radps / P.accel_time_s
    turning = [cmd.omega_radps for cmd in cmds[stuck:]]
    assert {cmd.mode for cmd in cmds[stuck:]} == {"recover"}
    # dead ahead the target's side is the left
    assert turning[:3] == pytest.approx([a_w * DT * k for k in (1, 2, 3)])
    assert turning[-1] == pytest.approx(TURTLE.max_yaw_rate_radps)
    # in closed loop it turns until driving on comes no closer to the wall, then drives on
    run = unicycle_run(DwaController(P), task, duration_s=40.0)
    assert run.names[:2] == [EVENT_STUCK, EVENT_RECOVERY_ENDED]
    assert run.commands[-1].mode == "arrived"
    assert footprint_clearance(run, TURTLE) > 0.0


def stuck_facing_a_wall(gap_m: float, behind_m: float | None = None, ticks: int = 60):
    """WAFFLE held at the origin facing a wall across the way to the goal, ``gap_m`` beyond the
    margin (the inflated footprint's clearance), and a wall ``behind_m`` behind the inflated
    footprint if given: the recovery's commands after the event ``"stuck at rest"``."""
    r_eff = WAFFLE.footprint_radius_m * (1.0 + P.margin_radii)
    off = WAFFLE.footprint_offset_m
    walls = [MapObstacle(off + r_eff + gap_m + 0.02, 0.0, 0.0, shape="box", half_x_m=0.02,
                         half_y_m=1.0)]
    if behind_m is not None:
        walls.append(MapObstacle(off - r_eff - behind_m - 0.02, 0.0, 0.0, shape="box",
                                 half_x_m=0.02, half_y_m=1.0))
    task = make_task((1.5, 0.0), obstacles=walls, robot=WAFFLE)
    c = DwaController(P)
    c.reset(task)
    cmds = [c.step(obs_at(i * DT, 0.0, 0.0, 0.0, task))
            for i in range(round(P.stall_time_s / DT) + ticks)]
    stuck = [cmd.events for cmd in cmds].index((EVENT_STUCK,))
    assert all(cmd.mode == "drive" for cmd in cmds[:stuck])
    return task, cmds[stuck:]


def test_stuck_a_turn_that_swings_the_footprint_closer_but_keeps_the_margin_is_taken() -> None:
    # turning in place swings a footprint centred behind the axle towards a wall ahead: its
    # clearance drops by lever (1 - cos angle) over the swept angle (the centre moves on a
    # circle of radius lever round the axle). A turn is taken where that, and the braking need
    # omega^2 lever / (2 omegadot_b), stays within the gap beyond the margin
    gap = 0.01
    _, cmds = stuck_facing_a_wall(gap)
    lever = -WAFFLE.footprint_offset_m
    a_w = WAFFLE.max_yaw_rate_radps / P.accel_time_s
    dw = a_w * DT

    def keeps(w: float) -> bool:
        return lever * (1 - math.cos(w * P.horizon_s)) + w * w * lever / (2 * a_w) < gap

    k_max = max(k for k in range(1, 20) if keeps(k * dw))
    assert 1 < k_max < 10 and not keeps((k_max + 1) * dw)
    turning = [cmd.omega_radps for cmd in cmds]
    assert all(cmd.v_mps == 0.0 and cmd.mode == "recover" for cmd in cmds)
    # towards the target's side (dead ahead: the left), up to the fastest turn that keeps it
    assert turning[:k_max] == pytest.approx([dw * k for k in range(1, k_max + 1)])
    assert max(turning) == pytest.approx(k_max * dw) and min(turning) > 0.0


def test_stuck_where_no_turn_keeps_the_margin_the_robot_backs_up_then_turns() -> None:
    task, cmds = stuck_facing_a_wall(0.0002, ticks=200)
    a_v = WAFFLE.max_speed_mps / P.accel_time_s
    assert cmds[0].v_mps == pytest.approx(-a_v * DT) and cmds[0].omega_radps == 0.0
    # held where it is, no turn ever keeps the margin: it backs up, faster by v_dot_b dt each
    # tick while it could brake within the clearance, its swing radius (|footprint_offset_m| +
    # the inflated radius), brakes, then ends the recovery
    v = [cmd.v_mps for cmd in cmds]
    stop = v.index(0.0)
    brake = next(i for i in range(1, stop) if v[i] > v[i - 1])
    assert v[:10] == pytest.approx([-a_v * DT * k for k in range(1, 11)])
    assert all(0.0 <= v[i - 1] - v[i] <= a_v * DT * (1 + 1e-9) for i in range(1, brake))
    assert v[brake:stop] == pytest.approx([v[brake - 1] + a_v * DT * k
                                           for k in range(1, stop - brake + 1)])
    r_eff = WAFFLE.footprint_radius_m * (1.0 + P.margin_radii)
    assert all(v[i] ** 2 <= 2 * a_v * (0.0002 - v[i] * P.horizon_s / P.arc_points)
               for i in range(brake))
    swing = -WAFFLE.footprint_offset_m + r_eff
    assert swing <= -sum(v[:brake]) * DT < swing - v[brake - 1] * DT
    assert all(cmd.omega_radps == 0.0 and cmd.mode == "recover" for cmd in cmds[:stop])
    assert cmds[stop + 1].events == (EVENT_RECOVERY_ENDED,)
    # in closed loop it backs up until a turn at the top yaw rate keeps the margin, turns in
    # place and drives round the wall, never within the footprint
    run = unicycle_run(DwaController(P), task, start=(0.0, 0.0, 0.0), duration_s=40.0)
    assert run.commands[-1].mode == "arrived"
    backs = [c for c in run.commands if c.v_mps < 0.0]
    assert backs and all(c.mode == "recover" and c.omega_radps == 0.0 for c in backs)
    assert footprint_clearance(run, WAFFLE) > 0.0


def test_stuck_no_back_up_into_an_obstacle_behind() -> None:
    _, cmds = stuck_facing_a_wall(0.0002, behind_m=0.0002)
    assert (cmds[0].v_mps, cmds[0].omega_radps) == (0.0, 0.0)  # neither turns nor backs up
    assert cmds[1].events == (EVENT_RECOVERY_ENDED,)


# --- the stop at the goal ---------------------------------------------------------------------


def test_stops_at_the_goal_only_and_stays_stopped() -> None:
    task = make_task((2.0, 0.0), waypoints=[(1.0, 0.0, 0.1)], robot=TURTLE)
    c = DwaController(P)
    c.reset(task)
    cmd = c.step(obs_at(0.0, 1.0, 0.0, 0.0, task, target_index=0))  # on the waypoint
    assert cmd.mode == "drive" and not cmd.done
    cmd = c.step(obs_at(DT, 1.96, 0.0, 0.0, task, target_index=1))  # within the stop radius
    assert (cmd.v_mps, cmd.omega_radps, cmd.mode, cmd.done) == (0.0, 0.0, "arrived", True)
    assert cmd.events == (EVENT_GOAL_REACHED,) and cmd.force_xy is None
    for i in range(2, 5):  # stays stopped, announced once, even pushed off the goal
        cmd = c.step(obs_at(i * DT, 1.9, 0.0, 0.0, task, target_index=1))
        assert (cmd.mode, cmd.done, cmd.events) == ("arrived", True, ())
    assert c.mode == "arrived" and c.velocity == (0.0, 0.0)
    c.reset(task)  # a new run forgets the arrival
    assert c.mode == "drive"
    assert c.step(obs_at(0.0, 1.9, 0.0, 0.0, task, target_index=1)).mode == "drive"


def test_route_reaches_waypoints_in_order_without_stopping() -> None:
    points_ = [(0.5, 0.5, 0.1), (1.0, -0.5, 0.15), (1.5, 0.5, 0.1)]
    task = make_task((1.5, 0.0), waypoints=points_, robot=TURTLE)
    run = unicycle_run(DwaController(P), task, after_arrival_ticks=10, duration_s=60.0)
    assert run.names == ["waypoint 0 reached", "waypoint 1 reached", "waypoint 2 reached",
                         EVENT_GOAL_REACHED]
    for t, name, _, _ in run.events[:3]:
        assert run.commands[int(round(t / DT))].v_mps > 0.0, name  # passes, does not stop


# --- parameters, registration -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "name"),
    [({"horizon_s": 0.0}, "horizon_s"), ({"accel_time_s": -1.0}, "accel_time_s"),
     ({"alpha_heading": -1.0}, "alpha_heading"), ({"beta_dist": math.nan}, "beta_dist"),
     ({"gamma_velocity": math.inf}, "gamma_velocity"), ({"v_samples": 0}, "v_samples"),
     ({"omega_samples": 2.5}, "omega_samples"), ({"arc_points": 0}, "arc_points"),
     ({"margin_radii": -0.1}, "margin_radii"), ({"dist_cap_radii": 0.0}, "dist_cap_radii"),
     ({"stall_time_s": 0.0}, "stall_time_s"), ({"max_speed_mps": 0.0}, "max_speed_mps"),
     ({"max_yaw_rate_radps": math.nan}, "max_yaw_rate_radps"),
     ({"stop_fraction": 0.0}, "stop_fraction"), ({"sensed_spacing_m": -1.0}, "sensed_spacing_m")],
)
def test_invalid_params_are_rejected(overrides, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        DwaController(params(**overrides))


def test_all_weights_zero_is_rejected() -> None:
    with pytest.raises(ValueError, match="alpha_heading, beta_dist, gamma_velocity"):
        params(alpha_heading=0.0, beta_dist=0.0, gamma_velocity=0.0)


@pytest.mark.parametrize(
    ("body", "message"),
    [("horizon_s = -1", "controller.horizon_s: expected a finite number > 0 and <= 60, got -1"),
     ("v_samples = 0", "controller.v_samples: expected an integer >= 1 and <= 101, got 0"),
     ("arc_points = 2.5", "controller.arc_points: expected an integer"),
     ("allow_reverse = 1", "controller.allow_reverse: expected true or false, got 1"),
     ("margin_radii = -0.5", "controller.margin_radii: expected a finite number >= 0"),
     ("alpha_heading = 0\nbeta_dist = 0\ngamma_velocity = 0",
      "ValueError: alpha_heading, beta_dist, gamma_velocity: expected one of them > 0"),
     ("k_rep = 1", "got 'k_rep', a key of kind 'apf_force'")],
)
def test_bad_keys_in_a_scenario_are_one_line_errors(body: str, message: str) -> None:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(BASE + f'[controller]\nkind = "dwa"\n{body}\n', "f.toml")
    text = str(info.value)
    assert text.startswith("f.toml: controller") and message in text and "\n" not in text


def test_built_from_its_params_and_registered() -> None:
    assert DwaController.Params is DwaParams
    assert isinstance(DwaController(), Controller)
    assert DwaController().params == DwaParams()
    assert controllers.BUILTIN["dwa"] is DwaController
    assert "dwa" in controller_kinds()
    spec = controller_spec("dwa")
    assert spec.params is DwaParams
    built = spec.build(params(horizon_s=1.0))
    assert isinstance(built, DwaController) and built.params.horizon_s == 1.0
    scenario = parse_scenario(BASE + '[controller]\nkind = "dwa"\nmax_speed_mps = 0.1\n', "f")
    law = make_controller(scenario)
    assert isinstance(law, DwaController) and law.params == params(max_speed_mps=0.1)


def test_module_exports() -> None:
    from apf_mj.control.controllers import dwa

    for name in dwa.__all__:
        assert hasattr(dwa, name)
    assert "DwaController" in controllers.__all__ and "DwaParams" in controllers.__all__


# --- in the full simulation -------------------------------------------------------------------


@pytest.mark.parametrize("sensed", [False, True])
def test_paper_b_environment_4_in_the_simulation(sensed: bool) -> None:
    extra = ["controller.map=sensed", "sensors.lidar.enabled=true"] if sensed else []
    scenario = load_scenario("scenarios/paper_b_env4.toml", extra, controller="dwa")
    summary = run_scenario(scenario).summary
    assert summary["reached"] and summary["collisions"] == 0 and summary["failure"] is None
    assert summary["min_clearance_m"] > 0.02
    assert summary["controller"] == "dwa"


def test_waffle_pi_reaches_paper_b_environment_1() -> None:
    # its footprint circle is centred 0.064 m behind the axle: facing the post, no turn in
    # place keeps the margin, so the stuck recovery backs up before it turns
    scenario = load_scenario("scenarios/paper_b_env1.toml", ["robot=waffle_pi"], controller="dwa")
    result = run_scenario(scenario)
    summary = result.summary
    assert summary["reached"] and summary["collisions"] == 0 and summary["failure"] is None
    assert summary["min_footprint_clearance_m"] > 0.0
    assert min(result.trace["v_cmd_mps"]) < 0.0  # it backed up
