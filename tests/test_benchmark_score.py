"""Benchmark scoring: outcomes, BARN's score in closed form, the leaderboard's figures (its
smoothness figures too, in the table and the markdown)."""

from __future__ import annotations

import pytest

from apf_mj.experiments.benchmark.score import (
    barn_score,
    leaderboard_rows,
    outcome,
    ranked_controllers,
)


def row(family="forest", controller="a", reached=True, collisions=0, t=10.0, ot=4.0,
        code=None, summary=True, omega_tv=1.0, v_tv=0.1, limit=0.0):
    s = {"reached": reached, "collisions": collisions, "time_to_goal_s": t if reached else None,
         "failure": {"code": code} if code else None, "omega_cmd_variation_radps_per_s": omega_tv,
         "v_cmd_variation_mps_per_s": v_tv, "wheel_limit_share": limit}
    return {"family": family, "world": "w", "controller": controller, "seed": 0,
            "difficulty": {"optimal_time_s": ot}, "summary": s if summary else None,
            "error": None if summary else "boom"}


@pytest.mark.parametrize(("kw", "expected"), [
    ({}, "success"),
    ({"collisions": 2}, "collision"),
    ({"collisions": 1, "reached": True}, "collision"),
    ({"reached": False, "code": "timeout"}, "timeout"),
    ({"reached": False, "code": "stuck"}, "timeout"),
    ({"reached": False, "code": "controller_error"}, "other"),
    ({"summary": False}, "other"),
])
def test_outcome(kw, expected):
    assert outcome(row(**kw)) == expected


@pytest.mark.parametrize(("t", "expected"), [
    (4.0, 0.5),        # faster than 2 OT: clipped to 2 OT
    (8.0, 0.5),
    (16.0, 0.25),
    (32.0, 0.125),
    (100.0, 0.125),    # slower than 8 OT: clipped to 8 OT
])
def test_barn_score(t, expected):
    assert barn_score(row(t=t, ot=4.0)) == pytest.approx(expected)
    assert barn_score(row(t=t, ot=4.0, collisions=1)) == 0.0


def test_leaderboard_rows_and_ranks():
    rows = [row(controller="a", t=8.0), row(controller="a", reached=False, code="timeout"),
            row(controller="b", t=16.0), row(controller="b", t=16.0),
            row(family="far", controller="a", t=8.0), row(family="far", controller="b",
                                                           collisions=1)]
    table = {(e["family"], e["controller"]): e for e in leaderboard_rows(rows)}
    a, b = table[("forest", "a")], table[("forest", "b")]
    assert (a["runs"], a["success"], a["timeout"], a["score"]) == (2, 0.5, 0.5, 0.25)
    assert (b["success"], b["score"], b["mean_time_s"]) == (1.0, 0.25, 16.0)
    assert {a["rank"], b["rank"]} == {1, 2}
    assert table[("far", "a")]["rank"] == 1 and table[("far", "b")]["collision"] == 1.0
    assert table[("far", "b")]["mean_time_s"] is None
    ranking = ranked_controllers(list(table.values()))
    assert [c for c, _, _, _ in ranking] == ["a", "b"]
    assert ranking[0][1] == pytest.approx((0.25 * 2 + 0.5) / 3)


def test_worst_failures_leave_out_runs_that_cannot_be_rerun_safely():
    from apf_mj.experiments.benchmark.report import worst_failures

    rows = [row(reached=False, code="timeout"), row(reached=False, code="controller_timeout"),
            row(summary=False), row(reached=False, code="controller_error")]
    for i, r in enumerate(rows):
        r["seed"] = i
        if r["summary"]:
            r["summary"].update(min_clearance_m=0.1, final_goal_error_m=1.0)
    picked = worst_failures(rows, 10)
    assert sorted(r["seed"] for r in picked) == [0, 3]  # no hung run, no run without summary


def _smoothness_rows():
    """Cell (forest, a): a chattering law, one run of it without a summary (no figures);
    (forest, b) smooth, with a hung run (null figures); (far, a) a single smooth run."""
    return [row(controller="a", omega_tv=4.0, v_tv=0.2, limit=0.5),
            row(controller="a", reached=False, code="timeout", omega_tv=6.0, v_tv=0.4, limit=1.0),
            row(controller="a", summary=False),
            row(controller="b", omega_tv=1.0, v_tv=0.1, limit=0.0),
            row(controller="b", omega_tv=2.0, v_tv=0.3, limit=0.25),
            row(controller="b", reached=False, code="controller_timeout", omega_tv=None,
                v_tv=None, limit=None),
            row(family="far", controller="a", omega_tv=1.0, v_tv=0.0, limit=0.0)]


def test_leaderboard_smoothness_is_the_mean_over_the_runs_measured():
    table = {(e["family"], e["controller"]): e for e in leaderboard_rows(_smoothness_rows())}
    a, b, far = table[("forest", "a")], table[("forest", "b")], table[("far", "a")]
    assert (a["runs"], a["measured_runs"], b["runs"], b["measured_runs"]) == (3, 2, 3, 2)
    assert a["omega_cmd_variation_radps_per_s"] == pytest.approx(5.0)  # a timeout counts too
    assert a["v_cmd_variation_mps_per_s"] == pytest.approx(0.3)
    assert a["wheel_limit_share"] == pytest.approx(0.75)
    assert b["omega_cmd_variation_radps_per_s"] == pytest.approx(1.5)
    assert b["wheel_limit_share"] == pytest.approx(0.125)
    assert far["omega_cmd_variation_radps_per_s"] == 1.0
    lone = leaderboard_rows([row(summary=False)])[0]
    assert lone["measured_runs"] == 0 and lone["omega_cmd_variation_radps_per_s"] is None
    ranking = {c: tv for c, _, _, tv in ranked_controllers(list(table.values()))}
    assert ranking["a"] == pytest.approx((4.0 + 6.0 + 1.0) / 3)  # every measured run of a
    assert ranking["b"] == pytest.approx(1.5)
    assert ranked_controllers(leaderboard_rows([row(summary=False)]))[0][3] is None


def test_the_leaderboard_shows_the_omega_variation(tmp_path):
    from apf_mj.experiments.benchmark.report import plot_leaderboard, write_leaderboard

    rows = _smoothness_rows()
    for r in rows:
        r["difficulty"].update(narrowest_gap_m=0.5, shortest_path_m=4.0, path_ratio=1.1)
    table = leaderboard_rows(rows)
    board = write_leaderboard(tmp_path, rows, table, "apf-mj benchmark forest", []).read_text()
    assert "| rank | controller | score | success | ω variation (rad/s per s) |" in board
    assert "| 1 | `b` | **0.267** | 67 % | 1.50 |" in board  # overall: b's two measured runs
    assert "ω variation (rad/s per s) | at wheel limit |" in board  # per family
    assert "| **0.133** | 5.00 | 75 % |" in board and "| **0.267** | 1.50 | 12 % |" in board
    assert plot_leaderboard(table, tmp_path / "board.png").stat().st_size > 10_000
