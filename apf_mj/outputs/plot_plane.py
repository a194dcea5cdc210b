"""The trajectory panel of the plot writer (paper B's (a)) and the style it shares with the
other panels (:mod:`apf_mj.outputs.plots`).

The plane shows the true path and the odometry estimate, the modes a controller marks, the
obstacles (posts as discs, boxes and walls as turned rectangles) with the outline within which
each repels (a circle of the influence radius; a box's rectangle grown by the influence
distance, its corners rounded), moving obstacles at a few times, the waypoints, the goal with
its tolerance, the start with its heading and the controller's events on the path.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PatchCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon

from apf_mj.outputs.record import RunRecord
from apf_mj.sim.scene import OBSTACLE_BOX

__all__ = [
    "draw_trajectory", "draw_obstacles", "set_plane_limits", "legend", "marked_modes", "C_TRUE",
    "C_EST", "C_ESCAPE", "C_SAFE", "C_GOAL", "TICK_FONT", "LABEL_FONT", "LEGEND_FONT", "TITLE_FONT"
]

_MOVING_SNAPSHOTS = 5
"""Times at which a moving obstacle is drawn."""
_MAX_EVENT_LABELS = 12
"""Most event times written next to the path (markers are drawn for all)."""
_ARC_SEGMENTS = 8
"""Segments per quarter round a box's influence outline's corners."""

C_TRUE = "tab:blue"
C_EST = "tab:orange"
C_ESCAPE = "tab:red"
#: Colours of a controller's own modes in the figure, in order of their codes.
_MODE_COLOURS = ("tab:purple", "tab:olive", "tab:cyan", "tab:pink")
#: Modes the figure leaves unmarked.
_PLAIN_MODES = ("drive", "arrived", "open_loop")
_C_OBSTACLE = "dimgray"
C_SAFE = "tab:red"
C_GOAL = "goldenrod"
_C_START = "tab:green"

TICK_FONT = 8
LABEL_FONT = 9
LEGEND_FONT = 7.5
TITLE_FONT = 10

# (event text, marker, colour, size) for the events the controller and the loop report
_EVENT_STYLES: tuple[tuple[str, str, str, float], ...] = (
    ("stall detected", "o", "tab:red", 11.0),
    ("escape engaged", "x", "tab:red", 7.0),
    ("escape ended", "D", "tab:cyan", 6.0),
    ("goal reached", "P", "black", 9.0),
    ("collision", "X", "black", 9.0),
)
_EVENT_DEFAULT_STYLE = ("d", "gray", 7.0)


def draw_trajectory(ax: Axes, record: RunRecord, idx: np.ndarray) -> None:
    """Paper B (a): paths, obstacles with their influence circles (a box's: its outline grown
    by the influence distance), start, goal, events; ``idx`` are the rows drawn."""
    tr = record.trace
    n = len(tr)
    x, y = tr["x_m"], tr["y_m"]
    xs: list[np.ndarray] = [x, tr["est_x_m"]]
    ys: list[np.ndarray] = [y, tr["est_y_m"]]

    ax.plot(x[idx], y[idx], color=C_TRUE, lw=1.6, label="true path", zorder=4)
    ax.plot(
        tr["est_x_m"][idx],
        tr["est_y_m"][idx],
        color=C_EST,
        lw=1.4,
        ls="--",
        label="odometry estimate",
        zorder=4,
    )
    for code, name, colour in marked_modes(tr):
        on = tr["mode"][idx] == code
        ax.plot(
            np.where(on, x[idx], np.nan),
            np.where(on, y[idx], np.nan),
            color=colour,
            lw=5.0,
            alpha=0.35,
            solid_capstyle="butt",
            label=f"{name} mode",
            zorder=3,
        )

    # obstacles: the post or the box, and the outline within which it repels
    discs: list[Patch] = []
    rings: list[Patch] = []
    _draw_obstacles(ax, record, idx, xs, ys, discs, rings)

    # waypoints, goal with tolerance, start with heading
    if record.waypoints_xy is not None and len(record.waypoints_xy):
        wp = np.asarray(record.waypoints_xy, dtype=float)
        ax.plot(wp[:, 0], wp[:, 1], "s:", color="gray", ms=4, lw=0.8, label="waypoints")
        for k, (wx, wy) in enumerate(wp):
            ax.annotate(
                str(k + 1),
                (wx, wy),
                xytext=(3, -9),
                textcoords="offset points",
                fontsize=7,
                color="gray",
            )
        xs.append(wp[:, 0])
        ys.append(wp[:, 1])
    if record.goal_xy is not None:
        gx, gy = record.goal_xy
        ax.plot(
            [gx], [gy], "*", color=C_GOAL, mec="black", mew=0.6, ms=15, label="goal", zorder=11
        )
        tol = record.goal_tolerance_m or 0.0
        if tol > 0:
            rings.append(Circle((gx, gy), tol, fill=False, color=C_GOAL, lw=1.3))
            ax.add_line(Line2D([], [], color=C_GOAL, lw=1.3, label=f"goal tolerance ({tol:g} m)"))
        xs.append(np.array([gx - tol, gx + tol]))
        ys.append(np.array([gy - tol, gy + tol]))
    if n:
        ax.plot(
            [x[0]], [y[0]], "o", color=_C_START, mec="black", mew=0.6, ms=9, label="start", zorder=7
        )
        ax.plot(
            [x[-1]],
            [y[-1]],
            "s",
            color=C_TRUE,
            mec="black",
            mew=0.6,
            ms=6,
            label="end (true)",
            zorder=7,
        )
        ax.plot(
            [tr["est_x_m"][-1]],
            [tr["est_y_m"][-1]],
            "s",
            color=C_EST,
            mec="black",
            mew=0.6,
            ms=6,
            label="end (estimate)",
            zorder=7,
        )

    if rings:
        ax.add_collection(PatchCollection(rings, match_original=True, zorder=2), autolim=False)
    if discs:
        ax.add_collection(PatchCollection(discs, match_original=True, zorder=5), autolim=False)
    _draw_events(ax, record)
    set_plane_limits(ax, xs, ys)
    ax.set_aspect("equal", adjustable="box")
    ax.set_title("(a) trajectory in the plane", fontsize=TITLE_FONT + 1, pad=3, y=1.0)
    ax.set_xlabel("x (m)", fontsize=LABEL_FONT)
    ax.set_ylabel("y (m)", fontsize=LABEL_FONT)
    ax.tick_params(labelsize=TICK_FONT)
    ax.grid(True, lw=0.4, alpha=0.5)
    legend(ax, loc="upper left", ncol=2)
    if n:
        # start heading as an arrow, scaled to the plot
        span = max(float(np.ptp(x)), float(np.ptp(y)), 0.1)
        th = float(tr["heading_rad"][0])
        ax.annotate(
            "",
            xy=(x[0] + 0.06 * span * math.cos(th), y[0] + 0.06 * span * math.sin(th)),
            xytext=(x[0], y[0]),
            arrowprops={"arrowstyle": "->", "color": _C_START, "lw": 1.5},
            zorder=8,
        )


def draw_obstacles(ax: Axes, record: RunRecord, idx: np.ndarray, *, fill: str, edge: str,
                   rows: np.ndarray | None = None) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The obstacles alone as the trajectory panel draws them, in ``fill`` with an ``edge``
    outline and without their influence outlines, as one collection, moving ones at the trace
    ``rows`` (default: a few evenly spaced; the robot is not drawn with them); returns the x and
    y extents of the obstacles drawn (for :func:`set_plane_limits`)."""
    discs: list[Patch] = []
    _draw_obstacles(ax, record, idx, [], [], discs, [], rows=rows, robot=False)
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    for patch in discs:
        patch.set_facecolor(fill)
        patch.set_edgecolor(edge)
        patch.set_linewidth(0.9)
        corners = patch.get_patch_transform().transform(patch.get_path().vertices)
        xs.append(corners[:, 0])
        ys.append(corners[:, 1])
    if discs:
        ax.add_collection(PatchCollection(discs, match_original=True, zorder=5), autolim=False)
    return xs, ys


