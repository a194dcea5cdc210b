"""A benchmark's folder opened in the studio (``apf-mj studio --open DIR``):
:class:`OpenedBenchmark`.

The tab shows the leaderboard as ``leaderboard.md`` has it (the overall ranking,
:func:`~apf_mj.experiments.benchmark.score.ranked_controllers`, and a row per family and
controller, :func:`~apf_mj.experiments.benchmark.score.leaderboard_rows`), the folder's
``leaderboard.png`` where it is, and the failed runs, the worst first
(:func:`~apf_mj.experiments.benchmark.report.worst_failures`, then those it leaves out). A
failure picked runs again in the session's pool as the report's rerun command reruns it (its
world file in the folder, its controller, overrides and seed:
:func:`~apf_mj.experiments.benchmark.report.rerun_scenario`) and opens its run's page. The
session's base scenario, when no scenario is given, is the first world with the first
controller.
"""

from __future__ import annotations

import html
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import panel as pn

from apf_mj.errors import ApfError
from apf_mj.experiments.benchmark.plan import DEFINITION_FILE, row_key_of
from apf_mj.experiments.benchmark.report import LEADERBOARD_PLOT, rerun_scenario, worst_failures
from apf_mj.experiments.benchmark.score import leaderboard_rows, outcome, ranked_controllers
from apf_mj.experiments.scenario import Scenario, scenario_from_dict
from apf_mj.studio.figures import error_html
from apf_mj.studio.opened_files import folder_error, read_definition, read_results
from apf_mj.studio.run_view import RunView
from apf_mj.studio.session import StudioSession
from apf_mj.studio.tables import data_table

__all__ = ["OpenedBenchmark", "OpenedBenchmarkView", "failure_text"]

Later = Callable[[Callable[[], None]], None]


def failure_text(row: Mapping[str, Any]) -> str:
    """A failed row's failure (``code: text``) or error."""
    if row.get("error"):
        return str(row["error"])
    failure = (row.get("summary") or {}).get("failure") or {}
    return f"{failure.get('code')}: {failure.get('text')}" if failure else ""


class OpenedBenchmark:
    """A benchmark's folder: ``spec`` (``benchmark.json``) and its whole ``rows`` in run
    order (family, world, controller, seed, as the benchmark ran them); ``note`` says how
    many lines of ``results.jsonl`` were left out."""

    def __init__(self, folder: Path, spec: Mapping[str, Any], rows: Sequence[Mapping[str, Any]],
                 note: str = "") -> None:
        self.folder = folder
        self.spec = dict(spec)
        families = list(spec.get("families") or [])
        controllers = list(spec.get("controllers") or [])

        def order(row: Mapping[str, Any]) -> tuple:
            f, c = row["family"], row["controller"]
            return (families.index(f) if f in families else len(families), f, row["world"],
                    controllers.index(c) if c in controllers else len(controllers), c,
                    row["seed"])

        self.rows = sorted((dict(r) for r in rows), key=order)
        self.note = note
        self.title = f"Benchmark {folder.name}"

    @classmethod
    def read(cls, folder: Path) -> OpenedBenchmark:
        """The benchmark in ``folder`` (a :func:`~apf_mj.studio.opened_files.folder_error` for a
        ``benchmark.json`` of another kind, or rows without their world's file)."""
        spec = read_definition(folder, DEFINITION_FILE)
        if spec.get("kind") != "benchmark" or not isinstance(spec.get("controllers"), list):
            raise folder_error(folder, f"a {DEFINITION_FILE} that is not a benchmark's")
        rows, note = read_results(folder, row_key_of)
        rows = [r for r in rows if isinstance(r.get("world_file"), str)]
        if not rows:
            raise folder_error(folder, "a benchmark without a finished run in results.jsonl")
        return cls(folder, spec, rows, note)

    def scenario(self, overrides: Sequence[str] = (), controller: str | None = None
                 ) -> Scenario:
        """The first world run with the first controller (as that run ran it), with
        ``overrides``, and ``controller`` in place of the benchmark's where given."""
        first = self.rows[0]
        ran = rerun_scenario(first, self.folder)
        return scenario_from_dict(ran.to_dict(), ran.source, allow_import=True,
                                  overrides=list(overrides), controller=controller)

    def failed(self) -> list[Mapping[str, Any]]:
        """The runs that did not succeed, the worst first (as the report picks them), then
        those it leaves out (runs that raised, hung or timed out in the controller)."""
        worst = worst_failures(self.rows, len(self.rows))
        picked = {id(r) for r in worst}
        rest = [r for r in self.rows if outcome(r) != "success" and id(r) not in picked]
        return [*worst, *rest]

    def panel(self, session: StudioSession, owner: str, later: Later) -> Any:
        """The tab for one page (its view is the layout's ``view``)."""
        view = OpenedBenchmarkView(self, session, owner, later)
        layout = view.panel()
        layout.view = view
        return layout


