"""What the ``apf-mj`` commands share: the parser and its help, argument types, the options
several commands take (artefacts, progress, ``--strict``, ``--controller``, the pool), the
progress display and the exit codes."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import time
import warnings
from collections.abc import Callable, Iterator

from apf_mj.errors import ApfError, ResumeWarning, UsageError, Worded, one_line, wording

__all__ = [
    "EXIT_FAILED", "EXIT_INTERRUPTED", "EXIT_IO", "EXIT_OK", "EXIT_USAGE", "FLAGS", "PHRASES",
    "DefaultsFormatter", "Parser", "Progress", "add_artefact_options", "add_controller_option",
    "add_pool_options", "add_quiet_option", "add_strict_option", "artefact_options",
    "check_warnings", "finite_float", "port_arg", "positive_int_arg", "progress_bar",
    "resume_warnings", "seed_arg", "seeds_arg", "warn", "worded",
]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
#: An output the system could not write (a full disk, a folder made read-only or removed
#: meanwhile): sysexits' EX_IOERR. What was complete is kept; a sweep or benchmark resumes.
EXIT_IO = 74
EXIT_INTERRUPTED = 130
#: The reader of the output went away (``apf-mj ... | head``): 128 + SIGPIPE, as a shell's own.
EXIT_PIPE = 141

#: The command line's name of each Python argument that the library's errors name
#: (:meth:`apf_mj.errors.ApfError.worded`).
FLAGS: dict[str, str] = {
    "backend": "--backend",
    "controller": "--controller",
    "controllers": "--controllers",
    "families": "FAMILIES",
    "first": "--first",
    "grid": "--grid",
    "host": "--host",
    "imu_link": "--imu-link",
    "left_wheel": "--left-wheel",
    "lidar_link": "--lidar-link",
    "map_source": "--map",
    "mesh_dir": "--mesh-dir",
    "motor": "--motor",
    "open_dir": "--open",
    "out": "--out",
    "overrides": "--set",
    "params": "--set",
    "port": "--port",
    "ray_address": "--ray-address",
    "right_wheel": "--right-wheel",
    "robot": "--robot",
    "seeds": "--seeds",
    "stills": "--stills",
    "video_fps": "--video-fps",
    "video_size": "--video-size",
    "workers": "--workers",
    "worlds": "--worlds",
}

#: The command line's words for the phrases of the library's text that are not argument names
#: (:class:`apf_mj.errors.Worded`).
PHRASES: dict[str, str] = {
    "import_path_from": "from the command line (--controller) or from Python",
}

_NAMES = {**FLAGS, **PHRASES}


def worded(error: ApfError | Worded | str) -> str:
    """``error``'s message (or a note, :attr:`Scenario.notes`) as the command line says it: the
    arguments it names are written as their flags (:data:`FLAGS`, :data:`PHRASES`):
    ``"--workers: expected ..."`` for ``"workers: expected ..."``, ``"env.toml (--set k=v): ..."``
    for ``"env.toml (overrides: k=v): ..."``."""
    return wording(error, _NAMES)


class DefaultsFormatter(argparse.HelpFormatter):
    """Help that shows each option's default, where it has a meaningful one."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if "%(default)" in text or default in (None, False, [], argparse.SUPPRESS) \
                or isinstance(action, argparse._StoreFalseAction) \
                or action.option_strings == [] and action.nargs is None:
            return text
        return f"{text} (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2, and whose help shows
    every option's default."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", DefaultsFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def finite_float(what: str, positive: bool = False, non_negative: bool = False):
    """An argparse type: a finite number (``> 0`` with ``positive``, ``>= 0`` with
    ``non_negative``); ``what`` is what the message says was expected."""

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


def seeds_arg(text: str) -> list[int]:
    """An argparse type for ``--seeds``: ``0-9``, ``3``, ``0,2,5`` or ``0-4,10``."""
    from apf_mj.experiments.sweep.grid import parse_seeds

    try:
        return parse_seeds(text)
    except UsageError as err:
        raise argparse.ArgumentTypeError(worded(err)) from None


def port_arg(text: str) -> int:
    """An argparse type for ``--port``: an integer from 0 (any free port) to 65535."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port number in [0, 65535], got {text!r}")
    return value


def positive_int_arg(text: str) -> int:
    """An argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def add_artefact_options(parser: argparse.ArgumentParser) -> None:
    """``--no-mcap``, ``--no-plot`` and the ``--video*`` options."""
    group = parser.add_argument_group("artefacts")
    group.add_argument("--no-mcap", action="store_true", help="do not write run.mcap")
    group.add_argument("--no-plot", action="store_true", help="do not write plots.png")
    group.add_argument("--video", action="store_true", help="render video.mp4 (EGL, H.264)")
    group.add_argument("--video-camera", choices=("overview", "chase"), default="overview",
                       help="a fixed camera over the whole scenario, or one following the robot")
    group.add_argument("--video-size", default="960x540", metavar="WxH", help="video frame size")
    group.add_argument("--video-fps", default=20.0,
                       type=finite_float("a number in (0, 120]", positive=True),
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


def add_quiet_option(p: argparse.ArgumentParser) -> None:
    """``--quiet``."""
    p.add_argument("--quiet", action="store_true",
                   help="no progress output (a bar on a terminal, a line every few seconds "
                   "in a log)")


def add_strict_option(p: argparse.ArgumentParser) -> None:
    """``--strict``."""
    p.add_argument("--strict", action="store_true",
                   help="treat warnings about likely unit mistakes as errors (exit status 2)")


def add_controller_option(p: argparse.ArgumentParser) -> None:
    """``--controller`` of ``run`` and ``view``."""
    p.add_argument("--controller", default=None, metavar="NAME|MODULE:CLASS",
                   help="run this controller instead of the scenario's: a registered name, "
                   "an import path module:Class or a file path/to/law.py:Class (the "
                   "scenario's controller keys are dropped)")


def add_pool_options(p: argparse.ArgumentParser) -> None:
    """``--workers``, ``--backend`` and ``--ray-address``: where the runs of a sweep or a
    benchmark go."""
    from apf_mj.experiments.sweep.api import BACKENDS

    p.add_argument("--workers", type=positive_int_arg, default=None,
                   help="parallel runs (default: the CPU count)")
    p.add_argument("--backend", choices=BACKENDS, default="local",
                   help="local worker processes or Ray")
    p.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="Ray cluster to use with --backend ray (default: a local instance)")


def warn(line: str) -> None:
    """A warning line on stderr."""
    print(line, file=sys.stderr)


@contextlib.contextmanager
def resume_warnings(warn: Callable[[str], None]) -> Iterator[None]:
    """While the block runs, each :class:`~apf_mj.errors.ResumeWarning` the library gives (rows
    a resume dropped) goes to ``warn`` as one line ``warning: ...``, when it is given; other
    warnings are shown as Python shows them."""
    with warnings.catch_warnings():  # restores the filters and showwarning afterwards
        warnings.simplefilter("always", ResumeWarning)
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None) -> None:
            if issubclass(category, ResumeWarning):
                warn(f"warning: {one_line(str(message))}")
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield


def check_warnings(warnings: list[str], strict: bool, warn: Callable[[str], None]) -> None:
    """Hand each warning to ``warn``; with ``strict`` the first becomes a :class:`UsageError`."""
    for line in warnings:
        warn(f"warning: {line}")
    if strict and warnings:
        more = f" (and {len(warnings) - 1} more)" if len(warnings) > 1 else ""
        raise UsageError(f"--strict: {warnings[0]}{more}")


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
