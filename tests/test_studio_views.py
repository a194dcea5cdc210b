"""The studio's page without a browser: Tune's fan, Compare's pin, Sweep's heat map and a
cell's fan, driven through the views' own methods (the browser tests drive the same through
Chromium)."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("panel", reason="the studio needs Panel (pip install 'apf-mj[studio]')")

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    from apf_mj import load_scenario
    from apf_mj.studio.app import studio_page
    from apf_mj.studio.session import StudioSession

    scenario = load_scenario(ROOT / "scenarios" / "paper_b_env4.toml", ["duration_s=60"])
    with StudioSession(scenario, tmp_path_factory.mktemp("views"), workers=2) as session:
        yield studio_page(session)


def _wait(view):
    assert view.job.finished.wait(60)
    assert view.session.idle(60)


def test_tune_draws_the_fan_and_compare_pins_it(page):
    tune, compare = page.tune, page.compare
    tune.seeds.value = 3  # a change of the seeds re-runs
    _wait(tune)
    fan = tune.sources["fan"].data
    assert len(fan["xs"]) == 3 and set(fan["outcome"]) == {"success"}
    assert tune.stats.object.count("success 3/3") == 1 and 'data-done="1"' in tune.stats.object
    page.tabs.active = 2  # Compare: drawn when shown
    tune.pin.clicks += 1
    assert len(compare.pinned_sources["fan"].data["xs"]) == 3
    assert len(compare.current_sources["fan"].data["xs"]) == 3
    assert "(the scenario as written)" in compare.pinned_text.object
    tune.widgets["controller.k_att"].value = 0.2
    _wait(tune)
    assert set(tune.sources["fan"].data["outcome"]) == {"timeout"}
    assert "success 0/3" in compare.current_text.object
    assert "controller.k_att=0.2" in compare.current_text.object
    assert "success 3/3" in compare.pinned_text.object  # the pinned fan stays
    tune.widgets["controller.k_att"].value = -1.0
    assert "apf-error" in tune.message.object and "controller.k_att" in tune.message.object
    tune.widgets["controller.k_att"].value = 1.0
    _wait(tune)
    assert tune.message.object == ""


def test_sweep_fills_its_heat_map_and_a_cell_draws_its_fan(page):
    sweep = page.sweep
    axis0, axis1 = sweep.keys
    axis0["key"].value = "controller.k_att"
    axis0["start"].value, axis0["stop"].value, axis0["count"].value = 0.2, 1.0, 2
    axis1["key"].value = "controller.k_rep"
    axis1["start"].value, axis1["stop"].value, axis1["count"].value = 0.03, 0.06, 2
    sweep.seeds.value = 1
    sweep.start()
    assert sweep.job.finished.wait(120)
    assert sweep.session.idle(60)
    heat = sweep.source.data
    assert len(heat["x"]) == 4 and sorted(set(heat["x"])) == ["0.2", "1"]
    assert {x: v for x, v in zip(heat["x"], heat["value"], strict=True)} == {"0.2": 0.0,
                                                                               "1": 1.0}
    assert "done: 4/4 runs" in sweep.status.object
    index = heat["x"].index("1")
    sweep._tapped("indices", [], [index])
    assert sweep.cell_job.finished.wait(60)
    assert sweep.session.idle(60)
    assert len(sweep.fan_sources["fan"].data["xs"]) == 1
    assert "success 1/1" in sweep.cell_stats.object
    sweep.metric.value = "clearance"
    assert all(v > 0 for x, v in zip(sweep.source.data["x"], sweep.source.data["value"],
                                     strict=True) if x == "1")


def test_a_bad_grid_shows_its_message(page):
    sweep = page.sweep
    sweep.keys[0]["start"].value = -1.0
    sweep.keys[0]["key"].value = "controller.k_att"
    sweep.keys[0]["start"].value = -1.0
    before = sweep.session.submitted
    sweep.start()
    assert "apf-error" in sweep.message.object and "controller.k_att" in sweep.message.object
    assert sweep.session.submitted == before
