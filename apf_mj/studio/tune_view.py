"""The studio's Tune tab: a widget per key, the fan over the map, its figures, a run's page.

Every change re-runs the seeds (:meth:`StudioSession.fan
<apf_mj.studio.session.StudioSession.fan>`): the previous fan turns grey, the new runs stream
in coloured by outcome, and the line of figures follows them. A value the scenario refuses
shows its one-line message and runs nothing. Picking a run (a click on its line, or the run
list) opens its page: time series, ``plots.png`` and links to its files.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import Any

import panel as pn

from apf_mj.errors import ApfError, ScenarioError
from apf_mj.outputs.record import influence_distance_m
from apf_mj.studio.fan import FanRun, fan_stats, stats_text
from apf_mj.studio.figures import (
    OUTCOME_COLOURS,
    empty_fan,
    error_html,
    fan_columns,
    ghost_columns,
    map_figure,
)
from apf_mj.studio.inbox import Inbox
from apf_mj.studio.keys import StudioKey
from apf_mj.studio.run_view import RunView
from apf_mj.studio.session import FanJob, StudioSession

__all__ = ["MAX_SEEDS", "TuneView", "key_css", "key_widget"]

#: Most seeds of a fan in the page.
MAX_SEEDS = 64

#: The outcomes' colours, after the stats line.
_LEGEND = "<br>" + " ".join(f'<span style="color:{colour}">&#9632; {name}</span>'
                            for name, colour in OUTCOME_COLOURS.items())

#: The run list's first entry, which opens nothing.
_PICK = "(pick a run, or click its line)"


def key_css(key: str) -> str:
    """The CSS class of a key's widget: ``apf-key-controller-k_att``."""
    return "apf-key-" + key.replace(".", "-")


def key_widget(k: StudioKey) -> Any:
    """The widget of one key, labelled with it (``controller.k_att``) and its unit; its CSS
    classes are ``apf-key`` and :func:`key_css`."""
    css = ["apf-key", key_css(k.key)]
    if k.kind == "bool":
        return pn.widgets.Checkbox(label=k.label, value=bool(k.value), css_classes=css)
    if k.kind == "choice":
        return pn.widgets.Select(label=k.label, options=list(k.choices), value=k.value,
                                 css_classes=css)
    lo, hi = k.soft_range()
    value = lo if k.value is None else k.value
    if k.kind == "int":
        return pn.widgets.EditableIntSlider(label=k.label, start=int(lo), end=int(hi),
                                            value=int(value), step=1, css_classes=css)
    return pn.widgets.EditableFloatSlider(label=k.label, start=lo, end=hi, step=k.step(),
                                          value=float(value), css_classes=css)


