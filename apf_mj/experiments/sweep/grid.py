"""Grid and seed parsing, and the grid's cells: each a dict of dotted overrides with its
validated :class:`~apf_mj.experiments.scenario.Scenario`.

Grid arguments ``KEY=V1,V2,...`` (``apf-mj sweep --grid``) are read as TOML values like
scenario overrides; ``KEY=START:STOP:COUNT`` is an inclusive, evenly spaced range. Every cell is
applied whole with :meth:`Scenario.replace <apf_mj.experiments.scenario.Scenario.replace>` before
any run (a value is never judged alone, as values of several keys may only be valid together),
and the start of every cell is checked against its obstacles.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from apf_mj.errors import ScenarioError, SweepError
from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.scenario.limits import LimitError, check_nesting, toml_value
from apf_mj.io import json_ready

__all__ = [
    "SEED_MAX", "MAX_CELLS", "MAX_SEEDS", "MAX_RUNS", "canonical", "cell_overrides",
    "check_runs", "check_seeds", "make_cells", "normalise_grid", "parse_grid_arg", "parse_seeds",
    "toml_text"
]

#: The largest noise seed.
SEED_MAX = 2**32 - 1
#: Most cells of a grid, and most values of a grid key: each is validated before any run (about
#: 1 ms each).
MAX_CELLS = 10_000
_MAX_RANGE_COUNT = MAX_CELLS
#: Most seeds of a sweep or a benchmark.
MAX_SEEDS = 1_000_000
#: Most runs of a sweep (cells times seeds; each is planned, in memory, before the first).
MAX_RUNS = 1_000_000


def _toml_value(text: str, where: str) -> Any:
    """A value as ``--set`` reads it: TOML, else the bare text (as apf_mj.experiments.scenario
    does); ``where``: the grid argument the error of a value beyond the limits quotes."""
    try:
        return toml_value(text)
    except LimitError as err:
        raise SweepError.about("grid", "expected {expected}, got {got}", value=where,
                               expected=err.expected, got=err.got) from None


def _split_values(text: str) -> list[str]:
    """Split on commas outside brackets, braces and quotes (``[1, 2],[3, 4]`` is two values)."""
    parts: list[str] = []
    depth = 0
    quote = ""
    current: list[str] = []
    for ch in text:
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(current))
            current = []
            continue
        current.append(ch)
    parts.append("".join(current))
    return [p.strip() for p in parts]


def _number(text: str, where: str) -> int | float | None:
    value = _toml_value(text, where)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return value


def _linspace(key: str, text: str) -> list[Any]:
    where = f"{key}={text}"
    start_text, stop_text, count_text = (p.strip() for p in text.split(":"))
    start, stop = _number(start_text, where), _number(stop_text, where)
    if start is None or stop is None or not (math.isfinite(start) and math.isfinite(stop)):
        raise SweepError.about(
            "grid", "expected START:STOP:COUNT with finite numbers START and STOP, got "
            "{start!r} and {stop!r}", value=where, start=start_text, stop=stop_text
        )
    count = _toml_value(count_text, where)
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= _MAX_RANGE_COUNT:
        raise SweepError.about(
            "grid", "expected a COUNT that is an integer from 1 to {most}, got {got!r}",
            value=where, most=_MAX_RANGE_COUNT, got=count_text
        )
    if count > 1 and start == stop:
        raise SweepError.about(
            "grid", "expected START != STOP for COUNT > 1 (the values would repeat), got "
            "{got!r} twice", value=where, got=start_text
        )
    if count == 1:
        return [start]
    if isinstance(start, int) and isinstance(stop, int) and (stop - start) % (count - 1) == 0:
        step = (stop - start) // (count - 1)
        return [start + i * step for i in range(count)]  # integers stay integers
    step = (stop - start) / (count - 1)
    # 12 significant digits: 0.1:0.3:3 gives 0.2, not 0.20000000000000001
    values = [float(f"{start + i * step:.12g}") for i in range(count - 1)]
    return [*values, float(stop)]


def parse_grid_arg(text: str) -> tuple[str, list[Any]]:
    """One grid argument (``apf-mj sweep --grid``): ``KEY=V1,V2,...`` or
    ``KEY=START:STOP:COUNT``.

    Values of a list are read as TOML values like scenario overrides (``2``, ``1.5``,
    ``true``, ``"text"``, ``[0, 1]``), falling back to the bare text; commas inside brackets,
    braces and quotes do not split. A range is ``COUNT`` evenly spaced numbers from ``START`` to
    ``STOP`` inclusive (integers when ``START``, ``STOP`` and the step are integers). Raises
    :class:`SweepError` for an empty key or value, a bad range or repeated values.
    """
    key, sep, values_text = text.partition("=")
    key = key.strip()
    values_text = values_text.strip()
    if not sep or not key:
        raise SweepError.about("grid", "expected KEY=V1,V2,... or KEY=START:STOP:COUNT",
                               value=text)
    if not values_text:
        raise SweepError.about("grid", "expected at least one value after '=', got none",
                               value=text)
    items = _split_values(values_text)
    if len(items) == 1 and items[0].count(":") == 2 and not any(c in items[0] for c in "[{\"'"):
        values = _linspace(key, items[0])
    else:
        if any(not item for item in items):
            raise SweepError.about(
                "grid", "expected non-empty values separated by commas, got an empty value",
                value=text
            )
        values = [_toml_value(item, text) for item in items]
    _check_values(key, values, text)
    return key, values


def _check_values(key: str, values: Sequence[Any], where: str) -> None:
    """The values of the grid key ``key``; ``where``: the text the errors quote."""
    if not key or not isinstance(key, str):
        raise SweepError.about("grid", "expected a dotted scenario key, got {got!r}",
                               value=where, got=key)
    if key.strip() == "seed":
        raise SweepError.about("grid", "the seed is swept with seeds ({seeds}), not in the grid",
                               value=where)
    if len(values) == 0:
        raise SweepError.about("grid", "expected a non-empty list of values, got none",
                               value=where)
    if len(values) > MAX_CELLS:
        raise SweepError.about("grid", "expected at most {most} values, got {count}",
                               value=where, most=MAX_CELLS, count=len(values))
    seen: set[str] = set()
    parts = tuple(p.strip() for p in key.split("."))
    for value in values:
        try:
            check_nesting(value, parts)  # before anything walks it recursively
        except LimitError as err:
            raise SweepError.about("grid", "expected {expected}, got {got}", value=where,
                                   expected=err.expected, got=err.got) from None
        try:
            canon = canonical(value)
        except (TypeError, ValueError):
            raise SweepError.about(
                "grid", "expected TOML-like values (numbers, booleans, strings, arrays, "
                "tables), got {got!r}", value=where, got=value
            ) from None
        if canon in seen:
            raise SweepError.about("grid", "expected distinct values, got {got!r} twice",
                                   value=where, got=value)
        seen.add(canon)


def parse_seeds(text: str) -> list[int]:
    """Seeds ``"0-9"``, ``"3"``, ``"0,2,5"`` or ``"0-4,10"``: sorted, without repeats.

    Each seed is an integer in [0, 2**32 - 1]; a range ``a-b`` needs ``a <= b``. Raises
    :class:`SweepError` otherwise.
    """
    seeds: set[int] = set()
    items = [p.strip() for p in str(text).split(",")]
    count = 0
    if not str(text).strip():
        raise SweepError.about("seeds", "expected seeds such as 0-9, 3, 0,2,5 or 0-4,10, got ''")
    for item in items:
        lo_text, dash, hi_text = item.partition("-")
        try:
            lo = int(lo_text.strip())
            hi = int(hi_text.strip()) if dash else lo
        except ValueError:
            raise SweepError.about(
                "seeds", "expected integers or ranges a-b such as 0-9, got {got!r}", value=text,
                got=item
            ) from None
        if not (0 <= lo <= SEED_MAX and 0 <= hi <= SEED_MAX):
            raise SweepError.about("seeds", "expected seeds in [0, {most}], got {got!r}",
                                   value=text, most=SEED_MAX, got=item)
        if hi < lo:
            raise SweepError.about(
                "seeds", "expected a range a-b with a <= b, got the empty range {got!r}",
                value=text, got=item
            )
        count += hi - lo + 1
        if count > MAX_SEEDS:  # before the seeds are made
            raise SweepError.about("seeds", "expected at most {most} seeds, got more",
                                   value=text, most=MAX_SEEDS)
        seeds.update(range(lo, hi + 1))
    return sorted(seeds)


def check_seeds(seeds: Iterable[int]) -> list[int]:
    """The ``seeds`` argument of :func:`apf_mj.experiments.sweep.sweep` checked: sorted, without
    repeats."""
    out: set[int] = set()
    for seed in seeds:
        if hasattr(seed, "item"):
            seed = seed.item()
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
            raise SweepError.about("seeds", "expected integers in [0, {most}], got {got!r}",
                                   most=SEED_MAX, got=seed)
        out.add(seed)
        if len(out) > MAX_SEEDS:  # a range of a billion is not walked to its end
            raise SweepError.about("seeds", "expected at most {most} seeds, got more",
                                   most=MAX_SEEDS)
    if not out:
        raise SweepError.about("seeds", "expected at least one seed, got none")
    return sorted(out)


# --------------------------------------------------------------------------------------------
# Cells and their scenarios
# --------------------------------------------------------------------------------------------


def canonical(value: Any) -> str:
    """A value's identity in results.jsonl (JSON text; 1 and 1.0 differ as in TOML)."""
    return json.dumps(json_ready(value), sort_keys=True, allow_nan=False)


