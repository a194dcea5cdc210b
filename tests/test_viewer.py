"""``apf-mj view``: key handling and state without a display, the live loop against a stand-in
viewer (pause stops stepping, restart resets time, gain changes take over), and the clear exit
status 2 when there is no display."""

from __future__ import annotations

import contextlib
import queue
import sys

import mujoco
import pytest

from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim.scene import WorldCache
from apf_mj.tools import viewer as vw

ENV1 = "scenarios/paper_b_env1.toml"


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(ENV1, ["duration_s=3"])


def test_up_and_down_change_the_selected_gain_through_the_scenario(scenario):
    state = vw.ViewerState(scenario)
    assert [t.name for t in state.tunables] == ["k_att", "k_rep", "safe_distance_m"]
    assert state.handle_key(vw.KEY_UP)
    assert state.scenario.controller.params.k_att == pytest.approx(1.25)
    assert state.policy_version == 1
    state.handle_key(vw.KEY_RIGHT)
    state.handle_key(vw.KEY_DOWN)
    assert state.scenario.controller.params.k_rep == pytest.approx(0.05 / 1.25)
    state.handle_key(vw.KEY_RIGHT)
    state.handle_key(vw.KEY_PLUS)
    assert state.scenario.controller.params.safe_distance_m == pytest.approx(0.25)
    state.handle_key(vw.KEY_RIGHT)  # wraps round to k_att
    state.handle_key(vw.KEY_MINUS)
    assert state.scenario.controller.params.k_att == pytest.approx(1.0)
    state.handle_key(vw.KEY_LEFT)
    assert state.tunables[state.selected].name == "safe_distance_m"
    assert state.base.controller.params.k_att == 1.0  # the base scenario is kept
    assert state.policy_version == 4


def test_a_value_the_scenario_rejects_is_not_applied(scenario):
    state = vw.ViewerState(scenario)
    state.tunables = (vw.Tunable("controller.stop_fraction", "stop fraction", factor=3.0),)
    state.handle_key(vw.KEY_UP)  # 0.5 * 3 > 1, the key's upper bound
    assert state.scenario.controller.params.stop_fraction == 0.5
    assert state.policy_version == 0
    assert "controller.stop_fraction" in state.message


def test_space_pauses_r_and_backspace_restart_t_toggles_trails(scenario):
    state = vw.ViewerState(scenario)
    assert state.should_step()
    state.handle_key(vw.KEY_SPACE)
    assert state.paused and not state.should_step()
    state.handle_key(vw.KEY_SPACE)
    assert state.should_step()
    state.handle_key(vw.KEY_T)
    assert not state.trails
    state.handle_key(vw.KEY_T)
    assert state.trails
    for key in (vw.KEY_R, vw.KEY_BACKSPACE):
        state.begin_run()
        state.record(2.5, (0.1, 0.0), (0.1, 0.01))
        state.record(2.6, (0.2, 0.0), (0.2, 0.01))
        state.handle_key(key)
        assert state.restart_requested and not state.should_step()
        state.begin_run()
        assert state.time_s == 0.0 and not state.restart_requested
        assert state.true_trail == [] and state.estimate_trail == []
    assert not state.handle_key(ord("Q"))


def test_trail_points_are_spaced(scenario):
    state = vw.ViewerState(scenario)
    state.begin_run()
    assert state.record(0.0, (0.0, 0.0), None)
    assert not state.record(0.02, (0.004, 0.0), None)
    assert state.record(0.04, (0.011, 0.0), None)
    assert state.true_trail == [(0.0, 0.0), (0.011, 0.0)] and state.time_s == 0.04


def test_overlay_shows_the_current_values(scenario):
    state = vw.ViewerState(scenario)
    state.handle_key(vw.KEY_UP)
    state.handle_key(vw.KEY_SPACE)
    left, right = state.overlay()
    assert "> k_att" in left.splitlines()
    assert "1.25" in right.splitlines()
    assert "paused" in right and "apf_force" in right
    keys, does = state.help_text()
    assert len(keys.splitlines()) == len(does.splitlines())


def test_distance_vector_tunes_its_own_gains(scenario):
    dv = scenario.replace(["controller.kind=distance_vector"])
    names = [t.name for t in vw.tunables_for(dv)]
    assert names == ["v_max_mps", "eta", "influence_m"]


# --- the live loop against a stand-in viewer -------------------------------------------------


class FakeViewer:
    """The handle's methods; presses keys and closes the window at given sync counts."""

    def __init__(self, model, data, keys, script):
        self.user_scn = mujoco.MjvScene(model, 2000)
        self.data = data
        self.keys = keys
        self.script = dict(script)
        self.syncs = 0
        self.running = True
        self.texts = []
        self.times: list[float] = []
        self.walls: list[float] = []
        self.clock = None

    def is_running(self):
        return self.running

    def sync(self):
        self.syncs += 1
        self.times.append(float(self.data.time))
        self.walls.append(self.clock.now() if self.clock else 0.0)
        action = self.script.get(self.syncs)
        if action == "close":
            self.running = False
        elif action is not None:
            self.keys.put(action)

    def lock(self):
        return contextlib.nullcontext()

    def set_texts(self, texts):
        self.texts.append(texts)


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def now(self):
        return self.t

    def sleep(self, seconds):
        self.t += max(0.0, seconds)


