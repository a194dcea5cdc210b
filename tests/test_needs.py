"""apf_mj.control.needs: the sensors a controller declares it needs."""

from __future__ import annotations

import pytest

from apf_mj.control.controllers import BUILTIN
from apf_mj.control.interface import Controller
from apf_mj.control.needs import declared_sensors
from apf_mj.errors import ControllerSpecError


class LidarLaw(Controller):
    sensors = ("lidar",)


class PerInstance:
    def __init__(self, scan: bool) -> None:
        self.scan = scan

    @property
    def sensors(self):
        return ("lidar",) if self.scan else ()


def test_declarations_are_read_from_classes_instances_and_functions():
    def fn(obs):  # pragma: no cover - never run
        return None

    fn.sensors = ["lidar", "gyro", "lidar"]  # type: ignore[attr-defined]
    assert declared_sensors(LidarLaw) == declared_sensors(LidarLaw()) == ("lidar",)
    assert declared_sensors(fn) == ("lidar", "gyro")
    assert declared_sensors(Controller) == () and declared_sensors(object()) == ()
    assert declared_sensors(PerInstance(True)) == ("lidar",)
    assert declared_sensors(PerInstance) == ()  # a property: known per instance only


def test_the_built_in_laws_need_no_sensor_of_their_own():
    # they read the lidar only with controller.map = "sensed", which needs it for every kind
    assert all(declared_sensors(cls) == () for cls in BUILTIN.values())


@pytest.mark.parametrize("value", ["lidar", ("sonar",), (1,), 3])
def test_a_bad_declaration_is_one_line_naming_the_names(value):
    class Bad:
        sensors = value

    with pytest.raises(ControllerSpecError) as info:
        declared_sensors(Bad, "controller.kind")
    message = str(info.value)
    assert message.startswith("controller.kind: expected sensors as a tuple of 'encoders', "
                              "'gyro', 'lidar' (such as sensors = ('lidar',)), got sensors = ")
    assert info.value.declared == value and "\n" not in message
