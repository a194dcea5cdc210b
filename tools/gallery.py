"""The renders gallery: a still and an animated preview of each paper B environment.

:func:`make_gallery` runs each scenario and writes, per scenario, ``<name>.png`` (the final
frame with the trails, the influence and goal circles, from the overview camera) and
``<name>.gif`` (the whole run sped up to about ten seconds, small). Both are written through a
temporary file and a rename. The frames come from :class:`apf_mj.outputs.video.FrameRenderer`,
the renderer of ``apf-mj run --video``.

Regenerate the committed gallery (``renders/gallery/``) with::

    .venv/bin/python tools/gallery.py
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from PIL import Image

from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario
from apf_mj.outputs.record import RunRecord, record_from_run
from apf_mj.outputs.video import FrameRenderer, temporary_sibling

__all__ = ["make_gallery", "write_still", "write_preview", "default_scenarios", "main"]

#: Colours of the GIF's one palette (shared by all frames, so unchanged pixels stay unchanged).
GIF_COLOURS = 64
#: How long the GIF holds its last frame (ms) before it loops.
GIF_HOLD_MS = 1500
#: Colours of the PNG still's palette (a palette PNG is a third the size of an RGB one).
PNG_COLOURS = 256

_REPO = Path(__file__).resolve().parents[1]


def default_scenarios() -> list[Path]:
    """The paper B environments shipped in ``scenarios/`` (``paper_b_env*.toml``), in order."""
    return sorted((_REPO / "scenarios").glob("paper_b_env[0-9].toml"))


def _file_stem(name: str) -> str:
    """A scenario name as a safe file name."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "scenario"


def _save_atomic(target: Path, save: Callable[[Path], None]) -> None:
    """Call ``save(tmp_path)`` and rename the result onto ``target``."""
    tmp = temporary_sibling(target)
    try:
        save(tmp)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_still(path: Path, record: RunRecord, *, width: int, height: int) -> Path:
    """The final frame of ``record`` (overview camera, trails) as a palette PNG at ``path``."""
    with FrameRenderer(record, width=width, height=height) as frames:
        image = Image.fromarray(frames.render(frames.rows - 1).copy())
    still = image.quantize(PNG_COLOURS, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    _save_atomic(path, lambda tmp: still.save(tmp, format="PNG", optimize=True))
    return path


def write_preview(
    path: Path,
    record: RunRecord,
    *,
    size: tuple[int, int] = (320, 180),
    seconds: float = 10.0,
    fps: float = 10.0,
) -> Path:
    """The whole run, sped up to last about ``seconds`` at ``fps``, as a looping GIF at ``path``.

    All frames share one palette (taken from the last frame, which shows every trail), so the
    GIF stores only what changes from frame to frame.
    """
    width, height = size
    # no text box: unreadable at this size, and it would widen every frame's changed area
    with FrameRenderer(record, width=width, height=height, text=False) as frames:
        t = record.trace["t_s"]
        duration = float(t[-1] - t[0])
        speed = max(duration / seconds, 1e-9)
        rows = frames.frame_rows(fps, speed=speed) if duration > 0 else [0]
        images = [Image.fromarray(frames.render(int(row)).copy()) for row in rows]
    palette = _shared_palette(images)
    indexed = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images]
    frame_ms = max(20, round(1000.0 / fps))
    durations = [frame_ms] * (len(indexed) - 1) + [GIF_HOLD_MS]
    _save_atomic(
        path,
        lambda tmp: indexed[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=indexed[1:],
            duration=durations,
            loop=0,
            optimize=False,
        ),
    )
    return path


def _shared_palette(images: Sequence[Image.Image]) -> Image.Image:
    """One palette for all frames: the last frame's colours, with what moves weighted up.

    The robot and the trails cover few pixels; counted once, median cut would fold their
    colours into the floor's, so the pixels that differ between frames are counted many times.
    """
    first, mid, last = (np.asarray(images[i]) for i in (0, len(images) // 2, -1))
    moving = np.any(first != last, axis=-1) | np.any(mid != last, axis=-1)
    pixels = [last.reshape(-1, 3)] + [frame[moving] for frame in (first, mid, last)] * 6
    source = Image.fromarray(np.ascontiguousarray(np.concatenate(pixels)[:, None, :]))
    return source.quantize(GIF_COLOURS, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)


def make_gallery(
    out_dir: str | os.PathLike[str],
    scenario_paths: Sequence[str | os.PathLike[str]],
    *,
    width: int = 640,
    height: int = 360,
    gif_size: tuple[int, int] = (320, 180),
    gif_seconds: float = 10.0,
    gif_fps: float = 10.0,
    overrides: Sequence[str] = (),
) -> list[Path]:
    """Run each scenario and write its ``<name>.png`` still and ``<name>.gif`` preview.

    ``<name>`` is the scenario's name (file-name safe). ``overrides`` (``key=value``, as
    ``apf-mj run --set``) apply to every scenario. Returns the paths written, still then
    preview per scenario, in the order of ``scenario_paths``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for scenario_path in scenario_paths:
        scenario = load_scenario(scenario_path, overrides)
        record = record_from_run(run_scenario(scenario))
        stem = _file_stem(scenario.name)
        written.append(write_still(out / f"{stem}.png", record, width=width, height=height))
        written.append(
            write_preview(
                out / f"{stem}.gif", record, size=gif_size, seconds=gif_seconds, fps=gif_fps
            )
        )
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """Regenerate the gallery: ``python -m apf_mj.outputs.gallery [--out DIR] [SCENARIO ...]``."""
    parser = argparse.ArgumentParser(
        prog="python -m apf_mj.outputs.gallery",
        description="Write a still (PNG) and a preview (GIF) of each scenario's run.",
    )
    parser.add_argument(
        "scenarios", nargs="*", type=Path, help="scenario files (default: scenarios/paper_b_env*)"
    )
    parser.add_argument(
        "--out", type=Path, default=_REPO / "renders" / "gallery", help="output folder"
    )
    args = parser.parse_args(argv)
    scenarios = args.scenarios or default_scenarios()
    if not scenarios:
        print("no scenarios found", file=sys.stderr)
        return 2
    for path in make_gallery(args.out, scenarios):
        print(f"{path}  {path.stat().st_size / 1024:.0f} KiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
