"""Parameter sweeps: a grid of scenario values times noise seeds, run in parallel, resumable.

``apf-mj sweep SCENARIO --grid KEY=V1,V2,... --grid KEY=START:STOP:COUNT --seeds 0-9 --out DIR``
``[--controller MODULE:CLASS_OR_NAME]`` runs every grid cell with every seed (one run is the
scenario with the cell's dotted overrides and ``seed = n``, exactly what ``apf-mj run --set ...
--seed n`` runs) on local worker processes or on Ray, one run at a time per worker, and writes:

* ``DIR/results.jsonl``: one JSON line per run as it finishes, ``{"cell": {key: value, ...},
  "seed": n, "summary": {...} | null, "error": null | "text", "wall_time_s": s, "worker":
  {"pid": ..., "worlds_compiled": ...}}``. Each line is appended with one ``write`` call and
  ``fsync``, so a crash leaves at most a partial last line. Running the same sweep again skips
  every (cell, seed) already in the file (with a summary or an error: failures are
  deterministic and final) and redoes partial or corrupt lines.
* ``DIR/sweep.json``: the sweep's definition (scenario, grid, seeds, controller); a folder whose
  definition differs is refused rather than mixed.
* ``DIR/sweep.png``: success rate over the swept keys (a heat map for two keys, lines for one,
  a bar for a seeds-only sweep).

Everything is validated before the first run: each grid value and each cell is applied with
:meth:`Scenario.replace <apf_mj.scenario.Scenario.replace>` (an unknown key, a wrong type or an
out-of-range value is a :class:`~apf_mj.scenario.ScenarioError` naming the key), the start of
every cell is checked against its obstacles, and grid, seeds, worker count and Ray address are
checked (:class:`~apf_mj.errors.SweepError`, a :class:`~apf_mj.errors.UsageError`). A
``controller`` is the one the scenario file is loaded with (``MODULE:CLASS`` or a registered name).

A run that raises becomes a row with the exception's text and where it was raised; a worker
process that dies (``os._exit``, a segfault) becomes a row with the error ``"worker crashed
(...)"`` and a fresh worker takes its place; resuming the sweep redoes the runs whose worker
died (the cause may have been the machine's) and keeps the runs that raised (they would raise
again). Each worker keeps one :class:`~apf_mj.scene.WorldCache`, so a sweep over controller,
floor, sensor or seed keys compiles the world once per worker, and runs each of its runs with
:func:`apf_mj.runner.run_scenario`. Local workers are forked processes, each fed one run at a
time over a pipe (so a crash is attributed to exactly the run that caused it, and the overhead
per run is one round trip, well under 1 % of a run); the Ray backend runs one actor per worker,
each holding its cache.

Results do not depend on the backend or the number of workers: rows are written in completion
order, but :func:`sweep` returns them sorted by (cell index, seed).

The modules: :mod:`~apf_mj.sweep.grid` (grid and seed parsing, the cells),
:mod:`~apf_mj.sweep.task` (one run in a worker), :mod:`~apf_mj.sweep.local` (forked worker
processes), :mod:`~apf_mj.sweep.ray_backend` (Ray actors), :mod:`~apf_mj.sweep.store`
(results.jsonl, sweep.json, resume), :mod:`~apf_mj.sweep.table` (per-cell statistics, the
table), :mod:`~apf_mj.sweep.figure` (sweep.png) and :mod:`~apf_mj.sweep.api` (:func:`sweep`,
:func:`sweep_command`). The command line's options are parsed in :mod:`apf_mj.cli`.

This package is callable: ``apf_mj.sweep(...)`` is :func:`sweep`.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from apf_mj.errors import SweepError
from apf_mj.sweep.api import BACKENDS, SUMMARY_COLUMNS, ProgressFn, sweep, sweep_command
from apf_mj.sweep.figure import PLOT_FILE, plot_sweep
from apf_mj.sweep.grid import parse_grid_arg, parse_seeds
from apf_mj.sweep.store import DEFINITION_FILE, RESULTS_FILE
from apf_mj.sweep.table import cell_stats, format_table
from apf_mj.sweep.task import CRASH_ERROR

__all__ = [
    "BACKENDS",
    "CRASH_ERROR",
    "DEFINITION_FILE",
    "PLOT_FILE",
    "ProgressFn",
    "RESULTS_FILE",
    "SUMMARY_COLUMNS",
    "SweepError",
    "cell_stats",
    "format_table",
    "parse_grid_arg",
    "parse_seeds",
    "plot_sweep",
    "sweep",
    "sweep_command",
]


class _CallableModule(types.ModuleType):
    """Lets ``apf_mj.sweep(...)`` call :func:`sweep` while ``apf_mj.sweep`` stays this package."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
