"""Sweep throughput: the same sweep on 1 worker and on N workers, side by side.

    .venv/bin/python benchmarks/bench_sweep.py [--workers N] [--runs 16] [--duration-s 20]
        [--backend local|ray] [--json FILE]

Runs paper B's environment 1 (``duration_s`` shortened) over a grid of ``controller.k_att``
values times seeds, ``--runs`` runs in all, first on one worker, then on N (default
``os.cpu_count()``). Prints runs per second for each, their ratio (the target is at least
0.9 N), the share of the wall time the workers spent running (the rest is start-up and
dispatch), and whether each worker compiled the world exactly once. With ``--backend ray`` a
local Ray instance of N CPUs is started once, before both measurements (each sweep still starts
its own actors).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.sweep.api import sweep_rows
from apf_mj.io import write_json_atomic

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "paper_b_env1.toml"


def measure(base, grid, seeds, workers: int, backend: str) -> dict:
    """One sweep's figures."""
    stats: dict = {}
    start = time.perf_counter()
    rows = sweep_rows(base, grid, seeds, None, workers=workers, backend=backend, stats=stats)
    wall = time.perf_counter() - start
    errors = [r["error"] for r in rows if r["error"]]
    if errors:
        raise SystemExit(f"a run failed: {errors[0]}")
    compiled: dict[int, int] = {}
    for r in rows:
        pid = r["worker"]["pid"]
        compiled[pid] = max(compiled.get(pid, 0), r["worker"]["worlds_compiled"])
    busy = sum(r["wall_time_s"] for r in rows)
    return {
        "workers": workers,
        "runs": len(rows),
        "wall_s": wall,
        "runs_per_s": len(rows) / wall,
        "run_wall_s_mean": busy / len(rows),
        "worker_busy_fraction": busy / (wall * min(workers, len(rows))),
        "worker_processes": len(compiled),
        "worlds_compiled_per_worker": sorted(compiled.values()),
        "compiled_once_per_worker": all(n == 1 for n in compiled.values()),
    }


def plan(runs: int) -> tuple[dict | None, list[int]]:
    """The grid and seeds of ``runs`` runs: four ``controller.k_att`` cells when ``runs`` is a
    multiple of four, else one cell (the scenario's own) over ``runs`` seeds."""
    if runs >= 4 and runs % 4 == 0:
        return {"controller.k_att": [0.5, 1.0, 1.5, 2.0]}, list(range(runs // 4))
    return None, list(range(max(1, runs)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--duration-s", type=float, default=20.0)
    parser.add_argument("--backend", choices=("local", "ray"), default="local")
    parser.add_argument("--json", default=None, help="also write the figures to this file")
    args = parser.parse_args(argv)
    if args.workers < 1 or args.runs < 1:
        parser.error("--workers and --runs: expected integers >= 1")
    base = load_scenario(SCENARIO, [f"duration_s={args.duration_s}"])
    grid, seeds = plan(args.runs)
    if args.backend == "ray":  # one Ray instance for both measurements: its start is not counted
        import logging

        import ray

        ray.init(
            num_cpus=args.workers,
            include_dashboard=False,
            log_to_driver=False,
            logging_level=logging.WARNING,
        )
    # warm-up: imports, the first compilation, Ray's workers (not counted)
    sweep_rows(base, None, [0], None, workers=1, backend=args.backend)
    one = measure(base, grid, seeds, 1, args.backend)
    many = measure(base, grid, seeds, args.workers, args.backend)
    ratio = many["runs_per_s"] / one["runs_per_s"]
    figures = {
        "scenario": str(SCENARIO.relative_to(ROOT)),
        "duration_s": args.duration_s,
        "backend": args.backend,
        "cpu_count": os.cpu_count(),
        "one_worker": one,
        "n_workers": many,
        "speedup": ratio,
        "speedup_target": 0.9 * args.workers,
        "speedup_met": ratio >= 0.9 * args.workers,
    }
    print(
        f"{args.runs} runs of {figures['scenario']} (duration_s = {args.duration_s:g}, "
        f"{args.backend} backend, {os.cpu_count()} CPUs)"
    )
    for label, f in (("1 worker ", one), (f"{args.workers} workers", many)):
        print(
            f"  {label}  {f['runs_per_s']:6.2f} runs/s  ({f['wall_s']:.2f} s, "
            f"{f['run_wall_s_mean']:.3f} s per run, workers busy "
            f"{100 * f['worker_busy_fraction']:.0f} %, world compiled once per worker: "
            f"{'yes' if f['compiled_once_per_worker'] else 'no'} "
            f"{f['worlds_compiled_per_worker']})"
        )
    verdict = "met" if figures["speedup_met"] else "NOT met"
    print(f"  speed-up  {ratio:.2f}x  (target >= {0.9 * args.workers:.1f}x: {verdict})")
    if args.json:
        write_json_atomic(args.json, figures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
