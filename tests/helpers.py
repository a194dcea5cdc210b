"""Helpers shared by the test modules (imported as ``helpers``: pytest puts tests/ on the path)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

#: MJCF elements that must carry a name (outside <default> classes).
NAMED_TAGS = ("body", "geom", "joint", "freejoint", "site", "general", "gyro", "material",
              "exclude", "light", "texture", "camera", "numeric")


def unnamed_elements(path: Path) -> list[str]:
    """Tags of the MJCF elements in ``path`` that should be named and are not."""
    tree = ET.parse(path)
    parents = {child: parent for parent in tree.iter() for child in parent}

    def in_default(element: ET.Element) -> bool:
        node = element
        while node in parents:
            node = parents[node]
            if node.tag == "default":
                return True
        return False

    return [el.tag for el in tree.iter()
            if el.tag in NAMED_TAGS and "name" not in el.attrib and not in_default(el)]


def fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle through the points: ``(centre_x, centre_y, radius)``."""
    a = np.c_[2 * x, 2 * y, np.ones_like(x)]
    cx, cy, c = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    return float(cx), float(cy), math.sqrt(c + cx**2 + cy**2)


# --- controllers: a Task and Observations by hand, and a kinematic unicycle ----------------------


def make_robot(control_point_offset_m: float = 0.0, wheel_radius_m: float = 0.033,
               half_track_m: float = 0.08, footprint_radius_m: float = 0.12,
               footprint_offset_m: float = 0.0, top_wheel_radps: float = 6.0):
    """A :class:`apf_mj.control.interface.RobotInfo` given by hand (a small differential drive)."""
    from apf_mj.control.interface import RobotInfo

    return RobotInfo(wheel_radius_m, half_track_m, footprint_radius_m, footprint_offset_m,
                     control_point_offset_m, top_wheel_radps)


def map_obstacles(obstacles=()) -> tuple:
    """``(x, y, r)`` or ``(x, y, r, vx, vy)`` tuples (or MapObstacles) as a map: a tuple of
    :class:`apf_mj.control.interface.MapObstacle`, indexed in order."""
    from apf_mj.control.interface import MapObstacle

    out = []
    for i, o in enumerate(obstacles):
        if isinstance(o, MapObstacle):
            out.append(o._replace(index=i))
            continue
        x, y, r, *vel = (float(v) for v in o)
        vx, vy = vel if vel else (0.0, 0.0)
        out.append(MapObstacle(x, y, r, vx, vy, bool(vel), i))
    return tuple(out)


def make_task(goal=(1.5, 0.0), tolerance: float = 0.1, obstacles=(), ctrl_dt_s: float = 0.02,
              waypoints=(), duration_s: float = 150.0, control_point_offset_m: float = 0.0,
              robot=None, seed: int = 0):
    """A :class:`apf_mj.control.interface.Task` as :func:`apf_mj.sim.driver.run_loop` builds it: the
    route
    ``waypoints`` (``(x, y, tolerance)`` each) then the goal, obstacles ``(x, y, r)``."""
    from apf_mj.control.interface import Target, Task

    route = [Target(float(x), float(y), float(tol), i, False)
             for i, (x, y, tol) in enumerate(waypoints)]
    route.append(Target(float(goal[0]), float(goal[1]), float(tolerance), len(route), True))
    if robot is None:
        robot = make_robot(control_point_offset_m)
    return Task(route[-1], tuple(route), robot, float(ctrl_dt_s), float(duration_s),
                map_obstacles(obstacles), int(seed))


def obs_at(t: float, x: float, y: float, heading: float, task, target_index: int = 0,
           obstacles=None):
    """The :class:`apf_mj.control.interface.Observation` of estimated pose ``(x, y, heading)`` at
    ``t``, aiming at ``task.route[target_index]`` (the first target by default, as at the start
    of a run), with ``task.obstacles`` (the same tuple object) unless ``obstacles`` is given."""
    from apf_mj.control.interface import Observation, Pose

    if obstacles is None:
        obstacles = task.obstacles
    elif not isinstance(obstacles, tuple) or (obstacles and not hasattr(obstacles[0], "x_m")):
        obstacles = map_obstacles(obstacles)
    return Observation(float(t), Pose(float(x), float(y), float(heading)), (0, 0), 0.0,
                       task.route[target_index], obstacles)