def toml_text(value: Any) -> str:
    """``value`` written as a TOML value, for an override ``key=<text>``."""
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return (
            "{"
            + ", ".join(f"{json.dumps(str(k))} = {toml_text(v)}" for k, v in value.items())
            + "}"
        )
    raise SweepError.about(
        "grid", "expected TOML-like values (numbers, booleans, strings, arrays, tables), got "
        "{got!r}", got=value
    )


def cell_overrides(cell: Mapping[str, Any]) -> list[str]:
    """A cell as scenario overrides: ``["key=<TOML text>", ...]``."""
    return [f"{key}={toml_text(value)}" for key, value in cell.items()]


def _relabel(err: ScenarioError, base: Scenario, cell: Mapping[str, Any]) -> ScenarioError:
    """The error of an override, blamed on the grid values that caused it."""
    return err.blamed_on("grid", " ".join(cell_overrides(cell)), base.source)


@dataclass(frozen=True)
class _StartCheckWorld:
    """What :func:`apf_mj.sim.start.check_start` reads of a world, without compiling
    obstacles."""

    handles: Any
    obstacle_xy: Any
    obstacle_radius_m: Any


def _check_starts(base: Scenario, cells: Sequence[dict], scenarios: Sequence[Scenario]) -> None:
    """Reject a cell whose start footprint overlaps an obstacle, before any run.

    The footprint comes from the robot's own model (compiled alone: 5 ms, where the whole world
    takes 60 ms), which is the root of every world built for it.
    """
    import numpy as np

    from apf_mj.sim.scene import obstacle_effective_radius_m
    from apf_mj.sim.start import check_start

    handles: dict[Any, Any] = {}
    for cell, scenario in zip(cells, scenarios, strict=True):
        robot = _robot_handles(scenario, handles)
        obstacles = scenario.obstacles
        stand_in = _StartCheckWorld(
            robot,
            np.array([[o.x_m, o.y_m] for o in obstacles], dtype=float).reshape(-1, 2),
            np.array([obstacle_effective_radius_m(o.radius_m) for o in obstacles], dtype=float),
        )
        try:
            check_start(scenario, stand_in)  # type: ignore[arg-type]
        except ScenarioError as err:
            if not cell:
                raise
            raise _relabel(err, base, cell) from None


