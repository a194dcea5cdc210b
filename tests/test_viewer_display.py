"""``apf-mj view`` for real, under a virtual X display (Xvfb) with GLFW: Ctrl-C (SIGINT) and
SIGTERM end it with exit status 130, closing its window with 0, never by a signal (the viewer's
render thread used to be still drawing when the process exited: ``GLXBadDrawable`` and a
segmentation fault). Skipped where Xvfb is not installed (``apt-get install xvfb``)."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ENV1 = "scenarios/paper_b_env1.toml"
ROOT = Path(__file__).resolve().parent.parent

pytestmark = [
    pytest.mark.skipif(
        shutil.which("Xvfb") is None, reason="needs Xvfb (apt-get install xvfb) for a display"
    ),
    pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Xvfb runs on Linux"),
]


@pytest.fixture(scope="module")
def display():
    """A private Xvfb server; its ``DISPLAY`` (e.g. ``":3"``)."""
    read, write = os.pipe()
    server = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    with os.fdopen(read) as answer:
        number = answer.readline().strip()  # written once the server accepts clients
    if not number:
        server.kill()
        server.wait()
        pytest.skip("Xvfb did not start")
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


def _command() -> list[str]:
    script = Path(sys.executable).with_name("apf-mj")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", "apf_mj.cli"]


def _default_sigint() -> None:
    # a child inherits an ignored SIGINT (e.g. pytest run as a background job of a script)
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class _View:
    """``apf-mj view ENV1 --speed 4`` on ``display``, started and waited for until its window is
    up and the loop has run a while."""

    def __init__(self, display: str) -> None:
        self.display = display
        env = dict(os.environ, DISPLAY=display, MUJOCO_GL="glfw", PYTHONFAULTHANDLER="1")
        env.pop("WAYLAND_DISPLAY", None)
        self.process = subprocess.Popen(
            [*_command(), "view", ENV1, "--speed", "4"],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            preexec_fn=_default_sigint,
        )

    def wait_for_window(self, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                _, err = self.process.communicate()
                text = err.decode(errors="replace")
                if self.process.returncode == 2 and "needs a display" in text:
                    pytest.skip(f"no OpenGL window on Xvfb here: {text.strip()}")
                pytest.fail(f"apf-mj view ended before its window opened: {text}")
            if _mujoco_windows(self.display):
                time.sleep(1.0)  # the loop is running by now
                return
            time.sleep(0.1)
        self.process.kill()
        pytest.fail("the viewer's window did not open")

    def finish(self, timeout: float = 30.0) -> tuple[int, str]:
        try:
            _, err = self.process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.process.send_signal(signal.SIGABRT)  # faulthandler prints every thread
            _, err = self.process.communicate()
            pytest.fail(f"apf-mj view did not end: {err.decode(errors='replace')}")
        return self.process.returncode, err.decode(errors="replace")


# --- a window manager's close button, in Xlib ------------------------------------------------


class _ClientMessage(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("serial", ctypes.c_ulong),
        ("send_event", ctypes.c_int),
        ("display", ctypes.c_void_p),
        ("window", ctypes.c_ulong),
        ("message_type", ctypes.c_ulong),
        ("format", ctypes.c_int),
        ("data", ctypes.c_long * 5),
    ]


class _XEvent(ctypes.Union):
    _fields_ = [("xclient", _ClientMessage), ("pad", ctypes.c_long * 24)]


def _xlib():
    name = ctypes.util.find_library("X11")
    if name is None:
        return None
    x = ctypes.CDLL(name)
    ulong_p = ctypes.POINTER(ctypes.c_ulong)
    x.XOpenDisplay.restype = ctypes.c_void_p
    x.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x.XDefaultRootWindow.restype = ctypes.c_ulong
    x.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
    x.XQueryTree.argtypes = [
        ctypes.c_void_p, ctypes.c_ulong, ulong_p, ulong_p,
        ctypes.POINTER(ulong_p), ctypes.POINTER(ctypes.c_uint),
    ]
    x.XFetchName.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.POINTER(ctypes.c_char_p)]
    x.XInternAtom.restype = ctypes.c_ulong
    x.XInternAtom.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
    x.XSendEvent.argtypes = [
        ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_long, ctypes.c_void_p,
    ]
    x.XFlush.argtypes = [ctypes.c_void_p]
    x.XCloseDisplay.argtypes = [ctypes.c_void_p]
    x.XFree.argtypes = [ctypes.c_void_p]
    return x


def _windows_named(x, dpy, part: bytes) -> list[int]:
    found: list[int] = []
    pending = [x.XDefaultRootWindow(dpy)]
    while pending:
        win = pending.pop()
        name = ctypes.c_char_p()
        if x.XFetchName(dpy, win, ctypes.byref(name)) and name.value is not None:
            if part in name.value:
                found.append(win)
        root, parent = ctypes.c_ulong(), ctypes.c_ulong()
        children, count = ctypes.POINTER(ctypes.c_ulong)(), ctypes.c_uint()
        if x.XQueryTree(dpy, win, ctypes.byref(root), ctypes.byref(parent),
                        ctypes.byref(children), ctypes.byref(count)):
            pending.extend(children[i] for i in range(count.value))
            if children:
                x.XFree(children)
    return found


def _with_display(display: str, use):
    x = _xlib()
    if x is None:
        pytest.skip("needs libX11 to find and close the window")
    dpy = x.XOpenDisplay(display.encode())
    if not dpy:
        pytest.fail(f"cannot open the display {display}")
    try:
        return use(x, dpy)
    finally:
        x.XCloseDisplay(dpy)


def _mujoco_windows(display: str) -> list[int]:
    return _with_display(display, lambda x, dpy: _windows_named(x, dpy, b"MuJoCo"))


def _close_mujoco_windows(display: str) -> int:
    """Send WM_DELETE_WINDOW to the viewer's window, as a window manager's close button does."""

    def close(x, dpy):
        protocols = x.XInternAtom(dpy, b"WM_PROTOCOLS", 0)
        delete = x.XInternAtom(dpy, b"WM_DELETE_WINDOW", 0)
        windows = _windows_named(x, dpy, b"MuJoCo")
        for win in windows:
            event = _XEvent()
            event.xclient.type = 33  # ClientMessage
            event.xclient.window = win
            event.xclient.message_type = protocols
            event.xclient.format = 32
            event.xclient.data[0] = delete
            x.XSendEvent(dpy, win, 0, 0, ctypes.byref(event))
        x.XFlush(dpy)
        return len(windows)

    return _with_display(display, close)


# --- the tests -------------------------------------------------------------------------------


def _assert_clean(code: int, err: str, expected: int) -> None:
    assert "Segmentation" not in err and "GLXBadDrawable" not in err, err
    assert "Fatal Python error" not in err and "Traceback" not in err, err
    assert code == expected, f"exit status {code}, expected {expected}: {err}"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_ends_the_viewer_with_130(display, signum):
    view = _View(display)
    view.wait_for_window()
    view.process.send_signal(signum)
    code, err = view.finish()
    _assert_clean(code, err, 130)


def test_ctrl_c_pressed_again_during_the_shutdown_is_ignored(display):
    view = _View(display)
    view.wait_for_window()
    for _ in range(6):
        view.process.send_signal(signal.SIGINT)
        time.sleep(0.05)
    code, err = view.finish()
    _assert_clean(code, err, 130)


def test_closing_the_window_ends_the_viewer_with_0(display):
    view = _View(display)
    view.wait_for_window()
    assert _close_mujoco_windows(display) == 1
    code, err = view.finish()
    _assert_clean(code, err, 0)
