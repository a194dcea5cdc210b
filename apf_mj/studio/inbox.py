"""Results that arrive on the session's thread, handed to a page's loop in batches: :class:`Inbox`.

Runs finish faster than a page can draw one update per run, so what arrives while a drawing is
pending joins it: one update per turn of the page's loop, however many runs came meanwhile.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Generic, TypeVar

__all__ = ["Inbox"]

T = TypeVar("T")


class Inbox(Generic[T]):
    """``put(item)`` from any thread; ``handle(items)`` runs on the page's loop (through
    ``later``) with everything put since its last call, in order."""

    def __init__(self, later: Callable[[Callable[[], None]], None],
                 handle: Callable[[list[T]], None]) -> None:
        self._later = later
        self._handle = handle
        self._lock = threading.Lock()
        self._items: list[T] = []
        self._scheduled = False

    def put(self, item: T) -> None:
        """Add ``item``; the next turn of the page's loop hands it over."""
        with self._lock:
            self._items.append(item)
            if self._scheduled:
                return
            self._scheduled = True
        self._later(self._flush)

    def _flush(self) -> None:
        with self._lock:
            items, self._items = self._items, []
            self._scheduled = False
        if items:
            self._handle(items)

    def __len__(self) -> int:
        with self._lock:
            return len(self._items)
