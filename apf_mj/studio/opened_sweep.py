"""A sweep's folder opened in the studio (``apf-mj studio --open DIR``): :class:`OpenedSweep`.

The tab shows what ``apf-mj sweep`` printed (the per-cell table,
:func:`~apf_mj.experiments.sweep.table.format_table`), a heat map of success or clearance p5
over a grid of one or two keys (the Sweep tab's, :func:`~apf_mj.studio.sweep_view.
heat_columns`), a cell's fan when its square (or its entry in the list) is picked, and the
failed runs, each opening its run's page (:class:`~apf_mj.studio.run_view.RunView`). The
session's base scenario, when no scenario is given, is the sweep's own (``sweep.json``).
"""

from __future__ import annotations

import html
import itertools
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import panel as pn

from apf_mj.errors import ApfError
from apf_mj.experiments.scenario import Scenario, scenario_from_dict
from apf_mj.experiments.sweep.grid import canonical
from apf_mj.experiments.sweep.store import DEFINITION_FILE, sweep_key
from apf_mj.experiments.sweep.table import TABLE_FOOTER, cell_stats, format_table, value_text
from apf_mj.outputs.record import influence_distance_m
from apf_mj.studio.fan import FanRun, fan_stats, stats_text
from apf_mj.studio.figures import empty_fan, error_html, fan_columns, heat_figure, map_figure
from apf_mj.studio.opened_files import folder_error, read_definition, read_results
from apf_mj.studio.run_view import RunView
from apf_mj.studio.session import FanJob, StudioSession
from apf_mj.studio.sweep_view import METRICS, heat_columns
from apf_mj.studio.tables import data_table
from apf_mj.studio.tune_view import MAX_SEEDS

__all__ = ["HEAT_METRICS", "OpenedSweep", "OpenedSweepView", "cell_text"]

#: The opened sweep's heat map figures (of :data:`~apf_mj.studio.sweep_view.METRICS`).
HEAT_METRICS: tuple[str, ...] = ("success", "clearance")

Later = Callable[[Callable[[], None]], None]

#: The cell list's first entry, which runs nothing.
_PICK = "(pick a cell, or click its square, to run its fan)"


def cell_text(cell: Mapping[str, Any]) -> str:
    """A cell as ``key=value key=value`` (``(the scenario)`` for a sweep of seeds only)."""
    return " ".join(f"{k}={value_text(v)}" for k, v in cell.items()) or "(the scenario)"


def _failure(row: Mapping[str, Any]) -> str:
    return FanRun.from_row(int(row["seed"]), row).failure_text


class OpenedSweep:
    """A sweep's folder: ``spec`` (``sweep.json``), its ``cells`` in grid order (last key
    fastest, as the sweep made them) and its whole ``rows`` (each with its ``cell_index``),
    sorted by cell and seed; ``note`` says how many lines of ``results.jsonl`` were left
    out."""

    def __init__(self, folder: Path, spec: Mapping[str, Any], rows: Sequence[Mapping[str, Any]],
                 note: str = "") -> None:
        self.folder = folder
        self.spec = dict(spec)
        self.grid: dict[str, list[Any]] = {k: list(v) for k, v in spec["grid"].items()}
        self.seeds: list[int] = list(spec["seeds"])
        self.cells = [dict(zip(self.grid, combo, strict=True))
                      for combo in itertools.product(*self.grid.values())]
        index = {canonical(c): i for i, c in enumerate(self.cells)}
        kept = [{**r, "cell_index": index[canonical(r["cell"])]} for r in rows
                if canonical(r["cell"]) in index]
        self.rows = sorted(kept, key=lambda r: (r["cell_index"], r["seed"]))
        self.note = note
        self.title = f"Sweep {folder.name}"

    @classmethod
    def read(cls, folder: Path) -> OpenedSweep:
        """The sweep in ``folder`` (a :func:`~apf_mj.studio.opened_files.folder_error` if its
        ``sweep.json`` lacks its scenario, grid or seeds)."""
        spec = read_definition(folder, DEFINITION_FILE)
        grid, seeds = spec.get("grid"), spec.get("seeds")
        if not (isinstance(spec.get("scenario"), dict) and isinstance(grid, dict)
                and all(isinstance(v, list) for v in grid.values()) and isinstance(seeds, list)
                and all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)):
            raise folder_error(folder, f"a {DEFINITION_FILE} without its scenario table, grid "
                               "of lists and list of seeds")
        rows, note = read_results(folder, sweep_key)
        return cls(folder, spec, rows, note)

    def scenario(self, overrides: Sequence[str] = (), controller: str | None = None
                 ) -> Scenario:
        """The sweep's base scenario (``sweep.json``) with ``overrides``, and ``controller``
        in place of its own where given. Its file's folder (``scenario_path``) is where a
        robot file named relative to it is found; a controller given to the sweep as an import
        path is loaded as the sweep loaded it."""
        from apf_mj.control.registry import is_import_path

        data = self.spec["scenario"]
        source = str(self.spec.get("scenario_path") or self.folder / DEFINITION_FILE)
        table = data.get("controller")
        kind = table.get("kind") if isinstance(table, dict) else None
        recorded = self.spec.get("controller")
        allow = isinstance(kind, str) and is_import_path(kind) and kind == recorded
        return scenario_from_dict(data, source, allow_import=allow, overrides=list(overrides),
                                  controller=controller)

    def failed(self) -> list[Mapping[str, Any]]:
        """The rows that did not pass (a failure or an error), in cell and seed order."""
        return [r for r in self.rows
                if r.get("error") is not None or not (r.get("summary") or {}).get("passed")]

    def panel(self, session: StudioSession, owner: str, later: Later) -> Any:
        """The tab for one page (its view is the layout's ``view``)."""
        view = OpenedSweepView(self, session, owner, later)
        layout = view.panel()
        layout.view = view
        return layout


