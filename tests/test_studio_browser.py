"""The studio in a real browser (Playwright driving Chromium): the page loads clean, a gain's
widget re-runs the fan, a bad value shows its message, a sweep fills its heat map and a run's
MCAP downloads. Skipped, with the reason, where Playwright or a Chromium is missing."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

pytest.importorskip("panel", reason="the studio needs Panel (pip install 'apf-mj[studio]')")
playwright_api = pytest.importorskip("playwright.sync_api",
                                     reason="the browser tests need Playwright")

from studio_browser import ServedStudio, bokeh_data, chromium_path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = chromium_path()
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium found (apt-get install "
                                "chromium, or set APF_MJ_CHROMIUM)")
#: Where the README's screenshot is written when APF_MJ_WRITE_GALLERY=1.
GALLERY_SHOT = ROOT / "renders" / "gallery" / "studio.png"
TIMEOUT_MS = 30_000


@pytest.fixture(scope="module")
def studio(tmp_path_factory):
    from apf_mj import load_scenario
    from apf_mj.studio.session import StudioSession

    out = tmp_path_factory.mktemp("studio")
    scenario = load_scenario(ROOT / "scenarios" / "paper_b_env4.toml", ["duration_s=60"])
    session = StudioSession(scenario, out, workers=2, seeds=4)  # the page's fans: 4 seeds
    served = ServedStudio(session)
    try:
        yield served
    finally:
        served.stop()
        session.close()


@pytest.fixture(scope="module")
def page(studio):
    with playwright_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM,
                                    args=["--no-sandbox", "--disable-gpu"])
        context = browser.new_context(viewport={"width": 1500, "height": 1000},
                                      accept_downloads=True)
        pg = context.new_page()
        pg.set_default_timeout(TIMEOUT_MS)
        pg.console_errors = []
        pg.on("console", lambda m: pg.console_errors.append(m.text)
              if m.type == "error" else None)
        pg.on("pageerror", lambda e: pg.console_errors.append(str(e)))
        pg.goto(studio.url)
        yield pg
        browser.close()


def _stats(page) -> str:
    return page.locator(".apf-stats-line").first.inner_text()


def _wait_stats(page, start: str) -> str:
    page.locator(".apf-stats-line", has_text=start).first.wait_for()
    return _stats(page)


def _batch(page) -> int:
    return int(page.locator(".apf-stats-line").first.get_attribute("data-batch"))


def _set_key(page, key: str, value: str) -> None:
    from apf_mj.studio.tune_view import key_css

    box = page.locator(f".{key_css(key)} input").first
    box.fill(value)
    box.press("Enter")


def test_page_loads_with_no_console_errors(page, studio):
    text = _wait_stats(page, "success 4/4")
    assert "clearance p5" in text and "time to goal median" in text
    fan = bokeh_data(page, "fan")
    assert fan is not None and len(fan["xs"]) == 4
    assert set(fan["outcome"]) == {"success"}
    assert page.console_errors == []
    page.screenshot(path=str(studio.session.out_dir / "studio.png"))


def test_moving_k_att_reruns_the_seeds(page):
    before = bokeh_data(page, "fan")
    _set_key(page, "controller.k_att", "0.2")
    text = _wait_stats(page, "success 0/4")
    assert "(" not in text  # all 4 done
    after = bokeh_data(page, "fan")
    assert len(after["xs"]) == 4
    assert set(after["outcome"]) == {"timeout"}
    assert after["xs"] != before["xs"]
    assert page.console_errors == []


def test_a_bad_value_shows_its_message_and_runs_nothing(page, studio):
    before = bokeh_data(page, "fan")
    jobs = studio.session.submitted
    _set_key(page, "controller.k_att", "-1")
    message = page.locator(".apf-message .apf-error", has_text="controller.k_att").first
    message.wait_for()
    text = message.inner_text()
    assert "expected a finite number > 0, got -1" in text
    assert "\n" not in text.strip()
    assert studio.session.submitted == jobs
    assert bokeh_data(page, "fan") == before
    _set_key(page, "controller.k_att", "1")  # back to the scenario's value
    _wait_stats(page, "success 4/4")
    assert page.locator(".apf-message .apf-error").count() == 0


def test_a_2x3_sweep_fills_the_heat_map(page, studio):
    page.locator(".bk-tab", has_text="Sweep").first.click()
    sweep = page.locator(".apf-sweep")
    rows = [("controller.k_att", "0.2", "1", "2"), ("controller.k_rep", "0.02", "0.08", "3")]
    for i, (key, start, stop, count) in enumerate(rows):
        axis = sweep.locator(f".apf-axis-{i}")
        select = axis.locator("select").first
        if select.input_value() != key:
            select.select_option(key)
            page.wait_for_timeout(1000)  # the key's own range comes back first
        for name, value in (("from", start), ("to", stop), ("values", count)):
            box = axis.locator(f".apf-axis-{name} input").first
            box.fill(value)
            box.press("Enter")
    seeds = sweep.locator(".apf-sweep-seeds input").first
    seeds.fill("1")
    seeds.press("Enter")
    page.get_by_role("button", name="Run sweep").click()
    page.locator(".apf-sweep-status", has_text="done: 6/6 runs").first.wait_for()
    heat = bokeh_data(page, "heat")
    assert len(heat["x"]) == 6 and heat["runs"] == [1] * 6
    assert sorted(set(heat["x"])) == ["0.2", "1"]
    # k_att = 0.2 times out everywhere, k_att = 1 reaches: the colours tell them apart
    by_x = {x: v for x, v in zip(heat["x"], heat["value"], strict=True)}
    assert by_x["0.2"] == 0.0 and by_x["1"] == 1.0
    folders = list((studio.session.out_dir / "sweeps").iterdir())
    assert len(folders) == 1
    lines = (folders[0] / "results.jsonl").read_text().splitlines()
    assert len(lines) == 6
    spec = json.loads((folders[0] / "sweep.json").read_text())
    assert spec["grid"] == {"controller.k_att": [0.2, 1.0], "controller.k_rep": [0.02, 0.05,
                                                                                   0.08]}
    assert page.console_errors == []
    page.locator(".bk-tab", has_text="Tune").first.click()


def test_a_runs_mcap_downloads_and_reads_back(page, tmp_path):
    from mcap.reader import make_reader

    pick = page.locator(".apf-pick select").first
    labels = pick.locator("option").all_inner_texts()
    pick.select_option(label=next(label for label in labels if label.startswith("seed 2:")))
    link = page.locator("a.apf-file[data-file='run.mcap']").first
    link.wait_for()
    page.locator(".apf-run", has_text="seed 2: reached").first.wait_for()
    if os.environ.get("APF_MJ_WRITE_GALLERY") == "1":  # the README's: the fan and a run
        page.wait_for_timeout(1500)  # its time series drawn
        page.screenshot(path=str(GALLERY_SHOT))
    with page.expect_download() as info:
        link.click()
    path = tmp_path / "run.mcap"
    info.value.save_as(path)
    with path.open("rb") as f:
        reader = make_reader(f)
        topics = {channel.topic for channel in reader.get_summary().channels.values()}
        ticks = sum(1 for _ in reader.iter_messages(topics=["/tf"]))
    assert {"/tf", "/telemetry", "/summary", "/scene"} <= topics
    assert ticks > 1000
    assert page.console_errors == []


def test_two_tabs_work_and_a_closed_one_costs_nothing(page, studio):
    other = page.context.new_page()
    other.goto(studio.url)
    other.locator(".apf-stats-line", has_text="success 4/4").first.wait_for()
    assert len(bokeh_data(other, "fan")["xs"]) == 4  # its own fan, drawn in its own page
    other.close()
    assert studio.session.idle(30)
    before = _batch(page)
    _set_key(page, "controller.k_att", "1.05")  # the first tab goes on as before
    page.locator(f'.apf-stats-line[data-batch="{before + 1}"][data-done="1"]').first.wait_for()
    assert "success 4/4" in _stats(page)
    assert page.console_errors == []


@pytest.mark.parametrize("path", ["files/../pyproject.toml", "files/%2e%2e/%2e%2e/pyproject.toml",
                                  "pyproject.toml", "files//etc/passwd", "files/nothing.json"])
def test_only_the_sessions_own_files_are_served(studio, path):
    import urllib.error
    import urllib.request

    try:
        with urllib.request.urlopen(studio.url + path, timeout=10) as reply:
            status, body = reply.status, reply.read()
    except urllib.error.HTTPError as err:
        status, body = err.code, err.read()
    assert status in (403, 404)
    assert b"[project]" not in body and b"root:" not in body
