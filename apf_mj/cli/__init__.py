"""The ``apf-mj`` command line: ``run``, ``drive``, ``sweep``, ``benchmark``, ``view``, ``bench``
and ``keys``.

Exit status: 0 success (goal reached without collision, or a drive that completed), 1 a run
that did not reach its goal or collided or diverged, 2 invalid input (one message on stderr
naming the file or option, the key and what was expected; nothing is written).
"""

from __future__ import annotations

import argparse
import functools
import math
import signal
import sys
import threading
import time
from collections.abc import Sequence

from apf_mj.errors import UsageError, one_line

__all__ = ["main", "build_parser", "keys_markdown", "seed_arg", "one_line"]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2


class _DefaultsFormatter(argparse.HelpFormatter):
    """Help that shows each option's default, where it has a meaningful one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if "%(default)" in text or default in (None, False, [], argparse.SUPPRESS) \
                or isinstance(action, argparse._StoreFalseAction) \
                or action.option_strings == [] and action.nargs is None:
            return text
        return f"{text} (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2, and whose help shows
    every option's default."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", _DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def _finite_float(what: str, positive: bool = False, non_negative: bool = False):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        if positive and value <= 0:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        if non_negative and value < 0:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return value

    parse.__name__ = what
    return parse


def seed_arg(text: str) -> int:
    """An argparse type for ``--seed``: an integer in [0, 2**32)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if not 0 <= value < 2**32:
        raise argparse.ArgumentTypeError(f"expected an integer in [0, 2**32), got {text!r}")
    return value


def _add_artefact_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("artefacts")
    group.add_argument("--no-mcap", action="store_true", help="do not write run.mcap")
    group.add_argument("--no-plot", action="store_true", help="do not write plots.png")
    group.add_argument("--video", action="store_true", help="render video.mp4 (EGL, H.264)")
    group.add_argument("--video-camera", choices=("overview", "chase"), default="overview",
                       help="a fixed camera over the whole scenario, or one following the robot")
    group.add_argument("--video-size", default="960x540", metavar="WxH", help="video frame size")
    group.add_argument("--video-fps", default=20.0,
                       type=_finite_float("a number in (0, 120]", positive=True),
                       help="video frames per simulated second")


def artefact_options(args: argparse.Namespace):
    """The :class:`~apf_mj.outputs.artefacts.ArtefactOptions` the flags ask for."""
    from apf_mj.outputs.artefacts import ArtefactOptions
    from apf_mj.outputs.video import parse_video_size

    width, height = parse_video_size(args.video_size) if args.video else (960, 540)
    return ArtefactOptions(
        mcap=not args.no_mcap, plots=not args.no_plot, video=args.video,
        video_width=width, video_height=height, video_fps=args.video_fps,
        video_camera=args.video_camera,
    )


class Progress:
    """Progress of a long job on ``stream`` (stderr): a live bar on a terminal; anywhere else (a
    log, a pipe) a line at the start, one every ``every_s`` seconds and a last line with the
    rate; nothing when ``quiet``."""

    def __init__(self, label: str, unit: str, quiet: bool = False, stream=None,
                 every_s: float = 2.0, clock=time.monotonic) -> None:
        self.label, self.unit, self.quiet = label, unit, quiet
        self.stream = sys.stderr if stream is None else stream
        self.every_s = every_s
        self._clock = clock
        self._bar = None
        self._started: float | None = None
        self._last_line = -math.inf
        self._done = self._total = 0
        self._first = 0  # done at the first update (resumed runs): not in the rate

    def update(self, done: int, total: int, eta_s: float | None = None) -> None:
        """``done`` of ``total`` finished (``eta_s``: the time left, if known)."""
        if self.quiet:
            return
        now = self._clock()
        if self._started is None:
            self._started = now
            self._first = done
        self._done, self._total = done, total
        if self.stream.isatty():
            if self._bar is None:
                from tqdm import tqdm

                self._bar = tqdm(total=total, initial=done, desc=self.label, unit=self.unit,
                                 file=self.stream, mininterval=0.5, dynamic_ncols=True)
            self._bar.update(done - self._bar.n)
            if eta_s is not None:
                self._bar.set_postfix_str(f"{eta_s:.0f} s left", refresh=False)
        elif now - self._last_line >= self.every_s and done < total:
            self._last_line = now
            elapsed = now - self._started
            fresh = done - self._first
            rate = fresh / elapsed if elapsed > 0 and fresh else None
            eta = eta_s if eta_s is not None else (
                (total - done) / rate if rate else None)
            parts = [f"{self.label}: {done}/{total} {self.unit}s"]
            if rate:
                parts.append(f"{rate:.2f} {self.unit}s/s")
            if eta is not None:
                parts.append(f"ETA {eta:.0f} s")
            print(", ".join(parts), file=self.stream, flush=True)

    def close(self) -> None:
        """The last line (or the bar's last state), once."""
        if self.quiet or self._started is None:
            return
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self._last_line > -math.inf or self._done:
            elapsed = self._clock() - self._started
            fresh = self._done - self._first
            rate = f", {fresh / elapsed:.2f} {self.unit}s/s" if elapsed > 0 else ""
            if self._first:
                rate += f" ({self._first} resumed)"
            print(f"{self.label}: {self._done}/{self._total} {self.unit}s in {elapsed:.1f} s"
                  f"{rate}", file=self.stream, flush=True)
        self._started = None


