"""An environment's frame: the simulation now, drawn through the EGL renderer of
:mod:`apf_mj.outputs.video` (its overview camera, trails and the lidar's scan), as
``render_mode="rgb_array"`` gives it.
"""

from __future__ import annotations

import numpy as np

from apf_mj.outputs.record import RunRecord
from apf_mj.outputs.video import FrameRenderer
from apf_mj.sim.trace import COLUMN, TRACE_COLUMNS, Trace

__all__ = ["render_frame"]


def _trace_now(sim) -> Trace:
    """The trace so far, or (before the first step) one row of the start."""
    trace = sim.trace
    if len(trace):
        return trace
    row = np.zeros((1, len(TRACE_COLUMNS)))
    pose = sim.truth
    for name, value in (("x_m", pose.x_m), ("y_m", pose.y_m), ("heading_rad", pose.heading_rad),
                        ("est_x_m", pose.x_m), ("est_y_m", pose.y_m),
                        ("est_heading_rad", pose.heading_rad)):
        row[0, COLUMN[name]] = value
    return Trace(row, [], sim.data.qpos.copy()[None, :], sim.data.mocap_pos.copy()[None, :],
                 trace.modes, list(trace.scans))


def render_frame(sim, width: int, height: int) -> np.ndarray:
    """The frame of ``sim`` (a :class:`~apf_mj.sim.simulation.Simulation` with a scenario)
    now: ``(height, width, 3)`` uint8, the path so far as a trail. Each call opens and closes
    its own renderer (tens of milliseconds)."""
    s = sim.scenario
    record = RunRecord(name=s.name, world=sim.world, trace=_trace_now(sim), summary={},
                       goal_xy=(s.goal.x_m, s.goal.y_m), goal_tolerance_m=s.goal.tolerance_m,
                       influence_radius_m=np.zeros(0))
    with FrameRenderer(record, width=width, height=height, text=False) as renderer:
        return renderer.render(len(record.trace) - 1).copy()
