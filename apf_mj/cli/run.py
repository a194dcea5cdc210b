"""``apf-mj run``, ``apf-mj drive`` and ``apf-mj keys``: one scenario run, an open-loop drive
test and the scenario keys, with their parsers."""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING

from apf_mj.cli.options import (
    EXIT_FAILED,
    EXIT_OK,
    add_artefact_options,
    add_controller_option,
    add_quiet_option,
    add_strict_option,
    artefact_options,
    check_warnings,
    finite_float,
    progress_bar,
    seed_arg,
    warn,
    worded,
)
from apf_mj.errors import OutputWriteError, UsageError, did_you_mean

if TYPE_CHECKING:
    from apf_mj.experiments.runner import RunResult
    from apf_mj.outputs.artefacts import ArtefactOptions

__all__ = ["add_drive_parser", "add_keys_parser", "add_run_parser", "cmd_drive", "cmd_keys",
           "cmd_run", "keys_markdown", "resolved_keys_text", "run_command", "verdict_line"]


def add_run_parser(sub) -> None:
    """Add ``apf-mj run`` to the ``apf-mj`` sub-parsers."""
    run = sub.add_parser("run", help="run a scenario's closed loop and write its summary")
    run.add_argument("scenario", help="scenario file (TOML) or shipped name (apf-mj scenarios)")
    run.add_argument("--out", required=True, help="output folder")
    run.add_argument("--seed", type=seed_arg, default=None, help="noise seed (overrides the file)")
    run.add_argument("--set", dest="overrides", action="append", default=[],
                     metavar="KEY=VALUE", help="override a scenario key (dotted), repeatable")
    add_controller_option(run)
    run.add_argument("--debug", action="store_true",
                     help="on a controller's exception, print its whole traceback")
    add_strict_option(run)
    add_quiet_option(run)
    add_artefact_options(run)


def add_drive_parser(sub) -> None:
    """Add ``apf-mj drive`` to the ``apf-mj`` sub-parsers."""
    from apf_mj.sim import names

    drive = sub.add_parser("drive", help="open-loop drive test at fixed wheel speeds")
    drive.add_argument("--robot", default=names.ROBOT_NAMES[0], metavar="NAME|PATH",
                       help="robot: a built-in or registered name (" + ", ".join(
                           names.ROBOT_NAMES) + ", ...) or an MJCF robot file "
                       "(docs/robots.md)"),
    drive.add_argument("--rpm", nargs=2, required=True, metavar=("LEFT", "RIGHT"),
                       type=finite_float("a number (rev/min)"),
                       help="wheel speed commands, rev/min")
    drive.add_argument("--duration-s", required=True, type=finite_float("a number > 0",
                                                                         positive=True),
                       help="how long to drive, simulated seconds")
    drive.add_argument("--floor-friction", default=1.0,
                       type=finite_float("a number in (0, 5]", positive=True),
                       help="sliding friction of floor and tyres")
    drive.add_argument("--seed", type=seed_arg, default=0, help="noise seed")
    drive.add_argument("--heading-source", choices=("gyro", "encoders"), default="gyro",
                       help="where the odometry's heading comes from")
    drive.add_argument("--physics-dt-s", default=0.005,
                       type=finite_float("a number in (0, 0.01]", positive=True),
                       help="physics time step")
    drive.add_argument("--ctrl-dt-s", default=0.02,
                       type=finite_float("a number in (0, 1]", positive=True),
                       help="control period (a multiple of the physics step)")
    drive.add_argument("--gyro-noise-std-radps", default=0.002,
                       type=finite_float("a number >= 0", non_negative=True),
                       help="gyro white noise, standard deviation")
    drive.add_argument("--gyro-bias-radps", default=0.0, type=finite_float("a number"),
                       help="gyro bias")
    drive.add_argument("--out", required=True, help="output folder")
    add_artefact_options(drive)