def progress_bar(label: str, total: int, quiet: bool = False):
    """A :class:`Progress` for a long writer (video frames); its ``(done, total)`` callback."""
    progress = Progress(label, "frame", quiet)

    def update(done: int, total_: int) -> None:
        progress.update(done, total_)
        if done >= total_:
            progress.close()

    return update


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``apf-mj``."""
    from apf_mj.sim import names

    parser = _Parser(prog="apf-mj", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run a scenario's closed loop and write its summary")
    run.add_argument("scenario", help="scenario file (TOML)")
    run.add_argument("--out", required=True, help="output folder")
    run.add_argument("--seed", type=seed_arg, default=None, help="noise seed (overrides the file)")
    run.add_argument("--set", dest="overrides", action="append", default=[],
                     metavar="KEY=VALUE", help="override a scenario key (dotted), repeatable")
    _add_controller_option(run)
    _add_strict_option(run)
    _add_quiet_option(run)
    _add_artefact_options(run)

    drive = sub.add_parser("drive", help="open-loop drive test at fixed wheel speeds")
    drive.add_argument("--robot", default=names.ROBOT_NAMES[0], choices=names.ROBOT_NAMES,
                       help="robot model")
    drive.add_argument("--rpm", nargs=2, required=True, metavar=("LEFT", "RIGHT"),
                       type=_finite_float("a number (rev/min)"),
                       help="wheel speed commands, rev/min")
    drive.add_argument("--duration-s", required=True, type=_finite_float("a number > 0",
                                                                          positive=True),
                       help="how long to drive, simulated seconds")
    drive.add_argument("--floor-friction", default=1.0,
                       type=_finite_float("a number in (0, 5]", positive=True),
                       help="sliding friction of floor and tyres")
    drive.add_argument("--seed", type=seed_arg, default=0, help="noise seed")
    drive.add_argument("--heading-source", choices=("gyro", "encoders"), default="gyro",
                       help="where the odometry's heading comes from")
    drive.add_argument("--physics-dt-s", default=0.005,
                       type=_finite_float("a number in (0, 0.01]", positive=True),
                       help="physics time step")
    drive.add_argument("--ctrl-dt-s", default=0.02,
                       type=_finite_float("a number in (0, 1]", positive=True),
                       help="control period (a multiple of the physics step)")
    drive.add_argument("--gyro-noise-std-radps", default=0.002,
                       type=_finite_float("a number >= 0", non_negative=True),
                       help="gyro white noise, standard deviation")
    drive.add_argument("--gyro-bias-radps", default=0.0, type=_finite_float("a number"),
                       help="gyro bias")
    drive.add_argument("--out", required=True, help="output folder")
    _add_artefact_options(drive)

    sub.add_parser("keys", help="print every scenario key with its default, as Markdown")

    add_sweep_parser(sub)
    _add_benchmark_parser(sub)
    _add_view_parser(sub)

    bench = sub.add_parser("bench", help="closed loop against raw mj_step, side by side")
    bench.add_argument("--scenario", default=None, help="scenario file (default: paper B env 4)")
    bench.add_argument("--repeats", type=_positive_int_arg, default=5,
                       help="timed runs of each, interleaved (medians are reported)")
    bench.add_argument("--json", default=None, help="also write the figures to this file")
    bench.add_argument("--no-lidar", dest="lidar", action="store_false",
                       help="leave out the row with the lidar on")
    bench.add_argument("--posts", type=int, default=360,
                       help="also the same world in a forest of this many posts in all "
                       "(0: not)")
    bench.add_argument("--controller", dest="controllers", action="append", default=[],
                       metavar="NAME|MODULE:CLASS",
                       help="also bench this controller on the same world (repeatable)")
    return parser


def _add_quiet_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true",
                   help="no progress output (a bar on a terminal, a line every few seconds "
                   "in a log)")


def _add_strict_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--strict", action="store_true",
                   help="treat warnings about likely unit mistakes as errors (exit status 2)")


def _add_controller_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", default=None, metavar="NAME|MODULE:CLASS",
                   help="run this controller instead of the scenario's: a registered name, "
                   "an import path module:Class or a file path/to/law.py:Class (the "
                   "scenario's controller keys are dropped)")


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0 < value <= 100):
        raise argparse.ArgumentTypeError(f"expected a number in (0, 100], got {text!r}")
    return value


def _add_view_parser(sub) -> None:
    p = sub.add_parser(
        "view",
        help="run a scenario live in the MuJoCo viewer, with keys to tune the gains",
        description="Run a scenario's closed loop in real time in MuJoCo's viewer. Keys: "
        "Up/Down raise/lower the selected gain, Left/Right select it, Space pauses, "
        "Backspace or R restarts, T toggles the trails.",
    )
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a scenario key (dotted), repeatable")
    p.add_argument("--seed", type=seed_arg, default=None, help="noise seed (overrides the file)")
    p.add_argument("--speed", type=_speed, default=1.0,
                   help="simulated seconds per wall-clock second (default 1: real time)")
    _add_controller_option(p)
    _add_strict_option(p)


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


def _cmd_drive(args: argparse.Namespace) -> int:
    from apf_mj.io import prepare_output_dir, write_json_atomic
    from apf_mj.outputs.artefacts import check_artefacts, write_artefacts
    from apf_mj.outputs.record import record_from_drive
    from apf_mj.sim.scene import build_world
    from apf_mj.tools.drive import drive

    _check_drive(args)
    options = artefact_options(args)
    check_artefacts(build_world(args.robot).model, options)
    out = prepare_output_dir(args.out)
    result = drive(
        args.robot, args.rpm[0], args.rpm[1], args.duration_s, friction=args.floor_friction,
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


def _cmd_run(args: argparse.Namespace) -> int:
    from apf_mj.experiments.runner import run_command

    return run_command(args.scenario, args.out, args.seed, args.overrides,
                       artefact_options(args),
                       functools.partial(progress_bar, quiet=args.quiet), echo=print,
                       warn=_warn, controller=args.controller, strict=args.strict)


def keys_markdown() -> str:
    """Every scenario key, its default and its description, as a Markdown table."""
    from apf_mj.experiments.scenario import describe_keys

    lines = ["| key | default | meaning |", "|---|---|---|"]
    for key, default, text in describe_keys():
        lines.append(f"| `{key}` | `{default}` | {text.replace('|', '/')} |")
    return "\n".join(lines) + "\n"


def _cmd_keys(args: argparse.Namespace) -> int:
    sys.stdout.write(keys_markdown())
    return EXIT_OK


def _grid_arg(text: str) -> tuple[str, list]:
    """An argparse type for ``sweep --grid``: ``KEY=V1,V2,...`` or ``KEY=START:STOP:COUNT``."""
    from apf_mj.experiments.sweep.grid import parse_grid_arg

    try:
        return parse_grid_arg(text)
    except UsageError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _seeds_arg(text: str) -> list[int]:
    """An argparse type for ``sweep --seeds``: ``0-9``, ``3``, ``0,2,5`` or ``0-4,10``."""
    from apf_mj.experiments.sweep.grid import parse_seeds

    try:
        return parse_seeds(text)
    except UsageError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _positive_int_arg(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def _add_pool_options(p: argparse.ArgumentParser) -> None:
    """``--workers``, ``--backend`` and ``--ray-address``: where the runs of a sweep or a
    benchmark go."""
    from apf_mj.experiments.sweep.api import BACKENDS

    p.add_argument("--workers", type=_positive_int_arg, default=None,
                   help="parallel runs (default: the CPU count)")
    p.add_argument("--backend", choices=BACKENDS, default="local",
                   help="local worker processes or Ray")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="Ray cluster to use with --backend ray (default: a local instance)")


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``apf-mj sweep`` to the ``apf-mj`` sub-parsers; returns its parser."""

    p = subparsers.add_parser(
        "sweep",
        help="run a scenario over a grid of values and noise seeds, in parallel",
        description="Run a scenario for every grid cell and seed; write results.jsonl (resumed "
        "when run again), sweep.json and sweep.png, and print a table per cell.",
    )
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--grid", action="append", default=[], type=_grid_arg,
                   metavar="KEY=V1,V2,...|KEY=START:STOP:COUNT",
                   help="a swept key with its values, or COUNT values from START to STOP; "
                   "repeatable (cells are every combination)")
    p.add_argument("--seeds", default="0-9", type=_seeds_arg, metavar="SEEDS",
                   help="noise seeds, e.g. 0-9, 3, 0,2,5 or 0-4,10")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario key for every run, repeatable")
    p.add_argument("--controller", default=None, metavar="MODULE:CLASS_OR_NAME",
                   help="the controller every run uses: a registered name or an import path "
                   "module:Class (default: the scenario's)")
    p.add_argument("--out", required=True, help="output folder (resumed if it holds the sweep)")
    _add_pool_options(p)
    _add_strict_option(p)
    _add_quiet_option(p)
    return p