def _draw_obstacles(ax: Axes, record: RunRecord, idx: np.ndarray, xs: list[np.ndarray],
                    ys: list[np.ndarray], discs: list[Patch], rings: list[Patch],
                    rows: np.ndarray | None = None, robot: bool = True) -> None:
    """The obstacles into ``discs`` and their influence outlines into ``rings`` (drawn later as
    two collections, much cheaper than a patch each); what they cover into ``xs``, ``ys``.
    Moving obstacles are drawn at the trace ``rows`` (default: a few evenly spaced), with the
    robot at the same instants if ``robot``."""
    tr = record.trace
    n = len(tr)
    world = record.world
    x, y = tr["x_m"], tr["y_m"]
    radius = np.asarray(world.obstacle_radius_m, dtype=float)
    influence = np.asarray(record.influence_radius_m, dtype=float)
    margin = record.influence_margin_m
    kinds = np.asarray(world.obstacle_kind)
    mocap = tr.mocap_pos
    moving = [i for i, m in enumerate(world.obstacle_mocap) if m >= 0 and mocap is not None and n]
    static = [i for i in range(len(world.obstacle_xy)) if i not in moving]
    posts = boxes = 0
    for i in static:
        if i < len(kinds) and kinds[i] == OBSTACLE_BOX:
            fp = world.obstacle_footprint(i)
            discs.append(Polygon(np.array(fp.outline()), closed=True, color=_C_OBSTACLE))
            if not boxes:
                ax.fill([], [], color=_C_OBSTACLE, label="box / wall")
            boxes += 1
            grown = np.array(fp.outline(float(margin[i]), _ARC_SEGMENTS))
            if margin[i] > 0:
                rings.append(Polygon(grown, closed=True, fill=False, color=C_SAFE, ls="--",
                                     lw=1.0, alpha=0.8))
            xs.append(grown[:, 0])
            ys.append(grown[:, 1])
            continue
        ox, oy = float(world.obstacle_xy[i, 0]), float(world.obstacle_xy[i, 1])
        discs.append(Circle((ox, oy), float(radius[i]), color=_C_OBSTACLE))
        ax.plot(
            [ox], [oy], "o", color=_C_OBSTACLE, ms=5, zorder=5,
            label="obstacle" if posts == 0 else None,
        )
        posts += 1
        infl = float(influence[i]) if i < len(influence) else 0.0
        if infl > 0:
            rings.append(
                Circle((ox, oy), infl, fill=False, color=C_SAFE, ls="--", lw=1.0, alpha=0.8)
            )
        reach = max(infl, float(radius[i]))
        xs.append(np.array([ox - reach, ox + reach]))
        ys.append(np.array([oy - reach, oy + reach]))
    if moving:
        xy_all = record.obstacle_xy
        snaps = np.unique(np.linspace(0, n - 1, _MOVING_SNAPSHOTS).round().astype(int)
                          if rows is None else np.asarray(rows, dtype=int))
        for k, i in enumerate(moving):
            track = xy_all[:, i, :]
            ax.plot(
                track[idx, 0],
                track[idx, 1],
                color=_C_OBSTACLE,
                lw=0.8,
                ls=":",
                label="moving obstacle track" if k == 0 else None,
                zorder=2,
            )
            infl = float(influence[i]) if i < len(influence) else 0.0
            for j, s in enumerate(snaps):
                alpha = 0.15 + 0.7 * (j + 1) / len(snaps)
                cx, cy = float(track[s, 0]), float(track[s, 1])
                discs.append(Circle((cx, cy), float(radius[i]), color=_C_OBSTACLE, alpha=alpha))
                if infl > 0:
                    rings.append(
                        Circle(
                            (cx, cy), infl, fill=False, color=C_SAFE, ls="--", lw=0.9, alpha=alpha
                        )
                    )
                ax.annotate(
                    f"{tr['t_s'][s]:.0f} s",
                    (cx, cy),
                    xytext=(3, 3),
                    textcoords="offset points",
                    fontsize=6.5,
                    alpha=min(1.0, alpha + 0.2),
                    color=_C_OBSTACLE,
                )
                if not robot:
                    continue
                # the robot at the same instant, so the encounter reads at a glance
                ax.plot(
                    [x[s]],
                    [y[s]],
                    "o",
                    color=C_TRUE,
                    mec="black",
                    mew=0.5,
                    ms=5,
                    alpha=alpha,
                    zorder=6,
                    label="robot at those times" if k == 0 and j == len(snaps) - 1 else None,
                )
            xs.append(np.concatenate([track[:, 0] - infl, track[:, 0] + infl]))
            ys.append(np.concatenate([track[:, 1] - infl, track[:, 1] + infl]))
    if len(world.obstacle_xy):
        ax.add_line(
            Line2D([], [], color=C_SAFE, ls="--", lw=1.0, label="safe distance (influence)")
        )


