"""The paper-style figure ``plots.png`` of a run; see docs/outputs.md.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.gridspec import GridSpec
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator, ScalarFormatter

from apf_mj.io import atomic_file
from apf_mj.outputs.plot_plane import C_EST as _C_EST
from apf_mj.outputs.plot_plane import C_GOAL as _C_GOAL
from apf_mj.outputs.plot_plane import C_SAFE as _C_SAFE
from apf_mj.outputs.plot_plane import C_TRUE as _C_TRUE
from apf_mj.outputs.plot_plane import LABEL_FONT as _LABEL_FONT
from apf_mj.outputs.plot_plane import TICK_FONT as _TICK_FONT
from apf_mj.outputs.plot_plane import TITLE_FONT as _TITLE_FONT
from apf_mj.outputs.plot_plane import draw_trajectory as _draw_trajectory
from apf_mj.outputs.plot_plane import legend as _legend
from apf_mj.outputs.plot_plane import marked_modes as _marked_modes
from apf_mj.outputs.plot_scan import draw_scan_ranges, draw_scan_snapshots
from apf_mj.outputs.record import RunRecord

__all__ = ["write_plots"]

_RPM_TO_RADPS = 2.0 * math.pi / 60.0
_MAX_POINTS = 2000
"""Most points drawn per line."""
_FIG_SIZE_IN = (1800 / 110, 1400 / 110)
"""Figure size in inches: 1800 x 1400 px at the default dpi."""
_MAX_TITLE_CHARS = 200
"""Longest failure line and longest name in the title (a scenario's name is at most 200
characters already: a record made by hand is bounded all the same)."""
_SCAN_ROW = 1.6
"""Height of the lidar's row (a run with scans), in time panel rows; the figure grows by it."""

_C_CMD = "black"
_C_LEFT = "tab:green"
_C_RIGHT = "tab:purple"


def write_plots(path: str | os.PathLike[str], record: RunRecord, *, dpi: int = 110) -> Path:
    """Draw ``record`` as one PNG at ``path`` (written atomically) and return the path.

    The figure is 1800 x 1400 px at ``dpi=110``; another ``dpi`` scales the resolution, not the
    layout. A run with lidar scans gets one more row (about 1800 x 1862 px): a few scans in the
    plane, seen from the true pose, and every scan's ranges over time
    (:mod:`apf_mj.outputs.plot_scan`). Works for scenario runs and for open-loop drives (no goal,
    no obstacles). The folder of ``path`` must exist; a file already there is replaced only once
    the new one is complete.
    """
    target = Path(path)
    fig = Figure(figsize=_layout(_has_scans(record))["size"], dpi=dpi)
    FigureCanvasAgg(fig)
    _draw(fig, record)
    _save_atomic(fig, target, dpi)
    return target


# --------------------------------------------------------------------------------------------
# layout
# --------------------------------------------------------------------------------------------


