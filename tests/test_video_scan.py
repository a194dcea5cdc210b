"""The video with a lidar: each frame draws the latest scan's hits (and a fan of its rays) as a
few hundred line geoms at most; without scans, or with ``scans=False``, the frame is as it was."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from apf_mj.outputs.record import RunRecord
from apf_mj.outputs.video import FrameRenderer, render_video
from apf_mj.outputs.video_scan import (
    MAX_SCAN_MARKERS,
    MAX_SCAN_RAYS,
    ScanOverlay,
    scan_hits,
    scan_rows,
)

ROOT = Path(__file__).resolve().parent.parent
W, H = 320, 240


@pytest.fixture(scope="module")
def lidar_record() -> RunRecord:
    """Three seconds of the corridor with the lidar and a sensed map: 16 scans at 5 Hz."""
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.outputs.record import record_from_run

    scenario = load_scenario(
        ROOT / "scenarios" / "corridor_box.toml",
        ["sensors.lidar.enabled=true", "controller.map=sensed", "duration_s=3"],
    )
    return record_from_run(run_scenario(scenario))


def _lines(frames: FrameRenderer) -> int:
    scene = frames._renderer.scene
    return sum(1 for g in scene.geoms[: scene.ngeom] if g.type == mujoco.mjtGeom.mjGEOM_LINE)


def test_the_overlay_holds_the_latest_scan_from_the_true_pose(lidar_record: RunRecord) -> None:
    tr = lidar_record.trace
    t = tr["t_s"]
    overlay = ScanOverlay(tr, z_m=0.075, dash_m=0.01, ray_start_m=0.12)
    assert len(overlay) == len(tr.scans) == 16
    times = np.array([s.t_s for s in tr.scans])
    for row in (0, 1, 9, 10, 11, len(tr) - 1):
        assert overlay.latest(row) == int(np.flatnonzero(times <= t[row] + 1e-9)[-1])
    row = 12  # 0.24 s: the scan of 0.2 s (row 10) is the latest
    k = overlay.latest(row)
    dash_from, dash_to, ray_from, ray_to = overlay.segments(row)
    scan = tr.scans[k]
    r = scan_rows(t, tr.scans)[k]
    hits = scan_hits(scan, tr["x_m"][r], tr["y_m"][r], tr["heading_rad"][r])
    assert len(hits) > MAX_SCAN_MARKERS  # so the marks are decimated
    assert 0 < len(dash_to) <= MAX_SCAN_MARKERS and 0 < len(ray_to) <= MAX_SCAN_RAYS
    # every dash ends on a hit, a dash's length short of it, at the sensor's height
    d = np.linalg.norm(hits[None, :, :] - dash_to[:, None, :2], axis=-1).min(axis=1)
    assert d.max() < 1e-12
    np.testing.assert_allclose(np.linalg.norm(dash_to - dash_from, axis=1), 0.01)
    assert np.all(dash_from[:, 2] == 0.075) and np.all(ray_to[:, 2] == 0.075)
    # the rays start clear of the robot, on the lines from the sensor to the hits
    c, s = math.cos(tr["heading_rad"][r]), math.sin(tr["heading_rad"][r])
    sensor = np.array([tr["x_m"][r] + c * scan.mount_x_m - s * scan.mount_y_m,
                       tr["y_m"][r] + s * scan.mount_x_m + c * scan.mount_y_m])
    np.testing.assert_allclose(np.linalg.norm(ray_from[:, :2] - sensor, axis=1), 0.12)
    assert overlay.segments(row)[0] is dash_from  # computed once per scan


def test_a_frame_draws_the_scan_and_differs_from_one_without(lidar_record: RunRecord) -> None:
    row = len(lidar_record.trace) - 1
    with FrameRenderer(lidar_record, width=W, height=H, text=False) as frames:
        with_scan = frames.render(row).copy()
        drawn = _lines(frames)
        marks = sum(len(a) for a in frames._scan.segments(row)[1::2])
    with FrameRenderer(lidar_record, width=W, height=H, text=False, scans=False) as frames:
        without = frames.render(row).copy()
        bare = _lines(frames)
    assert 0 < marks <= MAX_SCAN_MARKERS + MAX_SCAN_RAYS
    assert drawn - bare == marks
    changed = np.abs(with_scan.astype(int) - without.astype(int)).max(axis=-1) > 40
    assert changed.sum() > 50
    # what changed is the scan's yellow: red and green up, blue down
    diff = with_scan[changed].astype(int) - without[changed].astype(int)
    assert np.median(diff[:, 1]) > 0 and np.median(diff[:, 2]) <= 0

    # a record without scans draws the same frame as scans=False
    plain = dataclasses.replace(
        lidar_record, trace=dataclasses.replace(lidar_record.trace, scans=[])
    )
    with FrameRenderer(plain, width=W, height=H, text=False) as frames:
        np.testing.assert_array_equal(frames.render(row), without)
        assert frames._scan is None


def test_the_video_with_scans_renders(lidar_record: RunRecord, tmp_path: Path) -> None:
    path = tmp_path / "scan.mp4"
    info = render_video(path, lidar_record, width=W, height=H, fps=2)
    assert info["frames"] == 7
    reader = imageio.get_reader(path, format="FFMPEG")
    try:
        frames = [np.asarray(f) for f in reader]
    finally:
        reader.close()
    assert abs(len(frames) - 7) <= 1
    assert frames[-1].shape == (H, W, 3) and frames[-1].std() > 10


def test_a_field_of_views_marks_lie_inside_it() -> None:
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario

    scenario = load_scenario(
        ROOT / "scenarios" / "corridor_box.toml",
        ["sensors.lidar.enabled=true", "sensors.lidar.fov_deg=90", "sensors.lidar.beams=91",
         "controller.map=sensed", "duration_s=0.5"],
    )
    tr = run_scenario(scenario).trace
    overlay = ScanOverlay(tr, z_m=0.075, dash_m=0.01)
    row = len(tr) - 1
    k = overlay.latest(row)
    scan = tr.scans[k]
    r = scan_rows(tr["t_s"], tr.scans)[k]
    x, y, heading = tr["x_m"][r], tr["y_m"][r], tr["heading_rad"][r]
    c, s = math.cos(heading), math.sin(heading)
    sensor = np.array([x + c * scan.mount_x_m - s * scan.mount_y_m,
                       y + s * scan.mount_x_m + c * scan.mount_y_m])
    _, dash_to, _, ray_to = overlay.segments(row)
    marks = np.vstack([dash_to, ray_to])[:, :2] - sensor
    assert len(dash_to) > 10  # the box and the walls ahead
    bearing = np.remainder(np.arctan2(marks[:, 1], marks[:, 0]) - heading + np.pi, 2 * np.pi)
    assert np.all(np.abs(bearing - np.pi) <= math.radians(45.0) + 1e-6)
    # the walls are seen out to the view's edges
    assert np.abs(bearing - np.pi).max() > math.radians(30.0)
