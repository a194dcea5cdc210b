"""Scoring benchmark runs and the leaderboard's figures (``docs/benchmark.md``).

A run succeeds when it reaches the goal without a collision. Its score is BARN's (Perille et
al., 2020) with the clip this benchmark uses: ``success * OT / clip(T, 2 OT, 8 OT)``, where ``T``
is the time to the goal and ``OT`` the world's optimal time (its shortest collision-free path at
the robot's top speed); a success scores between 0.125 and 0.5, a failure 0.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["OUTCOMES", "barn_score", "outcome", "leaderboard_rows", "ranked_controllers"]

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


def leaderboard_rows(rows: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per (family, controller), in first-seen order: ``runs``, the fraction of each outcome,
    ``mean_time_s`` (over successes, None without one), ``score`` (the mean score) and
    ``rank`` (1 = the best score in its family)."""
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
        table.append(entry)
    for family in dict.fromkeys(e["family"] for e in table):
        ordered = sorted((e for e in table if e["family"] == family), key=lambda e: -e["score"])
        for rank, e in enumerate(ordered, 1):
            e["rank"] = rank
    return table


def ranked_controllers(table: Sequence[Mapping[str, Any]]) -> list[tuple[str, float, float]]:
    """``(controller, mean score, success fraction)`` over every family (each family weighted
    by its runs), best score first."""
    totals: dict[str, list[float]] = {}
    for e in table:
        t = totals.setdefault(e["controller"], [0.0, 0.0, 0.0])
        t[0] += e["score"] * e["runs"]
        t[1] += e["success"] * e["runs"]
        t[2] += e["runs"]
    out = [(c, s / n, ok / n) for c, (s, ok, n) in totals.items() if n]
    return sorted(out, key=lambda item: (-item[1], item[0]))


def fmt(value: float | None, digits: int = 2) -> str:
    """A figure for the table (``-`` for None or NaN)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}f}"
