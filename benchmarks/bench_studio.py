"""How fast the studio answers, measured in a real browser (Playwright driving Chromium).

    .venv/bin/python benchmarks/bench_studio.py [--changes 10] [--workers 2]

Starts ``apf-mj studio scenarios/paper_b_env4.toml --workers 2 --port 0 --no-browser`` as a
user would, opens the page in Chromium and measures:

1. **A slider change**: ``controller.k_att`` typed into its widget ``--changes`` times (values
   from 0.9 to 1.35), each timed from the key press until the page holds all 8 seeds' new
   paths (the stats line of the new batch says it is done; polled every animation frame).
   Prints each time and the median (target: at most 1.0 s).
2. **A 40-run sweep**: ``controller.k_att`` 0.6:1.4:5 x ``controller.k_rep`` 0.03:0.09:4,
   seeds 0-1, from the click on "Run sweep" until the heat map's 20 cells hold all 40 runs,
   against ``apf-mj sweep`` with the same grid, seeds and workers run on its own (its whole
   wall time, as a user waits for it). Prints both and the ratio studio / sweep (target: at
   most 1.2).

Needs Playwright and Chromium (``apt-get install chromium``; ``APF_MJ_CHROMIUM`` names another
binary).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "paper_b_env4.toml"
APF_MJ = [sys.executable, "-m", "apf_mj.cli"]
GRID = (("controller.k_att", 0.6, 1.4, 5), ("controller.k_rep", 0.03, 0.09, 4))
SEEDS = 2

# the stats line of a fan newer than ``batch`` and done (0: none yet); Panel draws its panes in
# shadow roots, which the search walks into
_DONE_JS = """(batch) => {
    const find = (root) => {
        const hit = root.querySelector('.apf-stats-line');
        if (hit) return hit;
        for (const e of root.querySelectorAll('*'))
            if (e.shadowRoot) { const got = find(e.shadowRoot); if (got) return got; }
        return null;
    };
    const line = find(document);
    const newer = line && +line.dataset.batch > batch && line.dataset.done === '1';
    return newer ? +line.dataset.batch : 0;
}"""


def _chromium() -> str:
    path = os.environ.get("APF_MJ_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(path).is_file():
        sys.exit("no Chromium: apt-get install chromium (or set APF_MJ_CHROMIUM)")
    return path


def _start_studio(workers: int, out: Path) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen([*APF_MJ, "studio", str(SCENARIO), "--workers", str(workers),
                             "--port", "0", "--no-browser", "--out", str(out)],
                            stdout=subprocess.PIPE, text=True, cwd=ROOT)
    line = proc.stdout.readline() if proc.stdout else ""
    if "http://" not in line:
        proc.kill()
        sys.exit(f"the studio did not start: {line!r}")
    return proc, "http://" + line.split("http://", 1)[1].split()[0]


def _batch(page) -> int:
    return int(page.evaluate(_DONE_JS, -1) or 0)


def slider_changes(page, changes: int) -> list[float]:
    """Seconds from each k_att key press to the new fan, drawn whole."""
    box = page.locator(".apf-key-controller-k_att input").first
    times = []
    for i in range(changes):
        value = 0.9 + 0.05 * (i % 10)
        before = _batch(page)
        box.fill(f"{value:.2f}")
        start = time.perf_counter()
        box.press("Enter")
        page.wait_for_function(_DONE_JS, arg=before, polling="raf", timeout=60_000)
        times.append(time.perf_counter() - start)
    return times


def studio_sweep(page) -> float:
    """Seconds from the click on "Run sweep" to the heat map with all 40 runs."""
    page.locator(".bk-tab", has_text="Sweep").first.click()
    sweep = page.locator(".apf-sweep")
    for i, (key, lo, hi, count) in enumerate(GRID):
        axis = sweep.locator(f".apf-axis-{i}")
        select = axis.locator("select").first
        if select.input_value() != key:
            select.select_option(key)
            page.wait_for_timeout(1000)
        for name, value in (("from", lo), ("to", hi), ("values", count)):
            box = axis.locator(f".apf-axis-{name} input").first
            box.fill(str(value))
            box.press("Enter")
    seeds = sweep.locator(".apf-sweep-seeds input").first
    seeds.fill(str(SEEDS))
    seeds.press("Enter")
    page.wait_for_timeout(500)  # the last value reaches the server first
    total = SEEDS * GRID[0][3] * GRID[1][3]
    start = time.perf_counter()
    page.get_by_role("button", name="Run sweep").click()
    page.locator(".apf-sweep-status", has_text=f"{total}/{total} runs").first.wait_for(
        timeout=300_000)
    return time.perf_counter() - start


def cli_sweep(workers: int) -> float:
    """Wall seconds of ``apf-mj sweep`` with the same grid."""
    with tempfile.TemporaryDirectory() as tmp:
        grid = [a for key, lo, hi, n in GRID for a in ("--grid", f"{key}={lo}:{hi}:{n}")]
        start = time.perf_counter()
        subprocess.run([*APF_MJ, "sweep", str(SCENARIO), *grid, "--seeds", f"0-{SEEDS - 1}",
                        "--workers", str(workers), "--out", tmp, "--quiet"], check=True,
                       cwd=ROOT, stdout=subprocess.DEVNULL)
        return time.perf_counter() - start


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--changes", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        proc, url = _start_studio(args.workers, Path(tmp) / "studio")
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=_chromium(),
                                            args=["--no-sandbox", "--disable-gpu"])
                page = browser.new_page(viewport={"width": 1500, "height": 1000})
                page.goto(url)
                page.wait_for_function(_DONE_JS, arg=0, polling="raf", timeout=120_000)
                times = slider_changes(page, args.changes)
                studio_s = studio_sweep(page)
                browser.close()
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    cli_s = cli_sweep(args.workers)
    print(f"slider change -> 8 seeds drawn ({args.workers} workers), s: "
          + " ".join(f"{t:.3f}" for t in times))
    print(f"  median {statistics.median(times):.3f} s (target <= 1.0 s)")
    print(f"40-run sweep: studio {studio_s:.2f} s, apf-mj sweep {cli_s:.2f} s, "
          f"ratio {studio_s / cli_s:.2f} (target <= 1.2)")


if __name__ == "__main__":
    main()