def _draw(fig: Figure, record: RunRecord) -> None:
    """Title, shared legend and the twelve panels of ``record`` on ``fig``."""
    tr = record.trace
    n = len(tr)
    idx = _decimate(n, _MAX_POINTS)
    t = tr["t_s"]
    x, y = tr["x_m"], tr["y_m"]
    heading = np.unwrap(tr["heading_rad"]) if n else tr["heading_rad"]
    est_heading = np.unwrap(tr["est_heading_rad"]) if n else tr["est_heading_rad"]
    if n:
        # put the truth on the estimate's branch (a start heading of 3*pi/2 is -pi/2 as a yaw)
        heading = heading + 2.0 * np.pi * np.round((est_heading[0] - heading[0]) / (2.0 * np.pi))
    v_true, omega_true = _true_speeds(t, x, y, heading)
    marked = _marked_modes(tr)
    spans = [(colour, _mode_spans(t, tr["mode"], code)) for code, _, colour in marked]

    scans = _has_scans(record)
    layout = _layout(scans)
    fig.suptitle(_title(record), fontsize=11.5, y=layout["title_y"], va="top", linespacing=1.3)
    # one legend for the line styles every time panel shares (true, estimate, commanded)
    shared = [
        Line2D([], [], color=_C_TRUE, lw=1.5, label="true / measured"),
        Line2D([], [], color=_C_EST, lw=1.5, ls="--", label="odometry estimate"),
        Line2D([], [], color=_C_CMD, lw=1.0, ls="--", label="commanded"),
    ]
    for _, name, colour in marked:
        shared.append(Patch(color=colour, alpha=0.15, label=f"{name} mode (shaded)"))
    fig.legend(
        handles=shared,
        loc="upper center",
        bbox_to_anchor=(0.74, layout["legend_y"]),
        ncol=4,
        fontsize=_LABEL_FONT,
        frameon=False,
        handlelength=2.2,
        columnspacing=1.6,
    )
    grid = GridSpec(
        5 if scans else 4,
        4,
        figure=fig,
        left=0.045,
        right=0.99,
        bottom=layout["bottom"],
        top=layout["top"],
        wspace=0.28,
        hspace=layout["hspace"],
        height_ratios=[1, 1, 1, 1, _SCAN_ROW] if scans else None,
    )
    ax_traj = fig.add_subplot(grid[0:2, 0:2])
    ax_head = fig.add_subplot(grid[0, 2:4])
    ax_lrpm = fig.add_subplot(grid[1, 2], sharex=ax_head)
    ax_rrpm = fig.add_subplot(grid[1, 3], sharex=ax_head, sharey=ax_lrpm)
    ax_x = fig.add_subplot(grid[2, 0], sharex=ax_head)
    ax_y = fig.add_subplot(grid[2, 1], sharex=ax_head)
    ax_v = fig.add_subplot(grid[2, 2], sharex=ax_head)
    ax_w = fig.add_subplot(grid[2, 3], sharex=ax_head)
    ax_wheels = fig.add_subplot(grid[3, 0], sharex=ax_head)
    ax_perr = fig.add_subplot(grid[3, 1], sharex=ax_head)
    ax_herr = fig.add_subplot(grid[3, 2], sharex=ax_head)
    ax_clear = fig.add_subplot(grid[3, 3], sharex=ax_head)

    _draw_trajectory(ax_traj, record, idx)
    td = t[idx]

    # Paper B (b): heading, true and estimated
    ax_head.plot(td, heading[idx], color=_C_TRUE, lw=1.4)
    ax_head.plot(td, est_heading[idx], color=_C_EST, lw=1.4, ls="--")
    _finish(ax_head, "(b) heading: true and odometry estimate", "heading θ (rad)")

    # Paper B (c), (d): wheel speeds in rpm, commanded and as the servo reports them
    for ax, side, letter in ((ax_lrpm, "left", "c"), (ax_rrpm, "right", "d")):
        ax.plot(td, tr[f"{side}_rpm"][idx], color=_C_TRUE, lw=1.4)
        ax.plot(
            td, tr[f"{side}_cmd_rpm"][idx], color=_C_CMD, lw=0.9, ls="--", drawstyle="steps-post"
        )
        _finish(ax, f"({letter}) {side} wheel: commanded and measured", "wheel speed (rpm)")

    # Paper A: x(t), y(t), v(t), omega(t)
    for ax, col, name in ((ax_x, "x_m", "x"), (ax_y, "y_m", "y")):
        ax.plot(td, tr[col][idx], color=_C_TRUE, lw=1.4)
        ax.plot(td, tr[f"est_{col}"][idx], color=_C_EST, lw=1.4, ls="--")
        _finish(ax, f"{name}(t): true and estimate", f"{name} (m)")
    ax_v.plot(td, v_true[idx], color=_C_TRUE, lw=1.4)
    ax_v.plot(td, tr["v_cmd_mps"][idx], color=_C_CMD, lw=0.9, ls="--")
    _finish(ax_v, "v(t): commanded and true (finite diff.)", "v (m/s)")
    ax_w.plot(td, omega_true[idx], color=_C_TRUE, lw=1.4)
    ax_w.plot(td, tr["omega_cmd_radps"][idx], color=_C_CMD, lw=0.9, ls="--")
    _finish(ax_w, "ω(t): commanded and true (finite diff.)", "ω (rad/s)")

    # Paper A: both wheel speeds in rad/s
    for side, colour in (("left", _C_LEFT), ("right", _C_RIGHT)):
        ax_wheels.plot(
            td,
            tr[f"{side}_rpm"][idx] * _RPM_TO_RADPS,
            color=colour,
            lw=1.2,
            label=f"{side} measured",
        )
        ax_wheels.plot(
            td,
            tr[f"{side}_cmd_rpm"][idx] * _RPM_TO_RADPS,
            color=colour,
            lw=0.9,
            ls="--",
            drawstyle="steps-post",
            alpha=0.8,
            label=f"{side} commanded",
        )
    _finish(
        ax_wheels,
        r"wheel speeds $\dot\varphi_l$, $\dot\varphi_r$",
        "wheel speed (rad/s)",
        legend=True,
        ncol=2,
        loc="upper right",
        headroom=0.3,
    )

    # odometry against truth: the drift
    pos_err = np.hypot(tr["est_x_m"] - x, tr["est_y_m"] - y)
    head_err = _wrap(tr["est_heading_rad"] - tr["heading_rad"])
    # in mm and mrad: on a gripping floor the drift is millimetres
    ax_perr.plot(td, 1e3 * pos_err[idx], color=_C_EST, lw=1.4)
    _finish(ax_perr, "odometry position error |estimate − true|", "position error (mm)")
    ax_herr.axhline(0.0, color="gray", lw=0.6)
    ax_herr.plot(td, 1e3 * head_err[idx], color=_C_EST, lw=1.4)
    _finish(ax_herr, "odometry heading error (estimate − true)", "heading error (mrad)")

    _draw_clearance(ax_clear, record, idx)
    if scans:
        # the lidar's row: a few scans in the plane, and every scan's ranges over time
        draw_scan_snapshots(fig.add_subplot(grid[4, 0:2]), record, idx)
        ax_ranges = fig.add_subplot(grid[4, 2:4], sharex=ax_head)
        draw_scan_ranges(ax_ranges, record)
        ax_ranges.xaxis.set_major_locator(MaxNLocator(nbins=8, steps=[1, 2, 2.5, 5, 10]))

    for ax in (
        ax_head,
        ax_lrpm,
        ax_rrpm,
        ax_x,
        ax_y,
        ax_v,
        ax_w,
        ax_wheels,
        ax_perr,
        ax_herr,
        ax_clear,
    ):
        _shade(ax, spans)
        ax.set_xlabel("time (s)", fontsize=_LABEL_FONT, labelpad=1)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]))
        if n:
            ax.set_xlim(float(t[0]), float(max(t[-1], t[0] + 1e-3)))


