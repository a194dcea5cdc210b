"""The studio's work, and the threads that feed it to a pool: :class:`Job` and :class:`JobQueue`.

A :class:`JobQueue` is a thread of its own and a kept
:class:`~apf_mj.experiments.sweep.local.LocalPool`; it runs its jobs one at a time, highest
priority first, and asks each running job's stop rule about 50 times a second:

- a **fan** (:class:`FanJob`): one setting over many seeds; a newer fan of the same page (a
  slider moved again) stops it, its runs in flight ending at their next tick;
- a **sweep** (:class:`SweepJob`): a grid through :func:`~apf_mj.experiments.sweep.api.
  sweep_rows` (``results.jsonl``, ``sweep.json``, as ``apf-mj sweep`` writes them); a fan
  waiting stops it, and it resumes from its file afterwards;
- a **run** (:class:`RunJob`): one seed's files for its page, a video included on request.

Callbacks are called on the queue's thread; a page hands them to its own event loop.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.sweep.local import LocalPool
from apf_mj.experiments.sweep.task import Task, error_text
from apf_mj.studio.fan import FanRun, fan_paths
from apf_mj.studio.runfiles import SERIES_FILE, write_run_files

__all__ = ["DoneCallback", "FanJob", "Job", "JobQueue", "RunCallback", "RunJob", "SweepJob"]

RunCallback = Callable[[FanRun], None]
DoneCallback = Callable[[bool], None]


class Job:
    """Work for the session's thread; ``owner`` names the page that asked for it."""

    priority = 0
    """Higher runs first: a run's files, then fans, then sweeps."""

    def __init__(self, owner: str, on_done: DoneCallback | None = None) -> None:
        self.owner = owner
        self.on_done = on_done
        self.values: dict[str, Any] = {}
        """The setting the job was made from (dotted key to value), as the page gave it."""
        self.cancelled = False
        self.error: str | None = None
        self.finished = threading.Event()

    def execute(self, pool: LocalPool, stop: Callable[[], bool]) -> bool:
        """Do the work on ``pool``; False when ``stop`` ended it early."""
        raise NotImplementedError

    def preempted_by(self, other: Job) -> bool:
        """Whether ``other``, waiting, stops this job."""
        return False

    def _done(self, complete: bool) -> None:
        try:
            if self.on_done is not None:
                self.on_done(complete)
        except Exception as exc:  # a page's callback never ends the queue's thread
            self.error = self.error or error_text(exc)
        finally:  # set last: a waiter sees the callback's work done
            self.finished.set()


class FanJob(Job):
    """One setting over ``seeds``: each run to ``on_run`` as it finishes."""

    priority = 1

    def __init__(self, owner: str, scenario: Scenario, overrides: Sequence[str],
                 seeds: Sequence[int], on_run: RunCallback | None = None,
                 on_done: DoneCallback | None = None) -> None:
        super().__init__(owner, on_done)
        self.scenario = scenario
        self.overrides = tuple(overrides)
        self.seeds = tuple(seeds)
        self.on_run = on_run
        self.runs: list[FanRun] = []

    def preempted_by(self, other: Job) -> bool:
        return isinstance(other, FanJob) and other.owner == self.owner

    def execute(self, pool: LocalPool, stop: Callable[[], bool]) -> bool:
        tasks = [Task(i, dataclasses.replace(self.scenario, seed=seed), extract=fan_paths)
                 for i, seed in enumerate(self.seeds)]

        def on_row(row: dict[str, Any]) -> None:
            run = FanRun.from_row(self.seeds[row["index"]], row)
            self.runs.append(run)
            if self.on_run is not None:
                self.on_run(run)

        return pool.run(tasks, on_row, stop)


class RunJob(Job):
    """One run's files (:func:`~apf_mj.studio.runfiles.write_run_files`) in ``folder``; a
    folder that already holds them (and the video, if asked) is read, not run again."""

    priority = 2

    def __init__(self, owner: str, scenario: Scenario, folder: Path, video: bool = False,
                 on_done: DoneCallback | None = None) -> None:
        super().__init__(owner, on_done)
        self.scenario = scenario
        self.folder = folder
        self.video = video
        self.summary: dict[str, Any] | None = None
        self.series: dict[str, Any] | None = None
        self.files: list[str] = []

    def execute(self, pool: LocalPool, stop: Callable[[], bool]) -> bool:
        if self._read():
            return True
        extract = functools.partial(write_run_files, folder=str(self.folder), video=self.video)
        rows: list[dict[str, Any]] = []
        complete = pool.run([Task(0, self.scenario, extract=extract)], rows.append, stop)
        if rows:
            row = rows[0]
            self.summary = row.get("summary")
            self.error = row.get("error")
            extra = row.get("extra") or {}
            self.series = extra.get("series")
            self.files = list(extra.get("files", []))
        return complete

    def _read(self) -> bool:
        """The files of an earlier opening of the same run, if complete."""
        need = ["summary.json", SERIES_FILE, "run.mcap", "plots.png"]
        if self.video:
            need.append("video.mp4")
        if not all((self.folder / name).is_file() for name in need):
            return False
        try:
            self.summary = json.loads((self.folder / "summary.json").read_text())
            self.series = json.loads((self.folder / SERIES_FILE).read_text())
        except (OSError, ValueError):
            return False
        if (self.summary.get("failure") or {}).get("code") == "interrupted":
            return False  # a run cut short (Ctrl-C): run it again
        self.files = sorted(p.name for p in self.folder.iterdir() if p.is_file())
        return True


class SweepJob(Job):
    """A grid of one or two keys over ``seeds`` into ``folder`` (resumed if it holds part of
    the same sweep); each row to ``on_row`` as it finishes."""

    priority = 0

    def __init__(self, owner: str, scenario: Scenario, grid: Mapping[str, Sequence[Any]],
                 seeds: Sequence[int], folder: Path,
                 on_row: Callable[[dict[str, Any]], None] | None = None,
                 on_done: DoneCallback | None = None) -> None:
        super().__init__(owner, on_done)
        self.scenario = scenario
        self.grid = {k: list(v) for k, v in grid.items()}
        self.seeds = list(seeds)
        self.folder = folder
        self.on_row = on_row
        self.rows: list[dict[str, Any]] = []
        self._seen: set[tuple[int, int]] = set()
        self.scenario_path: str | None = None
        self.controller: str | None = None
        """What ``sweep.json`` records the scenario was loaded from and with."""

    def preempted_by(self, other: Job) -> bool:
        return isinstance(other, FanJob)

    def execute(self, pool: LocalPool, stop: Callable[[], bool]) -> bool:
        from apf_mj.experiments.sweep.api import sweep_rows

        def on_row(row: dict[str, Any]) -> None:
            key = (int(row["cell_index"]), int(row["seed"]))
            if key in self._seen:  # resumed from the file after a stop: handed over before
                return
            self._seen.add(key)
            self.rows.append(row)
            if self.on_row is not None:
                self.on_row(row)

        stats: dict[str, Any] = {}
        rows = sweep_rows(self.scenario, self.grid, self.seeds, self.folder, stats=stats,
                          scenario_path=self.scenario_path, controller=self.controller,
                          pool=pool, on_row=on_row, stop=stop)
        if stats.get("complete", True):
            self.rows = rows
            return True
        return False


class JobQueue:
    """Jobs run one at a time on ``pool`` by a thread of its own (``name``), which starts
    here; :meth:`close` stops the running job and ends the thread and the pool."""

    def __init__(self, pool: LocalPool, name: str) -> None:
        self.pool = pool
        self._cond = threading.Condition()
        self._jobs: list[Job] = []
        self._current: Job | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Job) -> None:
        """Queue ``job`` (a RuntimeError once closed)."""
        with self._cond:
            if self._closed:
                raise RuntimeError("the studio session is closed")
            self._jobs.append(job)
            self._cond.notify_all()

    def cancel(self, owner: str) -> None:
        """Drop the jobs of ``owner``; the one running stops at its next tick."""
        with self._cond:
            for job in [*self._jobs, self._current]:
                if job is not None and job.owner == owner:
                    job.cancelled = True

    def _next(self, dropped: list[Job]) -> Job | None:
        """The waiting job to run next (under the lock): highest priority first, in order of
        arrival; a cancelled one, and a fan superseded by a newer one of its page, go to
        ``dropped``."""
        while self._jobs:
            best = max(range(len(self._jobs)), key=lambda i: (self._jobs[i].priority, -i))
            job = self._jobs.pop(best)
            if job.cancelled or any(job.preempted_by(o) and isinstance(o, type(job))
                                    for o in self._jobs):
                dropped.append(job)
                continue
            return job
        return None

    def _stop(self, job: Job) -> bool:
        with self._cond:
            return self._closed or job.cancelled or any(
                job.preempted_by(o) and not o.cancelled for o in self._jobs)

    def _loop(self) -> None:
        while True:
            dropped: list[Job] = []
            with self._cond:
                while not self._closed and not self._jobs:
                    self._cond.wait()
                if self._closed:
                    return
                job = self._next(dropped)
                self._current = job
            for old in dropped:  # their callbacks, outside the lock
                old._done(False)
            if job is None:
                continue
            try:
                complete = job.execute(self.pool, functools.partial(self._stop, job))
            except Exception as exc:  # a job's failure is its own, never the queue's
                job.error = error_text(exc)
                complete = False
            with self._cond:
                self._current = None
                again = (not complete and isinstance(job, SweepJob) and not job.cancelled
                         and job.error is None and not self._closed)
                if again:  # stopped for a fan: it resumes from its file after it
                    self._jobs.insert(0, job)
            if not again:
                job._done(complete)

    def idle(self, timeout_s: float = 60.0) -> bool:
        """Wait until no job waits or runs; False on the timeout."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._cond:
                if not self._jobs and self._current is None:
                    return True
            time.sleep(0.01)
        return False

    def close(self) -> None:
        """Stop the running job, end the thread and the pool's workers (a job that does not
        stop within 10 s, a video being encoded, has its worker killed)."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()
        self._thread.join(timeout=10)
        self.pool.close()
        self._thread.join(timeout=10)
