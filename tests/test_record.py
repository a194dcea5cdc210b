"""apf_mj.control.record: a controller given as an object written down as the table that ran."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from apf_mj.control.record import controller_params_record, controller_path, controller_table


@dataclass(frozen=True)
class Inner:
    radius_m: float = 0.1


@dataclass(frozen=True)
class Gains:
    k: float = 1.5
    limits: tuple[float, ...] = (1.0, 2.0)
    offset_m: float | None = None
    inner: Inner = field(default_factory=Inner)


class WithParams:
    def __init__(self, params: Gains) -> None:
        self.params = params

    def step(self, obs):  # pragma: no cover - never run
        return None


@dataclass
class ItselfADataclass:
    gain: float = 2.0
    weights: np.ndarray = field(default_factory=lambda: np.array([1.0, 2.5]))
    count: np.int64 = np.int64(3)
    opaque: object = field(default_factory=lambda: Opaque())

    def step(self, obs):  # pragma: no cover - never run
        return None


class Opaque:
    def __repr__(self) -> str:
        return "<opaque>"


class Bare:
    def step(self, obs):  # pragma: no cover - never run
        return None


class RaisingParams:
    @property
    def params(self):
        raise RuntimeError("no")

    def step(self, obs):  # pragma: no cover - never run
        return None


def law(obs):  # pragma: no cover - never run
    return None


def test_the_path_is_the_class_or_the_function():
    assert controller_path(WithParams(Gains())) == f"{__name__}:WithParams"
    assert controller_path(WithParams) == f"{__name__}:WithParams"
    assert controller_path(law) == f"{__name__}:law"


def test_a_params_dataclass_is_written_as_a_scenario_writes_it():
    table = controller_table(WithParams(Gains(k=3.0)), "sensed")
    assert table == {"kind": f"{__name__}:WithParams", "map": "sensed", "k": 3.0,
                     "limits": [1.0, 2.0], "inner": {"radius_m": 0.1}}  # None left out


def test_a_dataclass_controller_records_its_own_fields_honestly():
    record = controller_params_record(ItselfADataclass())
    assert record == {"gain": 2.0, "weights": [1.0, 2.5], "count": 3, "opaque": "<opaque>"}
    assert type(record["count"]) is int


@pytest.mark.parametrize("controller", [Bare(), RaisingParams(), law, WithParams(Gains)])
def test_nothing_is_guessed_where_nothing_is_exposed(controller):
    assert controller_params_record(controller) == {}
    assert set(controller_table(controller, "known")) == {"kind", "map"}


def test_a_mapping_of_params_and_the_tables_own_keys():
    obj = WithParams({"k": 2, "kind": "x", "map": "y"})  # type: ignore[arg-type]
    assert controller_table(obj, "known") == {"kind": f"{__name__}:WithParams", "map": "known",
                                              "k": 2}