def _draw_events(ax: Axes, record: RunRecord) -> None:
    """Controller and loop events as markers on the true path, with their times."""
    tr = record.trace
    n = len(tr)
    if not n or not tr.events:
        return
    t = tr["t_s"]
    x, y = tr["x_m"], tr["y_m"]
    styles = {name: (m, c, s) for name, m, c, s in _EVENT_STYLES}
    seen: set[str] = set()
    label_times: list[int] = []
    for t_event, text in tr.events:
        i = int(np.clip(np.searchsorted(t, t_event - 1e-9), 0, n - 1))
        marker, colour, size = styles.get(text, _EVENT_DEFAULT_STYLE)
        filled = marker not in ("o",)
        ax.plot(
            [x[i]],
            [y[i]],
            marker,
            ms=size,
            mec=colour,
            mfc=colour if filled else "none",
            mew=1.4,
            ls="none",
            zorder=9,
            label=text if text not in seen else None,
        )
        seen.add(text)
        if i not in label_times:
            label_times.append(i)
    gx, gy = record.goal_xy if record.goal_xy is not None else (math.nan, math.nan)
    near = 2.0 * (record.goal_tolerance_m or 0.0)
    for k, i in enumerate(label_times[:_MAX_EVENT_LABELS]):
        if math.hypot(x[i] - gx, y[i] - gy) <= near:
            # beside the goal: write the time on the far side of the path from the goal star
            offset = (-30.0 if x[i] < gx else 8.0, -16.0 if y[i] < gy else 8.0)
        else:
            offset = (7.0, 7.0 if k % 2 == 0 else -14.0)
        ax.annotate(
            f"{t[i]:.1f} s",
            (x[i], y[i]),
            xytext=offset,
            textcoords="offset points",
            fontsize=7,
            color="tab:red",
            zorder=10,
            bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
        )


