"""The watchdog of a run: a controller step that hangs, or a run that overruns its wall-clock
budget, ends the run as ``controller_timeout`` instead of blocking the command.

:func:`~apf_mj.sim.driver.run_simulation` arms a :class:`Watchdog` for the length of a run. A
thread of its own looks at the run every :data:`POLL_S` seconds; the driver marks when a
controller call begins and ends (two attribute writes a tick). When one call has lasted
longer than ``step_timeout_s``, or the run longer than ``wall_timeout_s`` of wall-clock time,
the thread raises :class:`ControllerTimeout` in the controller's thread: through a signal in
the main thread (so that ``time.sleep`` and other blocking calls end too), through
``PyThreadState_SetAsyncExc`` elsewhere (Python code only). The driver turns it into the
failure ``controller_timeout`` naming the tick, and the outputs are written as for any run.

A controller stuck in native code that never lets go of the GIL cannot be stopped from inside
its process; for that case the watchdog publishes a :class:`Heartbeat` in shared memory, and
the process that started the run (a sweep's pool, ``apf-mj run``'s worker) kills the worker
whose heartbeat has stopped and records the timeout itself. See docs/reliability.md.
"""

from __future__ import annotations

import ctypes
import math
import multiprocessing
import signal
import threading
import time
from typing import Any

__all__ = ["ControllerTimeout", "Heartbeat", "POLL_S", "Watchdog", "HARD_GRACE_S",
           "hard_budget_s", "hung_summary", "wall_budget_s"]

#: How often the watchdog thread looks at the run, s (also the heartbeat's period).
POLL_S = 0.1

#: How long past ``step_timeout_s`` a stalled heartbeat is left before the worker is killed, s.
HARD_GRACE_S = 5.0

#: The signal that interrupts the main thread (restored to its previous handler after the run).
_SIGNAL = signal.SIGUSR2


def wall_budget_s(duration_s: float, wall_timeout_s: float | None) -> float:
    """A run's wall-clock budget: ``wall_timeout_s`` when set, else 60 s plus ten times the
    simulated ``duration_s`` (a run may go ten times slower than real time)."""
    if wall_timeout_s is not None:
        return float(wall_timeout_s)
    return 60.0 + 10.0 * float(duration_s)


class ControllerTimeout(BaseException):
    """Raised in a controller call that overran its limit (a ``BaseException``, so that a
    controller's own ``except Exception`` does not swallow it)."""


class Heartbeat:
    """Shared memory a run's watchdog writes and its parent process reads: whether a run is
    armed, when the watchdog thread last ran (``time.monotonic``, shared by all processes), the
    controller calls so far and the step limit. Made before the worker is forked."""

    _ARMED, _BEAT, _TICK, _LIMIT = range(4)

    def __init__(self) -> None:
        self._cells = multiprocessing.RawArray(ctypes.c_double, 4)

    def arm(self, step_timeout_s: float) -> None:
        """A run begins (in the worker)."""
        cells = self._cells
        cells[self._LIMIT] = step_timeout_s
        cells[self._BEAT] = time.monotonic()
        cells[self._TICK] = 0
        cells[self._ARMED] = 1.0

    def beat(self) -> None:
        """The watchdog thread ran (in the worker)."""
        self._cells[self._BEAT] = time.monotonic()

    def disarm(self) -> None:
        """The run is over (in the worker)."""
        self._cells[self._ARMED] = 0.0

    def stalled_s(self) -> float:
        """How long past its step limit plus :data:`HARD_GRACE_S` an armed run's heartbeat
        has been silent (in the parent); <= 0 while all is well."""
        cells = self._cells
        if cells[self._ARMED] == 0.0:
            return -math.inf
        return time.monotonic() - cells[self._BEAT] - cells[self._LIMIT] - HARD_GRACE_S

    @property
    def tick(self) -> int:
        """The control tick whose controller call began last (the driver sets it): the hung
        one."""
        return int(self._cells[self._TICK])

    @tick.setter
    def tick(self, value: int) -> None:
        self._cells[self._TICK] = value


