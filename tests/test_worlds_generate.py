"""Generated world families: a pure function of (family, index), on both robots in turn, each
world valid and passing its own path check, with its figures and duration."""

from __future__ import annotations

import math

import pytest

from apf_mj.experiments.scenario import scenario_from_dict
from apf_mj.experiments.worlds import (
    DIFFICULTY_KEYS,
    FAMILIES,
    GeneratedWorld,
    difficulty,
    family_worlds,
    generate_world,
)
from apf_mj.experiments.worlds.assess import assess
from apf_mj.experiments.worlds.generate import world_duration_s
from apf_mj.experiments.worlds.robots import GOAL_TOLERANCE_M, ROBOT_CYCLE, robot_facts

FIRST = 3  # worlds checked per family


def test_the_families_in_order():
    assert FAMILIES == ("forest", "gaps", "traps", "far", "crossings", "slippery")


@pytest.mark.parametrize("family", FAMILIES)
def test_a_world_is_a_pure_function_of_family_and_index(family):
    a, b = generate_world(family, 2), generate_world(family, 2)
    assert a == b
    assert a.scenario == b.scenario and a.difficulty == b.difficulty
    assert generate_world(family, 4).scenario != a.scenario


@pytest.mark.parametrize("family", FAMILIES)
def test_the_first_worlds_load_on_their_robot_and_pass_their_path_check(family):
    worlds = family_worlds(family, FIRST)
    assert [w.index for w in worlds] == list(range(FIRST))
    for w in worlds:
        assert isinstance(w, GeneratedWorld)
        assert w.family == family and w.name == f"{family}-{w.index:03d}"
        assert w.robot == ROBOT_CYCLE[w.index % 2]
        assert "controller" not in w.scenario
        scenario = scenario_from_dict(w.scenario)
        assert scenario.robot == w.robot and scenario.name == w.name
        assert scenario.goal.tolerance_m == GOAL_TOLERANCE_M[w.robot]
        # its own path check, the generators' stricter one included, gives its figures
        assert assess(scenario, turn_in_place=True).difficulty == w.difficulty
        assert difficulty(scenario) == w.difficulty
        assert tuple(w.difficulty) == DIFFICULTY_KEYS
        assert all(isinstance(v, float) and math.isfinite(v) for v in w.difficulty.values())
        assert w.difficulty["path_ratio"] >= 1.0 - 1e-3
        ot = w.difficulty["optimal_time_s"]
        facts = robot_facts(w.robot)
        assert ot == pytest.approx(w.difficulty["shortest_path_m"] / facts.top_speed_mps,
                                   rel=1e-3)
        assert scenario.duration_s == world_duration_s(ot) >= max(30.0, 8 * ot)


def test_each_family_has_its_character():
    def first(family, key):
        return [w.difficulty[key] for w in family_worlds(family, 4)]

    assert all(r > 1.05 for r in first("traps", "path_ratio"))  # must go round
    for w in family_worlds("gaps", 2):
        width = robot_facts(w.robot).width_m
        assert 1.4 * width <= w.difficulty["narrowest_gap_m"] <= 3.1 * width
    for w in family_worlds("slippery", 4):
        assert 0.1 <= w.scenario["floor"]["friction"] <= 0.3
    far = family_worlds("far", 2)
    assert 5.0 <= math.hypot(far[0].scenario["goal"]["x_m"], far[0].scenario["goal"]["y_m"]) <= 12
    assert 10.0 <= math.hypot(far[1].scenario["goal"]["x_m"], far[1].scenario["goal"]["y_m"]) <= 30
    for w in family_worlds("crossings", 3):
        walkers = [o for o in w.scenario["obstacles"] if o.get("path")]
        assert walkers and all(0.25 <= o["radius_m"] <= 0.3 for o in walkers)
        assert all(o["speed_mps"] <= 1.5 for o in walkers)


def test_world_duration_rule():
    assert world_duration_s(1.0) == 30.0
    assert world_duration_s(10.0) == 80.0
    assert world_duration_s(10.1) == 85.0


def test_an_unknown_family_is_refused_with_the_known_ones():
    with pytest.raises(ValueError, match="unknown world family 'maze'; known: forest, gaps, "
                                         "traps, far, crossings, slippery"):
        generate_world("maze", 0)
    with pytest.raises(ValueError, match="maze"):
        family_worlds("maze", 3)


@pytest.mark.parametrize("index", [-1, 1.5, "3", True])
def test_a_bad_index_is_refused(index):
    with pytest.raises(ValueError, match="index"):
        generate_world("forest", index)
