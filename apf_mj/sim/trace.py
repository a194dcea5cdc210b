"""The trace of a run: one row per control tick, the events, and what a replay needs."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["TRACE_COLUMNS", "MODE_CODES", "COLUMN", "Trace"]

TRACE_COLUMNS: tuple[str, ...] = (
    "t_s",
    "x_m", "y_m", "heading_rad",
    "est_x_m", "est_y_m", "est_heading_rad",
    "v_cmd_mps", "omega_cmd_radps",
    "left_cmd_rpm", "right_cmd_rpm",
    "left_rpm", "right_rpm",
    "left_counts", "right_counts",
    "gyro_radps",
    "force_x", "force_y",
    "goal_distance_m", "clearance_m",
    "mode",
)
"""Columns of :attr:`Trace.data`: true pose, estimate, commands (v, omega and per-wheel rpm as
sent to the servo), measured wheel speed (Present Velocity, rpm), encoder registers, gyro
reading, the controller's field (``force_xy``), true goal distance and clearance, and the
controller's mode as a code (:attr:`Trace.modes` names it)."""

#: Codes of the built-in modes in the ``mode`` column; a controller's own modes get the next
#: codes in the order they first appear in a run.
MODE_CODES: dict[str, int] = {"open_loop": 0, "drive": 1, "escape": 2, "arrived": 3}

#: Column index by name.
COLUMN: dict[str, int] = {name: i for i, name in enumerate(TRACE_COLUMNS)}


@dataclass
class Trace:
    """One row per control tick (columns :data:`TRACE_COLUMNS`) and the events seen.

    ``qpos`` (one row of ``MjData.qpos`` per tick) and ``mocap_pos`` (``MjData.mocap_pos`` per
    tick, shape (ticks, nmocap, 3)) let a renderer replay the run exactly. ``modes`` names the
    mode codes: ``modes[code]``.
    """

    data: np.ndarray
    events: list[tuple[float, str]] = field(default_factory=list)
    qpos: np.ndarray | None = None
    mocap_pos: np.ndarray | None = None
    modes: tuple[str, ...] = tuple(MODE_CODES)
    scans: list = field(default_factory=list)
    """The lidar's scans (:class:`~apf_mj.control.interface.Scan`), in order; empty without one."""

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[:, COLUMN[column]]

    def __len__(self) -> int:
        return int(self.data.shape[0])

    def mode_names(self) -> list[str]:
        """The mode of every row, by name."""
        return [self.modes[int(c)] for c in self.data[:, COLUMN["mode"]]]
