"""Records the figures of every shipped scenario, seeds 0-1, that tests/test_golden.py holds
every later change to (``python tools/record_golden.py`` rewrites tests/data/golden.json).

Each run is the scenario's own controller; the failure scenarios are also run with the paper
law they defeat. A change that alters these numbers on purpose re-records them in its commit.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: Scenario files and the controllers each is run with (None: the file's own).
CASES: tuple[tuple[str, str | None], ...] = (
    *((str(p.relative_to(ROOT)), None) for p in sorted((ROOT / "scenarios").glob("*.toml"))),
    *((str(p.relative_to(ROOT)), None)
      for p in sorted((ROOT / "scenarios" / "failures").glob("*.toml"))),
    ("scenarios/failures/far_goal_ddmr.toml", "apf_force"),
    ("scenarios/failures/far_goal_castor.toml", "distance_vector"),
    ("scenarios/failures/head_on_walker.toml", "distance_vector"),
    ("scenarios/failures/gnron.toml", "distance_vector"),
    ("examples/pursuit_env4.toml", "pure_pursuit:PurePursuit"),
)
SEEDS = (0, 1)
#: The parameters a controller named by import path gets (the example file's own).
PARAMS = {"pure_pursuit:PurePursuit": ("controller.cruise_mps=0.08", "controller.push_gain=0.2")}
#: Summary keys that are figures of the run (wall time and the echo of the scenario are not).
FIGURES = ("reached", "final_goal_error_m", "min_clearance_m", "min_footprint_clearance_m",
           "collisions", "time_to_goal_s", "path_length_m", "odometry_error_m",
           "heading_error_rad", "max_wheel_rpm", "omega_cmd_variation_radps_per_s",
           "v_cmd_variation_mps_per_s", "wheel_limit_share", "sim_time_s", "passed", "failure",
           "final_true_pose", "final_odometry_pose", "events")


def figures(summary: dict) -> dict:
    """The recorded part of a summary."""
    return {key: summary[key] for key in FIGURES}


def record() -> dict:
    """Every case's figures, keyed ``file|controller|seed``."""
    from apf_mj import load_scenario, run_scenario
    from apf_mj.sim.scene import WorldCache

    sys.path.insert(0, str(ROOT / "examples"))
    cache = WorldCache()
    out = {}
    for path, controller in CASES:
        for seed in SEEDS:
            extra = {} if controller is None else {"controller": controller}
            sets = [f"seed={seed}", *PARAMS.get(controller, ())]
            scenario = load_scenario(ROOT / path, sets, **extra)
            result = run_scenario(scenario, cache)
            out[f"{path}|{controller or '-'}|{seed}"] = figures(result.summary)
    return out


if __name__ == "__main__":
    target = ROOT / "tests" / "data" / "golden.json"
    target.write_text(json.dumps(record(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {target}")
