"""``apf-mj robot``: the commands about robot files, one sub-command each.

- ``apf-mj robot check ROBOT``: a robot's calibration card (:mod:`apf_mj.cli.robot_check`,
  :func:`apf_mj.tools.robot_card.robot_card`).

A sub-command is a pair in :data:`SUBCOMMANDS`: a function adding its parser, and the
command it runs (``robot import`` slots in beside ``check``).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from apf_mj.cli.options import Parser
from apf_mj.cli.robot_check import add_check_parser, cmd_robot_check

__all__ = ["SUBCOMMANDS", "add_robot_parser", "cmd_robot"]

#: ``robot``'s sub-commands: name -> (add its parser, run it).
SUBCOMMANDS: dict[str, tuple[Callable[[object], None],
                             Callable[[argparse.Namespace], int]]] = {}


def add_robot_parser(sub) -> None:
    """Add ``apf-mj robot`` and its sub-commands to the ``apf-mj`` sub-parsers."""
    p = sub.add_parser("robot", help="robot files: check one",
                       description="Commands about robot files (MJCF, docs/robots.md).")
    commands = p.add_subparsers(dest="robot_command", required=True, parser_class=Parser,
                                metavar="COMMAND")
    for add, _ in SUBCOMMANDS.values():
        add(commands)


SUBCOMMANDS["check"] = (add_check_parser, cmd_robot_check)


def cmd_robot(args: argparse.Namespace) -> int:
    """``apf-mj robot COMMAND``: the sub-command's run."""
    return SUBCOMMANDS[args.robot_command][1](args)
