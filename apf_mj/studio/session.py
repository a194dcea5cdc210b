"""The studio's engine, without a page: :class:`StudioSession`.

A session holds the scenario, its compiled world (for drawing and for checking a start), the
keys it offers (:func:`~apf_mj.studio.keys.studio_keys`) and two
:class:`~apf_mj.studio.jobs.JobQueue`: one for fans and sweeps on a kept
:class:`~apf_mj.experiments.sweep.local.LocalPool` of ``workers`` (the sweeps' pool, whose
workers keep their world caches from one batch to the next), one for a run's files on a worker
of its own. A page never waits for a run: it asks, and its callbacks come later.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.sweep.grid import canonical, cell_overrides
from apf_mj.experiments.sweep.local import LocalPool
from apf_mj.io import json_ready
from apf_mj.sim.scene import WorldCache
from apf_mj.studio.jobs import DoneCallback, FanJob, Job, JobQueue, RunCallback, RunJob, SweepJob
from apf_mj.studio.keys import StudioKey, studio_keys
from apf_mj.studio.runfiles import run_folder_name

__all__ = ["FanJob", "Job", "RunJob", "StudioSession", "SweepJob"]


class StudioSession:
    """The scenario, its world, its keys, the pools and the threads that feed them.

    ``out_dir`` receives ``runs/`` and ``sweeps/``; ``workers`` is the fans' and sweeps'
    pool's size. The pools' workers start here, before any server thread, and end with
    :meth:`close`.
    """

    def __init__(self, scenario: Scenario, out_dir: str | Path, workers: int = 2,
                 start_method: str | None = None, *, scenario_path: str | None = None,
                 controller: str | None = None, seeds: int = 8) -> None:
        from apf_mj.sim.simulation import robot_info

        self.base = scenario
        self.out_dir = Path(out_dir)
        self.seeds = seeds
        """How many seeds a page's fan starts with."""
        self.scenario_path = scenario_path
        """The scenario's file as it was given (for ``sweep.json``; None: its source)."""
        self.controller = controller
        """The controller it was loaded with (a name or an import path), recorded in
        ``sweep.json`` so that ``apf-mj sweep`` resumes a studio sweep given the same."""
        for sub in ("runs", "sweeps"):
            (self.out_dir / sub).mkdir(parents=True, exist_ok=True)
        self.cache = WorldCache()
        s = scenario
        self.world = self.cache.get(s.robot_model, s.obstacles, (s.goal.x_m, s.goal.y_m),
                                    s.goal.tolerance_m)
        self.robot = robot_info(self.world)
        self.keys: list[StudioKey] = studio_keys(scenario, self.robot)
        self.pool = LocalPool(workers, start_method, keep=True)
        self.pool.start()
        self._queue = JobQueue(self.pool, "apf-mj-studio")
        # a run's files (a video takes minutes) have a worker and a thread of their own, so
        # that fans and sweeps never wait for them
        files_pool = LocalPool(1, start_method, keep=True)
        files_pool.start()
        self._files = JobQueue(files_pool, "apf-mj-studio-files")
        self.submitted = 0
        """Jobs submitted so far (a value refused by validation submits none)."""

    # --- settings ---------------------------------------------------------------------------

    def key(self, name: str) -> StudioKey:
        """The offered key ``name`` (KeyError if not offered)."""
        for k in self.keys:
            if k.key == name:
                return k
        raise KeyError(name)

    def overrides(self, values: Mapping[str, Any]) -> list[str]:
        """``values`` (dotted key to value) as override texts, leaving out those equal to the
        scenario's own value (a key left unset stays unset until it is changed)."""
        changed = {k: v for k, v in values.items() if not self._unchanged(k, v)}
        return cell_overrides(changed)

    def _unchanged(self, key: str, value: Any) -> bool:
        try:
            return self.key(key).value == value
        except KeyError:
            return False

    def setting(self, values: Mapping[str, Any]) -> tuple[Scenario, list[str]]:
        """The scenario with ``values`` applied, validated as overrides are, and its
        start checked against the obstacles: ``(scenario, overrides)``; a ScenarioError names
        the key and what it expected."""
        from apf_mj.sim.start import check_start

        overrides = self.overrides(values)
        try:
            scenario = self.base.replace(overrides)
            check_start(scenario, self.world)
        except ScenarioError as err:
            raise ScenarioError(self.base.source, err.key, err.expected, err.got) from None
        return scenario, overrides

    # --- jobs -------------------------------------------------------------------------------

    def fan(self, values: Mapping[str, Any], seeds: Sequence[int], owner: str = "",
            on_run: RunCallback | None = None, on_done: DoneCallback | None = None) -> FanJob:
        """Run the setting ``values`` over ``seeds`` (ScenarioError first, nothing run)."""
        scenario, overrides = self.setting(values)
        job = FanJob(owner, scenario, overrides, seeds, on_run, on_done)
        job.values = dict(values)
        return self._submit(job)

    def run_files(self, values: Mapping[str, Any], seed: int, owner: str = "",
                  video: bool = False, on_done: DoneCallback | None = None) -> RunJob:
        """Write (or find) the files of the setting's run of ``seed``."""
        scenario, _ = self.setting(values)
        return self.run_scenario_files(scenario, seed, owner, video, on_done)

    def run_scenario_files(self, scenario: Scenario, seed: int, owner: str = "",
                           video: bool = False, on_done: DoneCallback | None = None) -> RunJob:
        """Write (or find) the files of ``scenario``'s run of ``seed`` (the session's with a
        setting, or one of its own: a benchmark's world) in ``runs/<name>/``, named after the
        whole scenario (:func:`~apf_mj.studio.runfiles.run_folder_name`)."""
        scenario = dataclasses.replace(scenario, seed=seed)
        folder = self.out_dir / "runs" / run_folder_name(scenario)
        return self._submit(RunJob(owner, scenario, folder, video, on_done))

    def sweep(self, values: Mapping[str, Any], grid: Mapping[str, Sequence[Any]],
              seeds: Sequence[int], owner: str = "",
              on_row: Callable[[dict[str, Any]], None] | None = None,
              on_done: DoneCallback | None = None) -> SweepJob:
        """Sweep ``grid`` around the setting ``values`` into ``sweeps/<name>/``; the same
        sweep asked again resumes its folder. Every cell is validated first (by
        :func:`~apf_mj.experiments.sweep.grid.make_cells`, a ScenarioError)."""
        from apf_mj.experiments.sweep.grid import make_cells, normalise_grid

        scenario, overrides = self.setting(values)
        clean = normalise_grid(grid)
        make_cells(scenario, clean)
        spec = json.dumps([canonical(json_ready(scenario.to_dict())), clean, list(seeds),
                           self.controller], sort_keys=True, default=str)
        name = "-".join(k.rsplit(".", 1)[-1] for k in clean) or "seeds"
        folder = self.out_dir / "sweeps" / f"{name}-{hashlib.sha1(spec.encode()).hexdigest()[:8]}"
        job = SweepJob(owner, scenario, clean, seeds, folder, on_row, on_done)
        job.values = dict(values)
        job.scenario_path, job.controller = self.scenario_path, self.controller
        return self._submit(job)

    def cancel(self, owner: str) -> None:
        """Drop the jobs of ``owner`` (a page closed); the one running stops at its next
        tick."""
        self._queue.cancel(owner)
        self._files.cancel(owner)

    def _submit(self, job: Job) -> Job:
        queue = self._files if isinstance(job, RunJob) else self._queue
        queue.submit(job)
        self.submitted += 1
        return job

    def idle(self, timeout_s: float = 60.0) -> bool:
        """Wait until no job waits or runs (tests, benchmarks); False on the timeout."""
        import time

        deadline = time.monotonic() + timeout_s
        return (self._queue.idle(timeout_s)
                and self._files.idle(max(0.0, deadline - time.monotonic())))

    def close(self) -> None:
        """Stop the running jobs, end the threads and the pools' workers."""
        self._queue.close()
        self._files.close()

    def __enter__(self) -> StudioSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
