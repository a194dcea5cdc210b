"""The papers' laws, as printed, still fail the three known failures (``scenarios/failures``);
``apf_robust`` passing them is checked by the pytest plugin through each file's ``[expect]``."""

from __future__ import annotations

from pathlib import Path

import pytest

from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario

FAILURES = Path(__file__).resolve().parents[1] / "scenarios" / "failures"


@pytest.mark.parametrize(("name", "law", "code"), [
    ("far_goal_ddmr", "apf_force", "collision"),
    ("far_goal_castor", "distance_vector", "collision"),
    ("head_on_walker", "distance_vector", "collision"),
    ("gnron", "distance_vector", "timeout"),
])
def test_the_paper_law_fails_as_before(name, law, code):
    s = load_scenario(FAILURES / f"{name}.toml", controller=law)
    summary = run_scenario(s).summary
    if code == "collision":  # whatever else went wrong (far_goal_castor's law is stuck too)
        assert summary["collisions"] > 0 and summary["min_clearance_m"] < 0
        assert summary["failure"]["code"] == "collision" and not summary["reached"]
    else:  # never reaches the waypoint, circling it without contact
        assert not summary["reached"] and summary["collisions"] == 0
        assert summary["failure"]["code"] == "timeout"
        assert summary["path_length_m"] > 3 * 8.0


@pytest.mark.parametrize("name", ["far_goal_ddmr", "far_goal_castor", "head_on_walker", "gnron"])
def test_apf_robust_passes_with_positive_clearance(name):
    summary = run_scenario(load_scenario(FAILURES / f"{name}.toml")).summary
    assert summary["reached"] and summary["collisions"] == 0
    assert summary["min_clearance_m"] > 0
