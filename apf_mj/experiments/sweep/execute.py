"""Running a list of scenarios on a pool, resumably: the machinery that sweeps and benchmarks share.

:func:`run_tasks` takes the runs (a scenario each, with an identity), skips those an output
folder already holds, runs the rest on the local or the Ray backend, one at a time per worker,
appends each row to ``results.jsonl`` as it finishes, and returns every row by run index.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from apf_mj.errors import SweepError
from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.sweep.local import LocalPool
from apf_mj.experiments.sweep.ray_backend import RayPool, check_ray_address, ray_module
from apf_mj.experiments.sweep.store import (
    DEFINITION_FILE,
    RowWriter,
    check_definition,
    open_results,
    sweep_key,
)
from apf_mj.experiments.sweep.task import Task

__all__ = ["BACKENDS", "ProgressFn", "check_backend", "check_pool", "run_tasks"]

#: Executors a sweep or a benchmark can run on.
BACKENDS: tuple[str, ...] = ("local", "ray")

ProgressFn = Callable[[int, int, "float | None"], None]
"""``progress(done, total, eta_s)``: runs finished (resumed ones included), all runs, and the
estimated seconds left (None until a run of this session has finished)."""


def check_pool(workers: int | None, backend: str) -> None:
    """``workers`` is None or an integer >= 1 and ``backend`` one of :data:`BACKENDS`."""
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise SweepError.about("workers", "expected an integer >= 1, got {got!r}", got=workers)
    if backend not in BACKENDS:
        raise SweepError.about("backend", "expected one of {choices}, got {got!r}",
                               choices=", ".join(BACKENDS), got=backend)


def check_backend(out_dir: Path | None, definition: dict[str, Any], backend: str,
                  ray_address: str | None, file: str = DEFINITION_FILE) -> None:
    """Before any run: the output folder holds nothing else, and Ray is there if asked for."""
    if out_dir is not None:
        check_definition(out_dir, definition, file)
    if backend == "ray":
        ray_module()
        if ray_address is not None:
            check_ray_address(ray_address)


def run_tasks(
    scenarios: Sequence[Scenario],
    keys: Sequence[tuple[str, int]],
    to_row: Callable[[int, dict[str, Any]], dict[str, Any]],
    *,
    out_dir: Path | None,
    definition: dict[str, Any],
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    progress: ProgressFn | None = None,
    faults: Mapping[int, str] | None = None,
    start_method: str | None = None,
    key_of: Callable[[Mapping[str, Any]], tuple[str, int]] = sweep_key,
    file: str = DEFINITION_FILE,
    pool: LocalPool | None = None,
    on_row: Callable[[int, dict[str, Any]], None] | None = None,
    stop: Callable[[], bool] | None = None,
) -> tuple[dict[int, dict[str, Any]], dict[str, Any]]:
    """Run ``scenarios[i]`` for every i not yet in ``out_dir``; ``(rows by index, stats)``.

    ``keys[i]`` is run i's identity, ``key_of(row)`` a file row's (resumed rows match by it),
    ``to_row(i, result)`` the row written for run i's result (:func:`~apf_mj.experiments.sweep.task.
    execute`). ``definition`` is written to ``out_dir / file``. ``faults`` maps run indices to
    test faults (:class:`~apf_mj.experiments.sweep.task.Task`). ``pool``: a kept
    :class:`~apf_mj.experiments.sweep.local.LocalPool` to run on (the caller's, left open;
    ``workers``, ``backend`` and ``start_method`` are then its own); ``on_row(i, row)`` is
    called first with each row resumed from ``out_dir``, then with each row as it finishes,
    after it is written; ``stop()`` ends the work early, the runs begun finishing and written
    (:meth:`LocalPool.run <apf_mj.experiments.sweep.local.LocalPool.run>` with ``drain``).
    ``stats``: ``runs_done`` (executed now), ``runs_skipped``, ``wall_s``, ``workers`` and
    ``complete`` (False when ``stop`` ended it).
    """
    index_of = {key: i for i, key in enumerate(keys)}
    if pool is None:
        pool = (RayPool(workers, ray_address) if backend == "ray"
                else LocalPool(workers or os.cpu_count() or 1, start_method))
        owned = True
    else:
        owned = False
    started = time.perf_counter()
    finished: dict[int, dict[str, Any]] = {}
    done_now = 0
    skipped = 0
    complete = True
    try:
        writer: RowWriter | None = None
        if out_dir is not None:
            out_dir, old_rows, writer = open_results(out_dir, definition, key_of, file)
            for row in old_rows:
                i = index_of.get(key_of(row))
                if i is not None:
                    finished[i] = row
        skipped = len(finished)
        total = len(keys)
        if on_row is not None:
            for i, row in sorted(finished.items()):
                on_row(i, row)
        tasks = [Task(i, scenarios[i], (faults or {}).get(i))
                 for i in range(total) if i not in finished]
        if progress is not None:
            progress(skipped, total, None)

        def record(result: dict[str, Any]) -> None:
            nonlocal done_now
            row = to_row(result["index"], result)
            if writer is not None:
                writer.write(row)
            finished[result["index"]] = row
            done_now += 1
            if on_row is not None:
                on_row(result["index"], row)
            if progress is not None:
                elapsed = time.perf_counter() - started
                left = total - skipped - done_now
                progress(skipped + done_now, total, elapsed / done_now * left)

        try:
            if stop is None:
                pool.run(tasks, record)
            else:  # the runs begun finish and are written: nothing begun is lost
                complete = pool.run(tasks, record, stop, drain=True)
        finally:
            if writer is not None:
                writer.close()
    finally:
        if owned and isinstance(pool, RayPool):
            pool.shutdown()
    stats = {"runs_done": done_now, "runs_skipped": skipped,
             "wall_s": time.perf_counter() - started, "workers": pool.workers,
             "complete": complete}
    return finished, stats
