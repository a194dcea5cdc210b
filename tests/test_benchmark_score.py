"""Benchmark scoring: outcomes, BARN's score in closed form, the leaderboard's figures."""

from __future__ import annotations

import pytest

from apf_mj.experiments.benchmark.score import (
    barn_score,
    leaderboard_rows,
    outcome,
    ranked_controllers,
)


def row(family="forest", controller="a", reached=True, collisions=0, t=10.0, ot=4.0,
        code=None, summary=True):
    s = {"reached": reached, "collisions": collisions, "time_to_goal_s": t if reached else None,
         "failure": {"code": code} if code else None}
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
    assert [c for c, _, _ in ranking] == ["a", "b"]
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
