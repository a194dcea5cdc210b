"""The studio's Bokeh figures: the map with its fan, a run's time series, the sweep's heat map.

Each figure's data sources are named (``fan``, ``fan_ends``, ``ghost``, ``heat``), so a page
updates them by streaming and a browser test reads them back. Colours per outcome are
:data:`OUTCOME_COLOURS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from bokeh.models import ColumnDataSource, HoverTool, LinearColorMapper, Range1d
from bokeh.plotting import figure

from apf_mj.experiments.scenario import Scenario
from apf_mj.sim.names import POINT_OBSTACLE_RADIUS_M
from apf_mj.studio.fan import FanRun

__all__ = ["OUTCOME_COLOURS", "empty_fan", "error_html", "fan_columns", "ghost_columns",
           "heat_figure", "map_figure", "series_figures"]

#: A run's colour by its outcome.
OUTCOME_COLOURS: Mapping[str, str] = {
    "success": "#2ca02c", "collision": "#d62728", "timeout": "#ff7f0e", "other": "#9467bd",
}
_GHOST = "#b0b0b0"
_OBSTACLE = "#5a5a5a"
_INFLUENCE = "#ff8c1a"
_GOAL = "#1a9e3c"


def error_html(text: str) -> str:
    """A message the page shows in red (class ``apf-error``)."""
    import html

    return f'<span class="apf-error" style="color:#c0392b">{html.escape(text)}</span>'


def empty_fan() -> dict[str, list]:
    """The columns of a fan source, empty."""
    return {"xs": [], "ys": [], "ex": [], "ey": [], "colour": [], "seed": [], "outcome": [],
            "text": []}


def ghost_columns(fan: Mapping[str, Sequence[Any]], every: int = 3) -> dict[str, list]:
    """A fan source's lines as the grey ghost draws them: true paths only, every ``every``-th
    point (the last kept), so that handing them back to the page costs little."""
    out = empty_fan()
    for xs, ys in zip(fan.get("xs", []), fan.get("ys", []), strict=True):
        keep = list(range(0, len(xs), every))
        if xs and keep[-1] != len(xs) - 1:
            keep.append(len(xs) - 1)
        out["xs"].append([xs[i] for i in keep])
        out["ys"].append([ys[i] for i in keep])
        for column in ("ex", "ey", "colour", "seed", "outcome", "text"):
            out[column].append([] if column in ("ex", "ey") else "")
    return out


def fan_columns(runs: Sequence[FanRun]) -> dict[str, list]:
    """The columns of a fan source for ``runs`` (one line each)."""
    out = empty_fan()
    for run in runs:
        p = run.paths
        out["xs"].append(list(p.get("x", [])))
        out["ys"].append(list(p.get("y", [])))
        out["ex"].append(list(p.get("est_x", [])))
        out["ey"].append(list(p.get("est_y", [])))
        out["colour"].append(OUTCOME_COLOURS[run.outcome])
        out["seed"].append(run.seed)
        out["outcome"].append(run.outcome)
        out["text"].append(run.failure_text or "reached")
    return out


def _extent(scenario: Scenario, margin_m: float) -> tuple[float, float, float, float]:
    xs = [scenario.start.x_m, scenario.goal.x_m, *(w.x_m for w in scenario.waypoints)]
    ys = [scenario.start.y_m, scenario.goal.y_m, *(w.y_m for w in scenario.waypoints)]
    for o in scenario.obstacles:
        for x, y in o.footprint.outline(margin_m):
            xs.append(x)
            ys.append(y)
    pad = max(0.3, 0.08 * max(max(xs) - min(xs), max(ys) - min(ys)))
    return min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad


def map_figure(scenario: Scenario, influence_m: float, *, name: str = "fan",
               source: ColumnDataSource | None = None, title: str = "",
               height: int = 520) -> tuple[Any, dict[str, ColumnDataSource]]:
    """The map (obstacles, their influence, the goal and its tolerance, the start, the route)
    with a fan drawn from ``source`` (a new one named ``name`` if None); returns the figure and
    its sources ``fan``, ``ends`` and ``ghost`` (the previous setting's fan, grey, while the
    new one comes in)."""
    x0, x1, y0, y1 = _extent(scenario, influence_m)
    fig = figure(title=title or None, match_aspect=True, height=height,
                 sizing_mode="stretch_width", x_range=Range1d(x0, x1), y_range=Range1d(y0, y1),
                 tools="pan,wheel_zoom,box_zoom,reset,tap,save", active_scroll="wheel_zoom",
                 x_axis_label="x (m)", y_axis_label="y (m)", name=f"{name}_figure")
    influence = {"xs": [], "ys": []}
    bodies = {"xs": [], "ys": []}
    for o in scenario.obstacles:
        fp = o.footprint
        if influence_m > 0:
            pts = fp.outline(influence_m)
            influence["xs"].append([p[0] for p in pts])
            influence["ys"].append([p[1] for p in pts])
        grow = POINT_OBSTACLE_RADIUS_M if fp.kind == "circle" and fp.half_x_m == 0 else 0.0
        pts = fp.outline(grow)
        bodies["xs"].append([p[0] for p in pts])
        bodies["ys"].append([p[1] for p in pts])
    fig.patches("xs", "ys", source=ColumnDataSource(influence), fill_color=_INFLUENCE,
                fill_alpha=0.12, line_color=_INFLUENCE, line_alpha=0.6, line_dash="dashed",
                legend_label="influence")
    fig.patches("xs", "ys", source=ColumnDataSource(bodies), fill_color=_OBSTACLE,
                line_color=_OBSTACLE, legend_label="obstacle")
    if scenario.waypoints:
        fig.line([scenario.start.x_m, *(w.x_m for w in scenario.waypoints)],
                 [scenario.start.y_m, *(w.y_m for w in scenario.waypoints)],
                 line_color="#8a4fd8", line_dash="dotted", legend_label="route")
    tol = scenario.goal.tolerance_m or 0.0
    fig.circle([scenario.goal.x_m], [scenario.goal.y_m], radius=max(tol, 0.01),
               fill_color=_GOAL, fill_alpha=0.2, line_color=_GOAL, legend_label="goal")
    fig.scatter([scenario.start.x_m], [scenario.start.y_m], marker="triangle", size=12,
                angle=scenario.start.heading_rad - math.pi / 2, color="black",
                legend_label="start")
    ghost = ColumnDataSource(empty_fan(), name=f"{name}_ghost")
    fig.multi_line("xs", "ys", source=ghost, line_color=_GHOST, line_alpha=0.5, line_width=1.5)
    fan = source if source is not None else ColumnDataSource(empty_fan(), name=name)
    odometry = fig.multi_line("ex", "ey", source=fan, line_color="colour", line_alpha=0.6,
                              line_dash="dashed", line_width=1.2, legend_label="odometry")
    odometry.visible = False
    lines = fig.multi_line("xs", "ys", source=fan, line_color="colour", line_width=2.2,
                           line_alpha=0.85, hover_line_width=4, selection_line_width=4,
                           nonselection_line_alpha=0.35, legend_label="true path")
    ends = ColumnDataSource({"x": [], "y": [], "colour": []}, name=f"{name}_ends")
    fig.scatter("x", "y", source=ends, color="colour", size=7)
    fig.add_tools(HoverTool(renderers=[lines], tooltips=[("seed", "@seed"), ("run", "@text")]))
    fig.legend.location = "top_left"
    fig.legend.click_policy = "hide"
    fig.legend.background_fill_alpha = 0.6
    return fig, {"fan": fan, "ends": ends, "ghost": ghost, "lines": lines,
                 "odometry": odometry}


def series_figures(series: Mapping[str, Any], height: int = 170) -> list[Any]:
    """A run's time series: commanded v and omega, wheel speeds, clearance and the mode."""
    t = series["t_s"]
    panels = []
    spec = (
        ("command", (("v_cmd_mps", "v (m/s)", "#1f77b4"),
                     ("omega_cmd_radps", "omega (rad/s)", "#d62728"))),
        ("wheels (rpm)", (("left_rpm", "left", "#2ca02c"), ("right_rpm", "right", "#9467bd"),
                          ("left_cmd_rpm", "left cmd", "#98df8a"),
                          ("right_cmd_rpm", "right cmd", "#c5b0d5"))),
        ("clearance and goal (m)", (("clearance_m", "clearance", "#ff7f0e"),
                                    ("goal_distance_m", "goal distance", "#1a9e3c"))),
    )
    x_range = None
    for title, lines in spec:
        fig = figure(title=title, height=height, sizing_mode="stretch_width",
                     tools="pan,xwheel_zoom,box_zoom,reset", x_axis_label="t (s)")
        if x_range is None:
            x_range = fig.x_range
        else:
            fig.x_range = x_range
        for column, label, colour in lines:
            fig.line(t, [math.nan if v is None else v for v in series[column]],
                     legend_label=label, line_color=colour, line_width=1.6)
        fig.legend.location = "top_right"
        fig.legend.click_policy = "hide"
        panels.append(fig)
    modes = series.get("modes") or []
    codes = [(-1 if v is None else int(v)) for v in series["mode"]]
    fig = figure(title="mode", height=max(110, 30 + 22 * len(set(codes))),
                 sizing_mode="stretch_width", tools="", x_range=x_range,
                 y_range=[modes[c] if 0 <= c < len(modes) else "?" for c in sorted(set(codes))],
                 x_axis_label="t (s)")
    fig.scatter(t, [modes[c] if 0 <= c < len(modes) else "?" for c in codes], size=3,
                color="#444444")
    panels.append(fig)
    return panels