class OpenedSweepView:
    """One page's tab of an opened sweep; ``later(fn)`` runs ``fn`` on the page's loop."""

    def __init__(self, opened: OpenedSweep, session: StudioSession, owner: str,
                 later: Later) -> None:
        self.opened = opened
        self.session = session
        self.owner = owner
        self.later = later
        self.keys = list(opened.grid)
        self.heat: Any = None
        self.heat_source: Any = None
        self.mapper: Any = None
        self.metric = pn.widgets.Select(
            label="heat map", options={METRICS[m][0]: m for m in HEAT_METRICS}, value="success")
        self.metric.param.watch(lambda event: self.redraw(), "value")
        if 1 <= len(self.keys) <= 2:
            grid = opened.grid
            label, low, high = METRICS["success"]
            self.heat, self.heat_source, self.mapper = heat_figure(
                [value_text(v) for v in grid[self.keys[0]]],
                [value_text(v) for v in grid[self.keys[1]]] if len(self.keys) > 1 else [],
                self.keys[0], self.keys[1] if len(self.keys) > 1 else "", label,
                low or 0.0, high if high is not None else 1.0)
            self.heat_source.selected.on_change("indices", self._tapped)
            self.redraw()
        present = sorted({int(r["cell_index"]) for r in opened.rows})
        self.cell_pick = pn.widgets.Select(
            label="cell", options={_PICK: -1,
                                  **{cell_text(opened.cells[ci]): ci for ci in present}},
            sizing_mode="stretch_width")
        self.cell_pick.param.watch(lambda event: self.open_cell(event.new), "value")
        self.cell_stats = pn.pane.HTML("", css_classes=["apf-opened-cell"],
                                       sizing_mode="stretch_width")
        influence = influence_distance_m(session.base.controller.params, session.robot)
        self.fan_figure, self.fan_sources = map_figure(session.base, influence,
                                                       name="opened_fan", height=380)
        self.cell_job: FanJob | None = None
        self.cell: dict[str, Any] = {}
        self.runs: list[FanRun] = []
        self.failures = opened.failed()
        self.failure_table = data_table(
            [("cell", "cell", "text"), ("seed", "seed", "int"), ("outcome", "outcome", "text"),
             ("failure", "failure", "text")],
            {"cell": [cell_text(r["cell"]) for r in self.failures],
             "seed": [int(r["seed"]) for r in self.failures],
             "outcome": [FanRun.from_row(int(r["seed"]), r).outcome for r in self.failures],
             "failure": [_failure(r) for r in self.failures]},
            name="opened_failures")
        self.failure_table.param.watch(self._picked, "selection")
        self.run_view = RunView(session, owner, later)

    def panel(self) -> Any:
        """The tab's layout."""
        o = self.opened
        spec = o.spec
        head = (f"<h3 style='margin:4px 0'>Sweep <code>{html.escape(str(o.folder))}</code></h3>"
                f"<span class='apf-what'>scenario <b>{html.escape(str(spec.get('scenario_path')))}"
                f"</b> · {len(o.cells)} cells × {len(o.seeds)} seeds · {len(o.rows)} runs in "
                f"results.jsonl · {len(self.failures)} failed</span>")
        if o.note:
            head += f"<br><span class='apf-note'>{html.escape(o.note)}</span>"
        table = format_table(cell_stats(o.rows)) if o.rows else "(no runs yet)"
        parts: list[Any] = [
            pn.pane.HTML(head, sizing_mode="stretch_width"),
            pn.pane.HTML(f"<pre class='apf-opened-table'>{html.escape(table)}</pre>"
                         f"<small>{html.escape(TABLE_FOOTER)}</small>",
                         sizing_mode="stretch_width"),
        ]
        if self.heat is not None:
            parts += [self.metric, pn.pane.Bokeh(self.heat, sizing_mode="stretch_width")]
        parts += [self.cell_pick, self.cell_stats,
                  pn.pane.Bokeh(self.fan_figure, sizing_mode="stretch_width"),
                  pn.pane.HTML(f"<b>failed runs ({len(self.failures)})</b>: pick one to open "
                               "its run", sizing_mode="stretch_width"),
                  self.failure_table,
                  self.run_view.panel()]
        return pn.Column(*parts, sizing_mode="stretch_width")

    # --- the heat map -----------------------------------------------------------------------

    def redraw(self) -> None:
        """Fill the heat map with the figure chosen (on the page's loop)."""
        if self.heat_source is None:
            return
        metric = self.metric.value
        label, low, high = METRICS[metric]
        data = heat_columns(self.opened.rows, self.keys, metric)
        values = [v for v in data["value"] if not np.isnan(v)]
        self.mapper.low = low if low is not None else 0.0
        self.mapper.high = high if high is not None else (max(values) if values else 1.0) or 1.0
        self.heat_source.data = data

    def _tapped(self, attr: str, old: Any, new: Any) -> None:
        if new:
            self.cell_pick.value = self.heat_source.data["cell"][new[0]]

    # --- a cell's fan -----------------------------------------------------------------------

    def open_cell(self, ci: int | None) -> FanJob | None:
        """Run cell ``ci``'s fan over the sweep's seeds (at most
        :data:`~apf_mj.studio.tune_view.MAX_SEEDS`), drawn as its runs finish; the job, or
        None where the cell's setting is refused (its message shown)."""
        if ci is None or ci < 0:
            return None
        cell = self.opened.cells[int(ci)]
        seeds = self.opened.seeds[:MAX_SEEDS]
        self.fan_sources["fan"].data = empty_fan()
        self.runs = []
        try:
            job = self.session.fan(
                dict(cell), seeds, f"{self.owner}/cell",
                on_run=lambda run: self.later(lambda: self._add(job, run)),
                on_done=lambda done: self.later(lambda: self._add(job, None)))
        except ApfError as err:
            self.cell_stats.object = error_html(str(err))
            return None
        self.cell_job, self.cell = job, cell
        self.cell_stats.object = f"<b>{html.escape(cell_text(cell))}</b>: running…"
        return job

    def _add(self, job: FanJob, run: FanRun | None) -> None:
        if job is not self.cell_job:
            return
        if run is not None:
            self.runs.append(run)
            self.fan_sources["fan"].stream(fan_columns([run]))
        text = stats_text(fan_stats(self.runs), len(job.seeds))
        self.cell_stats.object = (f"<b>{html.escape(cell_text(self.cell))}</b>: "
                                  f"{html.escape(text)}")

    # --- a failed run -----------------------------------------------------------------------

    def _picked(self, event: Any) -> None:
        if event.new:
            self.open_failure(event.new[0])

    def open_failure(self, index: int) -> None:
        """Open the run of the failed row ``index`` (of :meth:`OpenedSweep.failed`)."""
        row = self.failures[int(index)]
        self.run_view.open(dict(row["cell"]), int(row["seed"]))
