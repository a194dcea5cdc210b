"""A pytest plugin that turns scenario files with an ``[expect]`` table into test items; see
docs/sweeps.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

__all__ = ["ScenarioFile", "ScenarioItem", "ExpectationFailure", "check_expectations"]

_CACHE_KEY = pytest.StashKey[Any]()
#: The overrides that run a scenario with each map (``expect.maps``).
_MAP_OVERRIDES = {
    "known": ["controller.map=known"],
    "sensed": ["sensors.lidar.enabled=true", "controller.map=sensed"],
}


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("apf-mj")
    group.addoption("--apf-mj-out", default=None, metavar="DIR",
                    help="write each scenario item's summary.json under DIR")


def pytest_report_header(config: pytest.Config) -> str:
    """Says whether the closed loop runs compiled or interpreted (``APF_MJ_INTERPRETED=1``)."""
    from apf_mj.sim.driver import COMPILED

    return f"apf-mj: the closed loop runs {'compiled' if COMPILED else 'interpreted'}"


def pytest_collect_file(parent: pytest.Collector, file_path: Path):
    if file_path.suffix != ".toml":
        return None
    from apf_mj.experiments.scenario import ScenarioError
    from apf_mj.experiments.scenario.load import read_scenario_file

    try:
        raw: Any = read_scenario_file(file_path)  # within the limits on input
    except ScenarioError:
        raw = None
    if raw is not None and not (isinstance(raw.get("expect"), dict) and "robot" in raw):
        return None
    return ScenarioFile.from_parent(parent, path=file_path)


class ExpectationFailure(Exception):
    """Measured values that did not meet a scenario's expectations."""


def check_expectations(expect: Any, summary: dict) -> list[tuple[str, str, str, bool]]:
    """Rows ``(name, expected, measured, ok)`` for every expectation that is set."""
    rows: list[tuple[str, str, str, bool]] = []

    def fmt(value: Any) -> str:
        if value is None:
            return "none"
        if isinstance(value, float):
            return f"{value:.4f}"
        return str(value)

    if expect.reached is not None:
        rows.append(("reached", fmt(expect.reached), fmt(summary["reached"]),
                     summary["reached"] == expect.reached))
    if expect.max_goal_error_m is not None:
        got = summary["final_goal_error_m"]
        rows.append(("goal error (m)", f"<= {expect.max_goal_error_m}", fmt(got),
                     got <= expect.max_goal_error_m))
    if expect.min_clearance_m is not None:
        got = summary["min_clearance_m"]
        ok = got is None or got >= expect.min_clearance_m
        rows.append(("min clearance (m)", f">= {expect.min_clearance_m}", fmt(got), ok))
    if expect.max_collisions is not None:
        got = summary["collisions"]
        rows.append(("collisions", f"<= {expect.max_collisions}", fmt(got),
                     got <= expect.max_collisions))
    if expect.max_time_to_goal_s is not None:
        got = summary["time_to_goal_s"]
        ok = got is not None and got <= expect.max_time_to_goal_s
        rows.append(("time to goal (s)", f"<= {expect.max_time_to_goal_s}", fmt(got), ok))
    return rows


class ScenarioFile(pytest.File):
    """A scenario TOML file; yields one :class:`ScenarioItem` per seed."""

    def collect(self):
        from apf_mj.cli.options import worded  # the messages as the command line words them
        from apf_mj.experiments.scenario import ScenarioError, load_scenario

        try:
            scenario = load_scenario(self.path)
        except ScenarioError as error:
            raise self.CollectError(worded(error)) from None
        seeds = scenario.expect.seeds or (scenario.seed,)
        maps = scenario.expect.maps or (scenario.controller.map,)
        for map_kind in maps:
            try:
                variant = scenario.replace(_MAP_OVERRIDES[map_kind]) \
                    if map_kind != scenario.controller.map else scenario
            except ScenarioError as error:
                raise self.CollectError(worded(error)) from None
            prefix = "" if len(maps) == 1 else f"{map_kind}_"
            for seed in seeds:
                yield ScenarioItem.from_parent(self, name=f"{prefix}seed_{seed}",
                                               scenario=variant, seed=seed)


class ScenarioItem(pytest.Item):
    """One run of a scenario with one seed, checked against its ``[expect]`` table."""

    def __init__(self, *, scenario: Any, seed: int, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.scenario = scenario.replace([f"seed={seed}"])
        self.seed = seed
        self.summary: dict | None = None

    def runtest(self) -> None:
        from apf_mj.experiments.runner import run_scenario
        from apf_mj.sim.scene import WorldCache

        cache = self.config.stash.get(_CACHE_KEY, None)
        if cache is None:
            cache = WorldCache()
            self.config.stash[_CACHE_KEY] = cache
        result = run_scenario(self.scenario, cache)
        self.summary = result.summary
        out = self.config.getoption("--apf-mj-out")
        if out:
            from apf_mj.io import write_json_atomic

            folder = Path(out) / self.scenario.name / f"seed_{self.seed}"
            folder.mkdir(parents=True, exist_ok=True)
            write_json_atomic(folder / "summary.json", result.summary)
        rows = check_expectations(self.scenario.expect, result.summary)
        if result.summary["failure"] and result.summary["failure"]["code"] not in (
            "collision", "timeout", "stopped_outside_tolerance"
        ):
            rows.append(("failure", "none", result.summary["failure"]["code"], False))
        if not all(ok for *_, ok in rows):
            raise ExpectationFailure(rows, result.summary)
        for name, _, got, _ in rows:
            self.user_properties.append((name, got))

    def repr_failure(self, excinfo, style=None):
        from apf_mj.errors import ApfError

        if isinstance(excinfo.value, ApfError):  # a user mistake found at run time: one line
            return f"seed {self.seed}: {excinfo.value}"
        if isinstance(excinfo.value, ExpectationFailure):
            rows, summary = excinfo.value.args
            width = max(len(r[0]) for r in rows)
            lines = [f"scenario {self.scenario.name!r} ({self.path.name}) seed {self.seed}:"]
            lines.append(f"  {'check':<{width}}  {'expected':>12}  {'measured':>12}")
            for name, expected, got, ok in rows:
                mark = "ok" if ok else "FAILED"
                lines.append(f"  {name:<{width}}  {expected:>12}  {got:>12}  {mark}")
            failure = summary.get("failure")
            if failure:
                lines.append(f"  reason: {failure['code']}: {failure['text']}")
            return "\n".join(lines)
        return super().repr_failure(excinfo, style=style)

    def reportinfo(self):
        return self.path, None, f"scenario {self.scenario.name} seed {self.seed}"


