"""Per-cell statistics of a sweep's rows and the table ``apf-mj sweep`` prints."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["cell_stats", "format_table", "value_text", "TABLE_FOOTER"]


def _percentile(values: Sequence[float], q: float) -> float | None:
    import numpy as np

    return float(np.percentile(values, q)) if values else None


def cell_stats(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per grid cell (in cell order): ``cell``, ``runs``, ``passed``, ``success_rate``,
    ``goal_error_median_m``, ``goal_error_max_m``, ``clearance_p5_m``,
    ``clearance_median_m``, ``time_to_goal_median_s`` (over runs that reached) and ``errors``.

    ``rows`` are row dicts as :func:`sweep` builds them (``cell_index``, ``cell``, ``summary``,
    ``error``); a run that raised counts as a run that did not pass.
    """
    groups: dict[int, list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault(int(row["cell_index"]), []).append(row)
    out = []
    for ci in sorted(groups):
        group = groups[ci]
        summaries = [r["summary"] for r in group if r["summary"] is not None]
        goal = [s["final_goal_error_m"] for s in summaries if s["final_goal_error_m"] is not None]
        clear = [s["min_clearance_m"] for s in summaries if s["min_clearance_m"] is not None]
        ttg = [s["time_to_goal_s"] for s in summaries if s["time_to_goal_s"] is not None]
        passed = sum(1 for s in summaries if s.get("passed"))
        out.append(
            {
                "cell_index": ci,
                "cell": dict(group[0]["cell"]),
                "runs": len(group),
                "passed": passed,
                "success_rate": passed / len(group),
                "goal_error_median_m": _percentile(goal, 50),
                "goal_error_max_m": max(goal) if goal else None,
                "clearance_p5_m": _percentile(clear, 5),
                "clearance_median_m": _percentile(clear, 50),
                "time_to_goal_median_s": _percentile(ttg, 50),
                "errors": sum(1 for r in group if r["error"] is not None),
            }
        )
    return out


def _fmt(value: Any, digits: int = 3) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def value_text(value: Any) -> str:
    """A grid value as the table and the figure label it."""
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return value
    return json.dumps(value)


def format_table(stats: Sequence[Mapping[str, Any]]) -> str:
    """The per-cell table ``apf-mj sweep`` prints (plain text, aligned columns)."""
    keys = list(stats[0]["cell"]) if stats else []
    head = [
        *keys,
        "runs",
        "success",
        "goal err med (m)",
        "goal err max (m)",
        "clear p5 (m)",
        "clear med (m)",
        "t goal med (s)",
        "errors",
    ]
    body = []
    for s in stats:
        body.append(
            [
                *(value_text(s["cell"][k]) for k in keys),
                str(s["runs"]),
                f"{s['passed']}/{s['runs']} {100 * s['success_rate']:.0f}%",
                _fmt(s["goal_error_median_m"]),
                _fmt(s["goal_error_max_m"]),
                _fmt(s["clearance_p5_m"]),
                _fmt(s["clearance_median_m"]),
                _fmt(s["time_to_goal_median_s"], 1),
                str(s["errors"]),
            ]
        )
    widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
    lines = [
        "  ".join(
            text.rjust(w) if i >= len(keys) else text.ljust(w)
            for i, (text, w) in enumerate(zip(r, widths, strict=True))
        )
        for r in [head, *body]
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


#: What the table's terms mean (printed under it, and in the README).
TABLE_FOOTER = (
    "success: runs that reached the goal without collision or failure; goal err: final "
    "distance to the goal (median, max); clear p5 / med: the 5th percentile and median over "
    "runs of each run's smallest clearance (the robot's collision geoms to the obstacles', "
    "negative = overlap); t goal med: median time to the goal of the runs that reached it; "
    "errors: runs that raised or whose worker crashed (not failures of the controller)"
)
