# cython: annotation_typing=False, allow_none_for_extension_args=False
"""A numerical navigation function: the geodesic distance to a target over a grid of free space.

The obstacles of a map, grown by the robot's footprint radius, are rasterised on a grid (each
cell's clearance is the signed surface distance from its centre, from :func:`apf_mj.control.fields.
shape_surface`); the free cells form an 8-connected graph whose edges cost their length,
raised near obstacles; Dijkstra's algorithm (:mod:`scipy.sparse.csgraph`) from the target gives
every cell its distance and its next cell towards the target. Such a function has no local
minima (Barraquand, Langlois and Latombe, 1992); ``apf_robust`` follows a point ahead along its
descent (``docs/laws.md``, "The robust field"). :func:`clearance_grid` is also the benchmark's path
check. Compiled by Cython where the extension is built (types in ``navfield.pxd``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import cython
import numpy as np

from apf_mj.control import fields
from apf_mj.control.fields import ObstacleArrays

__all__ = ["GridFrame", "NavigationField", "clearance_grid", "grid_frame", "grid_graph"]

#: The four cells' carrots are blended only while each lies within this fraction of the
#: look-ahead of their blend and the blend is free (where the descents part round an obstacle,
#: the blend would fall on it).
_BLEND_SPREAD = 0.5

#: Neighbour offsets (dx, dy) of the undirected 8-connected graph (each edge listed once).
_OFFSETS = ((1, 0), (0, 1), (1, 1), (1, -1))


class GridFrame:
    """A grid's placement: lower-left cell centre ``(x0_m, y0_m)``, cell size ``cell_m``,
    ``nx`` columns by ``ny`` rows (arrays are indexed ``[row, column]``)."""

    def __init__(self, x0_m: float, y0_m: float, cell_m: float, nx: int, ny: int) -> None:
        self.x0_m = float(x0_m)
        self.y0_m = float(y0_m)
        self.cell_m = float(cell_m)
        self.nx = int(nx)
        self.ny = int(ny)

    def cell(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The ``(row, column)`` of the cell holding a point (may lie outside the grid)."""
        return (int(math.floor((y_m - self.y0_m) / self.cell_m + 0.5)),
                int(math.floor((x_m - self.x0_m) / self.cell_m + 0.5)))

    def centre(self, row: int, col: int) -> tuple[float, float]:
        """The centre of cell ``(row, column)``."""
        return self.x0_m + col * self.cell_m, self.y0_m + row * self.cell_m

    def inside(self, row: int, col: int) -> bool:
        """Whether ``(row, column)`` is a cell of the grid."""
        return 0 <= row < self.ny and 0 <= col < self.nx


def grid_frame(points: Sequence[tuple[float, float]], margin_m: float, cell_m: float,
               max_cells: int = 400_000) -> GridFrame:
    """The grid round ``points`` with ``margin_m`` on every side, its cells ``cell_m`` wide (or
    wider, so that it has at most ``max_cells``)."""
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    lo_x, hi_x = min(xs) - margin_m, max(xs) + margin_m
    lo_y, hi_y = min(ys) - margin_m, max(ys) + margin_m
    cell = max(cell_m, math.sqrt((hi_x - lo_x) * (hi_y - lo_y) / max_cells))
    nx = int(math.ceil((hi_x - lo_x) / cell)) + 1
    ny = int(math.ceil((hi_y - lo_y) / cell)) + 1
    return GridFrame(lo_x, lo_y, cell, nx, ny)


@cython.boundscheck(False)
@cython.wraparound(False)
def clearance_grid(m: ObstacleArrays, frame: GridFrame, cap_m: float) -> np.ndarray:
    """Each cell centre's signed distance to the nearest obstacle surface of ``m`` (m, negative
    inside one), capped at ``cap_m``: shape ``(ny, nx)``. Only the cells within ``cap_m`` of an
    obstacle's bounding circle are visited."""
    ny = frame.ny
    nx = frame.nx
    grid = np.full((ny, nx), float(cap_m))
    out = grid
    x0 = frame.x0_m
    y0 = frame.y0_m
    h = frame.cell_m
    cap = cap_m
    for i in range(len(m.xs)):
        ox, oy, rad, hx, hy = m.xs[i], m.ys[i], m.rs[i], m.hxs[i], m.hys[i]
        cs, sn = m.cos_yaw[i], m.sin_yaw[i]
        ext = cap + (rad if hx < 0.0 else math.hypot(hx, hy))
        c0 = max(0, int(math.floor((ox - ext - x0) / h)))
        c1 = min(nx - 1, int(math.ceil((ox + ext - x0) / h)))
        r0 = max(0, int(math.floor((oy - ext - y0) / h)))
        r1 = min(ny - 1, int(math.ceil((oy + ext - y0) / h)))
        for r in range(r0, r1 + 1):
            py = y0 + r * h
            for c in range(c0, c1 + 1):
                px = x0 + c * h
                d = fields.shape_surface(ox, oy, rad, hx, hy, cs, sn, px, py)[0]
                if d < out[r, c]:
                    out[r, c] = d
    return grid


