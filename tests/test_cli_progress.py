"""Progress that fits where it runs: a bar on a terminal, lines in a log, nothing with --quiet;
--help shows the defaults."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

from apf_mj.cli import Progress, build_parser

ENV1 = Path(__file__).resolve().parent.parent / "scenarios" / "paper_b_env1.toml"


class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_in_a_log_a_first_line_one_every_few_seconds_and_a_last_line():
    stream, clock = io.StringIO(), _Clock()
    p = Progress("sweep", "run", stream=stream, every_s=2.0, clock=clock)
    for done in range(0, 41):
        clock.now = done * 0.25
        p.update(done, 40)
    p.close()
    lines = stream.getvalue().splitlines()
    assert lines[0] == "sweep: 0/40 runs"
    assert lines[-1].startswith("sweep: 40/40 runs in 10.0 s") and "4.00 runs/s" in lines[-1]
    assert 5 <= len(lines) <= 7  # every 2 s over 10 s
    assert all("ETA" in line for line in lines[1:-1])


def test_quiet_prints_nothing():
    stream = io.StringIO()
    p = Progress("sweep", "run", quiet=True, stream=stream)
    p.update(0, 3)
    p.update(3, 3)
    p.close()
    assert stream.getvalue() == ""


def test_a_piped_sweep_prints_progress_before_its_table(tmp_path):
    cmd = [sys.executable, "-m", "apf_mj.cli", "sweep", str(ENV1), "--grid",
           "controller.k_att=0.5,1,2,4", "--seeds", "0-9", "--set", "duration_s=10",
           "--workers", "2", "--out", str(tmp_path / "sw")]
    out = subprocess.run(f"{' '.join(cmd)} 2>&1 | cat", shell=True, capture_output=True,
                         text=True, timeout=300)
    lines = out.stdout.splitlines()
    table = next(i for i, line in enumerate(lines) if line.startswith("controller.k_att"))
    progress = [line for line in lines[:table] if line.startswith("sweep: ")]
    assert len(progress) >= 2 and progress[-1].startswith("sweep: 40/40 runs in ")
    assert any(line.startswith("success: ") for line in lines[table:])  # the footer
    quiet = subprocess.run(cmd + ["--quiet"], capture_output=True, text=True, timeout=300)
    assert not [line for line in quiet.stderr.splitlines() if line.startswith("sweep: ")]


def test_help_shows_defaults():
    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices  # noqa: SLF001 - argparse's own

    def text(command: str) -> str:
        return " ".join(sub[command].format_help().split())

    assert "(default: 0-9)" in text("sweep") and "(default: local)" in text("sweep")
    assert "(default: 5)" in text("bench")
    assert "(default: gyro)" in text("drive") and "(default: 0.005)" in text("drive")
