"""The closed loop live in MuJoCo's passive viewer, with keys to tune the gains (``apf-mj
view``, :mod:`apf_mj.cli.tools`); see docs/viewer.md.
"""

from __future__ import annotations

import contextlib
import math
import os
import queue
import sys
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any, Protocol

from apf_mj.experiments.scenario import Scenario
from apf_mj.tools.live_loop import Pacer, SwitchableController
from apf_mj.tools.viewer_shutdown import (
    RENDER_JOIN_S,
    LaunchedViewer,
    StopRequest,
    signals_as_stop,
    spare_running_window,
)
from apf_mj.tools.viewer_state import (
    KEY_BACKSPACE,
    KEY_DOWN,
    KEY_LEFT,
    KEY_MINUS,
    KEY_PLUS,
    KEY_R,
    KEY_RIGHT,
    KEY_SPACE,
    KEY_T,
    KEY_UP,
    Tunable,
    ViewerState,
    tunables_for,
)

__all__ = [
    "KEY_BACKSPACE", "KEY_DOWN", "KEY_LEFT", "KEY_MINUS", "KEY_PLUS", "KEY_R", "KEY_RIGHT",
    "KEY_SPACE", "KEY_T", "KEY_UP", "LiveSession", "StopRequest", "Tunable", "ViewerHandle",
    "ViewerState", "display_problem", "live_view", "signals_as_stop", "tunables_for",
    "why_no_window"
]

_TRAIL_WIDTH_M = 0.006
_TRAIL_Z_M = 0.004
_TRUE_RGBA = (0.1, 0.75, 0.2, 1.0)
_ESTIMATE_RGBA = (1.0, 0.55, 0.0, 1.0)
#: How often the viewer is refreshed while paused or finished, s.
_IDLE_PERIOD_S = 1.0 / 60.0
#: Shortest wall time between two syncs of the viewer, s: syncing more often than the screen
#: refreshes only makes the loop wait for the viewer's lock.
_SYNC_PERIOD_S = 1.0 / 60.0
#: How long the shutdown waits for the text thread, s.
_TEXTS_JOIN_S = 2.0


# --------------------------------------------------------------------------------------------
# The interactive loop
# --------------------------------------------------------------------------------------------


class ViewerHandle(Protocol):
    """What :class:`LiveSession` uses of ``mujoco.viewer.Handle``."""

    user_scn: Any

    def is_running(self) -> bool:
        """False once the window is closed."""

    def sync(self) -> None:
        """Copy the simulation state to the viewer."""

    def lock(self) -> Any:
        """A context manager holding the viewer's lock."""

    def set_texts(self, texts: Any) -> None:
        """Replace the text overlays."""

    def close(self) -> None:
        """Ask the render thread to close the window (it returns at once)."""


class _Closed(Exception):
    """Raised from the tick hook when the viewer window was closed."""


class _Interrupted(Exception):
    """Raised from the tick hook when a stop was requested (Ctrl-C or SIGTERM)."""


class _TextPoster:
    """Hands the overlay texts to ``viewer.set_texts`` on a thread of its own.

    ``set_texts`` waits for the viewer's render thread to take the texts (a frame, or a tenth of
    a second with software OpenGL), which must not hold up the control loop: :meth:`post` only
    stores the latest texts and the thread passes them on.
    """

    def __init__(self, viewer: ViewerHandle) -> None:
        self._viewer = viewer
        self._latest: Any = None
        self._cond = threading.Condition()
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="apf-mj-view-texts", daemon=True)
        self._thread.start()

    def post(self, texts: Any) -> None:
        """Show ``texts`` as soon as the viewer takes them (replacing any not yet shown)."""
        with self._cond:
            self._latest = texts
            self._cond.notify()

    def close(self, timeout: float = _TEXTS_JOIN_S) -> bool:
        """Stop the thread and wait for it (at most ``timeout``); False if it is still running.

        Called while the render thread still runs, so a ``set_texts`` in progress completes.
        """
        with self._cond:
            self._stop = True
            self._latest = None
            self._cond.notify()
        self._thread.join(timeout=timeout)
        return not self._thread.is_alive()

    @property
    def alive(self) -> bool:
        """Whether the thread is still running."""
        return self._thread.is_alive()

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._latest is None and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                texts, self._latest = self._latest, None
            try:
                if not self._viewer.is_running():
                    return  # no render thread to take them
                self._viewer.set_texts(texts)
            except Exception:  # noqa: BLE001 - the viewer went away under us: nothing to show
                return


