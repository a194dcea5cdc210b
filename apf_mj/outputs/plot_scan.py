"""The lidar's panels of the plot writer (:mod:`apf_mj.outputs.plots`), drawn when the run's
trace holds scans.

- :func:`draw_scan_snapshots`: a few scans in the world frame (the first, the one taken where
  the robot was nearest an obstacle, the last), each seen from the robot's true pose at its
  time, so the panel shows what the sensor saw (not what the odometry believed): the hits
  coloured by scan, the robot's footprint and the sensor's range at those poses (a circle, or
  the wedge of its field of view where that is short of a turn), the obstacles' outlines and
  the true path.
- :func:`draw_scan_ranges`: every scan's ranges as an image over time and beam bearing (in the
  robot's frame, 0 ahead, positive to the left), white where a beam had no return; the bearing
  axis spans the beams, a full turn or the field of view.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Wedge

from apf_mj.outputs.plot_plane import C_TRUE, LABEL_FONT, LEGEND_FONT, TICK_FONT, TITLE_FONT
from apf_mj.outputs.plot_plane import draw_obstacles as _draw_obstacles
from apf_mj.outputs.plot_plane import set_plane_limits as _set_plane_limits
from apf_mj.outputs.record import RunRecord
from apf_mj.outputs.video_scan import scan_hits, scan_origin, scan_rows

__all__ = ["SCAN_COLOURS", "draw_scan_ranges", "draw_scan_snapshots", "pick_scans"]

#: Colours of the scans the snapshot panel draws, in time order.
SCAN_COLOURS = ("#1b9e77", "#d95f02", "#7570b3")
_MAX_IMAGE_SCANS = 1500
"""Most scans (columns) in the range image; more are evenly strided."""
_BAR_CELL = 0.042
"""Width (figure fraction) the range image gives up for its colour bar and the bar's labels."""
_LEGEND_SHARE = 0.2
"""Top share of the snapshot panel's height kept free for its legend (three rows)."""
_C_OBSTACLE_FILL = "0.86"
_C_OBSTACLE_EDGE = "dimgray"


def pick_scans(record: RunRecord) -> list[tuple[int, str]]:
    """``(index, why)`` of the scans the snapshot panel draws, in time order: the first, the
    one taken where the robot was nearest an obstacle (its true clearance; without obstacles,
    the scan with the shortest range; failing that, the middle one) and the last, each once."""
    scans = record.trace.scans
    if not scans:
        return []
    clearance = record.trace["clearance_m"][scan_rows(record.trace["t_s"], scans)]
    if np.isfinite(clearance).any():
        near = int(np.nanargmin(np.where(np.isfinite(clearance), clearance, np.nan)))
        why = "nearest an obstacle"
    else:
        shortest = np.array([_min_range(s) for s in scans])
        if np.isfinite(shortest).any():
            near, why = int(np.argmin(shortest)), "shortest range"
        else:
            near, why = len(scans) // 2, "middle"
    picked: dict[int, str] = {0: "first"}
    picked.setdefault(near, why)
    picked.setdefault(len(scans) - 1, "last")
    return sorted(picked.items())


def _min_range(scan) -> float:
    r = np.asarray(scan.ranges_m, dtype=float)
    r = r[np.isfinite(r)]
    return float(r.min()) if len(r) else math.inf


