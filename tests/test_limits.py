"""Limits on scenario input (apf_mj/experiments/scenario/limits.py): a file's size, nesting,
string and array lengths, each one line naming the file and the key, exit status 2, in a
moment; a RecursionError never escapes."""

from __future__ import annotations

import os
import string
import sys
import time

import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from apf_mj.cli import main
from apf_mj.control.keys import KeySpec
from apf_mj.errors import ScenarioError, SweepError
from apf_mj.experiments.scenario import load_scenario, parse_scenario, scenario_from_dict
from apf_mj.experiments.scenario.limits import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_ITEMS,
    MAX_NAME_CHARS,
    MAX_STRING_CHARS,
    LimitError,
    check_nesting,
    scan_nesting,
    toml_value,
)
from apf_mj.experiments.scenario.parse import parse_scalar
from apf_mj.experiments.sweep.grid import (
    MAX_CELLS,
    MAX_RUNS,
    MAX_SEEDS,
    check_runs,
    check_seeds,
    normalise_grid,
    parse_grid_arg,
    parse_seeds,
)

BASE = 'robot = "ddmr_xl430"\nduration_s = 0.2\n[goal]\nx_m = 1.0\ny_m = 0.0\n'
ENV1 = "scenarios/paper_b_env1.toml"
DEEP = 10_000


def _depth(value) -> int:
    """Levels of tables and arrays, the root table 1 (recursive: the test's own reference)."""
    if isinstance(value, dict):
        return 1 + max((_depth(v) for v in value.values()), default=0)
    if isinstance(value, list):
        return 1 + max((_depth(v) for v in value), default=0)
    return 0


def _nested_dict(levels: int) -> dict:
    doc: dict = {"x": 1}
    for _ in range(levels - 1):
        doc = {"a": doc}
    return doc


# --- the text's nesting, scanned ---


@pytest.mark.parametrize(
    ("text", "depth"),
    [
        ("a = 1\n", 1),
        ("[a]\nb = 1\n", 2),
        ("[a.b.c]\nd = 1\n", 4),
        ("[[a]]\nb = 1\n", 3),
        ("a.b.c = 1\n", 3),
        ("a = [1, [2, [3]]]\n", 4),
        ("a = {b = {c = [1]}}\n", 4),
        ("a = [{b = 1}, {c = {d = 2}}]\n", 4),
        ("[t]\nx = [\n  [1, 2],\n  [3, 4],\n]\n", 4),
        ('a = "[[[[{{{{"\n', 1),
        ("a = '[[[[.....'\n", 1),
        ('a = """\n[[[[\n{{{{ a.b.c = 1\n"""\n', 1),
        ("a = '''\n[[[[\n'''\n", 1),
        ('a = 1 # [[[[ {{{{ a.b.c.d\n', 1),
        ('"a.b.c.d" = 1\n', 1),
        ("['a.b'.'c.d']\nx = 1\n", 3),
        ('a = "\\"[[[["\n', 1),
        ('a = """x""""\nb = [1]\n', 2),
        ("a = 1.5e3\nb = 1979-05-27T07:32:00.999Z\n", 1),
        ("a = {}\nb = []\n", 2),
    ],
)
def test_the_scan_counts_the_levels_the_parser_makes(text, depth):
    import tomllib

    assert _depth(tomllib.loads(text)) == depth
    assert scan_nesting(text, depth) is None
    if depth > 1 and "[[" not in text:  # an array of tables may count one level short
        assert scan_nesting(text, depth - 1) is not None


def _keys():
    return st.text(string.ascii_letters + ".[]{}#=\"' ,\\", min_size=1, max_size=5)


_leaves = st.one_of(st.integers(), st.floats(allow_nan=False), st.booleans(),
                    st.text(string.printable + "\u00e9", max_size=8))
_docs = st.recursive(_leaves, lambda inner: st.lists(inner, max_size=3)
                     | st.dictionaries(_keys(), inner, max_size=3), max_leaves=20)


@settings(max_examples=60, deadline=None)
@given(doc=st.dictionaries(_keys(), _docs, max_size=4))
def test_the_scan_never_refuses_what_the_parser_reads_within_the_limit(doc):
    import tomllib

    text = tomli_w.dumps(doc)
    depth = _depth(tomllib.loads(text))
    assert scan_nesting(text, max(depth, 1)) is None


def test_a_long_dotted_key_is_stopped_before_the_parser_spends_minutes_on_it():
    text = ".".join(["a"] * 200_000) + " = 1\n"  # tomllib: quadratic, about an hour
    start = time.perf_counter()
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, "f.toml")
    assert time.perf_counter() - start < 2
    assert str(info.value).startswith("f.toml:1: a.a.a.")
    assert f"nested at most {MAX_DEPTH} levels deep" in str(info.value)


# --- the parsed document ---


