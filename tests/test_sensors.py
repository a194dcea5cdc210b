"""Encoders (integer counts, wrap-safe) and the gyro (seeded noise with the configured stats)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apf_mj.sim.sensors import COUNTS_PER_REV, Gyro, count_delta, encoder_counts, wrap_counts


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



@pytest.mark.parametrize("bits", [8, 12, 32, 62])
def test_the_register_is_signed_and_wraps_at_its_width(bits):
    half = 1 << (bits - 1)
    assert wrap_counts(half - 1, bits) == half - 1
    assert wrap_counts(half, bits) == -half
    assert wrap_counts(-half, bits) == -half
    assert wrap_counts(-half - 1, bits) == half - 1
    turns = 3 if bits <= 32 else 1  # the register's arithmetic is 64-bit
    assert wrap_counts(turns * (2 * half) + 5, bits) == 5
    assert wrap_counts(-turns * (2 * half) - 5, bits) == -5


def test_counts_are_the_floor_of_the_angle_plus_the_offset():
    unit = 2 * math.pi / 4096
    assert encoder_counts(-0.5 * unit, 32) == -1  # the last edge passed, below zero too
    assert encoder_counts(0.5 * unit, 32) == 0
    assert encoder_counts(0.5 * unit, 32, offset_counts=100) == 100
    assert encoder_counts(10.5 * unit, 12, offset_counts=2045) == wrap_counts(2055, 12) == -2041


def test_gyro_readings_go_on_across_the_noise_blocks():
    """Many readings (several of the gyro's internal blocks) stay white with the right std."""
    std = 0.005
    gyro = Gyro(std, 0.0, np.random.Generator(np.random.PCG64(11)))
    readings = np.array([gyro.read(-0.2) for _ in range(3 * 4096 + 17)]) + 0.2
    assert len(set(readings.tolist())) == len(readings)  # no block is repeated
    for part in np.array_split(readings, 3):
        assert part.std() == pytest.approx(std, rel=0.05)
        assert abs(part.mean()) < 5 * std / math.sqrt(len(part))
