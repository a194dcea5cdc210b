"""The keys the studio offers as widgets, read from a scenario: :func:`studio_keys`.

Each is a :class:`StudioKey`: the dotted scenario key (``controller.k_att``), its type, its
value in the scenario (a controller key left unset as it resolves for the robot), the limits of
its ``key(...)`` declaration, a slider's soft range around the value, its unit (from the name's
suffix) and its description. The controller's parameters come first, then the floor's
friction, the sensors' noise and the start pose.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from apf_mj.control.keys import KeySpec
from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.scenario.schema import Floor, LidarConfig, Pose2, SensorConfig
from apf_mj.experiments.scenario.spec import hints, key_fields, unwrap_optional

__all__ = ["StudioKey", "studio_keys", "unit_of"]

#: Units by the suffix of a key's name, longest first.
_UNITS: tuple[tuple[str, str], ...] = (
    ("_per_s", "1/s"), ("_mps2", "m/s^2"), ("_radps", "rad/s"), ("_mps", "m/s"),
    ("_rpm", "rpm"), ("_deg", "deg"), ("_rad", "rad"), ("_hz", "Hz"), ("_m", "m"), ("_s", "s"),
)

#: The scenario keys offered beside the controller's: (table's dataclass, dotted prefix, names).
_OTHER_KEYS: tuple[tuple[type, str, tuple[str, ...]], ...] = (
    (Floor, "floor", ("friction",)),
    (SensorConfig, "sensors", ("gyro_noise_std_radps", "gyro_bias_radps")),
    (LidarConfig, "sensors.lidar", ("noise_std_m", "dropout_fraction")),
    (Pose2, "start", ("x_m", "y_m", "heading_rad")),
)


def unit_of(name: str) -> str:
    """The unit a key's name ends in (``safe_distance_m`` -> ``m``); ``""`` for none."""
    for suffix, unit in _UNITS:
        if name.endswith(suffix):
            return unit
    return ""


@dataclass(frozen=True)
class StudioKey:
    """One key the studio's widgets change."""

    key: str
    """Dotted scenario key, as an override takes it."""
    kind: str
    """``"float"``, ``"int"``, ``"bool"`` or ``"choice"``."""
    value: Any
    """Its value in the scenario (for a controller key left unset, as it resolves for the
    robot; None where it resolves only during a run)."""
    doc: str
    unit: str = ""
    low: float | None = None
    """The smallest value the key accepts (``ge``, or ``gt`` which is itself refused)."""
    high: float | None = None
    low_open: bool = False
    """True: ``low`` itself is refused (``gt``)."""
    high_open: bool = False
    choices: tuple[str, ...] = ()
    unset: bool = False
    """The scenario leaves it unset (the law resolves it for the robot)."""

    @property
    def label(self) -> str:
        """The widget's label: the key and its unit."""
        return f"{self.key} ({self.unit})" if self.unit else self.key

    def soft_range(self) -> tuple[float, float]:
        """A slider's ends around :attr:`value`: within the key's limits, from about a tenth
        of it (or its lower limit) to about three times it (or its upper limit)."""
        v = 0.0 if self.value is None else float(self.value)
        if v > 0:
            lo, hi = (0.0 if self.low is not None and self.low >= 0 else -3.0 * v), 3.0 * v
        elif v < 0:
            lo, hi = 3.0 * v, -3.0 * v
        else:
            lo, hi = -1.0, 1.0
        if self.low is not None:
            lo = max(lo, self.low)
        if self.high is not None:
            hi = min(hi, self.high)
        if not hi > lo:
            hi = lo + 1.0
        if self.low_open and lo <= self.low:  # the limit itself is refused: start inside
            lo = self.low + (hi - self.low) / 100.0
        if self.high_open and hi >= self.high:
            hi = self.high - (self.high - lo) / 100.0
        return lo, hi

    def step(self) -> float:
        """A slider's step: about a two-hundredth of its soft range, rounded to 1, 2 or 5
        times a power of ten (1 for an integer key)."""
        if self.kind == "int":
            return 1.0
        lo, hi = self.soft_range()
        raw = (hi - lo) / 200.0
        power = 10.0 ** math.floor(math.log10(raw))
        for m in (1.0, 2.0, 5.0, 10.0):
            if m * power >= raw:
                return m * power
        return 10.0 * power


def _kind(hint: Any, spec: KeySpec) -> str | None:
    hint, _ = unwrap_optional(hint)
    if hint is bool:
        return "bool"
    if hint is int:
        return "int"
    if hint is float:
        return "float"
    if hint is str and spec.choices:
        return "choice"
    return None


def _studio_key(key: str, f: dataclasses.Field[Any], spec: KeySpec, hint: Any, value: Any,
                unset: bool) -> StudioKey | None:
    kind = _kind(hint, spec)
    if kind is None:
        return None
    low = spec.ge if spec.ge is not None else spec.gt
    high = spec.le if spec.le is not None else spec.lt
    return StudioKey(
        key=key, kind=kind, value=value, doc=spec.doc or f"Parameter {f.name}.",
        unit=unit_of(f.name) if kind in ("float", "int") else "",
        low=None if low is None else float(low), high=None if high is None else float(high),
        low_open=spec.ge is None and spec.gt is not None,
        high_open=spec.le is None and spec.lt is not None,
        choices=tuple(spec.choices), unset=unset,
    )


def _controller_keys(scenario: Scenario, robot: Any) -> list[StudioKey]:
    params = scenario.controller.params
    if params is None or not dataclasses.is_dataclass(params):
        from apf_mj.experiments.scenario.controller import controller_params

        try:
            params = controller_params(scenario.controller)
        except Exception:  # a kind whose parameters cannot be made alone: no widgets
            return []
    if not dataclasses.is_dataclass(params):
        return []
    resolved = params
    if robot is not None and callable(getattr(params, "for_robot", None)):
        try:
            resolved = params.for_robot(robot)
        except Exception:  # a law of one's own whose rule fails: the keys as written
            resolved = params
    out = []
    types_of = hints(type(params))
    for f, spec in key_fields(type(params)):
        value = getattr(params, f.name)
        unset = value is None
        if unset:
            value = getattr(resolved, f.name, None)
        made = _studio_key(f"controller.{f.name}", f, spec, types_of[f.name], value, unset)
        if made is not None:
            out.append(made)
    return out


def studio_keys(scenario: Scenario, robot: Any = None) -> list[StudioKey]:
    """The keys of ``scenario`` the studio tunes: its controller's parameters, then
    ``floor.friction``, the gyro's noise and bias, the lidar's noise and dropout (where the
    scenario has a lidar) and the start pose. ``robot`` (a
    :class:`~apf_mj.control.interface.RobotInfo`) resolves a controller key left unset."""
    out = _controller_keys(scenario, robot)
    tables = {"floor": scenario.floor, "sensors": scenario.sensors,
              "sensors.lidar": scenario.sensors.lidar, "start": scenario.start}
    for cls, prefix, names in _OTHER_KEYS:
        if prefix == "sensors.lidar" and not scenario.sensors.lidar.enabled:
            continue
        types_of = hints(cls)
        fields = {f.name: (f, spec) for f, spec in key_fields(cls)}
        for name in names:
            f, spec = fields[name]
            value = getattr(tables[prefix], name)
            made = _studio_key(f"{prefix}.{name}", f, spec, types_of[name], value, False)
            if made is not None:
                out.append(made)
    return out
