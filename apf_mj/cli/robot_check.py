"""``apf-mj robot check ROBOT``: a robot's calibration card (:func:`apf_mj.tools.robot_card.
robot_card`), printed as text or as JSON.

Exit status: 0 where every drive is within the tolerance of its closed form, 1 where one misses,
2 for a robot that cannot be driven (an unknown name, a file that breaks the contract: one line,
as the contract words it) or a bad option.
"""

from __future__ import annotations

import argparse
import json
import math

from apf_mj.cli.options import EXIT_FAILED, EXIT_OK, finite_float
from apf_mj.errors import UsageError

__all__ = ["add_check_parser", "card_lines", "cmd_robot_check"]

#: The command line's name of each argument of :func:`~apf_mj.tools.robot_card.robot_card`.
_FLAGS = {"tolerance": "--tolerance", "speed_fraction": "--speed-fraction",
          "duration_s": "--duration-s", "settle_s": "--settle-s",
          "friction": "--floor-friction"}


def add_check_parser(sub) -> None:
    """Add ``apf-mj robot check`` to the ``robot`` sub-parsers."""
    from apf_mj.tools import robot_card as rc

    p = sub.add_parser(
        "check", help="a robot's calibration card: what the testbed reads, and its drives "
        "against Eq. 7",
        description="Print what the testbed reads from a robot (wheel radius, track, footprint, "
        "top speed and yaw rate, mass, motor, sensors), then drive it open loop through the "
        "real loop (straight, a spin in place, a circle) and hold each drive to its closed form "
        "(v = w r, the yaw rate (w_r - w_l) r / track, Eq. 7's radius). Exit status 0: every "
        "drive within the tolerance; 1: one misses; 2: a robot that cannot be driven. See "
        "docs/robots.md.")
    p.add_argument("robot", metavar="ROBOT",
                   help="a robot name (built-in or registered) or an MJCF robot file")
    p.add_argument("--tolerance", type=finite_float("a fraction (0.01 is 1 %)"),
                   default=rc.TOLERANCE,
                   help="the relative error a drive may have, as a fraction (0.01: 1 %%)")
    p.add_argument("--speed-fraction", type=finite_float("a fraction of the top wheel speed"),
                   default=rc.SPEED_FRACTION,
                   help="the drives' wheel speed, as a fraction of the top wheel speed (the "
                   "circle's inner wheel at half of it)")
    p.add_argument("--duration-s", type=finite_float("a number of seconds"),
                   default=rc.DURATION_S, help="how long each drive runs, simulated seconds")
    p.add_argument("--settle-s", type=finite_float("a number of seconds"), default=rc.SETTLE_S,
                   help="how long each drive runs before it is measured (the spin-up)")
    p.add_argument("--floor-friction", type=finite_float("a number in (0, 5]"), default=1.0,
                   help="sliding friction between the tyres and the floor")
    p.add_argument("--json", action="store_true",
                   help="print the card as JSON (the fields of RobotCard) instead of text")


def _percent(fraction: float) -> str:
    return f"{100.0 * fraction:+.2f} %"


def _drive_line(d, tolerance: float) -> list[str]:
    what = {"distance_m": ("distance", "m"), "yaw_rate_radps": ("yaw rate", "rad/s"),
            "radius_m": ("radius", "m")}[d.quantity]
    error = _percent(d.error) if math.isfinite(d.error) else "n/a"
    measured = f"{d.measured:.5g} {what[1]}" if math.isfinite(d.measured) else "none"
    line = (f"  {d.name:<9}{what[0]} {measured}, expected {d.expected:.5g} "
            f"{what[1]}: error {error}  {'PASS' if d.passed else 'FAIL'}")
    wheels = (f"    wheels {d.wheel_rpm[0]:.2f} / {d.wheel_rpm[1]:.2f} rev/min for "
              f"{d.command_rpm[0]:.2f} / {d.command_rpm[1]:.2f} commanded")
    if d.failure is not None:
        wheels += f"; the drive ended early: {d.failure}"
    elif not d.passed:
        wheels += (f": the wheels run up to {100 * d.wheel_error:.2f} % off their command, the "
                   "motor's velocity loop does not hold it (its gain, its damping without "
                   "feed-forward, a load or its torque limit)" if d.wheel_error > tolerance / 2 else
                   ": the wheels hold their command, the robot slips (or does not roll on the "
                   "radius and track read)")
    return [line, wheels]


