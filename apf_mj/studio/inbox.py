"""Results that arrive on the session's thread, handed to a page's loop in batches: :class:`Inbox`.

Runs finish faster than a page can draw one update per run, and every update costs the browser
a redraw of its figure: what arrives while a handing-over is pending joins it, and hand-overs
are at least ``interval_s`` apart, except an urgent one (a batch's end), which goes at once.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Generic, TypeVar

__all__ = ["INTERVAL_S", "Inbox"]

T = TypeVar("T")

#: The shortest time between two hand-overs to a page, s.
INTERVAL_S = 0.2


class Inbox(Generic[T]):
    """``put(item)`` from any thread; ``handle(items)`` runs on the page's loop (through
    ``later``) with everything put since its last call, in order."""

    def __init__(self, later: Callable[[Callable[[], None]], None],
                 handle: Callable[[list[T]], None], interval_s: float = INTERVAL_S) -> None:
        self._later = later
        self._handle = handle
        self._interval_s = interval_s
        self._lock = threading.Lock()
        self._items: list[T] = []
        self._scheduled = False
        self._timer: threading.Timer | None = None
        self._last = -float("inf")

    def put(self, item: T, urgent: bool = False) -> None:
        """Add ``item``; it is handed over within ``interval_s`` (``urgent``: at once)."""
        with self._lock:
            self._items.append(item)
            if self._scheduled:
                return
            wait = 0.0 if urgent else self._last + self._interval_s - time.monotonic()
            if wait > 0:
                if self._timer is None:
                    self._timer = threading.Timer(wait, self._due)
                    self._timer.daemon = True
                    self._timer.start()
                return
            self._scheduled = True
            timer, self._timer = self._timer, None
        if timer is not None:
            timer.cancel()
        self._later(self._flush)

    def _due(self) -> None:
        with self._lock:
            self._timer = None
            if self._scheduled or not self._items:
                return
            self._scheduled = True
        self._later(self._flush)

    def _flush(self) -> None:
        with self._lock:
            items, self._items = self._items, []
            self._scheduled = False
            self._last = time.monotonic()
        if items:
            self._handle(items)

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)