def add_keys_parser(sub) -> None:
    """Add ``apf-mj keys`` to the ``apf-mj`` sub-parsers."""
    keys = sub.add_parser("keys", help="print every scenario key with its default, as Markdown")
    keys.add_argument("--builtin", action="store_true",
                      help="only the built-in controller kinds' keys (docs/scenario-keys.md), "
                           "not those of installed or registered ones")
    keys.add_argument("--robot", default=None, metavar="NAME|PATH",
                      help="instead of the table: each controller key left unset, as it "
                           "resolves for this robot (a built-in or registered name or an MJCF "
                           "robot file): the laws' defaults scale with the robot")
    keys.add_argument("--controller", default=None, metavar="KIND",
                      help="with --robot: only this controller kind's keys")


def _figure(value: float | None, spec: str, unit: str = "") -> str:
    return "n/a" if value is None else f"{value:{spec}}{unit}"


def _rtf(value: float | None) -> str:
    if value is None:
        return "n/a"
    return f"{value:.0f}x" if value >= 10 else f"{value:.2g}x"  # a slow run: 0.33x, not 0x


def verdict_line(result: RunResult) -> str:
    """The one-line verdict ``apf-mj run`` prints (``n/a`` for a figure the run has not got:
    a run whose worker was killed)."""
    s = result.summary
    head = "PASS" if result.passed else "FAIL"
    why = "" if result.passed else f" ({s['failure']['code']}: {s['failure']['text']})"
    ttg = s["time_to_goal_s"]
    return (
        f"{head} {result.scenario.name} seed {result.scenario.seed}: goal error "
        f"{_figure(s['final_goal_error_m'], '.3f', ' m')} "
        f"(tol {result.scenario.goal.tolerance_m} m), "
        f"clearance {_figure(s['min_clearance_m'], '.3f', ' m')}, "
        f"collisions {'n/a' if s['collisions'] is None else s['collisions']}, "
        f"time {'-' if ttg is None else f'{ttg:.1f} s'}, "
        f"rtf {_rtf(s['real_time_factor'])}{why}"
    )


def run_command(
    scenario_path: str,
    out: str,
    seed: int | None,
    overrides: list[str],
    artefacts: ArtefactOptions | None = None,
    progress=None,
    echo: Callable[[str], None] = lambda line: None,
    warn: Callable[[str], None] = lambda line: None,
    controller: str | None = None,
    strict: bool = False,
    debug: bool = False,
) -> int:
    """``apf-mj run``: validate, run, write ``summary.json``, ``model.xml`` and the requested
    artefacts (MCAP log, plots, video), then hand the verdict to ``echo``; returns the exit
    status. ``controller`` (a registered name or ``module:Class``) replaces the scenario's
    controller. The folder is locked from the run's start to the last artefact
    (:class:`~apf_mj.errors.FolderInUseError` if another command holds it); an output the system
    cannot write raises :class:`~apf_mj.errors.OutputWriteError` (exit status 74), without the
    verdict."""
    from apf_mj.experiments import runner
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.lock import output_lock
    from apf_mj.outputs.artefacts import ArtefactOptions, check_artefacts, write_artefacts
    from apf_mj.outputs.record import record_from_run
    from apf_mj.sim.scene import WorldCache
    from apf_mj.sim.start import check_start

    artefacts = artefacts if artefacts is not None else ArtefactOptions()

    sets = list(overrides)
    if seed is not None:
        sets.append(f"seed={seed}")
    if controller is None:
        scenario = load_scenario(scenario_path, sets)
    else:
        scenario = load_scenario(scenario_path, sets, controller=controller)
    for note in getattr(scenario, "notes", ()):
        warn(worded(note))
    cache = WorldCache()
    world = cache.get(scenario.robot_model, scenario.obstacles,
                      (scenario.goal.x_m, scenario.goal.y_m), scenario.goal.tolerance_m)
    check_start(scenario, world)
    check_warnings(runner.unit_warnings(scenario, world.handles), strict, warn)
    check_artefacts(world.model, artefacts)
    with output_lock(out) as out_dir:  # the folder is this command's until its last artefact
        out_dir, result = runner.run_into(out_dir, scenario, cache, locked=True, watched=True)
        try:
            if result.complete:
                write_artefacts(out_dir, record_from_run(result), artefacts, progress)
            else:  # the worker was killed with the run (a controller hung in native code)
                warn("no artefacts: the run's trace died with its worker; summary.json and "
                     "model.xml are written")
        except KeyboardInterrupt:
            echo(verdict_line(result))
            warn("interrupted while writing artefacts")
            return 130
        except OutputWriteError as error:
            raise error.noted("summary.json and model.xml are written") from error
    echo(verdict_line(result))  # once the outputs are safe
    _controller_frames(result, debug, warn)
    if (result.summary["failure"] or {}).get("code") == "interrupted":
        return 130
    return 0 if result.passed else 1


