"""Simulated wheel encoders and gyroscope, read at the control rate.

* **Encoders** report the wheel angle as an integer count, :data:`COUNTS_PER_REV` per revolution
  (the XL430's Present Position), held in a signed register of ``bits`` bits that wraps around
  (32 bits like the servo's register by default; fewer bits make wrap-around frequent, for tests).
  :func:`count_delta` recovers the true change across a wrap, provided a wheel turns less than
  half the register range between two reads.
* **Gyroscope** reports the base's yaw rate (rad/s, counter-clockwise positive) averaged over
  the control tick, as a MEMS gyro behind its decimation filter does (the OpenCR's IMU samples far
  faster than the 50 Hz control loop), plus a constant bias and white Gaussian noise drawn from a
  seeded :class:`numpy.random.Generator`. The mean rate is the true yaw change over the tick
  divided by the tick; sampling MuJoCo's instantaneous ``gyro`` sensor at the control rate
  instead would add an integration error at every fast change of yaw rate that the real robot
  does not have (and MuJoCo's sensors lag the integrated state by one physics step). The model
  keeps its ``gyro`` sensor for viewers and for the initial reading. MuJoCo's own sensor
  ``noise`` attribute is not used: it does not add noise.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["COUNTS_PER_REV", "wrap_counts", "count_delta", "encoder_counts", "Gyro"]

#: Encoder resolution of the XL430 (counts per wheel revolution).
COUNTS_PER_REV: int = 4096
_COUNTS_PER_RAD = COUNTS_PER_REV / (2.0 * math.pi)


def wrap_counts(counts: int, bits: int) -> int:
    """Wrap an unbounded count into a signed register of ``bits`` bits."""
    half = 1 << (bits - 1)
    return ((counts + half) % (1 << bits)) - half


def count_delta(new: int, old: int, bits: int) -> int:
    """Signed change from ``old`` to ``new`` register values, correct across wrap-around."""
    return wrap_counts(new - old, bits)


def encoder_counts(angle_rad: float, bits: int, offset_counts: int = 0) -> int:
    """The register value of an encoder whose wheel has turned ``angle_rad`` since zero.

    The count is the floor of the angle in counts (a real encoder reports the last edge passed),
    plus ``offset_counts`` (the register's value at angle zero), wrapped to ``bits`` bits.
    """
    return wrap_counts(math.floor(angle_rad * _COUNTS_PER_RAD) + offset_counts, bits)


class Gyro:
    """Yaw-rate gyroscope with constant bias and white noise (rad/s)."""

    __slots__ = ("noise_std_radps", "bias_radps", "_rng", "_buffer", "_index")

    _BLOCK = 4096

    def __init__(self, noise_std_radps: float, bias_radps: float, rng: np.random.Generator):
        self.noise_std_radps = float(noise_std_radps)
        self.bias_radps = float(bias_radps)
        self._rng = rng
        self._buffer: list[float] = []
        self._index = 0

    def read(self, true_rate_radps: float) -> float:
        """One reading for the true yaw rate ``true_rate_radps``."""
        if self.noise_std_radps == 0.0:
            return true_rate_radps + self.bias_radps
        if self._index >= len(self._buffer):
            # draw noise in blocks: one generator call per few thousand readings
            self._buffer = self._rng.normal(0.0, self.noise_std_radps, self._BLOCK).tolist()
            self._index = 0
        noise = self._buffer[self._index]
        self._index += 1
        return true_rate_radps + self.bias_radps + noise

    def noise_ahead(self, count: int) -> np.ndarray:
        """The noise the next ``count`` readings would add, in order, drawn as :meth:`read`
        draws it (block by block from the generator); they are used up. Zeros without noise."""
        if self.noise_std_radps == 0.0:
            return np.zeros(count)
        out: list[float] = []
        while len(out) < count:
            if self._index >= len(self._buffer):
                self._buffer = self._rng.normal(0.0, self.noise_std_radps, self._BLOCK).tolist()
                self._index = 0
            take = min(count - len(out), len(self._buffer) - self._index)
            out += self._buffer[self._index:self._index + take]
            self._index += take
        return np.array(out)
