"""The static world families: ``forest``, ``gaps``, ``traps``, ``far`` and ``slippery``.

Each builder draws one candidate world from ``rng`` in the course frame (start at the origin
facing +x), sized to the robot: lengths are multiples of its width ``W`` (twice the footprint
radius), except ``far``'s course, which is in metres per robot. The ranges are listed in
``docs/worlds.md``. ``index`` picks a family's level (density, number of walls, shape) in turn,
``index // 2`` so that both robots of the default cycle get every level; world ``index`` has
the same level whichever robot it is generated for.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from apf_mj.experiments.worlds.layout import Layout
from apf_mj.experiments.worlds.robots import RobotFacts

__all__ = [
    "FOREST_DENSITIES", "FAR_COURSE_M", "Draft", "Rules", "forest", "gaps", "traps", "far",
    "slippery", "keep_out_m", "wall_thickness_m"
]

#: Fraction of the field between start and goal that ``forest``'s obstacles cover, by level.
FOREST_DENSITIES: tuple[float, ...] = (0.04, 0.08, 0.12, 0.16)
#: ``far``'s start-goal distance (m) per robot: 10-30 m for paper A's 1.5 m/s castor robot and
#: the 2 m/s ``jackal``, 5-12 m for the 0.2 m/s XL430 robot (a 12 m course is a minute at its
#: top speed), 6-15 m for the 0.26 m/s ``waffle_pi`` (15 m: a minute at its top speed).
FAR_COURSE_M: Mapping[str, tuple[float, float]] = MappingProxyType({
    "castor_wmr": (10.0, 30.0), "ddmr_xl430": (5.0, 12.0),
    "waffle_pi": (6.0, 15.0), "jackal": (10.0, 30.0),
})
_MAX_FOREST_OBSTACLES = 60


class Rules(NamedTuple):
    """A family's own rules for the goal and the time, where it does not take the robot's
    (``barn``: BARN's); without them a world's goal tolerance is the robot's
    (:attr:`RobotFacts.goal_tolerance_m`), the robot stops there, and its duration follows its
    optimal time (:func:`apf_mj.experiments.worlds.generate.world_duration_s`)."""

    tolerance_m: float
    must_stop: bool
    """``goal.must_stop``: False ends the run on entering the tolerance, moving or not."""
    duration_s: float
    lidar_fov_deg: float | None = None
    """``sensors.lidar.fov_deg`` written into the world (None: the scenario's default)."""


class Draft(NamedTuple):
    """One candidate world in the course frame."""

    layout: Layout
    goal_xy: tuple[float, float]
    friction: float = 1.0
    rules: Rules | None = None


def keep_out_m(facts: RobotFacts) -> float:
    """No obstacle comes nearer the start or the goal than this: room to turn in place, plus a
    quarter of the robot's width."""
    return facts.turn_clearance_m + 0.25 * facts.width_m


def wall_thickness_m(facts: RobotFacts) -> float:
    """Generated walls: 0.3 of the robot's width, at least 0.1 m."""
    return max(0.1, round(0.3 * facts.width_m, 3))


def _clear_of_ends(x: float, y: float, reach: float, ends: list[tuple[float, float]],
                   keep: float) -> bool:
    return all(math.hypot(x - ex, y - ey) - reach >= keep for ex, ey in ends)


def forest(rng: np.random.Generator, facts: RobotFacts, index: int) -> Draft:
    """Posts and turned boxes at one of :data:`FOREST_DENSITIES` in a walled room."""
    w, keep, t = facts.width_m, keep_out_m(facts), wall_thickness_m(facts)
    length = rng.uniform(10.0, 15.0) * w
    half = rng.uniform(2.5, 4.0) * w
    end = keep + 0.5 * w
    layout = Layout(facts.obstacle_height_m)
    layout.room(-end, length + end, half, t)
    density = FOREST_DENSITIES[(index // 2) % len(FOREST_DENSITIES)]
    mean_area = 0.39 * w * w  # the mean of the circles' and boxes' areas drawn below
    count = min(_MAX_FOREST_OBSTACLES, int(round(density * length * 2.0 * half / mean_area)))
    ends = [(0.0, 0.0), (length, 0.0)]
    for _ in range(count):
        for _try in range(20):
            x, y = rng.uniform(0.0, length), rng.uniform(-half, half)
            if rng.random() < 0.6:
                r = rng.uniform(0.15, 0.5) * w
                if _clear_of_ends(x, y, r, ends, keep):
                    layout.circle(x, y, r)
                    break
            else:
                sx, sy = rng.uniform(0.3, 1.0, size=2) * w
                if _clear_of_ends(x, y, 0.5 * math.hypot(sx, sy), ends, keep):
                    layout.box(x, y, sx, sy, rng.uniform(0.0, math.pi))
                    break
    return Draft(layout, (length, 0.0))


def gaps(rng: np.random.Generator, facts: RobotFacts, index: int) -> Draft:
    """One to three walls across a walled room, each with a doorway 1.5 to 3 robot widths
    wide, off the start-goal line on alternate sides."""
    w, keep, t = facts.width_m, keep_out_m(facts), wall_thickness_m(facts)
    length = rng.uniform(10.0, 15.0) * w
    half = rng.uniform(3.0, 5.0) * w
    end = keep + 0.5 * w
    layout = Layout(facts.obstacle_height_m)
    layout.room(-end, length + end, half, t)
    walls = 1 + (index // 2) % 3
    spacing = length / (walls + 1)
    side = 1.0 if rng.random() < 0.5 else -1.0
    for k in range(walls):
        x = (k + 1) * spacing + rng.uniform(-0.15, 0.15) * spacing
        x = min(max(x, keep + t), length - keep - t)
        door = rng.uniform(1.5, 3.0) * w
        centre = side * rng.uniform(0.2, 1.0) * (half - door / 2.0)  # off the line, by turns
        side = -side
        layout.wall(x, -half, x, centre - door / 2.0, t)
        layout.wall(x, centre + door / 2.0, x, half, t)
    return Draft(layout, (length, 0.0))


def traps(rng: np.random.Generator, facts: RobotFacts, index: int) -> Draft:
    """A U-shape or a concave arc of walls across the start-goal line, open towards the start,
    in open space: the robot must go round it."""
    w, keep, t = facts.width_m, keep_out_m(facts), wall_thickness_m(facts)
    mouth = keep + rng.uniform(2.0, 4.0) * w
    yc = rng.uniform(-0.5, 0.5) * w
    layout = Layout(facts.obstacle_height_m)
    if (index // 2) % 2 == 0:  # a U: two arms and a back wall
        a = rng.uniform(1.5, 2.5) * w + t / 2.0  # the arms' centre lines
        back = mouth + rng.uniform(2.0, 4.0) * w
        layout.wall(back, yc - a - t / 2.0, back, yc + a + t / 2.0, t)
        layout.wall(mouth, yc - a, back, yc - a, t)
        layout.wall(mouth, yc + a, back, yc + a, t)
    else:  # a concave arc of six walls
        radius = rng.uniform(2.5, 4.0) * w
        span = math.radians(rng.uniform(55.0, 80.0))
        back = mouth + radius * (1.0 - math.cos(span))
        cx = back - radius
        phis = np.linspace(-span, span, 7)
        pts = [(cx + radius * math.cos(p), yc + radius * math.sin(p)) for p in phis]
        for (x0, y0), (x1, y1) in zip(pts[:-1], pts[1:], strict=True):
            ux, uy = (x1 - x0), (y1 - y0)
            n = math.hypot(ux, uy)
            ex, ey = ux / n * t / 2.0, uy / n * t / 2.0  # run on to close the joints
            layout.wall(x0 - ex, y0 - ey, x1 + ex, y1 + ey, t)
    goal_x = back + t + keep + rng.uniform(2.0, 4.0) * w
    return Draft(layout, (goal_x, 0.0))


def far(rng: np.random.Generator, facts: RobotFacts, index: int) -> Draft:
    """A distant goal (:data:`FAR_COURSE_M`) with posts near the straight line, in open
    space."""
    w, keep = facts.width_m, keep_out_m(facts)
    lo, hi = FAR_COURSE_M.get(facts.name, (6.4 * w, 19.0 * w))
    length = rng.uniform(lo, hi)
    spacing = rng.uniform(3.0, 6.0) * w
    count = max(1, int(round((length - 2.0 * keep) / spacing)))
    layout = Layout(facts.obstacle_height_m)
    ends = [(0.0, 0.0), (length, 0.0)]
    for _ in range(count):
        for _try in range(20):
            x, y = rng.uniform(keep, length - keep), rng.uniform(-1.5, 1.5) * w
            r = rng.uniform(0.25, 0.75) * w
            if _clear_of_ends(x, y, r, ends, keep):
                layout.circle(x, y, r)
                break
    return Draft(layout, (length, 0.0))


def slippery(rng: np.random.Generator, facts: RobotFacts, index: int) -> Draft:
    """Floor friction 0.1 to 0.3 with turns: baffles from alternate sides of a walled room, or
    a zigzag route of waypoints with a post outside each turn."""
    w, keep, t = facts.width_m, keep_out_m(facts), wall_thickness_m(facts)
    friction = rng.uniform(0.1, 0.3)
    layout = Layout(facts.obstacle_height_m)
    if (index // 2) % 2 == 0:  # baffles
        length = rng.uniform(10.0, 15.0) * w
        half = rng.uniform(2.5, 3.5) * w
        end = keep + 0.5 * w
        layout.room(-end, length + end, half, t)
        count = int(rng.integers(2, 5))
        side = 1.0 if rng.random() < 0.5 else -1.0
        for x in np.linspace(keep + w, length - keep - w, count):
            opening = rng.uniform(1.8, 3.0) * w
            layout.wall(float(x), side * half, float(x), -side * (half - opening), t)
            side = -side
        return Draft(layout, (length, 0.0), friction)
    turns = int(rng.integers(2, 5))
    heading, x, y = 0.0, 0.0, 0.0
    sign = 1.0 if rng.random() < 0.5 else -1.0
    corners = [(x, y)]
    for _ in range(turns + 1):
        leg = rng.uniform(3.0, 5.0) * w
        x, y = x + leg * math.cos(heading), y + leg * math.sin(heading)
        corners.append((x, y))
        heading += sign * math.radians(rng.uniform(45.0, 110.0))
        heading = max(-math.radians(110.0), min(math.radians(110.0), heading))
        sign = -sign
    for (px, py), (cx, cy), (nx, ny) in zip(corners[:-2], corners[1:-1], corners[2:],
                                             strict=True):
        layout.waypoint(cx, cy)
        uin = np.array([cx - px, cy - py]) / math.hypot(cx - px, cy - py)
        uout = np.array([nx - cx, ny - cy]) / math.hypot(nx - cx, ny - cy)
        inside = uout - uin
        if np.hypot(*inside) < 1e-6:
            continue
        inside /= np.hypot(*inside)
        r = rng.uniform(0.25, 0.5) * w
        reach = facts.turn_clearance_m + rng.uniform(0.5, 1.5) * w + r
        layout.circle(cx - reach * inside[0], cy - reach * inside[1], r)
    return Draft(layout, corners[-1], friction)
