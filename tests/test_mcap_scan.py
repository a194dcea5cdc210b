"""The lidar's scans as ``foxglove.LaserScan``: the first and last beams' bearings, whatever the
field of view, the ranges as reported and the time of each scan."""

from __future__ import annotations

import math

import numpy as np
import pytest
from foxglove_schemas_protobuf.LaserScan_pb2 import LaserScan

from apf_mj.control.interface import Scan
from apf_mj.outputs.mcap_scan import LIDAR_FRAME, scan_payloads
from apf_mj.sim.sensors.lidar import beam_angles


@pytest.mark.parametrize(("beams", "fov", "start", "end"), [
    (271, 270.0, -0.75 * math.pi, 0.75 * math.pi),  # ROS's angle_min, angle_max
    (360, 360.0, 0.0, 2.0 * math.pi * 359 / 360),   # a full turn: no beam twice at +-180
])
def test_start_and_end_angles_are_the_first_and_last_beams(beams, fov, start, end):
    ranges = np.full(beams, 1.5)
    ranges[1] = math.inf
    scans = [Scan(0.4, beam_angles(beams, fov), ranges, 0.12, 3.5)]
    [(ns, payload)] = scan_payloads(scans)
    message = LaserScan.FromString(payload)
    assert ns == 400_000_000 and message.timestamp.nanos == 400_000_000
    assert message.frame_id == LIDAR_FRAME
    assert message.start_angle == pytest.approx(start, abs=1e-12)
    assert message.end_angle == pytest.approx(end, abs=1e-12)
    # Foxglove spreads the ranges evenly from start to end, both included: the beams' spacing
    step = (message.end_angle - message.start_angle) / (len(message.ranges) - 1)
    assert step == pytest.approx(math.radians(fov) / (beams if fov == 360.0 else beams - 1))
    assert len(message.ranges) == beams and message.ranges[0] == 1.5
    assert message.ranges[1] == math.inf
