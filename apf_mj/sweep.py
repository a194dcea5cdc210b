"""Parameter sweeps: a grid of scenario values times noise seeds, run in parallel, resumable.

``apf-mj sweep SCENARIO --grid KEY=V1,V2,... --grid KEY=START:STOP:COUNT --seeds 0-9 --out DIR``
runs every grid cell with every seed (one run is the scenario with the cell's dotted overrides
and ``seed = n``, exactly what ``apf-mj run --set ... --seed n`` runs) on local worker processes
or on Ray, and writes:

* ``DIR/results.jsonl``: one JSON line per run as it finishes, ``{"cell": {key: value, ...},
  "seed": n, "summary": {...} | null, "error": null | "text", "wall_time_s": s, "worker":
  {"pid": ..., "worlds_compiled": ...}}``. Each line is appended with one ``write`` call and
  ``fsync``, so a crash leaves at most a partial last line. Running the same sweep again skips
  every (cell, seed) already in the file (with a summary or an error: failures are
  deterministic and final) and redoes partial or corrupt lines.
* ``DIR/sweep.json``: the sweep's definition (scenario, grid, seeds); a folder whose definition
  differs is refused rather than mixed.
* ``DIR/sweep.png``: success rate over the swept keys (a heat map for two keys, lines for one,
  a bar for a seeds-only sweep).

Everything is validated before the first run: each grid value and each cell is applied with
:meth:`Scenario.replace <apf_mj.scenario.Scenario.replace>` (an unknown key, a wrong type or an
out-of-range value is a :class:`~apf_mj.scenario.ScenarioError` naming the key), the start of
every cell is checked against its obstacles, and grid, seeds, worker count and Ray address are
checked (:class:`SweepError`).

A run that raises becomes a row with the exception's text and where it was raised; a worker
process that dies (``os._exit``, a segfault) becomes a row with the error ``"worker crashed
(...)"`` and a fresh worker takes its place; resuming the sweep redoes the runs whose worker
died (the cause may have been the machine's) and keeps the runs that raised (they would raise
again). Each worker keeps one
:class:`~apf_mj.scene.WorldCache`, so a sweep over controller, floor, sensor or seed keys
compiles the world once per worker. Local workers are forked processes, each fed one run at a
time over a pipe (so a crash is attributed to exactly the run that caused it, and the
overhead per run is one round trip, well under 1 % of a run); the Ray backend runs one actor
per worker, each holding its cache.

Results do not depend on the backend or the number of workers: rows are written in completion
order, but :func:`sweep` returns them sorted by (cell index, seed).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import itertools
import json
import math
import multiprocessing
import multiprocessing.connection
import os
import signal
import socket
import sys
import time
import traceback
import types
from collections import deque
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from apf_mj.io import json_ready, prepare_output_dir, write_json_atomic, write_text_atomic
from apf_mj.scenario import Scenario, ScenarioError, load_scenario
from apf_mj.scene import WorldCache

__all__ = [
    "BACKENDS",
    "CRASH_ERROR",
    "DEFINITION_FILE",
    "PLOT_FILE",
    "ProgressFn",
    "RESULTS_FILE",
    "SUMMARY_COLUMNS",
    "SweepError",
    "add_sweep_parser",
    "cell_stats",
    "format_table",
    "parse_grid_arg",
    "parse_seeds",
    "plot_sweep",
    "sweep",
    "sweep_command",
]

#: Executors a sweep can run on.
BACKENDS: tuple[str, ...] = ("local", "ray")
#: Result rows, one JSON line per run.
RESULTS_FILE = "results.jsonl"
#: The sweep's definition, checked when a sweep resumes into a folder.
DEFINITION_FILE = "sweep.json"
#: The sweep's figure.
PLOT_FILE = "sweep.png"
#: Summary keys that :func:`sweep` flattens into DataFrame columns (the full summary is kept too).
SUMMARY_COLUMNS: tuple[str, ...] = (
    "passed",
    "reached",
    "final_goal_error_m",
    "min_clearance_m",
    "collisions",
    "time_to_goal_s",
    "path_length_m",
    "odometry_error_m",
    "heading_error_rad",
    "max_wheel_rpm",
    "sim_time_s",
)
_SEED_MAX = 2**32 - 1
_MAX_RANGE_COUNT = 100_000
_RAY_CONNECT_TIMEOUT_S = 3.0
#: How often an idle local worker checks that the sweep's process is still there, s.
_PARENT_CHECK_S = 1.0
#: Error text of a run whose worker process died.
CRASH_ERROR = "worker crashed"

#: Automatic batching (see :func:`_batches`): at least this many runs per batch ...
AUTO_BATCH_MIN = 32  # apf_mj.batch.MIN_BATCH (not imported here: apf_mj.batch is loaded lazily)
#: ... and at most this many.
AUTO_BATCH_MAX = 128  # apf_mj.batch.MAX_BATCH

ProgressFn = Callable[[int, int, "float | None"], None]
"""``progress(done, total, eta_s)``: runs finished (resumed ones included), all runs, and the
estimated seconds left (None until a run of this session has finished)."""


class SweepError(ValueError):
    """Invalid sweep input (grid, seeds, workers, backend, output folder): one-line message."""


# --------------------------------------------------------------------------------------------
# Grid and seed parsing
# --------------------------------------------------------------------------------------------


def _toml_value(text: str) -> Any:
    """A value as ``--set`` reads it: TOML, else the bare text (as apf_mj.scenario does)."""
    try:
        doc = tomllib.loads("v = " + text)
    except tomllib.TOMLDecodeError:
        return text
    return doc["v"] if set(doc) == {"v"} else text


def _split_values(text: str) -> list[str]:
    """Split on commas outside brackets, braces and quotes (``[1, 2],[3, 4]`` is two values)."""
    parts: list[str] = []
    depth = 0
    quote = ""
    current: list[str] = []
    for ch in text:
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(current))
            current = []
            continue
        current.append(ch)
    parts.append("".join(current))
    return [p.strip() for p in parts]


def _number(text: str) -> int | float | None:
    value = _toml_value(text)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return value


def _linspace(key: str, text: str) -> list[Any]:
    where = f"--grid {key}={text}"
    start_text, stop_text, count_text = (p.strip() for p in text.split(":"))
    start, stop = _number(start_text), _number(stop_text)
    if start is None or stop is None or not (math.isfinite(start) and math.isfinite(stop)):
        raise SweepError(
            f"{where}: expected START:STOP:COUNT with finite numbers START and "
            f"STOP, got {start_text!r} and {stop_text!r}"
        )
    count = _toml_value(count_text)
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= _MAX_RANGE_COUNT:
        raise SweepError(
            f"{where}: expected a COUNT that is an integer from 1 to "
            f"{_MAX_RANGE_COUNT}, got {count_text!r}"
        )
    if count > 1 and start == stop:
        raise SweepError(
            f"{where}: expected START != STOP for COUNT > 1 (the values would "
            f"repeat), got {start_text!r} twice"
        )
    if count == 1:
        return [start]
    if isinstance(start, int) and isinstance(stop, int) and (stop - start) % (count - 1) == 0:
        step = (stop - start) // (count - 1)
        return [start + i * step for i in range(count)]  # integers stay integers
    step = (stop - start) / (count - 1)
    # 12 significant digits: 0.1:0.3:3 gives 0.2, not 0.20000000000000001
    values = [float(f"{start + i * step:.12g}") for i in range(count - 1)]
    return [*values, float(stop)]


def parse_grid_arg(text: str) -> tuple[str, list[Any]]:
    """One ``--grid`` argument: ``KEY=V1,V2,...`` or ``KEY=START:STOP:COUNT``.

    Values of a list are read as TOML values like ``--set`` reads them (``2``, ``1.5``,
    ``true``, ``"text"``, ``[0, 1]``), falling back to the bare text; commas inside brackets,
    braces and quotes do not split. A range is ``COUNT`` evenly spaced numbers from ``START`` to
    ``STOP`` inclusive (integers when ``START``, ``STOP`` and the step are integers). Raises
    :class:`SweepError` for an empty key or value, a bad range or repeated values.
    """
    key, sep, values_text = text.partition("=")
    key = key.strip()
    values_text = values_text.strip()
    if not sep or not key:
        raise SweepError(f"--grid {text}: expected KEY=V1,V2,... or KEY=START:STOP:COUNT")
    if not values_text:
        raise SweepError(f"--grid {text}: expected at least one value after '=', got none")
    items = _split_values(values_text)
    if len(items) == 1 and items[0].count(":") == 2 and not any(c in items[0] for c in "[{\"'"):
        values = _linspace(key, items[0])
    else:
        if any(not item for item in items):
            raise SweepError(
                f"--grid {text}: expected non-empty values separated by commas, got an empty value"
            )
        values = [_toml_value(item) for item in items]
    _check_values(key, values, f"--grid {text}")
    return key, values


def _check_values(key: str, values: Sequence[Any], where: str) -> None:
    if not key or not isinstance(key, str):
        raise SweepError(f"{where}: expected a dotted scenario key, got {key!r}")
    if key.strip() == "seed":
        raise SweepError(f"{where}: the seed is swept with seeds (--seeds), not in the grid")
    if len(values) == 0:
        raise SweepError(f"{where}: expected a non-empty list of values, got none")
    seen: list[str] = []
    for value in values:
        try:
            canon = _canonical(value)
        except (TypeError, ValueError):
            raise SweepError(
                f"{where}: expected TOML-like values (numbers, booleans, strings, arrays, "
                f"tables), got {value!r}"
            ) from None
        if canon in seen:
            raise SweepError(f"{where}: expected distinct values, got {value!r} twice")
        seen.append(canon)


def parse_seeds(text: str) -> list[int]:
    """Seeds ``"0-9"``, ``"3"``, ``"0,2,5"`` or ``"0-4,10"``: sorted, without repeats.

    Each seed is an integer in [0, 2**32 - 1]; a range ``a-b`` needs ``a <= b``. Raises
    :class:`SweepError` otherwise.
    """
    seeds: set[int] = set()
    items = [p.strip() for p in str(text).split(",")]
    if not str(text).strip():
        raise SweepError("--seeds: expected seeds such as 0-9, 3, 0,2,5 or 0-4,10, got ''")
    for item in items:
        lo_text, dash, hi_text = item.partition("-")
        try:
            lo = int(lo_text.strip())
            hi = int(hi_text.strip()) if dash else lo
        except ValueError:
            raise SweepError(
                f"--seeds {text}: expected integers or ranges a-b such as 0-9, got {item!r}"
            ) from None
        if not (0 <= lo <= _SEED_MAX and 0 <= hi <= _SEED_MAX):
            raise SweepError(f"--seeds {text}: expected seeds in [0, {_SEED_MAX}], got {item!r}")
        if hi < lo:
            raise SweepError(
                f"--seeds {text}: expected a range a-b with a <= b, got the empty range {item!r}"
            )
        seeds.update(range(lo, hi + 1))
    return sorted(seeds)


def _check_seeds(seeds: Iterable[int]) -> list[int]:
    out: set[int] = set()
    for seed in seeds:
        if hasattr(seed, "item"):
            seed = seed.item()
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= _SEED_MAX:
            raise SweepError(f"seeds: expected integers in [0, {_SEED_MAX}], got {seed!r}")
        out.add(seed)
    if not out:
        raise SweepError("seeds: expected at least one seed, got none")
    return sorted(out)


# --------------------------------------------------------------------------------------------
# Cells and their scenarios
# --------------------------------------------------------------------------------------------


def _canonical(value: Any) -> str:
    """A value's identity in results.jsonl (JSON text; 1 and 1.0 differ as in TOML)."""
    return json.dumps(json_ready(value), sort_keys=True, allow_nan=False)


