"""Print the README's comparison of paper B's four environments with what the testbed measures.

    .venv/bin/python benchmarks/compare_paper_b.py [--seeds 0-4] [--envs 1-4]

Runs every environment over the seeds and prints a Markdown table: final true position and
heading (the first seed, and the spread over seeds), peak wheel speed, time to goal, goal error and
minimum clearance, next to what the paper reports.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim.scene import WorldCache

ROOT = Path(__file__).resolve().parent.parent
PAPER = {
    1: ("not given", "not given", "15 -> 30 / 22"),
    2: ("(1.41, 0.03)", "not given", "7.3 -> 30 / 22"),
    3: ("(1.40, 0.04)", "-0.41", "7.9 -> 18.6 / 25.6"),
    4: ("(1.42, -0.06)", "not given", "7.7 -> 25.7 / 18.6"),
}


def span(text: str) -> range:
    """``"2"`` or ``"0-4"`` (both ends included) as a range."""
    lo, _, hi = text.partition("-")
    return range(int(lo), int(hi or lo) + 1)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-4", type=span, help="e.g. 0-4 or 0")
    parser.add_argument("--envs", default="1-4", type=span, help="of 1-4, e.g. 1-4 or 2")
    args = parser.parse_args(argv)
    if not args.seeds or not args.envs or not set(args.envs) <= set(PAPER):
        parser.error("--seeds: expected a non-empty range; --envs: within 1-4")
    cache = WorldCache()
    print(
        "| env | paper: stop | paper: heading (rad) | paper: wheel rpm start -> peak L/R "
        f"| testbed: stop (seed {args.seeds[0]}) | heading (rad) | start / peak wheel rpm "
        "| time to goal (s) | goal error (m) | min clearance (m) | passed |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for env in args.envs:
        base = load_scenario(ROOT / "scenarios" / f"paper_b_env{env}.toml")
        runs = [run_scenario(base.replace([f"seed={s}"]), cache) for s in args.seeds]
        first = runs[0]
        x, y, th = first.summary["final_true_pose"]
        start_rpm = abs(first.trace["left_rpm"][5:50]).max()
        peaks = [r.summary["max_wheel_rpm"] for r in runs]
        ttg = [r.summary["time_to_goal_s"] or float("nan") for r in runs]
        err = [r.summary["final_goal_error_m"] for r in runs]
        clear = [r.summary["min_clearance_m"] for r in runs]
        passed = sum(r.passed for r in runs)
        stop, heading, rpm = PAPER[env]
        print(
            f"| {env} | {stop} | {heading} | {rpm} | ({x:.2f}, {y:.2f}) | {th:.2f} | "
            f"{start_rpm:.1f} / {statistics.median(peaks):.1f} | "
            f"{statistics.median(ttg):.1f} | {max(err):.3f} | {min(clear):.3f} | "
            f"{passed}/{len(runs)} |"
        )


if __name__ == "__main__":
    main()
