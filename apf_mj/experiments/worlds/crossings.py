"""The ``crossings`` family: persons walking across, towards and ahead of the robot on an open
course.

Each person is a moving circle of radius 0.25 to 0.3 m, timed against the robot at its top
speed so that the two would meet near a point of the course, each walking from the start of
the run (a person standing still and then rushing at the robot is no fair test of a reactive
law, least of all of a slow robot's): a crossing walks across the start-goal line at 45 to 135
degrees; a head-on one comes from beyond the goal along the line
and steps aside near the meeting point; one being overtaken walks ahead of the robot along the
line, slower than the robot's top speed, and steps aside about when the robot catches up.
Whether the robot can keep clear is the path check's timing rule
(:mod:`apf_mj.experiments.worlds.walkers`).
"""

from __future__ import annotations

import math

import numpy as np

from apf_mj.experiments.worlds.families import Draft, keep_out_m
from apf_mj.experiments.worlds.layout import Layout
from apf_mj.experiments.worlds.robots import RobotFacts

__all__ = ["WALKER_KINDS", "PERSON_HEIGHT_M", "walker_speed_range_mps", "crossings"]

#: The kinds of walker, drawn at random for each person.
WALKER_KINDS: tuple[str, ...] = ("crossing", "head_on", "overtaken")
PERSON_HEIGHT_M = 1.7
#: Persons' walking speeds (m/s).
_WALK_MPS = (0.5, 1.5)
#: A person being overtaken walks at this fraction of the robot's top speed at most.
_OVERTAKEN_FRACTION = (0.3, 0.7)


def walker_speed_range_mps(kind: str, top_speed_mps: float) -> tuple[float, float]:
    """The walking speeds of ``kind`` for a robot of ``top_speed_mps``: 0.5 to 1.5 m/s,
    except a person being overtaken, who walks 0.5 m/s up to 0.7 of the robot's top speed, or
    0.3 to 0.7 of it for a robot slower than 0.5 / 0.7 m/s."""
    if kind != "overtaken":
        return _WALK_MPS
    hi = min(_WALK_MPS[1], _OVERTAKEN_FRACTION[1] * top_speed_mps)
    if hi > _WALK_MPS[0]:
        return _WALK_MPS[0], hi
    return _OVERTAKEN_FRACTION[0] * top_speed_mps, hi


def crossings(rng: np.random.Generator, facts: RobotFacts, index: int) -> Draft:
    """One to three persons (by level) on a course of 10 to 15 robot widths."""
    keep = keep_out_m(facts)
    length = rng.uniform(10.0, 15.0) * facts.width_m
    layout = Layout(facts.obstacle_height_m)
    starts: list[tuple[float, float, float]] = []  # (x, y, radius) of the persons so far
    for _ in range(1 + (index // 2) % 3):
        for _try in range(10):  # a person standing clear of the others at the start
            points, radius, speed, start_time = _person(rng, facts, length, keep)
            x, y = points[0]
            if all(math.hypot(x - ox, y - oy) > radius + r + 0.1 for ox, oy, r in starts):
                break
        starts.append((points[0][0], points[0][1], radius))
        layout.walker(points, radius, speed, start_time, PERSON_HEIGHT_M)
    return Draft(layout, (length, 0.0))


def _person(rng: np.random.Generator, facts: RobotFacts, length: float, keep: float
            ) -> tuple[list[tuple[float, float]], float, float, float]:
    """One person: the points walked, radius, speed and start time."""
    w, v = facts.width_m, facts.top_speed_mps
    kind = WALKER_KINDS[int(rng.integers(len(WALKER_KINDS)))]
    radius = rng.uniform(0.25, 0.3)
    speed = rng.uniform(*walker_speed_range_mps(kind, v))
    conflict_s = (w + 2.0 * radius) / v  # how long the robot takes to pass a person
    meet = rng.uniform(0.3, 0.7) * length
    t_meet = meet / v
    lateral = facts.footprint_radius_m + radius + rng.uniform(2.0, 4.0) * w
    side = 1.0 if rng.random() < 0.5 else -1.0
    if kind == "crossing":
        phi = math.radians(rng.uniform(45.0, 135.0))
        d = np.array([math.cos(phi), side * math.sin(phi)])
        half_walk = lateral / math.sin(phi)
        arrive = t_meet + rng.uniform(-1.0, 1.0) * conflict_s
        lead = max(speed * max(arrive, 0.0), lateral / math.sin(phi))  # walking from t = 0
        m = np.array([meet, 0.0])
        points = [tuple(m - lead * d), tuple(m + half_walk * d)]
        start_time = 0.0
    elif kind == "head_on":
        y0 = rng.uniform(-0.5, 0.5) * w
        arrive = t_meet + rng.uniform(-1.5, 0.5) * conflict_s
        x0 = max(meet + speed * max(arrive, 0.0),  # walking from t = 0
                 length + keep + radius + rng.uniform(0.0, 2.0) * w)
        aside = (meet - rng.uniform(1.0, 2.0) * w, y0 + side * lateral)
        points = [(x0, y0), (meet, y0), aside]
        start_time = max(0.0, arrive - (x0 - meet) / speed)
    else:  # overtaken
        y0 = rng.uniform(-0.5, 0.5) * w
        x0 = keep + radius + rng.uniform(1.0, 3.0) * w
        catch_s = max(0.0, x0 - facts.footprint_radius_m - radius) / (v - speed)
        leave = x0 + speed * catch_s * rng.uniform(0.6, 1.2)
        leave = min(max(leave, x0 + w), length - keep - w)
        aside = (leave + rng.uniform(1.0, 2.0) * w, y0 + side * lateral)
        points = [(x0, y0), (leave, y0), aside]
        start_time = 0.0
    return [(float(x), float(y)) for x, y in points], radius, speed, start_time
