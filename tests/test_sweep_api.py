"""apf_mj.experiments.sweep's interface: ``apf-mj sweep`` options (parsed in apf_mj.cli),
validation before
any run, ``--controller``, the callable package and its import layout."""

from __future__ import annotations

import argparse
import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest
from sweep_helpers import ENV1, GRID, SEEDS, SHORT, run_cli, sweep_parser

import apf_mj
from apf_mj.experiments import sweep as sw
from apf_mj.experiments.scenario import ScenarioError, load_scenario
from apf_mj.experiments.sweep import api, store

PACKAGE = Path(sw.__file__).parent


@pytest.fixture(scope="module")
def base():
    return load_scenario(ENV1, SHORT)


@pytest.fixture
def loads(monkeypatch):
    """Record the ``controller`` each base scenario is loaded with (the file's own controller is
    used: only the argument's way through the sweep is tested here)."""
    calls: list = []

    def fake(path, overrides=(), **kwargs):
        calls.append((str(path), list(overrides), kwargs.get("controller")))
        return load_scenario(path, overrides)

    monkeypatch.setattr(api, "load_scenario", fake)
    # apf_mj.cli.sweep imports it from the package when the command runs
    monkeypatch.setattr(apf_mj.experiments.scenario, "load_scenario", fake)
    return calls


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--grid", "controller.gain=1,2"], "controller.gain"),
        (["--grid", "controller.k_att=1,abc"], "controller.k_att"),
        (["--grid", "controller.k_att=1,-1"], "controller.k_att"),
        (["--grid", "sensors.encoder_bits=8:15:3"], "sensors.encoder_bits"),
        (["--grid", "sim.ctrl_dt_s=0.02,0.003"], "sim.ctrl_dt_s"),
        (["--grid", "obstacles.0.x_m=0.5,0.05"], "start"),
        (["--grid", "controller.k_att="], "--grid"),
        (["--grid", "controller.k_att=1:2:0"], "COUNT"),
        (["--grid", "controller.k_att=1", "--grid", "controller.k_att=2"], "once"),
        (["--seeds", "4-2"], "--seeds"),
        (["--workers", "0"], "--workers"),
        (["--workers", "two"], "--workers"),
        (["--backend", "slurm"], "--backend"),
        (["--ray-address", "127.0.0.1:1"], "--ray-address"),
        (["--backend", "ray", "--ray-address", "127.0.0.1:1"], "ray"),
        (["--set", "duration_s=-1"], "duration_s"),
        (["--controller"], "--controller"),
    ],
)
def test_bad_input_exits_2_with_one_line_before_any_run(tmp_path, capsys, args, needle):
    out = tmp_path / "never"
    assert run_cli(["sweep", ENV1, "--out", str(out), "--set", "duration_s=8", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err, err
    assert err.count("\n") == 0 and "Traceback" not in err
    assert not out.exists()


def test_library_input_errors(base):
    with pytest.raises(sw.SweepError, match="non-empty"):
        sw.sweep(base, {"controller.k_att": []})
    with pytest.raises(sw.SweepError, match="seeds"):
        sw.sweep(base, None, seeds=[])
    with pytest.raises(sw.SweepError, match="^workers: expected an integer >= 1, got 0$"):
        sw.sweep(base, None, seeds=[0], workers=0)
    with pytest.raises(sw.SweepError, match="^backend: expected one of local, ray"):
        sw.sweep(base, None, seeds=[0], backend="slurm")
    with pytest.raises(sw.SweepError, match="TOML-like"):
        sw.sweep(base, {"controller.k_att": [object()]}, seeds=[0])
    with pytest.raises(ScenarioError, match=r"\(grid: controller.k_rep=0.0\)"):
        sw.sweep(base, {"controller.k_rep": [0.05, 0.0]}, seeds=[0])
    with pytest.raises(TypeError):
        sw.sweep(base, None, seeds=[0], batch=4)  # batches are gone


def test_an_unreachable_ray_address_is_refused_before_any_run(base, tmp_path):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'apf-mj[ray]')")
    with pytest.raises(sw.SweepError, match="reachable Ray cluster"):
        sw.sweep(
            base, None, seeds=[0], out=tmp_path / "x", backend="ray", ray_address="127.0.0.1:1"
        )
    assert not (tmp_path / "x").exists()


def test_resume_into_a_folder_of_another_sweep_exits_2(base, tmp_path, capsys):
    out = tmp_path / "other"
    out.mkdir()
    spec = store.definition(base, GRID, SEEDS, ENV1)
    (out / sw.DEFINITION_FILE).write_text(json.dumps(spec))
    argv = ["sweep", ENV1, "--out", str(out), "--set", "duration_s=8",
            "--grid", "controller.k_att=0.5,3.0", "--seeds", "0,3"]
    assert run_cli(argv) == 2
    assert "different sweep (its 'grid' entry differs)" in capsys.readouterr().err
    assert not (out / sw.RESULTS_FILE).exists()


def test_the_controller_option_loads_the_scenario_with_it(loads, tmp_path, capsys):
    out = tmp_path / "ctl"
    argv = ["sweep", ENV1, "--set", "duration_s=2", "--seeds", "5", "--workers", "1",
            "--controller", "my_pkg.laws:Law", "--out", str(out)]
    assert run_cli(argv) == 0
    assert loads == [(ENV1, ["duration_s=2"], "my_pkg.laws:Law")]
    definition = json.loads((out / sw.DEFINITION_FILE).read_text())
    assert definition["controller"] == "my_pkg.laws:Law"
    assert "1 runs" in capsys.readouterr().out
    # the same folder with another controller is another sweep
    assert run_cli([*argv[:-4], "--out", str(out)]) == 2
    assert "its 'controller' entry differs" in capsys.readouterr().err


def test_the_controller_argument_of_the_library(loads, base):
    with pytest.raises(sw.SweepError, match="seeds"):
        sw.sweep(ENV1, None, seeds=[], controller="apf_force")
    assert loads == [(ENV1, [], "apf_force")]
    with pytest.raises(sw.SweepError, match="controller: expected a scenario file"):
        sw.sweep(base, None, seeds=[0], controller="apf_force")
    loads.clear()
    with pytest.raises(sw.SweepError, match="seeds"):
        sw.sweep(ENV1, None, seeds=[])
    assert loads == [(ENV1, [], None)]


def test_sweep_parser_defaults():
    parser = sweep_parser()
    args = parser.parse_args(["sweep", ENV1, "--out", "x"])
    assert isinstance(args, argparse.Namespace)
    assert args.seeds == list(range(10)) and args.grid == [] and args.workers is None
    assert args.backend == "local" and args.ray_address is None and args.controller is None
    assert args.overrides == [] and not hasattr(args, "batch")
    args = parser.parse_args(["sweep", ENV1, "--out", "x", "--grid", "controller.k_att=1:2:3",
                              "--controller", "pkg:Law", "--seeds", "0,4"])
    assert args.grid == [("controller.k_att", [1.0, 1.5, 2.0])]
    assert args.controller == "pkg:Law" and args.seeds == [0, 4]


def test_apf_mj_wires_the_sweep_command(tmp_path):
    from apf_mj import cli

    args = cli.build_parser().parse_args(["sweep", ENV1, "--out", str(tmp_path / "w")])
    assert args.command == "sweep" and args.controller is None


def test_the_package_is_callable_and_exports_its_names():
    assert apf_mj.sweep is sys.modules["apf_mj.experiments.sweep"] and callable(apf_mj.sweep)
    with pytest.raises(sw.SweepError, match="seeds"):
        apf_mj.experiments.sweep(ENV1, None, seeds=[])
    for name in sw.__all__:
        assert hasattr(sw, name), name
    assert sw.sweep is api.sweep and sw.SweepError is apf_mj.errors.SweepError
    assert "run_scenarios" in apf_mj.__all__  # one run after another, no batches
    assert apf_mj.run_scenarios is apf_mj.experiments.runner.run_scenarios


def _sibling_imports(path: Path) -> set[str]:
    """The apf_mj modules ``path`` imports (at any depth of the file)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return {n for n in names if n.startswith("apf_mj")}


def test_the_modules_import_no_cli_and_no_cycle():
    modules = {p.stem: _sibling_imports(p) for p in PACKAGE.glob("*.py")}
    assert set(modules) >= {"__init__", "api", "execute", "grid", "local", "ray_backend", "store",
                            "table", "task"}
    graph: dict[str, set[str]] = {}
    for name, imports in modules.items():
        assert "apf_mj.cli" not in imports, name
        assert "apf_mj.batch" not in imports, name
        if name != "__init__":
            assert "apf_mj.experiments.sweep" not in imports, f"{name} imports the package"
            graph[name] = {i.rsplit(".", 1)[1] for i in imports
                           if i.startswith("apf_mj.experiments.sweep.")}
    done: set[str] = set()

    def visit(name: str, path: tuple[str, ...]) -> None:
        assert name not in path, f"import cycle {' -> '.join((*path, name))}"
        if name in done:
            return
        for dep in graph[name]:
            visit(dep, (*path, name))
        done.add(name)

    for name in graph:
        visit(name, ())
    for path in PACKAGE.glob("*.py"):
        assert len(path.read_text().splitlines()) <= 500, path.name


def test_importing_the_sweep_loads_neither_the_cli_nor_argparse_code():
    code = ("import sys, apf_mj.experiments.sweep; "
            "print('apf_mj.cli' in sys.modules, "
            "hasattr(apf_mj.experiments.sweep, 'add_sweep_parser'))")
    text = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.split()
    assert text == ["False", "False"]
