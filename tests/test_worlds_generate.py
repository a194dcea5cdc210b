"""Generated world families: a pure function of (family, index, robot), on the family's robots in
turn or the one asked for, each world valid and passing its own path check, with its figures and
duration; the barn family's BARN rules."""

from __future__ import annotations

import math

import pytest
from robot_files import write_robot

from apf_mj.experiments.scenario import scenario_from_dict
from apf_mj.experiments.worlds import (
    DIFFICULTY_KEYS,
    FAMILIES,
    GeneratedWorld,
    NoPathError,
    difficulty,
    family_worlds,
    generate_world,
)
from apf_mj.experiments.worlds.assess import assess
from apf_mj.experiments.worlds.barn import BARN_FILLS
from apf_mj.experiments.worlds.generate import robot_cycle, world_duration_s
from apf_mj.experiments.worlds.robots import GOAL_TOLERANCE_M, robot_facts

FIRST = 3  # worlds checked per family


def test_the_families_in_order():
    assert FAMILIES == ("forest", "gaps", "traps", "far", "crossings", "slippery", "barn")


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
        cycle = robot_cycle(family)
        assert w.robot == cycle[w.index % len(cycle)]
        assert "controller" not in w.scenario
        scenario = scenario_from_dict(w.scenario)
        assert scenario.robot == w.robot and scenario.name == w.name
        if family != "barn":  # its own rules: test_barn_worlds_keep_barns_rules
            assert scenario.goal.tolerance_m == GOAL_TOLERANCE_M[w.robot]
            assert scenario.goal.must_stop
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
        if family != "barn":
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
                                         "traps, far, crossings, slippery, barn"):
        generate_world("maze", 0)
    with pytest.raises(ValueError, match="maze"):
        family_worlds("maze", 3)


@pytest.mark.parametrize("index", [-1, 1.5, "3", True])
def test_a_bad_index_is_refused(index):
    with pytest.raises(ValueError, match="index"):
        generate_world("forest", index)


def _posts_and_walls(world):
    obstacles = world.scenario["obstacles"]
    return ([o for o in obstacles if o["shape"] == "circle"],
            [o for o in obstacles if o["shape"] == "wall"])


@pytest.mark.parametrize("index", range(len(BARN_FILLS)))
def test_barn_worlds_keep_barns_rules(index):
    """Every level: the goal 10 m from the start, reached on entering 1 m without stopping,
    100 s, a 270-degree lidar, BARN's round posts of 0.15 m at the level's fill in a 4.5 m
    corridor, and a collision-free path whose optimal time is at the robot's top speed."""
    world = generate_world("barn", index)
    scenario = scenario_from_dict(world.scenario)
    assert world.robot == robot_cycle("barn")[0] == "jackal"
    start, goal = scenario.start, scenario.goal
    assert math.hypot(goal.x_m - start.x_m, goal.y_m - start.y_m) == pytest.approx(10.0, abs=2e-3)
    assert goal.tolerance_m == 1.0 and goal.must_stop is False
    assert scenario.duration_s == 100.0
    assert scenario.sensors.lidar.fov_deg == 270.0
    posts, walls = _posts_and_walls(world)
    assert len(posts) + len(walls) == len(world.scenario["obstacles"]) and len(walls) == 4
    assert all(p["radius_m"] == 0.075 for p in posts)
    assert all(w["thickness_m"] == 0.15 for w in walls)
    # the posts' centres lie on BARN's grid of 0.15 m cells in the 4.5 m square field
    c, s = math.cos(start.heading_rad), math.sin(start.heading_rad)
    along = [c * p["x_m"] + s * p["y_m"] for p in posts]
    across = [-s * p["x_m"] + c * p["y_m"] for p in posts]
    assert min(along) >= 2.0 and max(along) <= 6.5
    assert max(abs(y) for y in across) <= 2.25 - 0.075 + 2e-3
    cells = [(a - 2.0) / 0.15 - 0.5 for a in along]
    assert all(abs(k - round(k)) < 0.05 for k in cells)
    fill = len(posts) / 900
    assert abs(fill - BARN_FILLS[index]) <= 0.025 + 1e-9
    # a free path, and the optimal time at the robot's top speed
    found = assess(scenario, turn_in_place=True)
    assert found.difficulty == world.difficulty
    top = robot_facts(world.robot).top_speed_mps
    assert world.difficulty["optimal_time_s"] == pytest.approx(
        world.difficulty["shortest_path_m"] / top, rel=1e-3)


def test_a_world_for_another_robot_is_sized_to_it():
    """The same index for another robot: the same level and draws, sized to that robot."""
    small, large = generate_world("forest", 0), generate_world("forest", 0, "castor_wmr")
    assert small.robot == "ddmr_xl430" and large.robot == "castor_wmr"
    assert large.scenario["robot"] == "castor_wmr" and large.name == small.name == "forest-000"
    for w in (small, large):
        facts = robot_facts(w.robot)
        g = w.scenario["goal"]
        assert 10.0 <= math.hypot(g["x_m"], g["y_m"]) / facts.width_m <= 15.0  # 10-15 W
        assert g["tolerance_m"] == GOAL_TOLERANCE_M[w.robot]
        assert w.difficulty["optimal_time_s"] == pytest.approx(
            w.difficulty["shortest_path_m"] / facts.top_speed_mps, rel=1e-3)
    assert generate_world("forest", 0, "castor_wmr") == large  # still a pure function


def test_a_robot_file_s_worlds_name_it_by_its_absolute_path_and_use_its_speed(tmp_path,
                                                                             monkeypatch):
    """A robot file with twice the wheel radius: the same BARN field (same draws, sized in
    metres), its optimal time at that robot's top speed, about half the built-in's."""
    write_robot(tmp_path / "fast.xml", ('size="0.034 0.034 0.002"', 'size="0.068 0.068 0.002"'))
    monkeypatch.chdir(tmp_path)
    mine, builtin = generate_world("barn", 0, "fast.xml"), generate_world("barn", 0, "ddmr_xl430")
    assert mine.robot == mine.scenario["robot"] == str(tmp_path / "fast.xml")
    assert scenario_from_dict(mine.scenario).robot_model.path == str(tmp_path / "fast.xml")
    fast, slow = robot_facts(mine.robot), robot_facts("ddmr_xl430")
    assert fast.top_speed_mps == pytest.approx(2 * slow.top_speed_mps, rel=0.02)
    for w, facts in ((mine, fast), (builtin, slow)):
        assert w.difficulty["optimal_time_s"] == pytest.approx(
            w.difficulty["shortest_path_m"] / facts.top_speed_mps, rel=1e-3)
    assert mine.difficulty["optimal_time_s"] < 0.6 * builtin.difficulty["optimal_time_s"]


def test_a_robot_too_large_for_barn_is_a_no_path_error(monkeypatch):
    from apf_mj.experiments.worlds import generate

    monkeypatch.setattr(generate, "MAX_ATTEMPTS", 2)
    with pytest.raises(NoPathError, match="barn-003: no candidate of 2 passed the path check .*"
                       "robot 'castor_wmr' may be too large"):
        generate_world("barn", 3, "castor_wmr")