def grid_graph(free: np.ndarray, cell_m: float, weight: np.ndarray | None = None
               ) -> tuple[Any, np.ndarray, np.ndarray]:
    """The undirected 8-connected graph of the ``free`` cells (a boolean ``(ny, nx)`` array):
    ``(graph, ids, cells)``, a sparse CSR matrix whose edges cost their length (times the mean
    ``weight`` of their two cells where given), each cell's node (-1 where blocked) and each
    node's ``(row, column)``."""
    from scipy.sparse import coo_matrix

    ids = np.full(free.shape, -1, dtype=np.int64)
    n = int(free.sum())
    ids[free] = np.arange(n)
    rows, cols, costs = [], [], []
    ny, nx = free.shape
    for dx, dy in _OFFSETS:
        a = (slice(max(0, -dy), ny - max(0, dy)), slice(0, nx - dx))
        b = (slice(max(0, dy), ny - max(0, -dy)), slice(dx, nx))
        both = free[a] & free[b]
        rows.append(ids[a][both])
        cols.append(ids[b][both])
        length = cell_m * math.hypot(dx, dy)
        costs.append(np.full(int(both.sum()), length) if weight is None
                     else length * 0.5 * (weight[a][both] + weight[b][both]))
    graph = coo_matrix((np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, n)).tocsr()
    return graph, ids, np.argwhere(free)


