"""The files a run leaves for people to look at, requested and written in one place.

``apf-mj run`` and ``apf-mj drive`` build :class:`ArtefactOptions` from their flags, call
:func:`check_artefacts` before simulating (a bad request is a user error, exit status 2, before
any simulation time is spent) and :func:`write_artefacts` after the run. A run without
``--video`` pays nothing for rendering: the renderer is only imported when a video is asked for.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco

from apf_mj.outputs.record import RunRecord

__all__ = ["ArtefactOptions", "check_artefacts", "write_artefacts", "MCAP_FILE", "VIDEO_FILE",
           "PLOTS_FILE"]

MCAP_FILE = "run.mcap"
VIDEO_FILE = "video.mp4"
PLOTS_FILE = "plots.png"


@dataclass(frozen=True)
class ArtefactOptions:
    """Which artefacts to write and how."""

    mcap: bool = True
    plots: bool = True
    video: bool = False
    video_width: int = 960
    video_height: int = 540
    video_fps: float = 20.0
    video_camera: str = "overview"


def check_artefacts(model: mujoco.MjModel, options: ArtefactOptions) -> None:
    """Raise :class:`apf_mj.io.OutputError` if the request cannot be honoured."""
    if options.video:
        from apf_mj.outputs.video import check_video_request

        check_video_request(model, options.video_width, options.video_height, options.video_fps)


def write_artefacts(
    out_dir: Path,
    record: RunRecord,
    options: ArtefactOptions,
    progress: Callable[[str, int], Callable[[int, int], None]] | None = None,
) -> dict[str, Path]:
    """Write the requested artefacts into ``out_dir``; returns what was written.

    ``progress(label, total)`` may return a ``(done, total)`` callback for long writers (the
    video); the CLI passes one that drives a progress bar.
    """
    written: dict[str, Path] = {}
    if options.mcap:
        from apf_mj.outputs.mcap_log import write_mcap

        write_mcap(out_dir / MCAP_FILE, record)
        written["mcap"] = out_dir / MCAP_FILE
    if options.plots:
        from apf_mj.outputs.plots import write_plots

        write_plots(out_dir / PLOTS_FILE, record)
        written["plots"] = out_dir / PLOTS_FILE
    if options.video:
        from apf_mj.outputs.video import frame_rows, render_video

        total = len(frame_rows(record.trace["t_s"], options.video_fps))
        callback = progress("video", total) if progress is not None else None
        render_video(
            out_dir / VIDEO_FILE, record, width=options.video_width,
            height=options.video_height, fps=options.video_fps, camera=options.video_camera,
            progress=callback,
        )
        written["video"] = out_dir / VIDEO_FILE
    return written
