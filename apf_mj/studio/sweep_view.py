"""The studio's Sweep tab: one or two keys over ranges, a heat map that fills as runs finish.

The grid runs around the Tune tab's current setting through :meth:`StudioSession.sweep
<apf_mj.studio.session.StudioSession.sweep>`, into a folder that ``apf-mj sweep`` would write
the same way (``results.jsonl``, ``sweep.json``, resumed alike). Each cell shows success,
clearance p5 or the BARN-style score; a click on a cell draws that cell's fan.
"""

from __future__ import annotations

import html
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import panel as pn

from apf_mj.errors import ApfError
from apf_mj.experiments.sweep.table import cell_stats, value_text
from apf_mj.studio.fan import FanRun, fan_stats, stats_text
from apf_mj.studio.figures import empty_fan, error_html, fan_columns, heat_figure, map_figure
from apf_mj.studio.inbox import Inbox
from apf_mj.studio.session import FanJob, StudioSession, SweepJob

__all__ = ["METRICS", "SweepView", "grid_values", "cell_metric", "heat_columns"]

#: The heat map's figures: label, and the colour scale's ends (None: the data's).
METRICS: Mapping[str, tuple[str, float | None, float | None]] = {
    "success": ("success rate", 0.0, 1.0),
    "clearance": ("clearance p5 (m)", 0.0, None),
    "score": ("BARN score", 0.0, 0.5),
}
_NONE = "(none)"


def grid_values(key: str, start: float, stop: float, count: int, integer: bool = False
                ) -> list[Any]:
    """``count`` evenly spaced values from ``start`` to ``stop`` (both included), exactly as
    ``apf-mj sweep`` makes them from ``key=start:stop:count`` (so that it resumes the sweep);
    whole and distinct for an integer key."""
    from apf_mj.experiments.sweep.grid import parse_grid_arg

    _, values = parse_grid_arg(f"{key}={start!r}:{stop!r}:{max(1, int(count))}")
    if integer:
        return sorted({int(round(v)) for v in values})
    return values


def cell_metric(metric: str, rows: Sequence[Mapping[str, Any]],
                optimal_time_s: float | None) -> float | None:
    """A cell's figure over its rows: success rate, clearance p5 (m) or mean BARN score."""
    from apf_mj.experiments.benchmark.score import barn_score

    if not rows:
        return None
    stats = cell_stats([{**r, "cell_index": 0} for r in rows])[0]
    if metric == "success":
        return stats["success_rate"]
    if metric == "clearance":
        return stats["clearance_p5_m"]
    if optimal_time_s is None:
        return None
    scores = [barn_score({"summary": r["summary"], "difficulty": {"optimal_time_s":
                                                                  optimal_time_s}})
              for r in rows]
    return float(np.mean(scores))


def heat_columns(rows: Sequence[Mapping[str, Any]], keys: Sequence[str], metric: str,
                 optimal_time_s: float | None = None) -> dict[str, list[Any]]:
    """The heat map's columns (:func:`~apf_mj.studio.figures.heat_figure`'s source: ``x``,
    ``y``, ``value``, ``text``, ``runs``, ``cell``) of sweep ``rows`` (each with its
    ``cell_index`` and ``cell``) over the grid's first one or two ``keys``, a cell per
    cell index that has rows; ``value`` NaN where the cell has no figure."""
    by_cell: dict[int, list[Mapping[str, Any]]] = {}
    for row in rows:
        by_cell.setdefault(int(row["cell_index"]), []).append(row)
    data: dict[str, list[Any]] = {"x": [], "y": [], "value": [], "text": [], "runs": [],
                                  "cell": []}
    for ci, group in sorted(by_cell.items()):
        cell = group[0]["cell"]
        value = cell_metric(metric, group, optimal_time_s)
        data["x"].append(value_text(cell[keys[0]]))
        data["y"].append(value_text(cell[keys[1]]) if len(keys) > 1 else "")
        data["value"].append(np.nan if value is None else value)
        data["text"].append("-" if value is None else f"{value:.2f}")
        data["runs"].append(len(group))
        data["cell"].append(ci)
    return data


