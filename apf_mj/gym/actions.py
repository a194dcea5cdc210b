"""A policy's action as a :class:`~apf_mj.control.interface.Command`: one text for the
environment and the controller that runs a trained policy.

The action is ``Box(-1, 1, (2,))``: with ``"twist"`` (the default) the forward speed and the
yaw rate as fractions of the robot's top speed and top yaw rate (Eq. 7 at the servos' real top
wheel speed); with ``"wheels"`` the left and right wheel speeds as fractions of the top wheel
speed. Values outside [-1, 1] are clipped.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from apf_mj.control.interface import Command, RobotInfo

__all__ = ["ACTION_MODES", "action_space", "clipped", "command_of", "to_action"]

#: What an action's two numbers mean.
ACTION_MODES: tuple[str, ...] = ("twist", "wheels")


def check_mode(mode: str) -> str:
    """``mode`` if it is one of :data:`ACTION_MODES` (a ValueError naming them otherwise)."""
    if mode not in ACTION_MODES:
        raise ValueError(f"action: expected one of {', '.join(ACTION_MODES)}, got {mode!r}")
    return mode


def action_space() -> Any:
    """``gymnasium.spaces.Box(-1, 1, (2,), float32)``."""
    from gymnasium import spaces

    return spaces.Box(-1.0, 1.0, (2,), np.float32)


def clipped(action: Any) -> tuple[float, float]:
    """The action's two numbers, each clipped to [-1, 1] (NaN stays NaN: the adapter refuses
    it)."""
    if isinstance(action, tuple) and len(action) == 2:  # already two numbers: the env's
        a0, a1 = action
    elif isinstance(action, np.ndarray) and action.shape == (2,):
        a0, a1 = action.tolist()
    else:
        a0, a1 = np.asarray(action, dtype=np.float64).reshape(2).tolist()
    return (-1.0 if a0 < -1.0 else 1.0 if a0 > 1.0 else float(a0),
            -1.0 if a1 < -1.0 else 1.0 if a1 > 1.0 else float(a1))


def command_of(action: Any, robot: RobotInfo, mode: str = "twist") -> Command:
    """The command of ``action`` for ``robot``."""
    a0, a1 = clipped(action)
    if mode == "wheels":
        top = robot.top_wheel_radps
        return Command(left_radps=a0 * top, right_radps=a1 * top, mode="policy")
    return Command(v_mps=a0 * robot.max_speed_mps, omega_radps=a1 * robot.max_yaw_rate_radps,
                   mode="policy")


def to_action(command: Command, robot: RobotInfo, mode: str = "twist") -> np.ndarray:
    """The action that gives ``command`` (its inverse, for a scripted policy), clipped."""
    if mode == "wheels":
        top = robot.top_wheel_radps
        a = (command.left_radps / top, command.right_radps / top)
    else:
        a = (command.v_mps / robot.max_speed_mps, command.omega_radps / robot.max_yaw_rate_radps)
    return np.clip(np.asarray(a, dtype=np.float64), -1.0, 1.0).astype(np.float32)
