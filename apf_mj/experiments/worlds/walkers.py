"""The timing rule for moving obstacles: a world with walkers is feasible when the robot,
driving the static shortest path at its top speed after waiting at the start for one of a few
delays, keeps its footprint circle clear of every walker's circle at all times.

Time is sampled so that robot and walker together move at most the margin between samples;
the check runs until the robot has arrived with the longest delay and every walker has
stopped (a looping or reversing walker for one more period, after which it repeats), with the
robot standing at the start before it leaves and at the goal once it arrives.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from apf_mj.experiments.scenario.schema import Obstacle

__all__ = ["START_DELAYS_S", "clear_start_delay_s"]

#: The start delays tried, in order: 0 to 5 s in steps of half a second.
START_DELAYS_S: tuple[float, ...] = tuple(0.5 * k for k in range(11))
#: The longest time step of the check (s).
_MAX_STEP_S = 0.05


def _robot_track(polyline: np.ndarray, speed_mps: float, delay_s: float, times_s: np.ndarray,
                 start_heading_rad: float, offset_m: float) -> np.ndarray:
    """The footprint centre along ``polyline`` at ``times_s`` after waiting ``delay_s``,
    shape (T, 2): the base origin plus ``offset_m`` along the heading (the start heading
    before it leaves, then the direction of the segment it drives)."""
    seg = np.diff(polyline, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    keep = seg_len > 0
    seg, seg_len = seg[keep], seg_len[keep]
    if not len(seg):  # the route is a point
        xy = np.repeat(polyline[:1], len(times_s), axis=0)
        heading = np.array([math.cos(start_heading_rad), math.sin(start_heading_rad)])
        return xy + offset_m * heading
    cum = np.concatenate([[0.0], np.cumsum(seg_len)])
    corners = np.vstack([polyline[:1], polyline[1:][keep]])
    s = np.clip((times_s - delay_s) * speed_mps, 0.0, cum[-1])
    xy = np.column_stack([np.interp(s, cum, corners[:, 0]), np.interp(s, cum, corners[:, 1])])
    index = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
    direction = seg[index] / seg_len[index, None]
    waiting = times_s <= delay_s
    direction[waiting] = (math.cos(start_heading_rad), math.sin(start_heading_rad))
    return xy + offset_m * direction


def _horizon_s(walkers: Sequence[Obstacle], arrive_s: float) -> float:
    end = arrive_s
    extra = 0.0
    for w in walkers:
        walker = w.walker()
        one_walk_s = walker.length_m / w.speed_mps
        if w.path_mode == "stop":
            end = max(end, w.start_time_s + one_walk_s)
        else:  # periodic: one more period (two walks for reverse) after everything else
            period = one_walk_s * (2.0 if w.path_mode == "reverse" else 1.0)
            end = max(end, w.start_time_s)
            extra = max(extra, period)
    return end + extra


def clear_start_delay_s(walkers: Sequence[Obstacle], polyline: np.ndarray, *,
                        footprint_radius_m: float, footprint_offset_m: float, speed_mps: float,
                        margin_m: float, start_heading_rad: float = 0.0,
                        delays_s: Sequence[float] = START_DELAYS_S) -> float | None:
    """The first of ``delays_s`` after which the robot, driving ``polyline`` (shape (K, 2)) at
    ``speed_mps``, keeps its footprint more than ``margin_m`` clear of every walker; None if
    none does (see the module notes)."""
    movers = [w for w in walkers if w.moving]
    if not movers:
        return float(delays_s[0]) if len(delays_s) else None
    poly = np.asarray(polyline, dtype=float).reshape(-1, 2)
    length_m = float(np.hypot(*np.diff(poly, axis=0).T).sum()) if len(poly) > 1 else 0.0
    horizon = _horizon_s(movers, max(delays_s) + length_m / speed_mps)
    fastest = max(w.speed_mps for w in movers)
    step = min(_MAX_STEP_S, margin_m / (speed_mps + fastest))
    times = np.arange(0.0, horizon + step, step)
    centres = []
    for w in movers:
        walker = w.walker()
        centres.append(np.array([walker.position(float(t)) for t in times]))
    radii = np.array([w.footprint.radius_m for w in movers])
    need = footprint_radius_m + radii + margin_m  # per walker
    for delay in delays_s:
        track = _robot_track(poly, speed_mps, float(delay), times, start_heading_rad,
                             footprint_offset_m)
        if all(np.hypot(*(track - c).T).min() > n for c, n in zip(centres, need, strict=True)):
            return float(delay)
    return None
