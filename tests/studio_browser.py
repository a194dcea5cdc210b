"""What the studio's browser tests share: a studio served in this process, and Chromium.

:func:`chromium_path` finds a browser (``APF_MJ_CHROMIUM``, the Debian package's
``/usr/bin/chromium``, ``chromium`` or ``google-chrome`` on the PATH); :class:`ServedStudio`
serves a :class:`~apf_mj.studio.session.StudioSession` on a free port from a thread of its own.
"""

from __future__ import annotations

import asyncio
import os
import shutil
import threading
from pathlib import Path
from typing import Any

__all__ = ["ServedStudio", "bokeh_data", "chromium_path"]


def chromium_path() -> str | None:
    """A Chromium binary Playwright can drive, or None."""
    given = os.environ.get("APF_MJ_CHROMIUM")
    if given:
        return given if Path(given).is_file() else None
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None


class ServedStudio:
    """``session`` served on 127.0.0.1 at a free port (``url``) until :meth:`stop`."""

    def __init__(self, session: Any, opened: Any = None) -> None:
        self.session = session
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self.server: Any = None
        self._thread = threading.Thread(target=self._serve, args=(opened,), daemon=True)
        self._thread.start()
        if not self._ready.wait(60):
            raise RuntimeError("the studio did not start in 60 s")
        if self._error is not None:
            raise self._error
        self.url = f"http://127.0.0.1:{self.server.port}/"

    def _serve(self, opened: Any) -> None:
        from apf_mj.studio.server import studio_server

        asyncio.set_event_loop(asyncio.new_event_loop())
        try:
            self.server = studio_server(self.session, "127.0.0.1", 0, opened)
        except BaseException as err:  # noqa: BLE001 - handed to the test's thread
            self._error = err
            self._ready.set()
            return
        self._ready.set()
        self.server.io_loop.start()
        self.server.stop()

    def stop(self) -> None:
        """Stop serving and wait for the thread."""
        if self.server is not None:
            self.server.io_loop.add_callback(self.server.io_loop.stop)
        self._thread.join(timeout=30)


_DATA_JS = """(name) => {
    let found = null;
    for (const doc of window.Bokeh.documents)
        for (const model of doc._all_models.values())
            if (model.name === name) found = model;
    if (found === null) return null;
    const out = {};
    for (const [key, value] of Object.entries(found.data)) out[key] = Array.from(value);
    return out;
}"""


def bokeh_data(page: Any, name: str) -> dict[str, list] | None:
    """The columns of the page's last Bokeh data source named ``name`` (None: none)."""
    return page.evaluate(_DATA_JS, name)
