"""The path check: is there a collision-free path for a robot's footprint, how long is the
shortest, and how narrow is the narrowest gap it passes?

The static obstacles are rasterised on a grid whose cells hold the signed distance from their
centre to the nearest obstacle surface (:func:`apf_mj.control.navfield.clearance_grid`, exact for
circles and turned boxes, capped at ``4 grow_m``); the cells with at least ``grow_m`` of
clearance (the footprint radius plus a margin) are free. The shortest path over the
8-connected free cells comes from :func:`scipy.sparse.csgraph.dijkstra`, leg by leg through the
route's points, and is then pulled taut (a corner is dropped while the straight segment past it
stays on free cells), so that a straight line is measured as a straight line and not as a grid
staircase. The narrowest gap is twice the bottleneck clearance of the passage the path uses:
the largest clearance ``c`` such that the cells within ``3 grow_m`` of the path that have at
least ``c`` of clearance still join the start to the goal (:func:`scipy.ndimage.label`).
``docs/worlds.md`` derives the figures.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from apf_mj.control.fields import ObstacleArrays
from apf_mj.control.navfield import GridFrame, clearance_grid, grid_frame, grid_graph
from apf_mj.experiments.scenario.geometry import Footprint

__all__ = ["GAP_CAP_GROWS", "TUBE_GROWS", "NoPathError", "Route", "FreeSpace"]

#: Clearances are capped at this many ``grow_m``: the narrowest gap reads at most twice that.
GAP_CAP_GROWS = 4.0
#: The passage of a path: the cells within this many ``grow_m`` of it.
TUBE_GROWS = 3.0
#: Largest grid; a wider world gets coarser cells (:func:`apf_mj.control.navfield.grid_frame`).
MAX_CELLS = 600_000
#: Samples per cell along a segment checked against the free cells.
_SAMPLES_PER_CELL = 3


class NoPathError(ValueError):
    """No collision-free path for the robot's footprint (or no timing clears the walkers)."""


@dataclass(frozen=True)
class Route:
    """The shortest collision-free path through a route's points, pulled taut."""

    points_m: np.ndarray
    """Its corners, shape (K, 2), from the first route point to the last."""
    length_m: float
    narrowest_gap_m: float