def _has_scans(record: RunRecord) -> bool:
    """Whether the figure gets the lidar's row: the trace has rows and scans."""
    return bool(record.trace.scans) and len(record.trace) > 0


def _layout(scans: bool) -> dict:
    """Figure size (in), the grid's top, bottom and row spacing, and the title's and the
    legend's heights (figure fractions); with ``scans``, one row more of :data:`_SCAN_ROW`
    rows' height, every other panel keeping its size in pixels."""
    width, height = _FIG_SIZE_IN
    if not scans:
        return {"size": (width, height), "top": 0.905, "bottom": 0.04, "hspace": 0.5,
                "title_y": 0.994, "legend_y": 0.943}
    row = height * (0.905 - 0.04) / 5.5  # a time panel's height: 4 rows, 3 gaps of half a row
    grown = height + (0.5 + _SCAN_ROW) * row
    return {
        "size": (width, grown),
        "top": 1.0 - (1.0 - 0.905) * height / grown,
        "bottom": 0.04 * height / grown,
        "hspace": 0.5 * 5.0 / (4.0 + _SCAN_ROW),  # half a time row, as a fraction of the mean
        "title_y": 1.0 - 0.006 * height / grown,
        "legend_y": 1.0 - 0.057 * height / grown,
    }


def _finish(
    ax: Axes,
    title: str,
    ylabel: str,
    legend: bool = False,
    ncol: int = 1,
    loc: str = "best",
    headroom: float = 0.0,
) -> None:
    """Title, label, ticks, grid and (if ``legend``) the legend of a time panel; ``headroom``
    (a fraction of the data range) is added above the data to keep a wide legend off the lines.
    """
    if headroom > 0:
        y0, y1 = ax.get_ylim()
        ax.set_ylim(y0, y1 + headroom * (y1 - y0))
    ax.set_title(title, fontsize=_TITLE_FONT, pad=3, y=1.0)
    ax.set_ylabel(ylabel, fontsize=_LABEL_FONT, labelpad=2)
    ax.yaxis.set_major_locator(MaxNLocator(nbins=5))
    # plain tick labels: an offset or a power of ten above the axis would collide with the title
    plain = ScalarFormatter(useOffset=False)
    plain.set_scientific(False)
    ax.yaxis.set_major_formatter(plain)
    ax.tick_params(labelsize=_TICK_FONT)
    ax.grid(True, lw=0.4, alpha=0.5)
    if legend:
        _legend(ax, ncol=ncol, loc=loc)


