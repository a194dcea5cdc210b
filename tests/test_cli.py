"""``apf-mj run``: outputs, verdict line, exit statuses and nothing written on bad input."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import pytest

from apf_mj.cli import main

ENV1 = "scenarios/paper_b_env1.toml"


def test_run_writes_summary_and_model_and_exits_0(tmp_path, capsys):
    out = tmp_path / "env1"
    assert main(["run", ENV1, "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reached"] is True
    model = mujoco.MjModel.from_xml_path(str(out / "model.xml"))
    assert model.nu == 2
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("PASS paper-b-env1")


def test_run_that_does_not_reach_exits_1(tmp_path, capsys):
    out = tmp_path / "short"
    assert main(["run", ENV1, "--out", str(out), "--set", "duration_s=3"]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reached"] is False and summary["failure"]["code"] == "timeout"
    assert capsys.readouterr().out.startswith("FAIL")


def test_seed_option_overrides_the_file(tmp_path):
    out = tmp_path / "s"
    main(["run", ENV1, "--out", str(out), "--seed", "7", "--set", "duration_s=1"])
    assert json.loads((out / "summary.json").read_text())["scenario"]["seed"] == 7


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["scenarios/missing.toml"], "missing.toml"),
        ([ENV1, "--set", "controller.k_att=-1"], "controller.k_att"),
        ([ENV1, "--set", "controller.gain=1"], "controller.gain"),
        ([ENV1, "--set", "obstacles.0.x_m=0.0"], "obstacles[0]"),
        ([ENV1, "--set", "goal.tolerance_m=abc"], "goal.tolerance_m"),
        ([ENV1, "--set", "robot=tank"], "robot"),
        ([ENV1, "--set", "noequals"], "noequals"),
        ([ENV1, "--seed", "x"], "--seed"),
    ],
)
def test_invalid_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "never"
    assert main(["run", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err
    assert err.count("\n") == 0
    assert "Traceback" not in err
    assert not out.exists()


def test_an_output_path_that_is_a_file_exits_2(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["run", ENV1, "--out", str(target)]) == 2
    assert "--out" in capsys.readouterr().err


def test_sigint_leaves_a_summary_marked_interrupted(tmp_path):
    out = tmp_path / "int"
    exe = shutil.which("apf-mj") or str(Path(sys.executable).with_name("apf-mj"))
    proc = subprocess.Popen(
        [exe, "run", ENV1, "--out", str(out), "--set", "duration_s=3600",
         "--set", "goal.x_m=50.0", "--set", "controller.max_speed_mps=0.01"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    # the run has begun once its folder is made (a loaded machine may take seconds to import)
    deadline = time.monotonic() + 120
    while not out.is_dir() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    assert proc.returncode == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failure"]["code"] == "interrupted"
    assert 0 < summary["sim_time_s"] < 3600
    # the MCAP log of the interrupted run is complete and readable
    from mcap.reader import make_reader

    with open(out / "run.mcap", "rb") as handle:
        reader = make_reader(handle)
        counts = reader.get_summary().statistics.channel_message_counts
        assert sum(counts.values()) > 0
    assert not list(out.glob(".*.tmp"))


def test_scenario_keys_doc_is_current(capsys):
    from apf_mj.cli import keys_markdown

    doc = Path("docs/scenario-keys.md").read_text(encoding="utf-8")
    assert doc.endswith(keys_markdown(builtin=True)), (
        "regenerate the table with: python tools/update_keys_doc.py")


def test_keys_command_lists_registered_kinds_unless_builtin(capsys, monkeypatch):
    from helpers import install_extra_kind

    from apf_mj.cli import keys_markdown

    extra = install_extra_kind(monkeypatch)
    assert main(["keys"]) == 0
    assert f'(kind = "{extra}"' in capsys.readouterr().out
    assert main(["keys", "--builtin"]) == 0
    out = capsys.readouterr().out
    assert out == keys_markdown(builtin=True) and extra not in out


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--video", "--video-size", "4000x3000"], "--video-size"),
        (["--video", "--video-size", "641x360"], "--video-size"),
        (["--video", "--video-size", "big"], "--video-size"),
        (["--video", "--video-fps", "0"], "--video-fps"),
    ],
)
def test_bad_video_requests_exit_2_before_simulating(tmp_path, capsys, monkeypatch, args,
                                                     needle):
    import apf_mj.experiments.runner

    def no_simulation(*a, **k):
        raise AssertionError("the run started before the request was checked")

    monkeypatch.setattr(apf_mj.experiments.runner, "run_scenario", no_simulation)
    out = tmp_path / "never"
    assert main(["run", ENV1, "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and err.count("\n") == 0
    assert not out.exists()


def test_run_writes_the_mcap_log_and_the_plots_by_default(tmp_path):
    out = tmp_path / "art"
    assert main(["run", ENV1, "--out", str(out), "--set", "duration_s=4"]) == 1
    assert (out / "run.mcap").stat().st_size > 1000
    assert (out / "plots.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (out / "video.mp4").exists()


def test_drive_can_skip_the_artefacts(tmp_path):
    out = tmp_path / "d"
    assert main(["drive", "--rpm", "10", "10", "--duration-s", "1", "--out", str(out),
                 "--no-mcap", "--no-plot"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_control_characters_in_what_the_user_typed_keep_the_message_one_line(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["run", ENV1, "--out", str(out), "--set", "\n"]) == 2
    assert main(["run", ENV1, "--out", str(out), "--set", "controller.k_att=\x1b[31m"]) == 2
    for line in capsys.readouterr().err.strip().split("\n"):
        assert line.startswith("error: ")
    assert not out.exists()


TINY = """name = "tiny"
robot = "ddmr_xl430"
duration_s = 6.0
[goal]
x_m = 0.3
y_m = 0.0
"""

PLAIN_FUNCTION = """import math
from apf_mj import Command