class LiveSession:
    """Runs the closed loop in real time in a viewer until its window is closed.

    ``world`` and ``data`` are those the viewer shows (``launch_passive(world.model, data)``);
    ``keys`` receives the key codes of the viewer's ``key_callback`` (it runs on the viewer's
    thread, so keys are queued and applied between ticks). ``speed`` scales real time (2: twice
    as fast). ``stop`` is checked between ticks (:class:`StopRequest`: set by SIGINT / SIGTERM
    while ``apf-mj view`` runs). ``clock`` and ``sleep`` are injectable for tests.

    :meth:`run` returns only once the text thread is stopped and the viewer asked to close
    (:meth:`close`); waiting for the render thread is the caller's, who started it
    (:func:`live_view`).
    """

    def __init__(
        self,
        state: ViewerState,
        world: Any,
        data: Any,
        viewer: ViewerHandle,
        keys: queue.SimpleQueue[int],
        speed: float = 1.0,
        clock: Callable[[], float] = time.perf_counter,
        sleep: Callable[[float], None] = time.sleep,
        stop: StopRequest | None = None,
    ) -> None:
        self.state = state
        self.world = world
        self.data = data
        self.viewer = viewer
        self.keys = keys
        self.speed = speed
        self._clock = clock
        self._sleep = sleep
        self.stop = StopRequest() if stop is None else stop
        self._drawn = [0, 0]  # segments of the true and estimated trails in user_scn
        self._trails_shown = state.trails
        self._last_sync = -math.inf
        self._texts: _TextPoster | None = None
        self._posted: tuple[str, ...] = ()
        self.ticks = 0
        """Control ticks run so far, over all runs."""
        self._pacer = Pacer(speed, clock, sleep)  # simulated time to the wall clock

    def run(self) -> str:
        """Run, restart on request, and idle when a run ends, until the window closes or a stop
        is requested; then :meth:`close`.

        Returns ``"closed"`` (the window was closed) or ``"interrupted"`` (a stop requested, or a
        KeyboardInterrupt).
        """
        self._texts = _TextPoster(self.viewer)
        outcome = "closed"
        try:
            outcome = self._run_until_closed()
        except _Closed:
            outcome = "closed"
        except (_Interrupted, KeyboardInterrupt):
            outcome = "interrupted"
        finally:
            self.close()
        if self.stop.requested:
            outcome = "interrupted"
        return outcome

    def close(self) -> None:
        """Stop the text thread, then ask the viewer to close its window (idempotent).

        In that order: the text thread may be waiting for the render thread to take its texts,
        which it does only while it runs.
        """
        if self._texts is not None:
            self._texts.close()
        close = getattr(self.viewer, "close", None)
        if close is not None:
            with contextlib.suppress(Exception):  # a viewer already gone
                close()

    def _run_until_closed(self) -> str:
        while self.viewer.is_running():
            self._check_stop()
            outcome = self._run_once()
            if outcome in ("closed", "interrupted"):
                return outcome
            if outcome == "finished":
                self.state.finished = True
                self._idle_until_restart()
        return "closed"

    def _check_stop(self) -> None:
        if self.stop.requested:
            raise _Interrupted

    # --- one run ----------------------------------------------------------------------------

    def _run_once(self) -> str:
        """One run, stepped here: paused, restarted and retuned between ticks."""
        from apf_mj.control.factory import make_controller
        from apf_mj.sim.config import loop_config
        from apf_mj.sim.simulation import Simulation

        state = self.state
        state.begin_run()
        self._clear_trails()
        self.viewer.sync()  # consume the viewer's own reset (Backspace) before the start pose
        scenario = state.scenario
        sim = Simulation.from_world(self.world, loop_config(scenario), data=self.data)
        policy = SwitchableController(make_controller(scenario))
        version = state.policy_version
        self._pacer.start()
        try:
            obs = sim.reset()
            if not sim.done:
                self._reset_policy(sim, policy)
            while not sim.done:
                t = sim.t_s
                try:
                    command = policy.step(obs)
                except Exception as err:  # the controller's fault ends its run, not the viewer
                    sim.controller_failed(f"raised {type(err).__name__}: {err}")
                    break
                obs = sim.step(command).observation
                self.ticks += 1
                self._apply_keys()
                if state.policy_version != version:
                    policy.swap(make_controller(state.scenario))
                    version = state.policy_version
                self._show(t, policy.estimate)
                if not self._wait_for_next_tick(t, sim.ctrl_dt, policy):
                    return "restart"
        except KeyboardInterrupt:
            sim.interrupt()
            return "interrupted"
        if not self.viewer.is_running():
            return "closed"
        return "finished"

    @staticmethod
    def _reset_policy(sim: Any, policy: SwitchableController) -> None:
        try:
            policy.reset(sim.task)
        except Exception as err:
            sim.controller_failed(f"reset(task) raised {type(err).__name__}: {err}")

    def _wait_for_next_tick(self, t: float, ctrl_dt: float, policy: SwitchableController) -> bool:
        """Real time: sleep until the wall clock reaches the next tick's simulated time, and
        while paused; False when a restart is asked for."""
        state = self.state
        self._pacer.wait(t + ctrl_dt)
        while not state.should_step():
            if state.restart_requested:
                return False
            paused_at = self._clock()
            self._sleep(_IDLE_PERIOD_S)
            self._apply_keys()
            self._show(t, policy.estimate, record=False, force=True)
            self._pacer.shift(self._clock() - paused_at)
        return True

    def _idle_until_restart(self) -> None:
        while self.viewer.is_running():
            self._apply_keys()
            if self.state.restart_requested:
                return
            self._show(self.state.time_s, None, record=False, force=True)
            self._sleep(_IDLE_PERIOD_S)
        raise _Closed

    # --- keys and drawing -------------------------------------------------------------------

    def _apply_keys(self) -> None:
        self._check_stop()
        while True:
            try:
                key = self.keys.get_nowait()
            except queue.Empty:
                break
            self.state.handle_key(key)
        if not self.viewer.is_running():
            raise _Closed

    def _show(
        self,
        t_s: float,
        estimate: tuple[float, float] | None,
        record: bool = True,
        force: bool = False,
    ) -> None:
        """Record the tick; at most every ``_SYNC_PERIOD_S`` of wall time (or when ``force``),
        redraw the trails and the texts and sync the viewer."""
        import mujoco

        if record:
            h = self.world.handles
            adr = h.qpos_adr
            self.state.record(
                t_s, (float(self.data.qpos[adr]), float(self.data.qpos[adr + 1])), estimate
            )
        now = self._clock()
        if not force and now - self._last_sync < _SYNC_PERIOD_S:
            return
        self._last_sync = now
        with self.viewer.lock():
            self._draw_trails(mujoco)
        left, right = self.state.overlay()
        keys, does = self.state.help_text()
        texts = (left, right, keys, does)
        if self._texts is not None and texts != self._posted:
            self._posted = texts
            self._texts.post(
                [
                    (
                        mujoco.mjtFontScale.mjFONTSCALE_150,
                        mujoco.mjtGridPos.mjGRID_TOPLEFT,
                        left,
                        right,
                    ),
                    (
                        mujoco.mjtFontScale.mjFONTSCALE_100,
                        mujoco.mjtGridPos.mjGRID_BOTTOMLEFT,
                        keys,
                        does,
                    ),
                ]
            )
        self.viewer.sync()

    def _clear_trails(self) -> None:
        scn = self.viewer.user_scn
        if scn is not None:
            with self.viewer.lock():
                scn.ngeom = 0
        self._drawn = [0, 0]

    def _draw_trails(self, mujoco: Any) -> None:
        """Append the trail segments not yet in ``user_scn`` (all of them after a toggle)."""
        scn = self.viewer.user_scn
        if scn is None:
            return
        trails = (
            (self.state.true_trail, _TRUE_RGBA),
            (self.state.estimate_trail, _ESTIMATE_RGBA),
        )
        stale = any(
            drawn > max(0, len(trail) - 1)
            for drawn, (trail, _) in zip(self._drawn, trails, strict=True)
        )
        if self.state.trails != self._trails_shown or stale:
            scn.ngeom = 0
            self._drawn = [0, 0]
            self._trails_shown = self.state.trails
        if not self.state.trails:
            return
        import numpy as np

        eye = np.eye(3).reshape(-1)
        zero = np.zeros(3)
        for k, (trail, rgba) in enumerate(trails):
            colour = np.array(rgba, dtype=np.float32)
            for i in range(self._drawn[k], len(trail) - 1):
                if scn.ngeom >= scn.maxgeom:
                    return
                geom = scn.geoms[scn.ngeom]
                mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, zero, zero, eye, colour)
                (ax, ay), (bx, by) = trail[i], trail[i + 1]
                mujoco.mjv_connector(
                    geom,
                    mujoco.mjtGeom.mjGEOM_CAPSULE,
                    _TRAIL_WIDTH_M,
                    np.array([ax, ay, _TRAIL_Z_M]),
                    np.array([bx, by, _TRAIL_Z_M]),
                )
                scn.ngeom += 1
                self._drawn[k] = i + 1


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------


