"""The studio's Compare tab: a pinned setting's fan beside the current one, with both figures.

The Tune tab's "Pin" keeps its current fan; the current fan stands beside it, each with its line
of figures and its setting (the overrides it differs from the scenario by). Both are drawn when
the tab is shown and after each fan while it is (a hidden figure costs the browser nothing).
"""

from __future__ import annotations

import html
from typing import Any

import panel as pn

from apf_mj.studio.fan import fan_stats, stats_text
from apf_mj.studio.figures import fan_columns, map_figure
from apf_mj.studio.tune_view import TuneView

__all__ = ["CompareView"]


class CompareView:
    """One page's Compare tab, fed by its :class:`~apf_mj.studio.tune_view.TuneView`."""

    def __init__(self, tune: TuneView) -> None:
        self.tune = tune
        base = tune.session.base
        self.pinned_figure, self.pinned_sources = map_figure(base, tune.influence_m,
                                                             name="pinned", height=440,
                                                             title="pinned")
        self.current_figure, self.current_sources = map_figure(base, tune.influence_m,
                                                               name="current", height=440,
                                                               title="current")
        self.shown = False
        """Whether the tab is the one shown (the page sets it)."""
        self.pinned_text = pn.pane.HTML("<i>Nothing pinned yet: pin a setting in Tune.</i>",
                                        css_classes=["apf-pinned"], sizing_mode="stretch_width")
        self.current_text = pn.pane.HTML("", css_classes=["apf-current"],
                                         sizing_mode="stretch_width")
        tune.on_fan.append(self.update)

    def panel(self) -> Any:
        """The tab's layout."""
        return pn.Row(
            pn.Column(self.pinned_text, pn.pane.Bokeh(self.pinned_figure,
                                                      sizing_mode="stretch_width"),
                      sizing_mode="stretch_width"),
            pn.Column(self.current_text, pn.pane.Bokeh(self.current_figure,
                                                       sizing_mode="stretch_width"),
                      sizing_mode="stretch_width"),
            sizing_mode="stretch_width")

    @staticmethod
    def _text(setting: str, stats: str) -> str:
        return (f"<b>{html.escape(stats)}</b><pre style='margin:4px 0'>"
                f"{html.escape(setting)}</pre>")

    def show(self, shown: bool) -> None:
        """The tab was shown (True) or hidden (on the page's loop)."""
        self.shown = shown
        if shown:
            self.update()

    def update(self) -> None:
        """Show the pinned and the current setting, if the tab is shown (on the page's
        loop)."""
        if not self.shown:
            return
        tune = self.tune
        self.current_sources["fan"].data = fan_columns(tune.runs)
        self.current_text.object = self._text(tune.setting_text(),
                                              stats_text(fan_stats(tune.runs)))
        if tune.pinned is not None:
            self.pinned_text.object = self._text(tune.pinned["setting"], tune.pinned["stats"])
            self.pinned_sources["fan"].data = fan_columns(tune.pinned["runs"])