class SweepView:
    """One page's Sweep tab; ``values()`` gives the Tune tab's current setting."""

    def __init__(self, session: StudioSession, owner: str,
                 later: Callable[[Callable[[], None]], None],
                 values: Callable[[], dict[str, Any]]) -> None:
        self.session = session
        self.owner = owner
        self.later = later
        self.values = values
        numeric = [k.key for k in session.keys if k.kind in ("float", "int")]
        first = numeric[0] if numeric else _NONE
        self.keys = [self._axis(first, "first key"), self._axis(_NONE, "second key")]
        self.seeds = pn.widgets.IntInput(label="seeds per cell", value=4, start=1, end=64,
                                         css_classes=["apf-sweep-seeds"])
        self.metric = pn.widgets.Select(label="heat map", options={v[0]: k for k, v in
                                                                  METRICS.items()},
                                        value="success")
        self.metric.param.watch(lambda event: self._redraw(), "value")
        self.run = pn.widgets.Button(label="Run sweep", color="primary")
        self.run.on_click(lambda event: self.start())
        self.message = pn.pane.HTML("", css_classes=["apf-sweep-message"],
                                    sizing_mode="stretch_width")
        self.status = pn.pane.HTML("", css_classes=["apf-sweep-status"],
                                   sizing_mode="stretch_width")
        self.heat = pn.Column(sizing_mode="stretch_width")
        self.cell_stats = pn.pane.HTML("", css_classes=["apf-cell-stats"])
        self.fan_figure, self.fan_sources = map_figure(session.base, 0.0, name="cell_fan",
                                                       height=380)
        self.job: SweepJob | None = None
        self.rows: list[dict[str, Any]] = []
        self.source: Any = None
        self.mapper: Any = None
        self.grid: dict[str, list[Any]] = {}
        self.cell_job: FanJob | None = None
        self.inbox: Inbox[tuple[SweepJob, dict[str, Any] | None]] = Inbox(later, self._arrived)
        self._optimal_time_s: float | None | bool = False

    def _axis(self, key: str, label: str) -> dict[str, Any]:
        numeric = [k.key for k in self.session.keys if k.kind in ("float", "int")]
        options = numeric if label == "first key" else [_NONE, *numeric]
        select = pn.widgets.Select(label=label, options=options, value=key, width=260)
        start = pn.widgets.FloatInput(label="from", width=110, css_classes=["apf-axis-from"])
        stop = pn.widgets.FloatInput(label="to", width=110, css_classes=["apf-axis-to"])
        count = pn.widgets.IntInput(label="values", value=3 if label == "first key" else 2,
                                    start=1, end=50, width=90, css_classes=["apf-axis-values"])
        axis = {"key": select, "start": start, "stop": stop, "count": count}
        select.param.watch(lambda event: self._default_range(axis), "value")
        self._default_range(axis)
        return axis

    def _default_range(self, axis: Mapping[str, Any]) -> None:
        key = axis["key"].value
        if key == _NONE:
            return
        lo, hi = self.session.key(key).soft_range()
        value = self.session.key(key).value
        value = (lo + hi) / 2 if value is None else value
        axis["start"].value = float(f"{max(lo, value * 0.5 if value > 0 else lo):.4g}")
        axis["stop"].value = float(f"{min(hi, value * 1.5 if value > 0 else hi):.4g}")

    def panel(self) -> Any:
        """The tab's layout."""
        rows = [pn.Row(a["key"], a["start"], a["stop"], a["count"], css_classes=[f"apf-axis-{i}"])
                for i, a in enumerate(self.keys)]
        controls = pn.Column(*rows, pn.Row(self.seeds, self.metric), self.run, self.message,
                             self.status, width=560)
        return pn.Column(controls, self.heat, self.cell_stats,
                         pn.pane.Bokeh(self.fan_figure, sizing_mode="stretch_width"),
                         sizing_mode="stretch_width", css_classes=["apf-sweep"])

    # --- the sweep --------------------------------------------------------------------------

    def _grid(self) -> dict[str, list[Any]]:
        grid: dict[str, list[Any]] = {}
        for axis in self.keys:
            key = axis["key"].value
            if key == _NONE or key in grid:
                continue
            integer = self.session.key(key).kind == "int"
            grid[key] = grid_values(key, axis["start"].value, axis["stop"].value,
                                    axis["count"].value, integer)
        return grid

    def start(self) -> None:
        """Start the sweep of the widgets' grid (on the page's loop)."""
        try:
            grid = self._grid()
            seeds = list(range(max(1, int(self.seeds.value or 1))))
            job = self.session.sweep(self.values(), grid, seeds, self.owner,
                                     on_row=lambda row: self.inbox.put((job, row)),
                                     on_done=lambda done: self.inbox.put((job, None), urgent=True))
        except (ApfError, TypeError, ValueError) as err:
            self.message.object = error_html(str(err))
            return
        self.message.object = ""
        if self.job is not None:  # the page's previous sweep gives way (resumable)
            self.job.cancelled = True
        self.job, self.grid, self.rows = job, grid, []
        self._total = len(seeds) * int(np.prod([len(v) for v in grid.values()]))
        keys = list(grid)
        label, low, high = METRICS[self.metric.value]
        fig, self.source, self.mapper = heat_figure(
            [value_text(v) for v in grid[keys[0]]],
            [value_text(v) for v in grid[keys[1]]] if len(keys) > 1 else [],
            keys[0], keys[1] if len(keys) > 1 else "", label, low or 0.0,
            high if high is not None else 1.0)
        self.source.selected.on_change("indices", self._tapped)
        self.heat.objects = [pn.pane.Bokeh(fig, sizing_mode="stretch_width")]
        self.status.object = (f"0/{self._total} runs · "
                              f"<code>{html.escape(str(job.folder))}</code>")

    def _arrived(self, items: list[tuple[SweepJob, dict[str, Any] | None]]) -> None:
        """Rows (and ends, ``None``) of sweeps, a batch at a time: this sweep's are drawn."""
        rows = [row for job, row in items if job is self.job and row is not None]
        with pn.io.hold():  # one message to the page for the whole batch
            if rows:
                self._add(self.job, rows)
            if any(job is self.job and row is None for job, row in items):
                self._done(self.job)

    def _add(self, job: SweepJob, rows: list[dict[str, Any]]) -> None:
        self.rows.extend(rows)
        self.status.object = (f"{len(self.rows)}/{self._total} runs · "
                              f"<code>{html.escape(str(job.folder))}</code>")
        self._redraw()

    def _done(self, job: SweepJob) -> None:
        if job.error:
            self.message.object = error_html(job.error)
        self.rows = list(job.rows) or self.rows
        self._redraw()
        self.status.object = (f"done: {len(self.rows)}/{self._total} runs · "
                              f"<code>{html.escape(str(job.folder))}</code> "
                              "(results.jsonl, sweep.json, sweep.png)")

    def _optimal_time(self) -> float | None:
        if self._optimal_time_s is False:
            from apf_mj.experiments.worlds.assess import difficulty

            try:
                self._optimal_time_s = float(difficulty(self.session.base)["optimal_time_s"])
            except Exception:  # no path, moving obstacles that no delay clears: no score
                self._optimal_time_s = None
        return self._optimal_time_s  # type: ignore[return-value]

    def _redraw(self) -> None:
        if self.source is None:
            return
        metric = self.metric.value
        label, low, high = METRICS[metric]
        optimal = self._optimal_time() if metric == "score" else None
        data = heat_columns(self.rows, list(self.grid), metric, optimal)
        values = [v for v in data["value"] if not np.isnan(v)]
        self.mapper.low = low if low is not None else 0.0
        self.mapper.high = high if high is not None else (max(values) if values else 1.0) or 1.0
        self.source.data = data

    # --- a cell's fan -----------------------------------------------------------------------

    def _tapped(self, attr: str, old: Any, new: Any) -> None:
        if not new or self.job is None:
            return
        ci = self.source.data["cell"][new[0]]
        cell = next(r["cell"] for r in self.rows if int(r["cell_index"]) == ci)
        values = {**self.job.values, **cell}  # the sweep's own setting, with the cell's values
        seeds = self.job.seeds
        self.fan_sources["fan"].data = empty_fan()
        runs: list[FanRun] = []

        def add(job: FanJob, run: FanRun) -> None:
            if job is self.cell_job:
                runs.append(run)
                self.fan_sources["fan"].stream(fan_columns([run]))
                self.cell_stats.object = (
                    f"<b>{html.escape(' '.join(f'{k}={value_text(v)}' for k, v in cell.items()))}"
                    f"</b>: {html.escape(stats_text(fan_stats(runs), len(seeds)))}")

        try:
            job = self.session.fan(values, seeds, f"{self.owner}/cell",
                                   on_run=lambda run: self.later(lambda: add(job, run)))
        except ApfError as err:
            self.message.object = error_html(str(err))
            return
        self.cell_job = job
