"""The ``apf-mj`` command line: ``run``, ``drive``, ``sweep``, ``benchmark``, ``view``, ``bench``,
``keys``, ``scenarios``, ``robot`` and ``studio``.

Exit status: 0 success (goal reached without collision, or a drive that completed), 1 a run
that did not reach its goal or collided or diverged, 2 invalid input (one message on stderr
naming the file or option, the key and what was expected; nothing is written) or an output
folder another command is writing, 74 an output the system could not write (a full disk, a
folder made read-only or removed meanwhile: one line naming the file and the cause; what was
complete is kept), 130 interrupted (Ctrl-C or SIGTERM; the outputs are written).

Every command and its wording live here, one module per group: :mod:`~apf_mj.cli.run` (``run``,
``drive``, ``keys``), :mod:`~apf_mj.cli.sweep`, :mod:`~apf_mj.cli.benchmark`,
:mod:`~apf_mj.cli.tools` (``view``, ``bench``), :mod:`~apf_mj.cli.scenarios` (``scenarios``),
:mod:`~apf_mj.cli.robot` (``robot import``, ``robot check``: its sub-commands) and
:mod:`~apf_mj.cli.options` (what they share).
"""

from __future__ import annotations

import argparse
import errno
import os
import signal
import sys
import threading
from collections.abc import Sequence

from apf_mj.cli.options import (
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_IO,
    EXIT_OK,
    EXIT_PIPE,
    EXIT_USAGE,
    Parser,
    Progress,
    artefact_options,
    progress_bar,
    seed_arg,
    worded,
)
from apf_mj.cli.run import keys_markdown
from apf_mj.cli.sweep import add_sweep_parser, cmd_sweep
from apf_mj.errors import OutputWriteError, UsageError, one_line

__all__ = ["EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_IO", "EXIT_OK", "EXIT_PIPE", "EXIT_USAGE",
           "Progress", "add_sweep_parser", "artefact_options", "build_parser", "keys_markdown",
           "main", "one_line", "progress_bar", "seed_arg", "version", "worded"]

#: The names the tests and older callers use.
_Parser = Parser
_cmd_sweep = cmd_sweep


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``apf-mj``."""
    from apf_mj.cli.benchmark import add_benchmark_parser
    from apf_mj.cli.robot import add_robot_parser
    from apf_mj.cli.run import add_drive_parser, add_keys_parser, add_run_parser
    from apf_mj.cli.scenarios import add_scenarios_parser
    from apf_mj.cli.studio import add_studio_parser
    from apf_mj.cli.tools import add_bench_parser, add_view_parser

    parser = Parser(prog="apf-mj", description="The apf-mj command line: run, drive, sweep, "
                    "benchmark, view, bench, keys, scenarios, robot and studio.")
    parser.add_argument("--version", action="version", version=f"apf-mj {version()}",
                        help="print the installed version and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    add_run_parser(sub)
    add_drive_parser(sub)
    add_keys_parser(sub)
    add_sweep_parser(sub)
    add_benchmark_parser(sub)
    add_view_parser(sub)
    add_bench_parser(sub)
    add_scenarios_parser(sub)
    add_robot_parser(sub)
    add_studio_parser(sub)
    return parser


def version() -> str:
    """The installed distribution's version (:func:`importlib.metadata.version`), or
    ``"unknown"`` for sources that were never installed."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("apf-mj")
    except PackageNotFoundError:
        return "unknown"


def _handler(command: str):
    from apf_mj.cli import benchmark, robot, run, scenarios, studio, tools

    return {
        "run": run.cmd_run, "drive": run.cmd_drive, "bench": tools.cmd_bench,
        "keys": run.cmd_keys, "sweep": cmd_sweep, "view": tools.cmd_view,
        "benchmark": benchmark.cmd_benchmark, "scenarios": scenarios.cmd_scenarios,
        "robot": robot.cmd_robot, "studio": studio.cmd_studio,
    }[command]


#: The causes of an ``OSError`` that are the machine's, not the program's: exit status 74.
_IO_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EFBIG,
                        errno.EACCES, errno.EPERM, errno.ENOENT, errno.ESTALE})


def _sigterm_as_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``apf-mj`` console script; returns the exit status."""
    from apf_mj.experiments.scenario import ScenarioError
    from apf_mj.io import OutputError

    parser = build_parser()
    if threading.current_thread() is threading.main_thread():
        # SIGTERM ends a run like Ctrl-C: the loop stops and the outputs are still written
        signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
    try:
        try:
            args = parser.parse_args(argv)
            status = _handler(args.command)(args)
        finally:  # what is still buffered goes now, so that a closed pipe is caught here
            sys.stdout.flush()
        return status
    except (UsageError, ScenarioError, OutputError) as error:
        print(f"error: {one_line(worded(error))}", file=sys.stderr)
        return EXIT_USAGE
    except OutputWriteError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_IO
    except BrokenPipeError:
        # the reader of the output went away (`apf-mj ... | head`): nothing more to say, and
        # nothing for the interpreter to print at exit either
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_PIPE
    except OSError as error:
        if error.errno not in _IO_ERRNOS:
            raise
        # an output written outside the atomic writers (a folder made on the way)
        where = f"{error.filename}: " if error.filename is not None else ""
        print(f"error: {one_line(where + (error.strerror or str(error)))}", file=sys.stderr)
        return EXIT_IO
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