def _controller_frames(result: RunResult, debug: bool, warn: Callable[[str], None]) -> None:
    """The traceback of a controller's exception on stderr: its last frames, or with
    ``debug`` the whole of it."""
    frames = (result.summary["failure"] or {}).get("traceback")
    if not frames:
        return
    if debug and result.controller_traceback:
        warn("the controller's exception:\n" + result.controller_traceback.rstrip())
    else:
        warn("the controller's exception, its last frames (--debug: the whole traceback):\n"
             + frames.rstrip())


def cmd_run(args: argparse.Namespace) -> int:
    """``apf-mj run`` from its parsed arguments."""
    return run_command(args.scenario, args.out, args.seed, args.overrides,
                       artefact_options(args),
                       functools.partial(progress_bar, quiet=args.quiet), echo=print,
                       warn=warn, controller=args.controller, strict=args.strict,
                       debug=args.debug)


def _check_drive(args: argparse.Namespace) -> None:
    if args.floor_friction > 5:
        raise UsageError(f"apf-mj drive: --floor-friction: expected a number in (0, 5], "
                         f"got {args.floor_friction!r}")
    if args.duration_s > 3600:
        raise UsageError(f"apf-mj drive: --duration-s: expected a number in (0, 3600], "
                         f"got {args.duration_s!r}")
    if args.physics_dt_s > 0.01:
        raise UsageError(f"apf-mj drive: --physics-dt-s: expected a number in (0, 0.01], "
                         f"got {args.physics_dt_s!r}")
    ratio = args.ctrl_dt_s / args.physics_dt_s
    if args.ctrl_dt_s > 1 or abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise UsageError("apf-mj drive: --ctrl-dt-s: expected a multiple of --physics-dt-s "
                         f"of at most 1 s, got {args.ctrl_dt_s!r}")


def cmd_drive(args: argparse.Namespace) -> int:
    """``apf-mj drive``: check, drive, write ``summary.json`` and the artefacts, print a line."""
    from apf_mj.io import write_json_atomic
    from apf_mj.lock import output_lock
    from apf_mj.outputs.artefacts import check_artefacts, write_artefacts
    from apf_mj.outputs.record import record_from_drive
    from apf_mj.sim.robots import resolve_robot
    from apf_mj.sim.scene import build_world
    from apf_mj.tools.drive import drive

    _check_drive(args)
    options = artefact_options(args)
    robot = resolve_robot(args.robot)
    world = build_world(robot)  # a robot file's faults: one line, before anything is written
    check_artefacts(world.model, options)
    with output_lock(args.out) as out:
        result = drive(
            robot, args.rpm[0], args.rpm[1], args.duration_s, friction=args.floor_friction,
            seed=args.seed, heading_source=args.heading_source, physics_dt_s=args.physics_dt_s,
            ctrl_dt_s=args.ctrl_dt_s, gyro_noise_std_radps=args.gyro_noise_std_radps,
            gyro_bias_radps=args.gyro_bias_radps,
        )
        s = result.summary
        write_json_atomic(out / "summary.json", s)
        write_artefacts(out, record_from_drive(result), options, progress_bar)
    tx, ty, tth = s["true_pose"]
    ox, oy, oth = s["odometry_pose"]
    slip = "n/a" if s["slip_ratio"] is None else f"{s['slip_ratio']:.3f}"
    print(
        f"drive {args.robot} {s['commanded_rpm'][0]:.2f}/{s['commanded_rpm'][1]:.2f} rpm "
        f"{s['sim_time_s']:.2f} s on mu={args.floor_friction:g}: true ({tx:.3f}, {ty:.3f}, "
        f"{tth:.3f}) odometry ({ox:.3f}, {oy:.3f}, {oth:.3f}) error {s['odometry_error_m']:.4f} m "
        f"slip {slip} rtf {s['real_time_factor']:.0f}x -> {out / 'summary.json'}"
    )
    return EXIT_FAILED if s["failure"] else EXIT_OK


