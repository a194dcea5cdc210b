"""How the closed loop's cost grows with the number of obstacles.

    .venv/bin/python benchmarks/bench_obstacles.py [--counts 0,16,64,256,996] [--repeats 3]
        [--duration-s 30]

Paper B's environment 4 with N extra point obstacles scattered 3-6 m round the middle of the
course (:func:`apf_mj.tools.loop_cost.forest`: the path and the physics barely change, and what
grows is the field, the clearance and the collision geometry); prints, for each N, raw stepping's
and the
closed loop's real-time factors, their ratio and the loop's cost per tick over raw stepping
(medians; every N and raw stepping measured interleaved). The field is always summed by the
compiled law; from :data:`apf_mj.control.fields.NEAR_FROM` obstacles in all on, its sums visit only
the candidates near the robot.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from apf_mj.control import fields
from apf_mj.experiments.scenario import load_scenario
from apf_mj.tools.loop_cost import bench_loop, forest

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "paper_b_env4.toml"


def measure(counts: list[int], repeats: int, duration_s: float) -> list[dict]:
    """:func:`apf_mj.tools.loop_cost.bench_loop`'s figures for env 4 with each count of extra
    posts, the
    counts measured interleaved (the machine's load drifts)."""
    base = load_scenario(SCENARIO, [f"duration_s={duration_s}"])
    worlds = [forest(base, len(base.obstacles) + n) for n in counts]
    figures = bench_loop(worlds, repeats, [f"{n} extra" for n in counts])
    return [{"extra_obstacles": n, **f} for n, f in zip(counts, figures, strict=True)]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", default="0,16,64,256,996")  # env 4 has 4, at most 1000
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--duration-s", type=float, default=30.0)
    args = parser.parse_args(argv)
    counts = [int(c) for c in args.counts.split(",")]
    rows = measure(counts, args.repeats, args.duration_s)
    first = rows[0]
    print(f"{first['scenario']}: {first['sim_time_s']:.1f} s simulated, {first['repeats']} "
          f"repeats (medians), loop {'compiled' if first['compiled'] else 'interpreted'}; "
          f"sums visit only nearby candidates from {fields.NEAR_FROM} obstacles in all")
    print(f"{'extra obstacles':>15s} {'in all':>6s} {'raw rtf':>8s} {'loop rtf':>9s} "
          f"{'loop/raw':>9s} {'us/tick over raw':>17s}")
    for f in rows:
        note = "" if f["failure"] is None else f"  ({f['failure']['code']})"
        print(f"{f['extra_obstacles']:15d} {f['obstacles']:6d} {f['raw_real_time_factor']:8.0f} "
              f"{f['loop_real_time_factor']:9.0f} {f['loop_over_raw']:9.2f} "
              f"{f['overhead_us_per_tick']:17.1f}{note}")


if __name__ == "__main__":
    main()
