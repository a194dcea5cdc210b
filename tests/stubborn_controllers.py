"""Controllers that hang or crawl, for tests/test_watchdog.py (``--controller`` file specs and
objects): each drives ahead slowly and misbehaves as its name says."""

from __future__ import annotations

import re
import time

from apf_mj import Command

_AHEAD = Command(v_mps=0.05, omega_radps=0.0)


class LoopsForever:
    """A pure-Python endless loop at tick 3, on every seed (or only ``seed 0`` with
    ``only_seed_0 = True``)."""

    only_seed_0 = False

    def reset(self, task):
        self.n = 0
        self.hang = task.seed == 0 or not self.only_seed_0

    def step(self, obs):
        self.n += 1
        if self.hang and self.n == 3:
            while True:
                pass
        return _AHEAD


class LoopsForeverOnSeed0(LoopsForever):
    only_seed_0 = True


class Crawls:
    """Sleeps 0.5 s every tick."""

    def step(self, obs):
        time.sleep(0.5)
        return _AHEAD


class SleepsForever:
    """A blocking call that never returns (interrupted through the signal)."""

    def step(self, obs):
        time.sleep(1e6)
        return _AHEAD


class HoldsTheGil:
    """Native code that never lets go of the GIL at tick 2 on seed 0: a regular expression
    with catastrophic backtracking."""

    def reset(self, task):
        self.n = 0
        self.seed = task.seed

    def step(self, obs):
        self.n += 1
        if self.seed == 0 and self.n == 2:
            re.match(r"(a+)+$", "a" * 64 + "b")
        return _AHEAD


def crawl_function(obs):
    time.sleep(0.5)
    return _AHEAD


def _deep_fault(n):
    if n == 0:
        raise ValueError("a fault three calls down")
    return _deep_fault(n - 1)


class RaisesDeep:
    """Raises from a helper a few calls down at tick 1."""

    def reset(self, task):
        self.n = 0

    def step(self, obs):
        self.n += 1
        if self.n == 2:
            _deep_fault(4)
        return _AHEAD
