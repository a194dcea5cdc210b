"""``apf-mj view`` shuts down cleanly without a display: a stop (the flag SIGINT / SIGTERM set)
ends the session between ticks, the text thread is stopped and the handle closed, the render
thread is waited for, and ``view_command`` maps the outcomes to 130 (a signal) and 0 (the
window closed). A stand-in handle plays the viewer; real signals are sent to this process."""

from __future__ import annotations

import contextlib
import os
import queue
import signal
import threading
import time

import mujoco
import mujoco.viewer
import numpy as np
import pytest

from apf_mj.cli.tools import view_command
from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim.scene import WorldCache
from apf_mj.tools import viewer as vw

ENV1 = "scenarios/paper_b_env1.toml"

main_thread_only = pytest.mark.skipif(
    threading.current_thread() is not threading.main_thread(),
    reason="signal handlers can only be set in the main thread",
)


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(ENV1, ["duration_s=3"])


@pytest.fixture
def saved_signals():
    """Put SIGINT's and SIGTERM's handlers back after the test, whatever it left."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield saved
    for signum, handler in saved.items():
        signal.signal(signum, signal.SIG_DFL if handler is None else handler)


class FakeCamera:
    def __init__(self):
        self.lookat = np.zeros(3)
        self.distance = 1.0
        self.elevation = 0.0
        self.azimuth = 0.0


class FakeViewer:
    """The handle's methods; at given sync counts presses a key, closes the window, requests a
    stop (``"stop"``: what the signal handler does), sends a real signal to this process
    (``signal.SIGINT`` ...) or raises KeyboardInterrupt (``"raise"``)."""

    def __init__(self, model, data, keys, script, stop=None):
        self.user_scn = mujoco.MjvScene(model, 2000)
        self.cam = FakeCamera()
        self.data = data
        self.keys = keys
        self.script = dict(script)
        self.stop = stop
        self.syncs = 0
        self.running = True
        self.closes = 0
        self.texts = []

    def is_running(self):
        return self.running

    def sync(self):
        self.syncs += 1
        action = self.script.get(self.syncs)
        if action == "close":
            self.running = False
        elif action == "stop":
            self.stop()
        elif action == "raise":
            raise KeyboardInterrupt
        elif isinstance(action, signal.Signals):
            os.kill(os.getpid(), action)
        elif action is not None:
            self.keys.put(action)

    def lock(self):
        return contextlib.nullcontext()

    def set_texts(self, texts):
        self.texts.append(texts)

    def close(self):
        self.closes += 1
        self.running = False


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def now(self):
        return self.t

    def sleep(self, seconds):
        self.t += max(0.0, seconds)


def _world(scenario):
    return WorldCache().get(
        scenario.robot,
        scenario.obstacles,
        (scenario.goal.x_m, scenario.goal.y_m),
        scenario.goal.tolerance_m,
    )


def _session(scenario, script):
    world = _world(scenario)
    data = mujoco.MjData(world.model)
    keys: queue.SimpleQueue[int] = queue.SimpleQueue()
    stop = vw.StopRequest()
    viewer = FakeViewer(world.model, data, keys, script, stop)
    clock = FakeClock()
    session = vw.LiveSession(
        vw.ViewerState(scenario), world, data, viewer, keys,
        clock=clock.now, sleep=clock.sleep, stop=stop,
    )
    return session, viewer


def _texts_stopped(session):
    return session._texts is not None and not session._texts.alive


# --- LiveSession -----------------------------------------------------------------------------


def test_a_stop_during_a_run_ends_it_between_ticks_and_closes_everything(scenario):
    session, viewer = _session(scenario, {40: "stop"})
    assert session.run() == "interrupted"
    assert viewer.syncs == 40  # no sync after the stop: it ended at the next tick's check
    assert session.state.runs == 1 and not session.state.finished
    assert viewer.closes == 1 and not viewer.is_running()
    assert _texts_stopped(session)


def test_a_stop_while_paused_or_finished_ends_the_session(scenario):
    from apf_mj.tools.viewer_state import KEY_SPACE

    session, viewer = _session(scenario, {20: KEY_SPACE, 30: "stop"})
    assert session.run() == "interrupted"
    assert session.state.paused and viewer.closes == 1 and _texts_stopped(session)

    session, viewer = _session(scenario, {600: "stop"})  # the run has ended by then
    assert session.run() == "interrupted"
    assert session.state.finished and viewer.closes == 1 and _texts_stopped(session)


def test_a_keyboard_interrupt_inside_the_loop_is_an_interrupt_too(scenario):
    session, viewer = _session(scenario, {25: "raise"})
    assert session.run() == "interrupted"
    assert viewer.closes == 1 and _texts_stopped(session)


def test_closing_the_window_ends_the_session_as_closed(scenario):
    session, viewer = _session(scenario, {40: "close"})
    assert session.run() == "closed"
    assert viewer.syncs == 40
    assert _texts_stopped(session)
    session.close()  # idempotent
    assert not viewer.is_running()


def test_the_text_thread_stops_even_when_the_viewer_is_gone():
    class Gone:
        def is_running(self):
            return False

        def set_texts(self, texts):
            raise AssertionError("no render thread to take them")

    poster = vw._TextPoster(Gone())
    poster.post("texts")
    assert poster.close(timeout=2.0)


# --- signals and the render thread ------------------------------------------------------------


@main_thread_only
def test_signals_only_set_the_flag_and_the_handlers_come_back(saved_signals):
    stop = vw.StopRequest()
    with vw.signals_as_stop(stop):
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.01)  # the handler runs between bytecodes: it raised nothing
        assert stop.requested and stop.signum == signal.SIGINT
    assert signal.getsignal(signal.SIGINT) is saved_signals[signal.SIGINT]
    assert signal.getsignal(signal.SIGTERM) is saved_signals[signal.SIGTERM]


@main_thread_only
@pytest.mark.usefixtures("saved_signals")
def test_after_a_stop_late_signals_can_stay_ignored():
    stop = vw.StopRequest()
    with vw.signals_as_stop(stop, keep_after_stop=True):
        pass
    assert signal.getsignal(signal.SIGINT) is not signal.SIG_IGN  # no stop: put back
    with vw.signals_as_stop(stop, keep_after_stop=True):
        stop(signal.SIGINT, None)
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
    os.kill(os.getpid(), signal.SIGINT)  # ignored
    os.kill(os.getpid(), signal.SIGTERM)


@main_thread_only
@pytest.mark.usefixtures("saved_signals")
def test_an_ignored_signal_stays_ignored():
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with vw.signals_as_stop(vw.StopRequest()):
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        assert isinstance(signal.getsignal(signal.SIGTERM), vw.StopRequest)
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN


class _RenderThread:
    """Plays launch_passive: starts a thread that runs until the handle is closed."""

    def __init__(self, handle, ends=True):
        self.handle = handle
        self.ends = ends
        self.exited = threading.Event()
        self.thread = None

    def __call__(self):
        def render_loop():
            while self.handle.is_running() or not self.ends:
                if self.exited.wait(0.005):
                    return
            time.sleep(0.05)  # destroying the window takes a while
            self.exited.set()

        self.thread = threading.Thread(target=render_loop, daemon=True)
        self.thread.start()
        return self.handle


def test_closing_the_launched_viewer_waits_for_its_render_thread():
    handle = FakeViewer.__new__(FakeViewer)
    handle.running, handle.closes = True, 0
    launch = _RenderThread(handle)
    launched = vw.LaunchedViewer(launch)
    assert launched.handle is handle and launched.threads == [launch.thread]
    assert launched.close(timeout=5.0)
    assert launch.exited.is_set() and not launch.thread.is_alive() and handle.closes == 1


def test_a_render_thread_that_does_not_stop_is_reported():
    handle = FakeViewer.__new__(FakeViewer)
    handle.running, handle.closes = True, 0
    launch = _RenderThread(handle, ends=False)
    launched = vw.LaunchedViewer(launch)
    assert not launched.close(timeout=0.05)
    launch.exited.set()
    launch.thread.join(2.0)


# --- view_command ----------------------------------------------------------------------------


@pytest.fixture
def fake_display(monkeypatch):
    """``view_command`` against a stand-in viewer: the display checks pass, and
    ``launch_passive`` returns a FakeViewer (playing the given script) whose render thread runs
    until it is closed. Yields a dict that receives the viewer and its launcher."""
    opened: dict = {"script": {}}

    def launch_passive(model, data, *, key_callback=None, show_left_ui=True, show_right_ui=True):
        viewer = FakeViewer(model, data, _KeyPut(key_callback), opened["script"])
        launch = _RenderThread(viewer)
        opened["viewer"], opened["launch"] = viewer, launch
        return launch()

    monkeypatch.setattr(vw, "display_problem", lambda: None)
    monkeypatch.setattr(vw, "_open_display", lambda: None)
    monkeypatch.setattr(mujoco.viewer, "launch_passive", launch_passive)
    return opened


class _KeyPut:
    def __init__(self, put):
        self.put = put


def _view(**kwargs):
    kwargs.setdefault("ignore_late_signals", False)
    return view_command(ENV1, ["duration_s=2"], speed=100.0, **kwargs)


@main_thread_only
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_view_command_exits_130_on_a_signal_after_the_render_thread_ended(
    fake_display, saved_signals, signum
):
    fake_display["script"] = {30: signum}
    assert _view() == 130
    viewer, launch = fake_display["viewer"], fake_display["launch"]
    assert viewer.syncs == 30 and viewer.closes >= 1
    assert launch.exited.is_set() and not launch.thread.is_alive()
    assert signal.getsignal(signal.SIGINT) is saved_signals[signal.SIGINT]
    assert signal.getsignal(signal.SIGTERM) is saved_signals[signal.SIGTERM]


@main_thread_only
@pytest.mark.usefixtures("saved_signals")
def test_view_command_exits_0_when_the_window_is_closed(fake_display):
    fake_display["script"] = {30: "close"}
    assert _view() == 0
    launch = fake_display["launch"]
    assert launch.exited.is_set() and not launch.thread.is_alive()


@main_thread_only
@pytest.mark.usefixtures("saved_signals")
def test_view_command_ignores_signals_after_an_interrupt_by_default(fake_display):
    fake_display["script"] = {10: signal.SIGINT}
    assert _view(ignore_late_signals=True) == 130
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN


@main_thread_only
@pytest.mark.usefixtures("saved_signals")
def test_apf_mj_view_exits_130_on_sigterm(fake_display):
    from apf_mj.cli import main

    fake_display["script"] = {30: signal.SIGTERM}
    assert main(["view", ENV1, "--set", "duration_s=2", "--speed", "100"]) == 130
    assert not fake_display["launch"].thread.is_alive()
