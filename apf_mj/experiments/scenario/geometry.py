"""The shapes of ``[[obstacles]]``: which keys each shape takes, and its footprint on the floor.

A ``circle`` is a post (``radius_m``); a ``box`` is a rectangle of full sizes ``size_x_m`` by
``size_y_m`` about its centre ``x_m, y_m``, turned by ``yaw_rad``; a ``wall`` is a box along the
segment from ``x_m, y_m`` to ``x2_m, y2_m`` (as long as the segment, ``thickness_m`` across).
:func:`footprint` reduces any of them to a circle or a box (:class:`Footprint`); it reads only
attributes, so it works on :class:`apf_mj.experiments.scenario.Obstacle` and on any look-alike (a
circle where ``shape`` is absent). No heavy imports: the schema and the scene both use it.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from apf_mj.control.interface import MapObstacle
from apf_mj.sim.names import POINT_OBSTACLE_RADIUS_M

__all__ = [
    "OBSTACLE_SHAPES", "SHAPE_KEYS", "SHAPE_REQUIRED", "MOTION_KEYS", "Footprint", "footprint",
    "wall_box", "signed_distance_m"
]

#: Accepted values of ``obstacles[].shape``.
OBSTACLE_SHAPES: tuple[str, ...] = ("circle", "box", "wall")

#: The keys each shape takes, in the order messages list them and ``to_dict`` writes them.
SHAPE_KEYS: dict[str, tuple[str, ...]] = {
    "circle": ("shape", "x_m", "y_m", "radius_m", "height_m", "path", "speed_mps", "path_mode",
               "start_time_s"),
    "box": ("shape", "x_m", "y_m", "size_x_m", "size_y_m", "yaw_rad", "height_m"),
    "wall": ("shape", "x_m", "y_m", "x2_m", "y2_m", "thickness_m", "height_m"),
}
#: The keys of a moving obstacle (a circle's only).
MOTION_KEYS: tuple[str, ...] = ("path", "speed_mps", "path_mode", "start_time_s")
#: The keys a shape needs that other shapes do not take (unset by default).
SHAPE_REQUIRED: dict[str, tuple[str, ...]] = {
    "circle": (),
    "box": ("size_x_m", "size_y_m"),
    "wall": ("x2_m", "y2_m"),
}


class Footprint(NamedTuple):
    """An obstacle's outline on the floor: a circle or a (turned) box."""

    kind: str
    """``"circle"`` or ``"box"`` (a wall is a box)."""
    x_m: float
    y_m: float
    """The centre."""
    half_x_m: float
    half_y_m: float
    """A box's half sizes along its own axes; a circle's radius twice."""
    yaw_rad: float
    """A box's rotation about z; 0 for a circle."""
    radius_m: float
    """A circle's radius as built (a point obstacle is a thin post); a box's half-diagonal, the
    radius of the circle round it."""

    def map_obstacle(self, index: int = 0, radius_m: float | None = None) -> MapObstacle:
        """The obstacle as a controller's map holds it (a circle of ``radius_m``, default the
        built radius; a box with its half sizes and yaw, radius 0)."""
        if self.kind == "box":
            return MapObstacle(self.x_m, self.y_m, 0.0, index=index, shape="box",
                               half_x_m=self.half_x_m, half_y_m=self.half_y_m,
                               yaw_rad=self.yaw_rad)
        r = self.radius_m if radius_m is None else float(radius_m)
        return MapObstacle(self.x_m, self.y_m, r, index=index)

    def outline(self, margin_m: float = 0.0, arc_segments: int = 8) -> list[tuple[float, float]]:
        """The outline grown by ``margin_m``, as a closed polygon (the first point repeated
        last): a box's is a rounded rectangle (``arc_segments`` segments per quarter round each
        corner, none for no margin), a circle's a circle of ``4 * arc_segments`` segments."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        m = max(float(margin_m), 0.0)
        local: list[tuple[float, float]] = []
        if self.kind == "box":
            n = max(1, int(arc_segments)) if m > 0 else 0
            for q, (sx, sy) in enumerate(((1, 1), (-1, 1), (-1, -1), (1, -1))):
                for k in range(n + 1):
                    t = (q + k / n) * math.pi / 2.0 if n else 0.0
                    local.append((sx * self.half_x_m + m * math.cos(t),
                                  sy * self.half_y_m + m * math.sin(t)))
        else:
            n = 4 * max(1, int(arc_segments))
            r = self.radius_m + m
            local = [(r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n))
                     for k in range(n)]
        local.append(local[0])
        return [(self.x_m + c * px - s * py, self.y_m + s * px + c * py) for px, py in local]

    def corners(self) -> list[tuple[float, float]]:
        """A box's four corners, counter-clockwise (a circle's bounding square, unturned)."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        out = []
        for lx, ly in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
            px, py = lx * self.half_x_m, ly * self.half_y_m
            out.append((self.x_m + c * px - s * py, self.y_m + s * px + c * py))
        return out


def wall_box(x_m: float, y_m: float, x2_m: float, y2_m: float,
             thickness_m: float) -> tuple[float, float, float, float, float]:
    """The box of a wall: ``(centre x, centre y, half length, half thickness, yaw)``."""
    dx, dy = x2_m - x_m, y2_m - y_m
    return ((x_m + x2_m) / 2.0, (y_m + y2_m) / 2.0, math.hypot(dx, dy) / 2.0,
            thickness_m / 2.0, math.atan2(dy, dx))


def footprint(o: Any) -> Footprint:
    """The outline of obstacle ``o`` at its start position (see the module notes)."""
    shape = getattr(o, "shape", "circle") or "circle"
    if shape in ("box", "wall"):
        missing = [k for k in SHAPE_REQUIRED[shape] if getattr(o, k, None) is None]
        if missing:
            raise ValueError(f"a {shape} needs {' and '.join(missing)}")
    if shape == "box":
        hx, hy = float(o.size_x_m) / 2.0, float(o.size_y_m) / 2.0
        return Footprint("box", float(o.x_m), float(o.y_m), hx, hy,
                         float(getattr(o, "yaw_rad", 0.0)), math.hypot(hx, hy))
    if shape == "wall":
        cx, cy, hx, hy, yaw = wall_box(float(o.x_m), float(o.y_m), float(o.x2_m),
                                       float(o.y2_m), float(o.thickness_m))
        return Footprint("box", cx, cy, hx, hy, yaw, math.hypot(hx, hy))
    if shape != "circle":
        raise ValueError(f"unknown obstacle shape {shape!r}; known: {', '.join(OBSTACLE_SHAPES)}")
    r = max(float(o.radius_m), POINT_OBSTACLE_RADIUS_M)
    return Footprint("circle", float(o.x_m), float(o.y_m), r, r, 0.0, r)


def signed_distance_m(fp: Footprint, x_m: float, y_m: float) -> float:
    """Distance from ``(x_m, y_m)`` to the outline ``fp`` (negative inside)."""
    return fp.map_obstacle().distance_m(x_m, y_m)
