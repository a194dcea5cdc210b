"""``apf-mj robot``: the commands about robot files, one sub-command each.

- ``apf-mj robot import ROBOT.urdf --out DIR/NAME.xml``: a URDF made into a robot file
  (:func:`apf_mj.tools.urdf.import_urdf`).
- ``apf-mj robot check ROBOT``: a robot's calibration card (:mod:`apf_mj.cli.robot_check`,
  :func:`apf_mj.tools.robot_card.robot_card`).

A sub-command is a pair in :data:`SUBCOMMANDS`: a function adding its parser, and the
command it runs.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

from apf_mj.cli.options import EXIT_OK, Parser, warn, worded
from apf_mj.cli.robot_check import add_check_parser, cmd_robot_check

__all__ = ["SUBCOMMANDS", "add_robot_parser", "add_import_parser", "cmd_robot",
           "cmd_robot_import", "import_lines"]


def add_import_parser(sub) -> None:
    """Add ``apf-mj robot import`` to the ``robot`` sub-parsers."""
    p = sub.add_parser(
        "import", help="make a robot file (MJCF) from a robot's URDF",
        description="Make a robot file of the robot contract (docs/robots.md) from a URDF as "
        "xacro leaves it, through MuJoCo's own URDF compiler: the continuous joints left and "
        "right of the base become the driven wheels (several a side: a skid-steer, each "
        "side's others chained to its front-most, its effective track measured by a spin "
        "test), links touching the floor frictionless casters, the IMU and scan links the "
        "gyro's and the lidar's sites. Use the file as robot = \"DIR/NAME.xml\" in a "
        "scenario. See docs/robots.md.")
    p.add_argument("urdf", metavar="ROBOT.urdf", help="the URDF file (run xacro first)")
    p.add_argument("--out", required=True, metavar="DIR/NAME.xml",
                   help="the robot file to write (its folder is made)")
    p.add_argument("--left-wheel", default=None, metavar="JOINT",
                   help="the left drive wheel's joint (default: the continuous joint on the "
                   "left of the base, y > 0, the front-most of several; the others are chained "
                   "to it)")
    p.add_argument("--right-wheel", default=None, metavar="JOINT",
                   help="the right drive wheel's joint (default: the continuous joint on the "
                   "right, y < 0, the front-most of several)")
    p.add_argument("--motor", default=None, metavar="NAME",
                   help="the wheels' servo, a registered motor (default: xl430_w250_11v1, "
                   "paper B's XL430-W250 at 11.1 V)")
    p.add_argument("--lidar-link", default=None, metavar="LINK",
                   help="the 2D lidar's link (default: base_scan, laser, lidar, ... where the "
                   "URDF has one; none: no lidar)")
    p.add_argument("--imu-link", default=None, metavar="LINK",
                   help="the IMU's link, where the gyro is (default: imu_link or imu; none: "
                   "the base's origin)")
    p.add_argument("--mesh-dir", default=None, metavar="DIR",
                   help="where package:// meshes are: a folder holding the packages, a "
                   "package or its meshes (default: beside the URDF; a mesh not found is "
                   "left out, its link drawn as its collision geometry)")


def add_robot_parser(sub) -> None:
    """Add ``apf-mj robot`` and its sub-commands to the ``apf-mj`` sub-parsers."""
    p = sub.add_parser("robot", help="robot files: import a URDF, check one",
                       description="Commands about robot files (MJCF, docs/robots.md).")
    commands = p.add_subparsers(dest="robot_command", required=True, parser_class=Parser,
                                metavar="COMMAND")
    for add, _ in SUBCOMMANDS.values():
        add(commands)


def import_lines(result) -> list[str]:
    """What ``robot import`` says it did (an :class:`~apf_mj.tools.urdf.UrdfImport`)."""
    lines = [
        f"{result.out}: {result.robot}, wheels {result.left_wheel} (left) and "
        f"{result.right_wheel} (right), radius {result.wheel_radius_m:.4f} m, track "
        f"{result.track_m:.4f} m, {result.mass_kg:.3f} kg, motor {result.motor}",
    ]
    if result.chained:
        lines.append("  skid-steer: " + ", ".join(f"{urdf} ({mine})" for urdf, mine in
                                                  result.chained)
                     + " chained to their side's driven wheel; effective track "
                     f"{result.effective_track_m:.4f} m (its spin test)")
    return lines + [
        f"  casters: {', '.join(result.casters) or 'none'}; gyro at "
        f"{result.imu_link or 'the base origin (no IMU link)'}; lidar at "
        f"{result.lidar_link or 'none (no scan link)'}",
        f"  use it as robot = \"{result.out}\" in a scenario",
    ]


def cmd_robot_import(args: argparse.Namespace) -> int:
    """``apf-mj robot import``: write the robot file, say what was read."""
    from apf_mj.tools.urdf import import_urdf

    result = import_urdf(args.urdf, args.out, left_wheel=args.left_wheel,
                         right_wheel=args.right_wheel, motor=args.motor,
                         lidar_link=args.lidar_link, imu_link=args.imu_link,
                         mesh_dir=args.mesh_dir)
    for line in result.warnings:
        warn(f"warning: {worded(line)}")
    for line in import_lines(result):
        print(line)
    return EXIT_OK


#: ``robot``'s sub-commands: name -> (a function adding its parser, the command it runs).
SUBCOMMANDS: dict[str, tuple[Callable[..., None], Callable[[argparse.Namespace], int]]] = {
    "import": (add_import_parser, cmd_robot_import),
    "check": (add_check_parser, cmd_robot_check),
}


def cmd_robot(args: argparse.Namespace) -> int:
    """``apf-mj robot COMMAND``: the sub-command's run."""
    return SUBCOMMANDS[args.robot_command][1](args)
