"""The sensors a controller declares it needs: ``sensors = ("lidar",)`` on its class.

A controller that reads ``obs.scan`` declares ``sensors = ("lidar",)`` (a class attribute, as
:class:`apf_mj.Controller` has it, default ``()``); a scenario without that sensor is then
refused before it runs, with the key to set (``sensors.lidar.enabled = true``), instead of
handing the controller ``obs.scan = None`` all run long. The encoders and the gyro are always
fitted; only the lidar can be missing.
"""

from __future__ import annotations

from typing import Any

from apf_mj.errors import ControllerSpecError

__all__ = ["EXPECTED", "SENSOR_NAMES", "declared_sensors"]

#: The names a controller's ``sensors`` may hold.
SENSOR_NAMES: tuple[str, ...] = ("encoders", "gyro", "lidar")
#: What a declaration must be, as messages say it.
EXPECTED = ("sensors as a tuple of " + ", ".join(map(repr, SENSOR_NAMES))
            + " (such as sensors = ('lidar',))")


def declared_sensors(controller: Any, where: str = "controller") -> tuple[str, ...]:
    """The sensors ``controller`` (a class, an instance or a plain function) declares it needs:
    its ``sensors`` attribute, ``()`` without one. A declaration that is not a tuple or list of
    :data:`SENSOR_NAMES` is a :class:`ControllerSpecError` naming ``where`` (the value it got
    as its ``declared``)."""
    try:
        value = getattr(controller, "sensors", ())
    except Exception as err:  # a user's property that raises
        raise ControllerSpecError(
            f"{where}: reading its sensors raised {type(err).__name__}: {err}") from None
    if value is None or isinstance(value, property):  # a class's property: known per instance
        return ()
    names = tuple(value) if isinstance(value, (tuple, list)) else None
    if names is None or not all(isinstance(n, str) and n in SENSOR_NAMES for n in names):
        error = ControllerSpecError(f"{where}: expected {EXPECTED}, got sensors = {value!r}")
        error.declared = value  # type: ignore[attr-defined]
        raise error
    return tuple(dict.fromkeys(names))