class UnicycleRun:
    """What :func:`unicycle_run` recorded, one entry per control tick."""

    def __init__(self) -> None:
        self.t: list = []
        self.x: list = []
        self.y: list = []
        self.heading: list = []
        self.commands: list = []
        self.targets: list = []
        self.events: list[tuple[float, str, float, float]] = []
        self.obstacles: list = []

    def arrays(self) -> UnicycleRun:
        for name in ("t", "x", "y", "heading", "targets"):
            setattr(self, name, np.asarray(getattr(self, name)))
        return self

    @property
    def names(self) -> list[str]:
        """The events' texts, in order."""
        return [e[1] for e in self.events]

    def arrival_index(self) -> int:
        """The first tick whose command is ``"arrived"``."""
        return [c.mode for c in self.commands].index("arrived")


def unicycle_run(controller, task, start=(0.0, 0.0, 0.0), duration_s: float | None = None,
                 after_arrival_ticks: int = 50, obstacles_at=None) -> UnicycleRun:
    """A forward-Euler unicycle ``x += v cos(th) dt, y += v sin(th) dt, th += omega dt`` driven
    by ``controller`` (reset with ``task`` first), the estimate being the true pose.

    The route is followed as :func:`apf_mj.sim.driver.run_loop` does: the target moves on (event
    ``"waypoint <i> reached"``) while the pose is within a waypoint's tolerance.
    ``obstacles_at(t)`` gives the map of moving obstacles (``(x, y, r)`` tuples) at each tick;
    without it every tick sees ``task.obstacles``. Ends ``after_arrival_ticks`` after the
    first ``"arrived"`` command, or after ``duration_s`` (the task's by default).
    """
    dt = task.ctrl_dt_s
    duration_s = task.duration_s if duration_s is None else duration_s
    controller.reset(task)
    x, y, th = start
    run = UnicycleRun()
    target_i = 0
    last = len(task.route) - 1
    left = after_arrival_ticks
    for i in range(int(round(duration_s / dt))):
        t = i * dt
        events: tuple = ()
        while target_i < last and math.hypot(task.route[target_i].x_m - x,
                                             task.route[target_i].y_m - y) \
                < task.route[target_i].tolerance_m:
            events += (f"waypoint {target_i} reached",)
            target_i += 1
        obstacles = None if obstacles_at is None else map_obstacles(obstacles_at(t))
        cmd = controller.step(obs_at(t, x, y, th, task, target_i, obstacles))
        run.t.append(t)
        run.x.append(x)
        run.y.append(y)
        run.heading.append(th)
        run.commands.append(cmd)
        run.targets.append(target_i)
        run.obstacles.append(task.obstacles if obstacles is None else obstacles)
        run.events += [(t, e, x, y) for e in events + tuple(cmd.events)]
        if cmd.mode == "arrived":
            left -= 1
            if left < 0:
                break
        x += cmd.v_mps * math.cos(th) * dt
        y += cmd.v_mps * math.sin(th) * dt
        th += cmd.omega_radps * dt
    return run.arrays()


# --- controllers that misbehave (tests/test_loop.py, test_runner.py, test_fuzz.py) ---

#: Faults run_loop turns into the failure ``controller_error``: what the controller does at its
#: faulty step (``"raise"`` raises, ``"reset"`` raises from ``reset(task)``, the rest return it).
FAULTS: tuple[str, ...] = (
    "raise", "raise_key_error", "none", "string", "tuple", "number", "neither", "half", "both",
    "nan_v", "inf_omega", "neg_inf_left", "nan_right", "text_v", "complex_v", "nan_force",
    "events_str", "mode_int", "mode_none", "mode_list", "events_int", "force_int",
    "force_short",
)


