"""The video renderer: a decodable H.264 mp4 with the right frames, and the CLI's checks."""

from __future__ import annotations

import math

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from apf_mj.io import OutputError
from apf_mj.outputs.record import record_from_drive
from apf_mj.outputs.video import (
    FrameRenderer,
    check_video_request,
    frame_rows,
    parse_video_size,
    render_video,
    simplify_path,
)
from apf_mj.tools.drive import drive

DURATION_S = 4.0
W, H = 320, 240


@pytest.fixture(scope="module")
def record():
    """Four seconds of a left-curving open-loop drive."""
    return record_from_drive(drive("ddmr_xl430", 30.0, 45.0, DURATION_S))


def _decode(path):
    reader = imageio.get_reader(path, format="FFMPEG")
    try:
        meta = reader.get_meta_data()
        frames = [np.asarray(f) for f in reader]
    finally:
        reader.close()
    return meta, frames


def test_overview_video_is_h264_yuv420p_with_one_frame_per_tick_of_the_frame_clock(
    record, tmp_path
):
    fps = 4
    calls = []
    path = tmp_path / "run.mp4"
    info = render_video(
        path, record, width=W, height=H, fps=fps, progress=lambda d, t: calls.append((d, t))
    )
    expected = math.floor(DURATION_S * fps) + 1
    assert info["frames"] == expected
    assert (info["width"], info["height"], info["fps"]) == (W, H, fps)
    assert info["seconds"] == pytest.approx(expected / fps)
    assert calls == [(i, expected) for i in range(1, expected + 1)]
    assert [p.name for p in tmp_path.iterdir()] == ["run.mp4"]  # no temporary file left

    meta, frames = _decode(path)
    assert meta["codec"] == "h264"
    assert meta["pix_fmt"].startswith("yuv420p")
    assert abs(len(frames) - expected) <= 1
    assert frames[0].shape == (H, W, 3)
    for frame in (frames[0], frames[-1]):
        assert frame.std() > 10  # a scene, not a blank buffer
    # the robot moved: a good part of the picture changed between the first and last frames
    changed = np.abs(frames[-1].astype(int) - frames[0].astype(int)).max(axis=-1) > 40
    assert changed.mean() > 0.005


def test_chase_camera_follows_the_robot(record, tmp_path):
    path = tmp_path / "chase.mp4"
    info = render_video(path, record, width=W, height=H, fps=1.5, camera="chase", trails=False)
    assert info["frames"] == math.floor(DURATION_S * 1.5) + 1
    _, frames = _decode(path)
    assert all(f.std() > 10 for f in frames)
    with FrameRenderer(record, width=W, height=H, camera="overview") as overview:
        top = overview.render(0).copy()
    assert np.abs(frames[0].astype(int) - top.astype(int)).mean() > 10  # another viewpoint


@pytest.mark.parametrize("camera", ["overview", "chase"])
def test_a_bare_renderer_with_the_frames_camera_draws_the_same_picture(record, camera):
    """What benchmarks/run_all.py compares the pipeline with: the same view, lights placed."""
    import mujoco

    row = len(record.trace) // 2
    with FrameRenderer(record, width=160, height=96, camera=camera, trails=False,
                       text=False) as frames:
        expected = frames.render(row).copy()
        view = frames.camera(row)
    model = record.world.model
    data = mujoco.MjData(model)
    data.qpos[:] = record.trace.qpos[row]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    with mujoco.Renderer(model, 96, 160) as bare:
        bare.update_scene(data, view)
        np.testing.assert_array_equal(bare.render(), expected)


def test_unknown_camera_fails_before_writing(record, tmp_path):
    with pytest.raises(ValueError, match="camera"):
        render_video(tmp_path / "x.mp4", record, width=W, height=H, fps=2, camera="drone")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("width", "height", "fragment"),
    [
        (4000, 3000, "at most 1920x1080"),
        (1922, 1080, "at most 1920x1080"),
        (321, 240, "even"),
        (320, 239, "even"),
        (0, 240, "positive"),
        (320, -2, "positive"),
    ],
)
def test_check_video_request_rejects_bad_sizes(empty_world, width, height, fragment):
    with pytest.raises(OutputError, match="^video_size: ") as err:
        check_video_request(empty_world.model, width, height, 30)
    assert fragment in str(err.value)
    assert f"{width}x{height}" in str(err.value)


@pytest.mark.parametrize("fps", [0, -1, 121, math.nan, math.inf])
def test_check_video_request_rejects_bad_frame_rates(empty_world, fps):
    with pytest.raises(OutputError, match="^video_fps: "):
        check_video_request(empty_world.model, 1280, 720, fps)


def test_check_video_request_accepts_the_buffer_size(empty_world):
    check_video_request(empty_world.model, 1920, 1080, 120)
    check_video_request(empty_world.model, 2, 2, 0.5)


def test_parse_video_size():
    assert parse_video_size("1280x720") == (1280, 720)
    assert parse_video_size(" 640X360 ") == (640, 360)
    with pytest.raises(OutputError, match="^video_size: expected WIDTHxHEIGHT"):
        parse_video_size("720p")


def test_frame_rows_pick_the_nearest_trace_row():
    t = np.arange(0.0, 1.0 + 1e-9, 0.02)  # 51 rows, 1 s
    rows = frame_rows(t, fps=30)
    assert len(rows) == 31
    assert rows[0] == 0 and rows[-1] == 50
    times = np.arange(31) / 30
    assert np.all(np.abs(t[rows] - times) <= 0.01 + 1e-12)
    assert len(frame_rows(t, fps=10, speed=2.0)) == 6
    assert frame_rows(np.zeros(1), fps=30).tolist() == [0]


def test_simplify_path_keeps_corners_only():
    line = np.column_stack([np.linspace(0, 1, 50), np.zeros(50)])
    assert simplify_path(line, 1e-3).tolist() == [0, 49]
    corner = np.concatenate([line, np.column_stack([np.ones(50), np.linspace(0, 1, 50)])[1:]])
    kept = simplify_path(corner, 1e-3)
    assert kept.tolist() == [0, 49, 98]


def test_boxes_and_walls_get_their_influence_outlines(tmp_path):
    """The walls and the box render as MuJoCo geoms; the overlays add their grown outlines,
    and the overview holds the whole corridor."""
    from pathlib import Path

    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.outputs.record import record_from_run

    scenario = load_scenario(
        Path(__file__).resolve().parent.parent / "scenarios" / "corridor_box.toml",
        ["duration_s=1"],
    )
    rec = record_from_run(run_scenario(scenario))
    with FrameRenderer(rec, width=W, height=H, trails=False, text=False) as frames:
        assert sorted(frames._boxes) == [0, 1, 2]
        assert len(frames._box_lines) == 3
        points = frames._scene_points()
        assert points[:, 0].min() < -0.5 - 0.2 and points[:, 0].max() > 3.5 + 0.2
        assert points[:, 2].max() == pytest.approx(0.3)  # the walls' tops, not a post's radius
        frames.render(0)
        scene = frames._renderer.scene
        lines = sum(1 for g in scene.geoms[: scene.ngeom]
                    if g.type == mujoco.mjtGeom.mjGEOM_LINE)
        goal_ring = len(frames._unit_ring(rec.goal_tolerance_m)) - 1
        assert lines == sum(len(a) for a, _ in frames._box_lines) + goal_ring
        assert frames.render(0).std() > 10
    info = render_video(tmp_path / "boxes.mp4", rec, width=W, height=H, fps=2)
    assert info["frames"] == 3