def grid_warnings(base: Scenario, grid: dict[str, list[Any]]) -> list[str]:
    """The likely unit mistakes (:func:`apf_mj.experiments.runner.unit_warnings`) of the base
    scenario and
    of every grid value, each once; the robots are compiled alone."""
    from apf_mj.experiments.runner import unit_warnings

    scenarios = [base]
    for key, values in grid.items():
        for value in values:
            try:
                scenarios.append(base.replace(cell_overrides({key: value})))
            except ScenarioError:
                continue  # reported by make_cells
    handles: dict[Any, Any] = {}
    seen: dict[str, None] = {}
    for scenario in scenarios:
        for line in unit_warnings(scenario, _robot_handles(scenario, handles)):
            seen.setdefault(line, None)
    return list(seen)


def _robot_handles(scenario: Scenario, known: dict[Any, Any]) -> Any:
    """The handles of ``scenario``'s robot, its model compiled alone once per robot into
    ``known``."""
    from apf_mj.sim.robot import robot_handles
    from apf_mj.sim.robot_contract import compile_robot_file

    robot = scenario.robot_model
    if robot not in known:
        known[robot] = robot_handles(compile_robot_file(robot.path, robot.shown))
    return known[robot]


def normalise_grid(grid: Mapping[str, Sequence[Any]] | None) -> dict[str, list[Any]]:
    """The ``grid`` argument of :func:`apf_mj.experiments.sweep.sweep` checked: stripped keys,
    plain values."""
    if grid is None:
        return {}
    if not isinstance(grid, Mapping):
        raise SweepError.about("grid", "expected a dict of key -> list of values, got {got!r}",
                               got=grid)
    out: dict[str, list[Any]] = {}
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
            raise SweepError.about("grid", "expected a list of values, got {got!r}", value=key,
                                   got=values)
        values = [v.item() if hasattr(v, "item") else v for v in values]
        _check_values(str(key), values, str(key))
        clean = str(key).strip()
        if clean in out:
            raise SweepError.about("grid", "expected each key once, got it twice", value=clean)
        out[clean] = values
    return out


