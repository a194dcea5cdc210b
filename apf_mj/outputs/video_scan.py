"""The lidar's scans as the outputs draw them: each scan's hits in the world frame, seen from the
robot's true pose at the scan's time (what the sensor saw, not what the odometry believed), and
the video's overlay of the latest scan (:mod:`apf_mj.outputs.video`); the plot's scan panels
(:mod:`apf_mj.outputs.plot_scan`) use the same geometry.

Numpy only: no matplotlib, no renderer.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from apf_mj.sim.trace import COLUMN, Trace

__all__ = [
    "MAX_SCAN_MARKERS", "MAX_SCAN_RAYS", "ScanOverlay", "scan_hits", "scan_origin", "scan_rows"
]

#: At most this many hits of a scan are drawn in a video frame (evenly strided beyond).
MAX_SCAN_MARKERS: int = 150
#: At most this many rays (towards a hit) of a scan are drawn in a video frame.
MAX_SCAN_RAYS: int = 36


def scan_rows(t_s: np.ndarray, scans: Sequence) -> np.ndarray:
    """The trace row nearest each scan's time (a scan is taken at a control tick's time)."""
    t = np.asarray(t_s, dtype=float)
    times = np.array([float(s.t_s) for s in scans], dtype=float)
    if len(t) < 2 or not len(times):
        return np.zeros(len(times), dtype=np.intp)
    right = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    left = right - 1
    nearest = np.where(np.abs(t[right] - times) < np.abs(times - t[left]), right, left)
    return nearest.astype(np.intp)


def scan_origin(scan, x_m: float, y_m: float, heading_rad: float) -> tuple[float, float]:
    """Where the sensor sat in the world, for the robot's base at ``x_m, y_m, heading_rad``."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    return (
        x_m + c * scan.mount_x_m - s * scan.mount_y_m,
        y_m + s * scan.mount_x_m + c * scan.mount_y_m,
    )


def scan_hits(scan, x_m: float, y_m: float, heading_rad: float) -> np.ndarray:
    """The finite hits of ``scan`` in the world frame (K, 2), for the base at that pose: the
    points :meth:`Scan.hits_xy <apf_mj.control.interface.Scan.hits_xy>` gives, as an array."""
    ranges = np.asarray(scan.ranges_m, dtype=float)
    angles = np.asarray(scan.angles_rad, dtype=float)
    hit = np.isfinite(ranges)
    ox, oy = scan_origin(scan, x_m, y_m, heading_rad)
    bearing = heading_rad + scan.mount_yaw_rad + angles[hit]
    r = ranges[hit]
    return np.column_stack([ox + r * np.cos(bearing), oy + r * np.sin(bearing)])


_Marks = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""A scan's marks: the dashes' starts and ends, the rays' starts and ends, each (M, 3)."""


def _strided(n: int, most: int) -> np.ndarray:
    """At most ``most`` evenly strided indices of ``n``."""
    if n <= most:
        return np.arange(n)
    return np.arange(0, n, math.ceil(n / most))


class ScanOverlay:
    """The latest scan at each trace row as the line segments a video frame draws, at the
    sensor's height: a dot-like dash of ``dash_m`` along the beam ending at each hit (at most
    :data:`MAX_SCAN_MARKERS`, evenly strided) and a fan of rays to every few hits (at most
    :data:`MAX_SCAN_RAYS`), from ``ray_start_m`` (or the scan's shortest range, if farther)
    off the sensor so the robot itself stays clear; computed once per scan, when first drawn."""

    def __init__(self, trace: Trace, z_m: float, dash_m: float, ray_start_m: float = 0.0) -> None:
        self._scans = list(trace.scans)
        d = trace.data
        self._t = d[:, COLUMN["t_s"]]
        self._times = np.array([float(s.t_s) for s in self._scans], dtype=float)
        rows = scan_rows(self._t, self._scans)
        self._pose = d[rows][:, [COLUMN["x_m"], COLUMN["y_m"], COLUMN["heading_rad"]]]
        self.z_m = float(z_m)
        self.dash_m = float(dash_m)
        self.ray_start_m = float(ray_start_m)
        self._cache: dict[int, _Marks] = {}

    def __len__(self) -> int:
        return len(self._scans)

    def latest(self, row: int) -> int:
        """Index of the latest scan taken by trace row ``row`` (-1: none yet)."""
        if not len(self._scans):
            return -1
        return int(np.searchsorted(self._times, self._t[row] + 1e-9, side="right")) - 1

    def segments(self, row: int) -> _Marks:
        """The latest scan's marks at trace row ``row``: the hits' dashes' starts and ends and
        the rays' starts and ends, each (M, 3); all empty before the first scan."""
        k = self.latest(row)
        if k < 0:
            empty = np.zeros((0, 3))
            return empty, empty, empty, empty
        cached = self._cache.get(k)
        if cached is None:
            cached = self._cache[k] = self._build(k)
        return cached

    def _build(self, k: int) -> _Marks:
        scan = self._scans[k]
        x, y, heading = (float(v) for v in self._pose[k])
        hits = scan_hits(scan, x, y, heading)
        origin = np.array(scan_origin(scan, x, y, heading))
        rays = hits[_strided(len(hits), MAX_SCAN_RAYS)]
        hits = hits[_strided(len(hits), MAX_SCAN_MARKERS)]
        dash_from = _along(hits, origin, -self.dash_m)
        start = max(self.ray_start_m, float(scan.range_min_m))
        ray_to = rays[np.hypot(*(rays - origin).T) > start]
        z = self.z_m
        return (_at(dash_from, z), _at(hits, z), _at(_along(ray_to, origin, start), z),
                _at(ray_to, z))


def _along(points: np.ndarray, origin: np.ndarray, distance_m: float) -> np.ndarray:
    """Points on the lines from ``origin`` to ``points`` (M, 2): ``distance_m`` from the origin,
    or, for a negative one, that far short of each point (never behind the origin)."""
    ray = points - origin
    length = np.maximum(np.hypot(ray[:, 0], ray[:, 1]), 1e-9)
    if distance_m >= 0:
        return origin + ray * (distance_m / length)[:, None]
    return points - ray * (np.minimum(-distance_m, length) / length)[:, None]


def _at(xy: np.ndarray, z_m: float) -> np.ndarray:
    """Points ``xy`` (M, 2) at height ``z_m``, (M, 3)."""
    return np.column_stack([xy, np.full(len(xy), z_m)])
