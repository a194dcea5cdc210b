"""``apf-mj sweep``: its parser (``--grid`` and ``--seeds`` read here) and the command, which
runs :func:`apf_mj.experiments.sweep.api._sweep` and prints the per-cell table."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from apf_mj.cli.options import (
    Progress,
    add_pool_options,
    add_quiet_option,
    add_strict_option,
    check_warnings,
    resume_warnings,
    seeds_arg,
    warn,
    worded,
)
from apf_mj.errors import OutputWriteError, SweepError, UsageError

if TYPE_CHECKING:
    from apf_mj.experiments.sweep.execute import ProgressFn

__all__ = ["add_sweep_parser", "cmd_sweep", "sweep_command"]


def _grid_arg(text: str) -> tuple[str, list]:
    """An argparse type for ``sweep --grid``: ``KEY=V1,V2,...`` or ``KEY=START:STOP:COUNT``."""
    from apf_mj.experiments.sweep.grid import parse_grid_arg

    try:
        return parse_grid_arg(text)
    except UsageError as err:
        raise argparse.ArgumentTypeError(worded(err)) from None


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``apf-mj sweep`` to the ``apf-mj`` sub-parsers; returns its parser."""

    p = subparsers.add_parser(
        "sweep",
        help="run a scenario over a grid of values and noise seeds, in parallel",
        description="Run a scenario for every grid cell and seed; write results.jsonl (resumed "
        "when run again), sweep.json and sweep.png, and print a table per cell.",
    )
    p.add_argument("scenario", help="scenario file (TOML) or shipped name (apf-mj scenarios)")
    p.add_argument("--grid", action="append", default=[], type=_grid_arg,
                   metavar="KEY=V1,V2,...|KEY=START:STOP:COUNT",
                   help="a swept key with its values, or COUNT values from START to STOP; "
                   "repeatable (cells are every combination)")
    p.add_argument("--seeds", default="0-9", type=seeds_arg, metavar="SEEDS",
                   help="noise seeds, e.g. 0-9, 3, 0,2,5 or 0-4,10")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key for every run, repeatable")
    p.add_argument("--controller", default=None, metavar="MODULE:CLASS_OR_NAME",
                   help="the controller every run uses: a registered name or an import path "
                   "module:Class (default: the scenario's)")
    p.add_argument("--out", required=True, help="output folder (resumed if it holds the sweep)")
    add_pool_options(p)
    add_strict_option(p)
    add_quiet_option(p)
    return p


def cmd_sweep(args: argparse.Namespace, echo=print) -> int:
    """``apf-mj sweep`` from its parsed arguments."""
    grid: dict[str, list] = {}
    for key, values in args.grid:
        if key in grid:
            raise UsageError(f"apf-mj sweep: --grid {key}: expected each key once, got it twice")
        grid[key] = values
    progress = Progress("sweep", "run", quiet=args.quiet)
    return sweep_command(
        args.scenario, grid, args.seeds, args.out, overrides=args.overrides,
        workers=args.workers, backend=args.backend, ray_address=args.ray_address,
        controller=args.controller, echo=echo, warn=warn,
        progress=(progress.update, progress.close), strict=args.strict,
    )


def sweep_command(
    scenario: str,
    grid: Mapping[str, Sequence[Any]],
    seeds: Sequence[int],
    out: str,
    *,
    overrides: Sequence[str] = (),
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    controller: str | None = None,
    echo: Callable[[str], None] = print,
    warn: Callable[[str], None] = lambda line: None,
    progress: tuple[ProgressFn, Callable[[], None]] | None = None,
    strict: bool = False,
) -> int:
    """``apf-mj sweep``: validate, run (resuming), write the files, hand the table to ``echo``.

    ``scenario`` is the file, loaded with ``overrides`` (``--set``) and ``controller``; the
    other arguments are :func:`apf_mj.experiments.sweep.sweep`'s. Exit status: 0 when every run
    completed (whether or not it reached its goal), 1 when a run raised or its worker crashed;
    invalid input raises a :class:`~apf_mj.errors.UsageError` or a
    :class:`~apf_mj.errors.ScenarioError`, a folder another command writes a
    :class:`~apf_mj.errors.FolderInUseError` (exit status 2 through the CLI), an output the
    system cannot write an :class:`~apf_mj.errors.OutputWriteError` (74). Rows of the folder a
    resume drops are told to ``warn`` in one line.
    """
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.experiments.sweep.api import sweep_rows
    from apf_mj.experiments.sweep.grid import check_runs, grid_warnings, normalise_grid
    from apf_mj.experiments.sweep.store import RESULTS_FILE
    from apf_mj.experiments.sweep.table import TABLE_FOOTER, cell_stats, format_table
    from apf_mj.outputs.sweep_figure import PLOT_FILE

    base = load_scenario(scenario, overrides, controller=controller)
    for note in base.notes:
        warn(worded(note))
    clean_grid = normalise_grid(grid)
    check_runs(clean_grid, seeds)  # before a value is validated
    check_warnings(grid_warnings(base, clean_grid), strict, warn)
    update, close = progress if progress is not None else (None, lambda: None)
    try:
        with resume_warnings(warn):
            rows = sweep_rows(
                base,
                grid,
                seeds,
                out,
                workers,
                backend,
                ray_address,
                update,
                scenario_path=scenario,
                controller=controller,
            )
    except SweepError as err:
        raise UsageError(f"apf-mj sweep: {worded(err)}") from None
    except OutputWriteError as err:
        raise err.noted("the finished runs are kept; the same command resumes") from err
    finally:
        close()
    echo(format_table(cell_stats(rows)))
    echo(TABLE_FOOTER)
    out_dir = Path(out)
    errors = sum(1 for r in rows if r["error"] is not None)
    passed = sum(1 for r in rows if r["summary"] is not None and r["summary"].get("passed"))
    hung = sum(1 for r in rows if ((r["summary"] or {}).get("failure") or {}).get("code")
               == "controller_timeout")
    timed_out = f", {hung} controller_timeout (see their failure text)" if hung else ""
    echo(
        f"{len(rows)} runs, {passed} passed, {errors} errors{timed_out} -> "
        f"{out_dir / RESULTS_FILE}, {out_dir / PLOT_FILE}"
    )
    return 1 if errors else 0
