"""The frame clock of a video and the geometry of its trails (:mod:`apf_mj.outputs.video`):
which trace row each frame shows, the true path simplified to about a pixel, the estimate
dashed by arc length, each within :data:`MAX_TRAIL_SEGMENTS` segments."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["MAX_TRAIL_SEGMENTS", "frame_rows", "simplify_path", "trail_indices", "dashes"]

#: At most this many line segments per trail (true path, estimated path) in a frame.
MAX_TRAIL_SEGMENTS: int = 150


def frame_rows(t_s: np.ndarray, fps: float, speed: float = 1.0) -> np.ndarray:
    """Trace row nearest each frame time of a video at ``fps`` playing ``speed`` times real time.

    There are ``floor(duration * fps / speed) + 1`` frames, the first at the first row's time.
    """
    t = np.asarray(t_s, dtype=float)
    if t.size == 0:
        return np.zeros(0, dtype=np.intp)
    duration = float(t[-1] - t[0])
    n = int(math.floor(duration * fps / speed + 1e-9)) + 1
    if t.size == 1:
        return np.zeros(n, dtype=np.intp)
    times = t[0] + np.arange(n) * (speed / fps)
    right = np.clip(np.searchsorted(t, times), 1, max(t.size - 1, 1))
    left = right - 1
    nearest = np.where(np.abs(t[right] - times) < np.abs(times - t[left]), right, left)
    return np.clip(nearest, 0, t.size - 1).astype(np.intp)


def simplify_path(xy: np.ndarray, tolerance_m: float) -> np.ndarray:
    """Indices of the points of polyline ``xy`` (K, 2) that Ramer-Douglas-Peucker keeps.

    Every dropped point lies within ``tolerance_m`` of the chord between the kept points around
    it; the first and last points are always kept. Returns sorted indices.
    """
    n = len(xy)
    if n <= 2:
        return np.arange(n, dtype=np.intp)
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    stack = [(0, n - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        a, b = xy[i], xy[j]
        seg = b - a
        pts = xy[i + 1 : j] - a
        length = math.hypot(seg[0], seg[1])
        if length > 1e-12:
            dist = np.abs(seg[0] * pts[:, 1] - seg[1] * pts[:, 0]) / length
        else:
            dist = np.hypot(pts[:, 0], pts[:, 1])
        k = int(np.argmax(dist))
        if dist[k] > tolerance_m:
            mid = i + 1 + k
            keep[mid] = True
            stack.append((i, mid))
            stack.append((mid, j))
    return np.flatnonzero(keep)


def trail_indices(xy: np.ndarray, tolerance_m: float) -> np.ndarray:
    """The rows a trail is drawn through: simplified, then thinned to the segment budget."""
    kept = simplify_path(xy, tolerance_m)
    if len(kept) - 1 > MAX_TRAIL_SEGMENTS:
        stride = math.ceil((len(kept) - 1) / MAX_TRAIL_SEGMENTS)
        kept = np.unique(np.append(kept[::stride], kept[-1]))
    return kept


def dashes(xy: np.ndarray, dash_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dashes of ``dash_m`` (gaps as long) along polyline ``xy``, at most the segment budget.

    Returns the dashes' start and end points (D, 2) each and the arc length at each dash's end.
    """
    steps = np.hypot(*np.diff(xy, axis=0).T) if len(xy) > 1 else np.zeros(0)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    total = float(s[-1])
    dash_m = max(dash_m, total / (2 * MAX_TRAIL_SEGMENTS))
    if total < dash_m or dash_m <= 0:
        empty = np.zeros((0, 2))
        return empty, empty, np.zeros(0)
    marks = np.arange(0.0, total, dash_m)
    pts = np.column_stack([np.interp(marks, s, xy[:, 0]), np.interp(marks, s, xy[:, 1])])
    n = (len(marks) - 1) // 2
    return pts[0 : 2 * n : 2], pts[1 : 2 * n + 1 : 2], marks[1 : 2 * n + 1 : 2]
