# cython: annotation_typing=False
"""Obstacles from a range scan, for controllers that sense their map instead of knowing it.

:func:`scan_points` turns a scan's hits into point obstacles in the world frame (seen from the
pose estimate), thinned so that no two are closer than a spacing; :class:`SensedMap` keeps the
last scan's points between scans and joins them to the known map, returning the same tuple
object while nothing changes (so a controller's :class:`~apf_mj.control.fields.ObstacleArrays` is
not rebuilt every tick). The built-in laws use both (docs/controllers.md, "Sensed maps");
:class:`ScanMemory` keeps hits for a while, for ``apf_robust``'s plan over a sensed map.
Compiled by Cython where the extension is built (types in ``perception.pxd``).
"""

from __future__ import annotations

import math

from apf_mj.control.interface import MapObstacle, Pose, Scan

__all__ = ["scan_points", "thin_points", "SensedMap", "ScanMemory", "SENSED_INDEX"]

#: ``MapObstacle.index`` of a sensed point (it is no obstacle of the scenario).
SENSED_INDEX = -1


def scan_points(scan: Scan, pose: Pose, spacing_m: float) -> tuple[MapObstacle, ...]:
    """The scan's hits as point obstacles in the world frame, in beam order, each at least
    ``spacing_m`` from the one kept before it (0 keeps every hit)."""
    return thin_points(scan.hits_xy(pose), spacing_m)


def thin_points(points, spacing_m: float) -> tuple[MapObstacle, ...]:
    """Points ``(x, y)`` in order as point obstacles, each at least ``spacing_m`` from the one
    kept before it."""
    out: list[MapObstacle] = []
    last_x = last_y = math.inf
    spacing2 = spacing_m * spacing_m
    for x, y in points:
        if (x - last_x) ** 2 + (y - last_y) ** 2 >= spacing2 or not out:
            out.append(MapObstacle(x, y, 0.0, index=SENSED_INDEX))
            last_x, last_y = x, y
    return tuple(out)


class SensedMap:
    """The known map plus the points of the last scan (see the module notes)."""

    def __init__(self, spacing_m: float) -> None:
        if not (spacing_m >= 0.0 and spacing_m < math.inf):
            raise ValueError(f"spacing_m: expected a finite value >= 0, got {spacing_m!r}")
        self.spacing_m = float(spacing_m)
        self.points = ()
        self.active = True
        self._known = None
        self._joined = ()

    def reset(self, active: bool = True) -> None:
        """Forget every scan (a new run); ``active`` False ignores the scans (a known map)."""
        self.active = active
        self.points = ()
        self._known = None
        self._joined = ()

    def update(self, known: tuple[MapObstacle, ...], scan: Scan | None,
               pose: Pose) -> tuple[MapObstacle, ...]:
        """The map to steer by this tick: ``known`` and the last scan's points."""
        if scan is not None and self.active:
            self.points = scan_points(scan, pose, self.spacing_m)
            self._known = None
        if not self.points:
            return known
        if known is not self._known:
            self._known = known
            self._joined = tuple(known) + self.points
        return self._joined


class ScanMemory:
    """Scan hits remembered for planning: one point per grid cell of ``cell_m``, forgotten
    ``memory_s`` after the scan that last hit the cell (a person's trail fades, a wall in view
    stays). ``changed`` is set by every scan that adds a cell."""

    def __init__(self, cell_m: float, memory_s: float) -> None:
        if not (cell_m > 0.0 and cell_m < math.inf and memory_s > 0.0):
            raise ValueError(f"cell_m and memory_s: expected values > 0, got {cell_m!r}, "
                             f"{memory_s!r}")
        self.cell_m = float(cell_m)
        self.memory_s = float(memory_s)
        self._cells: dict[tuple[int, int], tuple[float, float, float]] = {}
        self.changed = False

    def add(self, scan: Scan, pose: Pose) -> None:
        """Remember the scan's hits, seen from ``pose`` (the estimate)."""
        self.add_points(scan.hits_xy(pose), scan.t_s)

    def add_points(self, points, t_s: float) -> None:
        """Remember points ``(x, y)`` seen at ``t_s``."""
        h = self.cell_m
        cells = self._cells
        for x, y in points:
            key = (math.floor(x / h), math.floor(y / h))
            if key not in cells:
                self.changed = True
            cells[key] = (x, y, t_s)

    def unseen(self, scan: Scan, pose: Pose, reach_m: float) -> tuple[MapObstacle, ...]:
        """The points remembered (at ``scan.t_s``, older ones dropped) that ``scan`` cannot
        see from ``pose``: outside its field of view, or nearer its sensor than its least
        range; only those within ``reach_m`` of the sensor. A lidar that sees the whole turn
        leaves only the near ones."""
        self._forget(scan.t_s)
        ox, oy = scan.origin_xy(pose)
        yaw = pose.heading_rad + scan.mount_yaw_rad
        full = scan.full_turn
        near2 = scan.range_min_m * scan.range_min_m
        reach2 = reach_m * reach_m
        out: list[MapObstacle] = []
        for x, y, _ in self._cells.values():
            dx = x - ox
            dy = y - oy
            d2 = dx * dx + dy * dy
            if d2 > reach2:
                continue
            if d2 >= near2:
                if full or scan.sees(math.atan2(dy, dx) - yaw):
                    continue
            out.append(MapObstacle(x, y, 0.0, index=SENSED_INDEX))
        return tuple(out)

    def _forget(self, t_s: float) -> None:
        """Drop the points last seen more than ``memory_s`` before ``t_s``."""
        horizon = t_s - self.memory_s
        self._cells = {k: v for k, v in self._cells.items() if v[2] >= horizon}

    def points(self, t_s: float) -> tuple[MapObstacle, ...]:
        """The points remembered at ``t_s`` (older ones are dropped), as point obstacles."""
        self._forget(t_s)
        self.changed = False
        return tuple(MapObstacle(x, y, 0.0, index=SENSED_INDEX)
                     for x, y, _ in self._cells.values())
