"""The command line owns its commands and its wording: no ``*_command`` outside apf_mj/cli, and
the library's errors name Python arguments, never flags (the CLI words them as flags)."""

from __future__ import annotations

import ast
import json
import re
import shutil
from pathlib import Path

import pytest

import apf_mj
from apf_mj.cli.options import FLAGS, worded
from apf_mj.errors import ApfError
from apf_mj.experiments.benchmark import benchmark
from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.sweep import grid as g
from apf_mj.experiments.sweep import sweep
from apf_mj.experiments.sweep.api import sweep_rows
from apf_mj.experiments.sweep.ray_backend import check_ray_address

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
