"""Values that are valid but almost surely a unit mistake, one warning line each (``--strict``
makes them errors); the rules are listed in docs/scenario-keys.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from typing import Any

from apf_mj.experiments.scenario.document import Scenario

__all__ = ["plausibility_warnings", "ARENA_MIN_SPAN_M"]

#: The arena a distance is compared with is at least this wide.
ARENA_MIN_SPAN_M: float = 10.0
#: Coordinates, not distances.
_COORDINATES = ("x_m", "y_m", "x2_m", "y2_m")
_TWO_PI = 2.0 * math.pi


def _numbers(obj: Any, prefix: str) -> Iterator[tuple[str, float]]:
    """Every number of a scenario's tables as (dotted key, value); array items as ``key[i]``."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            if f.name in ("notes", "allow_import", "source", "expect"):
                continue
            if f.name == "params" and prefix == "controller":  # written flat in the table
                yield from _numbers(getattr(obj, f.name), prefix)
                continue
            yield from _numbers(getattr(obj, f.name), f"{prefix}.{f.name}" if prefix else f.name)
    elif isinstance(obj, tuple) and obj and dataclasses.is_dataclass(obj[0]):
        for i, item in enumerate(obj):
            yield from _numbers(item, f"{prefix}[{i}]")
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield prefix, float(obj)


def _arena_span_m(s: Scenario) -> float:
    xs = [s.start.x_m, s.goal.x_m, *(w.x_m for w in s.waypoints)]
    ys = [s.start.y_m, s.goal.y_m, *(w.y_m for w in s.waypoints)]
    for o in s.obstacles:
        xs += [o.x_m, *(p[0] for p in o.path)]
        ys += [o.y_m, *(p[1] for p in o.path)]
        if o.shape != "circle":  # a box's or a wall's corners
            corners = o.footprint.corners()
            xs += [c[0] for c in corners]
            ys += [c[1] for c in corners]
    return max(ARENA_MIN_SPAN_M, math.hypot(max(xs) - min(xs), max(ys) - min(ys)))


def _key_name(key: str) -> str:
    return key.rsplit(".", 1)[-1].split("[")[0]


def plausibility_warnings(scenario: Scenario, max_speed_mps: float | None = None,
                          max_yaw_rate_radps: float | None = None) -> list[str]:
    """One line per suspicious value of ``scenario`` (see the module notes): ``<source>:
    <key>: <value> ...``. ``max_speed_mps`` and ``max_yaw_rate_radps`` are the robot's."""
    out: list[str] = []
    span = _arena_span_m(scenario)
    where = scenario.source
    for key, value in _numbers(scenario, ""):
        name = _key_name(key)
        if name.endswith("_rad") and abs(value) > _TWO_PI:
            out.append(f"{where}: {key}: {value:g} rad is more than a full turn; degrees? "
                       f"({value:g} deg is {math.radians(value):.4g} rad)")
        elif name.endswith("_deg") and 0.0 < abs(value) <= _TWO_PI:
            out.append(f"{where}: {key}: {value:g} deg is a sliver of a turn; radians? "
                       f"({value:g} rad is {math.degrees(value):.4g} deg)")
        elif key.startswith("controller.") and name.endswith("_mps") and max_speed_mps \
                and value > 1.001 * max_speed_mps:
            out.append(f"{where}: {key}: {value:g} m/s is faster than the robot's top speed "
                       f"{max_speed_mps:.3g} m/s; cm/s?")
        elif key.startswith("controller.") and name.endswith("_radps") and max_yaw_rate_radps \
                and value > 1.001 * max_yaw_rate_radps:
            out.append(f"{where}: {key}: {value:g} rad/s is faster than the robot's top yaw rate "
                       f"{max_yaw_rate_radps:.3g} rad/s; deg/s?")
        elif name.endswith("_m") and name not in _COORDINATES and not key.startswith(
                ("sim.", "sensors.")):
            if value > span:
                out.append(f"{where}: {key}: {value:g} m is larger than the whole arena "
                           f"({span:.3g} m across); millimetres or centimetres?")
            elif 0.0 < value < 1e-3:
                out.append(f"{where}: {key}: {value:g} m is less than a millimetre; metres "
                           "expected")
    return out
