"""A 2D lidar: beams in the plane of the robot's ``lidar`` site, cast by MuJoCo.

Each scan casts every beam with ``mj_multiRay`` from the site against the obstacles' geoms
(their geom group, :data:`apf_mj.scene.OBSTACLE_GEOM_GROUP`): not the floor, not the robot. A
range below ``range_min_m``, beyond ``range_max_m`` or dropped out is ``inf``; the others get
white noise of standard deviation ``noise_std_m + noise_range_fraction * range`` from the run's
seeded generator (a stream of its own). Scans are taken every ``rate_hz`` (rounded to whole
control ticks) and stamped with the time they were taken.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from apf_mj.interface import Scan
from apf_mj.scene import OBSTACLE_GEOM_GROUP

__all__ = ["LidarSpec", "Lidar"]


@dataclass(frozen=True)
class LidarSpec:
    """What a lidar is (the scenario's ``[sensors.lidar]``)."""

    beams: int = 360
    range_min_m: float = 0.12
    range_max_m: float = 3.5
    rate_hz: float = 5.0
    noise_std_m: float = 0.01
    noise_range_fraction: float = 0.01
    dropout_fraction: float = 0.0


class Lidar:
    """The lidar of one run on one robot (its ``lidar`` site)."""

    def __init__(self, model: mujoco.MjModel, site: int, base_body: int,
                 mount: tuple[float, float, float], spec: LidarSpec, ctrl_dt_s: float,
                 rng: np.random.Generator) -> None:
        if site < 0:
            raise ValueError("this robot has no lidar site (names.LIDAR_SITE)")
        self.spec = spec
        self._model = model
        self._site = site
        self._base = base_body
        self._rng = rng
        self.period_ticks = max(1, round(1.0 / (spec.rate_hz * ctrl_dt_s)))
        n = int(spec.beams)
        self.angles_rad = np.arange(n) * (2.0 * math.pi / n)
        self.angles_rad.flags.writeable = False
        # beam directions in the site's frame, (3, n)
        self._local = np.stack([np.cos(self.angles_rad), np.sin(self.angles_rad), np.zeros(n)])
        self._vec = np.zeros(3 * n)
        self._geom = np.zeros(n, dtype=np.int32)
        self._dist = np.zeros(n)
        self._mount = mount
        self._groups = np.zeros(6, dtype=np.uint8)
        self._groups[OBSTACLE_GEOM_GROUP] = 1
        self.scans = 0

    def due(self, row: int) -> bool:
        """True on the ticks a scan is taken."""
        return row % self.period_ticks == 0

    def scan(self, data: mujoco.MjData, t_s: float) -> Scan:
        """One scan of the current state."""
        spec = self.spec
        xmat = data.site_xmat[self._site].reshape(3, 3)
        self._vec[:] = (xmat @ self._local).T.ravel()
        mujoco.mj_multiRay(self._model, data, data.site_xpos[self._site], self._vec,
                           self._groups, 1, self._base, self._geom, self._dist, None,
                           len(self._dist), spec.range_max_m)
        r = self._dist.copy()
        hit = (r >= spec.range_min_m) & (r <= spec.range_max_m)
        sigma = spec.noise_std_m + spec.noise_range_fraction * r
        if spec.noise_std_m > 0.0 or spec.noise_range_fraction > 0.0:
            r = r + sigma * self._rng.standard_normal(len(r))
        if spec.dropout_fraction > 0.0:
            hit &= self._rng.random(len(r)) >= spec.dropout_fraction
        r = np.where(hit, np.clip(r, spec.range_min_m, spec.range_max_m), np.inf)
        r.flags.writeable = False
        self.scans += 1
        mx, my, myaw = self._mount
        return Scan(t_s, self.angles_rad, r, spec.range_min_m, spec.range_max_m, mx, my, myaw)
