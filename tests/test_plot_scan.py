"""The plot writer with a lidar: one more row (a few scans in the plane, seen from the true pose,
and every scan's ranges over time); without scans the figure is as it was."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure
from matplotlib.image import AxesImage, imread

from apf_mj.control.interface import Pose, Scan
from apf_mj.outputs import plots
from apf_mj.outputs.plot_scan import SCAN_COLOURS, pick_scans
from apf_mj.outputs.plots import write_plots
from apf_mj.outputs.record import RunRecord
from apf_mj.outputs.video_scan import scan_hits, scan_rows

ROOT = Path(__file__).resolve().parent.parent
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
SCAN_TITLE = "lidar scans in the world frame, drawn from the true pose"


@pytest.fixture(scope="module")
def lidar_record() -> RunRecord:
    """Thirty seconds of the corridor with the lidar and a sensed map (scans at 5 Hz): past the
    box, where the robot comes nearest an obstacle."""
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.outputs.record import record_from_run

    scenario = load_scenario(
        ROOT / "scenarios" / "corridor_box.toml",
        ["sensors.lidar.enabled=true", "controller.map=sensed", "duration_s=30"],
    )
    return record_from_run(run_scenario(scenario))


@pytest.fixture(scope="module")
def plain_record(lidar_record: RunRecord) -> RunRecord:
    """The same run without its scans."""
    return dataclasses.replace(
        lidar_record, trace=dataclasses.replace(lidar_record.trace, scans=[])
    )


def _figure(record: RunRecord) -> Figure:
    fig = Figure(figsize=plots._layout(plots._has_scans(record))["size"], dpi=55)
    FigureCanvasAgg(fig)
    plots._draw(fig, record)
    return fig


def _by_title(fig: Figure, start: str):
    found = [ax for ax in fig.axes if ax.get_title().startswith(start)]
    assert len(found) == 1, [ax.get_title() for ax in fig.axes]
    return found[0]


def test_scan_hits_are_the_scans_own_hits_from_the_pose() -> None:
    scan = Scan(
        t_s=1.0,
        angles_rad=np.array([0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi]),
        ranges_m=np.array([1.0, math.inf, 2.0, 0.5]),
        range_min_m=0.1,
        range_max_m=3.0,
        mount_x_m=0.05,
        mount_y_m=-0.02,
        mount_yaw_rad=0.3,
    )
    pose = Pose(0.4, -1.2, 2.0)
    hits = scan_hits(scan, pose.x_m, pose.y_m, pose.heading_rad)
    assert hits.shape == (3, 2)  # the beam without a return is left out
    np.testing.assert_allclose(hits, np.array(scan.hits_xy(pose)), atol=1e-12)


def test_scan_rows_are_the_rows_at_the_scans_times() -> None:
    t = np.arange(0.0, 2.0, 0.02)
    scans = [Scan(t_s=float(v), angles_rad=np.zeros(1), ranges_m=np.ones(1))
             for v in (0.0, 0.2, 0.4 + 1e-12, 1.98)]
    assert scan_rows(t, scans).tolist() == [0, 10, 20, 99]
    assert scan_rows(t[:1], scans).tolist() == [0, 0, 0, 0]
    assert scan_rows(t, []).tolist() == []


def test_the_first_the_nearest_and_the_last_scan_are_picked(lidar_record: RunRecord) -> None:
    tr = lidar_record.trace
    assert len(tr.scans) == 151  # 5 Hz, the first at the start
    picked = pick_scans(lidar_record)
    assert [why for _, why in picked] == ["first", "nearest an obstacle", "last"]
    first, near, last = (k for k, _ in picked)
    assert first == 0 and last == len(tr.scans) - 1
    clearance = tr["clearance_m"][scan_rows(tr["t_s"], tr.scans)]
    assert clearance[near] == pytest.approx(clearance.min())
    plain = dataclasses.replace(lidar_record, trace=dataclasses.replace(tr, scans=[]))
    assert pick_scans(plain) == []


def test_plots_with_scans_get_the_lidar_row(lidar_record: RunRecord, tmp_path: Path) -> None:
    out = write_plots(tmp_path / "plots.png", lidar_record)
    assert out.read_bytes()[:8] == PNG_MAGIC
    image = imread(out)
    height, width = image.shape[:2]
    assert abs(width - 1800) <= 4 and abs(height - 1862) <= 4  # one row more
    assert float(image[..., :3].std()) > 0.05
    assert not list(tmp_path.glob(".*.tmp"))

    fig = _figure(lidar_record)
    assert len(fig.axes) == 12 + 2 + 1  # the twelve panels, the lidar's two, a colour bar
    ax = _by_title(fig, SCAN_TITLE)
    points = [c for c in ax.collections if isinstance(c, PathCollection)]
    picked = pick_scans(lidar_record)
    assert len(points) == len(picked) == 3
    tr = lidar_record.trace
    rows = scan_rows(tr["t_s"], tr.scans)
    for dots, colour, (k, _) in zip(points, SCAN_COLOURS, picked, strict=True):
        row = rows[k]
        assert tr["t_s"][row] == pytest.approx(tr.scans[k].t_s)
        # drawn from the TRUE pose at the scan's time, not from the odometry estimate
        truth = scan_hits(tr.scans[k], tr["x_m"][row], tr["y_m"][row], tr["heading_rad"][row])
        np.testing.assert_allclose(dots.get_offsets(), truth)
        assert len(truth) > 50
        np.testing.assert_allclose(dots.get_facecolor()[0][:3], _rgb(colour))
    # the walls' hits lie on the walls' faces (|y| = 0.55 m), within the range noise
    last = points[-1].get_offsets()
    walls = np.abs(np.abs(last[:, 1]) - 0.55) < 0.05
    assert walls.mean() > 0.5

    ranges = _by_title(fig, "lidar ranges over time")
    images = [a for a in ranges.get_children() if isinstance(a, AxesImage)]
    assert len(images) == 1
    data = images[0].get_array()
    assert data.shape == (len(tr.scans[0].angles_rad), len(tr.scans))
    assert data.mask.any() and not data.mask.all()  # beams without a return, and hits


def test_plots_without_scans_are_as_before(plain_record: RunRecord, tmp_path: Path) -> None:
    fig = _figure(plain_record)
    assert len(fig.axes) == 12
    assert not [ax for ax in fig.axes if ax.get_title().startswith("lidar")]
    assert tuple(fig.get_size_inches()) == pytest.approx(plots._FIG_SIZE_IN)
    out = write_plots(tmp_path / "plain.png", plain_record, dpi=55)
    height, width = imread(out).shape[:2]
    assert abs(width - 900) <= 2 and abs(height - 700) <= 2


def test_the_time_panels_keep_their_size_with_scans(
    lidar_record: RunRecord, plain_record: RunRecord
) -> None:
    """The lidar's row is added below: every other panel keeps its size and its place from the
    top in pixels."""
    with_scans, without = _figure(lidar_record), _figure(plain_record)
    for a, b in zip(with_scans.axes[:12], without.axes, strict=True):
        assert a.get_title() == b.get_title()
        pa = a.get_window_extent()
        pb = b.get_window_extent()
        top_a = with_scans.bbox.height - pa.y1
        top_b = without.bbox.height - pb.y1
        assert pa.width == pytest.approx(pb.width, abs=1.0)
        assert pa.height == pytest.approx(pb.height, abs=1.0)
        assert top_a == pytest.approx(top_b, abs=1.0)


def test_a_moving_obstacle_is_drawn_at_the_scans_times(
    lidar_record: RunRecord, tmp_path: Path
) -> None:
    tr = lidar_record.trace
    n = len(tr)
    mocap = np.zeros((n, 1, 3))
    mocap[:, 0, 0] = np.linspace(2.5, 1.0, n)
    world = dataclasses.replace(lidar_record.world, obstacle_mocap=(0, -1, -1))
    record = dataclasses.replace(
        lidar_record, world=world, trace=dataclasses.replace(tr, mocap_pos=mocap)
    )
    fig = _figure(record)
    ax = _by_title(fig, SCAN_TITLE)
    times = sorted(t.get_text() for t in ax.texts)
    rows = scan_rows(tr["t_s"], tr.scans)[[k for k, _ in pick_scans(record)]]
    assert times == sorted(f"{tr['t_s'][r]:.0f} s" for r in rows)
    write_plots(tmp_path / "moving.png", record, dpi=55)


def _rgb(colour: str) -> tuple[float, float, float]:
    from matplotlib.colors import to_rgb

    return to_rgb(colour)


def test_a_field_of_view_is_drawn_as_a_wedge_and_spans_the_range_image(tmp_path: Path) -> None:
    from matplotlib.patches import Wedge

    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.outputs.record import record_from_run

    scenario = load_scenario(
        ROOT / "scenarios" / "corridor_box.toml",
        ["sensors.lidar.enabled=true", "sensors.lidar.fov_deg=270", "sensors.lidar.beams=271",
         "controller.map=sensed", "duration_s=3"],
    )
    record = record_from_run(run_scenario(scenario))
    fig = _figure(record)
    wedges = [p for p in _by_title(fig, SCAN_TITLE).patches if isinstance(p, Wedge)]
    assert len(wedges) == len(pick_scans(record)) >= 2
    tr = record.trace
    for wedge, (k, _) in zip(wedges, pick_scans(record), strict=True):
        heading = math.degrees(tr["heading_rad"][scan_rows(tr["t_s"], tr.scans)[k]])
        assert wedge.theta2 - wedge.theta1 == pytest.approx(270.0)
        assert wedge.theta1 == pytest.approx(heading - 135.0)  # the first beam, to the right
    ranges = _by_title(fig, "lidar ranges over time")
    assert "271 beams over 270 deg" in ranges.get_title()
    (image,) = [a for a in ranges.get_children() if isinstance(a, AxesImage)]
    assert image.get_extent()[2:] == pytest.approx((-135.5, 135.5))  # one degree a beam
    assert ranges.get_ylim() == pytest.approx((-135.5, 135.5))
    write_plots(tmp_path / "fov.png", record, dpi=55)
