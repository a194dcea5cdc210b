"""Encoders (integer counts, wrap-safe) and the gyro (seeded noise with the configured stats)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apf_mj.sensors import COUNTS_PER_REV, Gyro, count_delta, encoder_counts, wrap_counts


def test_counts_are_integers_4096_per_revolution():
    assert COUNTS_PER_REV == 4096
    for angle in (0.0, 0.5, math.pi, 2 * math.pi, -1.0, 100.0):
        c = encoder_counts(angle, 32)
        assert isinstance(c, int)
        assert c == math.floor(angle * 4096 / (2 * math.pi))
    assert encoder_counts(2 * math.pi, 32) - encoder_counts(0.0, 32) == 4096


@pytest.mark.parametrize("bits", [12, 16, 32])
def test_counts_wrap_and_deltas_survive_wrap_around(bits):
    half = 1 << (bits - 1)
    # register near its top: the next counts wrap to the bottom
    start = half - 10
    for step in (1, 5, 50, 700):
        old = wrap_counts(start, bits)
        new = wrap_counts(start + step, bits)
        assert -half <= new < half
        assert count_delta(new, old, bits) == step
        assert count_delta(old, new, bits) == -step


def test_a_wheel_turning_across_the_wrap_point_is_measured_exactly():
    bits = 12  # one revolution of register: wraps every turn
    angles = np.linspace(0.0, 10 * 2 * math.pi, 4001)  # 10 turns, small steps
    regs = [encoder_counts(a, bits, offset_counts=2040) for a in angles]
    assert min(regs) >= -2048 and max(regs) < 2048
    total = sum(count_delta(b, a, bits) for a, b in zip(regs, regs[1:], strict=False))
    assert total == math.floor(angles[-1] * 4096 / (2 * math.pi))


def test_gyro_noise_statistics_match_the_configuration():
    std, bias = 0.01, 0.003
    gyro = Gyro(std, bias, np.random.Generator(np.random.PCG64(7)))
    readings = np.array([gyro.read(0.5) for _ in range(40_000)])
    error = readings - 0.5
    n = len(error)
    assert abs(error.mean() - bias) < 4 * std / math.sqrt(n)
    assert error.std() == pytest.approx(std, rel=0.03)
    # white: no correlation between successive readings
    lag1 = np.corrcoef(error[:-1], error[1:])[0, 1]
    assert abs(lag1) < 4 / math.sqrt(n)


def test_gyro_without_noise_reports_truth_plus_bias_and_is_seed_deterministic():
    assert Gyro(0.0, 0.01, np.random.default_rng(0)).read(1.0) == pytest.approx(1.01)
    a = Gyro(0.02, 0.0, np.random.Generator(np.random.PCG64(3)))
    b = Gyro(0.02, 0.0, np.random.Generator(np.random.PCG64(3)))
    c = Gyro(0.02, 0.0, np.random.Generator(np.random.PCG64(4)))
    ra = [a.read(0.0) for _ in range(5000)]
    assert ra == [b.read(0.0) for _ in range(5000)]
    assert ra != [c.read(0.0) for _ in range(5000)]


def test_noise_ahead_is_the_noise_reads_would_add() -> None:
    """Gyro.noise_ahead draws as read does, across block boundaries and after reads."""
    import numpy as np

    from apf_mj.sensors import Gyro

    n = Gyro._BLOCK + 10
    reading = Gyro(0.01, 0.0, np.random.default_rng(4))
    ahead = Gyro(0.01, 0.0, np.random.default_rng(4))
    first = [reading.read(0.0) for _ in range(3)]
    assert [ahead.read(0.0) for _ in range(3)] == first
    expected = [reading.read(0.0) for _ in range(n)]
    np.testing.assert_array_equal(ahead.noise_ahead(n), expected)
    assert reading.read(0.0) == ahead.read(0.0)  # both go on alike
    np.testing.assert_array_equal(Gyro(0.0, 0.1, np.random.default_rng(0)).noise_ahead(5), 0.0)