def heat_figure(x_labels: Sequence[str], y_labels: Sequence[str], x_key: str, y_key: str,
                metric: str, low: float, high: float) -> tuple[Any, ColumnDataSource,
                                                                LinearColorMapper]:
    """An empty heat map over the grid's values (``y_key`` ``""``: one row), its source
    (``heat``: x, y, value, text, runs) and its colour mapper."""
    mapper = LinearColorMapper(palette="Viridis256", low=low, high=high, nan_color="#eeeeee")
    fig = figure(x_range=list(x_labels), y_range=list(y_labels) or [""], height=360,
                 sizing_mode="stretch_width", tools="tap,hover,save",
                 tooltips=[(x_key, "@x"), (y_key or "", "@y"), (metric, "@text"),
                           ("runs", "@runs")],
                 x_axis_label=x_key, y_axis_label=y_key or None, name="heat_figure")
    source = ColumnDataSource({"x": [], "y": [], "value": [], "text": [], "runs": [],
                               "cell": []}, name="heat")
    fig.rect("x", "y", 1, 1, source=source, fill_color={"field": "value", "transform": mapper},
             line_color="white", nonselection_fill_alpha=0.6)
    fig.text("x", "y", text="text", source=source, text_align="center",
             text_baseline="middle", text_color="white", text_font_size="11pt")
    fig.grid.visible = False
    return fig, source, mapper
