"""A fan: one setting run over many seeds, as the studio draws and summarises it.

:func:`fan_paths` runs in the worker (a :class:`~apf_mj.experiments.sweep.task.Task`'s
``extract``) and keeps a run's true and estimated paths, thinned; :class:`FanRun` is one run as
the page receives it; :func:`fan_stats` gives the figures shown beside the fan (success,
clearance p5 and median, time to goal) and :func:`stats_text` their one line.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from apf_mj.experiments.benchmark.score import outcome

__all__ = ["FAN_POINTS", "FanRun", "fan_paths", "fan_stats", "stats_text", "run_series",
           "SERIES_COLUMNS"]

#: About how many points of a run's path the fan keeps, evenly spaced along it.
FAN_POINTS = 200

#: The trace columns of a run's time series (the run's page), in order.
SERIES_COLUMNS: tuple[str, ...] = (
    "t_s", "v_cmd_mps", "omega_cmd_radps", "left_rpm", "right_rpm", "left_cmd_rpm",
    "right_cmd_rpm", "clearance_m", "goal_distance_m", "mode",
)


def _thin(values: np.ndarray, stride: int) -> list[float]:
    kept = values[::stride]
    if len(values) and (len(values) - 1) % stride:
        kept = np.append(kept, values[-1])
    return np.round(kept, 4).tolist()


def _along(x: np.ndarray, y: np.ndarray, points: int) -> np.ndarray:
    """Indices of about ``points`` rows evenly spaced along the path (x, y), the first and the
    last included: a robot standing still adds none."""
    n = len(x)
    if n <= points:
        return np.arange(n)
    step = np.hypot(np.diff(x), np.diff(y))
    step = np.where(np.isfinite(step), step, 0.0)
    along = np.concatenate(([0.0], np.cumsum(step)))
    if not along[-1] > 0:
        return np.array([0, n - 1])
    marks = np.linspace(0.0, along[-1], points)
    return np.unique(np.concatenate((np.searchsorted(along, marks), [n - 1])).clip(0, n - 1))


def fan_paths(result: Any, points: int = FAN_POINTS) -> dict[str, Any]:
    """A run's true path (``x``, ``y``) and odometry estimate (``est_x``, ``est_y``) at about
    ``points`` rows evenly spaced along the true path, the first and the last included (in the
    worker)."""
    trace = result.trace
    x = np.asarray(trace["x_m"], dtype=float)
    y = np.asarray(trace["y_m"], dtype=float)
    rows = _along(x, y, max(points, 2))
    return {name: np.round(np.asarray(trace[column], dtype=float)[rows], 4).tolist()
            for name, column in (("x", "x_m"), ("y", "y_m"), ("est_x", "est_x_m"),
                                 ("est_y", "est_y_m"))}


def run_series(result: Any, points: int = 2000) -> dict[str, Any]:
    """A run's time series for its page: :data:`SERIES_COLUMNS`, thinned to about ``points``
    rows, and the names of its mode codes (``modes``)."""
    trace = result.trace
    stride = max(1, math.ceil(len(trace) / max(points, 2)))
    out: dict[str, Any] = {}
    for column in SERIES_COLUMNS:
        values = np.asarray(trace[column], dtype=float)
        out[column] = [None if not math.isfinite(v) else v for v in _thin(values, stride)]
    out["modes"] = list(trace.modes)
    return out


@dataclass(frozen=True)
class FanRun:
    """One run of a fan: its seed, summary (None where it raised), error, outcome and paths."""

    seed: int
    summary: Mapping[str, Any] | None
    error: str | None
    paths: Mapping[str, Sequence[float]] = field(default_factory=dict)

    @property
    def outcome(self) -> str:
        """``success``, ``collision``, ``timeout`` or ``other`` (the benchmark's outcomes)."""
        return outcome({"summary": self.summary})

    @property
    def failure_text(self) -> str:
        """The failure's code and text, or the error; ``""`` for a pass."""
        if self.error:
            return self.error
        failure = (self.summary or {}).get("failure")
        if isinstance(failure, Mapping):
            return f"{failure.get('code')}: {failure.get('text')}"
        return ""

    @classmethod
    def from_row(cls, seed: int, row: Mapping[str, Any]) -> FanRun:
        """From a worker's row (:func:`~apf_mj.experiments.sweep.task.execute`)."""
        return cls(seed, row.get("summary"), row.get("error"), row.get("extra") or {})


def _percentile(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if len(values) else None


def fan_stats(runs: Sequence[FanRun]) -> dict[str, Any]:
    """``runs``, ``passed``, ``collisions`` (runs with a contact), ``clearance_p5_m``,
    ``clearance_median_m`` (of each run's smallest clearance) and ``time_to_goal_median_s``
    (over the runs that reached), None where no run gives the figure."""
    summaries = [r.summary for r in runs if r.summary is not None]
    clear = [float(s["min_clearance_m"]) for s in summaries
             if isinstance(s.get("min_clearance_m"), (int, float))
             and math.isfinite(s["min_clearance_m"])]
    ttg = [float(s["time_to_goal_s"]) for s in summaries
           if isinstance(s.get("time_to_goal_s"), (int, float))]
    return {
        "runs": len(runs),
        "passed": sum(1 for s in summaries if s.get("passed")),
        "collisions": sum(1 for r in runs if r.outcome == "collision"),
        "clearance_p5_m": _percentile(clear, 5),
        "clearance_median_m": _percentile(clear, 50),
        "time_to_goal_median_s": _percentile(ttg, 50),
    }


def _fmt(value: float | None, unit: str, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f} {unit}"


def stats_text(stats: Mapping[str, Any], expected: int | None = None) -> str:
    """One line: ``success 7/8 · clearance p5 0.031 m, median 0.052 m · time to goal median
    41.2 s``; with ``expected`` runs and fewer done, ``(5 of 8 done)`` is added."""
    text = (f"success {stats['passed']}/{stats['runs']} · clearance p5 "
            f"{_fmt(stats['clearance_p5_m'], 'm')}, median "
            f"{_fmt(stats['clearance_median_m'], 'm')} · time to goal median "
            f"{_fmt(stats['time_to_goal_median_s'], 's', 1)}")
    if stats["collisions"]:
        text += f" · {stats['collisions']} collided"
    if expected is not None and stats["runs"] < expected:
        text += f" ({stats['runs']} of {expected} done)"
    return text
