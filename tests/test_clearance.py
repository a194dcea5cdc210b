"""The exact clearance (robot collision geoms to obstacle geoms, mj_geomDistance) against the
footprint circle's, which overlaps obstacles the 1 m robot's body never touches."""

from __future__ import annotations

from pathlib import Path

import pytest

from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parent.parent

PASS_BY = """
name = "pass-by"
robot = "castor_wmr"
duration_s = 20
[goal]
x_m = 8.0
y_m = 0.0
[controller]
kind = "distance_vector"
eta = 1e-9        # no repulsion: the robot drives straight past the post
[[obstacles]]
x_m = 4.0
y_m = {y}
radius_m = 0.05
height_m = 1.0
"""


@pytest.mark.parametrize(("y", "gap"), [(0.7, 0.15), (0.8, 0.25)])
def test_passing_a_post_the_body_misses_the_clearance_is_the_real_gap(y, gap):
    s = run_scenario(parse_scenario(PASS_BY.format(y=y), "pass-by.toml")).summary
    assert s["collisions"] == 0 and s["reached"]
    assert s["min_footprint_clearance_m"] < 0.0  # the circle round the robot overlaps it
    # the chassis' side is 0.42 m from the axis, the post's surface y - 0.05 m
    assert s["min_clearance_m"] == pytest.approx(gap - 0.002, abs=0.01)


def test_a_post_the_body_hits_has_a_clearance_at_or_below_zero():
    s = run_scenario(parse_scenario(PASS_BY.format(y=0.5), "pass-by.toml")).summary
    assert s["collisions"] >= 1 and s["min_clearance_m"] <= 0.0


def test_paper_a_crossing_of_the_person_reports_a_positive_clearance():
    s = run_scenario(load_scenario(ROOT / "scenarios" / "paper_a_person.toml")).summary
    assert s["collisions"] == 0 and s["min_clearance_m"] > 0.0
    assert s["min_clearance_m"] >= s["min_footprint_clearance_m"]
