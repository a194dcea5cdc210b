"""The plot writer: one valid, non-blank PNG of the expected size for runs and drives."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from apf_mj.outputs.plots import write_plots
from apf_mj.outputs.record import RunRecord

ROOT = Path(__file__).resolve().parent.parent
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="session")
def env1_record() -> RunRecord:
    """A run of Paper B's environment 1 (obstacle on the start-goal line: stall and escape)."""
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.outputs.record import record_from_run

    return record_from_run(run_scenario(load_scenario(ROOT / "scenarios" / "paper_b_env1.toml")))


@pytest.fixture(scope="session")
def drive_record() -> RunRecord:
    """A short open-loop drive: no goal, no obstacles."""
    from apf_mj.outputs.record import record_from_drive
    from apf_mj.tools.drive import drive

    return record_from_drive(drive("ddmr_xl430", 30, 20, 2.0))


def _check_png(path: Path, dpi: int = 110) -> np.ndarray:
    assert path.is_file()
    assert path.read_bytes()[:8] == PNG_MAGIC
    image = imread(path)
    height, width = image.shape[:2]
    assert abs(width - 1800 * dpi / 110) <= 4
    assert abs(height - 1400 * dpi / 110) <= 4
    rgb = image[..., :3]
    assert float(rgb.std()) > 0.05, "the figure looks blank"
    assert float((rgb.mean(axis=2) < 0.5).mean()) > 0.005, "hardly anything dark is drawn"
    assert not list(path.parent.glob(".*.tmp")), "a temporary file was left behind"
    return image


def test_run_record(env1_record: RunRecord, tmp_path: Path) -> None:
    out = write_plots(tmp_path / "plots.png", env1_record)
    assert out == tmp_path / "plots.png"
    _check_png(out)


def test_drive_record_replaces_file(drive_record: RunRecord, tmp_path: Path) -> None:
    assert drive_record.goal_xy is None and not len(drive_record.influence_radius_m)
    target = tmp_path / "drive.png"
    target.write_bytes(b"old")
    assert write_plots(str(target), drive_record) == target
    _check_png(target)


def test_moving_obstacle_and_route(env1_record: RunRecord, tmp_path: Path) -> None:
    """A moving obstacle (mocap) and waypoints draw too; ``dpi`` scales the resolution."""
    tr = env1_record.trace
    n = len(tr)
    mocap = np.zeros((n, 1, 3))
    mocap[:, 0, 0] = np.linspace(1.0, 0.2, n)
    mocap[:, 0, 1] = 0.4
    world = dataclasses.replace(env1_record.world, obstacle_mocap=(0,))
    trace = dataclasses.replace(tr, mocap_pos=mocap)
    record = dataclasses.replace(
        env1_record, world=world, trace=trace, waypoints_xy=np.array([[0.7, 0.3], [1.5, 0.0]])
    )
    _check_png(write_plots(tmp_path / "moving.png", record, dpi=55), dpi=55)


def test_short_and_failed_run(env1_record: RunRecord, tmp_path: Path) -> None:
    """A trace cut off after a few ticks, with a failure and no goal time, still draws."""
    tr = env1_record.trace
    trace = dataclasses.replace(tr, data=tr.data[:3].copy(), events=[], qpos=None, mocap_pos=None)
    summary = dict(env1_record.summary)
    summary.update(
        reached=False,
        time_to_goal_s=None,
        min_clearance_m=None,
        failure={"code": "interrupted", "text": "the run was interrupted"},
    )
    record = dataclasses.replace(env1_record, trace=trace, summary=summary)
    _check_png(write_plots(tmp_path / "short.png", record, dpi=55), dpi=55)


@pytest.fixture(scope="module")
def box_record() -> RunRecord:
    """A few seconds of the corridor world: two walls and a turned box."""
    from apf_mj.experiments.runner import run_scenario
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.outputs.record import record_from_run

    scenario = load_scenario(ROOT / "scenarios" / "corridor_box.toml", ["duration_s=3"])
    return record_from_run(run_scenario(scenario))


def test_boxes_and_walls_draw_as_turned_rectangles_with_grown_outlines(
    box_record: RunRecord, tmp_path: Path
) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import PatchCollection
    from matplotlib.figure import Figure

    from apf_mj.outputs.plot_plane import draw_trajectory

    world = box_record.world
    assert world.obstacle_kind.tolist() == [1, 1, 1]
    assert box_record.influence_margin_m == pytest.approx([0.2, 0.2, 0.2])
    _check_png(write_plots(tmp_path / "boxes.png", box_record, dpi=55), dpi=55)

    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_trajectory(ax, box_record, np.arange(len(box_record.trace)))
    collections = [c for c in ax.collections if isinstance(c, PatchCollection)]
    solid = max(collections, key=lambda c: c.get_zorder())  # the obstacles, over the outlines
    box = solid.get_paths()[2].vertices
    corners = np.array(world.obstacle_footprint(2).corners())
    assert all(np.isclose(box, c).all(axis=1).any() for c in corners)  # the turned corners
    outlines = min(collections, key=lambda c: c.get_zorder())
    assert len(outlines.get_paths()) == 3 + 1  # three grown outlines and the goal's circle
    grown = outlines.get_paths()[2].vertices
    distances = [world.obstacle_footprint(2).map_obstacle().distance_m(*p) for p in grown]
    assert distances == pytest.approx([0.2] * len(grown))
    labels = ax.get_legend_handles_labels()[1]
    assert "box / wall" in labels and "obstacle" not in labels
    x0, x1 = ax.get_xlim()
    assert x0 < -0.5 - 0.2 and x1 > 3.5 + 0.2  # the walls and their outlines are in view


def test_an_unset_influence_is_drawn_as_it_resolves_for_the_robot() -> None:
    """paper A's warehouse route leaves rho_0 unset: 3 m on paper A's robot, drawn as before;
    on a smaller robot the law's scaled rho_0."""
    from helpers import make_robot

    from apf_mj.control.controllers import ApfForceParams, DistanceVectorParams
    from apf_mj.control.scaling import PAPER_A_ROBOT
    from apf_mj.outputs.record import influence_distance_m

    castor = make_robot(footprint_radius_m=PAPER_A_ROBOT.footprint_radius_m,
                        wheel_radius_m=0.075, half_track_m=0.5, top_wheel_radps=20.0)
    assert influence_distance_m(DistanceVectorParams(), castor) == 3.0
    small = make_robot(footprint_radius_m=PAPER_A_ROBOT.footprint_radius_m / 4)
    assert influence_distance_m(DistanceVectorParams(), small) == pytest.approx(0.75)
    assert influence_distance_m(DistanceVectorParams()) == 0.0  # no robot: nothing to draw
    assert influence_distance_m(ApfForceParams(safe_distance_m=0.3), small) == 0.3
