"""A benchmark's report: ``leaderboard.md``, ``leaderboard.png`` and stills of its worst failures,
each still with the command that reruns it."""

from __future__ import annotations

import shlex
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from apf_mj.experiments.benchmark.plan import sensor_overrides
from apf_mj.experiments.benchmark.score import (
    OUTCOMES,
    barn_score,
    fmt,
    outcome,
    ranked_controllers,
)
from apf_mj.io import write_text_atomic

if TYPE_CHECKING:
    from apf_mj.experiments.scenario import Scenario

__all__ = ["LEADERBOARD_FILE", "LEADERBOARD_PLOT", "STILLS_DIR", "worst_failures",
           "write_leaderboard", "plot_leaderboard", "write_stills", "rerun_command",
           "rerun_scenario"]

LEADERBOARD_FILE = "leaderboard.md"
LEADERBOARD_PLOT = "leaderboard.png"
STILLS_DIR = "failures"
_SEVERITY = MappingProxyType({"collision": 0, "other": 1, "timeout": 2})


def rerun_command(row: Mapping[str, Any], out: str) -> str:
    """The ``apf-mj run`` command that reruns ``row`` from the benchmark's folder (writing into
    ``out``)."""
    sets = [w for s in _overrides(row) for w in ("--set", s)]
    return shlex.join(["apf-mj", "run", row["world_file"], "--controller", row["controller"],
                       "--seed", str(row["seed"]), *sets, "--out", out])


def _overrides(row: Mapping[str, Any]) -> list[str]:
    """The scenario overrides of ``row``'s run: the sensed map's (or the lidar its controller
    needs), then its controller's parameters."""
    sensed = sensor_overrides(row["controller"], row.get("map") or "known")
    return [*sensed, *row.get("params", ())]


def rerun_scenario(row: Mapping[str, Any], out_dir: Path) -> Scenario:
    """The scenario of ``row``'s run, as :func:`rerun_command` reruns it: its world file in
    the benchmark's folder ``out_dir``, its controller, its overrides and its seed."""
    from apf_mj.experiments.scenario import load_scenario

    return load_scenario(str(Path(out_dir) / row["world_file"]),
                         [*_overrides(row), f"seed={row['seed']}"],
                         controller=row["controller"])


def worst_failures(rows: Sequence[Mapping[str, Any]], count: int) -> list[Mapping[str, Any]]:
    """Up to ``count`` failed runs, the worst first: collisions (deepest first), then other
    failures, then timeouts (farthest from the goal first), taken in turn from each
    controller so that every controller's worst shows. Runs without a summary (they raised,
    or their worker died) and runs whose controller timed out are left out: rerunning them in
    this process could end it too, or hang it."""
    def severity(row: Mapping[str, Any]) -> tuple:
        s = row.get("summary") or {}
        clear = s.get("min_clearance_m")
        err = s.get("final_goal_error_m")
        return (_SEVERITY[outcome(row)], clear if clear is not None else 0.0,
                -(err or 0.0), row["world"], row["seed"])

    by_controller: dict[str, list[Mapping[str, Any]]] = {}
    failed = (r for r in rows if outcome(r) != "success" and r.get("summary") is not None
              and (r["summary"].get("failure") or {}).get("code") != "controller_timeout")
    for row in sorted(failed, key=severity):  # a run that raised or crashed is not rerun
        by_controller.setdefault(row["controller"], []).append(row)
    picked: list[Mapping[str, Any]] = []
    while len(picked) < count and any(by_controller.values()):
        for failures in by_controller.values():
            if failures and len(picked) < count:
                picked.append(failures.pop(0))
    return picked


def still_name(row: Mapping[str, Any]) -> str:
    """The folder of a failure's still: ``<family>/<world>-<controller>-s<seed>``."""
    safe = "".join(c if c.isalnum() or c in "-_" else "_"
                   for c in row["controller"].rpartition("/")[2])
    return f"{row['family']}/{row['world']}-{safe}-s{row['seed']}"


def write_stills(out_dir: Path, failures: Sequence[Mapping[str, Any]]) -> list[Path]:
    """Rerun each failure with its plots (``failures/<name>/plots.png`` and summary.json)."""
    from apf_mj.experiments.runner import run_into
    from apf_mj.outputs.artefacts import ArtefactOptions, write_artefacts
    from apf_mj.outputs.record import record_from_run

    written = []
    for row in failures:
        folder = out_dir / STILLS_DIR / still_name(row)
        folder, result = run_into(folder, rerun_scenario(row, out_dir))
        write_artefacts(folder, record_from_run(result),
                        ArtefactOptions(mcap=False, plots=True, video=False))
        written.append(folder / "plots.png")
    return written


