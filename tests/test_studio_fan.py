"""A fan's figures and its line of text; the inbox that batches results for a page."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from apf_mj.studio.fan import FanRun, fan_stats, stats_text
from apf_mj.studio.inbox import Inbox


def _run(seed, passed, clearance, ttg, collisions=0, code=None):
    failure = None if code is None else {"code": code, "text": code}
    return FanRun(seed, {"passed": passed, "reached": passed and not collisions,
                         "min_clearance_m": clearance, "time_to_goal_s": ttg,
                         "collisions": collisions, "failure": failure}, None)


def test_stats_and_their_line():
    runs = [_run(0, True, 0.05, 40.0), _run(1, True, 0.03, 50.0),
            _run(2, False, 0.0, None, collisions=1, code="collision"),
            _run(3, False, 0.2, None, code="timeout")]
    stats = fan_stats(runs)
    assert stats["runs"] == 4 and stats["passed"] == 2 and stats["collisions"] == 1
    assert stats["clearance_p5_m"] == pytest.approx(np.percentile([0.05, 0.03, 0.0, 0.2], 5))
    assert stats["time_to_goal_median_s"] == pytest.approx(45.0)
    text = stats_text(stats, expected=8)
    assert text.startswith("success 2/4 · clearance p5 0.005 m, median 0.040 m")
    assert "time to goal median 45.0 s" in text and "1 collided" in text
    assert text.endswith("(4 of 8 done)")
    assert [r.outcome for r in runs] == ["success", "success", "collision", "timeout"]
    assert FanRun(4, None, "boom").outcome == "other"


def test_no_runs_gives_dashes():
    assert stats_text(fan_stats([])) == ("success 0/0 · clearance p5 -, median - · time to "
                                         "goal median -")


def test_the_inbox_hands_over_everything_in_order_in_few_batches():
    pending: list = []
    batches: list[list[int]] = []
    inbox = Inbox(pending.append, batches.append)
    threads = [threading.Thread(target=lambda k=k: [inbox.put(k * 100 + i) for i in range(50)])
               for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    while pending:
        pending.pop(0)()
    got = [x for b in batches for x in b]
    assert sorted(got) == sorted(k * 100 + i for k in range(4) for i in range(50))
    for k in range(4):
        mine = [x for x in got if x // 100 == k]
        assert mine == sorted(mine)
    assert len(batches) < 200
