"""Scoring benchmark runs and the leaderboard's figures (``docs/benchmark.md``).

A run succeeds when it reaches the goal without a collision. Its score is BARN's (Perille et
al., 2020) with the clip this benchmark uses: ``success * OT / clip(T, 2 OT, 8 OT)``, where ``T``
is the time to the goal and ``OT`` the world's optimal time (its shortest collision-free path at
the robot's top speed); a success scores between 0.125 and 0.5, a failure 0.

A cell of the leaderboard also tells how smoothly its runs were commanded: the mean over its runs
of each run's total variation of the commanded omega and v per second and of its share of time at
the top wheel speed (summary.json's figures, :mod:`apf_mj.sim.smoothness`). The mean, not the
median, so that the figure over every family is the mean over all the runs, as the score is.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["OUTCOMES", "SMOOTHNESS_KEYS", "barn_score", "outcome", "leaderboard_rows",
           "ranked_controllers"]

#: A run's outcomes, in the leaderboard's order.
OUTCOMES: tuple[str, ...] = ("success", "collision", "timeout", "other")


def outcome(row: Mapping[str, Any]) -> str:
    """``"success"``, ``"collision"`` (any contact, even if the goal was reached after it),
    ``"timeout"`` (the time ran out, stuck included) or ``"other"`` (an error, a controller
    fault, a tipped robot)."""
    summary = row.get("summary")
    if not isinstance(summary, Mapping):
        return "other"
    if summary.get("collisions", 0):
        return "collision"
    if summary.get("reached"):
        return "success"
    code = (summary.get("failure") or {}).get("code")
    return "timeout" if code in ("timeout", "stuck") else "other"


def barn_score(row: Mapping[str, Any]) -> float:
    """The run's score (see the module notes); 0 for a failure."""
    if outcome(row) != "success":
        return 0.0
    ot = float(row["difficulty"]["optimal_time_s"])
    t = float(row["summary"]["time_to_goal_s"])
    return ot / min(max(t, 2.0 * ot), 8.0 * ot)


def _mean(values: Sequence[float]) -> float | None:
    return sum(values) / len(values) if values else None


#: The smoothness figures of a run's summary (:mod:`apf_mj.sim.smoothness`) a leaderboard cell
#: gives the mean of.
SMOOTHNESS_KEYS: tuple[str, ...] = ("omega_cmd_variation_radps_per_s",
                                    "v_cmd_variation_mps_per_s", "wheel_limit_share")


def _figure(row: Mapping[str, Any], key: str) -> float | None:
    summary = row.get("summary")
    value = summary.get(key) if isinstance(summary, Mapping) else None
    return float(value) if isinstance(value, (int, float)) and math.isfinite(value) else None


def leaderboard_rows(rows: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per (family, controller), in first-seen order: ``runs``, the fraction of each outcome,
    ``mean_time_s`` (over successes, None without one), ``score`` (the mean score), ``rank``
    (1 = the best score in its family) and the smoothness figures of :data:`SMOOTHNESS_KEYS`:
    each the mean over ``measured_runs``, the cell's runs that have them (every run with a
    summary, whatever its outcome, since a law that chatters on its way to a timeout chatters
    all the same; a run that raised or hung has none; None without any)."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["family"], row["controller"]), []).append(row)
    table = []
    for (family, controller), runs in groups.items():
        outcomes = [outcome(r) for r in runs]
        times = [float(r["summary"]["time_to_goal_s"]) for r, o in zip(runs, outcomes, strict=True)
                 if o == "success"]
        entry: dict[str, Any] = {"family": family, "controller": controller, "runs": len(runs)}
        for name in OUTCOMES:
            entry[name] = outcomes.count(name) / len(runs)
        entry["mean_time_s"] = _mean(times)
        entry["score"] = sum(barn_score(r) for r in runs) / len(runs)
        measured = [r for r in runs if _figure(r, SMOOTHNESS_KEYS[0]) is not None]
        entry["measured_runs"] = len(measured)
        for key in SMOOTHNESS_KEYS:
            entry[key] = _mean([v for v in (_figure(r, key) for r in measured) if v is not None])
        table.append(entry)
    for family in dict.fromkeys(e["family"] for e in table):
        ordered = sorted((e for e in table if e["family"] == family), key=lambda e: -e["score"])
        for rank, e in enumerate(ordered, 1):
            e["rank"] = rank
    return table


def ranked_controllers(table: Sequence[Mapping[str, Any]]
                       ) -> list[tuple[str, float, float, float | None]]:
    """``(controller, mean score, success fraction, mean omega variation)`` over every family
    (each family weighted by its runs; the omega variation, rad/s per s, by its measured runs,
    None without any), best score first."""
    totals: dict[str, list[float]] = {}
    for e in table:
        t = totals.setdefault(e["controller"], [0.0, 0.0, 0.0, 0.0, 0.0])
        t[0] += e["score"] * e["runs"]
        t[1] += e["success"] * e["runs"]
        t[2] += e["runs"]
        variation, measured = e.get("omega_cmd_variation_radps_per_s"), e.get("measured_runs", 0)
        if variation is not None and measured:
            t[3] += variation * measured
            t[4] += measured
    out = [(c, s / n, ok / n, tv / m if m else None)
           for c, (s, ok, n, tv, m) in totals.items() if n]
    return sorted(out, key=lambda item: (-item[1], item[0]))


def fmt(value: float | None, digits: int = 2) -> str:
    """A figure for the table (``-`` for None or NaN)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}"