def display_problem(
    environ: Mapping[str, str] | None = None, platform: str | None = None
) -> str | None:
    """Why no window can be opened here (e.g. ``"DISPLAY is not set"``), or None."""
    env = os.environ if environ is None else environ
    plat = sys.platform if platform is None else platform
    if plat.startswith(("win", "darwin")) or plat == "cygwin":
        return None
    if not env.get("DISPLAY") and not env.get("WAYLAND_DISPLAY"):
        return "DISPLAY is not set"
    return None


def _open_display() -> str | None:
    """Initialise GLFW once here to learn whether the display answers; the reason if not."""
    import warnings

    try:
        import glfw
    except ImportError:
        return "the glfw package is not installed"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            ok = glfw.init()
        except Exception as err:  # noqa: BLE001 - glfw raises its own error classes
            return f"GLFW could not start: {err}"
    if not ok:
        where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or "?"
        return f"GLFW could not open the display {where!r}"
    return None


def why_no_window() -> str | None:
    """Why no viewer window can be opened here (no display, no GLFW, a display that does not
    answer), or None."""
    return display_problem() or _open_display()


def live_view(scenario: Scenario, world: Any, speed: float = 1.0,
              warn: Callable[[str], None] = lambda line: None,
              ignore_late_signals: bool = True) -> str:
    """Open the viewer on ``world`` (built for ``scenario``) and run the closed loop live until
    the window is closed: ``"closed"``, or ``"interrupted"`` after Ctrl-C (SIGINT) or SIGTERM;
    either way only once the viewer's render thread has closed its window (see the module's
    "Shutdown").

    After a signal, SIGINT and SIGTERM stay ignored (``SIG_IGN``), so that a second Ctrl-C
    cannot end the exiting process by KeyboardInterrupt or by the signal;
    ``ignore_late_signals=False`` (a caller that goes on) puts the previous handlers back.
    Raises :class:`~apf_mj.errors.UsageError` when the viewer cannot be opened.
    """
    import mujoco
    import mujoco.viewer

    from apf_mj.errors import UsageError

    data = mujoco.MjData(world.model)
    keys: queue.SimpleQueue[int] = queue.SimpleQueue()
    from apf_mj.sim.simulation import robot_info

    state = ViewerState(scenario, robot_info(world))
    outcome = "closed"
    # from before the window opens until its render thread has ended, SIGINT and SIGTERM only
    # set the flag: nothing is raised while the viewer starts, runs or shuts down
    with signals_as_stop(StopRequest(), keep_after_stop=ignore_late_signals) as stop:
        try:
            viewer = LaunchedViewer(
                lambda: mujoco.viewer.launch_passive(
                    world.model,
                    data,
                    key_callback=keys.put,
                    show_left_ui=False,
                    show_right_ui=False,
                )
            )
        except RuntimeError as err:  # macOS without mjpython
            raise UsageError(f"cannot open the viewer: {err}") from None
        try:
            _frame_world(viewer.handle, scenario)
            session = LiveSession(state, world, data, viewer.handle, keys, speed=speed, stop=stop)
            outcome = session.run()  # stops the text thread and closes the handle on its way out
        finally:
            if not viewer.close():
                spare_running_window()
                warn(f"the viewer did not close its window in {RENDER_JOIN_S:g} s")
    return "interrupted" if outcome == "interrupted" or stop.requested else "closed"


def _frame_world(viewer: Any, scenario: Scenario) -> None:
    """Point the free camera at the middle of start and goal, from above and behind."""
    with viewer.lock():
        cam = viewer.cam
        cx = 0.5 * (scenario.start.x_m + scenario.goal.x_m)
        cy = 0.5 * (scenario.start.y_m + scenario.goal.y_m)
        span = math.hypot(
            scenario.goal.x_m - scenario.start.x_m, scenario.goal.y_m - scenario.start.y_m
        )
        cam.lookat[:] = (cx, cy, 0.0)
        cam.distance = max(1.0, 1.6 * span)
        cam.elevation = -55.0
        cam.azimuth = 90.0