def draw_scan_snapshots(ax: Axes, record: RunRecord, idx: np.ndarray) -> None:
    """A few scans' hits in the world frame from the true pose at each scan's time, coloured
    by scan, with the robot's footprint, the sensor's range circle (faint), the obstacles'
    outlines and the true path (``idx``: its rows drawn)."""
    tr = record.trace
    scans = tr.scans
    handles_robot = record.world.handles
    foot_r = float(handles_robot.footprint_radius_m)
    foot_off = float(handles_robot.footprint_offset_m)
    hl = float(handles_robot.footprint_half_length_m)
    hw = float(handles_robot.footprint_half_width_m)
    picked = pick_scans(record)
    rows = scan_rows(tr["t_s"], scans)
    xs, ys = _draw_obstacles(ax, record, idx, fill=_C_OBSTACLE_FILL, edge=_C_OBSTACLE_EDGE,
                             rows=rows[[k for k, _ in picked]])
    ax.plot(tr["x_m"][idx], tr["y_m"][idx], color=C_TRUE, lw=1.0, alpha=0.45, zorder=3)
    xs.append(tr["x_m"])
    ys.append(tr["y_m"])
    legend: list[Line2D | Patch] = []
    for colour, (k, why) in zip(SCAN_COLOURS, picked, strict=False):
        scan = scans[k]
        row = int(rows[k])
        x, y, heading = (float(tr[c][row]) for c in ("x_m", "y_m", "heading_rad"))
        hits = scan_hits(scan, x, y, heading)
        ox, oy = scan_origin(scan, x, y, heading)
        ax.scatter(hits[:, 0], hits[:, 1], s=5, color=colour, lw=0, zorder=7)
        c, s = math.cos(heading), math.sin(heading)
        cx, cy = x + foot_off * c, y + foot_off * s
        ax.add_patch(Circle((cx, cy), foot_r, fill=False, ec=colour, lw=1.3, zorder=8))
        box = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
        ax.plot(cx + c * box[:, 0] - s * box[:, 1], cy + s * box[:, 0] + c * box[:, 1],
                color=colour, lw=0.8, zorder=8)
        ax.plot([cx, cx + foot_r * c], [cy, cy + foot_r * s], color=colour, lw=1.3, zorder=8)
        ax.plot([ox], [oy], "+", color=colour, ms=6, mew=1.2, zorder=8)
        if math.isfinite(scan.range_max_m):
            ax.add_patch(_range_outline(scan, ox, oy, heading, colour))
        legend.append(Line2D([], [], color=colour, marker="o", ms=4, ls="none",
                             label=f"t = {scan.t_s:.1f} s ({why}): {len(hits)} "
                             + ("hit" if len(hits) == 1 else "hits")))
        xs.extend([hits[:, 0], np.array([cx - foot_r, cx + foot_r])])
        ys.extend([hits[:, 1], np.array([cy - foot_r, cy + foot_r])])
    legend.append(Line2D([], [], color="gray", marker="o", mfc="none", ms=7, ls="none",
                         label="robot footprint (circle, rectangle; true pose), + sensor"))
    full = all(scans[k].full_turn for k, _ in picked)
    legend.append(Line2D([], [], color="gray", ls=":", lw=0.8,
                         label="sensor's range max" if full else
                         "sensor's range max and field of view"))
    if len(record.world.obstacle_xy):
        legend.append(Patch(fc=_C_OBSTACLE_FILL, ec=_C_OBSTACLE_EDGE, label="obstacle"))
    legend.append(Line2D([], [], color=C_TRUE, lw=1.0, alpha=0.45, label="true path"))
    _limits_below_legend(ax, xs, ys)
    ax.set_aspect("equal", adjustable="box")
    ax.set_title("lidar scans in the world frame, drawn from the true pose at each scan's time",
                 fontsize=TITLE_FONT, pad=3, y=1.0)
    ax.set_xlabel("x (m)", fontsize=LABEL_FONT, labelpad=1)
    ax.set_ylabel("y (m)", fontsize=LABEL_FONT, labelpad=2)
    ax.tick_params(labelsize=TICK_FONT)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(handles=legend, fontsize=LEGEND_FONT, loc="upper center", ncol=3, framealpha=0.85,
              handlelength=1.6, borderpad=0.3, labelspacing=0.25, columnspacing=0.8)


def _range_outline(scan, ox: float, oy: float, heading_rad: float, colour: str) -> Patch:
    """The sensor's reach at ``(ox, oy)``: a circle of its longest range for a full turn, the
    wedge of its field of view otherwise (from its first beam's bearing to its last's)."""
    style = {"fill": False, "ec": colour, "lw": 0.8, "ls": ":", "alpha": 0.45, "zorder": 2}
    if scan.full_turn or len(scan.angles_rad) < 2:
        return Circle((ox, oy), scan.range_max_m, **style)
    start = math.degrees(heading_rad + scan.mount_yaw_rad + scan.angle_min_rad)
    return Wedge((ox, oy), scan.range_max_m, start, start + math.degrees(scan.fov_rad), **style)


def _limits_below_legend(ax: Axes, xs: list[np.ndarray], ys: list[np.ndarray]) -> None:
    """The plane's limits (:func:`~apf_mj.outputs.plot_plane.set_plane_limits`), raised where
    needed so that what is drawn stays below the legend along the top."""
    _set_plane_limits(ax, xs, ys)
    y_all = np.concatenate([np.ravel(v) for v in ys])
    y_all = y_all[np.isfinite(y_all)]
    if not len(y_all):
        return
    y0, y1 = ax.get_ylim()
    top, bottom = float(y_all.max()), float(y_all.min())
    if top > y1 - _LEGEND_SHARE * (y1 - y0):
        # a point as far above the data as the legend needs, once the limits fit it
        lift = top + _LEGEND_SHARE / (1.0 - _LEGEND_SHARE) * (top - min(bottom, y0))
        _set_plane_limits(ax, [*xs, np.array([np.mean(ax.get_xlim())])], [*ys, np.array([lift])])


