"""The controller's gains as Foxglove parameters (``apf_mj.tools.foxglove_params``), without a
server: which keys, their values, and a set validated as ``--set`` is."""

from __future__ import annotations

import pytest

from apf_mj.control.controllers.apf_force import ApfForceController
from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario import load_scenario
from apf_mj.sim.scene import WorldCache
from apf_mj.sim.simulation import robot_info
from apf_mj.tools.foxglove_params import LiveGains, numeric_keys


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("paper_b_env4")


@pytest.fixture(scope="module")
def robot(scenario):
    world = WorldCache().get(scenario.robot_model, scenario.obstacles,
                             (scenario.goal.x_m, scenario.goal.y_m), scenario.goal.tolerance_m)
    return robot_info(world)


def test_the_numeric_keys_of_the_controller_by_their_scenario_key(scenario) -> None:
    keys = numeric_keys(scenario)
    assert list(keys)[:3] == ["controller.k_att", "controller.k_rep", "controller.safe_distance_m"]
    assert set(keys.values()) == {float}
    dwa = numeric_keys(scenario.replace(["controller.kind=dwa"]))
    assert dwa["controller.v_samples"] is int  # an integer key stays one
    assert "controller.map" not in keys  # not a number


def test_values_and_an_unset_key_resolved_for_the_robot(scenario, robot) -> None:
    gains = LiveGains(scenario, robot)
    values = dict(gains.values())
    assert values["controller.k_att"] == 1.0 and values["controller.safe_distance_m"] == 0.2
    assert values["controller.speed_gain_mps"] == pytest.approx(0.1)  # unset: paper B's
    assert gains.values(["controller.k_att", "nope"]) == [("controller.k_att", 1.0)]
    assert LiveGains(scenario).value("controller.speed_gain_mps") is None  # no robot told


def test_a_set_is_validated_as_set_is_and_builds_the_controller(scenario, robot) -> None:
    gains = LiveGains(scenario, robot)
    ok = gains.set("controller.k_att", 2.5, tick=7)
    assert (ok.refused, ok.old, ok.received_tick, ok.version) == (None, 1.0, 7, 1)
    version, current, built = gains.current()
    assert version == 1 and current.controller.params.k_att == 2.5
    assert isinstance(built, ApfForceController) and built.params.k_att == 2.5
    for value, why in [(-1, "controller.k_att: expected a finite number > 0, got -1"),
                       ("abc", "controller.k_att: expected a finite number > 0, got 'abc'"),
                       (None, "controller.k_att: expected a finite number > 0, got 'None'")]:
        bad = gains.set("controller.k_att", value, tick=8)
        assert bad.refused == why and bad.old == 2.5 and bad.version == 0
    with pytest.raises(ScenarioError) as err:  # the same check and words as --set
        scenario.replace(["controller.k_att=-1"])
    assert str(err.value).endswith(gains.changes[1].refused)
    unknown = gains.set("controller.nope", 1.0, tick=9)
    assert unknown.refused.startswith("controller.nope: not a numeric parameter")
    assert gains.version == 1 and gains.value("controller.k_att") == 2.5  # the old value stays