class FreeSpace:
    """The free cells round ``footprints`` for a disc of radius ``grow_m`` on a grid of
    ``cell_m`` (or coarser for a very wide world) that holds ``points`` and every obstacle
    with room to go round it."""

    def __init__(self, footprints: Sequence[Footprint], points: Sequence[tuple[float, float]],
                 grow_m: float, cell_m: float) -> None:
        self.grow_m = float(grow_m)
        self.cap_m = GAP_CAP_GROWS * self.grow_m
        self._maps = tuple(fp.map_obstacle(i) for i, fp in enumerate(footprints))
        extent = [(float(x), float(y)) for x, y in points]
        extent += [c for fp in footprints for c in fp.corners()]
        self.frame: GridFrame = grid_frame(extent, 2.0 * self.grow_m + 2.0 * cell_m, cell_m,
                                           MAX_CELLS)
        self.clearance_m = clearance_grid(ObstacleArrays(self._maps), self.frame, self.cap_m)
        self.free = self.clearance_m >= self.grow_m
        self._ids = np.full(self.free.shape, -1, dtype=np.int64)
        self._cells = np.zeros((0, 2), dtype=np.int64)

    def point_clearance_m(self, x_m: float, y_m: float) -> float:
        """Exact distance from ``(x_m, y_m)`` to the nearest obstacle surface (negative
        inside; ``inf`` with no obstacles)."""
        return min((o.distance_m(x_m, y_m) for o in self._maps), default=math.inf)

    def route(self, points: Sequence[tuple[float, float]],
              labels: Sequence[str] | None = None) -> Route:
        """The shortest path from ``points[0]`` through the others in turn.

        Raises :class:`NoPathError` naming the point (from ``labels``) that lacks ``grow_m``
        of clearance or the leg that has no path.
        """
        pts = [(float(x), float(y)) for x, y in points]
        names = list(labels) if labels is not None else [f"point {i}" for i in range(len(pts))]
        cells = []
        for (x, y), name in zip(pts, names, strict=True):
            clear = self.point_clearance_m(x, y)
            if clear < self.grow_m:
                raise NoPathError(
                    f"{name} ({x:.3g}, {y:.3g}) has {clear:.3g} m of clearance; the footprint "
                    f"needs {self.grow_m:.3g} m (radius plus margin)")
            row, col = self.frame.cell(x, y)
            if not self.frame.inside(row, col):  # pragma: no cover - the grid holds the points
                raise NoPathError(f"{name} lies off the grid")
            self.free[row, col] = True  # clear at the point itself, whatever its cell centre
            cells.append((row, col))
        graph = self._build_graph()
        corners: list[np.ndarray] = []
        for k in range(len(pts) - 1):
            leg = self._leg(graph, cells[k], cells[k + 1])
            if leg is None:
                raise NoPathError(
                    f"no collision-free path for the footprint (radius plus margin "
                    f"{self.grow_m:.3g} m) from {names[k]} to {names[k + 1]}")
            taut = self._pull(np.vstack([pts[k], leg, pts[k + 1]]))
            corners.append(taut if not corners else taut[1:])
        polyline = np.vstack(corners) if corners else np.array(pts, dtype=float).reshape(-1, 2)
        length = float(np.hypot(*np.diff(polyline, axis=0).T).sum())
        return Route(polyline, length, self.narrowest_gap_m(polyline))

    def _build_graph(self) -> csr_matrix:
        graph, self._ids, self._cells = grid_graph(self.free, self.frame.cell_m)
        return graph

    def _leg(self, graph: csr_matrix, src: tuple[int, int],
             dst: tuple[int, int]) -> np.ndarray | None:
        """Cell centres of the shortest grid path from ``src`` to ``dst``, shape (M, 2)."""
        a, b = int(self._ids[src]), int(self._ids[dst])
        dist, pred = dijkstra(graph, directed=False, indices=a, return_predecessors=True)
        if not math.isfinite(dist[b]):
            return None
        chain = [b]
        while chain[-1] != a:
            chain.append(int(pred[chain[-1]]))
        rc = self._cells[np.array(chain[::-1])]
        f = self.frame
        return np.column_stack([f.x0_m + rc[:, 1] * f.cell_m, f.y0_m + rc[:, 0] * f.cell_m])

    def _samples(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows and columns of the cells under the segment ``a``-``b``, sampled finely."""
        f = self.frame
        n = max(2, int(math.ceil(math.hypot(*(b - a)) * _SAMPLES_PER_CELL / f.cell_m)) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        xy = a + t * (b - a)
        rows = np.floor((xy[:, 1] - f.y0_m) / f.cell_m + 0.5).astype(np.int64)
        cols = np.floor((xy[:, 0] - f.x0_m) / f.cell_m + 0.5).astype(np.int64)
        return rows, cols

    def _visible(self, a: np.ndarray, b: np.ndarray) -> bool:
        rows, cols = self._samples(a, b)
        f = self.frame
        if rows.min() < 0 or cols.min() < 0 or rows.max() >= f.ny or cols.max() >= f.nx:
            return False
        return bool(self.free[rows, cols].all())

    def _pull(self, path: np.ndarray) -> np.ndarray:
        """``path`` with every corner dropped whose neighbours see each other over free cells
        (greedy, from the start)."""
        out = [path[0]]
        i, n = 0, len(path)
        while i < n - 1:
            j = i + 1
            while j + 1 < n and self._visible(path[i], path[j + 1]):
                j += 1
            out.append(path[j])
            i = j
        return np.array(out)

    def narrowest_gap_m(self, polyline: np.ndarray) -> float:
        """Twice the bottleneck clearance of the passage along ``polyline`` (see the module
        notes), at most ``2 cap_m``."""
        f = self.frame
        on_path = np.zeros(self.free.shape, dtype=bool)
        for a, b in zip(polyline[:-1], polyline[1:], strict=True):
            rows, cols = self._samples(a, b)
            keep = (rows >= 0) & (rows < f.ny) & (cols >= 0) & (cols < f.nx)
            on_path[rows[keep], cols[keep]] = True
        reach_m = TUBE_GROWS * self.grow_m
        tube = ndimage.distance_transform_edt(~on_path) * f.cell_m <= reach_m
        row_m = (f.y0_m + np.arange(f.ny) * f.cell_m)[:, None]
        col_m = (f.x0_m + np.arange(f.nx) * f.cell_m)[None, :]
        ends = [tube & (np.hypot(col_m - p[0], row_m - p[1]) <= reach_m)
                for p in (polyline[0], polyline[-1])]
        structure = np.ones((3, 3), dtype=bool)

        def joined(c: float) -> bool:
            labels, _ = ndimage.label(tube & (self.clearance_m >= c), structure=structure)
            first = np.unique(labels[ends[0]])
            return bool(np.intersect1d(first[first > 0], labels[ends[1]]).size)

        lo, hi = self.grow_m, self.cap_m
        if joined(hi):
            return 2.0 * hi
        for _ in range(16):
            mid = 0.5 * (lo + hi)
            if joined(mid):
                lo = mid
            else:
                hi = mid
        return 2.0 * lo
