"""Stepping a Simulation by hand: the loop a Gymnasium environment or a studio would run.

    python examples/step_by_hand.py [SCENARIO] [--seed N]

Runs the scenario's own controller a tick at a time, prints where the robot thinks it is and
where it really is every simulated 10 s, then the summary's verdict.
"""

import argparse
import sys
from pathlib import Path

import apf_mj

HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?",
                        default=str(HERE.parent / "scenarios" / "paper_b_env4.toml"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    sim = apf_mj.Simulation(apf_mj.load_scenario(args.scenario))
    controller = apf_mj.make_controller(sim.scenario)  # or an object of your own
    obs = sim.reset(seed=args.seed)
    controller.reset(sim.task)
    while True:
        step = sim.step(controller.step(obs))
        if step.done:
            break
        obs = step.observation
        if round(obs.t_s / sim.task.ctrl_dt_s) % round(10.0 / sim.task.ctrl_dt_s) == 0:
            est, truth = obs.pose_est, sim.truth
            print(f"t = {obs.t_s:5.1f} s  odometry ({est.x_m:6.3f}, {est.y_m:6.3f})  "
                  f"truth ({truth.x_m:6.3f}, {truth.y_m:6.3f})")
    summary = sim.summary()
    print(f"{'PASS' if summary.passed else 'FAIL'}: goal error {summary.final_goal_error_m:.3f} m,"
          f" clearance {summary.min_clearance_m:.3f} m, time {summary.sim_time_s:.1f} s"
          + ("" if summary.failure is None else f" ({summary.failure['code']})"))
    return 0 if summary.passed else 1


if __name__ == "__main__":
    sys.exit(main())
