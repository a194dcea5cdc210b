"""Serving the studio: :func:`serve_studio` (``apf-mj studio``).

Panel's server (Bokeh's, on Tornado) serves one page per browser tab at ``/`` and what the
session wrote, and nothing else, at ``/files/runs/`` and ``/files/sweeps/``: a run's files by
their path inside its output folder (Tornado's static handler refuses any path that leaves
them). It binds to 127.0.0.1 by
default; :func:`exposed` tells whether another host exposes it.
"""

from __future__ import annotations

import ipaddress
import logging
from collections.abc import Callable
from typing import Any

from apf_mj.studio.runfiles import FILES_ROUTE
from apf_mj.studio.session import StudioSession

__all__ = ["SERVED", "exposed", "serve_studio", "studio_server"]

#: The folders of the session's output folder that are served (what the session wrote): any
#: other file there, one the user had in ``--out`` before, is not.
SERVED: tuple[str, ...] = ("runs", "sweeps")


def exposed(host: str) -> bool:
    """Whether binding to ``host`` lets other machines reach the server (not a loopback
    address nor ``localhost``)."""
    if host == "localhost":
        return False
    try:
        return not ipaddress.ip_address(host).is_loopback
    except ValueError:  # a host name: it may resolve to anything
        return True


def studio_server(session: StudioSession, host: str = "127.0.0.1", port: int = 8765,
                  opened: Any = None) -> Any:
    """A started Panel server over ``session`` (its loop not yet running); ``port`` 0 picks a
    free one (``server.port``). An ``OSError`` if the port is taken."""
    import panel as pn

    from apf_mj.studio.app import PAGE_TITLE, studio_page

    pn.extension(notifications=False)
    if exposed(host):  # reached by whatever name the machine has (the command warns of it)
        origins = ["*"]
        logging.getLogger("bokeh.server.util").setLevel(logging.ERROR)
    else:
        origins = sorted({f"[{host}]" if ":" in host else host, "localhost", "127.0.0.1"})
    server = pn.serve(
        {"/": lambda: studio_page(session, opened)}, port=port, address=host, show=False,
        start=False, title=PAGE_TITLE, verbose=False,
        static_dirs={f"{FILES_ROUTE}/{sub}": str(session.out_dir / sub) for sub in SERVED},
        websocket_origin=origins,
        check_unused_sessions=2000, unused_session_lifetime=5000,
    )
    server.start()
    return server


def serve_studio(session: StudioSession, host: str = "127.0.0.1", port: int = 8765,
                 opened: Any = None, on_ready: Callable[[str], None] | None = None) -> None:
    """Serve until the loop is stopped or Ctrl-C (which is raised here, the server and its
    sockets closed first); ``on_ready(url)`` is called once it listens."""
    server = studio_server(session, host, port, opened)
    shown = "127.0.0.1" if host in ("0.0.0.0", "") else host
    url = f"http://{f'[{shown}]' if ':' in shown else shown}:{server.port}/"
    if on_ready is not None:
        server.io_loop.add_callback(on_ready, url)
    try:
        server.io_loop.start()
    finally:
        server.stop()
        server.io_loop.close(all_fds=False)
