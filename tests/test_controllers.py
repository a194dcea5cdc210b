"""Paper B's APF controller in the loop with a kinematic unicycle integrated here."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import NamedTuple

import numpy as np
import pytest

from apf_mj.controllers import (
    EVENT_ESCAPE_ENDED,
    EVENT_ESCAPE_ENGAGED,
    EVENT_GOAL_REACHED,
    EVENT_STALL_DETECTED,
    ApfForceController,
    ControlOutput,
)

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
    controller: ApfForceController,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    duration_s: float = 150.0,
    dt: float = DT,
    after_arrival_ticks: int = 50,
) -> Trace:
    """Forward-Euler unicycle: x += v cos(th) dt, y += v sin(th) dt, th += omega dt."""
    x, y, th = start
    ts, xs, ys, hs, outs, events = [], [], [], [], [], []
    left = after_arrival_ticks
    for i in range(int(round(duration_s / dt))):
        t = i * dt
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
