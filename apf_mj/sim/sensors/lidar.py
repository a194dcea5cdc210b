# cython: annotation_typing=False, boundscheck=False, wraparound=False
"""A 2D lidar: beams in the plane of the robot's ``lidar`` site, cast by MuJoCo.

Each scan casts every beam with ``mj_multiRay`` from the site against the obstacles' geoms
(their geom group, :data:`apf_mj.sim.scene.OBSTACLE_GEOM_GROUP`): not the floor, not the robot. A
range below ``range_min_m``, beyond ``range_max_m`` or dropped out is ``inf``; the others get
white noise of standard deviation ``noise_std_m + noise_range_fraction * range`` from the run's
seeded generator (a stream of its own). Scans are taken every ``rate_hz`` (rounded to whole
control ticks) and stamped with the time they were taken. Compiled by Cython where the extension
is built (types in ``lidar.pxd``).

The beams' angles (:func:`beam_angles`) are counter-clockwise about the site's z axis from its
x axis (the robot's forward direction as mounted), as ROS's ``LaserScan`` counts them:

- a full turn (``fov_deg = 360``, the default): beam ``i`` at ``i * 360 / beams`` degrees, from
  0 up to one step short of a turn (``angle_min = 0``, ``angle_increment = 2 pi / beams``, no
  beam twice at +-180);
- a field of view ``fov_deg < 360``: ``beams`` evenly from ``-fov/2`` to ``+fov/2``, both ends
  included (``angle_min = -fov/2``, ``angle_max = +fov/2``, ``angle_increment = fov / (beams -
  1)``; an odd count has a beam straight ahead; one beam looks straight ahead).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from apf_mj.control import fields
from apf_mj.control.fields import ObstacleArrays
from apf_mj.control.interface import Scan
from apf_mj.sim.scene import OBSTACLE_GEOM_GROUP

__all__ = ["LidarSpec", "Lidar", "beam_angles"]

#: Noise is drawn for this many scans at a time.
_SCANS_PER_DRAW = 64


@dataclass(frozen=True)
class LidarSpec:
    """What a lidar is (the scenario's ``[sensors.lidar]``)."""

    beams: int = 360
    fov_deg: float = 360.0
    range_min_m: float = 0.12
    range_max_m: float = 3.5
    rate_hz: float = 5.0
    noise_std_m: float = 0.01
    noise_range_fraction: float = 0.01
    dropout_fraction: float = 0.0


def beam_angles(beams: int, fov_deg: float = 360.0) -> np.ndarray:
    """The angles (rad) of ``beams`` beams over a field of view of ``fov_deg`` degrees (see the
    module notes): a full turn from 0, or ``-fov/2`` to ``+fov/2`` both ends included."""
    n = int(beams)
    if not n >= 1:
        raise ValueError(f"beams: expected an integer >= 1, got {beams!r}")
    if not 0.0 < fov_deg <= 360.0:
        raise ValueError(f"fov_deg: expected a number > 0 and <= 360, got {fov_deg!r}")
    if fov_deg >= 360.0:
        return np.arange(n) * (2.0 * math.pi / n)
    if n == 1:
        return np.zeros(1)
    half = 0.5 * math.radians(fov_deg)
    # symmetric about 0 (the middle beam of an odd count exactly ahead), the ends exact
    angles = (np.arange(n) - 0.5 * (n - 1)) * (2.0 * half / (n - 1))
    angles[0] = -half
    angles[-1] = half
    return angles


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
        self.angles_rad = beam_angles(n, spec.fov_deg)
        self._full = spec.fov_deg >= 360.0
        self._a0 = float(self.angles_rad[0])
        if self._full:
            self._step = 2.0 * math.pi / n
        else:
            self._step = math.radians(spec.fov_deg) / (n - 1) if n > 1 else 0.0
        self.angles_rad.flags.writeable = False
        self._cos = np.cos(self.angles_rad)
        self._sin = np.sin(self.angles_rad)
        self._vec = np.zeros(3 * n)
        self._noise = np.zeros(0)
        self._uniform = self._noise
        self._used = 0
        self._xmat = np.eye(3).ravel()
        self._xpos = np.zeros(3)
        self._geom = np.zeros(n, dtype=np.int32)
        self._want = np.zeros(n, dtype=np.int32)
        self._beam = np.zeros(n, dtype=np.int32)
        self._got = np.zeros(n)
        self.beams_cast = 0
        self._dist = np.zeros(n)
        self._mount = mount
        self._groups = np.zeros(6, dtype=np.uint8)
        self._groups[OBSTACLE_GEOM_GROUP] = 1
        self.scans = 0

    def attach(self, data: mujoco.MjData) -> None:
        """Scan ``data`` (a run's): its site pose is read in place."""
        self._xmat = data.site_xmat[self._site]
        self._xpos = data.site_xpos[self._site]

    def due(self, row: int) -> bool:
        """True on the ticks a scan is taken."""
        return row % self.period_ticks == 0

    def _draws(self, n: int) -> tuple:
        """The next ``n`` noise draws and uniform draws (blocks of many scans at a time)."""
        if self._used + n > len(self._noise):
            self._noise = self._rng.standard_normal(n * _SCANS_PER_DRAW)
            self._uniform = (self._rng.random(n * _SCANS_PER_DRAW)
                             if self.spec.dropout_fraction > 0.0 else self._noise)
            self._used = 0
        k = self._used
        self._used += n
        return self._noise[k:k + n], self._uniform[k:k + n]

    def scan(self, data: mujoco.MjData, t_s: float, truth: ObstacleArrays | None = None
             ) -> Scan:
        """One scan of the current state. ``truth`` (the obstacles as they are, optional) lets
        it cast only the beams that can meet an obstacle within range (a circle's bearing
        +- its angular radius, a box's corners' bearings, a beam more on either side; with a
        field of view short of a turn, the beams of that span inside it): the others cannot
        return anything, so the scan is the same."""
        spec = self.spec
        n = len(self._dist)
        lo = spec.range_min_m
        hi = spec.range_max_m
        xm = self._xmat  # the site's rotation, row-major 3x3 (a view into data)
        want = self._want
        # tilted: no shortcut; one beam of a field of view has no spacing to step by
        shortcut = not (truth is None or abs(xm[8]) < 0.99 or self._step <= 0.0)
        if not (shortcut and self._want_near(truth, hi)):
            for i in range(n):
                want[i] = 1
        m = self._cast(data, hi)
        ranges = self._ranges(m, lo, hi)
        self.scans += 1
        self.beams_cast += m
        return Scan(t_s, self.angles_rad, ranges, lo, hi, *self._mount)

    def _want_near(self, truth: ObstacleArrays, hi: float) -> bool:
        """Mark in ``_want`` the beams that can meet an obstacle of ``truth`` within range ``hi``
        (m) and return True; False where every beam can (the site inside or at an obstacle, or
        a span of a whole turn with a field of view short of one), ``_want`` left part done."""
        n = len(self._dist)
        xm = self._xmat
        want = self._want
        for i in range(n):
            want[i] = 0
        ox = truth._xs
        oy = truth._ys
        px = self._xpos[0]
        py = self._xpos[1]
        yaw = math.atan2(xm[3], xm[0])
        step = self._step
        for j in range(len(ox)):
            dx = ox[j] - px
            dy = oy[j] - py
            d = math.hypot(dx, dy)
            if fields.surface(truth, j, px, py)[0] > hi:
                continue
            if truth._hxs[j] < 0.0:  # a circle: its bearing +- its angular radius
                r = truth._rs[j] + 0.01
                if d <= r:
                    return False
                half = math.asin(r / d) + step
                b = math.atan2(dy, dx) - yaw - half
            else:  # a box: the span of its corners' bearings about its centre's
                if fields.surface(truth, j, px, py)[0] <= 0.01:
                    return False
                b, half = _box_span(truth, j, px, py, math.atan2(dy, dx))
                half += step
                b -= yaw + half
            if self._full:
                self._want_turn(b, half)
            elif half >= math.pi:  # the span is the whole turn
                return False
            else:
                self._want_fov(b, half)
        return True

    def _want_turn(self, b: float, half: float) -> None:
        """A full turn: mark the beams from bearing ``b`` to ``b + 2 half`` (site frame, rad),
        beam ``k`` at ``k * step``, round the turn."""
        n = len(self._dist)
        want = self._want
        step = self._step
        k = int(math.floor(b / step))
        while k * step <= b + 2.0 * half:
            want[k % n] = 1
            k += 1

    def _want_fov(self, b: float, half: float) -> None:
        """A field of view: mark the beams from bearing ``b`` to ``b + 2 half`` (site frame,
        rad) that lie in it, beam ``k`` at ``a0 + k * step`` (``a0 = -fov/2``): the span's
        centre in [-pi, pi], and its parts a turn either side (a span across +-pi)."""
        n = len(self._dist)
        want = self._want
        step = self._step
        a0 = self._a0
        c = math.remainder(b + half, 2.0 * math.pi)
        for w in range(-1, 2):
            k = max(0, int(math.floor((c - half + w * 2.0 * math.pi - a0) / step)))
            k1 = min(n - 1, int(math.floor((c + half + w * 2.0 * math.pi - a0) / step)))
            while k <= k1:
                want[k] = 1
                k += 1

    def _cast(self, data: mujoco.MjData, hi: float) -> int:
        """Cast the beams marked in ``_want`` (``mj_multiRay``, out to ``hi``, m) and return
        how many, ``m``: beam ``_beam[k]``'s distance is ``_dist[k]`` for ``k < m`` (-1: no
        hit)."""
        n = len(self._dist)
        xm = self._xmat
        want = self._want
        ca = self._cos
        sa = self._sin
        vec = self._vec
        beam = self._beam
        m = 0
        for i in range(n):  # each wanted beam: the site's x axis turned by its angle about z
            if want[i]:
                vec[3 * m] = xm[0] * ca[i] + xm[1] * sa[i]
                vec[3 * m + 1] = xm[3] * ca[i] + xm[4] * sa[i]
                vec[3 * m + 2] = xm[6] * ca[i] + xm[7] * sa[i]
                beam[m] = i
                m += 1
        if m:
            mujoco.mj_multiRay(self._model, data, self._xpos, self._vec[:3 * m], self._groups,
                               1, self._base, self._geom[:m], self._dist[:m], None, m, hi)
        return m

    def _ranges(self, m: int, lo: float, hi: float) -> np.ndarray:
        """The ranges of every beam from the ``m`` cast: ``inf`` outside ``[lo, hi]`` (m), not
        cast or dropped out; the others with their noise, clipped to ``[lo, hi]``."""
        spec = self.spec
        n = len(self._dist)
        cast = self._dist
        beam = self._beam
        ranges = np.empty(n)
        out = ranges
        dist = self._got
        for i in range(n):
            dist[i] = -1.0
        for k in range(m):
            dist[beam[k]] = cast[k]
        s0 = spec.noise_std_m
        s1 = spec.noise_range_fraction
        drop = spec.dropout_fraction
        noise, keep = self._draws(n)
        for i in range(n):
            r = dist[i]
            if r < lo or r > hi or (drop > 0.0 and keep[i] < drop):  # no return, or dropped
                out[i] = math.inf
            else:
                r += (s0 + s1 * r) * noise[i]
                out[i] = min(hi, max(lo, r))
        return ranges


def _box_span(m: ObstacleArrays, j: int, px: float, py: float, centre: float) -> tuple:
    """``(middle, half width)`` of the bearings of box ``j``'s corners from ``(px, py)``,
    unwrapped about the bearing of its centre (the point is outside the box)."""
    lo = hi = 0.0
    c, s, hx, hy = m._cs[j], m._ss[j], m._hxs[j], m._hys[j]
    for u, v in ((hx, hy), (hx, -hy), (-hx, hy), (-hx, -hy)):
        a = math.remainder(math.atan2(m._ys[j] + s * u + c * v - py,
                                      m._xs[j] + c * u - s * v - px) - centre, 2.0 * math.pi)
        lo = min(lo, a)
        hi = max(hi, a)
    return centre + 0.5 * (lo + hi), 0.5 * (hi - lo)
