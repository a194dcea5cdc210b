"""A scenario's ``robot`` key: a robot's name, or an MJCF file relative to the scenario file.

:func:`check_robot` resolves it (:mod:`apf_mj.sim.robots`) and holds a robot file (and an
installed package's robot) to the robot contract (:mod:`apf_mj.sim.robot_contract`) when the
scenario is loaded, before anything runs: a fault is one :class:`ScenarioError` on the ``robot`` key
naming the file and the element (``"env.toml: robot: expected a hinge joint named
'left_wheel' (...) in my_robot.xml, got none"``).
"""

from __future__ import annotations

import os
from pathlib import Path

from apf_mj.errors import RobotModelError, ScenarioError, UsageError, did_you_mean
from apf_mj.experiments.scenario.spec import got
from apf_mj.sim import robots
from apf_mj.sim.robots import BUILT_IN, RobotModel, is_robot_file

__all__ = ["ROBOT_KEY", "scenario_folder", "check_robot", "check_robot_lidar"]

#: The key of the robot.
ROBOT_KEY = "robot"


def scenario_folder(source: str) -> str | None:
    """The folder a scenario's relative robot file is resolved in: the scenario file's own
    (None where ``source`` is no file, ``"<string>"``: the current folder)."""
    return str(Path(source).parent) if os.path.isfile(source) else None


def check_robot(text: str, source: str, typed: bool = False) -> RobotModel:
    """The robot ``text`` of the scenario read from ``source``, resolved and checked; a file
    relative to the scenario file, or with ``typed`` (an override: ``--set``, a grid value)
    relative to the current folder, as any path typed on a command line is."""
    if not is_robot_file(text) and text not in robots.REGISTRY:
        names = robots.REGISTRY.names()
        raise ScenarioError(source, ROBOT_KEY, robots.REGISTRY.expected(),
                            f"{got(text)}{did_you_mean(text, names)}")
    try:
        folder = None if typed else scenario_folder(source)
        model = robots.REGISTRY.resolve(text, folder, ROBOT_KEY)
        if model.source not in (BUILT_IN, "registered"):  # those are checked already
            from apf_mj.sim.robot_contract import check_robot_file

            check_robot_file(model.path, model.shown)
    except RobotModelError as err:
        raise err.scenario_error(source, ROBOT_KEY) from None
    except UsageError as err:  # an installed robot whose entry point does not load
        raise ScenarioError(source, ROBOT_KEY, "a robot that loads", str(err)) from None
    return model


def check_robot_lidar(robot: RobotModel, source: str) -> None:
    """A scenario whose lidar is enabled needs a robot with a ``lidar`` site (read from the
    parsed file, 0.2 ms)."""
    import mujoco

    from apf_mj.sim.names import LIDAR_SITE

    if mujoco.MjSpec.from_file(robot.path).site(LIDAR_SITE) is None:
        err = ScenarioError(source, "sensors.lidar.enabled",
                            f"false for a robot without a {LIDAR_SITE!r} site ({robot.shown}; "
                            "docs/robots.md)", "true")
        err.related = (ROBOT_KEY,)
        raise err