class NavigationField:
    """The geodesic distance to ``target`` over the cells with at least ``grow_m`` of
    clearance (see the module notes); ``prefer_m`` more clearance than that is free of extra
    cost, less costs up to ``1 + penalty`` times the length.

    ``cost_m`` holds each cell's cost to the target: the length of its best path, each metre
    weighted by that penalty, so at least the geodesic distance (``inf``: unreachable).
    :meth:`carrot` gives the point ``lookahead_m`` ahead along the descent from a point.
    """

    def __init__(self, obstacles: ObstacleArrays, frame: GridFrame,
                 target_xy: tuple[float, float], grow_m: float, prefer_m: float,
                 penalty: float = 4.0) -> None:
        from scipy.sparse.csgraph import dijkstra

        self.frame = frame
        self.grow_m = float(grow_m)
        self.clearance_m = clearance_grid(obstacles, frame, grow_m + prefer_m)
        free = self.clearance_m >= grow_m
        self.free = free
        shortfall = np.clip((grow_m + prefer_m - self.clearance_m) / max(prefer_m, 1e-9), 0, 1)
        weight = 1.0 + penalty * shortfall**2
        graph, ids, cells = grid_graph(free, frame.cell_m, weight)
        n = len(cells)
        self._ids = ids
        self._cells = cells
        self.cost_m = np.full(free.shape, np.inf)
        self._next = np.full(max(n, 1), -1, dtype=np.int64)
        source = self.nearest_free(*frame.cell(*target_xy))
        self.reachable = source is not None and n > 0
        if self.reachable:
            node = int(ids[source])
            dist, pred = dijkstra(graph, directed=False, indices=node, return_predecessors=True)
            self.cost_m[free] = dist
            self._next = pred
        self.target_xy = (float(target_xy[0]), float(target_xy[1]))

    def nearest_free(self, row: int, col: int, reach_cells: int = 0) -> tuple[int, int] | None:
        """The free cell nearest ``(row, column)`` (itself if free), searched within the grid's
        size or ``reach_cells``; None if there is none."""
        frame = self.frame
        row = min(max(row, 0), frame.ny - 1)
        col = min(max(col, 0), frame.nx - 1)
        if self.free[row, col]:
            return row, col
        reach = reach_cells or max(frame.nx, frame.ny)
        for k in (1, 2, 4, 8, 16, 32, 64, 128, 256, 512):
            k = min(k, reach)
            r0, r1 = max(0, row - k), min(frame.ny, row + k + 1)
            c0, c1 = max(0, col - k), min(frame.nx, col + k + 1)
            window = self.free[r0:r1, c0:c1]
            if window.any():
                rr, cc = np.nonzero(window)
                best = int(np.argmin((rr + r0 - row) ** 2 + (cc + c0 - col) ** 2))
                return int(rr[best] + r0), int(cc[best] + c0)
            if k == reach:
                break
        return None

    def carrot(self, x_m: float, y_m: float, lookahead_m: float
               ) -> tuple[float, float, float] | None:
        """``(x, y, cost)``: the point ``lookahead_m`` ahead of ``(x_m, y_m)`` along the descent
        and the point's cost to the target (:attr:`cost_m`); None off the grid or where no free
        cell near the point reaches the target (the caller steers straight).

        The point is the bilinear blend of the carrots of the four cell centres round
        ``(x_m, y_m)`` (those free and reaching the target), so it moves smoothly as the point
        does instead of by a cell at each cell's edge; where their carrots part (farther than
        :data:`_BLEND_SPREAD` of ``lookahead_m`` from the blend, or the blend not free: the descents
        going either side of an obstacle) it is the carrot of the cell of most weight; where
        none of the four is free, the carrot of the nearest free cell."""
        frame = self.frame
        row, col = frame.cell(x_m, y_m)
        if not frame.inside(row, col) or not self.reachable:
            return None
        fx = (x_m - frame.x0_m) / frame.cell_m
        fy = (y_m - frame.y0_m) / frame.cell_m
        c0 = int(math.floor(fx))
        r0 = int(math.floor(fy))
        tx = fx - c0
        ty = fy - r0
        sx = sy = sc = total = 0.0
        aims = []
        for dr, dc, w in ((0, 0, (1.0 - tx) * (1.0 - ty)), (0, 1, tx * (1.0 - ty)),
                          (1, 0, (1.0 - tx) * ty), (1, 1, tx * ty)):
            if w <= 0.0 or not frame.inside(r0 + dr, c0 + dc) or not self.free[r0 + dr, c0 + dc]:
                continue
            aim = self._walk(r0 + dr, c0 + dc, lookahead_m)
            if aim is not None:
                aims.append((w, aim))
                sx += w * aim[0]
                sy += w * aim[1]
                sc += w * aim[2]
                total += w
        if total > 0.0:
            bx, by = sx / total, sy / total
            spread = max(math.hypot(a[0] - bx, a[1] - by) for _, a in aims)
            if spread <= _BLEND_SPREAD * lookahead_m and self._free_at(bx, by):
                return bx, by, sc / total
            # the descents part (round either side of an obstacle): the nearest cell's own
            return max(aims, key=lambda item: item[0])[1]
        start = self.nearest_free(row, col, reach_cells=8)
        return None if start is None else self._walk(start[0], start[1], lookahead_m)

    def _free_at(self, x_m: float, y_m: float) -> bool:
        """Whether the cell holding ``(x_m, y_m)`` is free (False off the grid)."""
        row, col = self.frame.cell(x_m, y_m)
        return self.frame.inside(row, col) and bool(self.free[row, col])

    def _walk(self, row: int, col: int, lookahead_m: float
              ) -> tuple[float, float, float] | None:
        """The carrot of the free cell ``(row, column)``: the cell ``lookahead_m`` along its
        descent (the target itself when nearer) and the cell's cost; None if it cannot reach
        the target."""
        cost = float(self.cost_m[row, col])
        if not math.isfinite(cost):
            return None
        frame = self.frame
        node = int(self._ids[row, col])
        walked = 0.0
        nxt = self._next
        cells = self._cells
        r, c = row, col
        while walked < lookahead_m:
            step = int(nxt[node])
            if step < 0:  # the target's cell
                return self.target_xy[0], self.target_xy[1], 0.0
            r2, c2 = int(cells[step][0]), int(cells[step][1])
            walked += frame.cell_m * math.hypot(r2 - r, c2 - c)
            node, r, c = step, r2, c2
        x, y = frame.centre(r, c)
        return x, y, cost