def draw_scan_ranges(ax: Axes, record: RunRecord) -> None:
    """Every scan's ranges (colour) by time and beam bearing in the robot's frame; white where
    a beam had no return; the snapshot panel's scans marked by lines of their colours."""
    scans = record.trace.scans
    first = scans[0]
    n_beams = len(first.angles_rad)
    if not n_beams:
        ax.text(0.5, 0.5, "the scans have no beams", transform=ax.transAxes, ha="center",
                va="center", fontsize=LABEL_FONT, color="gray")
        return
    bearing = np.degrees(_wrap(np.asarray(first.angles_rad, dtype=float) + first.mount_yaw_rad))
    order = np.argsort(bearing, kind="stable")
    keep = np.arange(len(scans))
    if len(keep) > _MAX_IMAGE_SCANS:
        keep = np.unique(np.linspace(0, len(scans) - 1, _MAX_IMAGE_SCANS).round().astype(int))
    image = np.full((n_beams, len(keep)), np.nan)
    for j, k in enumerate(keep):
        r = np.asarray(scans[k].ranges_m, dtype=float)
        if len(r) == n_beams:
            image[:, j] = np.where(np.isfinite(r), r, np.nan)[order]
    times = np.array([float(scans[k].t_s) for k in keep])
    dt = float(np.median(np.diff(times))) if len(times) > 1 else 0.1
    b = bearing[order]
    db = float(np.median(np.diff(b))) if len(b) > 1 else 1.0
    finite = image[np.isfinite(image)]
    vmax = first.range_max_m if math.isfinite(first.range_max_m) else (
        float(finite.max()) if len(finite) else 1.0)
    cmap = _colormap()
    im = ax.imshow(
        np.ma.masked_invalid(image),
        cmap=cmap,
        vmin=0.0,
        vmax=vmax,
        origin="lower",
        aspect="auto",
        interpolation="nearest",
        extent=(times[0] - dt / 2, times[-1] + dt / 2, b[0] - db / 2, b[-1] + db / 2),
    )
    for colour, (k, _) in zip(SCAN_COLOURS, pick_scans(record), strict=False):
        ax.axvline(float(scans[k].t_s), color=colour, lw=1.6, alpha=0.95)
    # the colour bar to the right, inside the panel's cell: the axes gives up that width
    fig = ax.get_figure()
    box = ax.get_position()
    ax.set_position((box.x0, box.y0, box.width - _BAR_CELL, box.height))
    cax = fig.add_axes((box.x1 - _BAR_CELL + 0.006, box.y0, 0.007, box.height))  # type: ignore[union-attr]
    bar = fig.colorbar(im, cax=cax)  # type: ignore[union-attr]
    bar.set_label("range (m); white: no return", fontsize=LABEL_FONT, labelpad=2)
    bar.ax.tick_params(labelsize=TICK_FONT)
    if first.full_turn or n_beams < 2:
        ax.set_yticks([-180, -90, 0, 90, 180])
        view = ""
    else:  # the field of view: its ends and the multiples of 45 degrees within it
        ends = [float(b[0]), float(b[-1])]
        inner = [t for t in range(-180, 181, 45) if ends[0] + 10.0 < t < ends[1] - 10.0]
        ax.set_yticks([ends[0], *inner, ends[1]], [f"{ends[0]:.0f}", *map(str, inner),
                                                   f"{ends[1]:.0f}"])
        view = f" over {math.degrees(first.fov_rad):.0f} deg"
    ax.set_title(f"lidar ranges over time: {len(scans)} scans of {n_beams} beams{view} "
                 "(the left-hand panel's scans marked)", fontsize=TITLE_FONT, pad=3, y=1.0)
    ax.set_ylabel("beam bearing (deg): 0 ahead, 90 left", fontsize=LABEL_FONT, labelpad=2)
    ax.set_xlabel("time (s)", fontsize=LABEL_FONT, labelpad=1)
    ax.tick_params(labelsize=TICK_FONT)


def _colormap():
    from matplotlib import colormaps

    return colormaps["viridis"].with_extremes(bad="white")


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi

