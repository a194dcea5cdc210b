"""The Ray backend: one actor per worker, each holding its own WorldCache, one run in flight
per actor. A local Ray instance is started (and stopped) unless Ray is initialised already or
``ray_address`` names a cluster, which is checked with a quick TCP connection first.
"""

from __future__ import annotations

import os
import socket
import time
from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

from apf_mj.errors import SweepError
from apf_mj.experiments.sweep.task import Task, crash_row, execute, hung_row
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.watchdog import hard_budget_s

__all__ = ["RayPool", "check_ray_address", "ray_module"]

_RAY_CONNECT_TIMEOUT_S = 3.0
#: How often the pool looks for a run past its hard budget, s.
_CHECK_S = 1.0


def ray_module() -> Any:
    """The ``ray`` module, or a :class:`SweepError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise SweepError.about(
            "backend", "expected Ray to be installed (pip install 'apf-mj[ray]'), got no module "
            "named 'ray'", value="ray"
        ) from None
    return ray


def check_ray_address(address: str) -> None:
    """A quick TCP check of ``host:port`` (or ``ray://host:port``) before ``ray.init``."""
    if address in ("auto", "local"):
        return
    target = address.split("://", 1)[1] if "://" in address else address
    host, sep, port_text = target.rpartition(":")
    if not sep or not host or not port_text.isdigit():
        raise SweepError.about(
            "ray_address", "expected HOST:PORT, ray://HOST:PORT or auto, got {got!r}", got=address
        )
    try:
        with socket.create_connection(
            (host.strip("[]"), int(port_text)), timeout=_RAY_CONNECT_TIMEOUT_S
        ):
            pass
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise SweepError.about(
            "ray_address", "expected a reachable Ray cluster, got no answer at {address} "
            "({reason})", address=address, reason=reason
        ) from None


class _RayWorker:
    """The body of a Ray actor: one WorldCache per actor (wrapped with ``ray.remote``)."""

    def __init__(self) -> None:
        self._cache = WorldCache()
        self._worlds: set[int] = set()

    def run(self, task: Task) -> dict[str, Any]:
        """Run one task."""
        return execute(task, self._cache, self._worlds)


class RayPool:
    """Ray actors (one WorldCache each), one run in flight per actor."""

    def __init__(self, workers: int | None, address: str | None) -> None:
        ray = ray_module()
        self._ray = ray
        self._owned = False
        if not ray.is_initialized():
            import logging

            if address is not None:
                try:
                    ray.init(address=address, log_to_driver=False, logging_level=logging.WARNING)
                except Exception as err:  # noqa: BLE001 - Ray raises several kinds
                    raise SweepError.about(
                        "ray_address", "expected a Ray cluster at {address}, got {kind}: {text}",
                        address=address, kind=type(err).__name__,
                        text=str(err).splitlines()[0]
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
        self, tasks: Iterable[Task], on_row: Callable[[dict[str, Any]], None]
    ) -> None:
        """Run ``tasks``, calling ``on_row`` with each finished row in completion order."""
        ray = self._ray
        from ray.exceptions import RayActorError, RayError

        actor_cls = ray.remote(num_cpus=1, max_restarts=0)(_RayWorker)
        pending = deque(tasks)
        actors = [actor_cls.remote() for _ in range(min(self.workers, len(pending)))]
        in_flight: dict[Any, tuple[int, Task, float]] = {}

        def assign(slot: int) -> None:
            if pending:
                task = pending.popleft()
                in_flight[actors[slot].run.remote(task)] = (slot, task, time.perf_counter())

        try:
            for slot in range(len(actors)):
                assign(slot)
            while in_flight:
                done, _ = ray.wait(list(in_flight), num_returns=1, timeout=_CHECK_S)
                now = time.perf_counter()
                for ref, (slot, task, started) in list(in_flight.items()):
                    if ref not in done and now - started > hard_budget_s(task.scenario):
                        del in_flight[ref]  # hung where its watchdog cannot act: a fresh actor
                        on_row(hung_row(task, started, None))
                        ray.kill(actors[slot])
                        actors[slot] = actor_cls.remote()
                        assign(slot)
                for ref in done:
                    slot, task, started = in_flight.pop(ref)
                    try:
                        row = ray.get(ref)
                    except RayActorError as err:  # the actor's process died with this run
                        on_row(crash_row(task, started, f"Ray {type(err).__name__}"))
                        ray.kill(actors[slot])
                        actors[slot] = actor_cls.remote()
                    except RayError as err:  # Ray could not run it (the actor lives on)
                        crash = crash_row(task, started, "")
                        crash["error"] = f"{type(err).__name__}: {str(err).splitlines()[0]}"
                        on_row(crash)
                    else:
                        on_row(row)
                    assign(slot)
        finally:
            for actor in actors:
                ray.kill(actor)

