"""What writing ``run.mcap`` costs against the closed loop that made the run.

    .venv/bin/python benchmarks/bench_mcap.py [--repeats 5] [--duration-s 600]

Paper B's environment 4 run for ``--duration-s`` of simulated time with its goal moved 40 m to
the side (``goal.y_m = 40``): out of reach in 600 s at the controller's 0.055 m/s, so the robot
drives past the obstacles and on for the whole duration (the scenario's own goal is reached at
about 53 s, where the run ends), and the trace has a row per control tick, the paths thousands
of points. Each repeat runs the loop once and writes its MCAP log once, both timed as process
time (:func:`time.process_time`); prints the medians and the ratio writing / loop.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from apf_mj.experiments.runner import RunResult
from apf_mj.experiments.scenario import load_scenario
from apf_mj.outputs.mcap_log import write_mcap
from apf_mj.outputs.record import record_from_run
from apf_mj.sim.driver import run_simulation
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.simulation import Simulation

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "paper_b_env4.toml"
#: The key that makes env 4 last its whole duration (see the module's docstring).
FAR_GOAL = ("goal.y_m=40",)


def measure(repeats: int, duration_s: float) -> dict:
    """Per repeat, the loop's and the MCAP writing's process time; their medians and ratio."""
    scenario = load_scenario(SCENARIO, [f"duration_s={duration_s}", *FAR_GOAL])
    cache = WorldCache()
    loops, writes = [], []
    counts: dict[str, int] = {}
    rows = 0
    sim_time_s = 0.0
    with tempfile.TemporaryDirectory() as folder:
        target = Path(folder) / "run.mcap"
        for _ in range(repeats):
            sim = Simulation(scenario, cache=cache)
            start = time.process_time()
            run_simulation(sim)
            loops.append(time.process_time() - start)
            result = RunResult(sim.scenario, sim.world, sim.trace, sim.summary().to_dict())
            record = record_from_run(result)
            start = time.process_time()
            counts = write_mcap(target, record)
            writes.append(time.process_time() - start)
            rows, sim_time_s = len(sim.trace), float(sim.measures["sim_time_s"])
        size = target.stat().st_size
    loop_s, write_s = statistics.median(loops), statistics.median(writes)
    return {"loop_s": loop_s, "write_s": write_s, "ratio": write_s / loop_s, "loops": loops,
            "writes": writes, "rows": rows, "sim_time_s": sim_time_s, "bytes": size,
            "counts": counts}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration-s", type=float, default=600.0)
    args = parser.parse_args(argv)
    f = measure(args.repeats, args.duration_s)
    print(f"paper-b-env4, goal 40 m off, {f['sim_time_s']:.1f} s simulated, {f['rows']} ticks, "
          f"{args.repeats} repeats (medians of process time)")
    print(f"  loop      {f['loop_s']:.3f} s   ({', '.join(f'{t:.3f}' for t in f['loops'])})")
    print(f"  run.mcap  {f['write_s']:.3f} s   ({', '.join(f'{t:.3f}' for t in f['writes'])}), "
          f"{f['bytes'] / 1e6:.1f} MB, {sum(f['counts'].values())} messages")
    print(f"  mcap/loop {f['ratio']:.2f}")


if __name__ == "__main__":
    main()
