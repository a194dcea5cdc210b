"""Batched runs against one run at a time, in one process (``benchmarks/bench_batch.py``).

For batch sizes B, runs B copies of paper B environment 1 (20 s, k_att and seed varied) with
:func:`apf_mj.batch.run_scenarios` and one by one with :func:`apf_mj.runner.run_scenario`,
interleaved over ``--repeats``, and prints runs per second and the ratio (medians). It also
checks that every batched run is bit-identical to its single run. ``--json FILE`` keeps the
figures. A sweep's worker runs its share of the runs in batches (see ``apf-mj sweep
--batch``), so these are the per-worker gains.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from apf_mj.batch import run_scenarios
from apf_mj.runner import run_scenario
from apf_mj.scenario import load_scenario
from apf_mj.scene import WorldCache

ROOT = Path(__file__).resolve().parent.parent


def scenarios(n: int, duration_s: float) -> list:
    gains = (0.5, 1.0, 1.5, 2.0)
    return [
        load_scenario(ROOT / "scenarios" / "paper_b_env1.toml",
                      [f"controller.k_att={gains[i % 4]}", f"seed={i // 4}",
                       f"duration_s={duration_s}"])
        for i in range(n)
    ]


def measure(batch: int, repeats: int, duration_s: float) -> dict:
    runs = scenarios(batch, duration_s)
    cache = WorldCache()
    run_scenario(runs[0], cache)  # compile once, outside the timings
    single_s: list[float] = []
    batch_s: list[float] = []
    identical = True
    for _ in range(repeats):
        start = time.perf_counter()
        one = [run_scenario(s, cache) for s in runs]
        single_s.append(time.perf_counter() - start)
        start = time.perf_counter()
        many = run_scenarios(runs, cache, batch_size=batch, min_batch=2)
        batch_s.append(time.perf_counter() - start)
        identical &= all(
            np.array_equal(a.trace.data, b.trace.data, equal_nan=True)
            and np.array_equal(a.trace.qpos, b.trace.qpos) and a.trace.events == b.trace.events
            for a, b in zip(one, many, strict=True)
        )
    single, batched = statistics.median(single_s), statistics.median(batch_s)
    return {"batch": batch, "single_runs_per_s": batch / single,
            "batch_runs_per_s": batch / batched, "speedup": single / batched,
            "identical": identical}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="4,8,16,32,64,128")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--duration-s", type=float, default=20.0)
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    rows = []
    print(f"{'batch':>6s} {'one by one':>12s} {'batched':>12s} {'ratio':>7s}  identical")
    for size in [int(v) for v in args.sizes.split(",")]:
        r = measure(size, args.repeats, args.duration_s)
        rows.append(r)
        print(f"{size:6d} {r['single_runs_per_s']:9.2f}/s {r['batch_runs_per_s']:9.2f}/s "
              f"{r['speedup']:7.2f}  {r['identical']}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")


if __name__ == "__main__":
    main()
