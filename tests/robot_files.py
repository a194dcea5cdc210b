"""Helpers shared by tests/test_robots.py and tests/test_robot_contract.py (imported as
``robot_files``): robot files and scenarios written into a test's folder."""

from __future__ import annotations

from pathlib import Path

from apf_mj.sim import names

BUILT_IN = "ddmr_xl430"
#: The built-in robot's own file, read as text.
SOURCE = names.robot_model_path(BUILT_IN).read_text(encoding="utf-8")

#: The elements a robot file may lack, as the built-in's file writes them.
LEFT_WHEEL_JOINT = '<joint name="left_wheel" class="wheel"/>'
LEFT_ACTUATOR = '<general name="left_servo" class="servo" joint="left_wheel"/>'
GYRO = '<gyro name="gyro" site="imu"/>'


def write_robot(path: Path, *changes: tuple[str, str]) -> Path:
    """A copy of the built-in robot's file at ``path``, each ``(old, new)`` of ``changes``
    made (each ``old`` must be in it)."""
    text = SOURCE
    for old, new in changes:
        assert old in text, old
        text = text.replace(old, new)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def write_scenario(path: Path, robot: str, duration_s: float = 1.0) -> Path:
    """A short scenario (paper B's environment 4, its first second) on ``robot``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        f'name = "robot-file"\nrobot = "{robot}"\nduration_s = {duration_s}\n'
        "[goal]\nx_m = 1.5\ny_m = 0.0\n[controller]\nkind = \"apf_force\"\n"
        "[[obstacles]]\nx_m = 0.5\ny_m = 0.1\nradius_m = 0.0\n", encoding="utf-8")
    return path
