"""The field controllers in the loop with a kinematic unicycle integrated here.

Paper B's APF controller, paper A's distance-vector controller (with paper A's robot: P 0.4 m
ahead of the axle, a 0.5 m person walking at 1.5 m/s), waypoint routes and the factory.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import NamedTuple

import numpy as np
import pytest

from apf_mj import controllers
from apf_mj.controllers import (
    EVENT_ESCAPE_ENDED,
    EVENT_ESCAPE_ENGAGED,
    EVENT_GOAL_REACHED,
    EVENT_STALL_DETECTED,
    KINDS,
    ApfForceController,
    ControlOutput,
    DistanceVectorController,
    RouteController,
    waypoint_event,
)
from apf_mj.fields import firas_potential
from apf_mj.scenario import CONTROLLER_KINDS, ApfForceParams, DistanceVectorParams

#: ApfForceParams defaults (docs/interfaces.md), with k_rep raised from 0.02 to 0.05: with 0.02
#: the centre passes 0.104-0.109 m from the obstacle points of environments 1-4; with 0.05 it
#: keeps more than 0.12 m (see test_paper_b_environments).
DEFAULTS = dict(
    k_att=1.0,
    k_rep=0.05,
    safe_distance_m=0.2,
    max_speed_mps=0.1,
    speed_gain_mps=0.1,
    heading_gain_per_s=2.0,
    max_yaw_rate_radps=1.5,
    stop_fraction=0.5,
    stall_window_s=4.0,
    stall_progress_m=0.03,
    escape_progress_m=0.05,
    escape_timeout_s=20.0,
)

DT = 0.02
GOAL = (1.5, 0.0)
TOLERANCE_M = 0.1

ENVIRONMENTS = {  # paper B, Table 1
    "env1": [(0.5, 0.0)],
    "env2": [(0.4, 0.0), (1.0, 0.0)],
    "env3": [(0.2, 0.0), (0.6, 0.0), (1.0, 0.0)],
    "env4": [(0.2, 0.0), (0.5, 0.2), (0.8, 0.1), (1.2, 0.0)],
}


def make_params(**overrides: float) -> SimpleNamespace:
    unknown = set(overrides) - set(DEFAULTS)
    assert not unknown, unknown
    return SimpleNamespace(**{**DEFAULTS, **overrides})


def make_controller(
    obstacles=(), radii=None, goal=GOAL, params=None, dt: float = DT
) -> ApfForceController:
    params = params or make_params()
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    radii = np.zeros(len(obstacles)) if radii is None else np.asarray(radii, dtype=float)
    return ApfForceController(
        params, goal, params.stop_fraction * TOLERANCE_M, obstacles, radii, dt
    )


class Trace(NamedTuple):
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    outputs: list[ControlOutput]
    events: list[tuple[float, str, float, float]]


def simulate(
    controller,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    duration_s: float = 150.0,
    dt: float = DT,
    after_arrival_ticks: int = 50,
    person=None,
    people: list | None = None,
) -> Trace:
    """Forward-Euler unicycle: x += v cos(th) dt, y += v sin(th) dt, th += omega dt.

    ``person(t) -> (x, y)`` moves one obstacle, handed to the controller with
    ``set_obstacles`` before every step; its positions are appended to ``people``.
    """
    x, y, th = start
    ts, xs, ys, hs, outs, events = [], [], [], [], [], []
    xy = np.zeros((1, 2))
    left = after_arrival_ticks
    for i in range(int(round(duration_s / dt))):
        t = i * dt
        if person is not None:
            xy[0] = person(t)
            controller.set_obstacles(xy)
            if people is not None:
                people.append(xy[0].copy())
        out = controller.step(t, x, y, th)
        ts.append(t)
        xs.append(x)
        ys.append(y)
        hs.append(th)
        outs.append(out)
        events += [(t, e, x, y) for e in out.events]
        if out.mode == "arrived":
            left -= 1
            if left < 0:
                break
        x += out.v_mps * math.cos(th) * dt
        y += out.v_mps * math.sin(th) * dt
        th += out.omega_radps * dt
    return Trace(np.array(ts), np.array(xs), np.array(ys), np.array(hs), outs, events)


def clearance(trace: Trace, obstacles) -> float:
    obs = np.asarray(obstacles, dtype=float)
    d = np.hypot(trace.x[:, None] - obs[None, :, 0], trace.y[:, None] - obs[None, :, 1])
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


def arrival_index(trace: Trace) -> int:
    modes = [o.mode for o in trace.outputs]
    return modes.index("arrived")


# --- the steering law in closed form ----------------------------------------------------------


def test_steering_law_closed_form() -> None:
    c = make_controller()
    # goal 0.5 m ahead: v = speed_gain * k_att * 0.5 = 0.05, no turn
    out = c.step(0.0, 1.0, 0.0, 0.0)
    assert out.v_mps == pytest.approx(0.05, rel=1e-12)
    assert out.omega_radps == 0.0
    assert (out.force_x, out.force_y) == pytest.approx((0.5, 0.0))
    assert out.goal_distance_m == pytest.approx(0.5)
    assert out.mode == "drive" and out.events == ()
    # far goal: speed saturates at max_speed_mps; heading error 30 deg
    c = make_controller(goal=(10.0, 0.0))
    e = math.radians(30.0)
    out = c.step(0.0, 0.0, 0.0, -e)
    assert out.v_mps == pytest.approx(0.1 * math.cos(e), rel=1e-12)
    assert out.omega_radps == pytest.approx(2.0 * e, rel=1e-12)
    # 60 deg error: the yaw rate is clipped
    out = c.step(0.02, 0.0, 0.0, math.radians(60.0))
    assert out.omega_radps == -1.5


def test_speed_decreases_as_the_goal_nears() -> None:
    c = make_controller()
    speeds = [c.step(0.0, x, 0.0, 0.0).v_mps for x in np.linspace(0.0, 1.44, 30)]
    assert np.all(np.diff(speeds) <= 0.0)
    assert speeds[-1] == pytest.approx(0.1 * 0.06, rel=1e-9)  # proportional near the goal
    # and along a free-space run, once aligned with the goal
    trace = simulate(make_controller(), start=(0.0, 0.0, 0.0))
    v = np.array([o.v_mps for o in trace.outputs[: arrival_index(trace)]])
    assert np.all(np.diff(v) <= 1e-12)
    assert v[0] == pytest.approx(0.1) and v[-1] < 0.006


def test_turns_in_place_when_the_goal_is_behind() -> None:
    c = make_controller(goal=(-1.0, 0.0))
    out = c.step(0.0, 0.0, 0.0, 0.0)
    assert out.v_mps == 0.0
    assert out.omega_radps == 1.5  # error pi wraps to +pi: turn left
    out = c.step(0.0, 0.0, 0.0, -0.1)  # goal just right of straight back: turn right
    assert out.v_mps == 0.0 and out.omega_radps == -1.5
    trace = simulate(make_controller(goal=(-1.0, 0.0)), duration_s=60.0)
    # the robot does not move until the heading error is below 90 degrees
    moving = np.flatnonzero([o.v_mps > 0.0 for o in trace.outputs])
    first = moving[0]
    assert trace.x[first] == 0.0 and trace.y[first] == 0.0
    assert trace.heading[first] > math.pi / 2
    assert trace.heading[first] - trace.heading[first - 1] == pytest.approx(1.5 * DT)
    assert trace.outputs[-1].mode == "arrived"


# --- free space -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "goal"),
    [((0.0, 0.0, 0.0), GOAL), ((0.0, 0.0, 2.5), (1.0, -1.0)), ((-0.5, 0.3, -1.0), (0.4, 0.9))],
)
def test_free_space_reaches_goal_and_stays_stopped(start, goal) -> None:
    c = make_controller(goal=goal)
    trace = simulate(c, start=start, after_arrival_ticks=100)
    i = arrival_index(trace)
    stop_radius = DEFAULTS["stop_fraction"] * TOLERANCE_M
    d = np.hypot(trace.x[i:] - goal[0], trace.y[i:] - goal[1])
    assert np.all(d < stop_radius)
    assert np.all(np.hypot(trace.x[i - 1] - goal[0], trace.y[i - 1] - goal[1]) >= stop_radius)
    for out in trace.outputs[i:]:
        assert out.mode == "arrived" and out.v_mps == 0.0 and out.omega_radps == 0.0
    assert [e[1] for e in trace.events] == [EVENT_GOAL_REACHED]  # no false stall near the goal
    # latched: even a pose far away keeps the robot stopped, with no new event
    out = c.step(200.0, -5.0, 5.0, 0.0)
    assert out.mode == "arrived" and (out.v_mps, out.omega_radps, out.events) == (0.0, 0.0, ())
    assert out.goal_distance_m == pytest.approx(math.hypot(goal[0] + 5.0, goal[1] - 5.0))


def test_reset_forgets_the_arrival() -> None:
    c = make_controller()
    assert c.step(0.0, 1.49, 0.0, 0.0).events == (EVENT_GOAL_REACHED,)
    assert c.step(0.02, 0.0, 0.0, 0.0).mode == "arrived"
    c.reset()
    out = c.step(0.0, 0.0, 0.0, 0.0)
    assert out.mode == "drive" and out.v_mps == pytest.approx(0.1)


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


def test_stall_needs_a_full_window() -> None:
    # a robot that never moves, far from the goal: the stall is declared exactly one window in
    c = make_controller(goal=(10.0, 0.0))
    assert c.stall_window_ticks == 200
    for i in range(200):
        assert c.step(i * DT, 0.0, 0.0, 0.0).events == ()
    out = c.step(200 * DT, 0.0, 0.0, 0.0)
    assert out.events == (EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED)
    assert out.mode == "escape"


def test_symmetric_trap_is_escaped_deterministically() -> None:
    params = make_params()
    obstacle = [(0.5, 0.0)]
    trace = simulate(make_controller(obstacle, params=params))
    names = [e[1] for e in trace.events]
    assert names == [
        EVENT_STALL_DETECTED,
        EVENT_ESCAPE_ENGAGED,
        EVENT_ESCAPE_ENDED,
        EVENT_GOAL_REACHED,
    ]
    # pure APF really was stuck at the saddle of U in front of the obstacle, on the axis
    t_stall, _, x_stall, y_stall = trace.events[0]
    d_eq = _trap_equilibrium_distance(params.k_att, params.k_rep, params.safe_distance_m)
    assert x_stall == pytest.approx(0.5 - d_eq, abs=1e-3)
    assert y_stall == 0.0
    assert t_stall >= params.stall_window_s
    # the escape goes round the left side and the goal is reached
    i = arrival_index(trace)
    assert math.hypot(trace.x[i] - GOAL[0], trace.y[i] - GOAL[1]) < 0.05
    abreast = np.argmin(np.abs(trace.x - 0.5))
    assert trace.y[abreast] > 0.1
    assert clearance(trace, obstacle) > 0.1
    # bit-for-bit deterministic
    again = simulate(make_controller(obstacle, params=params))
    assert np.array_equal(again.x, trace.x) and np.array_equal(again.y, trace.y)


def test_escape_ends_on_progress_with_the_goal_distance_dropped() -> None:
    trace = simulate(make_controller([(0.5, 0.0)]))
    (t0, _, x0, y0), (t1, _, x1, y1) = trace.events[0], trace.events[2]
    d0 = math.hypot(GOAL[0] - x0, GOAL[1] - y0)
    d1 = math.hypot(GOAL[0] - x1, GOAL[1] - y1)
    assert d1 <= d0 - DEFAULTS["escape_progress_m"]
    # and not much later than needed: one tick earlier the drop was still short
    j = int(round(t1 / DT)) - 1
    assert math.hypot(GOAL[0] - trace.x[j], GOAL[1] - trace.y[j]) > d0 - 0.05
    assert all(o.mode == "escape" for o in trace.outputs[int(round(t0 / DT)) : j + 1])


def test_escape_times_out() -> None:
    params = make_params(escape_progress_m=10.0, escape_timeout_s=3.0)
    trace = simulate(make_controller([(0.5, 0.0)], params=params), duration_s=20.0)
    names = [e[1] for e in trace.events]
    assert names[:3] == [EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED, EVENT_ESCAPE_ENDED]
    assert trace.events[2][0] - trace.events[1][0] == pytest.approx(3.0, abs=DT / 2)
    # the history was cleared: no new stall within a window of the end of the escape
    if len(names) > 3:
        assert trace.events[3][0] - trace.events[2][0] >= params.stall_window_s - DT / 2


@pytest.mark.parametrize("name", sorted(ENVIRONMENTS))
def test_paper_b_environments(name: str) -> None:
    obstacles = ENVIRONMENTS[name]
    trace = simulate(make_controller(obstacles), duration_s=120.0)
    i = arrival_index(trace)
    assert math.hypot(trace.x[i] - GOAL[0], trace.y[i] - GOAL[1]) < TOLERANCE_M
    assert clearance(trace, obstacles) > 0.11
    assert_event_grammar([e[1] for e in trace.events])
    for out in trace.outputs[i:]:
        assert out.v_mps == 0.0 and out.omega_radps == 0.0


def test_on_line_obstacles_trigger_the_escape() -> None:
    # environments 1-3 put an obstacle on the start-goal line: each needs one escape
    for name in ("env1", "env2", "env3"):
        trace = simulate(make_controller(ENVIRONMENTS[name]), duration_s=120.0)
        assert [e[1] for e in trace.events].count(EVENT_STALL_DETECTED) == 1, name


def test_round_obstacle_clearance_is_measured_from_its_surface() -> None:
    obstacles, radii = [(0.7, 0.02)], [0.15]
    trace = simulate(make_controller(obstacles, radii=radii), duration_s=120.0)
    assert trace.outputs[-1].mode == "arrived"
    assert clearance(trace, obstacles) - radii[0] > 0.1


# --- construction -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "overrides",
    [
        {"max_speed_mps": 0.0},
        {"stall_window_s": -1.0},
        {"k_rep": -0.02},
        {"safe_distance_m": 0.0},
        {"heading_gain_per_s": math.nan},
    ],
)
def test_invalid_params_are_rejected(overrides) -> None:
    with pytest.raises(ValueError):
        make_controller(params=make_params(**overrides))


def test_invalid_arguments_are_rejected() -> None:
    with pytest.raises(ValueError, match="ctrl_dt_s"):
        make_controller(dt=0.0)
    with pytest.raises(ValueError, match="radii"):
        make_controller([(0.5, 0.0)], radii=[0.0, 0.1])
    with pytest.raises(ValueError, match="stop_radius_m"):
        ApfForceController(make_params(), GOAL, 0.0, np.zeros((0, 2)), np.zeros(0), DT)


# --- moving obstacles and re-targeting (paper B's controller) ---------------------------------


def test_apf_set_obstacles_moves_the_repulsion() -> None:
    moved = make_controller([(5.0, 5.0), (0.5, 0.3)], radii=[0.0, 0.05])
    fresh = make_controller([(0.6, 0.05), (0.5, 0.3)], radii=[0.0, 0.05])
    # before the move the far obstacle does nothing; after it, the field is the fresh one's
    assert moved.step(0.0, 0.45, 0.0, 0.0).force_x != fresh.step(0.0, 0.45, 0.0, 0.0).force_x
    moved.set_obstacles(np.array([[0.6, 0.05], [0.5, 0.3]]))
    for x, y, th in [(0.45, 0.0, 0.0), (0.55, -0.05, 0.3), (0.7, 0.1, -1.0)]:
        a = moved.step(0.0, x, y, th)
        b = fresh.step(0.0, x, y, th)
        assert (a.force_x, a.force_y, a.v_mps, a.omega_radps) == (
            b.force_x,
            b.force_y,
            b.v_mps,
            b.omega_radps,
        )
    with pytest.raises(ValueError, match="shape"):
        moved.set_obstacles(np.zeros((3, 2)))


def test_apf_set_goal_retargets_and_clears_the_stall_history() -> None:
    c = make_controller(goal=(10.0, 0.0))
    for i in range(150):  # three quarters of a stall window without progress
        c.step(i * DT, 0.0, 0.0, 0.0)
    c.set_goal((0.0, 10.0))
    assert c.goal_xy == (0.0, 10.0)
    for i in range(150, 350):  # a full window after the re-target: no stall before it ends
        out = c.step(i * DT, 0.0, 0.0, 0.0)
        assert out.events == ()
        assert out.goal_distance_m == pytest.approx(10.0)
    assert c.step(350 * DT, 0.0, 0.0, 0.0).events == (EVENT_STALL_DETECTED, EVENT_ESCAPE_ENGAGED)
    # a pass-through goal (stop=False) is never "arrived" at
    c.set_goal((1.0, 0.0), stop=False)
    out = c.step(0.0, 1.0, 0.0, 0.0)
    assert out.mode == "drive" and out.events == ()
    c.set_goal((1.0, 0.0))
    assert c.step(0.0, 1.0, 0.0, 0.0).events == (EVENT_GOAL_REACHED,)


# --- paper A: the distance-vector controller (Eqs. 7-13) --------------------------------------

#: Paper A's robot and run: P 0.4 m ahead of the axle, footprint radius 0.7 m (b = 0.5 m,
#: a = 1 m), start (-10, -10) heading 3 pi / 2, goal (10, 10), person radius 0.5 m at 1.5 m/s.
D_P = 0.4
ROBOT_RADIUS_M = 0.7
PERSON_RADIUS_M = 0.5
PERSON_SPEED_MPS = 1.5
A_START = (-10.0, -10.0, 3.0 * math.pi / 2.0)
A_GOAL = (10.0, 10.0)
A_STOP = 0.05  # stop_fraction 0.5 of a 0.1 m tolerance
DV = DistanceVectorParams()


def make_dv(
    obstacles=(), radii=None, goal=A_GOAL, params: DistanceVectorParams = DV, d: float = D_P
) -> DistanceVectorController:
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    radii = np.zeros(len(obstacles)) if radii is None else np.asarray(radii, dtype=float)
    return DistanceVectorController(params, goal, A_STOP, obstacles, radii, DT, d)


def simulate_moving(
    controller,
    start=A_START,
    duration_s: float = 80.0,
    person=None,
    after_arrival_ticks: int = 20,
) -> tuple[Trace, np.ndarray]:
    """The unicycle of the axle centre (paper A's Eq. 7 seen from the axle), with a person;
    returns the trace and the person's positions."""
    people: list = []
    trace = simulate(controller, start, duration_s, DT, after_arrival_ticks, person, people)
    return trace, np.array(people).reshape(-1, 2)


def test_dv_free_space_law_closed_form() -> None:
    c = make_dv(goal=(0.0, 0.0))
    rng = np.random.default_rng(3)
    for _ in range(300):
        x, y = rng.uniform(-6.0, 6.0, 2)
        th = rng.uniform(-4.0, 4.0)
        out = c.step(0.0, x, y, th)
        dg = math.hypot(x, y)
        theta_e = math.atan2(-y, -x) - th
        # Eq. 8: v_max outside the docking radius, linear in |d_g| inside
        expected_v = DV.v_max_mps if dg > DV.docking_radius_m else DV.v_max_mps * dg
        assert out.v_mps == pytest.approx(expected_v, rel=1e-12)
        # Eq. 9: omega = omega_max sin(theta_e), whatever the heading error
        assert out.omega_radps == pytest.approx(DV.omega_max_radps * math.sin(theta_e), abs=1e-15)
        assert (out.force_x, out.force_y) == (-x, -y)  # d_res = d_g without obstacles
        assert out.goal_distance_m == pytest.approx(dg)
        assert out.mode == "drive" and out.events == ()


def test_dv_speed_is_linear_inside_the_docking_radius() -> None:
    c = make_dv(goal=(0.0, 0.0), params=DistanceVectorParams(docking_radius_m=2.0, v_max_mps=0.8))
    for dg in np.linspace(0.06, 2.0, 25):
        assert c.step(0.0, -dg, 0.0, 0.0).v_mps == pytest.approx(0.8 * dg / 2.0, rel=1e-12)
    assert c.step(0.0, -2.0001, 0.0, 0.0).v_mps == 0.8
    # the largest turn at 90 degrees of error, none at 0 and (the paper's law) at 180
    assert c.step(0.0, -5.0, 0.0, -math.pi / 2).omega_radps == pytest.approx(DV.omega_max_radps)
    assert c.step(0.0, -5.0, 0.0, 0.0).omega_radps == 0.0
    assert abs(c.step(0.0, -5.0, 0.0, math.pi).omega_radps) < 1e-15


def test_dv_reaches_paper_a_goal_with_v_max_then_docking() -> None:
    trace, _ = simulate_moving(make_dv())
    i = arrival_index(trace)
    assert [e[1] for e in trace.events] == [EVENT_GOAL_REACHED]
    # the base origin stops within the stop radius (the scenario judges the base, not P)
    end = math.hypot(trace.x[i] - A_GOAL[0], trace.y[i] - A_GOAL[1])
    assert end < A_STOP
    assert math.hypot(trace.x[i - 1] - A_GOAL[0], trace.y[i - 1] - A_GOAL[1]) >= A_STOP
    # along the whole run: v_max while |d_g| > k_r, v_max |d_g| / k_r inside
    dg = np.hypot(A_GOAL[0] - trace.x[:i], A_GOAL[1] - trace.y[:i])
    v = np.array([o.v_mps for o in trace.outputs[:i]])
    outside = dg > DV.docking_radius_m
    assert outside[0] and not outside[-1]
    assert np.all(v[outside] == DV.v_max_mps)
    assert v[~outside] == pytest.approx(DV.v_max_mps * dg[~outside] / DV.docking_radius_m)
    # starting 135 degrees off, it turns left towards the goal while driving at v_max
    assert trace.outputs[0].omega_radps == pytest.approx(
        DV.omega_max_radps * math.sin(0.75 * math.pi)
    )
    assert 28.3 < trace.t[i] < 40.0  # 28.3 m of straight line at 1 m/s, plus turn and docking
    for out in trace.outputs[i:]:
        assert out.mode == "arrived" and out.v_mps == 0.0 and out.omega_radps == 0.0


def test_dv_senses_obstacles_at_p_and_stops_on_the_base_origin() -> None:
    # an obstacle point 3.3 m ahead: beyond rho_0 = 3 m from the axle, within it from P
    c = make_dv([(3.3, 0.0)], goal=(10.0, 0.0))
    out = c.step(0.0, 0.0, 0.0, 0.0)
    u = firas_potential(3.3 - D_P, DV.eta, DV.influence_m)
    assert u > 0.0
    assert (out.force_x, out.force_y) == pytest.approx((10.0 - u, 0.0), rel=1e-12)
    assert (make_dv([(3.3, 0.0)], goal=(10.0, 0.0), d=0.0).step(0.0, 0.0, 0.0, 0.0).force_x) == 10
    # P on the goal is not arrival; the base origin within the stop radius is
    c = make_dv(goal=(1.0, 0.0))
    out = c.step(0.0, 1.0 - D_P, 0.0, 0.0)
    assert out.mode == "drive" and out.goal_distance_m == pytest.approx(D_P)
    out = c.step(0.02, 1.0 - 0.04, 0.0, 0.0)
    assert out.mode == "arrived" and out.events == (EVENT_GOAL_REACHED,)
    assert (out.v_mps, out.omega_radps) == (0.0, 0.0)
    # latched until reset
    out = c.step(0.04, -5.0, 0.0, 0.0)
    assert out.mode == "arrived" and out.events == () and out.v_mps == 0.0
    c.reset()
    assert c.step(0.0, -5.0, 0.0, 0.0).v_mps == DV.v_max_mps


def test_dv_repulsion_deflects_and_is_summed_into_d_res() -> None:
    # an obstacle ahead and slightly left: the robot turns right, away from it
    c = make_dv([(2.0, 0.3)], radii=[0.5], goal=(20.0, 0.0))
    out = c.step(0.0, 0.0, 0.0, 0.0)
    assert out.force_y < 0.0 and out.omega_radps < 0.0
    px, py = D_P, 0.0
    cx, cy = px - 2.0, py - 0.3
    norm = math.hypot(cx, cy)
    u = firas_potential(norm - 0.5, DV.eta, DV.influence_m)
    assert (out.force_x, out.force_y) == pytest.approx((20.0 + u * cx / norm, u * cy / norm))
    theta_e = math.atan2(out.force_y, out.force_x)
    assert out.omega_radps == pytest.approx(DV.omega_max_radps * math.sin(theta_e), rel=1e-12)


def _person_crossing(t_cross_s: float):
    """A person walking +y along x = 0 at 1.5 m/s, at (0, 0) at ``t_cross_s``."""
    return lambda t: (0.0, PERSON_SPEED_MPS * (t - t_cross_s))


@pytest.mark.parametrize("t_cross_s", [16.0, 16.25, 16.5])
def test_dv_keeps_clear_of_a_walking_person(t_cross_s: float) -> None:
    person = _person_crossing(t_cross_s)
    radii = [PERSON_RADIUS_M]
    trace, people = simulate_moving(make_dv([(0.0, -100.0)], radii=radii), person=person)
    gap = np.hypot(trace.x - people[:, 0], trace.y - people[:, 1])
    assert gap.min() > PERSON_RADIUS_M + ROBOT_RADIUS_M  # positive clearance all along
    assert trace.outputs[-1].mode == "arrived"
    # the person walks across the robot's path: without the field it would run into them
    blind = make_dv([(0.0, -100.0)], radii=radii, params=DistanceVectorParams(eta=1e-9))
    trace0, people0 = simulate_moving(blind, person=person)
    gap0 = np.hypot(trace0.x - people0[:, 0], trace0.y - people0[:, 1])
    assert gap0.min() < PERSON_RADIUS_M + ROBOT_RADIUS_M
    assert gap.min() > gap0.min() + 0.5


def test_dv_invalid_arguments_are_rejected() -> None:
    for bad in (
        {"v_max_mps": 0.0},
        {"omega_max_radps": -1.0},
        {"docking_radius_m": math.nan},
        {"eta": -1.0},
        {"influence_m": 0.0},
    ):
        with pytest.raises(ValueError):
            make_dv(params=DistanceVectorParams(**bad))
    with pytest.raises(ValueError, match="control_point_offset_m"):
        make_dv(d=math.inf)
    with pytest.raises(ValueError, match="stop_radius_m"):
        DistanceVectorController(DV, A_GOAL, 0.0, np.zeros((0, 2)), np.zeros(0), DT)
    with pytest.raises(ValueError, match="goal_xy"):
        make_dv(goal=(math.nan, 0.0))


# --- waypoint routes --------------------------------------------------------------------------


ROUTES = {
    # paper B's scale: 0.1 m/s, waypoints half a metre apart
    "apf_force": ((0.0, 0.0, 0.0), [(0.5, 0.5, 0.1), (1.0, -0.5, 0.15), (1.5, 0.5, 0.1)], GOAL),
    # paper A's: 1 m/s, turning circle 1.6 m, waypoints metres apart
    "distance_vector": (A_START, [(-5.0, -12.0, 0.1), (0.0, -5.0, 0.3), (5.0, 5.0, 0.1)], A_GOAL),
}


@pytest.mark.parametrize("kind", sorted(ROUTES))
def test_route_reaches_waypoints_in_order_without_stopping(kind: str) -> None:
    start, points, goal = ROUTES[kind]
    inner = make_controller(goal=goal) if kind == "apf_force" else make_dv(goal=goal)
    route = RouteController(inner, points, goal)
    assert route.target_index == 0 and route.goal_xy == points[0][:2] and route.n_waypoints == 3
    assert inner.goal_xy == points[0][:2]
    trace = simulate(route, start=start, duration_s=200.0, after_arrival_ticks=10)
    names = [e[1] for e in trace.events]
    assert names == [waypoint_event(0), waypoint_event(1), waypoint_event(2), EVENT_GOAL_REACHED]
    assert waypoint_event(1) == "waypoint 1 reached"
    for k, ((t, _, x, y), (wx, wy, tol)) in enumerate(zip(trace.events[:3], points, strict=True)):
        assert math.hypot(x - wx, y - wy) < tol
        j = int(round(t / DT))
        assert math.hypot(trace.x[j - 1] - wx, trace.y[j - 1] - wy) >= tol  # the first tick within
        out = trace.outputs[j]
        assert out.mode == "drive"  # passes, does not stop
        assert abs(out.v_mps) + abs(out.omega_radps) > 0.0
        # and drives on at once (APF turns in place first while the target is behind it)
        assert any(o.v_mps > 0.0 for o in trace.outputs[j : j + 150])
        nxt = points[k + 1][:2] if k + 1 < len(points) else goal
        assert out.goal_distance_m == pytest.approx(math.hypot(nxt[0] - x, nxt[1] - y))
    assert route.target_index == 3 and route.goal_xy == goal
    i = arrival_index(trace)
    assert math.hypot(trace.x[i] - goal[0], trace.y[i] - goal[1]) < 0.05
    assert all(o.mode != "arrived" for o in trace.outputs[:i])  # no stop before the goal
    # reset goes back to waypoint 0
    route.reset()
    assert route.target_index == 0 and route.goal_xy == points[0][:2] and route.mode == "drive"
    assert route.inner.goal_xy == points[0][:2]


def test_route_announces_every_waypoint_reached_on_one_tick() -> None:
    route = RouteController(make_dv(goal=(5.0, 0.0)), [(0.0, 0.0, 0.1), (0.05, 0.0, 0.1)], (5, 0))
    out = route.step(0.0, 0.0, 0.0, 0.0)
    assert out.events == (waypoint_event(0), waypoint_event(1))
    assert route.target_index == 2 and out.goal_distance_m == pytest.approx(5.0)
    assert route.step(0.02, 0.0, 0.0, 0.0).events == ()
    # and a route straight onto the goal stops there in the same tick
    route = RouteController(make_dv(goal=(0.0, 0.02)), [(0.0, 0.0, 0.1)], (0.0, 0.02))
    out = route.step(0.0, 0.0, 0.0, 0.0)
    assert out.events == (waypoint_event(0), EVENT_GOAL_REACHED) and out.mode == "arrived"


def test_route_passes_moving_obstacles_on_and_rejects_bad_waypoints() -> None:
    inner = make_dv([(5.0, 5.0)], radii=[0.5], goal=(10.0, 0.0))
    route = RouteController(inner, [(4.0, 0.0, 0.5)], (10.0, 0.0))
    route.set_obstacles(np.array([[2.0, 0.3]]))
    out = route.step(0.0, 0.0, 0.0, 0.0)
    assert out.force_y < 0.0  # the moved obstacle acts
    one = RouteController(make_dv([(5.0, 5.0)], radii=[0.5], goal=(10.0, 0.0)),
                          [(4.0, 0.0, 0.5)], (10.0, 0.0))
    one.move_obstacle(0, 2.0, 0.3)
    assert one.step(0.0, 0.0, 0.0, 0.0) == out  # the same as set_obstacles
    with pytest.raises(ValueError, match="waypoints"):
        RouteController(make_dv(), [(1.0, 2.0)], A_GOAL)  # type: ignore[list-item]
    with pytest.raises(ValueError, match="tolerance"):
        RouteController(make_dv(), [(1.0, 2.0, 0.0)], A_GOAL)
    with pytest.raises(ValueError, match="goal_xy"):
        RouteController(make_dv(), [(math.nan, 2.0, 0.1)], A_GOAL)


# --- the factory ------------------------------------------------------------------------------


def test_make_controller_builds_each_kind() -> None:
    assert KINDS == CONTROLLER_KINDS
    common = dict(
        goal_xy=(1.5, 0.0),
        stop_radius_m=0.05,
        obstacles_xy=[(0.5, 0.0)],
        obstacle_radii=[0.0],
        ctrl_dt_s=DT,
    )
    apf = controllers.make_controller("apf_force", ApfForceParams(), **common)
    assert isinstance(apf, ApfForceController)
    dv = controllers.make_controller(
        "distance_vector", DistanceVectorParams(), **common, control_point_offset_m=0.4
    )
    assert isinstance(dv, DistanceVectorController) and dv.control_point_offset_m == 0.4
    routed = controllers.make_controller(
        "distance_vector", DistanceVectorParams(), **common, waypoints=[(1.0, 1.0, 0.1)]
    )
    assert isinstance(routed, RouteController)
    assert isinstance(routed.inner, DistanceVectorController) and routed.goal_xy == (1.0, 1.0)
    routed = controllers.make_controller(
        "apf_force", ApfForceParams(), **common, waypoints=((1.0, 1.0, 0.1),)
    )
    assert isinstance(routed, RouteController) and isinstance(routed.inner, ApfForceController)
    with pytest.raises(ValueError, match="'apf_force', 'distance_vector'"):
        controllers.make_controller("pid", ApfForceParams(), **common)


def test_module_exports() -> None:
    for name in controllers.__all__:
        assert hasattr(controllers, name)
