"""A world under construction: obstacles and waypoints in the course frame (start at the origin
facing +x), turned onto the world by one angle and written as a TOML-shaped scenario dict.

Every coordinate is rounded to the millimetre (angles to 1e-4 rad) before the path check sees
it, so the file holds exactly the world that was checked.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

__all__ = ["Layout"]


def _mm(v: float) -> float:
    return round(float(v), 3)


def _rad(v: float) -> float:
    return round(math.remainder(float(v), 2.0 * math.pi), 4)


class Layout:
    """Obstacles and waypoints of one world in the course frame; :meth:`scenario` turns them
    by ``yaw_rad`` about the start and writes the scenario dict."""

    def __init__(self, height_m: float) -> None:
        self.height_m = float(height_m)
        self.obstacles: list[dict[str, Any]] = []
        self.waypoints: list[tuple[float, float]] = []

    def circle(self, x_m: float, y_m: float, radius_m: float) -> None:
        """A post."""
        self.obstacles.append({"shape": "circle", "x_m": x_m, "y_m": y_m,
                               "radius_m": radius_m, "height_m": self.height_m})

    def box(self, x_m: float, y_m: float, size_x_m: float, size_y_m: float,
            yaw_rad: float) -> None:
        """A box centred at ``(x_m, y_m)``."""
        self.obstacles.append({"shape": "box", "x_m": x_m, "y_m": y_m, "size_x_m": size_x_m,
                               "size_y_m": size_y_m, "yaw_rad": yaw_rad,
                               "height_m": self.height_m})

    def wall(self, x_m: float, y_m: float, x2_m: float, y2_m: float,
             thickness_m: float) -> None:
        """A wall along the segment; none for a segment shorter than a millimetre."""
        if math.hypot(x2_m - x_m, y2_m - y_m) < 1e-3:
            return
        self.obstacles.append({"shape": "wall", "x_m": x_m, "y_m": y_m, "x2_m": x2_m,
                               "y2_m": y2_m, "thickness_m": thickness_m,
                               "height_m": self.height_m})

    def room(self, x0_m: float, x1_m: float, half_width_m: float, thickness_m: float) -> None:
        """Four walls round ``x0_m..x1_m`` by ``-half_width_m..half_width_m`` (inner faces),
        the long ones run on to close the corners."""
        c = half_width_m + thickness_m / 2.0
        x0, x1 = x0_m - thickness_m / 2.0, x1_m + thickness_m / 2.0
        self.wall(x0 - thickness_m / 2.0, -c, x1 + thickness_m / 2.0, -c, thickness_m)
        self.wall(x0 - thickness_m / 2.0, c, x1 + thickness_m / 2.0, c, thickness_m)
        self.wall(x0, -c, x0, c, thickness_m)
        self.wall(x1, -c, x1, c, thickness_m)

    def walker(self, points: Sequence[tuple[float, float]], radius_m: float, speed_mps: float,
               start_time_s: float, height_m: float) -> None:
        """A person of ``radius_m`` walking ``points`` (from the first) and stopping at the
        last."""
        (x, y), rest = points[0], points[1:]
        self.obstacles.append({"shape": "circle", "x_m": x, "y_m": y, "radius_m": radius_m,
                               "height_m": height_m, "path": [list(p) for p in rest],
                               "speed_mps": speed_mps, "start_time_s": start_time_s})

    def waypoint(self, x_m: float, y_m: float) -> None:
        """A point of the route, reached in turn before the goal."""
        self.waypoints.append((x_m, y_m))

    def scenario(self, name: str, robot: str, goal_xy: tuple[float, float],
                 tolerance_m: float, yaw_rad: float, friction: float = 1.0,
                 duration_s: float = 60.0) -> dict[str, Any]:
        """The TOML-shaped scenario dict of the world turned by ``yaw_rad`` about the start
        (no ``[controller]`` table)."""
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)

        def turn(x: float, y: float) -> tuple[float, float]:
            return _mm(c * x - s * y), _mm(s * x + c * y)

        obstacles = []
        for o in self.obstacles:
            out = dict(o)
            out["x_m"], out["y_m"] = turn(o["x_m"], o["y_m"])
            if o["shape"] == "wall":
                out["x2_m"], out["y2_m"] = turn(o["x2_m"], o["y2_m"])
            if o["shape"] == "box":
                out["yaw_rad"] = _rad(o["yaw_rad"] + yaw_rad)
            if "path" in o:
                out["path"] = [list(turn(*p)) for p in o["path"]]
                out["speed_mps"] = round(float(o["speed_mps"]), 3)
                out["start_time_s"] = round(float(o["start_time_s"]), 2)
            for key in ("radius_m", "size_x_m", "size_y_m", "thickness_m", "height_m"):
                if key in out:
                    out[key] = _mm(out[key])
            obstacles.append(out)
        gx, gy = turn(*goal_xy)
        data: dict[str, Any] = {
            "name": name,
            "robot": robot,
            "duration_s": float(duration_s),
            "start": {"x_m": 0.0, "y_m": 0.0, "heading_rad": _rad(yaw_rad)},
            "goal": {"x_m": gx, "y_m": gy, "tolerance_m": float(tolerance_m)},
            "floor": {"friction": round(float(friction), 2)},
        }
        if obstacles:
            data["obstacles"] = obstacles
        if self.waypoints:
            data["waypoints"] = [dict(zip(("x_m", "y_m"), turn(*p), strict=True))
                                 for p in self.waypoints]
        return data
