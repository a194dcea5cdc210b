"""How ``apf-mj view`` stops: signals as a flag, and the viewer's render thread waited for.

MuJoCo's passive viewer draws on a render thread of its own, which owns the window and its
OpenGL context and destroys them when it ends. ``apf-mj view`` used to return (and the process
to exit, terminating GLFW at exit) while that thread was still drawing, after a
KeyboardInterrupt raised wherever the main thread happened to be: ``GLXBadDrawable`` and a
segmentation fault. So, while the viewer is open, SIGINT and SIGTERM only set a flag
(:class:`StopRequest`, installed by :func:`signals_as_stop`) that the loop checks between ticks,
and the shutdown waits for the render thread (:class:`LaunchedViewer`) before returning.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

__all__ = ["RENDER_JOIN_S", "LaunchedViewer", "StopRequest", "signals_as_stop",
           "spare_running_window"]

#: How long the shutdown waits for the render thread to close its window, s.
RENDER_JOIN_S = 10.0


class StopRequest:
    """A stop asked for by a signal: the handler of SIGINT and SIGTERM while the viewer is open.

    Calling it (as a signal handler: ``stop(signum, frame)``) only sets :attr:`requested`; the
    loop checks it between ticks and ends the session. Nothing is raised in the frame the signal
    interrupted, so it cannot land inside a sync, with the viewer's lock held, or in the middle
    of the shutdown.
    """

    def __init__(self) -> None:
        self.requested = False
        self.signum: int | None = None

    def __call__(self, signum: int | None = None, frame: object = None) -> None:
        # only plain assignments: a signal handler must not take a lock the main thread may hold
        self.requested = True
        if self.signum is None:
            self.signum = signum


@contextlib.contextmanager
def signals_as_stop(
    stop: StopRequest,
    signums: tuple[int, ...] = (signal.SIGINT, signal.SIGTERM),
    keep_after_stop: bool = False,
) -> Iterator[StopRequest]:
    """While inside, the signals ``signums`` only call ``stop`` (which sets a flag) instead of
    their handlers (``apf-mj``'s SIGTERM handler and Python's SIGINT one raise
    KeyboardInterrupt wherever the main thread is); on the way out the handlers are put back,
    unless ``keep_after_stop`` and a stop was requested: then the signals are left ignored
    (``SIG_IGN``, which Python keeps through its finalisation, where it resets a handler of its
    own to the default action), so a second Ctrl-C while the process exits neither raises in
    its exit nor kills it.

    A signal that is ignored (``SIG_IGN``, as in a background job of a script) stays ignored.
    Outside the main thread, where no handler can be set, nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous: dict[int, Any] = {}
    try:
        for signum in signums:
            handler = signal.getsignal(signum)
            if handler is signal.SIG_IGN:
                continue
            previous[signum] = handler
            signal.signal(signum, stop)
        yield stop
    finally:
        for signum, handler in previous.items():
            if keep_after_stop and stop.requested:
                handler = signal.SIG_IGN
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)


class LaunchedViewer:
    """A passive viewer's handle and the threads that launching it started: the render thread,
    which owns the window and its OpenGL context, and its loader thread.

    ``launch_passive`` keeps its render thread to itself, so the threads are those that were
    not running before ``launch()`` and are after it.
    """

    def __init__(self, launch: Callable[[], Any]) -> None:
        before = set(threading.enumerate())
        self.handle = launch()
        self.threads = [
            thread
            for thread in threading.enumerate()
            if thread not in before and thread is not threading.current_thread()
        ]

    def close(self, timeout: float = RENDER_JOIN_S) -> bool:
        """Ask the render thread to close the window and wait (at most ``timeout``) until it
        has, and destroyed its window and context; False if a thread is still running."""
        with contextlib.suppress(Exception):  # a window closed already: its viewer is gone
            self.handle.close()
        deadline = time.monotonic() + timeout
        for thread in self.threads:
            thread.join(max(0.0, deadline - time.monotonic()))
        return not any(thread.is_alive() for thread in self.threads)


def spare_running_window() -> None:
    """The render thread did not stop: do not terminate GLFW under it at exit (``mujoco.viewer``
    registers ``glfw.terminate`` with atexit), which would destroy its window mid-frame."""
    import atexit

    with contextlib.suppress(ImportError):
        import glfw

        atexit.unregister(glfw.terminate)
