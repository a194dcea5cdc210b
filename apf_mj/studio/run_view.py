"""A run's page in the studio: its verdict, time series, ``plots.png`` and files.

Opening a run asks the session for its files (:meth:`StudioSession.run_files
<apf_mj.studio.session.StudioSession.run_files>`: the run again, deterministic for its seed, or
the files of an earlier opening); a video is rendered only on request.
"""

from __future__ import annotations

import html
from collections.abc import Callable, Mapping
from typing import Any

import panel as pn

from apf_mj.experiments.scenario import Scenario
from apf_mj.studio.figures import error_html, series_figures
from apf_mj.studio.runfiles import file_url
from apf_mj.studio.session import RunJob, StudioSession

__all__ = ["RunView"]

#: The files a run's page links, with their labels.
_LINKS: tuple[tuple[str, str], ...] = (
    ("run.mcap", "run.mcap (Foxglove)"), ("summary.json", "summary.json"),
    ("model.xml", "model.xml"), ("plots.png", "plots.png"), ("video.mp4", "video.mp4"),
)


def _number(value: Any) -> str:
    return f"{value:.3f}" if isinstance(value, (int, float)) else "-"


class RunView:
    """The page of the run picked last; ``later(fn)`` runs ``fn`` on the page's loop."""

    def __init__(self, session: StudioSession, owner: str,
                 later: Callable[[Callable[[], None]], None]) -> None:
        self.session = session
        self.owner = owner
        self.later = later
        self.job: RunJob | None = None
        self.values: dict[str, Any] = {}
        self.seed: int | None = None
        self.scenario: Scenario | None = None
        self.header = pn.pane.HTML("", css_classes=["apf-run"], sizing_mode="stretch_width")
        self.links = pn.pane.HTML("", css_classes=["apf-links"], sizing_mode="stretch_width")
        self.video = pn.widgets.Button(label="Render video", color="light",
                                       disabled=True)
        self.video.on_click(lambda event: self._render_video())
        self.charts = pn.Column(sizing_mode="stretch_width")
        self.plots = pn.Column(sizing_mode="stretch_width")

    def panel(self) -> Any:
        """The run's page."""
        return pn.Column(self.header, pn.Row(self.links, self.video), self.charts, self.plots,
                         sizing_mode="stretch_width")

    def open(self, values: Mapping[str, Any], seed: int, video: bool = False,
             scenario: Scenario | None = None) -> None:
        """Open the run of ``seed`` for the setting ``values`` (on the page's loop); with
        ``scenario``, that scenario's run instead (a benchmark's world: ``values`` unused)."""
        self.values = dict(values)
        self.seed = seed
        self.scenario = scenario
        self.header.object = f"<b>seed {seed}</b>: opening…"
        self.video.disabled = True

        def done(complete: bool) -> None:
            self.later(lambda: self._show(job))

        if scenario is None:
            job = self.session.run_files(self.values, seed, self.owner, video=video,
                                         on_done=done)
        else:
            job = self.session.run_scenario_files(scenario, seed, self.owner, video=video,
                                                  on_done=done)
        self.job = job

    def _render_video(self) -> None:
        if self.seed is not None:
            self.open(self.values, self.seed, video=True, scenario=self.scenario)

    def _show(self, job: RunJob) -> None:
        if job is not self.job:
            return
        self.video.disabled = False
        if job.summary is None:
            self.header.object = (f"<b>seed {self.seed}</b>: "
                                  f"{html.escape(job.error or 'the run did not finish')}")
            return
        s = job.summary
        failure = s.get("failure") or {}
        verdict = ("reached" if s.get("reached") else "not reached") + (
            f" ({failure.get('code')}: {failure.get('text')})" if failure else "")
        figures = " · ".join(
            f"{label} {_number(s.get(key))}" for label, key in (
                ("goal error", "final_goal_error_m"), ("min clearance", "min_clearance_m"),
                ("odometry error", "odometry_error_m"), ("time to goal", "time_to_goal_s")))
        self.header.object = (f"<b>seed {self.seed}</b>: {html.escape(verdict)} · {figures}"
                              f" · collisions {s.get('collisions')}")
        if job.error:  # the run finished, but a file of it could not be made (a video)
            self.header.object += "<br>" + error_html(job.error)
        out = self.session.out_dir
        links = [f'<a href="{file_url(out, job.folder / name)}" download="{name}" '
                 f'class="apf-file" data-file="{name}">{label}</a>'
                 for name, label in _LINKS if (job.folder / name).is_file()]
        self.links.object = " · ".join(links)
        if (job.folder / "video.mp4").is_file():
            url = file_url(out, job.folder / "video.mp4")
            self.links.object += (f'<br><video src="{url}" controls width="640" '
                                  'class="apf-video"></video>')
        self.charts.objects = ([pn.pane.Bokeh(f, sizing_mode="stretch_width")
                                for f in series_figures(job.series)] if job.series else [])
        plots = job.folder / "plots.png"
        self.plots.objects = ([pn.pane.PNG(str(plots), sizing_mode="scale_width",
                                           max_width=1100)] if plots.is_file() else [])