class ControllerFault(Exception):
    """What a faulty controller raises."""


def faulty_output(fault: str):
    """The faulty answer of ``fault`` (raises for ``"raise"``)."""
    from apf_mj.control.interface import Command

    good = {"v_mps": 0.05, "omega_radps": 0.0}
    if fault == "raise":
        raise ControllerFault("deliberate fault")
    if fault == "raise_key_error":
        return {}["missing"]
    answers = {
        "none": None,
        "string": "forward",
        "tuple": (0.05, 0.0),
        "number": 0.05,
        "neither": Command(),
        "half": Command(v_mps=0.05),
        "both": Command(v_mps=0.05, omega_radps=0.0, left_radps=1.0, right_radps=1.0),
        "nan_v": Command(v_mps=math.nan, omega_radps=0.0),
        "inf_omega": Command(v_mps=0.0, omega_radps=math.inf),
        "neg_inf_left": Command(left_radps=-math.inf, right_radps=1.0),
        "nan_right": Command(left_radps=1.0, right_radps=math.nan),
        "text_v": Command(v_mps="fast", omega_radps=0.0),
        "complex_v": Command(v_mps=1j, omega_radps=0.0),
        "nan_force": Command(**good, force_xy=(math.nan, 0.0)),
        "events_str": Command(**good, events="hello"),
        "mode_int": Command(**good, mode=7),
        "mode_none": Command(**good, mode=None),
        "mode_list": Command(**good, mode=["drive"]),
        "events_int": Command(**good, events=5),
        "force_int": Command(**good, force_xy=5),
        "force_short": Command(**good, force_xy=(1.0,)),
    }
    return answers[fault]


class FaultyController:
    """Creeps ahead at 5 cm/s; its ``at``-th step (1-based) commits ``fault``. ``"reset"``
    raises from ``reset(task)`` instead."""

    def __init__(self, fault: str = "raise", at: int = 50) -> None:
        self.fault = fault
        self.at = at
        self.steps = 0

    def reset(self, task) -> None:
        self.steps = 0
        if self.fault == "reset":
            raise ControllerFault("reset refused")

    def step(self, obs):
        from apf_mj.control.interface import Command

        self.steps += 1
        if self.steps == self.at:
            return faulty_output(self.fault)
        return Command(v_mps=0.05, omega_radps=0.0)


def mcap_message_count(path: Path) -> int:
    """How many messages the MCAP file at ``path`` holds (it must be readable to the end)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


# --- the controller registry: the built-ins only, or with an extra kind "installed" -----------

#: An extra controller kind as an installed package would add it (tests/user_laws); its name
#: and parameters are chosen to collide with the built-ins' messages and keys.
EXTRA_KIND = "extra-law.v2"
EXTRA_ENTRY_POINT = "scenario_user_laws:InstalledLaw"


def builtin_registry(monkeypatch) -> None:
    """A fresh process registry of the built-in kinds only: installed entry points are not read,
    so tests that spell out the list of kinds hold whatever is installed."""
    from apf_mj.control import registry

    monkeypatch.setattr(registry, "entry_points", lambda group: ())
    monkeypatch.setattr(registry, "REGISTRY", registry.ControllerRegistry())


def install_extra_kind(monkeypatch) -> str:
    """A fresh process registry that finds :data:`EXTRA_KIND` among the installed entry points
    (as after ``pip install`` of a package declaring it); returns its name."""
    from importlib.metadata import EntryPoint

    from apf_mj.control import registry

    monkeypatch.syspath_prepend(str(Path(__file__).parent / "user_laws"))
    point = EntryPoint(EXTRA_KIND, EXTRA_ENTRY_POINT, registry.ENTRY_POINT_GROUP)
    monkeypatch.setattr(registry, "entry_points",
                        lambda group: (point,) if group == registry.ENTRY_POINT_GROUP else ())
    monkeypatch.setattr(registry, "REGISTRY", registry.ControllerRegistry())
    return EXTRA_KIND