def _cmd_sweep(args: argparse.Namespace, echo=print) -> int:
    from apf_mj.experiments.sweep import sweep_command

    grid: dict[str, list] = {}
    for key, values in args.grid:
        if key in grid:
            raise UsageError(f"apf-mj sweep: --grid {key}: expected each key once, got it twice")
        grid[key] = values
    progress = Progress("sweep", "run", quiet=args.quiet)
    return sweep_command(
        args.scenario, grid, args.seeds, args.out, overrides=args.overrides,
        workers=args.workers, backend=args.backend, ray_address=args.ray_address,
        controller=args.controller, echo=echo, warn=_warn,
        progress=(progress.update, progress.close), strict=args.strict,
    )


def _add_benchmark_parser(subparsers) -> None:
    from apf_mj.experiments.benchmark import MAPS

    p = subparsers.add_parser(
        "benchmark",
        help="score controllers over generated worlds (every world x controller x seed)",
        description="Run every world of the families with every controller and seed; write "
        "results.jsonl (resumed when run again), benchmark.json, leaderboard.md, "
        "leaderboard.png, the worlds and stills of the worst failures.",
    )
    p.add_argument("families", metavar="FAMILY[,FAMILY...]",
                   help="built-in families (forest, gaps, traps, far, crossings, slippery) or "
                   "folders of scenario files, separated by commas")
    p.add_argument("--controllers", required=True, metavar="A,B,...",
                   help="registered names or import paths module:Class, separated by commas")
    p.add_argument("--worlds", type=_positive_int_arg, default=25,
                   help="worlds per family (a folder: at most this many of its files)")
    p.add_argument("--first", type=int, default=0, metavar="INDEX",
                   help="index of each family's first world (e.g. 1000: worlds not seen "
                   "before)")
    p.add_argument("--seeds", default="0-1", type=_seeds_arg, metavar="SEEDS",
                   help="noise seeds, e.g. 0-1, 3 or 0,2,5")
    p.add_argument("--map", dest="map_source", choices=MAPS, default="known",
                   help="the map the controllers get (sensed: the lidar on and no map)")
    p.add_argument("--out", required=True, help="output folder (resumed if it holds the "
                   "benchmark)")
    _add_pool_options(p)
    p.add_argument("--stills", type=int, default=6,
                   help="how many of the worst failures to rerun with their plots")
    _add_quiet_option(p)