def set_plane_limits(ax: Axes, xs: Sequence[np.ndarray], ys: Sequence[np.ndarray]) -> None:
    """Limits that hold every drawn thing with a margin and have the axes box's aspect ratio,
    so an equal aspect fills the box (the shorter extent is centred and widened)."""
    xv = np.concatenate([np.ravel(a) for a in xs]) if xs else np.zeros(1)
    yv = np.concatenate([np.ravel(a) for a in ys]) if ys else np.zeros(1)
    xv, yv = xv[np.isfinite(xv)], yv[np.isfinite(yv)]
    if not len(xv) or not len(yv):
        xv, yv = np.zeros(1), np.zeros(1)
    x0, x1, y0, y1 = float(xv.min()), float(xv.max()), float(yv.min()), float(yv.max())
    pad = 0.06 * max(x1 - x0, y1 - y0, 0.2)
    x0, x1, y0, y1 = x0 - pad, x1 + pad, y0 - pad, y1 + pad
    box = ax.get_position()
    fig_w, fig_h = ax.get_figure().get_size_inches()  # type: ignore[union-attr]
    ratio = (box.height * fig_h) / (box.width * fig_w)
    if (y1 - y0) < ratio * (x1 - x0):
        grow = 0.5 * (ratio * (x1 - x0) - (y1 - y0))
        y0, y1 = y0 - grow, y1 + grow
    else:
        grow = 0.5 * ((y1 - y0) / ratio - (x1 - x0))
        x0, x1 = x0 - grow, x1 + grow
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def legend(ax: Axes, ncol: int = 1, loc: str = "best") -> None:
    """A compact legend of the labelled artists of ``ax``, if any."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(
            handles,
            labels,
            fontsize=LEGEND_FONT,
            loc=loc,
            ncol=ncol,
            framealpha=0.8,
            handlelength=1.8,
            borderpad=0.3,
            labelspacing=0.25,
            columnspacing=0.8,
        )


def marked_modes(trace) -> list[tuple[int, str, str]]:
    """``(code, name, colour)`` of the modes the figure marks: every mode in the trace but the
    ordinary ones (``drive``, ``arrived``, ``open_loop``): paper B's escape, a controller's own."""
    present = set(np.unique(trace["mode"]).astype(int).tolist()) if len(trace) else set()
    marked = []
    for code, name in enumerate(trace.modes):
        if code in present and name not in _PLAIN_MODES:
            colour = C_ESCAPE if name == "escape" else _MODE_COLOURS[len(marked) % 4]
            marked.append((code, name, colour))
    return marked
