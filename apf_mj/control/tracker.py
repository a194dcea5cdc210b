"""Moving obstacles told apart in a sequence of scans, for controllers with a sensed map.

Each scan's hits (seen from the pose estimate) are joined into clusters of neighbouring beams
whose hits lie within ``join_m`` of each other (a full turn's last beam neighbours its first;
the two ends of a field of view short of a turn are not neighbours); each cluster is matched to
the nearest cluster of the previous scan within ``gate_m``, which gives its velocity (the mean
of the last two displacements over their times). A cluster is a mover once it has moved faster
than ``min_speed_mps`` in two scans running, if it is no wider than ``max_width_m`` (a person,
not a wall), has ``min_points`` hits at least (a lone hit on a wall seen at a grazing angle
jumps from scan to scan) and lies well inside the range (a wall cut off by the range limit seems
to slide). A mover is reported as a circle round the cluster, its centre pushed back from the
sensor by a quarter of the cluster's width (a scan sees a person's near side); the other hits
are static points. ``docs/laws.md`` ("The robust field") says how ``apf_robust`` uses them.
"""

from __future__ import annotations

import math

from apf_mj.control.interface import MapObstacle, Pose, Scan
from apf_mj.control.perception import SENSED_INDEX

__all__ = ["ScanTracker", "Cluster"]


class Cluster:
    """Hits of neighbouring beams: their points, centroid and width, and what tracking
    learnt of them."""

    def __init__(self, points: list[tuple[float, float]], far: bool) -> None:
        self.points = points
        self.far = far
        n = len(points)
        self.x_m = sum(p[0] for p in points) / n
        self.y_m = sum(p[1] for p in points) / n
        self.width_m = max(math.dist(points[0], points[-1]),
                           max(math.dist(p, (self.x_m, self.y_m)) for p in points) * 2.0)
        self.vx_mps = 0.0
        self.vy_mps = 0.0
        self.moving_scans = 0


class ScanTracker:
    """Tells moving obstacles from static hits, scan after scan (see the module notes)."""

    def __init__(self, join_m: float = 0.2, gate_m: float = 0.6, max_width_m: float = 1.2,
                 min_speed_mps: float = 0.3, near_fraction: float = 0.85,
                 min_points: int = 4) -> None:
        if not (join_m > 0.0 and gate_m > 0.0 and max_width_m > 0.0 and min_speed_mps > 0.0
                and 0.0 < near_fraction <= 1.0):
            raise ValueError("ScanTracker: expected positive sizes and speeds and a near "
                             "fraction in (0, 1]")
        self.join_m = join_m
        self.gate_m = gate_m
        self.max_width_m = max_width_m
        self.min_speed_mps = min_speed_mps
        self.near_fraction = near_fraction
        self.min_points = min_points
        self.reset()

    def reset(self) -> None:
        """Forget every scan (a new run)."""
        self._clusters: list[Cluster] = []
        self._t_s = -math.inf
        self._dt_s = 0.0

    def _cluster(self, scan: Scan, pose: Pose) -> list[Cluster]:
        far_m = self.near_fraction * scan.range_max_m
        clusters: list[Cluster] = []
        points: list[tuple[float, float]] = []
        far = False
        last = None
        for p, r in zip(scan.beam_points(pose), scan.ranges_m, strict=True):
            if p is None:
                if points:
                    clusters.append(Cluster(points, far))
                points, far, last = [], False, None
                continue
            if last is not None and math.dist(p, last) > self.join_m:
                clusters.append(Cluster(points, far))
                points, far = [], False
            points.append(p)
            far = far or r > far_m
            last = p
        if points:
            clusters.append(Cluster(points, far))
        if len(clusters) > 1 and scan.full_turn and clusters[0].points and clusters[-1].points \
                and math.dist(clusters[0].points[0], clusters[-1].points[-1]) <= self.join_m:
            merged = clusters.pop()  # the scan wraps round: its last and first beams join
            clusters[0] = Cluster(merged.points + clusters[0].points,
                                  merged.far or clusters[0].far)
        return clusters

    def update(self, scan: Scan, pose: Pose
               ) -> tuple[list[tuple[float, float]], tuple[MapObstacle, ...]]:
        """``(static hits, movers)`` of a new scan: the hits of clusters that do not move, in
        beam order, and each mover as a moving circle with its velocity."""
        clusters = self._cluster(scan, pose)
        dt = scan.t_s - self._t_s
        for k in clusters:
            best, best_d = None, self.gate_m
            for old in self._clusters:
                d = math.hypot(k.x_m - old.x_m, k.y_m - old.y_m)
                if d < best_d:
                    best, best_d = old, d
            if best is None or not dt > 0.0:
                continue
            vx, vy = (k.x_m - best.x_m) / dt, (k.y_m - best.y_m) / dt
            moving = math.hypot(vx, vy) >= self.min_speed_mps
            k.moving_scans = best.moving_scans + 1 if moving else 0
            k.vx_mps = 0.5 * (vx + best.vx_mps) if best.moving_scans else vx
            k.vy_mps = 0.5 * (vy + best.vy_mps) if best.moving_scans else vy
        self._clusters = clusters
        self._t_s = scan.t_s
        static: list[tuple[float, float]] = []
        movers = []
        for k in clusters:
            if (k.moving_scans >= 2 and not k.far and k.width_m <= self.max_width_m
                    and len(k.points) >= self.min_points
                    and math.hypot(k.vx_mps, k.vy_mps) >= self.min_speed_mps):
                ux, uy = k.x_m - pose.x_m, k.y_m - pose.y_m
                norm = math.hypot(ux, uy) or 1.0
                push = 0.25 * k.width_m
                movers.append(MapObstacle(k.x_m + push * ux / norm, k.y_m + push * uy / norm,
                                          max(0.5 * k.width_m, 0.05), k.vx_mps, k.vy_mps,
                                          True, SENSED_INDEX))
            else:
                static.extend(k.points)
        return static, tuple(movers)
