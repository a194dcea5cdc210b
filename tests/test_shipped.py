"""The shipped scenarios are package data (``apf_mj/scenarios``, which the repository's
``scenarios/`` links to): every file is in the wheel's package data, each is listed with a
one-line description, and a bare name loads the shipped file where no such file exists."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from apf_mj.errors import ScenarioError
from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.scenario.shipped import (
    SCENARIOS_DIR,
    describe_file,
    resolve_scenario_path,
    shipped_scenario,
    shipped_scenarios,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "apf_mj"


def test_the_package_data_holds_every_shipped_file():
    """What setuptools puts in the wheel: pyproject.toml's package-data patterns of apf_mj
    (no wheel is built here; tests/test_wheel.py builds one)."""
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = pyproject["tool"]["setuptools"]["package-data"]["apf_mj"]
    shipped = {p for pattern in patterns for p in PACKAGE.glob(pattern) if p.is_file()}
    files = {p for p in (PACKAGE / "scenarios").rglob("*") if p.is_file()}
    assert len(files) >= 13 and all(p.suffix == ".toml" for p in files)
    assert files <= shipped, sorted(str(p.relative_to(PACKAGE)) for p in files - shipped)
    assert SCENARIOS_DIR.resolve() == (PACKAGE / "scenarios").resolve()
    # the repository's scenarios/ is the same folder, so every path to it keeps working
    assert (ROOT / "scenarios").resolve() == SCENARIOS_DIR.resolve()


def test_every_shipped_file_is_listed_by_name_with_one_line():
    listed = shipped_scenarios()
    names = [s.name for s in listed]
    files = sorted(SCENARIOS_DIR.rglob("*.toml"))
    assert sorted(names) == sorted(p.relative_to(SCENARIOS_DIR).with_suffix("").as_posix()
                                   for p in files)
    assert names.index("paper_b_env4") < names.index("failures/gnron")  # top folder first
    for s in listed:
        assert s.path == shipped_scenario(s.name)
        assert 10 < len(s.description) <= 100 and "\n" not in s.description, s
    by_name = {s.name: s.description for s in listed}
    assert by_name["paper_b_env4"] == ("Paper B, environment 4 (Table 1): four point "
                                       "obstacles, on and beside the start-goal line.")


def test_describe_file_takes_the_first_sentence_of_the_leading_comment():
    assert describe_file("# One. Two.\nname = 'x'\n") == "One."
    assert describe_file("#\n# A long\n# sentence (Table 1): here.\n#\n# Later.\n") == \
        "A long sentence (Table 1): here."
    assert describe_file("# et al. 2004 stays.\n") == "et al. 2004 stays."
    assert describe_file("name = 'x'\n# not leading\n") == ""
    cut = describe_file("# " + "word " * 40 + "\n", max_chars=30)
    assert cut.endswith("...") and len(cut) <= 30


def test_a_bare_name_loads_the_shipped_file_unless_a_file_has_that_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shipped = load_scenario(SCENARIOS_DIR / "paper_b_env4.toml")
    by_name = load_scenario("paper_b_env4", ["seed=3"])
    assert by_name.to_dict() == load_scenario(SCENARIOS_DIR / "paper_b_env4.toml",
                                              ["seed=3"]).to_dict()
    assert by_name.source == str(SCENARIOS_DIR / "paper_b_env4.toml")
    assert load_scenario("failures/gnron").name == "gnron"
    # a file of that name in the working folder wins
    (tmp_path / "paper_b_env4").write_text(
        (SCENARIOS_DIR / "paper_b_env1.toml").read_text(encoding="utf-8"))
    assert load_scenario("paper_b_env4").name == "paper-b-env1" != shipped.name
    assert resolve_scenario_path("paper_b_env4") == "paper_b_env4"
    # only names: a path with .toml is a file's, and none is made up
    for text in ("paper_b_env1.toml", "../scenarios/paper_b_env1", "/paper_b_env1", ""):
        assert shipped_scenario(text) is None
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper_b_env1.toml")
    assert str(info.value) == "paper_b_env1.toml: expected an existing scenario file, got no " \
        "such file"
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper_b_evn1")
    assert str(info.value) == "paper_b_evn1: expected an existing scenario file, got no such " \
        "file, nor a shipped scenario of that name (did you mean 'paper_b_env1'?)"
