"""The robot's own sensors: wheel encoders (:mod:`.encoders`) and the yaw gyro (:mod:`.gyro`).

What they report is all a controller learns of the robot's motion; see docs/architecture.md.
"""

from __future__ import annotations

from apf_mj.sim.sensors.encoders import COUNTS_PER_REV, count_delta, encoder_counts, wrap_counts
from apf_mj.sim.sensors.gyro import Gyro

__all__ = ["COUNTS_PER_REV", "wrap_counts", "count_delta", "encoder_counts", "Gyro"]
