"""benchmarks/bench_mcap.py still runs against the package (a short run, one repeat); no timing
is asserted."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_mcap.py"


def test_bench_mcap_prints_loop_writing_and_their_ratio(capsys) -> None:
    spec = importlib.util.spec_from_file_location("bench_mcap", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    figures = module.measure(1, 2.0)
    assert figures["rows"] == 101 and abs(figures["sim_time_s"] - 2.0) < 1e-9
    assert figures["counts"]["/tf"] == figures["counts"]["/telemetry"] == 101
    module.main(["--repeats", "1", "--duration-s", "2"])
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines[1:]] == ["loop", "run.mcap", "mcap/loop"]
