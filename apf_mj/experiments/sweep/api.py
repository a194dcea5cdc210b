"""The sweep itself: :func:`sweep` (Python) and :func:`sweep_rows` (its rows, as ``apf-mj
sweep``, :mod:`apf_mj.cli.sweep`, runs it).

Everything is validated before the first run (grid values, cells, start poses, seeds, worker
count, backend, Ray address, output folder); then every (cell, seed) not yet in the output
folder runs on the local or the Ray backend, one run at a time per worker, each row written as it
finishes, and the rows are returned sorted by (cell index, seed).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from apf_mj.errors import SweepError
from apf_mj.experiments.scenario import Scenario, load_scenario
from apf_mj.experiments.sweep.execute import (
    BACKENDS,
    ProgressFn,
    check_backend,
    check_pool,
    run_tasks,
)
from apf_mj.experiments.sweep.grid import check_runs, check_seeds, make_cells, normalise_grid
from apf_mj.experiments.sweep.local import LocalPool
from apf_mj.experiments.sweep.store import check_definition, definition, row_key
from apf_mj.lock import output_lock
from apf_mj.outputs.sweep_figure import PLOT_FILE, plot_sweep
from apf_mj.sim.summary import SWEEP_COLUMNS

__all__ = ["BACKENDS", "ProgressFn", "SUMMARY_COLUMNS", "sweep", "sweep_rows"]

#: Summary keys that :func:`sweep` flattens into DataFrame columns (the full summary is kept too).
SUMMARY_COLUMNS: tuple[str, ...] = SWEEP_COLUMNS

def _file_row(cell: Mapping[str, Any], seed: int, result: Mapping[str, Any]) -> dict[str, Any]:
    return {
        "cell": dict(cell),
        "seed": seed,
        "summary": result["summary"],
        "error": result["error"],
        "wall_time_s": result["wall_time_s"],
        "worker": result.get("worker"),
    }


def sweep(
    scenario: str | os.PathLike[str] | Scenario,
    grid: Mapping[str, Sequence[Any]] | None = None,
    seeds: Iterable[int] = range(10),
    out: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    progress: ProgressFn | None = None,
    controller: str | None = None,
) -> Any:
    """Run ``scenario`` for every cell of ``grid`` and every seed; return the rows.

    ``scenario`` is a scenario file or a :class:`~apf_mj.experiments.scenario.Scenario`. ``grid``
    maps dotted scenario keys (as ``--set`` takes them, e.g. ``"controller.k_att"``) to lists of
    values; None or ``{}`` sweeps the seeds only. ``out`` is a folder for ``results.jsonl``,
    ``sweep.json`` and ``sweep.png`` (None: no files); a folder holding part of the same sweep
    is resumed. ``workers`` defaults to ``os.cpu_count()`` (on a Ray cluster, its CPUs).
    ``backend`` is ``"local"`` (worker processes) or ``"ray"`` (a local Ray instance, or the
    cluster at ``ray_address``). ``progress(done, total, eta_s)`` is called as runs finish.
    The folder is locked while the sweep writes it (:func:`apf_mj.lock.output_lock`: a folder
    another process is writing raises :class:`~apf_mj.errors.FolderInUseError`); rows a resume
    cannot use are dropped and run again, with a :class:`~apf_mj.errors.ResumeWarning`; an
    output the system cannot write (a full disk) raises
    :class:`~apf_mj.errors.OutputWriteError`, the rows written before it kept for a resume.
    ``controller`` (``MODULE:CLASS`` or a registered name, as ``apf-mj sweep --controller``
    takes it) is the controller the scenario file is loaded with; it needs a scenario file, and
    is recorded in ``sweep.json``.

    Returns a pandas DataFrame when pandas is importable, else a list of dicts, sorted by
    (cell index, seed): one row per run with ``cell_index``, the cell's keys, ``seed``,
    :data:`SUMMARY_COLUMNS` (None where the run raised), ``failure`` (its code), ``error``,
    ``wall_time_s`` and ``summary`` (the full summary.json dict). Raises
    :class:`~apf_mj.experiments.scenario.ScenarioError` for a grid value the scenario rejects and
    :class:`~apf_mj.errors.SweepError` for other invalid input, before any run.
    """
    if controller is not None and isinstance(scenario, Scenario):
        raise SweepError.about(
            "controller", "expected a scenario file to load with it, got a Scenario (which "
            "has its controller already)"
        )
    rows = sweep_rows(scenario, grid, seeds, out, workers, backend, ray_address, progress,
                       controller=controller)
    return _as_frame(rows)


def sweep_rows(
    scenario: str | os.PathLike[str] | Scenario,
    grid: Mapping[str, Sequence[Any]] | None = None,
    seeds: Iterable[int] = range(10),
    out: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    progress: ProgressFn | None = None,
    *,
    scenario_path: str | None = None,
    controller: str | None = None,
    faults: Mapping[tuple[int, int], str] | None = None,
    start_method: str | None = None,
    stats: dict[str, Any] | None = None,
    pool: LocalPool | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    stop: Callable[[], bool] | None = None,
) -> list[dict[str, Any]]:
    """:func:`sweep` returning the list of row dicts (``cell_index``, ``cell``, ``seed``,
    ``summary``, ``error``, ``wall_time_s``, ``worker``).

    A file ``scenario`` is loaded with ``controller``; with a :class:`Scenario`, ``controller``
    only says what it was loaded with (for ``sweep.json``). Internal options: ``faults`` maps
    (cell index, seed) to ``"raise"``, ``"crash"`` or ``"segfault"`` (the tests' failing runs,
    see :class:`~apf_mj.experiments.sweep.task.Task`); ``start_method`` is the local workers'
    multiprocessing start method; ``stats`` (a dict) receives ``runs_done`` (runs executed
    now), ``runs_skipped``, ``wall_s``, ``workers`` and ``complete``. For a live view (the
    studio): ``pool`` is a kept :class:`~apf_mj.experiments.sweep.local.LocalPool` to run on,
    ``on_row(row)`` receives each row (as returned here), first those resumed from ``out``,
    then each as it finishes, and ``stop()`` ends the sweep early (no further run begins, the
    runs begun finish and are written, for a resume); such a sweep returns the rows it has,
    and draws no figure.
    """
    if isinstance(scenario, Scenario):
        base = scenario
    else:
        scenario_path = scenario_path or os.fspath(scenario)
        base = load_scenario(scenario, (), controller=controller)
    clean_grid = normalise_grid(grid)
    seed_list = check_seeds(seeds)
    check_runs(clean_grid, seed_list)
    check_pool(workers, backend)
    if backend == "ray" and controller is not None and ".py:" in controller:
        raise SweepError.about(
            "controller", "expected a registered name or an importable module:Class with "
            "{backend} ray (Ray's workers import controllers by module name), got a file path; "
            "use {backend} local", value=controller)
    if ray_address is not None and backend != "ray":
        raise SweepError.about("ray_address", "expected {backend} ray with it, got {backend} local")
    cells, cell_scenarios = make_cells(base, clean_grid)
    spec = definition(base, clean_grid, seed_list, scenario_path, controller)
    out_dir = Path(out) if out is not None else None
    check_backend(out_dir, spec, backend, ray_address)

    runs = [(ci, seed) for ci in range(len(cells)) for seed in seed_list]

    def full_row(i: int, row: Mapping[str, Any]) -> dict[str, Any]:
        ci, seed = runs[i]
        return {"cell_index": ci, **row, "cell": dict(cells[ci]), "seed": seed}

    # one writer per folder, from the rows' file to the figure
    with output_lock(out_dir) if out_dir is not None else contextlib.nullcontext():
        if out_dir is not None:
            check_definition(out_dir, spec)  # again, now that no other sweep can write it
        finished, run_stats = run_tasks(
            [dataclasses.replace(cell_scenarios[ci], seed=seed) for ci, seed in runs],
            [row_key(cells[ci], seed) for ci, seed in runs],
            lambda i, result: _file_row(cells[runs[i][0]], runs[i][1], result),
            out_dir=out_dir, definition=spec, workers=workers, backend=backend,
            ray_address=ray_address, progress=progress,
            faults={i: (faults or {})[run] for i, run in enumerate(runs)
                    if run in (faults or {})},
            start_method=start_method, pool=pool, stop=stop,
            on_row=None if on_row is None else lambda i, row: on_row(full_row(i, row)),
        )
        rows = [full_row(i, finished[i]) for i in range(len(runs)) if i in finished]
        if out_dir is not None and run_stats["complete"]:
            plot_sweep(rows, clean_grid, out_dir / PLOT_FILE, title=base.name)
    if stats is not None:
        stats.update(run_stats)
    return rows


def _as_frame(rows: list[dict[str, Any]]) -> Any:
    """Rows as a pandas DataFrame (cell keys and main summary keys as columns), if available."""
    flat = []
    for row in rows:
        summary = row["summary"] or {}
        entry: dict[str, Any] = {
            "cell_index": row["cell_index"],
            **row["cell"],
            "seed": row["seed"],
        }
        for key in SUMMARY_COLUMNS:
            entry[key] = summary.get(key)
        entry["failure"] = (summary.get("failure") or {}).get("code")
        entry["error"] = row["error"]
        entry["wall_time_s"] = row["wall_time_s"]
        entry["summary"] = row["summary"]
        flat.append(entry)
    try:
        import pandas
    except ImportError:
        return flat
    return pandas.DataFrame(flat)
