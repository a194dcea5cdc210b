"""The gallery writer: a still and an animated preview per scenario."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from PIL import Image

_SPEC = importlib.util.spec_from_file_location(
    "gallery", Path(__file__).resolve().parents[1] / "tools" / "gallery.py")
gallery = importlib.util.module_from_spec(_SPEC)
sys.modules["gallery"] = gallery
_SPEC.loader.exec_module(gallery)
default_scenarios, make_gallery = gallery.default_scenarios, gallery.make_gallery

ENV1 = Path(__file__).resolve().parents[1] / "scenarios" / "paper_b_env1.toml"


def test_gallery_writes_a_png_and_a_gif_per_scenario(tmp_path):
    paths = make_gallery(
        tmp_path,
        [ENV1],
        width=160,
        height=90,
        gif_size=(96, 54),
        gif_seconds=2.0,
        gif_fps=3.0,
        overrides=["duration_s=6"],
    )
    assert [p.name for p in paths] == ["paper-b-env1.png", "paper-b-env1.gif"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper-b-env1.gif", "paper-b-env1.png"]
    with Image.open(paths[0]) as still:
        assert still.format == "PNG"
        assert still.size == (160, 90)
    with Image.open(paths[1]) as preview:
        assert preview.format == "GIF"
        assert preview.size == (96, 54)
        # floor(2 s * 3 fps) + 1 frames; Pillow merges identical neighbours into one
        assert 2 <= preview.n_frames <= 7
        assert preview.info.get("loop") == 0
    assert all(p.stat().st_size < 100_000 for p in paths)


def test_default_scenarios_are_the_paper_b_environments():
    names = [p.name for p in default_scenarios()]
    assert names == [f"paper_b_env{i}.toml" for i in (1, 2, 3, 4)]
