"""apf_mj.experiments.sweep.table and apf_mj.outputs.sweep_figure: per-cell statistics, the
table and sweep.png."""

from __future__ import annotations

import math
from itertools import product

import pytest
from sweep_helpers import summary_row

from apf_mj.experiments.sweep import table
from apf_mj.outputs import sweep_figure as figure


def test_cell_stats_are_percentiles_over_seeds():
    rows = [
        summary_row(0, {"k": 0}, s, 0.01 * (s + 1), s % 2 == 0, clear=0.1 * (s + 1),
                    ttg=10.0 + s)
        for s in range(5)
    ]
    rows.append({"cell_index": 0, "cell": {"k": 0}, "seed": 9, "summary": None, "error": "x"})
    (s,) = table.cell_stats(rows)
    assert s["runs"] == 6 and s["passed"] == 3 and s["errors"] == 1
    assert math.isclose(s["success_rate"], 0.5)
    assert math.isclose(s["goal_error_median_m"], 0.03)
    assert math.isclose(s["goal_error_max_m"], 0.05)
    assert math.isclose(s["clearance_p5_m"], 0.1 + 0.05 * 4 * 0.1)
    assert math.isclose(s["time_to_goal_median_s"], 12.0)


def test_cells_without_summaries_have_no_percentiles():
    rows = [{"cell_index": 1, "cell": {"k": "a"}, "seed": 0, "summary": None, "error": "x"}]
    (s,) = table.cell_stats(rows)
    assert s["cell_index"] == 1 and s["runs"] == 1 and s["passed"] == 0 and s["errors"] == 1
    assert s["goal_error_median_m"] is None and s["time_to_goal_median_s"] is None


def test_the_table_has_a_column_per_key_and_a_line_per_cell():
    rows = [
        summary_row(ci, {"controller.k_att": k, "sensors.heading_source": h}, seed, 0.02,
                    seed == 0)
        for ci, (k, h) in enumerate(product([0.5, 2.0], ["gyro"]))
        for seed in range(2)
    ]
    rows[-1] = {**rows[-1], "summary": None, "error": "RuntimeError: x"}
    text = table.format_table(table.cell_stats(rows))
    head, rule, *body = text.splitlines()
    assert head.split()[:3] == ["controller.k_att", "sensors.heading_source", "runs"]
    assert set(rule.replace(" ", "")) == {"-"}
    assert len(body) == 2
    assert body[0].split()[:5] == ["0.5", "gyro", "2", "1/2", "50%"]
    assert body[1].split()[-1] == "1"  # errors
    assert len({len(line) for line in text.splitlines()}) == 1  # aligned columns
    assert table.format_table(table.cell_stats([summary_row(0, {}, 0, 0.02, True)])).startswith(
        "runs"
    )


def test_values_are_written_as_the_user_wrote_them():
    assert table.value_text(0.5) == "0.5" and table.value_text(2.0) == "2"
    assert table.value_text("gyro") == "gyro" and table.value_text([1, 2]) == "[1, 2]"
    assert table.value_text(True) == "true"


@pytest.mark.parametrize(
    "grid",
    [
        {},
        {"controller.k_att": [0.5, 1.0, 2.0]},
        {"sensors.heading_source": ["gyro", "encoders"]},
        {"controller.k_att": [0.5, 2.0], "sensors.heading_source": ["gyro", "encoders"]},
        {"controller.k_att": [0.5, 2.0], "floor.friction": [0.5, 1.0], "sim.x": [1, 2]},
    ],
)
def test_the_figure_has_a_bar_lines_or_a_heat_map(tmp_path, grid):
    cells = [dict(zip(grid, c, strict=True)) for c in product(*grid.values())]
    rows = [
        summary_row(ci, cell, seed, 0.05 * (ci + 1), seed < ci + 1)
        for ci, cell in enumerate(cells)
        for seed in range(3)
    ]
    rows[0] = {**rows[0], "summary": None, "error": "RuntimeError: x"}
    path = tmp_path / figure.PLOT_FILE
    figure.plot_sweep(rows, grid, path, title="test")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == [figure.PLOT_FILE]  # no temporary left
