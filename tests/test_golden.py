"""Every shipped scenario, seeds 0-1, gives the verdict, collisions and figures recorded in
tests/data/golden.json (by tools/record_golden.py), within 1e-6."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = json.loads((ROOT / "tests" / "data" / "golden.json").read_text())


def assert_close(got, want, where: str, tol: float = 1e-6) -> None:
    """Numbers within ``tol`` (relative to 1 or the value), everything else equal."""
    if isinstance(want, float) or isinstance(got, float):
        assert isinstance(got, (int, float)) and not isinstance(got, bool), where
        assert math.isclose(got, want, rel_tol=tol, abs_tol=tol), f"{where}: {got} != {want}"
    elif isinstance(want, dict):
        assert isinstance(got, dict) and sorted(got) == sorted(want), where
        for key in want:
            assert_close(got[key], want[key], f"{where}.{key}", tol)
    elif isinstance(want, list):
        assert isinstance(got, (list, tuple)) and len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            assert_close(g, w, f"{where}[{i}]", tol)
    else:
        assert got == want, f"{where}: {got!r} != {want!r}"


def test_golden_covers_every_shipped_scenario():
    files = {key.split("|")[0] for key in GOLDEN}
    shipped = {str(p.relative_to(ROOT)) for p in (ROOT / "scenarios").rglob("*.toml")}
    assert shipped <= files


def test_every_shipped_scenario_gives_the_recorded_figures(shipped_figures):
    now = shipped_figures
    assert sorted(now) == sorted(GOLDEN)
    for key, want in GOLDEN.items():
        assert_close(now[key], want, key)


@pytest.mark.parametrize("want,got", [(1.0, 1.0 + 2e-6), ("a", "b"), ([1.0], [1.0, 2.0])])
def test_the_comparison_can_fail(want, got):
    with pytest.raises(AssertionError):
        assert_close(got, want, "x")
