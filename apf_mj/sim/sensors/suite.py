# cython: annotation_typing=False
"""The robot's sensors read together once a control tick: what a controller learns of its motion.

:class:`Sensors` holds the two wheel encoders (raw registers that wrap), the yaw gyro (its
mean rate over the tick, with bias and white noise) and, where the scenario has one, the lidar
(a scan every ``period_ticks``). Each sensor has its rate (``every_ticks``), its noise and an
optional delay in ticks (``delay_ticks``: the reading a controller gets is that many ticks old,
0 by default), in the manner of dm_control's observables. The gyro and the lidar draw from
streams of their own (``PCG64(seed)`` and ``PCG64([seed, 1])``), so adding a lidar leaves the
gyro's noise unchanged. Compiled by Cython where the extension is built (``suite.pxd``).
"""

from __future__ import annotations

from collections import deque

from numpy.random import PCG64, Generator

from apf_mj.sim import kinematics
from apf_mj.sim.sensors import encoders
from apf_mj.sim.sensors.gyro import Gyro
from apf_mj.sim.sensors.lidar import Lidar

__all__ = ["Sensors"]


class Sensors:
    """The encoders, the gyro and the optional lidar of one run (see the module)."""

    def __init__(self, model, handles, config, ctrl_dt_s, delay_ticks=0):
        self.gyro = Gyro(config.gyro_noise_std_radps, config.gyro_bias_radps,
                         Generator(PCG64(config.seed)))
        self.bits = config.encoder_bits
        self.counts_per_rev = handles.motor.counts_per_rev
        self.offset_left, self.offset_right = config.encoder_offset_counts
        self.left_qpos = handles.left_qpos
        self.right_qpos = handles.right_qpos
        self.gyro_adr = handles.gyro_adr
        self.ctrl_dt_s = ctrl_dt_s
        self.lidar = None if config.lidar is None else Lidar(
            model, handles.lidar_site, handles.base_body, handles.lidar_mount, config.lidar,
            ctrl_dt_s, Generator(PCG64([int(config.seed), 1])))
        self.delay_ticks = int(delay_ticks)
        if self.delay_ticks < 0:
            raise ValueError(f"delay_ticks: expected a count >= 0, got {delay_ticks!r}")
        self._late = deque()
        self.left_counts = self.right_counts = 0
        self.gyro_radps = 0.0
        self.scan = None
        self.yaw_prev = 0.0
        self.qpos = None

    def start(self, data, yaw):
        """First reading, at rest: the encoders' registers and the gyro's error alone."""
        self.qpos = data.qpos
        if self.lidar is not None:
            self.lidar.attach(data)
        self.gyro_radps = self.gyro.read(float(data.sensordata[self.gyro_adr + 2]))
        self._encoders(data)
        self.yaw_prev = yaw
        self.scan = None
        self._late.clear()
        if self.delay_ticks:
            self._delay()

    def read(self, data, row, yaw, t_s, truth):
        """Tick ``row``'s readings at true yaw ``yaw``; ``truth`` (the obstacles as they are)
        lets the lidar cast only the beams that can hit."""
        self._encoders(data)
        rate = kinematics.wrap_angle(yaw - self.yaw_prev) / self.ctrl_dt_s
        self.gyro_radps = self.gyro.read(rate)
        self.yaw_prev = yaw
        if self.delay_ticks:
            self._delay()

    def take_scan(self, data, row, t_s, truth):
        """The lidar's scan when one is due at tick ``row`` (kept in :attr:`scan`), else None."""
        if self.lidar is not None and self.lidar.due(row):
            self.scan = self.lidar.scan(data, t_s, truth)
            return self.scan
        return None

    def _encoders(self, data):
        self.left_counts = encoders.encoder_counts(self.qpos[self.left_qpos], self.bits,
                                                   self.offset_left, self.counts_per_rev)
        self.right_counts = encoders.encoder_counts(self.qpos[self.right_qpos], self.bits,
                                                    self.offset_right, self.counts_per_rev)

    def _delay(self):
        """Hand on the reading of ``delay_ticks`` ago (the oldest there is at first)."""
        self._late.append((self.left_counts, self.right_counts, self.gyro_radps))
        if len(self._late) > self.delay_ticks:
            late = self._late.popleft()
        else:
            late = self._late[0]
        self.left_counts, self.right_counts, self.gyro_radps = late
