"""Wheel encoders: integer counts in a signed register that wraps (XL430: 4096 per revolution).

Compiled by Cython where the extension is built.
"""

from __future__ import annotations

import math

import cython
from cython.cimports.libc.math import floor

__all__ = ["COUNTS_PER_REV", "wrap_counts", "count_delta", "encoder_counts"]

#: Encoder resolution of the XL430 (counts per wheel revolution).
COUNTS_PER_REV: int = 4096
_COUNTS_PER_RAD: float = COUNTS_PER_REV / (2.0 * math.pi)


@cython.ccall
def wrap_counts(counts: cython.longlong, bits: cython.int) -> cython.longlong:
    """Wrap an unbounded count into a signed register of ``bits`` bits (8 to 62)."""
    half: cython.longlong = cython.cast(cython.longlong, 1) << (bits - 1)
    full: cython.longlong = half << 1
    r: cython.longlong = (counts + half) % full
    if r < 0:  # C's remainder keeps the dividend's sign; the register's does not
        r += full
    return r - half


@cython.ccall
def count_delta(new: cython.longlong, old: cython.longlong, bits: cython.int) -> cython.longlong:
    """Signed change from ``old`` to ``new`` register values, correct across wrap-around."""
    return wrap_counts(new - old, bits)


@cython.ccall
def encoder_counts(angle_rad: cython.double, bits: cython.int,
                   offset_counts: cython.longlong = 0) -> cython.longlong:
    """The register value of an encoder whose wheel has turned ``angle_rad`` since zero: the
    floor of the angle in counts (the last edge passed) plus the register's value at zero."""
    return wrap_counts(cython.cast(cython.longlong, floor(angle_rad * _COUNTS_PER_RAD))
                       + offset_counts, bits)