def keys_markdown(builtin: bool = False) -> str:
    """Every scenario key, its default and its description, as a Markdown table; ``builtin``:
    only the built-in controller kinds (what docs/scenario-keys.md holds)."""
    from apf_mj.control.builtins import BUILTIN_LAWS
    from apf_mj.experiments.scenario import describe_keys

    lines = ["| key | default | meaning |", "|---|---|---|"]
    for key, default, text in describe_keys(BUILTIN_LAWS if builtin else None):
        lines.append(f"| `{key}` | `{default}` | {text.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


#: A key's unit, from how its name ends (longest first).
_UNITS = (("_mps2", "m/s^2"), ("_mps", "m/s"), ("_radps", "rad/s"), ("_rad", "rad"),
          ("_m", "m"), ("_s", "s"))


def _with_unit(name: str, value) -> str:
    if value is None:
        return "resolved during the run"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return repr(value)
    unit = next((u for end, u in _UNITS if name.endswith(end)), "")
    return f"{value:.4g} {unit}".rstrip()


def resolved_keys_text(label: str, robot, rows) -> str:
    """``apf-mj keys --robot``'s text: ``rows`` (:func:`~apf_mj.experiments.scenario.describe.
    resolved_defaults`) for the robot ``label`` (a :class:`~apf_mj.control.interface.RobotInfo`
    ``robot``), one line per key under its kind."""
    lines = [f"controller keys left unset, as they resolve for {label} (footprint radius "
             f"{robot.footprint_radius_m:.4g} m, top speed {robot.max_speed_mps:.4g} m/s, top "
             f"yaw rate {robot.max_yaw_rate_radps:.4g} rad/s):"]
    kind = None
    for row in rows:
        if row.kind != kind:
            kind = row.kind
            lines.append(f'kind = "{kind}"')
        lines.append(f"  {row.key}: unset -> {_with_unit(row.key, row.value)}")
    if kind is None:
        lines.append("  (none)")
    return "\n".join(lines) + "\n"


def _resolved_keys(args: argparse.Namespace) -> str:
    from apf_mj.control.builtins import BUILTIN_LAWS
    from apf_mj.experiments.scenario.controller import kind_names, kinds_text
    from apf_mj.experiments.scenario.describe import resolved_defaults
    from apf_mj.sim.robots import resolve_robot
    from apf_mj.sim.scene import build_world
    from apf_mj.sim.simulation import robot_info

    kinds = BUILTIN_LAWS if args.builtin else kind_names()
    if args.controller is not None:
        if args.controller not in kinds:
            raise UsageError(f"--controller: expected {kinds_text(tuple(kinds))}, got "
                             f"{args.controller!r}{did_you_mean(args.controller, kinds)}")
        kinds = (args.controller,)
    model = resolve_robot(args.robot)
    robot = robot_info(build_world(model))  # a robot file's faults: one line
    return resolved_keys_text(model.label, robot, resolved_defaults(robot, kinds))


def cmd_keys(args: argparse.Namespace) -> int:
    """``apf-mj keys``: the keys' table on stdout; with ``--robot``, the controller keys left
    unset as they resolve for that robot."""
    if args.robot is None:
        if args.controller is not None:
            raise UsageError("--controller: expected it with --robot (the keys of one kind "
                             "as they resolve for a robot)")
        sys.stdout.write(keys_markdown(builtin=args.builtin))
    else:
        sys.stdout.write(_resolved_keys(args))
    return EXIT_OK
