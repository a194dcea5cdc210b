"""Open-loop drive tests: fixed wheel speeds from the origin, to calibrate or to study drift.

``apf-mj drive --rpm LEFT RIGHT --duration-s T`` runs :func:`drive` and writes its summary.

**Slip ratio.** ``slip_ratio = (s_enc - s_true) / s_enc``, where ``s_enc`` is the path length of
the base centre as the encoders claim it (the sum over ticks of ``|dd_l + dd_r| / 2``) and
``s_true`` is the true path length of the base centre. It is 0 for pure rolling, positive when
the wheels spin faster than the robot moves (traction slip), and ``None`` when the encoders
claim less than 1 mm of travel (a spin in place).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from apf_mj.control.interface import Command, Observation
from apf_mj.sim.actuators import RPM_TO_RADPS
from apf_mj.sim.config import LoopConfig
from apf_mj.sim.driver import LoopResult, run_loop
from apf_mj.sim.robots import RobotModel
from apf_mj.sim.scene import World, build_world
from apf_mj.sim.sensors.encoders import COUNTS_PER_REV, count_delta

__all__ = ["DriveResult", "ConstantWheels", "drive", "encoder_path_length_m"]


@dataclass(frozen=True)
class ConstantWheels:
    """Open loop: the same wheel speeds (rad/s) every tick (mode ``"open_loop"``)."""

    left_radps: float
    right_radps: float

    def step(self, obs: Observation) -> Command:
        """The fixed command."""
        return Command(left_radps=self.left_radps, right_radps=self.right_radps,
                       mode="open_loop")


@dataclass
class DriveResult:
    """The loop result and the drive summary (JSON-ready dict)."""

    loop: LoopResult
    summary: dict
    world: World


def encoder_path_length_m(left_counts: np.ndarray, right_counts: np.ndarray, bits: int,
                          wheel_radius_m: float) -> float:
    """Base-centre path length implied by encoder registers sampled each tick (wrap-safe)."""
    left = [int(c) for c in left_counts]
    right = [int(c) for c in right_counts]
    travel = sum(abs(0.5 * (count_delta(left[i], left[i - 1], bits)
                            + count_delta(right[i], right[i - 1], bits)))
                 for i in range(1, len(left)))
    return travel * 2.0 * math.pi * wheel_radius_m / COUNTS_PER_REV


def drive(
    robot: str | os.PathLike[str] | RobotModel,
    left_rpm: float,
    right_rpm: float,
    duration_s: float,
    friction: float = 1.0,
    seed: int = 0,
    heading_source: str = "gyro",
    physics_dt_s: float = 0.005,
    ctrl_dt_s: float = 0.02,
    gyro_noise_std_radps: float = 0.002,
    gyro_bias_radps: float = 0.0,
    encoder_bits: int = 32,
) -> DriveResult:
    """Drive ``robot`` (a name, an MJCF robot file or a resolved model: as
    :func:`~apf_mj.sim.scene.build_world` takes it) from the origin (heading 0) at fixed wheel
    speeds for ``duration_s``; the summary's ``robot`` is its name (a file's absolute path)."""
    world = build_world(robot)
    h = world.handles
    policy = ConstantWheels(left_rpm * RPM_TO_RADPS, right_rpm * RPM_TO_RADPS)
    config = LoopConfig(
        duration_s=duration_s, physics_dt_s=physics_dt_s, ctrl_dt_s=ctrl_dt_s,
        friction=friction, seed=seed, heading_source=heading_source,
        gyro_noise_std_radps=gyro_noise_std_radps, gyro_bias_radps=gyro_bias_radps,
        encoder_bits=encoder_bits,
    )
    loop = run_loop(world, config, policy)
    m = loop.measures
    tr = loop.trace
    s_enc = encoder_path_length_m(tr["left_counts"], tr["right_counts"], encoder_bits,
                                  h.wheel_radius_m)
    slip = (s_enc - m["path_length_m"]) / s_enc if s_enc >= 1e-3 else None
    cmd_l, cmd_r = h.servo.command(policy.left_radps), h.servo.command(policy.right_radps)
    summary = {
        "robot": world.robot,
        "command_rpm": [left_rpm, right_rpm],
        "command_units": [cmd_l.units, cmd_r.units],
        "commanded_rpm": [cmd_l.rpm, cmd_r.rpm],
        "duration_s": duration_s,
        "floor_friction": friction,
        "seed": seed,
        "heading_source": heading_source,
        "true_pose": m["true_pose"],
        "odometry_pose": m["odometry_pose"],
        "odometry_error_m": m["odometry_error_m"],
        "heading_error_rad": m["heading_error_rad"],
        "path_length_m": m["path_length_m"],
        "encoder_path_length_m": s_enc,
        "slip_ratio": slip,
        "max_wheel_rpm": m["max_wheel_rpm"],
        "sim_time_s": m["sim_time_s"],
        "wall_time_s": m["wall_time_s"],
        "real_time_factor": m["real_time_factor"],
        "mujoco_warnings": m["mujoco_warnings"],
        "failure": m["failure"],
        "physics_dt_s": physics_dt_s,
        "ctrl_dt_s": ctrl_dt_s,
    }
    return DriveResult(loop, summary, world)
