"""apf_mj.sim.monitors: each stop rule ends a run when, and only when, it should."""

from __future__ import annotations

import math

import mujoco
import pytest

from apf_mj.sim.monitors import FloorMonitor, StuckMonitor, WarningMonitor, failure


@pytest.mark.parametrize("x,y,z,ends", [(0.0, 0.0, 0.03, False), (5.0, -3.0, 0.9, False),
                                        (0.0, 0.0, 1.5, True), (math.nan, 0.0, 0.0, True),
                                        (0.0, math.inf, 0.0, True), (0.0, 0.0, -2.0, True)])
def test_the_floor_monitor(x, y, z, ends):
    got = FloorMonitor().check(x, y, z)
    assert (got is not None) is ends
    if ends:
        assert got["code"] == "left_floor"


def test_the_stuck_monitor_waits_its_timeout_and_forgives_motion_and_arrival():
    m = StuckMonitor(2.0)
    m.reset(0.0, 0.0, 0.0)
    assert m.check(0.005, 0.0, 1.9, False) is None  # 5 mm is no motion, 1.9 s is not 2 s
    got = m.check(0.005, 0.0, 2.0, False)
    assert got["code"] == "stuck" and "2 s" in got["text"] and "(at 0.005, 0.000)" in got["text"]
    assert m.check(0.005, 0.0, 5.0, True) is None  # arrived: standing still is the point
    m.reset(0.0, 0.0, 0.0)
    assert m.check(0.02, 0.0, 1.5, False) is None  # moved 2 cm: the clock starts again
    assert m.check(0.02, 0.0, 3.4, False) is None and m.check(0.02, 0.0, 3.5, False)


def test_still_within_the_goals_tolerance_is_rest_not_stuck():
    m = StuckMonitor(2.0, 1.0, 0.0, 0.1)
    m.reset(0.95, 0.0, 0.0)
    assert m.check(0.95, 0.0, 1.9, False) is None and not m.at_rest
    assert m.check(0.95, 0.0, 2.0, False) is None and m.at_rest  # 0.05 m of 0.1 m: at rest
    far = StuckMonitor(2.0, 1.0, 0.0, 0.1)
    far.reset(0.85, 0.0, 0.0)
    got = far.check(0.85, 0.0, 2.0, False)
    assert got["code"] == "stuck" and not far.at_rest
    assert "(at 0.850, 0.000), 0.150 m from its goal (tolerance 0.1 m)" in got["text"]


def test_the_warning_monitor_checks_every_tenth_tick_and_names_the_warning():
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    data = mujoco.MjData(model)
    m = WarningMonitor(data)
    assert m.check(0) is None and not m.warned()
    data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 1
    assert m.check(3) is None  # not a checking tick
    got = m.check(10)
    assert got == failure("physics_warning", "MuJoCo warned: mjWARN_BADQACC")