# --------------------------------------------------------------------------------------------
# panels
# --------------------------------------------------------------------------------------------


def _draw_clearance(ax: Axes, record: RunRecord, idx: np.ndarray) -> None:
    """True clearance to the nearest obstacle and distance to the goal over time."""
    tr = record.trace
    td = tr["t_s"][idx]
    clear = tr["clearance_m"][idx]
    goal = tr["goal_distance_m"][idx]
    drawn = False
    if np.isfinite(clear).any():
        ax.plot(
            td,
            np.where(np.isfinite(clear), clear, np.nan),
            color=_C_SAFE,
            lw=1.2,
            label="clearance (footprint to obstacle)",
        )
        ax.axhline(0.0, color=_C_SAFE, lw=0.7, ls=":")
        drawn = True
    if np.isfinite(goal).any():
        ax.plot(td, goal, color=_C_GOAL, lw=1.2, label="goal distance (true)")
        if record.goal_tolerance_m:
            ax.axhline(
                record.goal_tolerance_m, color=_C_GOAL, lw=0.8, ls="--", label="goal tolerance"
            )
        drawn = True
    if not drawn:
        ax.text(
            0.5,
            0.5,
            "no goal, no obstacles",
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=_LABEL_FONT,
            color="gray",
        )
    _finish(ax, "clearance and goal distance (true)", "distance (m)", legend=drawn)


# --------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------


def _decimate(n: int, max_points: int) -> np.ndarray:
    """Indices of at most ``max_points`` evenly strided rows of ``n``, always with the last."""
    if n <= max_points:
        return np.arange(n)
    stride = math.ceil((n - 1) / (max_points - 1))
    idx = np.arange(0, n, stride)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