class Watchdog:
    """Limits on one run's controller: ``step_timeout_s`` for a single call,
    ``wall_timeout_s`` for the whole run (see :func:`wall_budget_s`)."""

    def __init__(self, step_timeout_s: float = 10.0, wall_timeout_s: float = math.inf,
                 heartbeat: Heartbeat | None = None, wall_default: bool = False) -> None:
        self.step_timeout_s = float(step_timeout_s)
        self.wall_timeout_s = float(wall_timeout_s)
        self.heartbeat = heartbeat
        self.wall_default = wall_default
        """True: ``wall_timeout_s`` is the default budget (the scenario left it unset)."""
        self.calls = 0
        """Controller calls begun so far (the driver counts them)."""
        self.busy = False
        """True while a controller call is running."""
        self.verdict: str | None = None
        """None, or why the run must end: the text of its ``controller_timeout``."""
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._target = 0
        self._previous: Any = None
        self._signalled = False

    # --- the driver's side ---

    def start(self) -> None:
        """Arm for a run (in the thread that runs the controller)."""
        self.calls = 0
        self.busy = False
        self.verdict = None
        self._stop.clear()
        self._target = threading.get_ident()
        self._signalled = threading.current_thread() is threading.main_thread()
        if self._signalled:
            self._previous = signal.signal(_SIGNAL, self._on_signal)
        if self.heartbeat is not None:
            self.heartbeat.arm(self.step_timeout_s)
        self._thread = threading.Thread(target=self._watch, name="apf-mj-watchdog", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Disarm (the run is over); nothing is raised after this returns."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._signalled:
            signal.signal(_SIGNAL, self._previous)
            self._signalled = False
        if self.heartbeat is not None:
            self.heartbeat.disarm()

    # --- the watchdog's thread ---

    def _watch(self) -> None:
        began = time.monotonic()
        seen = -1
        since = began
        last_shot = -math.inf
        while not self._stop.wait(POLL_S):
            now = time.monotonic()
            calls = self.calls
            if self.heartbeat is not None:
                self.heartbeat.beat()
            if calls != seen:
                seen = calls
                since = now
            if self.verdict is None:
                if self.busy and now - since > self.step_timeout_s:
                    self.verdict = (f"took longer than sim.step_timeout_s = "
                                    f"{self.step_timeout_s:g} s over one step")
                elif now - began > self.wall_timeout_s:
                    self.verdict = (f"was stopped as the run passed its wall-clock budget "
                                    f"({self._wall_text()})")
            if self.verdict is not None and self.busy and now - last_shot >= 1.0:
                last_shot = now  # again each second, in case the controller swallows it
                self._interrupt()

    def _wall_text(self) -> str:
        if self.wall_default:
            return (f"{self.wall_timeout_s:g} s, 60 s plus ten times duration_s; "
                    f"sim.wall_timeout_s sets it")
        return f"sim.wall_timeout_s = {self.wall_timeout_s:g} s"

    def _interrupt(self) -> None:
        if self._signalled:
            signal.pthread_kill(self._target, _SIGNAL)
        else:
            ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(self._target),
                                                       ctypes.py_object(ControllerTimeout))

    def _on_signal(self, signum: int, frame: Any) -> None:
        if self.busy and self.verdict is not None:
            raise ControllerTimeout(self.verdict)


def hung_summary(scenario: Any, tick: int | None, wall_time_s: float) -> dict[str, Any]:
    """The ``summary.json`` content of a run whose worker was killed because its controller hung
    where the watchdog could not stop it (native code holding the GIL): the failure
    ``controller_timeout`` naming the tick (None: not known, a Ray worker), and no figures
    (null), since the run's state died with the worker."""
    from apf_mj.sim.summary import SUMMARY_KEYS

    s = scenario.sim
    if tick is None:
        where = "the controller hung"
        silence = (f"no result within the run's wall-clock budget of "
                   f"{wall_budget_s(scenario.duration_s, s.wall_timeout_s):g} s plus "
                   f"sim.step_timeout_s = {s.step_timeout_s:g} s and {HARD_GRACE_S:g} s")
    else:
        where = (f"the controller hung at tick {tick} "
                 f"(t = {tick * s.substeps * s.physics_dt_s:.2f} s)")
        silence = (f"no sign of life for sim.step_timeout_s = {s.step_timeout_s:g} s plus "
                   f"{HARD_GRACE_S:g} s")
    out: dict[str, Any] = dict.fromkeys(SUMMARY_KEYS)
    out.update(
        reached=False, passed=False, wall_time_s=wall_time_s, events=[],
        scenario=scenario.to_dict(), controller=scenario.controller.kind,
        failure={"code": "controller_timeout",
                 "text": f"{where} where the watchdog could not stop it (native code): "
                         f"{silence}, so its process was killed; the run's figures died with "
                         f"it"})
    return out


def hard_budget_s(scenario: Any) -> float:
    """How long a parent that cannot see a run's heartbeat (a Ray worker) waits for its result
    before it kills the worker: the wall-clock budget, one step's limit and the grace."""
    s = scenario.sim
    return wall_budget_s(scenario.duration_s, s.wall_timeout_s) + s.step_timeout_s + HARD_GRACE_S
