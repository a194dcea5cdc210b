# cython: boundscheck=False, wraparound=False, annotation_typing=False
"""The trace recorder: one row of named columns per control tick, plus what a replay needs.

:class:`TraceRecorder` holds the rows of :data:`~apf_mj.sim.trace.TRACE_COLUMNS` (each written
through its column's name), ``MjData.qpos`` and ``MjData.mocap_pos`` per tick, and the events;
the arrays double when full. :meth:`TraceRecorder.trace` is the :class:`~apf_mj.sim.trace.Trace`
of the rows so far. Compiled by Cython where the extension is built (types in ``recorder.pxd``).
"""

from __future__ import annotations

import numpy as np

from apf_mj.sim.trace import COLUMN, TRACE_COLUMNS, Trace

__all__ = ["TraceRecorder"]

#: Rows allocated at first (at most the run's ticks); the arrays double when full.
FIRST_ROWS = 4096


class TraceRecorder:
    """Rows of a run's trace, written a tick at a time (see the module)."""

    def __init__(self, ticks: int, nq: int, nmocap: int) -> None:
        cap = max(1, min(ticks, FIRST_ROWS))
        self.table = np.zeros((cap, len(TRACE_COLUMNS)))
        self.qpos_table = np.zeros((cap, nq))
        self.mocap_table = np.zeros((cap, nmocap, 3))
        self.rows = self.table
        self.qrows = self.qpos_table
        self.mrows = self.mocap_table
        self.nq = nq
        self.nmocap = nmocap
        self.count = 0
        self.events = []
        self.scans = []
        self.row = 0
        c = COLUMN
        self.t_s, self.x_m, self.y_m, self.heading_rad = (
            c["t_s"], c["x_m"], c["y_m"], c["heading_rad"])
        self.est_x_m, self.est_y_m, self.est_heading_rad = (
            c["est_x_m"], c["est_y_m"], c["est_heading_rad"])
        self.v_cmd_mps, self.omega_cmd_radps = c["v_cmd_mps"], c["omega_cmd_radps"]
        self.left_cmd_rpm, self.right_cmd_rpm = c["left_cmd_rpm"], c["right_cmd_rpm"]
        self.left_rpm, self.right_rpm = c["left_rpm"], c["right_rpm"]
        self.left_counts, self.right_counts = c["left_counts"], c["right_counts"]
        self.gyro_radps = c["gyro_radps"]
        self.force_x, self.force_y = c["force_x"], c["force_y"]
        self.goal_distance_m, self.clearance_m = c["goal_distance_m"], c["clearance_m"]
        self.mode = c["mode"]

    def begin(self, row: int) -> None:
        """Start row ``row`` (the next one), growing the arrays when they are full."""
        if row >= self.rows.shape[0]:
            self.table = np.concatenate([self.table, np.zeros_like(self.table)])
            self.qpos_table = np.concatenate([self.qpos_table, np.zeros_like(self.qpos_table)])
            self.mocap_table = np.concatenate([self.mocap_table,
                                               np.zeros_like(self.mocap_table)])
            self.rows = self.table
            self.qrows = self.qpos_table
            self.mrows = self.mocap_table
        self.row = row

    def put(self, column: int, value: float) -> None:
        """Write ``value`` in the current row's ``column`` (an index held by name here)."""
        self.rows[self.row, column] = value

    def state(self, qpos: object, mocap_pos: object) -> None:
        """Write the current row's ``qpos`` and ``mocap_pos`` and close the row."""
        row = self.row
        for i in range(self.nq):
            self.qrows[row, i] = qpos[i]
        for i in range(self.nmocap):
            self.mrows[row, i, 0] = mocap_pos[i, 0]
            self.mrows[row, i, 1] = mocap_pos[i, 1]
            self.mrows[row, i, 2] = mocap_pos[i, 2]
        self.count = row + 1

    def event(self, t_s: float, text: str) -> None:
        """Log an event."""
        self.events.append((t_s, text))

    def trace(self, mode_names: tuple[str, ...]) -> Trace:
        """The trace of the rows written so far (copies: later rows do not change it)."""
        n = self.count
        return Trace(self.table[:n].copy(), list(self.events), self.qpos_table[:n].copy(),
                     self.mocap_table[:n].copy(), mode_names, list(self.scans))
