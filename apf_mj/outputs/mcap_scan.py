"""The lidar in the MCAP log: its frame in ``/tf`` and each scan as ``foxglove.LaserScan``.

The ``lidar`` frame is the robot's ``lidar`` site, fixed to the base frame (one transform at
the start, which Foxglove holds for the whole run); every scan the run took is one message on
``/scan`` at the time it was taken, its ranges as the sensor reported them (``inf``: no return),
``start_angle`` and ``end_angle`` its first and last beams' angles (Foxglove spreads the ranges
evenly between them, both included): ``0`` and ``2 pi (n - 1) / n`` for a full turn,
``-fov/2`` and ``+fov/2`` for a field of view short of one (``sensors.lidar.fov_deg``).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan

from apf_mj.outputs.mcap_robot import BASE_FRAME
from apf_mj.outputs.record import RunRecord

__all__ = ["LIDAR_FRAME", "SCAN_TOPIC", "lidar_transform", "scan_payloads"]

LIDAR_FRAME = "lidar"
SCAN_TOPIC = "/scan"
_NS = 1_000_000_000


def _site_in_base(record: RunRecord) -> tuple[np.ndarray, np.ndarray]:
    """The lidar site's position and rotation matrix in the base body's frame."""
    model = record.world.model
    h = record.world.handles
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rot = data.xmat[h.base_body].reshape(3, 3)
    pos = rot.T @ (data.site_xpos[h.lidar_site] - data.xpos[h.base_body])
    return pos, rot.T @ data.site_xmat[h.lidar_site].reshape(3, 3)


def lidar_transform(record: RunRecord) -> bytes:
    """One ``FrameTransforms``: the base frame to the lidar's, at time 0."""
    pos, mat = _site_in_base(record)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.ravel())
    message = FrameTransforms()
    tf = message.transforms.add(parent_frame_id=BASE_FRAME, child_frame_id=LIDAR_FRAME)
    tf.translation.x, tf.translation.y, tf.translation.z = (float(v) for v in pos)
    tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z = (float(v) for v in quat)
    return message.SerializeToString()


def scan_payloads(scans: list[Any]) -> list[tuple[int, bytes]]:
    """``(log time ns, serialized LaserScan)`` per scan, in order."""
    out = []
    for scan in scans:
        ns = round(scan.t_s * _NS)
        angles = np.asarray(scan.angles_rad, dtype=float)
        message = LaserScan(frame_id=LIDAR_FRAME)
        message.timestamp.seconds, message.timestamp.nanos = divmod(ns, _NS)
        message.pose.orientation.w = 1.0
        message.start_angle = float(angles[0]) if len(angles) else 0.0
        message.end_angle = float(angles[-1]) if len(angles) else 0.0
        message.ranges.extend(float(r) if math.isfinite(r) else math.inf
                              for r in np.asarray(scan.ranges_m, dtype=float).tolist())
        out.append((ns, message.SerializeToString()))
    return out