def _session(scenario, script, speed=1.0):
    world = WorldCache().get(
        scenario.robot,
        scenario.obstacles,
        (scenario.goal.x_m, scenario.goal.y_m),
        scenario.goal.tolerance_m,
    )
    data = mujoco.MjData(world.model)
    keys: queue.SimpleQueue[int] = queue.SimpleQueue()
    viewer = FakeViewer(world.model, data, keys, script)
    clock = FakeClock()
    viewer.clock = clock
    state = vw.ViewerState(scenario)
    session = vw.LiveSession(
        state, world, data, viewer, keys, speed=speed, clock=clock.now, sleep=clock.sleep
    )
    return session, viewer, clock


def test_the_loop_runs_in_real_time_and_ends_when_the_window_closes(scenario):
    session, viewer, clock = _session(scenario, {400: "close"})
    assert session.run() == "closed"
    assert session.state.finished and session.state.runs == 1
    ticks = round(scenario.duration_s / scenario.sim.ctrl_dt_s) + 1  # both ends included
    assert session.ticks == ticks
    assert clock.t >= 3.0  # paced to the simulated time
    assert viewer.user_scn.ngeom > 0  # the trails


def test_the_loop_keeps_to_speed(scenario):
    session, viewer, _ = _session(scenario, {200: "close"}, speed=3.0)
    session.run()
    end = next(i for i, t in enumerate(viewer.times) if t >= 3.0 - 1e-9)
    assert viewer.walls[end] == pytest.approx(1.0, abs=0.05)  # 3 s simulated at 3x


def test_pause_stops_stepping_and_restart_resets_time(scenario):
    script = {20: vw.KEY_SPACE, 60: vw.KEY_SPACE, 70: vw.KEY_R, 90: "close"}
    session, viewer, _ = _session(scenario, script)
    session.run()
    times = viewer.times
    paused = times[21:60]
    assert len(set(paused)) == 1  # no physics step while paused
    assert times[62] > times[60]  # and it goes on once resumed
    assert session.state.runs == 2
    restart = next(i for i in range(70, len(times)) if times[i] < times[69])
    assert times[restart] <= 0.05  # the new run starts from 0
    assert session.state.time_s < times[69]


def test_a_gain_change_rebuilds_the_policy_and_the_run_goes_on(scenario):
    session, viewer, _ = _session(scenario, {10: vw.KEY_UP, 30: "close"})
    session.run()
    assert session.state.scenario.controller.params.k_att == pytest.approx(1.25)
    assert viewer.times[29] > viewer.times[10]
    assert session.state.runs == 1


# --- the command -----------------------------------------------------------------------------


def _main(argv):
    from apf_mj.cli import main

    return main(argv)


def test_display_problem():
    assert vw.display_problem({}, "linux") == "DISPLAY is not set"
    assert vw.display_problem({"DISPLAY": ":0"}, "linux") is None
    assert vw.display_problem({"WAYLAND_DISPLAY": "wayland-0"}, "linux") is None
    assert vw.display_problem({}, "darwin") is None


def test_view_without_a_display_exits_2_with_one_clear_line(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    assert _main(["view", ENV1, "--seed", "2"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (
        "error: apf-mj view: needs a display (DISPLAY is not set); use apf-mj run "
        "--video for headless runs"
    )


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--set", "controller.k_att=-1"], "controller.k_att"),
        (["--seed", "x"], "--seed"),
        (["--speed", "0"], "--speed"),
    ],
)
def test_view_rejects_bad_input_with_exit_2(capsys, args, needle):
    assert _main(["view", ENV1, *args]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and err.count("\n") == 0


def test_a_key_left_unset_is_shown_and_tuned_from_its_value_for_the_robot(scenario):
    from helpers import make_robot

    from apf_mj.control.controllers import DistanceVectorParams

    dv = scenario.replace(["controller.kind=distance_vector"])
    robot = make_robot()
    state = vw.ViewerState(dv, robot)
    resolved = DistanceVectorParams().for_robot(robot).v_max_mps
    assert state.value(state.tunables[0]) == resolved and resolved != 1.0
    state.handle_key(vw.KEY_UP)
    assert state.scenario.controller.params.v_max_mps == pytest.approx(1.25 * resolved,
                                                                        rel=1e-5)
    blind = vw.ViewerState(dv)  # no robot: shown unset, not tuned
    assert "unset" in blind.overlay()[1]
    blind.handle_key(vw.KEY_UP)
    assert blind.policy_version == 0 and "unset" in blind.message