def _toml_text(value: Any) -> str:
    """``value`` written as a TOML value, for an override ``key=<text>``."""
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_text(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return (
            "{"
            + ", ".join(f"{json.dumps(str(k))} = {_toml_text(v)}" for k, v in value.items())
            + "}"
        )
    raise SweepError(
        f"grid: expected TOML-like values (numbers, booleans, strings, arrays, "
        f"tables), got {value!r}"
    )


def _overrides(cell: Mapping[str, Any]) -> list[str]:
    return [f"{key}={_toml_text(value)}" for key, value in cell.items()]


def _relabel(err: ScenarioError, base: Scenario, label: str) -> ScenarioError:
    """The error of an override, named after the --grid value that caused it."""
    new = ScenarioError(f"{base.source} ({label})", err.key, err.expected, err.got, err.line)
    new.related = err.related
    return new


@dataclass(frozen=True)
class _StartCheckWorld:
    """What :func:`apf_mj.runner.check_start` reads of a world, without compiling obstacles."""

    handles: Any
    obstacle_xy: Any
    obstacle_radius_m: Any


def _check_starts(base: Scenario, cells: Sequence[dict], scenarios: Sequence[Scenario]) -> None:
    """Reject a cell whose start footprint overlaps an obstacle, before any run.

    The footprint comes from the robot's own model (compiled alone: 5 ms, where the whole world
    takes 60 ms), which is the root of every world built for it.
    """
    import mujoco
    import numpy as np

    from apf_mj import names
    from apf_mj.robot import robot_handles
    from apf_mj.runner import check_start
    from apf_mj.scene import obstacle_effective_radius_m

    handles: dict[str, Any] = {}
    for cell, scenario in zip(cells, scenarios, strict=True):
        if scenario.robot not in handles:
            model = mujoco.MjModel.from_xml_path(str(names.robot_model_path(scenario.robot)))
            handles[scenario.robot] = robot_handles(model)
        obstacles = scenario.obstacles
        stand_in = _StartCheckWorld(
            handles[scenario.robot],
            np.array([[o.x_m, o.y_m] for o in obstacles], dtype=float).reshape(-1, 2),
            np.array([obstacle_effective_radius_m(o.radius_m) for o in obstacles], dtype=float),
        )
        try:
            check_start(scenario, stand_in)  # type: ignore[arg-type]
        except ScenarioError as err:
            if not cell:
                raise
            raise _relabel(err, base, "--grid " + " ".join(_overrides(cell))) from None


def _normalise_grid(grid: Mapping[str, Sequence[Any]] | None) -> dict[str, list[Any]]:
    if grid is None:
        return {}
    if not isinstance(grid, Mapping):
        raise SweepError(f"grid: expected a dict of key -> list of values, got {grid!r}")
    out: dict[str, list[Any]] = {}
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise SweepError(f"grid: {key}: expected a list of values, got {values!r}")
        values = [v.item() if hasattr(v, "item") else v for v in values]
        _check_values(str(key), values, f"grid: {key}")
        clean = str(key).strip()
        if clean in out:
            raise SweepError(f"grid: {clean}: expected each key once, got it twice")
        out[clean] = values
    return out


def _cells(base: Scenario, grid: dict[str, list[Any]]) -> tuple[list[dict], list[Scenario]]:
    """Every cell of the grid (last key fastest) and its validated scenario."""
    for key, values in grid.items():
        for value in values:
            label = f"--grid {key}={_toml_text(value)}"
            try:
                base.replace(_overrides({key: value}))
            except ScenarioError as err:
                raise _relabel(err, base, label) from None
    cells = [dict(zip(grid, combo, strict=True)) for combo in itertools.product(*grid.values())]
    scenarios = []
    for cell in cells:
        try:
            scenarios.append(base.replace(_overrides(cell)))
        except ScenarioError as err:
            label = "--grid " + " ".join(_overrides(cell))
            raise _relabel(err, base, label) from None
    _check_starts(base, cells, scenarios)
    return cells, scenarios


# --------------------------------------------------------------------------------------------
# Running one run (in a worker)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Task:
    """One run as a worker receives it."""

    index: int
    scenario: Scenario
    fault: str | None = None
    """Test hook: ``"raise"`` makes the run raise, ``"crash"`` ends the worker process with
    ``os._exit``, ``"segfault"`` kills it with SIGSEGV."""


@dataclass(frozen=True)
class _Batch:
    """Runs a worker executes together with :func:`apf_mj.batch.run_scenarios` (one world,
    one :func:`~apf_mj.batch.batch_key`); each still gets a row of its own."""

    tasks: tuple[_Task, ...]


def _batches(tasks: Sequence[_Task], workers: int, batch: int | None) -> list[_Task | _Batch]:
    """The work units: runs that may share a batch in batches, the others alone.

    ``batch`` is the largest batch (``None``: automatic, 1: no batches). Automatic batching
    forms no batch where the compiled loop (:mod:`apf_mj.compiled`) runs, since one compiled run
    costs little more than its physics and a batch cannot beat that; without it, batches form
    only where each worker gets at least :data:`AUTO_BATCH_MIN` runs of one batch key, since a
    small batch is slower than running one by one (see ``benchmarks/bench_batch.py``), and are
    at most :data:`AUTO_BATCH_MAX` runs. No batch holds more runs than
    :func:`apf_mj.batch.batch_limit` allows for their traces' memory.
    """
    from apf_mj import compiled
    from apf_mj.batch import batch_key, batch_limit, batchable

    if (batch is not None and batch <= 1) or (batch is None and compiled.available()):
        return list(tasks)
    groups: dict[tuple, list[_Task]] = {}
    units: list[_Task | _Batch] = []
    for task in tasks:
        if task.fault is None and batchable(task.scenario):
            groups.setdefault(batch_key(task.scenario), []).append(task)
        else:
            units.append(task)
    for members in groups.values():
        share = math.ceil(len(members) / max(1, workers))
        size = min(AUTO_BATCH_MAX, share) if batch is None else batch
        size = min(size, batch_limit(members[0].scenario))  # the traces must fit in memory
        if size < (AUTO_BATCH_MIN if batch is None else 2):
            units.extend(members)
            continue
        for start in range(0, len(members), size):
            chunk = tuple(members[start:start + size])
            units.append(_Batch(chunk) if len(chunk) > 1 else chunk[0])
    return units


def _error_text(exc: BaseException) -> str:
    """The traceback's last line and where the exception was raised."""
    text = traceback.format_exception_only(type(exc), exc)[-1].strip()
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        last = frames[-1]
        text += f" (at {Path(last.filename).name}:{last.lineno} in {last.name})"
    return text


def _execute(unit: _Task | _Batch, cache: WorldCache, worlds: set[int]) -> list[dict[str, Any]]:
    """Run one task or batch with the worker's cache; one row per run. Never raises (errors
    become the row's text; a batch that raises is run again one by one, so that the error is
    the run's own)."""
    if isinstance(unit, _Task):
        return [_execute_one(unit, cache, worlds)]
    from apf_mj.batch import run_scenarios

    start = time.perf_counter()
    try:
        scenarios = [t.scenario for t in unit.tasks]
        s = scenarios[0]
        worlds.add(id(cache.get(s.robot, s.obstacles, (s.goal.x_m, s.goal.y_m),
                                s.goal.tolerance_m)))
        results = run_scenarios(scenarios, cache, batch_size=len(scenarios), min_batch=2)
    except Exception:  # noqa: BLE001 - attributed run by run below
        return [_execute_one(t, cache, worlds) for t in unit.tasks]
    total = time.perf_counter() - start
    sim = sum(r.summary["sim_time_s"] for r in results) or 1.0
    return [
        {
            "index": t.index,
            "summary": json_ready(r.summary),
            "error": None,
            "wall_time_s": total * r.summary["sim_time_s"] / sim,
            "worker": {"pid": os.getpid(), "worlds_compiled": len(worlds),
                       "batch": len(unit.tasks)},
        }
        for t, r in zip(unit.tasks, results, strict=True)
    ]


def _execute_one(task: _Task, cache: WorldCache, worlds: set[int]) -> dict[str, Any]:
    """Run one task with the worker's cache; never raises (errors become the row's text)."""
    from apf_mj.runner import run_scenario

    start = time.perf_counter()
    summary: dict[str, Any] | None = None
    error: str | None = None
    try:
        if task.fault == "crash":
            os._exit(70)
        if task.fault == "segfault":
            import faulthandler

            faulthandler.disable()  # no Python stack dump on stderr for this intended crash
            os.kill(os.getpid(), signal.SIGSEGV)
        if task.fault == "raise":
            raise RuntimeError("injected failure (test hook)")
        s = task.scenario
        world = cache.get(s.robot, s.obstacles, (s.goal.x_m, s.goal.y_m), s.goal.tolerance_m)
        worlds.add(id(world))
        summary = json_ready(run_scenario(s, cache).summary)
    except Exception as exc:  # a failing run is a row, not the end of the sweep
        error = _error_text(exc)
    return {
        "index": task.index,
        "summary": summary,
        "error": error,
        "wall_time_s": time.perf_counter() - start,
        "worker": {"pid": os.getpid(), "worlds_compiled": len(worlds)},
    }


def _worker_main(conn: multiprocessing.connection.Connection) -> None:
    """A local worker: one WorldCache, tasks in and rows out over ``conn`` until ``None``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = os.getppid()
    cache = WorldCache()
    worlds: set[int] = set()
    while True:
        try:
            # a forked sibling may hold a copy of the parent's end of the pipe, so EOF alone
            # does not tell that the parent is gone: look at the parent process too
            if not conn.poll(_PARENT_CHECK_S):
                if os.getppid() != parent:
                    return
                continue
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        conn.send(_execute(task, cache, worlds))


class _RayWorker:
    """The body of a Ray actor: one WorldCache per actor (wrapped with ``ray.remote``)."""

    def __init__(self) -> None:
        self._cache = WorldCache()
        self._worlds: set[int] = set()

    def run(self, unit: _Task | _Batch) -> list[dict[str, Any]]:
        """Run one task or batch."""
        return _execute(unit, self._cache, self._worlds)


def _crash_rows(unit: _Task | _Batch, started: float, detail: str) -> list[dict[str, Any]]:
    """A crash row for each run of ``unit`` (a batch's runs all died with its worker)."""
    tasks = unit.tasks if isinstance(unit, _Batch) else (unit,)
    return [
        {
            "index": task.index,
            "summary": None,
            "error": f"{CRASH_ERROR} ({detail})",
            "wall_time_s": time.perf_counter() - started,
            "worker": None,
        }
        for task in tasks
    ]


# --------------------------------------------------------------------------------------------
# Executors
# --------------------------------------------------------------------------------------------


def _worker_context(method: str | None) -> multiprocessing.context.BaseContext:
    """The multiprocessing context local workers start from.

    Default ``fork`` (where the platform has it): a worker starts in milliseconds with this
    module already imported, and a script or notebook calling :func:`sweep` needs no
    ``if __name__ == "__main__"`` guard. ``forkserver`` starts as fast once its server has
    imported the project (about 0.7 s, once per process) but re-imports the caller's main
    module, as ``spawn`` does (about a second per worker); both are accepted for measurements.
    A worker touches nothing of the parent but the scenario it is sent, so threads the parent
    runs (tqdm, Ray's client) do not matter to it.
    """
    if method is None:
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload(["apf_mj.sweep", "apf_mj.runner"])
    return ctx


@dataclass
class _Lane:
    process: multiprocessing.process.BaseProcess
    conn: multiprocessing.connection.Connection
    task: _Task | _Batch | None = None
    started: float = 0.0


class _LocalPool:
    """Worker processes, one run in flight each, replaced when one dies."""

    def __init__(self, workers: int, start_method: str | None = None) -> None:
        self.workers = workers
        self._ctx = _worker_context(start_method)

    def _spawn(self) -> _Lane:
        parent, child = self._ctx.Pipe(duplex=True)
        process = self._ctx.Process(
            target=_worker_main, args=(child,), daemon=True, name="apf-mj-sweep-worker"
        )
        process.start()
        child.close()
        return _Lane(process, parent)

    @staticmethod
    def _close(lane: _Lane, kill: bool = False) -> None:
        if kill and lane.process.is_alive():
            lane.process.kill()
        else:
            try:
                lane.conn.send(None)
            except (OSError, ValueError):
                pass
        lane.process.join(timeout=5)
        if lane.process.is_alive():
            lane.process.kill()
            lane.process.join()
        lane.conn.close()

    def run(
        self, tasks: Iterable[_Task | _Batch], on_row: Callable[[dict[str, Any]], None]
    ) -> None:
        """Run ``tasks``, calling ``on_row`` with each finished row in completion order."""
        pending = deque(tasks)
        lanes: list[_Lane] = []
        try:
            for _ in range(min(self.workers, len(pending))):
                lanes.append(self._spawn())
            for lane in lanes:
                self._assign(lane, pending)
            while any(lane.task is not None for lane in lanes):
                busy = [lane for lane in lanes if lane.task is not None]
                waitables: list[Any] = [lane.conn for lane in busy]
                waitables += [lane.process.sentinel for lane in busy]
                ready = multiprocessing.connection.wait(waitables)
                for i, lane in enumerate(lanes):
                    if lane.task is None:
                        continue
                    if lane.conn in ready or lane.process.sentinel in ready:
                        row = self._collect(lane)
                        if row is None:  # the worker died with this task
                            lane.process.join(timeout=5)
                            code = lane.process.exitcode
                            for crash in _crash_rows(lane.task, lane.started,
                                                     f"exit code {code}"):
                                on_row(crash)
                            lane.task = None
                            self._close(lane, kill=True)
                            if not pending:
                                continue
                            lane = lanes[i] = self._spawn()
                        else:
                            lane.task = None
                            for one in row:
                                on_row(one)
                        self._assign(lane, pending)
        finally:
            for lane in lanes:
                if lane.conn.closed:
                    continue
                self._close(lane, kill=lane.task is not None)

    @staticmethod
    def _collect(lane: _Lane) -> list[dict[str, Any]] | None:
        """The row a ready lane sent, or None if its worker died before sending it."""
        try:
            if lane.conn.poll() or lane.process.is_alive():
                return lane.conn.recv()
        except (EOFError, OSError):
            pass
        return None

    @staticmethod
    def _assign(lane: _Lane, pending: deque[_Task | _Batch]) -> None:
        if pending and lane.task is None:
            task = pending.popleft()
            lane.task = task
            lane.started = time.perf_counter()
            try:
                lane.conn.send(task)
            except OSError:
                pass  # the worker is already gone: its sentinel reports the task as crashed


def _ray_module() -> Any:
    try:
        import ray
    except ImportError:
        raise SweepError(
            "--backend ray: expected Ray to be installed (pip install "
            "'apf-mj[ray]'), got no module named 'ray'"
        ) from None
    return ray


def _check_ray_address(address: str) -> None:
    """A quick TCP check of ``host:port`` (or ``ray://host:port``) before ``ray.init``."""
    if address in ("auto", "local"):
        return
    target = address.split("://", 1)[1] if "://" in address else address
    host, sep, port_text = target.rpartition(":")
    if not sep or not host or not port_text.isdigit():
        raise SweepError(
            f"--ray-address: expected HOST:PORT, ray://HOST:PORT or auto, got {address!r}"
        )
    try:
        with socket.create_connection(
            (host.strip("[]"), int(port_text)), timeout=_RAY_CONNECT_TIMEOUT_S
        ):
            pass
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise SweepError(
            f"--ray-address: expected a reachable Ray cluster, got no answer at "
            f"{address} ({reason})"
        ) from None


class _RayPool:
    """Ray actors (one WorldCache each), one run in flight per actor."""

    def __init__(self, workers: int | None, address: str | None) -> None:
        ray = _ray_module()
        self._ray = ray
        self._owned = False
        if not ray.is_initialized():
            import logging

            if address is not None:
                try:
                    ray.init(address=address, log_to_driver=False, logging_level=logging.WARNING)
                except Exception as err:  # noqa: BLE001 - Ray raises several kinds
                    raise SweepError(
                        f"--ray-address: expected a Ray cluster at {address}, got "
                        f"{type(err).__name__}: {str(err).splitlines()[0]}"
                    ) from None
            else:
                ray.init(
                    num_cpus=workers or os.cpu_count() or 1,
                    include_dashboard=False,
                    log_to_driver=False,
                    logging_level=logging.WARNING,
                )
            self._owned = True
        # one actor per CPU at most: an actor that cannot be placed would hold its runs forever
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self.workers = cpus if workers is None else min(workers, cpus)

    def shutdown(self) -> None:
        """Stop the Ray instance if this pool started it."""
        if self._owned:
            self._ray.shutdown()
            self._owned = False

    def run(
        self, tasks: Iterable[_Task | _Batch], on_row: Callable[[dict[str, Any]], None]
    ) -> None:
        """Run ``tasks``, calling ``on_row`` with each finished row in completion order."""
        ray = self._ray
        from ray.exceptions import RayActorError, RayError

        actor_cls = ray.remote(num_cpus=1, max_restarts=0)(_RayWorker)
        pending = deque(tasks)
        actors = [actor_cls.remote() for _ in range(min(self.workers, len(pending)))]
        in_flight: dict[Any, tuple[int, _Task | _Batch, float]] = {}

        def assign(slot: int) -> None:
            if pending:
                task = pending.popleft()
                in_flight[actors[slot].run.remote(task)] = (slot, task, time.perf_counter())

        try:
            for slot in range(len(actors)):
                assign(slot)
            while in_flight:
                done, _ = ray.wait(list(in_flight), num_returns=1)
                for ref in done:
                    slot, task, started = in_flight.pop(ref)
                    try:
                        row = ray.get(ref)
                    except RayActorError as err:  # the actor's process died with this run
                        for crash in _crash_rows(task, started, f"Ray {type(err).__name__}"):
                            on_row(crash)
                        ray.kill(actors[slot])
                        actors[slot] = actor_cls.remote()
                    except RayError as err:  # Ray could not run it (the actor lives on)
                        for crash in _crash_rows(task, started, ""):
                            crash["error"] = f"{type(err).__name__}: {str(err).splitlines()[0]}"
                            on_row(crash)
                    else:
                        for one in row:
                            on_row(one)
                    assign(slot)
        finally:
            for actor in actors:
                ray.kill(actor)


# --------------------------------------------------------------------------------------------
# Result files
# --------------------------------------------------------------------------------------------


def _definition(
    base: Scenario, grid: dict[str, list[Any]], seeds: list[int], scenario_path: str | None
) -> dict[str, Any]:
    return json_ready(
        {
            "version": 1,
            "scenario_path": scenario_path if scenario_path is not None else base.source,
            "scenario": base.to_dict(),
            "grid": grid,
            "seeds": seeds,
        }
    )


def _check_definition(out: Path, definition: dict[str, Any]) -> None:
    """Refuse a folder that holds another sweep (read-only; nothing is written)."""
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out: expected a folder, got the file {str(out)!r}")
    path = out / DEFINITION_FILE
    if not path.exists():
        if (out / RESULTS_FILE).exists():
            raise SweepError(
                f"--out {out}: {RESULTS_FILE} exists without {DEFINITION_FILE}; "
                f"expected a folder of one sweep (use another --out)"
            )
        return
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise SweepError(
            f"--out {out}: expected a readable {DEFINITION_FILE}, got {type(err).__name__}"
        ) from None
    new = json.loads(json.dumps(definition))
    for part in ("scenario", "grid", "seeds"):
        if not isinstance(old, dict) or old.get(part) != new[part]:
            raise SweepError(
                f"--out {out}: {DEFINITION_FILE} describes a different sweep (its "
                f"{part} differs); expected the same sweep to resume, or use "
                f"another --out"
            )


def _row_key(cell: Mapping[str, Any], seed: int) -> tuple[str, int]:
    return _canonical(dict(cell)), seed


def _read_rows(path: Path) -> tuple[list[dict[str, Any]], bool]:
    """Valid rows of a results file and whether the file needs rewriting (partial lines)."""
    if not path.exists():
        return [], False
    data = path.read_bytes()
    rows: list[dict[str, Any]] = []
    seen: set[tuple[str, int]] = set()
    dirty = bool(data) and not data.endswith(b"\n")
    for line in data.split(b"\n"):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except ValueError:
            dirty = True
            continue
        ok = (
            isinstance(row, dict)
            and isinstance(row.get("cell"), dict)
            and isinstance(row.get("seed"), int)
            and (isinstance(row.get("summary"), dict) or isinstance(row.get("error"), str))
        )
        if not ok:
            dirty = True
            continue
        key = _row_key(row["cell"], row["seed"])
        if key in seen:
            dirty = True
            continue
        seen.add(key)
        rows.append(row)
    return rows, dirty


def _line(row: Mapping[str, Any]) -> bytes:
    return (json.dumps(json_ready(dict(row)), allow_nan=False) + "\n").encode("utf-8")


class _RowWriter:
    """Appends one line per row: one ``write`` call, then ``fsync``."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def write(self, row: Mapping[str, Any]) -> None:
        data = _line(row)
        written = os.write(self._fd, data)
        while written < len(data):  # a short write (disk nearly full): finish the line
            written += os.write(self._fd, data[written:])
        os.fsync(self._fd)

    def close(self) -> None:
        os.close(self._fd)


# --------------------------------------------------------------------------------------------
# The sweep
# --------------------------------------------------------------------------------------------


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
    batch: int | None = None,
) -> Any:
    """Run ``scenario`` for every cell of ``grid`` and every seed; return the rows.

    ``scenario`` is a scenario file or a :class:`~apf_mj.scenario.Scenario`. ``grid`` maps
    dotted scenario keys (as ``--set`` takes them, e.g. ``"controller.k_att"``) to lists of
    values; None or ``{}`` sweeps the seeds only. ``out`` is a folder for ``results.jsonl``,
    ``sweep.json`` and ``sweep.png`` (None: no files); a folder holding part of the same sweep
    is resumed. ``workers`` defaults to ``os.cpu_count()`` (on a Ray cluster, its CPUs).
    ``backend`` is ``"local"`` (worker processes) or ``"ray"`` (a local Ray instance, or the
    cluster at ``ray_address``). ``progress(done, total, eta_s)`` is called as runs finish.
    ``batch`` is the largest number of runs a worker runs together in lock-step
    (:mod:`apf_mj.batch`, bit-identical results): ``None`` decides (none where the compiled
    loop runs; without it, batches of :data:`AUTO_BATCH_MIN` to :data:`AUTO_BATCH_MAX` runs
    where every worker gets that many batchable runs of one world, else none), ``1`` turns
    batching off.

    Returns a pandas DataFrame when pandas is importable, else a list of dicts, sorted by
    (cell index, seed): one row per run with ``cell_index``, the cell's keys, ``seed``,
    :data:`SUMMARY_COLUMNS` (None where the run raised), ``failure`` (its code), ``error``,
    ``wall_time_s`` and ``summary`` (the full summary.json dict). Raises
    :class:`~apf_mj.scenario.ScenarioError` for a grid value the scenario rejects and
    :class:`SweepError` for other invalid input, before any run.
    """
    rows = _sweep(scenario, grid, seeds, out, workers, backend, ray_address, progress,
                  batch=batch)
    return _as_frame(rows)


def _sweep(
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
    faults: Mapping[tuple[int, int], str] | None = None,
    start_method: str | None = None,
    stats: dict[str, Any] | None = None,
    batch: int | None = None,
) -> list[dict[str, Any]]:
    """:func:`sweep` returning the list of row dicts (``cell_index``, ``cell``, ``seed``,
    ``summary``, ``error``, ``wall_time_s``, ``worker``).

    Internal options: ``faults`` maps (cell index, seed) to ``"raise"``, ``"crash"`` or
    ``"segfault"`` (the tests' failing runs, see :class:`_Task`); ``start_method`` is the local
    workers' multiprocessing start method; ``stats`` (a dict) receives ``runs_done`` (runs
    executed now), ``runs_skipped``, ``wall_s`` and ``workers``.
    """
    if isinstance(scenario, Scenario):
        base = scenario
    else:
        scenario_path = scenario_path or os.fspath(scenario)
        base = load_scenario(scenario)
    clean_grid = _normalise_grid(grid)
    seed_list = _check_seeds(seeds)
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise SweepError(f"--workers: expected an integer >= 1, got {workers!r}")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise SweepError(f"--batch: expected an integer >= 1, got {batch!r}")
    if backend not in BACKENDS:
        raise SweepError(f"--backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    if ray_address is not None and backend != "ray":
        raise SweepError("--ray-address: expected --backend ray with it, got --backend local")
    cells, cell_scenarios = _cells(base, clean_grid)
    definition = _definition(base, clean_grid, seed_list, scenario_path)
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        _check_definition(out_dir, definition)
    if backend == "ray":
        _ray_module()
        if ray_address is not None:
            _check_ray_address(ray_address)

    runs = [(ci, seed) for ci in range(len(cells)) for seed in seed_list]
    index_of = {_row_key(cells[ci], seed): i for i, (ci, seed) in enumerate(runs)}
    pool: _LocalPool | _RayPool
    if backend == "ray":
        pool = _RayPool(workers, ray_address)
    else:
        pool = _LocalPool(workers or os.cpu_count() or 1, start_method)
    started = time.perf_counter()
    try:
        finished: dict[int, dict[str, Any]] = {}
        writer: _RowWriter | None = None
        if out_dir is not None:
            out_dir = prepare_output_dir(out_dir)
            results = out_dir / RESULTS_FILE
            old_rows, dirty = _read_rows(results)
            # a run whose worker died is redone on resume (the death may have been the machine's:
            # a kill, memory); a run that raised is final, it would raise again
            kept = [r for r in old_rows if not str(r.get("error") or "").startswith(CRASH_ERROR)]
            if len(kept) != len(old_rows):
                old_rows, dirty = kept, True
            for row in old_rows:
                i = index_of.get(_row_key(row["cell"], row["seed"]))
                if i is not None:
                    finished[i] = row
            if dirty:  # drop the partial line so that appended lines stay lines
                write_text_atomic(results, b"".join(_line(r) for r in old_rows).decode())
            write_json_atomic(out_dir / DEFINITION_FILE, definition)
            writer = _RowWriter(results)
        skipped = len(finished)
        total = len(runs)
        tasks = [
            _Task(
                i,
                dataclasses.replace(cell_scenarios[ci], seed=seed),
                (faults or {}).get((ci, seed)),
            )
            for i, (ci, seed) in enumerate(runs)
            if i not in finished
        ]
        if progress is not None:
            progress(skipped, total, None)
        done_now = 0

        def on_row(result: dict[str, Any]) -> None:
            nonlocal done_now
            ci, seed = runs[result["index"]]
            row = _file_row(cells[ci], seed, result)
            if writer is not None:
                writer.write(row)
            finished[result["index"]] = row
            done_now += 1
            if progress is not None:
                elapsed = time.perf_counter() - started
                left = total - skipped - done_now
                progress(skipped + done_now, total, elapsed / done_now * left)

        try:
            pool.run(_batches(tasks, pool.workers, batch), on_row)
        finally:
            if writer is not None:
                writer.close()
    finally:
        if isinstance(pool, _RayPool):
            pool.shutdown()
    rows = []
    for i, (ci, seed) in enumerate(runs):
        row = dict(finished[i])
        rows.append({"cell_index": ci, **row, "cell": dict(cells[ci]), "seed": seed})
    if out_dir is not None:
        plot_sweep(rows, clean_grid, out_dir / PLOT_FILE, title=base.name)
    if stats is not None:
        stats.update(
            runs_done=done_now,
            runs_skipped=skipped,
            wall_s=time.perf_counter() - started,
            workers=pool.workers,
        )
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


# --------------------------------------------------------------------------------------------
# Statistics, table, figure
# --------------------------------------------------------------------------------------------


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


def _value_text(value: Any) -> str:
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
                *(_value_text(s["cell"][k]) for k in keys),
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


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _pool(stats: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> dict[tuple, dict]:
    """Pass counts and goal errors pooled over every key but ``keys``."""
    pooled: dict[tuple, dict] = {}
    for s in stats:
        k = tuple(_canonical(s["cell"][key]) for key in keys)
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
    head = f"{title}: " if title else ""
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
                e = pooled.get((_canonical(vy), _canonical(vx)))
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
        ax.set_xticks(range(len(xs)), [_value_text(v) for v in xs])
        ax.set_yticks(range(len(ys)), [_value_text(v) for v in ys])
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
            pooled[(_canonical(v),)]["passed"] / pooled[(_canonical(v),)]["runs"] for v in values
        ]
        goal = [
            float(np.median(pooled[(_canonical(v),)]["goal"]))
            if pooled[(_canonical(v),)]["goal"]
            else np.nan
            for v in values
        ]
        ax = fig.add_subplot(1, 1, 1)
        ax.plot(xs, rates, "o-", color="tab:green", lw=2, label="success rate")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("success rate (passed / runs)", color="tab:green")
        ax.set_xlabel(key)
        if not numeric or len(values) <= 12:
            ax.set_xticks(xs, [_value_text(v) for v in values])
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
        errors = [r["summary"]["final_goal_error_m"] if r["summary"] else np.nan for r in rows]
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
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_bytes(buffer.getvalue())
    os.replace(tmp, target)


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------


def _grid_type(text: str) -> tuple[str, list[Any]]:
    try:
        return parse_grid_arg(text)
    except SweepError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _seeds_type(text: str) -> list[int]:
    try:
        return parse_seeds(text)
    except SweepError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _positive_int_type(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return value


def add_sweep_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add ``apf-mj sweep`` to the ``apf-mj`` sub-parsers; returns its parser."""
    p = subparsers.add_parser(
        "sweep",
        help="run a scenario over a grid of values and noise seeds, in parallel",
        description="Run a scenario for every grid cell and seed; write results.jsonl (resumed "
        "when run again), sweep.json and sweep.png, and print a table per cell.",
    )
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        type=_grid_type,
        metavar="KEY=V1,V2,...|KEY=START:STOP:COUNT",
        help="a swept key with its values, or COUNT values from START to STOP; "
        "repeatable (cells are every combination)",
    )
    p.add_argument(
        "--seeds",
        default=parse_seeds("0-9"),
        type=_seeds_type,
        metavar="SEEDS",
        help="noise seeds, e.g. 0-9, 3, 0,2,5 or 0-4,10 (default 0-9)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key for every run, repeatable",
    )
    p.add_argument("--out", required=True, help="output folder (resumed if it holds the sweep)")
    p.add_argument(
        "--workers", type=_positive_int_type, default=None,
        help="parallel runs (default: the CPU count)",
    )
    p.add_argument(
        "--batch",
        type=_positive_int_type,
        default=None,
        metavar="N",
        help="run up to N runs of one world together in each worker, bit-identical to one by "
        "one (default: none where the compiled loop runs, else batches of "
        f"{AUTO_BATCH_MIN}-{AUTO_BATCH_MAX} where each worker gets that many; 1: off)",
    )
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local worker processes (default) or Ray",
    )
    p.add_argument(
        "--ray-address",
        default=None,
        metavar="ADDR",
        help="Ray cluster to use with --backend ray (default: a local instance)",
    )
    return p


