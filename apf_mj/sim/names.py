"""Names of MJCF elements and files used from Python, kept in one place.

Every element of the robot models that Python code looks up is named here, so a renamed element
breaks in one obvious spot. Robot models live in ``apf_mj/models/<robot>/robot.xml`` (with
``scene.xml``, which includes it, and a README of its sources); every robot uses
the same element names so that the simulator, sensors and metrics work for any of them.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = [
    "MODELS_DIR", "ROBOT_NAMES", "ROBOT_FILE", "SCENE_FILE", "BASE_BODY", "BASE_FREEJOINT",
    "BASE_SITE",
    "GYRO_SENSOR", "LEFT_WHEEL_JOINT", "RIGHT_WHEEL_JOINT", "LEFT_WHEEL_GEOM", "RIGHT_WHEEL_GEOM",
    "LEFT_ACTUATOR", "RIGHT_ACTUATOR", "SERVO_UNIT_NUMERIC", "SERVO_LIMIT_NUMERIC", "MOTOR_TEXT",
    "EFFECTIVE_TRACK_NUMERIC", "TIRE_SUFFIX", "chained_wheel_side", "tire_geom",
    "CONTROL_POINT_SITE", "LIDAR_SITE", "FLOOR_GEOM", "GOAL_SITE", "OBSTACLE_PREFIX",
    "POINT_OBSTACLE_RADIUS_M", "robot_model_path", "scene_model_path"
]

#: Folder holding the robot MJCF files and the scene.
MODELS_DIR: Path = Path(str(resources.files("apf_mj").joinpath("models")))
"""The robot models, package data of apf_mj (``apf_mj/models``), found through the package."""

#: Robots that scenarios may name; each is ``apf_mj/models/<name>/robot.xml``.
ROBOT_NAMES: tuple[str, ...] = ("ddmr_xl430", "castor_wmr", "waffle_pi", "jackal")

#: A robot's own MJCF file, in its folder.
ROBOT_FILE: str = "robot.xml"
#: The scene (floor and light) beside it that includes it, for ``python -m mujoco.viewer``.
SCENE_FILE: str = "scene.xml"

BASE_BODY = "base"
BASE_FREEJOINT = "base_freejoint"
BASE_SITE = "imu"
GYRO_SENSOR = "gyro"
LEFT_WHEEL_JOINT = "left_wheel"
RIGHT_WHEEL_JOINT = "right_wheel"
LEFT_WHEEL_GEOM = "left_wheel_tire"
RIGHT_WHEEL_GEOM = "right_wheel_tire"
LEFT_ACTUATOR = "left_servo"
RIGHT_ACTUATOR = "right_servo"
#: A tyre geom is named after its wheel's joint: ``<joint>_tire`` (``left_wheel_tire``).
TIRE_SUFFIX = "_tire"
#: Custom numerics of a robot model: its servo's velocity unit (rev/min) and Velocity Limit.
SERVO_UNIT_NUMERIC = "servo_velocity_unit_rpm"
SERVO_LIMIT_NUMERIC = "servo_velocity_limit_units"
#: Custom text of a robot model: the name of its wheel motor (apf_mj.sim.motors; absent: the
#: XL430), ``<custom><text name="motor" data="xm430_w210_12v"/></custom>``.
MOTOR_TEXT = "motor"
#: Custom numeric of a robot model: the track (m) its kinematics and odometry use in place of the
#: wheels' spacing, a skid-steer's effective track (measured by a spin in place,
#: :func:`apf_mj.tools.spin.measure_effective_track`; absent: the wheels' spacing).
EFFECTIVE_TRACK_NUMERIC = "effective_track_m"
#: The point P that paper A's controller steers, a site on the base (absent: the axle centre).
CONTROL_POINT_SITE = "control_point"
#: Where a robot's 2D lidar scans from (optional: robots without it have no lidar).
LIDAR_SITE = "lidar"
FLOOR_GEOM = "floor"
GOAL_SITE = "goal"
#: Obstacle bodies and geoms are named ``obstacle_<index>``.
OBSTACLE_PREFIX = "obstacle_"
#: A point obstacle (``radius_m = 0``, as in paper B) is built as a thin post of this radius.
POINT_OBSTACLE_RADIUS_M: float = 0.01


def chained_wheel_side(joint: str, prefix: str = "") -> str | None:
    """``"left"`` or ``"right"`` for the joint of a skid-steer's chained wheel, None for any
    other joint: a chained wheel of the left side is a joint named ``left_wheel_<suffix>``
    (``left_wheel_rear``), held by a joint equality to :data:`LEFT_WHEEL_JOINT`, the side's
    driven wheel (``docs/robots.md``)."""
    for side, driven in (("left", LEFT_WHEEL_JOINT), ("right", RIGHT_WHEEL_JOINT)):
        head = prefix + driven + "_"
        if joint.startswith(head) and len(joint) > len(head):
            return side
    return None


def tire_geom(joint: str) -> str:
    """The name of the tyre geom of the wheel whose joint is ``joint``: ``<joint>_tire``."""
    return joint + TIRE_SUFFIX


def robot_model_path(robot: str) -> Path:
    """Path of the MJCF file of ``robot`` (one of :data:`ROBOT_NAMES`)."""
    return MODELS_DIR / robot / ROBOT_FILE


def scene_model_path(robot: str) -> Path:
    """Path of the scene file that shows ``robot`` on a floor."""
    return MODELS_DIR / robot / SCENE_FILE
