"""apf_mj.sim.smoothness against closed form: a controller of one's own that alternates its
command every tick varies by twice the step per tick, a constant one not at all, and one at the
wheels' top speed for half the run is at the limit half the time; in summary.json too."""

from __future__ import annotations

import numpy as np
import pytest

from apf_mj import Command, run_scenario
from apf_mj.experiments.scenario import parse_scenario
from apf_mj.sim.actuators import RPM_TO_RADPS
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.smoothness import smoothness
from apf_mj.sim.trace import COLUMN, TRACE_COLUMNS

#: 0.5 s of open floor with the goal far away: 25 ticks of 0.02 s, then a timeout.
OPEN = """
name = "smooth"
robot = "ddmr_xl430"
duration_s = 0.5
[goal]
x_m = 5.0
y_m = 0.0
[sim]
stuck_timeout_s = 10.0
"""
CACHE = WorldCache()
TICK_S = 0.02


class Scripted:
    """A controller of one's own: the ``k``-th step returns ``commands(k, task)``."""

    def __init__(self, commands):
        self.commands = commands
        self.task = None
        self.k = 0

    def reset(self, task):
        self.task, self.k = task, 0

    def step(self, obs):
        self.k += 1
        return self.commands(self.k - 1, self.task)


def _run(commands) -> dict:
    return run_scenario(parse_scenario(OPEN, "smooth.toml"), CACHE, Scripted(commands)).summary


def _alternating(k: int, a: float) -> float:
    return a if k % 2 == 0 else -a


def test_alternating_and_constant_commands_against_closed_form():
    a = 0.4
    chatter = _run(lambda k, task: Command(v_mps=0.05, omega_radps=_alternating(k, a)))
    assert chatter["sim_time_s"] == pytest.approx(0.5)  # the whole run: 25 ticks
    # 2a a tick, every tick but the first, over the run's 0.5 s: 2a / ctrl_dt_s
    assert chatter["omega_cmd_variation_radps_per_s"] == pytest.approx(2 * a / TICK_S)
    assert chatter["v_cmd_variation_mps_per_s"] == 0.0
    b = 0.03
    surge = _run(lambda k, task: Command(v_mps=0.05 + _alternating(k, b), omega_radps=0.1))
    assert surge["v_cmd_variation_mps_per_s"] == pytest.approx(2 * b / TICK_S)
    assert surge["omega_cmd_variation_radps_per_s"] == 0.0
    assert chatter["wheel_limit_share"] == surge["wheel_limit_share"] == 0.0  # slow wheels


def test_half_the_run_at_the_wheel_limit_is_a_share_of_one_half():
    def half(k, task):
        top = task.robot.top_wheel_radps
        if k < 12:  # about half the run: one wheel saturated, the other at the top speed
            return Command(left_radps=top, right_radps=3 * top)
        return Command(left_radps=0.5 * top, right_radps=0.5 * top)

    summary = _run(half)
    rows = round(summary["sim_time_s"] / TICK_S) + 1  # 25 ticks and the state they end in
    assert summary["wheel_limit_share"] == pytest.approx(0.5, abs=1.0 / rows)
    assert summary["wheel_limit_share"] == pytest.approx(12 / rows)
    # a twist Eq. 7 scales down puts its faster wheel at the limit too
    fast = _run(lambda k, task: Command(v_mps=10.0, omega_radps=0.0))
    assert fast["wheel_limit_share"] == 1.0
    assert fast["v_cmd_variation_mps_per_s"] == 0.0


def _rows(omega, v, left_rpm, right_rpm, tick_s=0.1):
    rows = np.zeros((len(omega), len(TRACE_COLUMNS)))
    rows[:, COLUMN["t_s"]] = np.arange(len(omega)) * tick_s
    for name, values in (("omega_cmd_radps", omega), ("v_cmd_mps", v),
                         ("left_cmd_rpm", left_rpm), ("right_cmd_rpm", right_rpm)):
        rows[:, COLUMN[name]] = values
    return rows


class _Trace:
    """As much of :class:`~apf_mj.sim.trace.Trace` as :func:`smoothness` reads."""

    def __init__(self, rows):
        self.data = rows

    def __getitem__(self, column):
        return self.data[:, COLUMN[column]]

    def __len__(self):
        return len(self.data)


def test_figures_from_a_hand_made_trace():
    unit = 0.229 * RPM_TO_RADPS
    top = 57.0 * RPM_TO_RADPS  # 248.9 register steps: the command rounds to 249 (57.02 rpm)
    rows = _rows(omega=[0.0, 1.0, -1.0, -1.0], v=[0.1, 0.2, 0.2, 0.0],
                 left_rpm=[249 * 0.229, 0.0, -249 * 0.229, 0.0],
                 right_rpm=[0.0, 248 * 0.229, 0.0, 60.0])
    s = smoothness(_Trace(rows), top, unit)
    assert s.omega_cmd_variation_radps_per_s == pytest.approx((1 + 2 + 0) / 0.3)
    assert s.v_cmd_variation_mps_per_s == pytest.approx((0.1 + 0 + 0.2) / 0.3)
    assert s.wheel_limit_share == 0.75  # 249 steps, either sign, and beyond; 248 is not
    one = smoothness(_Trace(rows[:1]), top, unit)
    assert (one.omega_cmd_variation_radps_per_s, one.wheel_limit_share) == (0.0, 1.0)
    none = smoothness(_Trace(rows[:0]), top, unit)
    assert none.omega_cmd_variation_radps_per_s is none.wheel_limit_share is None


def test_commands_too_large_to_sum_give_no_variation_and_no_warning():
    import warnings

    import numpy as np

    from apf_mj.sim.smoothness import _variation

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _variation(np.array([0.0, 1e308, -1e308, 1e308]), 1.0) is None
        assert _variation(np.array([0.0, 1.0, -1.0]), 2.0) == 1.5
