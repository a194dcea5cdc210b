"""A folder written by a sweep or a benchmark, opened in the studio: :func:`open_folder`
(``apf-mj studio --open DIR``).

The folder is read whole before anything is served: its definition (``sweep.json`` or
``benchmark.json``) and its rows (``results.jsonl``, read as a resume reads it: a line that
is not a whole row is left out and counted). Anything else is one line naming the folder and
what was expected. What it opens gives the studio two things:

- ``scenario(overrides, controller)``: the base scenario of the session when no scenario is
  given (a sweep's own, from ``sweep.json``; a benchmark's first world with its first
  controller);
- ``panel(session, owner, later)``: the page's first tab, titled ``title``
  (:class:`~apf_mj.studio.opened_sweep.OpenedSweep`: the per-cell table, the heat map, a cell's
  fan and the failed runs; :class:`~apf_mj.studio.opened_benchmark.OpenedBenchmark`: the
  leaderboard, its figure and the failures, each opening its run).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from apf_mj.studio.opened_files import folder_error

if TYPE_CHECKING:
    from apf_mj.studio.opened_benchmark import OpenedBenchmark
    from apf_mj.studio.opened_sweep import OpenedSweep

__all__ = ["open_folder"]


def open_folder(open_dir: str | os.PathLike[str]) -> OpenedSweep | OpenedBenchmark:
    """The sweep (:class:`~apf_mj.studio.opened_sweep.OpenedSweep`) or benchmark
    (:class:`~apf_mj.studio.opened_benchmark.OpenedBenchmark`) written into ``open_dir``; a
    one-line :class:`~apf_mj.errors.UsageError` naming the folder for a missing folder, a
    file, a folder holding neither, or a definition that is unreadable, not JSON or of
    another version."""
    from apf_mj.experiments.benchmark.plan import DEFINITION_FILE as BENCHMARK_FILE
    from apf_mj.experiments.sweep.store import DEFINITION_FILE as SWEEP_FILE

    folder = Path(open_dir)
    if not folder.exists():
        raise folder_error(folder, "no such folder")
    if not folder.is_dir():
        raise folder_error(folder, "a file")
    if (folder / BENCHMARK_FILE).is_file():
        from apf_mj.studio.opened_benchmark import OpenedBenchmark

        return OpenedBenchmark.read(folder)
    if (folder / SWEEP_FILE).is_file():
        from apf_mj.studio.opened_sweep import OpenedSweep

        return OpenedSweep.read(folder)
    raise folder_error(folder, f"a folder with neither {SWEEP_FILE} nor {BENCHMARK_FILE}")
