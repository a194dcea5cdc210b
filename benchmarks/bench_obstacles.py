"""How the closed loop's cost grows with the number of obstacles.

    .venv/bin/python benchmarks/bench_obstacles.py

Paper B's environment 4 with N extra point obstacles scattered beyond the course (so the path and
the physics barely change, and what grows is the field, the clearance and the collision
geometry); prints the closed loop's and raw stepping's real-time factors for each N, and which
loop ran: compiled, with the field summed in C below 128 obstacles in all and by the Python
controller (numpy) from there.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from apf_mj.bench import bench_loop
from apf_mj.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", default="0,16,64,256,996")  # env 4 has 4, at most 1000
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    base = load_scenario(ROOT / "scenarios" / "paper_b_env4.toml", ["duration_s=30"])
    rng = np.random.default_rng(0)
    print(f"{'extra obstacles':>15s} {'raw rtf':>8s} {'loop rtf':>9s} {'loop/raw':>9s} "
          f"{'us/tick over raw':>17s}  loop")
    for n in (int(c) for c in args.counts.split(",")):
        # a ring of posts 3-6 m away: outside every safe distance, so they only cost
        angle = rng.uniform(0, 2 * np.pi, n)
        radius = rng.uniform(3.0, 6.0, n)
        extra = [f"obstacles.{4 + i}={{x_m = {0.75 + r * np.cos(a):.3f}, "
                 f"y_m = {r * np.sin(a):.3f}, radius_m = 0.05}}"
                 for i, (a, r) in enumerate(zip(angle, radius, strict=True))]
        s = base.replace(extra) if extra else base
        f = bench_loop(s, args.repeats)
        print(f"{n:15d} {f['raw_real_time_factor']:8.0f} {f['loop_real_time_factor']:9.0f} "
              f"{f['loop_over_raw']:9.2f} {f['overhead_us_per_tick']:17.1f} "
              + (f" compiled, field {'in C' if f['policy_kind'] != 'python' else 'in Python'}"
                 if f["compiled"] else " interpreted"))


if __name__ == "__main__":
    main()