class OpenedBenchmarkView:
    """One page's tab of an opened benchmark; ``later(fn)`` runs ``fn`` on the page's loop."""

    def __init__(self, opened: OpenedBenchmark, session: StudioSession, owner: str,
                 later: Later) -> None:
        self.opened = opened
        self.session = session
        self.table = leaderboard_rows(opened.rows)
        ranked = ranked_controllers(self.table)
        self.overall = data_table(
            [("rank", "rank", "int"), ("controller", "controller", "text"),
             ("score", "score", "0.000"), ("success", "success", "share"),
             ("variation", "ω variation (rad/s per s)", "0.00")],
            {"rank": list(range(1, len(ranked) + 1)), "controller": [r[0] for r in ranked],
             "score": [r[1] for r in ranked], "success": [r[2] for r in ranked],
             "variation": [_number(r[3]) for r in ranked]},
            name="opened_overall")
        families = list(dict.fromkeys(e["family"] for e in self.table))
        family = sorted(self.table, key=lambda e: (families.index(e["family"]), e["rank"]))
        columns = [("family", "family", "text"), ("rank", "rank", "int"),
                   ("controller", "controller", "text"), ("runs", "runs", "int"),
                   ("success", "success", "share"), ("collision", "collision", "share"),
                   ("timeout", "timeout", "share"), ("other", "other", "share"),
                   ("mean_time_s", "mean time (s)", "0.0"), ("score", "score", "0.000"),
                   ("omega_cmd_variation_radps_per_s", "ω variation", "0.00"),
                   ("wheel_limit_share", "at wheel limit", "share")]
        self.leaderboard = data_table(
            columns, {f: [_number(e.get(f)) if k != "text" else e[f] for e in family]
                      for f, _, k in columns}, name="opened_leaderboard")
        self.failures = opened.failed()
        self.failure_table = data_table(
            [("family", "family", "text"), ("world", "world", "text"),
             ("controller", "controller", "text"), ("seed", "seed", "int"),
             ("outcome", "outcome", "text"), ("clearance", "min clearance (m)", "0.000"),
             ("failure", "failure", "text")],
            {"family": [r["family"] for r in self.failures],
             "world": [r["world"] for r in self.failures],
             "controller": [r["controller"] for r in self.failures],
             "seed": [int(r["seed"]) for r in self.failures],
             "outcome": [outcome(r) for r in self.failures],
             "clearance": [_number((r.get("summary") or {}).get("min_clearance_m"))
                           for r in self.failures],
             "failure": [failure_text(r) for r in self.failures]},
            name="opened_failures")
        self.failure_table.param.watch(self._picked, "selection")
        self.message = pn.pane.HTML("", css_classes=["apf-opened-message"],
                                    sizing_mode="stretch_width")
        self.run_view = RunView(session, owner, later)

    def panel(self) -> Any:
        """The tab's layout."""
        o = self.opened
        spec = o.spec
        head = (f"<h3 style='margin:4px 0'>Benchmark <code>{html.escape(str(o.folder))}</code>"
                f"</h3><span class='apf-what'>families <b>"
                f"{html.escape(', '.join(map(str, spec.get('families') or [])))}</b> · "
                f"controllers <b>{html.escape(', '.join(map(str, spec['controllers'])))}</b> · "
                f"map <b>{html.escape(str(spec.get('map', 'known')))}</b> · {len(o.rows)} runs"
                f" · {len(self.failures)} failed</span>")
        if o.note:
            head += f"<br><span class='apf-note'>{html.escape(o.note)}</span>"
        parts: list[Any] = [pn.pane.HTML(head, sizing_mode="stretch_width"),
                            pn.pane.HTML("<b>overall</b>"),
                            self.overall,
                            pn.pane.HTML("<b>per family</b>"),
                            self.leaderboard]
        plot = o.folder / LEADERBOARD_PLOT
        if plot.is_file():  # embedded in the page: the server serves only the session's files
            parts.append(pn.pane.PNG(str(plot), sizing_mode="scale_width", max_width=900))
        parts += [pn.pane.HTML(f"<b>failed runs ({len(self.failures)})</b>, the worst first: "
                               "pick one to run it again and open it",
                               sizing_mode="stretch_width"),
                  self.failure_table,
                  self.message, self.run_view.panel()]
        return pn.Column(*parts, sizing_mode="stretch_width")

    def _picked(self, event: Any) -> None:
        if event.new:
            self.open_failure(event.new[0])

    def open_failure(self, index: int) -> None:
        """Run the failed row ``index`` (of :meth:`OpenedBenchmark.failed`) again, as the
        report's rerun command does, and open its page; a world that no longer loads shows
        its message."""
        row = self.failures[int(index)]
        try:
            scenario = rerun_scenario(row, self.opened.folder)
        except ApfError as err:
            self.message.object = error_html(str(err))
            return
        self.message.object = (f"<b>{html.escape(row['world'])}</b> with "
                               f"<code>{html.escape(row['controller'])}</code>, seed "
                               f"{row['seed']}: {html.escape(outcome(row))} in the benchmark")
        self.run_view.open({}, int(row["seed"]), scenario=scenario)


def _number(value: Any) -> float:
    """A figure for a table column (NaN for None: the table shows ``-``)."""
    return float("nan") if value is None else float(value)
