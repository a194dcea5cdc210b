"""apf_mj.sim.command: the command adapter's checks, Eq. 7 with the top-speed scaling, the
servo's quantisation, and is_finite."""

from __future__ import annotations

import math

import pytest

from apf_mj.control.fields import is_finite
from apf_mj.control.interface import Command
from apf_mj.sim.command import CommandAdapter, CommandFault
from apf_mj.sim.kinematics import twist_from_wheel_speeds, wheel_speeds
from apf_mj.sim.trace import MODE_CODES

R, B, TOP, UNIT, LIMIT = 0.034, 0.0815, 5.97, 0.229 * 2 * math.pi / 60, 265


@pytest.fixture()
def adapter():
    return CommandAdapter(R, B, TOP, UNIT, LIMIT)


@pytest.mark.parametrize("x,want", [(0.0, True), (-1e300, True), (math.nan, False),
                                    (math.inf, False), (-math.inf, False)])
def test_is_finite(x, want):
    assert is_finite(x) is want


def test_a_twist_is_eq_7_scaled_to_the_top_speed_and_quantised(adapter):
    adapter.apply(Command(v_mps=1.0, omega_radps=2.0, mode="drive"))
    left, right = wheel_speeds(1.0, 2.0, R, B, TOP)
    assert max(abs(left), abs(right)) == pytest.approx(TOP)  # both scaled, the turn kept
    assert adapter.units_left == round(left / UNIT) and adapter.units_right == round(right / UNIT)
    assert adapter.v_mps == 1.0 and adapter.omega_radps == 2.0
    assert adapter.mode_code == MODE_CODES["drive"] and not adapter.done


def test_wheel_speeds_give_their_twist_and_are_clamped_to_the_register(adapter):
    adapter.apply(Command(left_radps=100.0, right_radps=-1.0))
    v, omega = twist_from_wheel_speeds(100.0, -1.0, R, B)
    assert adapter.v_mps == pytest.approx(v) and adapter.omega_radps == pytest.approx(omega)
    assert adapter.units_left == LIMIT and adapter.units_right == round(-1.0 / UNIT)


def test_diagnostics_are_kept_and_new_modes_get_the_next_codes(adapter):
    adapter.apply(Command(v_mps=0.0, omega_radps=0.0, mode="mine", force_xy=(1, 2.5),
                          events=["hello"], done=True))
    assert adapter.mode_code == len(MODE_CODES) and adapter.mode_names()[-1] == "mine"
    assert (adapter.force_x, adapter.force_y) == (1.0, 2.5)
    assert adapter.events == ("hello",) and adapter.done
    adapter.apply(Command(v_mps=0.0, omega_radps=0.0))
    assert math.isnan(adapter.force_x) and adapter.events == () and not adapter.done
    adapter.reset()
    assert adapter.mode_names() == tuple(MODE_CODES)


@pytest.mark.parametrize("cmd,needle", [
    ("go", "expected an apf_mj.Command"),
    (Command(v_mps=0.1), "without a whole wheel command"),
    (Command(v_mps=0.1, omega_radps=0.0, left_radps=1.0, right_radps=1.0), "both wheel commands"),
    (Command(v_mps=math.nan, omega_radps=0.0), "v_mps = nan, expected a finite number"),
    (Command(v_mps="1", omega_radps=0.0), "v_mps = '1', expected a number"),
    (Command(v_mps=0.0, omega_radps=0.0, force_xy=(1.0,)), "expected None or (fx, fy)"),
    (Command(v_mps=0.0, omega_radps=0.0, mode=3), "mode = 3, expected a string"),
    (Command(v_mps=0.0, omega_radps=0.0, events=("a", 1)), "expected a tuple of strings"),
])
def test_a_bad_command_is_a_fault_naming_what_is_wrong(adapter, cmd, needle):
    with pytest.raises(CommandFault) as err:
        adapter.apply(cmd)
    assert needle in str(err.value)


def test_numbers_of_other_types_are_taken(adapter):
    import numpy as np

    adapter.apply(Command(v_mps=np.float32(0.05), omega_radps=1))
    assert adapter.v_mps == pytest.approx(0.05) and adapter.omega_radps == 1.0
