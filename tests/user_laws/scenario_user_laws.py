"""Controllers of a user's module, named by import path in tests/test_scenario_controllers.py
(``scenario_user_laws:GainLaw``; the test puts this folder on ``sys.path``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class GainParams:
    """Plain fields, no :func:`apf_mj.control.keys.key`."""

    gain: float = 2.0
    count: int = 3
    enabled: bool = True
    mode: str = "fast"
    limits: tuple[float, ...] = (1.0, 2.5)
    offset_m: float | None = None


class GainLaw:
    """A user's law with plain parameters."""

    Params = GainParams

    def __init__(self, params: GainParams | None = None) -> None:
        self.params = GainParams() if params is None else params


@dataclass(frozen=True)
class NeedsGainParams:
    gain_per_s: float  # no default: a required key
    mode: str = "slow"


class NeedsGainLaw:
    """A user's law with a required parameter."""

    Params = NeedsGainParams

    def __init__(self, params: NeedsGainParams) -> None:
        self.params = params


class BareLaw:
    """A user's law without parameters."""

    def __init__(self) -> None:
        self.params: Any = None



@dataclass(frozen=True)
class InstalledParams:
    """Keys that the built-ins have too, one of them required (tests/helpers.py's extra kind)."""

    k_att: float  # apf_force's key, required here
    gain: float = 2.0
    eta: float = 7.0
    stop_fraction: float = 0.9


class InstalledLaw:
    """A law an installed package adds through the entry point ``apf_mj.controllers``."""

    Params = InstalledParams

    def __init__(self, params: InstalledParams) -> None:
        self.params = params