def plot_leaderboard(table: Sequence[Mapping[str, Any]], path: Path) -> Path:
    """Bars of each controller's score, success rate and omega variation per family."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    families = list(dict.fromkeys(e["family"] for e in table))
    controllers = list(dict.fromkeys(e["controller"] for e in table))
    cell = {(e["family"], e["controller"]): e for e in table}
    fig = Figure(figsize=(5.5 + 2.4 * len(families), 4.2), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3)
    width = 0.8 / max(1, len(controllers))
    for ax, key, label, top in (
            (axes[0], "score", "BARN score (max 0.5)", 0.5),
            (axes[1], "success", "success rate", 1.0),
            (axes[2], "omega_cmd_variation_radps_per_s",
             "ω variation (rad/s per s; lower: smoother)", None)):
        for k, controller in enumerate(controllers):
            xs = [i + (k - (len(controllers) - 1) / 2) * width for i in range(len(families))]
            ys = [cell[(f, controller)].get(key) if (f, controller) in cell else None
                  for f in families]
            ax.bar(xs, [0.0 if y is None else y for y in ys], width,
                   label=controller.rpartition("/")[2])  # a file: its name
        ax.set_xticks(range(len(families)), families)
        ax.set_ylabel(label)
        ax.set_ylim(0, top)
        ax.grid(axis="y", alpha=0.3)
    axes[2].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    fig.suptitle("apf-mj benchmark")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)
    return path


def _percent(share: float | None) -> str:
    return "-" if share is None else f"{100 * share:.0f} %"


def _family_table(table: Sequence[Mapping[str, Any]], family: str) -> list[str]:
    lines = [f"### {family}", "",
             "| rank | controller | runs | success | collision | timeout | other | "
             "mean time (s) | score | ω variation (rad/s per s) | at wheel limit |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in sorted((e for e in table if e["family"] == family), key=lambda e: e["rank"]):
        shares = " | ".join(f"{100 * e[o]:.0f} %" for o in OUTCOMES)
        lines.append(f"| {e['rank']} | `{e['controller']}` | {e['runs']} | {shares} | "
                     f"{fmt(e['mean_time_s'], 1)} | **{fmt(e['score'], 3)}** | "
                     f"{fmt(e.get('omega_cmd_variation_radps_per_s'), 2)} | "
                     f"{_percent(e.get('wheel_limit_share'))} |")
    return lines + [""]


def _difficulty_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    lines = ["| family | worlds | narrowest gap (m) | shortest path (m) | path / straight line |"
             " optimal time (s) |", "|---|---|---|---|---|---|"]
    for family in dict.fromkeys(r["family"] for r in rows):
        worlds = {r["world"]: r["difficulty"] for r in rows if r["family"] == family}
        def span(key: str, ds=worlds) -> str:
            vals = [float(d[key]) for d in ds.values() if d.get(key) is not None]
            return f"{min(vals):.2f}-{max(vals):.2f}" if vals else "-"
        lines.append(f"| {family} | {len(worlds)} | {span('narrowest_gap_m')} | "
                     f"{span('shortest_path_m')} | {span('path_ratio')} | "
                     f"{span('optimal_time_s')} |")
    return lines + [""]


def write_leaderboard(out_dir: Path, rows: Sequence[Mapping[str, Any]],
                      table: Sequence[Mapping[str, Any]], command: str,
                      failures: Sequence[Mapping[str, Any]]) -> Path:
    """Write ``leaderboard.md``: the overall ranking, a table per family, the worlds'
    difficulty and the worst failures with their stills and rerun commands."""
    lines = ["# apf-mj benchmark", "", f"`{command}`", "",
             "A run succeeds when it reaches the goal without a collision. Score: "
             "success x OT / clip(T, 2 OT, 8 OT), with T the time to the goal and OT the "
             "world's shortest collision-free path at the robot's top speed (at most 0.5); "
             "the mean over runs. ω variation: how much the commanded turn rate changed per "
             "second (the sum of its changes from tick to tick over the run's duration; a law "
             "that chatters between left and right turns scores high), the mean over runs; at "
             "wheel limit: the mean share of the time a wheel was commanded at the robot's top "
             "speed.", "", "## Overall", "",
             "| rank | controller | score | success | ω variation (rad/s per s) |",
             "|---|---|---|---|---|"]
    for rank, (controller, score, success, variation) in enumerate(ranked_controllers(table),
                                                                  1):
        lines.append(f"| {rank} | `{controller}` | **{score:.3f}** | {100 * success:.0f} % | "
                     f"{fmt(variation, 2)} |")
    lines += ["", "## Per family", ""]
    for family in dict.fromkeys(e["family"] for e in table):
        lines += _family_table(table, family)
    lines += ["## Worlds", ""] + _difficulty_lines(rows)
    lines += [f"![leaderboard]({LEADERBOARD_PLOT})", "", "## Worst failures", ""]
    if not failures:
        lines.append("None: every run succeeded.")
    for row in failures:
        name = still_name(row)
        s = row.get("summary") or {}
        code = (s.get("failure") or {}).get("code")
        what = outcome(row) if code in (None, outcome(row)) else f"{outcome(row)} ({code})"
        lines += [f"### {row['world']} with `{row['controller']}`, seed {row['seed']}: {what}",
                  "", f"min clearance {fmt(s.get('min_clearance_m'), 3)} m, collisions "
                  f"{s.get('collisions', '-')}, goal error "
                  f"{fmt(s.get('final_goal_error_m'), 2)} m, score {barn_score(row):.3f}", "",
                  f"![{name}]({STILLS_DIR}/{name}/plots.png)", "",
                  f"Rerun from this folder: `{rerun_command(row, f'{STILLS_DIR}/{name}')}`", ""]
    path = out_dir / LEADERBOARD_FILE
    write_text_atomic(path, "\n".join(lines) + "\n")
    return path
