"""The command line owns its commands and its wording: no ``*_command`` outside apf_mj/cli, and
the library's errors and notes name Python arguments, never flags (the CLI words them as
flags)."""

from __future__ import annotations

import ast
import json
import re
import shutil
from pathlib import Path

import pytest

import apf_mj
from apf_mj.cli import main
from apf_mj.cli.options import FLAGS, worded
from apf_mj.errors import ApfError, OutputError, ScenarioError
from apf_mj.experiments.benchmark import benchmark
from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.sweep import grid as g
from apf_mj.experiments.sweep import sweep
from apf_mj.experiments.sweep.api import sweep_rows
from apf_mj.experiments.sweep.ray_backend import check_ray_address
from apf_mj.outputs.video import parse_video_size

PACKAGE = Path(apf_mj.__file__).resolve().parent
ENV1 = str(PACKAGE.parent / "scenarios" / "paper_b_env1.toml")
FLAG = re.compile(r"(?<![\w-])--[a-z]")


def test_no_command_function_outside_the_cli():
    found = []
    for path in PACKAGE.rglob("*.py"):
        if PACKAGE / "cli" in path.parents:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.FunctionDef) and node.name.endswith("_command")
                    and node.name != "rerun_command"):
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {node.name}")
    assert found == []


@pytest.fixture(scope="module")
def base():
    return load_scenario(ENV1, ["duration_s=2"])


def _sweep_calls(base, tmp: Path):
    (tmp / "file").write_text("x")
    (tmp / "results").mkdir()
    (tmp / "results" / "results.jsonl").write_text("")
    (tmp / "other").mkdir()
    (tmp / "other" / "sweep.json").write_text(json.dumps({"version": 1}))
    return [
        lambda: sweep(base, None, seeds=[0], workers=0),
        lambda: sweep(base, None, seeds=[0], backend="slurm"),
        lambda: sweep(base, None, seeds=[]),
        lambda: sweep(base, None, seeds=[-1]),
        lambda: sweep(base, {"seed": [1, 2]}, seeds=[0]),
        lambda: sweep(base, {"controller.k_att": []}, seeds=[0]),
        lambda: sweep(base, {"controller.k_att": [1, 1]}, seeds=[0]),
        lambda: sweep(base, "k=1", seeds=[0]),
        lambda: sweep(base, {"controller.k_rep": [0.05, 0.0]}, seeds=[0]),
        lambda: sweep(base, {"obstacles.0.x_m": [0.05]}, seeds=[0]),
        lambda: sweep(base, None, seeds=[0], ray_address="127.0.0.1:1"),
        lambda: sweep(base, None, seeds=[0], controller="apf_force"),
        lambda: sweep_rows(base, None, [0], None, backend="ray", controller="law.py:Law"),
        lambda: sweep(base, None, seeds=[0], out=tmp / "file"),
        lambda: sweep(base, None, seeds=[0], out=tmp / "results"),
        lambda: sweep(base, None, seeds=[0], out=tmp / "other"),
        lambda: g.parse_grid_arg("controller.k_att="),
        lambda: g.parse_grid_arg("controller.k_att=1:2:0"),
        lambda: g.parse_seeds("5-3"),
        lambda: check_ray_address("nowhere"),
    ]