def _progress_bar() -> tuple[ProgressFn, Callable[[], None]]:
    """A tqdm bar on stderr (off when stderr is not a terminal): its callback and its close."""
    from tqdm import tqdm

    bars: list[Any] = []

    def update(done: int, total: int, eta_s: float | None) -> None:
        if not bars:
            bars.append(
                tqdm(
                    total=total,
                    initial=done,
                    desc="sweep",
                    unit="run",
                    file=sys.stderr,
                    mininterval=0.5,
                    leave=False,
                    disable=not sys.stderr.isatty(),
                    dynamic_ncols=True,
                )
            )
        bar = bars[0]
        bar.update(done - bar.n)
        if eta_s is not None:
            bar.set_postfix_str(f"{eta_s:.0f} s left", refresh=False)

    def close() -> None:
        for bar in bars:
            bar.close()

    return update, close


def sweep_command(args: argparse.Namespace, echo: Callable[[str], None]) -> int:
    """``apf-mj sweep``: validate, run (resuming), write the files, hand the table to ``echo``.

    Exit status: 0 when every run completed (whether or not it reached its goal), 1 when a run
    raised or its worker crashed; invalid input raises (exit status 2 through the CLI).
    """
    from apf_mj.errors import UsageError

    grid: dict[str, list[Any]] = {}
    for key, values in args.grid:
        if key in grid:
            raise UsageError(f"apf-mj sweep: --grid {key}: expected each key once, got it twice")
        grid[key] = values
    base = load_scenario(args.scenario, args.overrides)
    update, close = _progress_bar()
    try:
        rows = _sweep(
            base,
            grid,
            args.seeds,
            args.out,
            args.workers,
            args.backend,
            args.ray_address,
            update,
            scenario_path=args.scenario,
            batch=args.batch,
        )
    except SweepError as err:
        raise UsageError(f"apf-mj sweep: {err}") from None
    finally:
        close()
    echo(format_table(cell_stats(rows)))
    out = Path(args.out)
    errors = sum(1 for r in rows if r["error"] is not None)
    passed = sum(1 for r in rows if r["summary"] is not None and r["summary"].get("passed"))
    echo(
        f"{len(rows)} runs, {passed} passed, {errors} errors -> {out / RESULTS_FILE}, "
        f"{out / PLOT_FILE}"
    )
    return 1 if errors else 0


class _CallableModule(types.ModuleType):
    """Lets ``apf_mj.sweep(...)`` call :func:`sweep` while ``apf_mj.sweep`` stays this module."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