def check_runs(grid: Mapping[str, Sequence[Any]], seeds: Sequence[int]) -> None:
    """A grid of at most :data:`MAX_CELLS` cells and at most :data:`MAX_RUNS` runs with
    ``seeds``, checked before any cell is made."""
    cells = math.prod(len(values) for values in grid.values())
    if cells > MAX_CELLS:
        raise SweepError.about("grid", "expected at most {most} cells, got {count}",
                               most=MAX_CELLS, count=cells)
    if cells * len(seeds) > MAX_RUNS:
        raise SweepError.about("seeds", "expected at most {most} runs (cells times seeds), got "
                               "{count}", most=MAX_RUNS, count=cells * len(seeds))


def make_cells(base: Scenario, grid: dict[str, list[Any]]) -> tuple[list[dict], list[Scenario]]:
    """Every cell of the grid (last key fastest) and its validated scenario.

    Cells are validated whole, never a value alone: ``sensors.lidar.enabled=true`` with
    ``controller.map=sensed`` is valid although the second alone is not. The first invalid cell
    is a :class:`ScenarioError` blamed on that cell's values (``grid: k1=v1 k2=v2``).
    """
    check_runs(grid, ())
    cells = [dict(zip(grid, combo, strict=True)) for combo in itertools.product(*grid.values())]
    scenarios = []
    for cell in cells:
        try:
            scenarios.append(base.replace(cell_overrides(cell)))
        except ScenarioError as err:
            raise _relabel(err, base, cell) from None
    _check_starts(base, cells, scenarios)
    return cells, scenarios