def card_lines(card) -> list[str]:
    """The card (a :class:`~apf_mj.tools.robot_card.RobotCard`) as ``robot check`` prints it."""
    m, s, run = card.motor, card.sensors, card.settings
    effective = ("" if card.effective_track_m is None
                 else f" (the spin's effective track: {card.effective_track_m:.4f} m)")
    no_load = "none" if m.no_load_rpm is None else f"{m.no_load_rpm:.2f} rev/min"
    tau = ("no command filter" if m.time_constant_s is None
           else f"time constant {m.time_constant_s:.3f} s")
    lidar = (f"yes (x {s.lidar_mount[0]:.3f} m, y {s.lidar_mount[1]:.3f} m, yaw "
             f"{s.lidar_mount[2]:.3f} rad, {s.lidar_height_m:.3f} m high)" if s.lidar else "no")
    point = f"yes ({s.control_point_offset_m:.3f} m ahead)" if s.control_point else "no"
    tol = f"{100 * card.tolerance:g} %"
    lines = [
        f"{card.file if card.source == 'file' else f'{card.robot} ({card.source}: {card.file})'}"
        f", a {card.kinematics} drive",
        f"  wheel radius   {card.wheel_radius_m:.4f} m",
        f"  track          {card.track_m:.4f} m{effective}",
        f"  footprint      a circle of radius {card.footprint_radius_m:.4f} m centred "
        f"{card.footprint_offset_m:.4f} m ahead of the axle,",
        f"                 and a rectangle of {2 * card.footprint_half_length_m:.4f} x "
        f"{2 * card.footprint_half_width_m:.4f} m about it",
        f"  top speed      {card.top_speed_mps:.4f} m/s, yaw rate {card.top_yaw_rate_radps:.4f} "
        f"rad/s (wheels at {m.top_wheel_rpm:.2f} rev/min)",
        f"  mass           {card.mass_kg:.3f} kg",
        f"  motor          {m.name + ': ' if m.name else ''}velocity unit "
        f"{m.velocity_unit_rpm:g} rev/min, limit {m.velocity_limit_units} units "
        f"({m.velocity_limit_rpm:.2f} rev/min); stall torque {m.stall_torque_nm:.3f} N m, "
        f"no-load {no_load}; loop gain {m.velocity_gain_nms:.3f} N m s/rad, {tau}",
        f"  sensors        gyro {'yes' if s.gyro else 'no'}; lidar {lidar}; control point "
        f"{point}",
        f"drives: {run['duration_s']:g} s each at {100 * run['speed_fraction']:g} % of the top "
        f"wheel speed, measured after {run['settle_s']:g} s, floor friction "
        f"{run['friction']:g}; tolerance {tol}",
    ]
    for d in card.drives:
        lines += _drive_line(d, card.tolerance)
    missed = [d.name for d in card.drives if not d.passed]
    lines.append(f"PASS: every drive within {tol} of its closed form" if not missed else
                 f"FAIL: {', '.join(missed)} not within {tol} of the closed form")
    return lines


def cmd_robot_check(args: argparse.Namespace) -> int:
    """``apf-mj robot check``: the card on stdout; 0 where it passes, 1 where a drive misses."""
    from apf_mj.sim.robots import resolve_robot
    from apf_mj.tools.robot_card import robot_card

    robot = resolve_robot(args.robot, where="ROBOT")
    try:
        card = robot_card(robot, tolerance=args.tolerance, speed_fraction=args.speed_fraction,
                          duration_s=args.duration_s, settle_s=args.settle_s,
                          friction=args.floor_friction)
    except UsageError as error:
        if error.param not in _FLAGS:
            raise
        raise UsageError(f"apf-mj robot check: {error.worded(_FLAGS)}") from None
    if args.json:
        print(json.dumps(card.to_dict(), indent=2))
    else:
        print("\n".join(card_lines(card)))
    return EXIT_OK if card.passed else EXIT_FAILED
