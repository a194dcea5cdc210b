"""Ctrl-C and SIGTERM held while native code calls back into Python.

A writer in Rust or C that calls a Python ``write`` (foxglove's MCAP writer) turns the
``KeyboardInterrupt`` a signal handler raises inside that call into an I/O error of its own,
logs it and goes on: the interrupt is lost and the file may miss what was being written.
:func:`held_interrupts` holds SIGINT and SIGTERM instead, and the writer's own Python loop
delivers them (:meth:`Held.check`) where the exception propagates, so the run still ends within
a moment of the signal and the file is removed, never left half-written.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["Held", "held_interrupts"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Held:
    """The signals held so far; :meth:`check` delivers them. Until :meth:`hold`, a signal is
    delivered at once, as without the block."""

    def __init__(self) -> None:
        self._handlers: dict[int, Callable[..., Any]] = {}
        self._pending: list[int] = []
        self._holding = False

    def hold(self) -> None:
        """Hold signals from now on (before native code that calls back into Python)."""
        self._holding = True

    def _hold(self, signum: int, frame: object) -> None:
        if not self._holding:
            self._handlers[signum](signum, frame)
            return
        self._pending.append(signum)

    def check(self) -> None:
        """Call the handler the first held signal had (the command line's raises
        ``KeyboardInterrupt``); nothing when none is held. Call it from Python code whose
        exception is not swallowed."""
        if self._pending:
            signum = self._pending[0]
            self._pending.clear()
            self._handlers[signum](signum, None)


@contextlib.contextmanager
def held_interrupts() -> Iterator[Held]:
    """SIGINT and SIGTERM, where their handler is a Python function, are held within the block
    once it calls :meth:`Held.hold`, and delivered at its end at the latest (and wherever it
    calls :meth:`Held.check`). Off the main thread, where no handler runs, nothing is held."""
    held = Held()
    if threading.current_thread() is not threading.main_thread():
        yield held
        return
    for signum in _SIGNALS:
        handler = signal.getsignal(signum)
        if callable(handler):
            held._handlers[signum] = handler
            signal.signal(signum, held._hold)
    try:
        yield held
    finally:
        for signum, handler in held._handlers.items():
            signal.signal(signum, handler)
        held.check()
