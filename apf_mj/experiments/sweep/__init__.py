"""Parameter sweeps: a grid of scenario values times noise seeds, run in parallel, resumable; see
docs/sweeps.md.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from apf_mj.errors import SweepError
from apf_mj.experiments.sweep.api import BACKENDS, SUMMARY_COLUMNS, ProgressFn, sweep
from apf_mj.experiments.sweep.grid import parse_grid_arg, parse_seeds
from apf_mj.experiments.sweep.store import DEFINITION_FILE, RESULTS_FILE
from apf_mj.experiments.sweep.table import cell_stats, format_table
from apf_mj.experiments.sweep.task import CRASH_ERROR
from apf_mj.outputs.sweep_figure import PLOT_FILE, plot_sweep

__all__ = [
    "BACKENDS", "CRASH_ERROR", "DEFINITION_FILE", "PLOT_FILE", "ProgressFn", "RESULTS_FILE",
    "SUMMARY_COLUMNS", "SweepError", "cell_stats", "format_table", "parse_grid_arg", "parse_seeds",
    "plot_sweep", "sweep"
]


class _CallableModule(types.ModuleType):
    """Lets ``apf_mj.experiments.sweep(...)`` call :func:`sweep` while ``apf_mj.experiments.sweep``
    stays this package."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
