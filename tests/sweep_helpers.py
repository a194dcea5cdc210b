"""Helpers shared by the tests/test_sweep_*.py modules (imported as ``sweep_helpers``)."""

from __future__ import annotations

import sys

ENV1 = "scenarios/paper_b_env1.toml"
SHORT = ["duration_s=8"]
GRID = {"controller.k_att": [0.5, 2.0], "floor.friction": [1.0]}
SEEDS = [0, 3]
#: Summary keys that depend on the machine, not on the simulation.
TIMING = ("wall_time_s", "real_time_factor")


def physical(summary: dict | None) -> dict | None:
    """A summary without its timings."""
    if summary is None:
        return None
    return {k: v for k, v in summary.items() if k not in TIMING}


def sweep_parser():
    """An ``apf-mj`` parser with only the sweep command (the others' modules stay unloaded)."""
    from apf_mj import cli

    parser = cli._Parser(prog="apf-mj")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=cli._Parser)
    cli.add_sweep_parser(sub)
    return parser


def run_cli(argv: list[str]) -> int:
    """``apf-mj sweep ...`` as :func:`apf_mj.cli.main` runs it, errors included."""
    from apf_mj import cli
    from apf_mj.errors import OutputError, ScenarioError, UsageError

    try:
        return cli._cmd_sweep(sweep_parser().parse_args(argv), echo=print)
    except (UsageError, ScenarioError, OutputError) as error:
        print(f"error: {cli.one_line(cli.worded(error))}", file=sys.stderr)
        return cli.EXIT_USAGE


def summary_row(ci: int, cell: dict, seed: int, err: float, passed: bool, **extra) -> dict:
    """A row as :func:`apf_mj.experiments.sweep.api.sweep_rows` returns it, with a minimal
    summary."""
    summary = {
        "final_goal_error_m": err,
        "min_clearance_m": extra.pop("clear", 0.1),
        "passed": passed,
        "time_to_goal_s": extra.pop("ttg", 40.0),
        "scenario": {"goal": {"tolerance_m": 0.1}},
        **extra,
    }
    return {"cell_index": ci, "cell": cell, "seed": seed, "summary": summary, "error": None,
            "wall_time_s": 0.1, "worker": None}