class TuneView:
    """One page's Tune tab; ``later(fn)`` runs ``fn`` on the page's event loop."""

    def __init__(self, session: StudioSession, owner: str,
                 later: Callable[[Callable[[], None]], None]) -> None:
        self.session = session
        self.owner = owner
        self.later = later
        self.values: dict[str, Any] = {k.key: k.value for k in session.keys}
        self.job: FanJob | None = None
        self.batches = 0
        """Fans started by this page (the stats line's ``data-batch``)."""
        self.runs: list[FanRun] = []
        self.pinned: dict[str, Any] | None = None
        self.on_fan: list[Callable[[], None]] = []
        """Called (on the page's loop) whenever the fan or its figures change."""
        s = session.base
        self.influence_m = influence_distance_m(s.controller.params, session.robot)
        self.figure, self.sources = map_figure(s, self.influence_m, name="fan")
        self.widgets: dict[str, Any] = {}
        for k in session.keys:
            w = key_widget(k)
            w.param.watch(lambda event, key=k.key: self._changed(key, event.new), "value")
            if k.doc:
                w.description = k.doc + (" Unset in the scenario: shown as it resolves for "
                                         "the robot." if k.unset else "")
            self.widgets[k.key] = w
        self.seeds = pn.widgets.IntInput(label="seeds", value=session.seeds, start=1,
                                         end=MAX_SEEDS)
        self.seeds.param.watch(lambda event: self.rerun(), "value")
        self.odometry = pn.widgets.Checkbox(label="show odometry estimates", value=False)
        self.odometry.param.watch(self._toggle_odometry, "value")
        # fixed heights: a new text then redraws its pane, not the page's whole layout
        self.message = pn.pane.HTML("", css_classes=["apf-message"], name="message",
                                    sizing_mode="stretch_width", height=24)
        self.stats = pn.pane.HTML("", css_classes=["apf-stats"], name="stats",
                                  sizing_mode="stretch_width", height=44)
        self.pick = pn.widgets.Select(label="run", options={_PICK: -1},
                                      sizing_mode="stretch_width", css_classes=["apf-pick"])
        self.pick.param.watch(lambda event: self._open(event.new), "value")
        self.pin = pn.widgets.Button(label="Pin this setting for Compare", color="light")
        self.pin.on_click(lambda event: self._pin())
        self.run_view = RunView(session, owner, later)
        self.inbox: Inbox[tuple[FanJob, FanRun | None]] = Inbox(later, self._arrived)
        self.sources["fan"].selected.on_change("indices", self._tapped)

    # --- layout -----------------------------------------------------------------------------

    def panel(self) -> Any:
        """The tab's layout."""
        groups: dict[str, list[Any]] = {}
        for k in self.session.keys:
            groups.setdefault(k.key.split(".")[0], []).append(self.widgets[k.key])
        cards = [pn.Card(*ws, title=name, collapsed=name != "controller",
                         sizing_mode="stretch_width") for name, ws in groups.items()]
        side = pn.Column(self.seeds, self.odometry, *cards, self.pin, width=360,
                         scroll=True, height=900)
        main = pn.Column(self.stats, self.message,
                         pn.pane.Bokeh(self.figure, sizing_mode="stretch_width"), self.pick,
                         self.run_view.panel(), sizing_mode="stretch_width")
        return pn.Row(side, main, sizing_mode="stretch_width")

    # --- the fan ----------------------------------------------------------------------------

    def _changed(self, key: str, value: Any) -> None:
        self.values[key] = value
        self.rerun()

    def rerun(self) -> None:
        """Run the current setting over the seeds (on the page's loop)."""
        n = max(1, min(MAX_SEEDS, int(self.seeds.value or 1)))
        try:
            job = self.session.fan(self.values, range(n), self.owner,
                                   on_run=lambda run: self.inbox.put((job, run)),
                                   on_done=lambda done: self.inbox.put((job, None), urgent=True))
        except ScenarioError as err:
            self.message.object = error_html(str(err))
            return
        self.message.object = ""
        self.job = job
        fan = self.sources["fan"]
        self.sources["ghost"].data = ghost_columns(fan.data)
        fan.data = empty_fan()
        self.sources["ends"].data = {"x": [], "y": [], "colour": []}
        self.runs = []
        self.batches += 1
        self.stats.object = (f'<b class="apf-stats-line" data-batch="{self.batches}" '
                             f'data-done="0">running {n} seeds…</b>')
        self.pick.options = {_PICK: -1}

    def _arrived(self, items: list[tuple[FanJob, FanRun | None]]) -> None:
        """Runs (and ends, ``None``) of fans, a batch at a time: this fan's are drawn."""
        runs = [run for job, run in items if job is self.job and run is not None]
        with pn.io.hold():  # one message to the page for the whole batch
            if runs:
                self._add(runs)
            if any(job is self.job and run is None for job, run in items):
                self._done(self.job)

    def _add(self, runs: list[FanRun]) -> None:
        self.runs.extend(runs)
        self.sources["fan"].stream(fan_columns(runs))
        ends: dict[str, list] = {"x": [], "y": [], "colour": []}
        for run in runs:
            xs, ys = run.paths.get("x") or [], run.paths.get("y") or []
            if xs:
                ends["x"].append(xs[-1])
                ends["y"].append(ys[-1])
                ends["colour"].append(OUTCOME_COLOURS[run.outcome])
        self.sources["ends"].stream(ends)
        self._show_stats()

    def _done(self, job: FanJob) -> None:
        self.sources["ghost"].data = empty_fan()
        if job.error:
            self.message.object = error_html(job.error)
        self._show_stats()
        self.pick.options = {_PICK: -1, **{self._run_label(r): r.seed for r in
                                           sorted(self.runs, key=lambda r: r.seed)}}
        self.pick.value = -1
        for fn in self.on_fan:
            fn()

    def _show_stats(self) -> None:
        expected = len(self.job.seeds) if self.job is not None else None
        text = stats_text(fan_stats(self.runs), expected)
        done = int(self.job is not None and len(self.runs) == len(self.job.seeds))
        self.stats.object = (f'<b class="apf-stats-line" data-batch="{self.batches}" '
                             f'data-done="{done}">{html.escape(text)}</b>{_LEGEND}')

    @staticmethod
    def _run_label(run: FanRun) -> str:
        s = run.summary or {}
        clear = s.get("min_clearance_m")
        tail = f", clearance {clear:.3f} m" if isinstance(clear, (int, float)) else ""
        return f"seed {run.seed}: {run.outcome}{tail}"

    def _toggle_odometry(self, event: Any) -> None:
        self.sources["odometry"].visible = bool(event.new)

    def _tapped(self, attr: str, old: Any, new: Any) -> None:
        if new:
            seeds = self.sources["fan"].data["seed"]
            if new[0] < len(seeds):
                self.pick.value = seeds[new[0]]

    def _open(self, seed: Any) -> None:
        if seed is None or seed < 0 or self.job is None:
            return
        try:  # the fan's own setting, whatever was typed since
            self.run_view.open(dict(self.job.values), int(seed))
        except ApfError as err:
            self.message.object = error_html(str(err))

    # --- compare ----------------------------------------------------------------------------

    def setting_text(self) -> str:
        """The drawn fan's setting as overrides, one per line (``(the scenario as written)``
        for none)."""
        overrides = self.session.overrides(self.job.values if self.job is not None
                                           else self.values)
        return "\n".join(overrides) if overrides else "(the scenario as written)"

    def _pin(self) -> None:
        self.pinned = {"runs": list(self.runs), "setting": self.setting_text(),
                       "stats": stats_text(fan_stats(self.runs))}
        for fn in self.on_fan:
            fn()