def _true_speeds(
    t: np.ndarray, x: np.ndarray, y: np.ndarray, heading: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Forward speed (velocity projected on the heading) and yaw rate by central differences.

    The projection on the heading is Paper A's ``v`` for any point on the symmetry axis.
    """
    if len(t) < 2:
        return np.zeros_like(t), np.zeros_like(t)
    vx, vy = np.gradient(x, t), np.gradient(y, t)
    v = vx * np.cos(heading) + vy * np.sin(heading)
    return v, np.gradient(heading, t)


def _mode_spans(t: np.ndarray, mode: np.ndarray, code: int) -> list[tuple[float, float]]:
    """Time intervals during which the controller was in the mode ``code``."""
    if not len(t):
        return []
    on = (mode == code).astype(np.int8)
    edges = np.diff(np.concatenate([[0], on, [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)  # first row after the span
    last = len(t) - 1
    return [(float(t[s]), float(t[min(e, last)])) for s, e in zip(starts, ends, strict=True)]


def _shade(ax: Axes, spans: Sequence[tuple[str, Sequence[tuple[float, float]]]]) -> None:
    """Shade the marked modes' time spans behind the lines of ``ax``."""
    for colour, intervals in spans:
        for t0, t1 in intervals:
            ax.axvspan(t0, t1, color=colour, alpha=0.15, lw=0, zorder=0)


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi


def _fmt(value: object, unit: str, digits: int = 3) -> str:
    """``value`` with ``digits`` decimals (or in scientific notation if that would show 0)."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return "n/a"
    v = float(value)
    if not math.isfinite(v):
        return "n/a"
    if v != 0.0 and abs(v) < 0.5 * 10.0**-digits:
        return f"{v:.1e} {unit}"
    return f"{v:.{digits}f} {unit}"


def _title(record: RunRecord) -> str:
    """Title lines: the verdict and goal measures, the run's other measures, any failure."""
    s = record.summary
    name = str(record.name)
    if len(name) > _MAX_TITLE_CHARS:
        name = name[: _MAX_TITLE_CHARS - 1] + "…"
    failure = s.get("failure")
    if "reached" in s:
        verdict = "REACHED" if s["reached"] else "NOT REACHED"
        tol = record.goal_tolerance_m
        goal = _fmt(s.get("final_goal_error_m"), "m")
        if tol is not None:
            goal += f" (tol {tol:g} m)"
        parts = [
            name,
            verdict,
            f"goal error {goal}",
            f"min clearance {_fmt(s.get('min_clearance_m'), 'm')}",
            f"time to goal {_fmt(s.get('time_to_goal_s'), 's', 1)}",
            f"collisions {s.get('collisions', 'n/a')}",
        ]
    else:
        cmd = s.get("commanded_rpm") or s.get("command_rpm")
        drive = "open-loop drive"
        if cmd is not None:
            drive += f" at {float(cmd[0]):.1f} / {float(cmd[1]):.1f} rpm (left / right)"
        parts = [name, drive, "no goal"]
    line1 = "   |   ".join(parts)
    scenario = s.get("scenario")
    seed = scenario.get("seed") if isinstance(scenario, dict) else s.get("seed")
    line2 = [
        f"seed {seed}" if seed is not None else "",
        f"final odometry error {_fmt(s.get('odometry_error_m'), 'm')}",
        f"heading error {_fmt(s.get('heading_error_rad'), 'rad')}",
        f"path length {_fmt(s.get('path_length_m'), 'm')}",
        f"max wheel speed {_fmt(s.get('max_wheel_rpm'), 'rpm', 1)}",
        f"sim time {_fmt(s.get('sim_time_s'), 's', 1)}",
    ]
    if not failure:
        return line1 + "\n" + "   ".join([*(p for p in line2 if p), "no failure"])
    line3 = f"failure {failure.get('code')}: {failure.get('text')}"
    if len(line3) > _MAX_TITLE_CHARS:
        line3 = line3[: _MAX_TITLE_CHARS - 1] + "…"
    return "\n".join((line1, "   ".join(p for p in line2 if p), line3))


def _save_atomic(fig: Figure, target: Path, dpi: int) -> None:
    """Write ``fig`` as PNG to a temporary file beside ``target``, then rename it over it."""
    with atomic_file(target) as handle:
        # light compression: about half the encoding time of the default, a slightly larger file
        fig.savefig(handle, format="png", dpi=dpi, pil_kwargs={"compress_level": 3})
