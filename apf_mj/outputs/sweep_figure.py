"""The sweep's figure, ``sweep.png``: success rate over the swept keys (a heat map for two
keys, lines for one, a bar for a seeds-only sweep)."""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from apf_mj.experiments.sweep.grid import canonical
from apf_mj.experiments.sweep.table import cell_stats, value_text
from apf_mj.io import atomic_file

__all__ = ["PLOT_FILE", "plot_sweep"]

#: The sweep's figure.
PLOT_FILE = "sweep.png"


#: Longest tick label (a grid value) and title head (the scenario's name) drawn.
_MAX_LABEL_CHARS = 40
_MAX_TITLE_CHARS = 200


def _short(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _label(value: Any) -> str:
    """A grid value as a tick label: :func:`value_text`, shortened."""
    return _short(value_text(value), _MAX_LABEL_CHARS)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _pool(stats: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> dict[tuple, dict]:
    """Pass counts and goal errors pooled over every key but ``keys``."""
    pooled: dict[tuple, dict] = {}
    for s in stats:
        k = tuple(canonical(s["cell"][key]) for key in keys)
        entry = pooled.setdefault(k, {"runs": 0, "passed": 0, "errors": 0, "goal": []})
        entry["runs"] += s["runs"]
        entry["passed"] += s["passed"]
        entry["errors"] += s["errors"]
        if s["goal_error_median_m"] is not None:
            entry["goal"].append(s["goal_error_median_m"])
    return pooled


def plot_sweep(
    rows: Sequence[Mapping[str, Any]],
    grid: Mapping[str, Sequence[Any]],
    path: str | os.PathLike[str],
    title: str = "",
) -> None:
    """Write the sweep's figure to ``path`` (PNG, atomically).

    Two or more swept keys (keys with more than one value): a heat map of the success rate over
    the first two, each cell annotated with the rate, its pass count and its median final goal
    error (runs pooled over any further keys). One: success rate and median final goal error
    against the key. None: the success rate as a bar, beside each seed's final goal error.
    """
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    stats = cell_stats(rows)
    swept = [k for k, v in grid.items() if len(v) > 1]
    n_seeds = len({r["seed"] for r in rows})
    tolerance = None
    for r in rows:
        if r["summary"] is not None:
            tolerance = r["summary"]["scenario"]["goal"]["tolerance_m"]
            break
    head = f"{_short(title, _MAX_TITLE_CHARS)}: " if title else ""
    fig = Figure(
        figsize=(8.0, 5.6) if len(swept) >= 2 else (8.0, 4.8), dpi=110, layout="constrained"
    )
    FigureCanvasAgg(fig)
    if len(swept) >= 2:
        ky, kx = swept[0], swept[1]
        ys, xs = list(grid[ky]), list(grid[kx])
        pooled = _pool(stats, [ky, kx])
        rate = np.full((len(ys), len(xs)), np.nan)
        ax = fig.add_subplot(1, 1, 1)
        for iy, vy in enumerate(ys):
            for ix, vx in enumerate(xs):
                e = pooled.get((canonical(vy), canonical(vx)))
                if e is None:
                    continue
                rate[iy, ix] = e["passed"] / e["runs"]
                r = rate[iy, ix]
                text = f"{100 * r:.0f}%  {e['passed']}/{e['runs']}"
                if e["goal"]:
                    text += f"\nerr {float(np.median(e['goal'])):.3f} m"
                if e["errors"]:
                    text += f"\n{e['errors']} raised"
                ax.text(
                    ix,
                    iy,
                    text,
                    ha="center",
                    va="center",
                    fontsize=9,
                    color="white" if r < 0.25 or r > 0.8 else "black",
                )
        image = ax.imshow(rate, cmap="RdYlGn", vmin=0.0, vmax=1.0, origin="lower", aspect="auto")
        ax.set_xticks(range(len(xs)), [_label(v) for v in xs])
        ax.set_yticks(range(len(ys)), [_label(v) for v in ys])
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
        cbar = fig.colorbar(image, ax=ax)
        cbar.set_label("success rate (passed / runs)")
        extra = swept[2:]
        note = f", pooled over {', '.join(extra)}" if extra else ""
        ax.set_title(f"{head}success rate over {n_seeds} seeds{note}")
    elif len(swept) == 1:
        key = swept[0]
        values = list(grid[key])
        pooled = _pool(stats, [key])
        numeric = all(_is_number(v) for v in values)
        xs = values if numeric else list(range(len(values)))
        rates = [
            pooled[(canonical(v),)]["passed"] / pooled[(canonical(v),)]["runs"] for v in values
        ]
        goal = [
            float(np.median(pooled[(canonical(v),)]["goal"]))
            if pooled[(canonical(v),)]["goal"]
            else np.nan
            for v in values
        ]
        ax = fig.add_subplot(1, 1, 1)
        ax.plot(xs, rates, "o-", color="tab:green", lw=2, label="success rate")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("success rate (passed / runs)", color="tab:green")
        ax.set_xlabel(key)
        if not numeric or len(values) <= 12:
            ax.set_xticks(xs, [_label(v) for v in values])
        ax.grid(alpha=0.3)
        ax2 = ax.twinx()
        ax2.plot(xs, goal, "s--", color="tab:blue", label="median final goal error")
        if tolerance is not None:
            ax2.axhline(
                tolerance, color="tab:blue", lw=0.8, ls=":", label=f"goal tolerance {tolerance:g} m"
            )
        ax2.set_ylabel("median final goal error (m)", color="tab:blue")
        ax2.set_ylim(bottom=0.0)
        lines = ax.get_lines() + ax2.get_lines()
        fig.legend(
            lines,
            [line.get_label() for line in lines],
            loc="outside lower center",
            ncol=3,
            fontsize=8,
            frameon=False,
        )
        ax.set_title(f"{head}{key} over {n_seeds} seeds per value")
    else:
        s = stats[0]
        ax = fig.add_subplot(1, 2, 1)
        ax.bar([0], [s["success_rate"]], color="tab:green", width=0.5)
        ax.text(
            0,
            s["success_rate"] + 0.02,
            f"{100 * s['success_rate']:.0f}%\n{s['passed']}/{s['runs']}",
            ha="center",
            va="bottom",
        )
        ax.set_xticks([0], ["all seeds"])
        ax.set_xlim(-1, 1)
        ax.set_ylim(0, 1.2)
        ax.set_ylabel("success rate (passed / runs)")
        ax.set_title("success rate")
        ax2 = fig.add_subplot(1, 2, 2)
        seeds = [r["seed"] for r in rows]
        errors = [np.nan if (r["summary"] or {}).get("final_goal_error_m") is None
                  else r["summary"]["final_goal_error_m"] for r in rows]
        colors = [
            "tab:green" if r["summary"] and r["summary"].get("passed") else "tab:red" for r in rows
        ]
        ax2.bar(range(len(seeds)), errors, color=colors)
        ax2.set_xticks(range(len(seeds)), [str(v) for v in seeds])
        if tolerance is not None:
            ax2.axhline(
                tolerance, color="black", lw=0.8, ls=":", label=f"goal tolerance {tolerance:g} m"
            )
            ax2.legend(fontsize=8)
        ax2.set_xlabel("seed (green: passed, red: not)")
        ax2.set_ylabel("final goal error (m)")
        ax2.set_title("final goal error per seed")
        fig.suptitle(f"{head}{n_seeds} seeds")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    target = Path(path)
    with atomic_file(target) as handle:  # a full disk: OutputWriteError naming the figure
        handle.write(buffer.getvalue())
