"""``apf-mj scenarios``: the shipped scenarios (package data), by name with a one-line
description; any of the names runs as ``apf-mj run NAME --out DIR``."""

from __future__ import annotations

import argparse

from apf_mj.cli.options import EXIT_OK

__all__ = ["add_scenarios_parser", "cmd_scenarios", "scenarios_lines"]


def add_scenarios_parser(sub) -> None:
    """Add ``apf-mj scenarios`` to the ``apf-mj`` sub-parsers."""
    sub.add_parser(
        "scenarios", help="list the shipped scenarios (each runs by name: apf-mj run NAME)",
        description="List the scenarios shipped with apf-mj, each with a one-line description. "
        "A name stands for its file wherever a scenario file is taken (apf-mj run NAME, "
        "sweep, view, bench --scenario), unless a file of that name exists.")


def scenarios_lines() -> list[str]:
    """The listing: one line per shipped scenario, ``name  description``, then where the files
    are."""
    from apf_mj.experiments.scenario.shipped import SCENARIOS_DIR, shipped_scenarios

    found = shipped_scenarios()
    width = max([len(s.name) for s in found], default=0)
    lines = [f"{s.name:<{width}}  {s.description}".rstrip() for s in found]
    return [*lines, f"({len(found)} scenarios in {SCENARIOS_DIR}; run one with: apf-mj run "
            "NAME --out DIR)"]


def cmd_scenarios(args: argparse.Namespace) -> int:
    """``apf-mj scenarios``: the listing on stdout."""
    for line in scenarios_lines():
        print(line)
    return EXIT_OK
