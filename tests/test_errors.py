"""User errors stay one line, whatever the user typed."""

from __future__ import annotations

import pytest

from apf_mj.errors import ScenarioError, one_line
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
