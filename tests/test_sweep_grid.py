"""apf_mj.experiments.sweep.grid: ``--grid`` and ``--seeds`` parsing, grid values and cells
validated with
the scenario before any run."""

from __future__ import annotations

import re

import pytest
from sweep_helpers import ENV1, SHORT

from apf_mj.errors import ScenarioError, SweepError, UsageError
from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.sweep import grid as g


@pytest.fixture(scope="module")
def base():
    return load_scenario(ENV1, SHORT)


def test_grid_lists_are_read_as_toml_values_like_set():
    assert g.parse_grid_arg("controller.k_att=0.5,1,2.0") == ("controller.k_att", [0.5, 1, 2.0])
    assert g.parse_grid_arg("sensors.heading_source=gyro,encoders") == (
        "sensors.heading_source",
        ["gyro", "encoders"],
    )
    assert g.parse_grid_arg("a.b=true,false")[1] == [True, False]
    assert g.parse_grid_arg('x="a,b",c')[1] == ["a,b", "c"]
    assert g.parse_grid_arg("obstacles.0.path=[[1, 1]],[[2, 2], [3, 3]]")[1] == [
        [[1, 1]],
        [[2, 2], [3, 3]],
    ]


def test_grid_ranges_are_evenly_spaced_and_inclusive():
    assert g.parse_grid_arg("k=0.5:2:4")[1] == [0.5, 1.0, 1.5, 2.0]
    assert g.parse_grid_arg("k=0.1:0.3:3")[1] == [0.1, 0.2, 0.3]
    assert g.parse_grid_arg("k=8:16:3")[1] == [8, 12, 16]  # integers stay integers
    assert g.parse_grid_arg("k=-1:1:2")[1] == [-1, 1]
    assert g.parse_grid_arg("k=3:4:1")[1] == [3]


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("controller.k_att=", "at least one value"),
        ("controller.k_att", "KEY=V1,V2"),
        ("=1,2", "KEY=V1,V2"),
        ("k=1,,2", "empty value"),
        ("k=1,1", "distinct"),
        ("k=1:2:0", "COUNT"),
        ("k=1:2:2.5", "COUNT"),
        ("k=a:2:3", "START:STOP:COUNT"),
        ("k=1:1:3", "START != STOP"),
        ("seed=1,2", "(seeds)"),
    ],
)
def test_bad_grid_arguments_are_one_clear_error(text, needle):
    with pytest.raises(SweepError, match=f"^grid: {re.escape(text)}: ") as info:
        g.parse_grid_arg(text)
    assert needle in str(info.value)
    assert "\n" not in str(info.value)


def test_seed_ranges_and_lists():
    assert g.parse_seeds("0-9") == list(range(10))
    assert g.parse_seeds("3") == [3]
    assert g.parse_seeds("0,2,5") == [0, 2, 5]
    assert g.parse_seeds("0-4,10") == [0, 1, 2, 3, 4, 10]
    assert g.parse_seeds(" 5 , 1-2 ,2") == [1, 2, 5]
    assert g.check_seeds([3, 1, 3]) == [1, 3]


@pytest.mark.parametrize("text", ["", "5-3", "a", "1-x", "-1", str(2**32), "1,,2"])
def test_bad_seeds_are_one_clear_error(text):
    with pytest.raises(SweepError, match="^seeds"):
        g.parse_seeds(text)


def test_sweep_errors_are_usage_errors_and_value_errors():
    assert issubclass(SweepError, UsageError) and issubclass(SweepError, ValueError)


def test_normalise_grid_checks_the_library_argument():
    assert g.normalise_grid(None) == {}
    assert g.normalise_grid({" k ": (1, 2)}) == {"k": [1, 2]}
    with pytest.raises(SweepError, match="non-empty"):
        g.normalise_grid({"controller.k_att": []})
    with pytest.raises(SweepError, match="list of values"):
        g.normalise_grid({"k": "12"})
    with pytest.raises(SweepError, match="TOML-like"):
        g.normalise_grid({"k": [object()]})
    with pytest.raises(SweepError, match="once"):
        g.normalise_grid({"k": [1], "k ": [2]})


def test_toml_text_round_trips_through_overrides(base):
    cell = {"controller.k_att": 2.0, "sensors.heading_source": "encoders"}
    assert g.cell_overrides(cell) == ['controller.k_att=2.0', 'sensors.heading_source="encoders"']
    assert g.toml_text([1, True, {"a": -1.5}]) == '[1, true, {"a" = -1.5}]'
    assert g.canonical(1) != g.canonical(1.0)  # 1 and 1.0 are different TOML values


def test_cells_are_every_combination_last_key_fastest(base):
    cells, scenarios = g.make_cells(
        base, {"controller.k_att": [0.5, 2.0], "floor.friction": [0.5, 1.0]}
    )
    assert cells == [
        {"controller.k_att": 0.5, "floor.friction": 0.5},
        {"controller.k_att": 0.5, "floor.friction": 1.0},
        {"controller.k_att": 2.0, "floor.friction": 0.5},
        {"controller.k_att": 2.0, "floor.friction": 1.0},
    ]
    tables = [s.to_dict() for s in scenarios]
    assert [(t["controller"]["k_att"], t["floor"]["friction"]) for t in tables] == [
        (0.5, 0.5), (0.5, 1.0), (2.0, 0.5), (2.0, 1.0)
    ]
    cells, scenarios = g.make_cells(base, {})
    assert cells == [{}] and [s.to_dict() for s in scenarios] == [base.to_dict()]


def test_a_grid_error_names_the_grid_value(base):
    with pytest.raises(ScenarioError) as info:
        g.make_cells(base, {"controller.k_rep": [0.05, 0.0]})
    text = str(info.value)
    assert "(grid: controller.k_rep=0.0)" in text and "controller.k_rep: expected" in text
    assert "(--grid controller.k_rep=0.0)" in info.value.worded({"grid": "--grid"})


def test_values_valid_only_together_make_valid_cells(base):
    # a sensed map alone needs the lidar; with it in the same cell it is valid
    grid = {"sensors.lidar.enabled": [True], "controller.map": ["known", "sensed"]}
    cells, scenarios = g.make_cells(base, grid)
    assert [(s.sensors.lidar.enabled, s.controller.map) for s in scenarios] == [
        (True, "known"), (True, "sensed")]
    assert cells[1] == {"sensors.lidar.enabled": True, "controller.map": "sensed"}


def test_an_invalid_cell_is_refused_naming_the_cell(base):
    grid = {"sensors.lidar.enabled": [True, False], "controller.map": ["sensed"]}
    with pytest.raises(ScenarioError) as info:
        g.make_cells(base, grid)
    text = str(info.value)
    assert "(grid: sensors.lidar.enabled=false controller.map=\"sensed\")" in text
    assert "controller.map: expected 'known' unless sensors.lidar.enabled = true" in text


def test_a_start_inside_an_obstacle_is_refused_before_any_run(base):
    with pytest.raises(ScenarioError, match="start") as info:
        g.make_cells(base, {"obstacles.0.x_m": [0.5, 0.05]})
    assert "grid: obstacles.0.x_m=0.05" in str(info.value)
