"""``apf-mj scenarios`` lists the shipped scenarios, and ``apf-mj run NAME`` runs one by name
from any folder."""

from __future__ import annotations

import json

from apf_mj.cli import main
from apf_mj.experiments.scenario.shipped import shipped_scenarios


def test_scenarios_lists_every_shipped_scenario_with_its_description(capsys):
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    listed = shipped_scenarios()
    assert len(lines) == len(listed) + 1
    for line, s in zip(lines, listed, strict=False):
        name, description = line.split(maxsplit=1)
        assert (name, description) == (s.name, s.description)
    assert lines[-1].startswith(f"({len(listed)} scenarios in ")


def test_run_takes_a_shipped_scenario_s_name_from_any_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "out"
    code = main(["run", "paper_b_env1", "--set", "duration_s=0.5", "--no-plot", "--no-mcap",
                 "--out", str(out)])
    assert code == 1  # half a second: the goal is not reached
    assert capsys.readouterr().out.startswith("FAIL paper-b-env1 seed 0:")
    assert json.loads((out / "summary.json").read_text())["scenario"]["name"] == "paper-b-env1"