def _benchmark_calls(tmp: Path):
    (tmp / "one").mkdir()
    shutil.copy(ENV1, tmp / "one" / "a.toml")
    (tmp / "none").mkdir()
    never = str(tmp / "never")
    return [
        lambda: benchmark("", "apf_robust", worlds=1, out=never),
        lambda: benchmark("nope", "apf_robust", worlds=1, out=never),
        lambda: benchmark("forest", "", worlds=1, out=never),
        lambda: benchmark("forest", "nope", worlds=1, out=never),
        lambda: benchmark("forest", "apf_robust", worlds=0, out=never),
        lambda: benchmark("forest", "apf_robust", worlds=1, first=-1, out=never),
        lambda: benchmark("forest", "apf_robust", worlds=1, stills=-1, out=never),
        lambda: benchmark("forest", "apf_robust", worlds=1, map_source="x", out=never),
        lambda: benchmark("forest", "apf_robust", worlds=1, workers=0, out=never),
        lambda: benchmark("forest", "apf_robust", worlds=1, backend="x", out=never),
        lambda: benchmark("forest", "apf_robust", worlds=1, seeds=[], out=never),
        lambda: benchmark(str(tmp / "one"), "apf_robust", worlds=1, first=5, out=never),
        lambda: benchmark(str(tmp / "none"), "apf_robust", worlds=1, out=never),
        lambda: benchmark("forest", "apf_robust", worlds=1, out=tmp / "one" / "a.toml"),
        lambda: benchmark("forest", "apf_robust", worlds=1, out=never, params=["k=1"]),
        lambda: benchmark("forest", "apf_robust", worlds=1, out=never, params=["apf_robust.x=1"]),
        lambda: benchmark("forest", "apf_robust", worlds=1, out=never, params=["apf_robust.map=1"]),
    ]


def _errors(calls) -> list[ApfError]:
    errors = []
    for call in calls:
        with pytest.raises(ApfError) as info:
            call()
        errors.append(info.value)
    return errors


@pytest.mark.parametrize("which", ["sweep", "benchmark"])
def test_library_errors_name_arguments_and_the_cli_words_them_as_flags(which, base, tmp_path):
    calls = _sweep_calls(base, tmp_path) if which == "sweep" else _benchmark_calls(tmp_path)
    for error in _errors(calls):
        text = str(error)
        assert not FLAG.search(text), text
        assert "apf-mj" not in text, text
        param = getattr(error, "param", None) or (getattr(error, "blame", None) or (0, None))[1]
        if param is not None:
            assert param in FLAGS, text
            assert FLAGS[param] in worded(error), text
        else:
            assert worded(error) == text


# -------------------------------------------------------------------------------------------
# The scenario loader, its notes and the video options
# -------------------------------------------------------------------------------------------

LOAD_CASES = [
    ({"overrides": ["controller.k_att=-1"]}, ["--set", "controller.k_att=-1"],
     f"{ENV1} (overrides: controller.k_att=-1): controller.k_att: expected a finite number > 0",
     f"{ENV1} (--set controller.k_att=-1): controller.k_att: expected a finite number > 0"),
    ({"overrides": ["nonsense"]}, ["--set", "nonsense"],
     f"{ENV1} (overrides: nonsense): expected an override dotted.key=value, got 'nonsense'",
     f"{ENV1} (--set nonsense): expected an override dotted.key=value, got 'nonsense'"),
    ({"overrides": ["obstacles.x.x_m=1"]}, ["--set", "obstacles.x.x_m=1"],
     f"{ENV1} (overrides: obstacles.x.x_m=1): obstacles: expected an item index",
     f"{ENV1} (--set obstacles.x.x_m=1): obstacles: expected an item index"),
    ({"controller": "nope"}, ["--controller", "nope"],
     f"{ENV1} (controller: nope): controller.kind: expected one of 'apf_force'",
     f"{ENV1} (--controller nope): controller.kind: expected one of 'apf_force'"),
    ({"controller": "no_such_module_for_apf_mj_tests:Law"},
     ["--controller", "no_such_module_for_apf_mj_tests:Law"],
     f"{ENV1} (controller: no_such_module_for_apf_mj_tests:Law): controller.kind: expected an "
     "importable controller",
     f"{ENV1} (--controller no_such_module_for_apf_mj_tests:Law): controller.kind: expected an "
     "importable controller"),
    ({"overrides": ["controller.eta=1"], "controller": "apf_force"},
     ["--set", "controller.eta=1", "--controller", "apf_force"],
     f"{ENV1} (overrides: controller.eta=1): controller.eta: expected one of the keys of kind",
     f"{ENV1} (--set controller.eta=1): controller.eta: expected one of the keys of kind"),
    ({"overrides": ["controller.kind=pkg:Law"]}, ["--set", "controller.kind=pkg:Law"],
     f"{ENV1} (overrides: controller.kind=pkg:Law): controller.kind: expected a registered "
     "controller kind",
     f"{ENV1} (--set controller.kind=pkg:Law): controller.kind: expected a registered "
     "controller kind"),
]


