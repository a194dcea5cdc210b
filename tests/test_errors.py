"""User errors stay one line, whatever the user typed."""

from __future__ import annotations

import pytest

from apf_mj.cli.options import worded
from apf_mj.errors import Argument, ScenarioError, UsageError, Worded, did_you_mean, one_line
from apf_mj.experiments.scenario import parse_scenario


def test_one_line_escapes_control_characters():
    assert one_line("plain text") == "plain text"
    assert one_line("a\nb\tc\x00") == "a\\nb\\tc\\x00"


def test_a_key_with_a_newline_in_a_file_gives_a_one_line_message():
    text = ('name = "t"\nrobot = "ddmr_xl430"\nduration_s = 1.0\n[start]\n"headi\\ng_rad" = 0.0\n'
            '[goal]\nx_m = 1.0\ny_m = 0.0\n')
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "f.toml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("f.toml: start.headi\\ng_rad: expected one of the keys")


def test_did_you_mean_names_the_nearest_choice_or_nothing():
    assert did_you_mean("apf_forc", ["apf_force", "dwa"]) == " (did you mean 'apf_force'?)"
    assert did_you_mean("folow_gap", ["apf_force", "follow_gap"]) == \
        " (did you mean 'follow_gap'?)"
    assert did_you_mean("zzzzzz", ["apf_force", "dwa"]) == ""
    assert did_you_mean(3, ["apf_force"]) == "" and did_you_mean("", ["a"]) == ""
    assert did_you_mean("apf_forc" * 1000, ["apf_force"]) == ""  # no suggestion for a huge word


def test_an_error_whose_message_is_worded_is_worded_by_the_command_line():
    error = UsageError(Worded("robot.urdf: no left wheel; pass {flag}=JOINT",
                              flag=Argument("left_wheel")))
    assert str(error) == "robot.urdf: no left wheel; pass left_wheel=JOINT"
    assert worded(error) == "robot.urdf: no left wheel; pass --left-wheel=JOINT"
    assert worded(UsageError("plain text")) == "plain text"
