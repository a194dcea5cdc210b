"""Paper B's controller (``apf_force``): the steering law, stall detection and vortex escape.

Driven through its interface (``reset(task)``, ``step(obs) -> Command``) with Tasks and
Observations built by hand (``helpers``), in closed loop with a kinematic unicycle integrated
in the test, and once through the full simulation with paper B's robot.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from helpers import make_task, map_obstacles, obs_at, unicycle_run

from apf_mj.control import controllers
from apf_mj.control.controllers import ApfForceController, ApfForceParams
from apf_mj.control.controllers.apf_force import PAPER_B_DEFAULTS, STALL_EXPECTED_FRACTION
from apf_mj.control.factory import make_controller
from apf_mj.control.interface import Command, Controller
from apf_mj.control.registry import controller_spec
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario

#: ApfForceParams defaults (k_rep 0.05: with 0.02 the centre passes 0.104-0.109 m from the
#: obstacle points of environments 1-4; with 0.05 it keeps more than 0.12 m), with paper B's
#: numbers set (what the keys left unset are on its robot; the tests' robot is a stand-in).
P = dataclasses.replace(ApfForceParams(), **{k: v for k, (v, _) in PAPER_B_DEFAULTS.items()})
DT = 0.02
GOAL = (1.5, 0.0)
TOLERANCE_M = 0.1
STOP_RADIUS_M = P.stop_fraction * TOLERANCE_M

#: The events' texts, as summary.json and the MCAP log carry them.
EVENT_STALL_DETECTED = "stall detected"
EVENT_ESCAPE_ENGAGED = "escape engaged"
EVENT_ESCAPE_ENDED = "escape ended"
EVENT_GOAL_REACHED = "goal reached"

ENVIRONMENTS = {  # paper B, Table 1
    "env1": [(0.5, 0.0)],
    "env2": [(0.4, 0.0), (1.0, 0.0)],
    "env3": [(0.2, 0.0), (0.6, 0.0), (1.0, 0.0)],
    "env4": [(0.2, 0.0), (0.5, 0.2), (0.8, 0.1), (1.2, 0.0)],
}


def params(**overrides) -> ApfForceParams:
    return dataclasses.replace(P, **overrides)


def points(xy, r: float = 0.0) -> list[tuple[float, float, float]]:
    return [(x, y, r) for x, y in xy]


def controller(task, p: ApfForceParams = P) -> ApfForceController:
    c = ApfForceController(p)
    c.reset(task)
    return c


def clearance(run, obstacles) -> float:
    obs = np.asarray(obstacles, dtype=float)
    d = np.hypot(run.x[:, None] - obs[None, :, 0], run.y[:, None] - obs[None, :, 1])
    return float(d.min())


def assert_event_grammar(names: list[str]) -> None:
    """stall detected, escape engaged, then escape ended or goal reached; goal reached last."""
    assert names.count(EVENT_GOAL_REACHED) == 1
    assert names[-1] == EVENT_GOAL_REACHED
    state = "drive"
    for name in names:
        if name == EVENT_STALL_DETECTED:
            assert state == "drive"
            state = "stalled"
        elif name == EVENT_ESCAPE_ENGAGED:
            assert state == "stalled"
            state = "escape"
        elif name == EVENT_ESCAPE_ENDED:
            assert state == "escape"
            state = "drive"
        else:
            assert name == EVENT_GOAL_REACHED
            assert state in ("drive", "escape")
            state = "arrived"


# --- the steering law in closed form ----------------------------------------------------------


def test_steering_law_closed_form() -> None:
    task = make_task(GOAL)
    c = controller(task)
    # goal 0.5 m ahead: v = speed_gain * k_att * 0.5 = 0.05, no turn
    cmd = c.step(obs_at(0.0, 1.0, 0.0, 0.0, task))
    assert isinstance(cmd, Command)
    assert cmd.v_mps == pytest.approx(0.05, rel=1e-12)
    assert cmd.omega_radps == 0.0
    assert cmd.left_radps is None and cmd.right_radps is None
    assert cmd.force_xy == pytest.approx((0.5, 0.0))
    assert cmd.mode == "drive" and cmd.events == () and not cmd.done
    # far goal: speed saturates at max_speed_mps; heading error 30 deg
    task = make_task((10.0, 0.0))
    c = controller(task)
    e = math.radians(30.0)
    cmd = c.step(obs_at(0.0, 0.0, 0.0, -e, task))
    assert cmd.v_mps == pytest.approx(0.1 * math.cos(e), rel=1e-12)
    assert cmd.omega_radps == pytest.approx(2.0 * e, rel=1e-12)
    # 60 deg error: the yaw rate is clipped, either way
    assert c.step(obs_at(0.02, 0.0, 0.0, math.radians(60.0), task)).omega_radps == -1.5
    assert c.step(obs_at(0.04, 0.0, 0.0, math.radians(-60.0), task)).omega_radps == 1.5
    # the heading error is wrapped: a heading of 2 pi - 0.1 is 0.1 right of the goal
    cmd = c.step(obs_at(0.06, 0.0, 0.0, 2 * math.pi - 0.1, task))
    assert cmd.omega_radps == pytest.approx(0.2, rel=1e-9)


def test_force_is_attraction_plus_repulsion() -> None:
    from apf_mj.control.fields import attractive_force, repulsive_force

    obstacles = [(0.5, 0.0, 0.0), (0.9, 0.25, 0.08)]
    task = make_task(GOAL, obstacles=obstacles)
    c = controller(task)
    centres, radii = [o[:2] for o in obstacles], [o[2] for o in obstacles]
    for x, y, th in [(0.35, 0.05, 0.0), (0.7, 0.1, 1.0), (0.2, -0.1, -0.5)]:
        cmd = c.step(obs_at(0.0, x, y, th, task))
        ax, ay = attractive_force(x, y, *GOAL, P.k_att)
        rx, ry = repulsive_force(x, y, centres, radii, P.k_rep, P.safe_distance_m, GOAL)
        assert cmd.force_xy == pytest.approx((ax + rx, ay + ry), rel=1e-12, abs=1e-15)
        fx, fy = cmd.force_xy
        err = math.remainder(math.atan2(fy, fx) - th, 2 * math.pi)
        speed = min(P.max_speed_mps, P.speed_gain_mps * math.hypot(fx, fy))
        assert cmd.v_mps == pytest.approx(max(0.0, speed * math.cos(err)), rel=1e-9, abs=1e-15)
        assert cmd.omega_radps == pytest.approx(
            max(-P.max_yaw_rate_radps, min(P.max_yaw_rate_radps, P.heading_gain_per_s * err)),
            rel=1e-9, abs=1e-15)


def test_speed_decreases_as_the_goal_nears() -> None:
    task = make_task(GOAL)
    c = controller(task)
    speeds = [c.step(obs_at(0.0, x, 0.0, 0.0, task)).v_mps for x in np.linspace(0.0, 1.44, 30)]
    assert np.all(np.diff(speeds) <= 0.0)
    assert speeds[-1] == pytest.approx(0.1 * 0.06, rel=1e-9)  # proportional near the goal
    # and along a free-space run, once aligned with the goal
    run = unicycle_run(ApfForceController(P), task)
    v = np.array([cmd.v_mps for cmd in run.commands[: run.arrival_index()]])
    assert np.all(np.diff(v) <= 1e-12)
    assert v[0] == pytest.approx(0.1) and v[-1] < 0.006


def test_turns_in_place_when_the_goal_is_behind() -> None:
    task = make_task((-1.0, 0.0))
    c = controller(task)
    cmd = c.step(obs_at(0.0, 0.0, 0.0, 0.0, task))
    assert cmd.v_mps == 0.0
    assert cmd.omega_radps == 1.5  # error pi wraps to +pi: turn left
    cmd = c.step(obs_at(0.02, 0.0, 0.0, -0.1, task))  # goal just right of straight back
    assert cmd.v_mps == 0.0 and cmd.omega_radps == -1.5
    run = unicycle_run(ApfForceController(P), task, duration_s=60.0)
    # the robot does not move until the heading error is below 90 degrees
    moving = np.flatnonzero([cmd.v_mps > 0.0 for cmd in run.commands])
    first = moving[0]
    assert run.x[first] == 0.0 and run.y[first] == 0.0
    assert run.heading[first] > math.pi / 2
    assert run.heading[first] - run.heading[first - 1] == pytest.approx(1.5 * DT)
    assert run.commands[-1].mode == "arrived"


def test_a_vanishing_field_holds_the_heading() -> None:
    # on a waypoint (no stop there) without obstacles the field is exactly zero
    task = make_task((2.0, 0.0), waypoints=[(0.0, 0.0, 0.1)])
    c = controller(task)
    cmd = c.step(obs_at(0.0, 0.0, 0.0, 1.0, task))
    assert cmd.force_xy == (0.0, 0.0) and cmd.mode == "drive"
    assert (cmd.v_mps, cmd.omega_radps) == (0.0, 0.0)


# --- free space and arrival -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "goal"),
    [((0.0, 0.0, 0.0), GOAL), ((0.0, 0.0, 2.5), (1.0, -1.0)), ((-0.5, 0.3, -1.0), (0.4, 0.9))],
)
def test_free_space_reaches_goal_and_stays_stopped(start, goal) -> None:
    task = make_task(goal, TOLERANCE_M)
    c = ApfForceController(P)
    run = unicycle_run(c, task, start=start, after_arrival_ticks=100)
    i = run.arrival_index()
    d = np.hypot(run.x[i:] - goal[0], run.y[i:] - goal[1])
    assert np.all(d < STOP_RADIUS_M)
    assert math.hypot(run.x[i - 1] - goal[0], run.y[i - 1] - goal[1]) >= STOP_RADIUS_M
    for cmd in run.commands[i:]:
        assert cmd.mode == "arrived" and cmd.v_mps == 0.0 and cmd.omega_radps == 0.0
        assert cmd.done
    assert not any(cmd.done for cmd in run.commands[:i])
    assert run.names == [EVENT_GOAL_REACHED]  # no false stall near the goal
    assert c.mode == "arrived"
    # latched: even a pose far away keeps the robot stopped, with no new event
    cmd = c.step(obs_at(200.0, -5.0, 5.0, 0.0, task))
    assert cmd.mode == "arrived" and (cmd.v_mps, cmd.omega_radps, cmd.events) == (0.0, 0.0, ())
    assert cmd.done
    assert cmd.force_xy == pytest.approx((P.k_att * (goal[0] + 5.0), P.k_att * (goal[1] - 5.0)))


def test_stop_radius_is_stop_fraction_of_the_goal_tolerance() -> None:
    for fraction, tolerance in ((0.5, 0.1), (0.25, 0.4), (1.0, 0.2)):
        task = make_task(GOAL, tolerance)
        c = controller(task, params(stop_fraction=fraction))
        radius = fraction * tolerance
        cmd = c.step(obs_at(0.0, GOAL[0] - 1.01 * radius, 0.0, 0.0, task))
        assert cmd.mode == "drive" and cmd.events == ()
        cmd = c.step(obs_at(0.02, GOAL[0] - 0.99 * radius, 0.0, 0.0, task))
        assert cmd.mode == "arrived" and cmd.events == (EVENT_GOAL_REACHED,) and cmd.done


def test_reset_forgets_the_arrival() -> None:
    task = make_task(GOAL)
    c = controller(task)
    assert c.step(obs_at(0.0, 1.49, 0.0, 0.0, task)).events == (EVENT_GOAL_REACHED,)
    assert c.step(obs_at(0.02, 0.0, 0.0, 0.0, task)).mode == "arrived"
    c.reset(task)
    assert c.mode == "drive"
    cmd = c.step(obs_at(0.0, 0.0, 0.0, 0.0, task))
    assert cmd.mode == "drive" and cmd.v_mps == pytest.approx(0.1) and not cmd.done
    # a new task replaces the old one: its goal, map and stop radius
    other = make_task((0.0, 1.0), tolerance=0.4, obstacles=[(0.0, 0.15, 0.0)])
    c.reset(other)
    cmd = c.step(obs_at(0.0, 0.0, 0.0, math.pi / 2, other))
    assert cmd.force_xy[1] < 1.0  # the obstacle ahead pushes back
    assert c.step(obs_at(0.02, 0.0, 0.85, math.pi / 2, other)).events == (EVENT_GOAL_REACHED,)


# --- local minima and escape ------------------------------------------------------------------


def _trap_equilibrium_distance(k_att: float, k_rep: float, r: float) -> float:
    """D with k_rep (1/D - 1/r) / D^2 = k_att (1 + D): obstacle at 0.5, goal 1.5, on the axis."""
    lo, hi = 1e-3, r
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if k_rep * (1 / mid - 1 / r) / mid**2 > k_att * (1.0 + mid):
            lo = mid
        else:
            hi = mid
    return lo


@pytest.mark.parametrize(("ctrl_dt_s", "window_ticks"), [(0.02, 200), (0.05, 80), (0.03, 134)])
def test_stall_needs_a_full_window(ctrl_dt_s: float, window_ticks: int) -> None:
    # a robot that never moves, far from the goal: the stall is declared exactly one window in
    # (the window counted in ticks of the task's control period)
    task = make_task((10.0, 0.0), ctrl_dt_s=ctrl_dt_s)
    c = controller(task)
    for i in range(window_ticks):
        cmd = c.step(obs_at(i * ctrl_dt_s, 0.0, 0.0, 0.0, task))
        assert cmd.events == () and cmd.mode == "drive"
    cmd = c.step(obs_at(window_ticks * ctrl_dt_s, 0.0, 0.0, 0.0, task))
    assert cmd.events == (EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED)
    assert cmd.mode == "escape" and c.mode == "escape"


def _progress_window(c, task, goal_distance_m: float, progress_m: float, ticks: int = 200):
    """Step ``c`` along the x axis towards the goal so that the goal distance falls by
    ``progress_m`` over the window and ends at ``goal_distance_m``; the last command."""
    gx = task.goal.x_m
    for i in range(ticks + 1):
        dg = goal_distance_m + progress_m * (ticks - i) / ticks
        cmd = c.step(obs_at(i * task.ctrl_dt_s, gx - dg, 0.0, 0.0, task))
        if i < ticks:
            assert cmd.events == ()
    return cmd


@pytest.mark.parametrize("goal_distance_m", [5.0, 1.0, 0.4, 0.1, 0.06])
def test_stall_threshold_is_relaxed_near_the_goal(goal_distance_m: float) -> None:
    """The progress that counts as a stall over a window: stall_progress_m far from the goal,
    STALL_EXPECTED_FRACTION of what the attraction alone would make near it."""
    v_att = min(P.max_speed_mps, P.speed_gain_mps * P.k_att * goal_distance_m)
    threshold = min(P.stall_progress_m, STALL_EXPECTED_FRACTION * P.stall_window_s * v_att)
    # the two meet where STALL_EXPECTED_FRACTION * window * speed_gain * k_att * D_g = 0.03 m
    near = P.stall_progress_m / (STALL_EXPECTED_FRACTION * P.stall_window_s * P.speed_gain_mps
                                 * P.k_att)
    assert near == pytest.approx(0.15)
    if goal_distance_m > near:
        assert threshold == P.stall_progress_m
    else:
        assert threshold < P.stall_progress_m
    task = make_task((10.0, 0.0))
    for progress, stalls in ((0.95 * threshold, True), (1.05 * threshold, False)):
        c = controller(task)
        cmd = _progress_window(c, task, goal_distance_m, progress)
        if stalls:
            assert cmd.events == (EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED), progress
        else:
            assert cmd.events == () and cmd.mode == "drive", progress


def test_symmetric_trap_is_escaped_deterministically() -> None:
    task = make_task(GOAL, obstacles=points(ENVIRONMENTS["env1"]))
    run = unicycle_run(ApfForceController(P), task)
    assert run.names == [
        EVENT_STALL_DETECTED,
        EVENT_ESCAPE_ENGAGED,
        EVENT_ESCAPE_ENDED,
        EVENT_GOAL_REACHED,
    ]
    # pure APF really was stuck at the saddle of U in front of the obstacle, on the axis
    t_stall, _, x_stall, y_stall = run.events[0]
    d_eq = _trap_equilibrium_distance(P.k_att, P.k_rep, P.safe_distance_m)
    assert x_stall == pytest.approx(0.5 - d_eq, abs=1e-3)
    assert abs(y_stall) < 1e-12
    assert t_stall >= P.stall_window_s
    # the escape goes round the left side and the goal is reached
    i = run.arrival_index()
    assert math.hypot(run.x[i] - GOAL[0], run.y[i] - GOAL[1]) < 0.05
    abreast = np.argmin(np.abs(run.x - 0.5))
    assert run.y[abreast] > 0.1
    assert clearance(run, ENVIRONMENTS["env1"]) > 0.1
    # deterministic: the same run again, with a fresh controller and with that one reset
    c = ApfForceController(P)
    for _ in range(2):
        again = unicycle_run(c, task)  # resets c with the task first
        assert again.names == run.names
        assert np.allclose(again.x, run.x, rtol=0.0, atol=1e-12)
        assert np.allclose(again.y, run.y, rtol=0.0, atol=1e-12)


def test_escape_ends_on_progress_with_the_goal_distance_dropped() -> None:
    task = make_task(GOAL, obstacles=points(ENVIRONMENTS["env1"]))
    run = unicycle_run(ApfForceController(P), task)
    (t0, _, x0, y0), (t1, _, x1, y1) = run.events[0], run.events[2]
    d0 = math.hypot(GOAL[0] - x0, GOAL[1] - y0)
    d1 = math.hypot(GOAL[0] - x1, GOAL[1] - y1)
    assert d1 <= d0 - P.escape_progress_m
    # and not much later than needed: one tick earlier the drop was still short
    j = int(round(t1 / DT)) - 1
    assert math.hypot(GOAL[0] - run.x[j], GOAL[1] - run.y[j]) > d0 - P.escape_progress_m
    assert all(cmd.mode == "escape" for cmd in run.commands[int(round(t0 / DT)) : j + 1])
    assert run.commands[j + 1].mode == "drive"


def test_escape_adds_the_vortex_to_the_repulsion() -> None:
    from apf_mj.control.fields import repulsive_force, vortex_force

    task = make_task((10.0, 0.0), obstacles=[(0.15, 0.02, 0.0)])
    c = controller(task)
    for i in range(200):
        assert c.step(obs_at(i * DT, 0.0, 0.0, 0.0, task)).mode == "drive"
    cmd = c.step(obs_at(200 * DT, 0.0, 0.0, 0.0, task))
    assert cmd.mode == "escape"
    rx, ry = repulsive_force(0.0, 0.0, [(0.15, 0.02)], [0.0], P.k_rep, P.safe_distance_m,
                             (10.0, 0.0))
    vx, vy = vortex_force(0.0, 0.0, [(0.15, 0.02)], [0.0], P.k_rep, P.safe_distance_m,
                          (10.0, 0.0))
    assert cmd.force_xy == pytest.approx((P.k_att * 10.0 + rx + vx, ry + vy), rel=1e-12)


def test_escape_times_out() -> None:
    p = params(escape_progress_m=10.0, escape_timeout_s=3.0)
    task = make_task(GOAL, obstacles=points(ENVIRONMENTS["env1"]))
    run = unicycle_run(ApfForceController(p), task, duration_s=20.0)
    names = run.names
    assert names[:3] == [EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED, EVENT_ESCAPE_ENDED]
    assert run.events[2][0] - run.events[1][0] == pytest.approx(3.0, abs=DT / 2)
    # the history was cleared: no new stall within a window of the end of the escape
    if len(names) > 3:
        assert run.events[3][0] - run.events[2][0] >= p.stall_window_s - DT / 2


def test_escape_history_is_cleared_when_the_escape_ends() -> None:
    # standing still: stall at tick 200, timeout 1 s later, the next stall a window after that
    p = params(escape_timeout_s=1.0)
    task = make_task((10.0, 0.0))
    c = controller(task, p)
    events = []
    for i in range(200 + 50 + 200 + 1):
        cmd = c.step(obs_at(i * DT, 0.0, 0.0, 0.0, task))
        events += [(i, e) for e in cmd.events]
    assert events == [(200, EVENT_STALL_DETECTED), (200, EVENT_ESCAPE_ENGAGED),
                      (250, EVENT_ESCAPE_ENDED),
                      (450, EVENT_STALL_DETECTED), (450, EVENT_ESCAPE_ENGAGED)]


@pytest.mark.parametrize("name", sorted(ENVIRONMENTS))
def test_paper_b_environments(name: str) -> None:
    obstacles = ENVIRONMENTS[name]
    task = make_task(GOAL, obstacles=points(obstacles))
    run = unicycle_run(ApfForceController(P), task, duration_s=120.0)
    i = run.arrival_index()
    assert math.hypot(run.x[i] - GOAL[0], run.y[i] - GOAL[1]) < TOLERANCE_M
    assert clearance(run, obstacles) > 0.11
    assert_event_grammar(run.names)
    for cmd in run.commands[i:]:
        assert cmd.v_mps == 0.0 and cmd.omega_radps == 0.0


def test_on_line_obstacles_trigger_the_escape() -> None:
    # environments 1-3 put an obstacle on the start-goal line: each needs one escape
    for name in ("env1", "env2", "env3"):
        task = make_task(GOAL, obstacles=points(ENVIRONMENTS[name]))
        run = unicycle_run(ApfForceController(P), task, duration_s=120.0)
        assert run.names.count(EVENT_STALL_DETECTED) == 1, name


def test_round_obstacle_clearance_is_measured_from_its_surface() -> None:
    task = make_task(GOAL, obstacles=[(0.7, 0.02, 0.15)])
    run = unicycle_run(ApfForceController(P), task, duration_s=120.0)
    assert run.commands[-1].mode == "arrived"
    assert clearance(run, [(0.7, 0.02)]) - 0.15 > 0.1


# --- the map: the observation's obstacles -----------------------------------------------------


def test_the_observations_obstacles_move_the_repulsion() -> None:
    before = [(5.0, 5.0, 0.0), (0.5, 0.3, 0.05)]
    after = [(0.6, 0.05, 0.0), (0.5, 0.3, 0.05)]
    moved_task = make_task(GOAL, obstacles=before)
    fresh_task = make_task(GOAL, obstacles=after)
    moved, fresh = controller(moved_task), controller(fresh_task)
    # before the move the far obstacle does nothing; after it, the field is the fresh one's
    a = moved.step(obs_at(0.0, 0.45, 0.0, 0.0, moved_task))
    b = fresh.step(obs_at(0.0, 0.45, 0.0, 0.0, fresh_task))
    assert a.force_xy[0] != pytest.approx(b.force_xy[0])
    now = map_obstacles(after)
    for x, y, th in [(0.45, 0.0, 0.0), (0.55, -0.05, 0.3), (0.7, 0.1, -1.0)]:
        a = moved.step(obs_at(0.0, x, y, th, moved_task, obstacles=now))
        b = fresh.step(obs_at(0.0, x, y, th, fresh_task))
        assert a.force_xy == pytest.approx(b.force_xy, rel=1e-12, abs=1e-15)
        assert (a.v_mps, a.omega_radps) == pytest.approx((b.v_mps, b.omega_radps), rel=1e-12,
                                                         abs=1e-15)


def test_a_sensed_map_comes_with_the_observations() -> None:
    # the task's map is empty; the obstacle seen in the observation acts
    task = make_task(GOAL)
    c = controller(task)
    free = c.step(obs_at(0.0, 0.4, 0.0, 0.0, task))
    assert free.force_xy == pytest.approx((1.1, 0.0))
    seen = c.step(obs_at(0.02, 0.4, 0.0, 0.0, task, obstacles=[(0.5, 0.0, 0.0)]))
    assert seen.force_xy[0] == pytest.approx(1.1 - P.k_rep * 5.0 / 0.01, rel=1e-12)
    # and goes once the observation no longer has it
    gone = c.step(obs_at(0.04, 0.4, 0.0, 0.0, task, obstacles=()))
    assert gone.force_xy == pytest.approx((1.1, 0.0))


# --- routes: a new target starts afresh -------------------------------------------------------


def test_a_new_target_clears_the_stall_history() -> None:
    task = make_task((0.0, 10.0), waypoints=[(10.0, 0.0, 0.1)])
    c = controller(task)
    for i in range(150):  # three quarters of a stall window without progress
        assert c.step(obs_at(i * DT, 0.0, 0.0, 0.0, task, target_index=0)).events == ()
    for i in range(150, 350):  # a full window after the switch: no stall before it ends
        cmd = c.step(obs_at(i * DT, 0.0, 0.0, 0.0, task, target_index=1))
        assert cmd.events == ()
        assert cmd.force_xy == pytest.approx((0.0, 10.0))
    cmd = c.step(obs_at(350 * DT, 0.0, 0.0, 0.0, task, target_index=1))
    assert cmd.events == (EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED)


def test_a_new_target_ends_an_escape() -> None:
    task = make_task((0.0, 10.0), waypoints=[(10.0, 0.0, 0.1)])
    c = controller(task)
    for i in range(201):
        cmd = c.step(obs_at(i * DT, 0.0, 0.0, 0.0, task, target_index=0))
    assert cmd.mode == "escape"
    cmd = c.step(obs_at(201 * DT, 0.0, 0.0, 0.0, task, target_index=1))
    assert cmd.mode == "drive" and c.mode == "drive"


def test_stops_at_the_goal_only() -> None:
    task = make_task((2.0, 0.0), waypoints=[(1.0, 0.0, 0.1)])
    c = controller(task)
    # on a waypoint: no arrival (the field vanishes there, the robot just waits)
    cmd = c.step(obs_at(0.0, 1.0, 0.0, 0.0, task, target_index=0))
    assert cmd.mode == "drive" and cmd.events == () and not cmd.done
    cmd = c.step(obs_at(0.02, 1.0, 0.0, 0.0, task, target_index=1))
    assert cmd.mode == "drive" and cmd.v_mps > 0.0
    cmd = c.step(obs_at(0.04, 1.99, 0.0, 0.0, task, target_index=1))
    assert cmd.events == (EVENT_GOAL_REACHED,) and cmd.mode == "arrived" and cmd.done


def test_route_reaches_waypoints_in_order_without_stopping() -> None:
    points_ = [(0.5, 0.5, 0.1), (1.0, -0.5, 0.15), (1.5, 0.5, 0.1)]
    task = make_task(GOAL, waypoints=points_, duration_s=200.0)
    run = unicycle_run(ApfForceController(P), task, after_arrival_ticks=10)
    assert run.names == ["waypoint 0 reached", "waypoint 1 reached", "waypoint 2 reached",
                         EVENT_GOAL_REACHED]
    for k, ((t, _, x, y), (wx, wy, tol)) in enumerate(zip(run.events[:3], points_, strict=True)):
        assert math.hypot(x - wx, y - wy) < tol
        j = int(round(t / DT))
        assert run.targets[j] == k + 1
        cmd = run.commands[j]
        assert cmd.mode == "drive"  # passes, does not stop
        assert abs(cmd.v_mps) + abs(cmd.omega_radps) > 0.0
        # and drives on (APF turns in place first while the target is behind it)
        assert any(c.v_mps > 0.0 for c in run.commands[j : j + 150])
        nxt = points_[k + 1][:2] if k + 1 < len(points_) else GOAL
        assert cmd.force_xy == pytest.approx((nxt[0] - x, nxt[1] - y))  # no obstacles
    i = run.arrival_index()
    assert math.hypot(run.x[i] - GOAL[0], run.y[i] - GOAL[1]) < STOP_RADIUS_M
    assert all(cmd.mode != "arrived" for cmd in run.commands[:i])  # no stop before the goal


# --- construction -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"max_speed_mps": 0.0}, "max_speed_mps"),
        ({"stall_window_s": -1.0}, "stall_window_s"),
        ({"k_rep": -0.02}, "k_rep"),
        ({"k_att": 0.0}, "k_att"),
        ({"safe_distance_m": 0.0}, "safe_distance_m"),
        ({"heading_gain_per_s": math.nan}, "heading_gain_per_s"),
        ({"max_yaw_rate_radps": math.inf}, "max_yaw_rate_radps"),
        ({"speed_gain_mps": -1.0}, "speed_gain_mps"),
        ({"stall_progress_m": 0.0}, "stall_progress_m"),
        ({"escape_progress_m": -0.1}, "escape_progress_m"),
        ({"escape_timeout_s": 0.0}, "escape_timeout_s"),
        ({"stop_fraction": 0.0}, "stop_fraction"),
    ],
)
def test_invalid_params_are_rejected(overrides, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        ApfForceController(params(**overrides))


def test_built_from_its_params_and_registered() -> None:
    assert ApfForceController.Params is ApfForceParams
    assert isinstance(ApfForceController(), Controller)
    assert ApfForceController().params == ApfForceParams()
    assert controllers.BUILTIN["apf_force"] is ApfForceController
    spec = controller_spec("apf_force")
    assert spec.params is ApfForceParams
    built = spec.build(params(k_rep=0.1))
    assert isinstance(built, ApfForceController) and built.params.k_rep == 0.1
    scenario = load_scenario("scenarios/paper_b_env1.toml")
    law = make_controller(scenario)
    assert isinstance(law, ApfForceController)
    assert law.params == scenario.controller.params
    assert isinstance(scenario.controller.params, ApfForceParams)


def test_module_exports() -> None:
    for name in controllers.__all__:
        assert hasattr(controllers, name)
    from apf_mj.control.controllers import apf_force

    for name in apf_force.__all__:
        assert hasattr(apf_force, name)
    assert (apf_force.EVENT_STALL_DETECTED, apf_force.EVENT_ESCAPE_ENGAGED,
            apf_force.EVENT_ESCAPE_ENDED) == (EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED,
                                              EVENT_ESCAPE_ENDED)


# --- in the full simulation -------------------------------------------------------------------


def _passing_side(result) -> float:
    """The true y of the robot as it passes the obstacle at (0.5, 0)."""
    tr = result.trace
    abreast = np.argmin(np.abs(tr["x_m"] - 0.5) + 10.0 * (tr["x_m"] > 0.6))
    return float(tr["y_m"][abreast])


def test_paper_b_trap_in_the_simulation_is_escaped_to_the_left() -> None:
    # noise-free sensors: the estimate sits on the start-goal line (within CROSS_EPS_M2 of it)
    scenario = load_scenario("scenarios/paper_b_env1.toml",
                             ["duration_s=80", "sensors.gyro_noise_std_radps=0"])
    result = run_scenario(scenario)
    assert result.passed, result.summary["failure"]
    names = [e["event"] for e in result.summary["events"]]
    assert_event_grammar(names)
    assert names[:3] == [EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED, EVENT_ESCAPE_ENDED]
    assert _passing_side(result) > 0.1  # round the left of the obstacle
    tr = result.trace
    modes = np.array(tr.mode_names())
    assert "escape" in modes and modes[-1] == "arrived"
    # the commands are the law's: stopped once arrived, within the scenario's limits
    arrived = modes == "arrived"
    assert np.all(tr["v_cmd_mps"][arrived] == 0.0)
    assert np.all(tr["omega_cmd_radps"][arrived] == 0.0)
    p = result.scenario.controller.params
    assert np.all(tr["v_cmd_mps"] <= p.max_speed_mps)
    assert np.all(np.abs(tr["omega_cmd_radps"]) <= p.max_yaw_rate_radps)


def test_paper_b_trap_with_sensor_noise_is_left_on_the_estimates_side() -> None:
    result = run_scenario(load_scenario("scenarios/paper_b_env1.toml", ["duration_s=80"]))
    assert result.passed, result.summary["failure"]
    stall = next(e["t_s"] for e in result.summary["events"] if e["event"] == EVENT_STALL_DETECTED)
    tr = result.trace
    row = int(np.argmin(np.abs(tr["t_s"] - stall)))
    y_est = float(tr["est_y_m"][row])
    assert abs(y_est) > 1e-9  # off the line: the vortex sends it further out on its side
    assert _passing_side(result) * y_est > 0.0
    assert abs(_passing_side(result)) > 0.1