def ahead(obs):
    x, y, _ = obs.pose_est
    if math.hypot(obs.target.x_m - x, obs.target.y_m - y) < 0.05:
        return Command(v_mps=0.0, omega_radps=0.0, done=True)
    return Command(v_mps=0.15, omega_radps=0.0)


class LidarLaw:
    sensors = ("lidar",)

    def step(self, obs):
        return ahead(obs)
"""


def test_a_plain_function_runs_from_the_controller_option(tmp_path, capsys):
    scenario = tmp_path / "tiny.toml"
    scenario.write_text(TINY)
    (tmp_path / "fn_law.py").write_text(PLAIN_FUNCTION)
    out = tmp_path / "out"
    law = f"{tmp_path / 'fn_law.py'}:ahead"
    code = main(["run", str(scenario), "--controller", law, "--out", str(out), "--no-mcap",
                 "--no-plot"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failure"] is None and summary["reached"] and code == 0
    assert summary["controller"] == law and summary["scenario"]["controller"]["kind"] == law
    assert capsys.readouterr().out.startswith("PASS tiny")


def test_a_controller_that_needs_the_lidar_is_refused_without_it(tmp_path, capsys):
    scenario = tmp_path / "tiny.toml"
    scenario.write_text(TINY)
    (tmp_path / "lidar_law.py").write_text(PLAIN_FUNCTION)
    out = tmp_path / "out"
    law = f"{tmp_path / 'lidar_law.py'}:LidarLaw"
    code = main(["run", str(scenario), "--controller", law, "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and not out.exists()
    assert len(err.splitlines()) == 1 and err.endswith(
        "sensors.lidar.enabled: expected true, as controller.kind " + repr(law) + " needs the "
        "lidar (its sensors = ('lidar',)); set sensors.lidar.enabled = true, got false")
    assert main(["run", str(scenario), "--controller", law, "--out", str(out), "--no-mcap",
                 "--no-plot", "--set", "sensors.lidar.enabled=true"]) == 0


def test_version_prints_the_installed_distribution_s_version(capsys, monkeypatch):
    import importlib.metadata

    import apf_mj.cli

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"apf-mj {importlib.metadata.version('apf-mj')}\n"

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(importlib.metadata, "version", missing)
    assert apf_mj.cli.version() == "unknown"  # sources that were never installed


def test_keys_for_a_robot_lists_the_defaults_it_resolves(capsys):
    from apf_mj.control.controllers import ApfForceParams
    from apf_mj.sim.robots import resolve_robot
    from apf_mj.sim.scene import build_world
    from apf_mj.sim.simulation import robot_info

    jackal = ApfForceParams().for_robot(robot_info(build_world(resolve_robot("jackal"))))
    assert main(["keys", "--robot", "jackal", "--controller", "apf_force"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("controller keys left unset, as they resolve for jackal ")
    assert out[1] == 'kind = "apf_force"'
    assert f"  max_speed_mps: unset -> {jackal.max_speed_mps:.4g} m/s" in out  # about 0.985
    assert f"  safe_distance_m: unset -> {jackal.safe_distance_m:.4g} m" in out
    assert "k_att" not in "".join(out)
    assert main(["keys", "--robot", "ddmr_xl430", "--builtin"]) == 0
    out = capsys.readouterr().out
    assert "  max_speed_mps: unset -> 0.1 m/s" in out and 'kind = "dwa"' in out  # paper B's
    assert "  omega_smoothing_s: unset -> resolved during the run" in out


@pytest.mark.parametrize(("args", "needle"), [
    (["--robot", "jackal", "--controller", "apf_forc"], "--controller: expected one of"),
    (["--controller", "dwa"], "--controller: expected it with --robot"),
    (["--robot", "nosuch"], "--robot: expected one of"),
])
def test_keys_for_a_robot_refuses_a_bad_option_in_one_line(capsys, args, needle):
    assert main(["keys", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_keys_for_a_robot_file_use_its_own_limits(tmp_path, capsys, monkeypatch):
    from robot_files import GYRO, write_robot

    write_robot(tmp_path / "wide.xml", ('pos="0 0.0815 0"', 'pos="0 0.1215 0"'),
                ('pos="0 -0.0815 0"', 'pos="0 -0.1215 0"'))
    write_robot(tmp_path / "blind.xml", (GYRO, ""))
    monkeypatch.chdir(tmp_path)
    assert main(["keys", "--robot", "wide.xml", "--controller", "dwa"]) == 0
    out = capsys.readouterr().out
    assert "resolve for wide " in out and "  max_yaw_rate_radps: unset -> 1.671 rad/s" in out
    assert main(["keys", "--robot", "blind.xml"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "gyro" in err[0]


@pytest.mark.parametrize("args", [["keys", "--builtin"], ["keys", "--robot", "ddmr_xl430",
                                                            "--controller", "dwa"]])
def test_a_reader_that_goes_away_is_no_traceback(args):
    """``apf-mj keys | head -1``: the pipe closed before the output is written ends the command
    quietly, exit status 141, with nothing on stderr, for a long output and for a short one
    that is still buffered when the command returns (stdout buffered, as on a shell)."""
    exe = shutil.which("apf-mj") or str(Path(sys.executable).with_name("apf-mj"))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"}
    read, write = os.pipe()
    os.close(read)  # no reader at all: the first write fails
    proc = subprocess.run([exe, *args], stdout=write, stderr=subprocess.PIPE, text=True,
                          timeout=60, env=env)
    os.close(write)
    assert proc.returncode == 141
    assert proc.stderr == ""
