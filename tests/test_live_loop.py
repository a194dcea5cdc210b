"""What the live tools share (``apf_mj.tools.live_loop``): the pacer and the switchable law."""

from __future__ import annotations

import pytest

from apf_mj.tools.live_loop import Pacer, SwitchableController


def test_the_pacer_keeps_simulated_time_to_the_wall_clock_times_speed() -> None:
    now = [10.0]
    slept: list[float] = []

    def sleep(s: float) -> None:
        slept.append(s)
        now[0] += s

    pacer = Pacer(4.0, clock=lambda: now[0], sleep=sleep)
    pacer.start()
    assert pacer.ahead_s(2.0) == pytest.approx(0.5)
    assert pacer.wait(2.0, longest_s=0.2) is False and slept == [pytest.approx(0.2)]
    assert pacer.wait(2.0) is True and now[0] == pytest.approx(10.5)
    pacer.shift(1.0)  # a pause
    assert pacer.ahead_s(2.0) == pytest.approx(1.0)
    now[0] = 20.0
    assert pacer.wait(2.0) is True and len(slept) == 2  # overdue: no sleep
    with pytest.raises(ValueError):
        Pacer(0.0)


def test_a_swapped_law_is_reset_to_the_task_and_steps_next() -> None:
    class Law:
        def __init__(self, name: str) -> None:
            self.name, self.tasks = name, []

        def reset(self, task: object) -> None:
            self.tasks.append(task)

        def step(self, obs: object) -> str:
            return self.name

    class Obs:
        class pose_est:  # noqa: N801 - a stand-in for the observation's pose
            x_m, y_m = 1.0, 2.0

    first, second = Law("first"), Law("second")
    policy = SwitchableController(first)
    policy.reset("task")
    assert policy.step(Obs) == "first" and policy.estimate == (1.0, 2.0)
    policy.swap(second)
    assert second.tasks == ["task"] and policy.step(Obs) == "second"
    assert SwitchableController(lambda obs: "plain").step(Obs) == "plain"
