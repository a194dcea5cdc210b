"""Benchmarks of navigation laws over generated worlds (``docs/benchmark.md``): every world of
the chosen families (:mod:`apf_mj.experiments.worlds`) times every controller times every seed,
scored the BARN way, with a leaderboard and stills of the worst failures."""

from __future__ import annotations

from apf_mj.experiments.benchmark.api import benchmark, command_line
from apf_mj.experiments.benchmark.plan import DEFINITION_FILE, MAPS
from apf_mj.experiments.benchmark.report import LEADERBOARD_FILE, LEADERBOARD_PLOT, STILLS_DIR
from apf_mj.experiments.benchmark.score import OUTCOMES, barn_score, leaderboard_rows, outcome

__all__ = ["DEFINITION_FILE", "LEADERBOARD_FILE", "LEADERBOARD_PLOT", "MAPS", "OUTCOMES",
           "STILLS_DIR", "barn_score", "benchmark", "command_line",
           "leaderboard_rows", "outcome"]
