"""``apf-mj studio``: the browser studio (:mod:`apf_mj.studio`), its parser and its command."""

from __future__ import annotations

import argparse
import contextlib
import errno
import os
import shutil
import socket
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from apf_mj.cli.options import (
    EXIT_INTERRUPTED,
    add_controller_option,
    add_strict_option,
    check_warnings,
    port_arg,
    positive_int_arg,
    warn,
)
from apf_mj.errors import UsageError

__all__ = ["add_studio_parser", "cmd_studio", "studio_command"]

#: The studio's default port.
DEFAULT_PORT = 8765



def add_studio_parser(sub) -> None:
    """Add ``apf-mj studio`` to the ``apf-mj`` sub-parsers."""
    p = sub.add_parser(
        "studio",
        help="tune a scenario's gains in the browser: fans of seeds, sweeps, comparisons",
        description="Serve the studio, a web page where every change of a gain, the floor, "
        "the noise or the start re-runs the scenario over many seeds and draws their fan, a "
        "sweep of one or two keys fills a heat map, and a click opens a run's time series and "
        "files. Ctrl-C ends it.",
    )
    p.add_argument("scenario", nargs="?", default=None,
                   help="scenario file (TOML) or shipped name (apf-mj scenarios)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a scenario key (dotted), repeatable")
    add_controller_option(p)
    p.add_argument("--port", type=port_arg, default=DEFAULT_PORT,
                   help="port to serve on (0: any free port)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to bind (127.0.0.1: this machine only)")
    p.add_argument("--workers", type=positive_int_arg, default=None,
                   help="parallel runs (default: the CPU count)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="folder for the runs' files and the sweeps (default: a temporary "
                   "folder, removed at the end)")
    p.add_argument("--no-browser", dest="browser", action="store_false",
                   help="do not open a browser tab")
    p.add_argument("--open", dest="open_dir", default=None, metavar="DIR",
                   help="open a folder written by apf-mj sweep or apf-mj benchmark")
    add_strict_option(p)


def cmd_studio(args: argparse.Namespace) -> int:
    """``apf-mj studio`` from parsed arguments."""
    return studio_command(args.scenario, args.overrides, controller=args.controller,
                          port=args.port, host=args.host, workers=args.workers, out=args.out,
                          browser=args.browser, open_dir=args.open_dir, strict=args.strict,
                          warn=warn)


def _check_panel() -> None:
    try:
        import bokeh  # noqa: F401
        import panel  # noqa: F401
    except ImportError:
        raise UsageError("the studio needs Panel: pip install 'apf-mj[studio]'") from None


def studio_command(scenario: str | None, overrides: Sequence[str] = (), *,
                   controller: str | None = None, port: int = DEFAULT_PORT,
                   host: str = "127.0.0.1", workers: int | None = None, out: str | None = None,
                   browser: bool = True, open_dir: str | None = None, strict: bool = False,
                   warn: Callable[[str], None] = warn,
                   echo: Callable[[str], None] = print) -> int:
    """Validate, start the session's workers, serve until Ctrl-C (exit status 130)."""
    from apf_mj.experiments.runner import unit_warnings
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.lock import output_lock
    _check_panel()
    opened: Any = None
    if open_dir is not None:
        from apf_mj.studio.opened import open_folder

        opened = open_folder(open_dir)
        if scenario is None:
            base = opened.scenario(overrides, controller)
        else:
            base = load_scenario(scenario, overrides, controller=controller)
    elif scenario is None:
        raise UsageError("scenario: expected a scenario file or a shipped name (or --open DIR)")
    else:
        base = load_scenario(scenario, overrides, controller=controller)
    temporary = out is None
    out_path = Path(tempfile.mkdtemp(prefix="apf-mj-studio-")) if temporary else Path(out)
    try:
        with output_lock(out_path) as out_dir:
            return _serve(base, out_dir, port, host, workers, browser, opened, strict, warn,
                          echo, unit_warnings, scenario, controller)
    finally:
        if temporary:
            shutil.rmtree(out_path, ignore_errors=True)


def _serve(base: Any, out_dir: Path, port: int, host: str, workers: int | None, browser: bool,
           opened: Any, strict: bool, warn: Callable[[str], None], echo: Callable[[str], None],
           unit_warnings: Callable[..., list[str]], scenario_path: str | None = None,
           controller: str | None = None) -> int:
    from apf_mj.studio.server import exposed, serve_studio
    from apf_mj.studio.session import StudioSession

    session = StudioSession(base, out_dir, workers or os.cpu_count() or 1,
                            scenario_path=scenario_path, controller=controller)
    try:
        check_warnings(unit_warnings(base, session.world.handles), strict, warn)

        def ready(url: str) -> None:
            if exposed(host):
                warn(f"warning: --host {host}: the studio is reachable from other machines "
                     "and runs any scenario it is sent; bind 127.0.0.1 unless the network is "
                     "trusted")
            echo(f"apf-mj studio: {url} (Ctrl-C to stop; files in {out_dir})")
            sys.stdout.flush()
            if browser:
                import webbrowser

                with contextlib.suppress(Exception):
                    webbrowser.open(url)

        try:
            serve_studio(session, host, port, opened, on_ready=ready)
        except socket.gaierror as err:
            raise UsageError(f"--host {host}: expected an address of this machine "
                             f"({err.strerror or err})") from None
        except OSError as err:
            if err.errno == errno.EADDRNOTAVAIL:
                raise UsageError(f"--host {host}: expected an address of this machine "
                                 f"({err.strerror or err})") from None
            if err.errno in (errno.EADDRINUSE, errno.EACCES):
                raise UsageError(f"--port {port}: cannot listen on {host}:{port} "
                                 f"({err.strerror or err})") from None
            raise
        except KeyboardInterrupt:
            echo("apf-mj studio: stopped")
            return EXIT_INTERRUPTED
        return EXIT_INTERRUPTED
    finally:
        session.close()