def _cmd_benchmark(args: argparse.Namespace, echo=print) -> int:
    from apf_mj.experiments.benchmark import benchmark_command

    progress = Progress("benchmark", "run", quiet=args.quiet)
    try:
        return benchmark_command(
            args.families, args.controllers, args.worlds, args.seeds, args.out,
            workers=args.workers, backend=args.backend, ray_address=args.ray_address,
            map_source=args.map_source, stills=args.stills, first=args.first, echo=echo,
            progress=(progress.update, progress.close),
        )
    except KeyboardInterrupt:
        print("interrupted: the same command resumes it", file=sys.stderr)
        return 130


def _cmd_view(args: argparse.Namespace) -> int:
    from apf_mj.tools.viewer import view_command

    return view_command(args.scenario, args.overrides, args.seed, args.speed,
                        args.controller, warn=_warn, strict=args.strict)


def _cmd_bench(args: argparse.Namespace) -> int:
    from apf_mj.tools.loop_cost import bench_command

    return bench_command(args.scenario, args.repeats, args.json, echo=print,
                         controllers=args.controllers, lidar=args.lidar, posts=args.posts)


def _warn(line: str) -> None:
    print(line, file=sys.stderr)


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
        args = parser.parse_args(argv)
        handler = {
            "run": _cmd_run, "drive": _cmd_drive, "bench": _cmd_bench, "keys": _cmd_keys,
            "sweep": _cmd_sweep, "view": _cmd_view, "benchmark": _cmd_benchmark,
        }[args.command]
        return handler(args)
    except (UsageError, ScenarioError, OutputError) as error:
        print(f"error: {one_line(str(error))}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