def test_nesting_is_allowed_to_the_limit_and_refused_beyond_it_naming_the_key():
    check_nesting(_nested_dict(MAX_DEPTH))
    with pytest.raises(LimitError) as info:
        check_nesting(_nested_dict(MAX_DEPTH + 1))
    assert info.value.key == ".".join(["a"] * MAX_DEPTH)


@pytest.mark.parametrize("make", ["deep", "cycle", "shared"])
def test_a_dict_from_python_nested_without_end_is_one_error_not_a_recursion_error(make,
                                                                                monkeypatch):
    from apf_mj.experiments.scenario import limits

    monkeypatch.setattr(limits, "MAX_VALUES", 10_000)  # the same check, sooner
    if make == "deep":
        data = _nested_dict(DEEP)
    elif make == "cycle":
        data = {"name": "c"}
        data["goal"] = data
    else:  # the same list twice at each of 30 levels: 2**30 paths through 31 objects
        shared: list = [1]
        for _ in range(30):
            shared = [shared, shared]
        data = {"name": "s", "robot": "ddmr_xl430", "duration_s": 1.0, "x": shared}
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data, "d")
    assert "\n" not in str(info.value) and str(info.value).startswith("d: ")


def test_an_override_can_neither_nest_too_deep_nor_recurse():
    base = parse_scenario('name = "o"\n' + BASE, "f.toml")
    for text in ("." .join(["a"] * DEEP) + "=1", "start.x_m=" + "[" * DEEP + "]" * DEEP,
                 "start.x_m=" + "{a=" * DEEP + "1" + "}" * DEEP,
                 "controller.k_att=" + "[" * 40 + "]" * 40):
        with pytest.raises(ScenarioError) as info:
            base.replace([text])
        message = str(info.value)
        assert "\n" not in message and len(message) < 1000
        assert "(overrides: " in message
    with pytest.raises(LimitError):
        toml_value("[" * DEEP + "]" * DEEP)


def test_a_grid_value_nested_too_deep_is_a_sweep_error():
    with pytest.raises(SweepError, match="nested at most"):
        parse_grid_arg("controller.k_att=" + "[" * DEEP + "]" * DEEP)
    with pytest.raises(SweepError, match="nested at most"):
        normalise_grid({"controller.k_att": [_nested_dict(40)]})


# --- strings and arrays ---


def test_name_is_at_most_200_characters():
    ok = parse_scenario(f'name = "{"n" * MAX_NAME_CHARS}"\n' + BASE, "f.toml")
    assert len(ok.name) == MAX_NAME_CHARS
    with pytest.raises(ScenarioError) as info:
        parse_scenario(f'name = "{"n" * (MAX_NAME_CHARS + 1)}"\n' + BASE, "f.toml")
    assert str(info.value) == ("f.toml: name: expected a non-empty string of at most 200 "
                               "characters, got a string of 201 characters")


def test_any_other_string_and_the_controller_kind_are_bounded():
    with pytest.raises(ScenarioError, match="at most 1000 characters"):
        parse_scalar(str, KeySpec(doc=""), "s" * (MAX_STRING_CHARS + 1), ("k",), "f")
    kind = "m" * 5000 + ":C"
    with pytest.raises(ScenarioError) as info:
        parse_scenario('name = "k"\n' + BASE + f'[controller]\nkind = "{kind}"\n', "f.toml",
                       allow_import=True)
    assert str(info.value).startswith("f.toml: controller.kind: expected a controller kind of "
                                      "at most 1000 characters")


def test_a_long_unknown_key_is_quoted_short_and_quickly():
    key = "k" * 500_000
    start = time.perf_counter()
    with pytest.raises(ScenarioError) as info:
        parse_scenario(f'name = "u"\n{key} = 1\n' + BASE, "f.toml")
    assert time.perf_counter() - start < 2
    assert len(str(info.value)) < 600 and "unknown key 'kkk" in str(info.value)


def test_an_array_without_a_bound_of_its_own_is_bounded():
    seeds = ", ".join(str(i) for i in range(MAX_ITEMS + 1))
    with pytest.raises(ScenarioError) as info:
        parse_scenario('name = "a"\n' + BASE + f"[expect]\nseeds = [{seeds}]\n", "f.toml")
    assert str(info.value).endswith(f"(at most {MAX_ITEMS}), got {MAX_ITEMS + 1} items")


def test_too_many_obstacles_are_refused_before_any_is_read():
    obstacles = ", ".join(["{x_m = 'not even a number'}"] * 1001)
    with pytest.raises(ScenarioError) as info:
        parse_scenario('name = "o"\n' + BASE.replace("[goal]", f"obstacles = [{obstacles}]\n"
                                                    "[goal]"), "f.toml")
    assert "obstacles: expected an array of tables (at most 1000), got 1001 items" in str(
        info.value)


