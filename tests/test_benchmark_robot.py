"""``apf-mj benchmark --robot``: every world generated for that robot (a name or a file), the
robot in the rows, the definition and the command, a resume for another robot refused, and its
mistakes told in one line before anything is written."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from robot_files import GYRO, write_robot

from apf_mj.cli import main
from apf_mj.errors import UsageError
from apf_mj.experiments.benchmark import benchmark
from apf_mj.experiments.worlds.robots import robot_facts

#: A controller that stops at once (done): each run is a few ticks, whatever the world.
HALT = '''import apf_mj


class Halt(apf_mj.Controller):
    def step(self, obs):
        return apf_mj.Command(v_mps=0.0, omega_radps=0.0, mode="halt", done=True)
'''


@pytest.fixture()
def halt(tmp_path, monkeypatch) -> str:
    (tmp_path / "halt.py").write_text(HALT)
    monkeypatch.chdir(tmp_path)
    return "halt.py:Halt"


def _args(out: Path, halt: str) -> dict:
    return dict(families="forest,gaps", controllers=halt, worlds=1, seeds=[0], out=out,
                workers=1, stills=0)


def test_every_world_is_for_the_robot_asked_for(tmp_path, halt):
    out = tmp_path / "o"
    rows = benchmark(robot="castor_wmr", **_args(out, halt))  # world 0 is ddmr_xl430's otherwise
    assert len(rows) == 2 and {r["robot"] for r in rows} == {"castor_wmr"}
    width = robot_facts("castor_wmr").width_m
    for r in rows:
        summary = r["summary"]
        assert summary["scenario"]["robot"] == "castor_wmr"
        goal = summary["scenario"]["goal"]
        assert 10.0 <= math.hypot(goal["x_m"], goal["y_m"]) / width <= 15.0  # sized to it
        assert "robot = \"castor_wmr\"" in (out / r["world_file"]).read_text()
    spec = json.loads((out / "benchmark.json").read_text())
    assert spec["robot"] == "castor_wmr" and "robot" in spec["compared"]
    assert "--robot castor_wmr" in (out / "leaderboard.md").read_text()
    # without --robot the same index is the family's own robot's, and the definition says none
    plain = benchmark(**_args(tmp_path / "p", halt))
    assert {r["robot"] for r in plain} == {"ddmr_xl430"}
    assert "robot" not in json.loads((tmp_path / "p" / "benchmark.json").read_text())


def test_a_resume_with_another_robot_is_refused_in_one_line(tmp_path, halt, capsys):
    out = tmp_path / "o"
    benchmark(robot="castor_wmr", **_args(out, halt))
    before = (out / "results.jsonl").read_text()
    with pytest.raises(UsageError, match="describes a different benchmark \\(its 'robot' "
                                         "entry differs\\)"):
        benchmark(robot="ddmr_xl430", **_args(out, halt))
    cli = ["benchmark", "forest,gaps", "--controllers", halt, "--worlds", "1", "--seeds", "0",
           "--workers", "1", "--stills", "0", "--quiet", "--out", str(out)]
    assert main(cli) == 2  # no --robot: each family's own robots, another benchmark
    err = capsys.readouterr().err
    assert "'robot' entry differs" in err and len(err.strip().splitlines()) == 1
    assert (out / "results.jsonl").read_text() == before
    assert main([*cli, "--robot", "castor_wmr"]) == 0  # the same benchmark resumes


def test_a_robot_file_relative_to_the_current_folder(tmp_path, halt):
    """A copy of the built-in with a chassis twice as large: worlds sized to its footprint, the
    rows and the definition naming its absolute path; a folder family's files run on it."""
    write_robot(tmp_path / "bots" / "big.xml", ('size="0.08 0.065 0.025"',
                                                'size="0.16 0.13 0.025"'))
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "open.toml").write_text('name = "open"\nrobot = "ddmr_xl430"\nduration_s = 1.0\n'
                                      '[goal]\nx_m = 3.0\ny_m = 0.0\n')
    path = str(tmp_path / "bots" / "big.xml")
    rows = benchmark(robot="bots/big.xml",
                     **{**_args(tmp_path / "o", halt), "families": f"forest,{folder}"})
    assert {r["robot"] for r in rows} == {path}
    assert {r["summary"]["scenario"]["robot"] for r in rows} == {path}
    big, small = robot_facts(path), robot_facts("ddmr_xl430")
    assert big.width_m > 1.5 * small.width_m
    forest = next(r for r in rows if r["family"] == "forest")
    goal = forest["summary"]["scenario"]["goal"]
    assert 10.0 <= math.hypot(goal["x_m"], goal["y_m"]) / big.width_m <= 15.0
    mine = next(r for r in rows if r["family"] == "mine")
    assert mine["difficulty"]["optimal_time_s"] == pytest.approx(3.0 / big.top_speed_mps,
                                                                 rel=1e-3)
    spec = json.loads((tmp_path / "o" / "benchmark.json").read_text())
    assert spec["robot"] == path


@pytest.mark.parametrize(("robot", "needle"), [
    ("ddmr_xl43", "--robot: expected one of 'ddmr_xl430', 'castor_wmr'"),
    ("ddmr_xl43", "(did you mean 'ddmr_xl430'?)"),
    ("nothere.xml", "nothere.xml: expected an existing MJCF file, got no such file"),
    ("nogyro.xml", "nogyro.xml: sensor 'gyro': expected a gyro sensor"),
])
def test_a_bad_robot_is_one_line_before_anything_is_written(tmp_path, halt, capsys, robot,
                                                             needle):
    write_robot(tmp_path / "nogyro.xml", (GYRO, ""))
    out = tmp_path / "o"
    assert main(["benchmark", "forest", "--controllers", halt, "--worlds", "1", "--robot",
                 robot, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_a_robot_too_large_for_barn_is_one_line(tmp_path, halt, capsys, monkeypatch):
    from apf_mj.experiments.worlds import generate

    monkeypatch.setattr(generate, "MAX_ATTEMPTS", 2)  # the castor robot fails them all
    out = tmp_path / "o"
    assert main(["benchmark", "barn", "--controllers", halt, "--worlds", "1", "--first", "3",
                 "--robot", "castor_wmr", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--robot: barn-003: no candidate of 2 passed the path check" in err
    assert "robot 'castor_wmr' may be too large" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
