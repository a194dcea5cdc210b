"""The ``[[obstacles]]`` table by shape: parsing (each shape takes only its own keys), the
checks of a shape's geometry, and the words messages use for an obstacle."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario.geometry import (
    MOTION_KEYS,
    SHAPE_KEYS,
    SHAPE_REQUIRED,
    signed_distance_m,
)
from apf_mj.experiments.scenario.parse import check_keys, parse_scalar, parse_value
from apf_mj.experiments.scenario.schema import Obstacle
from apf_mj.experiments.scenario.spec import (
    PathT,
    fmt_path,
    got,
    has_default,
    hints,
    key_fields,
    num,
    what,
)

__all__ = [
    "parse_obstacle", "check_shape", "describe_obstacle", "point_inside", "shape_keys_text",
    "common_keys"
]


def shape_keys_text(shape: str) -> str:
    """``shape, x_m, y_m, ...``: the keys of ``shape``, for messages."""
    return ", ".join(SHAPE_KEYS[shape])


def common_keys(old: str, new: str) -> tuple[str, ...]:
    """The keys two shapes share (``shape`` itself included)."""
    return tuple(k for k in SHAPE_KEYS[old] if k in SHAPE_KEYS[new])


def parse_obstacle(raw: Any, path: PathT, source: str) -> Obstacle:
    """Validate one ``[[obstacles]]`` table: its ``shape`` first, then that shape's keys."""
    if not isinstance(raw, Mapping):
        raise ScenarioError(source, fmt_path(path), "a table", got(raw))
    fields = {f.name: (f, spec) for f, spec in key_fields(Obstacle)}
    types_of = hints(Obstacle)
    shape_path = fmt_path((*path, "shape"))
    shape = "circle"
    if "shape" in raw:
        shape = parse_scalar(str, fields["shape"][1], raw["shape"], (*path, "shape"), source)
    own = SHAPE_KEYS[shape]
    for k, value in raw.items():
        if k in fields and k not in own:
            why = "boxes and walls do not move; " if k in MOTION_KEYS else ""
            err = ScenarioError(
                source,
                fmt_path((*path, k)),
                f'no {k} for shape "{shape}" ({why}its keys: {shape_keys_text(shape)})',
                got(value),
            )
            err.related = (shape_path,)
            raise err
    check_keys(raw, own, path, source)
    values: dict[str, Any] = {}
    for name in own:
        f, spec = fields[name]
        sub = (*path, name)
        for_shape = name in SHAPE_REQUIRED[shape]
        required = for_shape or not has_default(f)
        if name in raw:
            values[name] = parse_value(types_of[name], spec, raw[name], sub, source)
            if values[name] is not None or not required:
                continue
        elif not required:
            continue
        extra = f' for shape "{shape}"' if for_shape else ""
        err = ScenarioError(
            source, fmt_path(sub), f"{what(types_of[name], spec)} (required{extra})",
            got(raw[name]) if name in raw else "nothing",
        )
        err.related = (shape_path,) if for_shape else ()
        raise err
    return Obstacle(**values)


def check_shape(ob: Obstacle, key: str, source: str) -> None:
    """A wall needs two distinct ends (a box's sizes are checked as keys: > 0)."""
    if ob.shape == "wall" and ob.x2_m == ob.x_m and ob.y2_m == ob.y_m:
        err = ScenarioError(
            source,
            f"{key}.x2_m",
            f"a wall end other than its first end x_m = {num(ob.x_m)}, y_m = {num(ob.y_m)} "
            "(a wall of length > 0)",
            f"x2_m = {num(ob.x2_m)}, y2_m = {num(ob.y2_m)}",  # type: ignore[arg-type]
        )
        err.related = (f"{key}.y2_m", f"{key}.x_m", f"{key}.y_m")
        raise err


def describe_obstacle(ob: Obstacle) -> str:
    """An obstacle's geometry in words, as the messages quote it."""
    fp = ob.footprint
    if ob.shape == "box":
        return (f"a box centred at x_m = {num(ob.x_m)}, y_m = {num(ob.y_m)}, "
                f"{num(ob.size_x_m)} by {num(ob.size_y_m)} m, "  # type: ignore[arg-type]
                f"yaw_rad = {num(ob.yaw_rad)}")
    if ob.shape == "wall":
        return (f"a wall from x_m = {num(ob.x_m)}, y_m = {num(ob.y_m)} to "
                f"x2_m = {num(ob.x2_m)}, y2_m = {num(ob.y2_m)}, "  # type: ignore[arg-type]
                f"{num(ob.thickness_m)} m thick")
    return f"centre x_m = {num(ob.x_m)}, y_m = {num(ob.y_m)}, radius {num(fp.radius_m)} m"


def point_inside(ob: Obstacle, x_m: float, y_m: float) -> str | None:
    """None when ``(x_m, y_m)`` lies outside ``ob`` (at its start position); else how it lies
    inside, in words (the ``got`` of a message)."""
    fp = ob.footprint
    if fp.kind == "circle":
        distance = math.hypot(x_m - fp.x_m, y_m - fp.y_m)
        if distance < fp.radius_m:
            return f"x_m = {num(x_m)}, y_m = {num(y_m)}, {distance:.3g} m from its centre"
        return None
    depth = -signed_distance_m(fp, x_m, y_m)
    if depth > 0:
        return f"x_m = {num(x_m)}, y_m = {num(y_m)}, {depth:.3g} m inside it"
    return None