def test_seeds_cells_and_runs_are_counted_before_they_are_made():
    with pytest.raises(SweepError, match=f"at most {MAX_SEEDS} seeds"):
        parse_seeds("0-4294967295")
    with pytest.raises(SweepError, match=f"at most {MAX_SEEDS} seeds"):
        check_seeds(range(2**32))
    grid = {"a": list(range(1000)), "b": list(range(1000))}
    with pytest.raises(SweepError, match=f"at most {MAX_CELLS} cells"):
        check_runs(grid, [0])
    with pytest.raises(SweepError, match=f"at most {MAX_RUNS} runs"):
        check_runs({"a": list(range(1000))}, list(range(1001)))


# --- files, through the command line ---


def _run_exits_2_in_a_moment(tmp_path, capsys, path) -> str:
    start = time.perf_counter()
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err
    assert code == 2, err
    assert elapsed < 5, elapsed
    assert err.startswith(f"error: {path}") and err.count("\n") == 1 and len(err) < 1000
    assert not (tmp_path / "out").exists()
    return err


@pytest.mark.parametrize("how", ["tables", "arrays", "inline", "dotted"])
def test_a_file_nested_10000_levels_deep_exits_2_with_one_line(tmp_path, capsys, how):
    path = tmp_path / "deep.toml"
    if how == "tables":
        body = "[" + ".".join(["a"] * DEEP) + "]\nx = 1\n"
    elif how == "arrays":
        body = "x = " + "[" * DEEP + "]" * DEEP + "\n"
    elif how == "inline":
        body = "x = " + "{a = " * DEEP + "1" + "}" * DEEP + "\n"
    else:
        body = ".".join(["a"] * DEEP) + " = 1\n"
    path.write_text('name = "deep"\n' + body + BASE)
    err = _run_exits_2_in_a_moment(tmp_path, capsys, path)
    assert f"expected tables and arrays nested at most {MAX_DEPTH} levels deep" in err


def test_a_file_with_a_50_mb_name_exits_2_with_one_line(tmp_path, capsys):
    path = tmp_path / "name.toml"
    with open(path, "w") as handle:
        handle.write('name = "')
        handle.write("n" * (50 << 20))
        handle.write('"\n' + BASE)
    err = _run_exits_2_in_a_moment(tmp_path, capsys, path)
    assert f"at most {MAX_FILE_BYTES} bytes" in err


def test_a_name_below_the_file_limit_is_refused_as_a_name(tmp_path, capsys):
    path = tmp_path / "name.toml"
    path.write_text('name = "' + "n" * (MAX_FILE_BYTES - 1000) + '"\n' + BASE)
    err = _run_exits_2_in_a_moment(tmp_path, capsys, path)
    assert ": name: expected a non-empty string of at most 200 characters" in err


def test_a_100_mb_file_exits_2_with_one_line_before_it_is_read(tmp_path, capsys, monkeypatch):
    path = tmp_path / "big.toml"
    with open(path, "w") as handle:
        handle.write('name = "big"\n' + BASE + "# ")
        handle.truncate(100 << 20)  # sparse: no 100 MB written to the test's disk
    err = _run_exits_2_in_a_moment(tmp_path, capsys, path)
    assert "a file of 100.0 MiB" in err


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_a_file_of_no_size_that_never_ends_is_read_no_further_than_the_limit():
    start = time.perf_counter()
    with pytest.raises(ScenarioError, match=f"more than {MAX_FILE_BYTES} bytes"):
        load_scenario("/dev/zero")  # its stat says 0 bytes
    assert time.perf_counter() - start < 2


@pytest.mark.parametrize("flag", ["--set", "--grid"])
def test_overrides_and_grid_values_nested_10000_deep_exit_2(tmp_path, capsys, flag):
    value = "controller.k_att=" + "[" * DEEP + "]" * DEEP
    command = "run" if flag == "--set" else "sweep"
    start = time.perf_counter()
    code = main([command, ENV1, "--out", str(tmp_path / "out"), flag, value])
    err = capsys.readouterr().err
    assert code == 2 and time.perf_counter() - start < 5
    assert err.count("\n") == 1 and "nested at most" in err and len(err) < 1000
    assert not (tmp_path / "out").exists()


def test_a_folder_family_and_the_pytest_plugin_read_files_within_the_limits(tmp_path):
    from apf_mj.experiments.scenario.load import read_scenario_file
    from apf_mj.experiments.worlds.files import folder_worlds

    path = tmp_path / "deep.toml"
    path.write_text('name = "deep"\nx = ' + "[" * DEEP + "]" * DEEP + "\n" + BASE)
    with pytest.raises(ScenarioError, match="nested at most"):
        read_scenario_file(path)  # what the plugin collects with
    with pytest.raises(ScenarioError, match="nested at most"):
        folder_worlds(tmp_path)


def test_the_recursion_limit_is_never_what_stops_a_file():
    """Far below Python's recursion limit: what the parser or a deep copy could reach."""
    assert MAX_DEPTH * 4 < sys.getrecursionlimit()
