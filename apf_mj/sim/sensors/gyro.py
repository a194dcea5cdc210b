# cython: annotation_typing=False
"""Yaw-rate gyroscope: the true rate averaged over the tick, plus a constant bias and seeded
white noise. Compiled by Cython where the extension is built (types in ``gyro.pxd``)."""

from __future__ import annotations

import numpy as np

__all__ = ["Gyro"]

#: Noise readings drawn from the generator at a time.
_BLOCK = 4096


class Gyro:
    """Yaw-rate gyroscope with constant bias and white noise (rad/s), seeded by ``rng``."""

    def __init__(self, noise_std_radps: float, bias_radps: float, rng: np.random.Generator):
        self.noise_std_radps = float(noise_std_radps)
        self.bias_radps = float(bias_radps)
        self._rng = rng
        self._buffer = []
        self._index = 0

    def read(self, true_rate_radps: float) -> float:
        """One reading for the true yaw rate ``true_rate_radps``."""
        if self.noise_std_radps == 0.0:
            return true_rate_radps + self.bias_radps
        if self._index >= len(self._buffer):
            # noise is drawn in blocks: one generator call per few thousand readings
            self._buffer = self._rng.normal(0.0, self.noise_std_radps, _BLOCK).tolist()
            self._index = 0
        noise = self._buffer[self._index]
        self._index += 1
        return true_rate_radps + self.bias_radps + noise
