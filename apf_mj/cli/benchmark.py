"""``apf-mj benchmark``: its parser and the command, which runs
:func:`apf_mj.experiments.benchmark.benchmark` and prints the ranking."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from apf_mj.cli.options import (
    Progress,
    add_pool_options,
    add_quiet_option,
    positive_int_arg,
    resume_warnings,
    seeds_arg,
    warn,
    worded,
)
from apf_mj.errors import OutputWriteError, UsageError

if TYPE_CHECKING:
    from apf_mj.experiments.sweep.execute import ProgressFn

__all__ = ["add_benchmark_parser", "benchmark_command", "cmd_benchmark"]


def add_benchmark_parser(subparsers) -> None:
    """Add ``apf-mj benchmark`` to the ``apf-mj`` sub-parsers."""
    from apf_mj.experiments.benchmark import MAPS
    from apf_mj.experiments.worlds import FAMILIES

    p = subparsers.add_parser(
        "benchmark",
        help="score controllers over generated worlds (every world x controller x seed)",
        description="Run every world of the families with every controller and seed; write "
        "results.jsonl (resumed when run again), benchmark.json, leaderboard.md, "
        "leaderboard.png, the worlds and stills of the worst failures.",
    )
    p.add_argument("families", metavar="FAMILY[,FAMILY...]",
                   help=f"built-in families ({', '.join(FAMILIES)}) or folders of scenario "
                   "files, separated by commas")
    p.add_argument("--controllers", required=True, metavar="A,B,...",
                   help="registered names or import paths module:Class, separated by commas")
    p.add_argument("--set", dest="params", action="append", default=[],
                   metavar="NAME.KEY=VALUE",
                   help="a parameter of the controller NAME (one of --controllers), e.g. "
                   "apf_force.k_att=2; repeatable")
    p.add_argument("--worlds", type=positive_int_arg, default=25,
                   help="worlds per family (a folder: at most this many of its files)")
    p.add_argument("--first", type=int, default=0, metavar="INDEX",
                   help="index of each family's first world (e.g. 1000: worlds not seen "
                   "before)")
    p.add_argument("--seeds", default="0-1", type=seeds_arg, metavar="SEEDS",
                   help="noise seeds, e.g. 0-1, 3 or 0,2,5")
    p.add_argument("--map", dest="map_source", choices=MAPS, default="known",
                   help="the map the controllers get (sensed: the lidar on and no map)")
    p.add_argument("--robot", default=None, metavar="NAME|PATH",
                   help="the robot every world is for: a built-in or registered name or an MJCF "
                   "robot file (docs/robots.md); the worlds are sized to it (default: each "
                   "family's own robots in turn, a folder's files their own)")
    p.add_argument("--out", required=True, help="output folder (resumed if it holds the "
                   "benchmark)")
    add_pool_options(p)
    p.add_argument("--stills", type=int, default=6,
                   help="how many of the worst failures to rerun with their plots")
    add_quiet_option(p)


def cmd_benchmark(args: argparse.Namespace, echo=print) -> int:
    """``apf-mj benchmark`` from its parsed arguments; Ctrl-C says how to resume."""
    progress = Progress("benchmark", "run", quiet=args.quiet)
    try:
        return benchmark_command(
            args.families, args.controllers, args.worlds, args.seeds, args.out,
            workers=args.workers, backend=args.backend, ray_address=args.ray_address,
            map_source=args.map_source, stills=args.stills, first=args.first,
            params=args.params, robot=args.robot, echo=echo, warn=warn,
            progress=(progress.update, progress.close),
        )
    except KeyboardInterrupt:
        print("interrupted: the same command resumes it", file=sys.stderr)
        return 130


def benchmark_command(
    families: str, controllers: str, worlds: int, seeds: Sequence[int], out: str, *,
    workers: int | None = None, backend: str = "local", ray_address: str | None = None,
    map_source: str = "known", stills: int = 6, first: int = 0,
    params: Sequence[str] = (), robot: str | None = None,
    echo: Callable[[str], None] = print,
    warn: Callable[[str], None] = lambda line: None,
    progress: tuple[ProgressFn, Callable[[], None]] | None = None,
) -> int:
    """``apf-mj benchmark``: run (resuming), write the files, print the ranking. Exit status 0
    when every run completed (whatever its outcome), 1 when a run raised or its worker
    crashed; invalid input and a folder another command writes raise (exit status 2 through
    the CLI), an output the system cannot write raises
    :class:`~apf_mj.errors.OutputWriteError` (74). Rows of the folder a resume drops are told to
    ``warn`` in one line."""
    from apf_mj.experiments.benchmark import LEADERBOARD_FILE, LEADERBOARD_PLOT, benchmark
    from apf_mj.experiments.benchmark.score import fmt, leaderboard_rows, ranked_controllers
    from apf_mj.experiments.sweep.store import RESULTS_FILE

    update, close = progress if progress is not None else (None, lambda: None)
    try:
        with resume_warnings(warn):
            rows = benchmark(families, controllers, worlds, seeds, out, workers, backend,
                             ray_address, update, map_source, stills, first, params, robot)
    except UsageError as err:
        raise UsageError(f"apf-mj benchmark: {worded(err)}") from None
    except OutputWriteError as err:
        raise err.noted("the finished runs are kept; the same command resumes") from err
    finally:
        close()
    ranking = ranked_controllers(leaderboard_rows(rows))
    width = max([len("controller")] + [len(c) for c, _, _, _ in ranking])
    echo(f"{'controller':<{width}} {'score':>6} {'success':>8} {'omega TV':>9}")
    for controller, score, success, variation in ranking:
        echo(f"{controller:<{width}} {score:6.3f} {100 * success:7.0f}% {fmt(variation):>9}")
    echo("omega TV: the commanded turn rate's total variation per second (rad/s per s), the "
         "mean over runs")
    errors = sum(1 for r in rows if r["error"] is not None)
    out_dir = Path(out)
    echo(f"{len(rows)} runs, {errors} errors -> {out_dir / RESULTS_FILE}, "
         f"{out_dir / LEADERBOARD_FILE}, {out_dir / LEADERBOARD_PLOT}")
    return 1 if errors else 0
