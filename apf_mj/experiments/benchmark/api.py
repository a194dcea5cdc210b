"""The benchmark itself: :func:`benchmark` (Python; ``apf-mj benchmark`` is
:func:`apf_mj.cli.benchmark.benchmark_command`).

Every world x controller x seed is one run, executed by the sweeps' machinery
(:func:`apf_mj.experiments.sweep.execute.run_tasks`: local workers or Ray, one line of
``results.jsonl`` per run as it finishes, a killed benchmark resumed); then the leaderboard is
written.
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from apf_mj.errors import UsageError
from apf_mj.experiments.benchmark.plan import (
    DEFINITION_FILE,
    BenchRun,
    Param,
    check_controllers,
    check_map,
    check_robot,
    collect_worlds,
    definition,
    params_of,
    parse_controllers,
    parse_families,
    parse_params,
    plan_runs,
    row_key_of,
    run_key,
)
from apf_mj.experiments.benchmark.report import (
    LEADERBOARD_PLOT,
    plot_leaderboard,
    worst_failures,
    write_leaderboard,
    write_stills,
)
from apf_mj.experiments.benchmark.score import leaderboard_rows
from apf_mj.experiments.sweep.execute import ProgressFn, check_backend, check_pool, run_tasks
from apf_mj.experiments.sweep.grid import check_seeds
from apf_mj.experiments.sweep.store import check_definition
from apf_mj.lock import output_lock

__all__ = ["benchmark", "command_line"]


def _row(run: BenchRun, out_dir: Path, map_source: str, result: Mapping[str, Any],
         params: Sequence[Param]) -> dict[str, Any]:
    row = {
        "family": run.family,
        "world": run.world,
        "controller": run.controller,
        "seed": run.seed,
        "robot": run.robot,
        "map": map_source,
        "world_file": os.path.relpath(run.path, out_dir),
        "difficulty": run.difficulty,
        "summary": result["summary"],
        "error": result["error"],
        "wall_time_s": result["wall_time_s"],
    }
    overrides = params_of(params, run.controller)
    if overrides:  # the controller's parameters, as the scenario overrides that set them
        row["params"] = overrides
    return row


def command_line(families: Sequence[str], controllers: Sequence[str], worlds: int,
                 seeds: Sequence[int], out: str | os.PathLike[str], map_source: str,
                 first: int = 0, params: Sequence[Param] = (), robot: str | None = None
                 ) -> str:
    """The ``apf-mj benchmark`` command of these arguments (``robot``: a name or a file's
    absolute path)."""
    words = ["apf-mj", "benchmark", ",".join(families), "--controllers", ",".join(controllers),
             "--worlds", str(worlds), "--seeds", ",".join(str(s) for s in seeds),
             "--out", os.fspath(out)]
    if map_source != "known":
        words += ["--map", map_source]
    if first:
        words += ["--first", str(first)]
    if robot is not None:
        words += ["--robot", robot]
    for p in params:
        words += ["--set", p.text]
    return shlex.join(words)


def benchmark(
    families: str | Sequence[str],
    controllers: str | Sequence[str],
    worlds: int = 25,
    seeds: Sequence[int] = (0, 1),
    out: str | os.PathLike[str] = "benchmark",
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    progress: ProgressFn | None = None,
    map_source: str = "known",
    stills: int = 6,
    first: int = 0,
    params: Sequence[str] = (),
    robot: str | os.PathLike[str] | None = None,
) -> list[dict[str, Any]]:
    """Run every world of ``families`` with every controller and seed; write ``results.jsonl``,
    ``benchmark.json``, ``leaderboard.md``, ``leaderboard.png`` and ``failures/`` into ``out``;
    return the rows in run order (family, world, controller, seed).

    ``families``: built-in family names (:data:`apf_mj.experiments.worlds.FAMILIES`) or folders of
    scenario files, as a list or comma-separated; ``controllers`` likewise (registered names or
    ``module:Class``); ``worlds`` per family (a folder gives at most that many of its files);
    ``map_source``: ``"known"`` or ``"sensed"`` (the lidar on, no map); ``stills``: how many of
    the worst failures are rerun with their plots; ``first``: the index of each family's first
    world (worlds not seen before: say 1000); ``params``: ``NAME.key=value`` texts, each a
    parameter of the controller NAME (one of ``controllers``), its value read as an override's
    (``["apf_force.k_att=2"]``), checked as a scenario file's ``[controller]`` keys are. A
    folder family's file keeps its own ``[controller]`` keys for the kind it names, and
    ``params`` come after them. ``robot``: the robot every world is for (a built-in or
    registered name, or an MJCF file relative to the current folder; None: each family's own
    robots in turn, a folder's files their own); the generated worlds are sized to it, a
    folder's files run on it, and a folder holding the benchmark for another robot is
    refused. A folder holding part of the same benchmark is resumed.
    Raises :class:`~apf_mj.errors.UsageError` (or a
    :class:`~apf_mj.experiments.scenario.ScenarioError`) for invalid input before any run,
    :class:`~apf_mj.errors.FolderInUseError` for a folder another process is writing (the
    folder is locked while the benchmark writes it) and :class:`~apf_mj.errors.OutputWriteError`
    for an output the system cannot write (the rows written before it kept for a resume).
    """
    fams = parse_families(families if isinstance(families, str) else ",".join(families))
    ctrls = parse_controllers(controllers if isinstance(controllers, str)
                              else ",".join(controllers))
    sets = parse_params(params, ctrls)
    for name, value, least in (("worlds", worlds, 1), ("first", first, 0), ("stills", stills, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise UsageError.about(name, "expected an integer >= {least}, got {got!r}",
                                   least=least, got=value)
    seed_list = check_seeds(seeds)
    check_pool(workers, backend)
    check_map(map_source)
    model = check_robot(robot)
    found, digest = collect_worlds(fams, worlds, first, model)
    if not found:
        raise UsageError.about("first", "expected worlds from there on, got none (a folder "
                               "holds fewer files)", value=first)
    check_controllers(ctrls, found[0][1], sets, map_source)
    spec = definition(fams, ctrls, worlds, seed_list, map_source, digest, first, sets, model)
    check_backend(Path(out), spec, backend, ray_address, DEFINITION_FILE)
    with output_lock(out) as staging:  # one writer per folder, from the worlds to the stills
        check_definition(staging, spec, DEFINITION_FILE)  # again, now that it is ours
        runs, scenarios = plan_runs(found, ctrls, seed_list, staging, map_source, sets)
        finished, _ = run_tasks(
            scenarios, [run_key(r) for r in runs],
            lambda i, result: _row(runs[i], staging, map_source, result, sets),
            out_dir=staging, definition=spec, workers=workers, backend=backend,
            ray_address=ray_address, progress=progress, key_of=row_key_of,
            file=DEFINITION_FILE,
        )
        rows = [finished[i] for i in range(len(runs))]
        table = leaderboard_rows(rows)
        failures = worst_failures(rows, stills)
        plot_leaderboard(table, staging / LEADERBOARD_PLOT)
        write_leaderboard(staging, rows, table,
                          command_line(fams, ctrls, worlds, seed_list, out, map_source, first,
                                       sets, None if model is None else model.name),
                          failures)
        write_stills(staging, failures)  # last: the table stands even if a rerun goes wrong
    return rows