@pytest.mark.parametrize(("kwargs", "argv", "python", "cli"), LOAD_CASES)
def test_load_errors_name_arguments_and_apf_mj_run_words_them_as_flags(
    kwargs, argv, python, cli, tmp_path, capsys
):
    with pytest.raises(ScenarioError) as info:
        load_scenario(ENV1, **kwargs)
    text = str(info.value)
    assert text.startswith(python), text
    assert not FLAG.search(text.replace(ENV1, "")), text
    assert main(["run", ENV1, *argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {cli}"), err
    assert err == f"error: {worded(info.value)}\n"
    assert not (tmp_path / "out").exists()


def test_the_import_path_phrase_is_the_cli_s_own(capsys, tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(ENV1, ["controller.kind=pkg:Law"])
    assert "an import path is accepted only from a controller argument or with " \
        "allow_import=True, got 'pkg:Law'" in str(info.value)
    assert main(["run", ENV1, "--set", "controller.kind=pkg:Law", "--out", str(tmp_path)]) == 2
    assert "an import path is accepted only from the command line (--controller) or from " \
        "Python, got 'pkg:Law'" in capsys.readouterr().err


def test_notes_name_the_argument_and_the_cli_words_it_as_a_flag(tmp_path, capsys):
    notes = load_scenario(ENV1, controller="distance_vector").notes
    assert len(notes) == 1 and not FLAG.search(notes[0].replace(ENV1, ""))
    assert notes[0].startswith(f"{ENV1}: controller: distance_vector replaces controller.kind "
                               "'apf_force'; its keys ")
    cli = f"{ENV1}: --controller distance_vector replaces controller.kind 'apf_force'; its keys "
    assert worded(notes[0]).startswith(cli)
    # the note is told, then the video size stops the run before anything is written
    out = tmp_path / "out"
    code = main(["run", ENV1, "--controller", "distance_vector", "--video", "--video-size",
                 "641x360", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.splitlines()
    assert lines[0] == worded(notes[0])  # then warnings of the unit checks, if any
    assert lines[-1] == \
        "error: --video-size: expected an even width and height (H.264 yuv420p), got 641x360"
    assert not out.exists()


def test_video_errors_name_arguments_and_the_cli_words_them_as_flags(capsys, tmp_path):
    with pytest.raises(OutputError) as info:
        parse_video_size("big")
    assert str(info.value) == "video_size: expected WIDTHxHEIGHT such as 1280x720, got 'big'"
    assert worded(info.value) == "--video-size: expected WIDTHxHEIGHT such as 1280x720, got 'big'"
    out = str(tmp_path / "out")
    assert main(["run", ENV1, "--video", "--video-size", "big", "--out", out]) == 2
    assert capsys.readouterr().err == f"error: {worded(info.value)}\n"
    assert main(["run", ENV1, "--video", "--video-fps", "0", "--out", out]) == 2
    assert "--video-fps" in capsys.readouterr().err


#: String constants outside the CLI that name flags on purpose: command lines the benchmark
#: writes to rerun a run, key descriptions (documentation) and the pytest plugin's own option.
FLAGGED_ON_PURPOSE = {"experiments/benchmark/api.py", "experiments/benchmark/report.py",
                      "experiments/scenario/schema.py", "pytest_plugin.py"}


def test_no_flag_in_the_library_s_strings():
    found = []
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE).as_posix()
        if PACKAGE / "cli" in path.parents or rel in FLAGGED_ON_PURPOSE:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docstrings = {
            id(node.body[0].value) for node in ast.walk(tree)
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and node.body and isinstance(node.body[0], ast.Expr)
            and isinstance(node.body[0].value, ast.Constant)
        }
        found += [f"{rel}:{node.lineno} {node.value!r}" for node in ast.walk(tree)
                  if isinstance(node, ast.Constant) and isinstance(node.value, str)
                  and id(node) not in docstrings and FLAG.search(node.value)]
    assert found == []
