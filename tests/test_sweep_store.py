"""apf_mj.experiments.sweep.store: results.jsonl lines, sweep.json, and what a resumed sweep
keeps."""

from __future__ import annotations

import errno
import json
import os
import warnings

import pytest
from sweep_helpers import ENV1, GRID, SEEDS, SHORT

from apf_mj.errors import OutputWriteError, ResumeWarning, SweepError
from apf_mj.experiments.scenario import load_scenario
from apf_mj.experiments.sweep import store
from apf_mj.sim.summary import SUMMARY_KEYS


@pytest.fixture(scope="module")
def base():
    return load_scenario(ENV1, SHORT)


def _summary(**figures) -> dict:
    """A summary with every contract key (None where not given)."""
    return {**dict.fromkeys(SUMMARY_KEYS), "passed": True, "final_goal_error_m": 0.05,
            **figures}


def _row(cell: dict, seed: int, error: str | None = None) -> dict:
    summary = None if error else _summary()
    return {"cell": cell, "seed": seed, "summary": summary, "error": error, "wall_time_s": 0.1,
            "worker": None}


def test_rows_are_one_line_each_and_partial_or_corrupt_lines_are_dropped(tmp_path):
    path = tmp_path / store.RESULTS_FILE
    writer = store.RowWriter(path)
    for seed in range(3):
        writer.write(_row({"k": 1.0}, seed))
    writer.close()
    data = path.read_bytes()
    assert data.count(b"\n") == 3 and data.endswith(b"\n")
    rows, dirty, dropped = store.read_rows(path)
    assert [r["seed"] for r in rows] == [0, 1, 2] and not dirty and dropped == {}
    # a truncated last line, a corrupt line, a row without summary or error, a repeated run,
    # a line without its run's identity
    lines = data.splitlines(keepends=True)
    broken = b"".join([lines[0], b"{not json\n", b'{"cell": {}, "seed": 5}\n', lines[1],
                       lines[0], b'{"seed": 7, "summary": null, "error": "x"}\n', b"[1]\n",
                       lines[2][: len(lines[2]) // 2]])
    path.write_bytes(broken)
    rows, dirty, dropped = store.read_rows(path)
    assert [r["seed"] for r in rows] == [0, 1] and dirty
    assert dropped == {"corrupt": 3, "schema": 1, "repeated": 1, "no_key": 1}
    assert store.read_rows(tmp_path / "missing.jsonl") == ([], False, {})
    # a whole last line without its newline is kept, the file rewritten
    path.write_bytes(lines[0].rstrip(b"\n"))
    assert store.read_rows(path) == ([json.loads(lines[0])], True, {})


@pytest.mark.parametrize(("summary", "error", "problem"), [
    (_summary(), None, None),
    (None, "RuntimeError: boom (at x.py:1 in f)", None),
    (None, "worker crashed (exit code -9)", None),  # redone, but of the schema
    ({}, None, "schema"),  # the row that made every rerun die with KeyError in the table
    ({k: None for k in SUMMARY_KEYS[:-1]}, None, "schema"),  # one contract key short
    (_summary(), "RuntimeError: boom", "schema"),  # both
    (None, None, "schema"),  # neither
    (None, "  ", "schema"),  # no error text
    ([1, 2], None, "schema"),
    ("summary", None, "schema"),
])
def test_a_row_holds_a_whole_summary_or_an_error_text(summary, error, problem):
    assert store.row_problem({"summary": summary, "error": error}) == problem


def test_a_resume_says_how_many_lines_it_dropped_and_why(base, tmp_path):
    out = tmp_path / "sweep"
    spec = store.definition(base, {"k": [1]}, [0, 1, 2], ENV1)
    _, _, writer = store.open_results(out, spec)
    writer.write(_row({"k": 1}, 0))
    writer.write({**_row({"k": 1}, 1), "summary": {}})
    writer.close()
    with (out / store.RESULTS_FILE).open("ab") as f:
        f.write(b'{"cell": {"k": 1}, "seed": 2, "summ')  # killed while writing
    with pytest.warns(ResumeWarning) as caught:
        _, rows, writer = store.open_results(out, spec)
    writer.close()
    assert [r["seed"] for r in rows] == [0]
    (message,) = [str(w.message) for w in caught]
    assert message == (f"{out / store.RESULTS_FILE}: 2 lines dropped: 1 not of the row schema "
                       "(a summary without every contract key, or no error text), 1 corrupt or "
                       "cut short; the runs missing are run again")
    assert "\n" not in message
    assert len((out / store.RESULTS_FILE).read_text().splitlines()) == 1  # the file repaired
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a clean file resumes without a word
        store.open_results(out, spec)[2].close()


def test_a_refused_write_leaves_no_part_of_its_line(tmp_path, monkeypatch):
    path = tmp_path / store.RESULTS_FILE
    writer = store.RowWriter(path)
    writer.write(_row({"k": 1}, 0))
    before = path.read_bytes()
    real_write = os.write

    def disk_full(fd, data):
        if fd != writer._fd:
            return real_write(fd, data)
        real_write(fd, bytes(data)[:40])  # part of the line made it, then the disk was full
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", disk_full)
    with pytest.raises(OutputWriteError) as caught:
        writer.write(_row({"k": 1}, 1))
    monkeypatch.undo()
    writer.close()
    assert str(caught.value) == f"cannot write {path}: No space left on device"
    assert caught.value.errno == errno.ENOSPC and caught.value.path == str(path)
    assert path.read_bytes() == before
    assert store.read_rows(path) == ([_row({"k": 1}, 0)], False, {})


def test_a_run_is_known_by_its_cell_and_seed():
    assert store.row_key({"a": 1, "b": 2.0}, 3) == store.row_key({"b": 2.0, "a": 1}, 3)
    assert store.row_key({"a": 1}, 3) != store.row_key({"a": 1.0}, 3)
    assert store.row_key({"a": 1}, 3) != store.row_key({"a": 1}, 4)


def test_the_definition_records_the_sweep_and_its_controller(base):
    spec = store.definition(base, GRID, SEEDS, ENV1, "my_pkg.laws:Law")
    assert spec["scenario_path"] == ENV1 and spec["grid"] == GRID and spec["seeds"] == SEEDS
    assert spec["controller"] == "my_pkg.laws:Law"
    assert spec["scenario"]["duration_s"] == 8.0
    assert store.definition(base, {}, [0], None)["controller"] is None
    assert store.definition(base, {}, [0], None)["scenario_path"] == base.source


def test_a_folder_of_another_sweep_is_refused(base, tmp_path):
    spec = store.definition(base, GRID, SEEDS, ENV1)
    store.check_definition(tmp_path / "new", spec)  # a new folder is fine
    out = tmp_path / "old"
    out.mkdir()
    (out / store.DEFINITION_FILE).write_text(json.dumps(spec))
    store.check_definition(out, spec)  # the same sweep resumes
    for other, part in [
        (store.definition(base, {"controller.k_att": [0.5]}, SEEDS, ENV1), "grid"),
        (store.definition(base, GRID, [0], ENV1), "seeds"),
        (store.definition(base.replace(["duration_s=9"]), GRID, SEEDS, ENV1), "scenario"),
        (store.definition(base, GRID, SEEDS, ENV1, "pkg:Law"), "controller"),
    ]:
        with pytest.raises(SweepError, match=f"its '{part}' entry differs"):
            store.check_definition(out, other)
    # a definition written before controllers were recorded is the default controller's
    old = {k: v for k, v in spec.items() if k != "controller"}
    (out / store.DEFINITION_FILE).write_text(json.dumps(old))
    store.check_definition(out, spec)


def test_a_folder_that_is_not_of_one_sweep_is_refused(base, tmp_path):
    spec = store.definition(base, GRID, SEEDS, ENV1)
    (tmp_path / "file").write_text("")
    with pytest.raises(SweepError, match="expected a folder"):
        store.check_definition(tmp_path / "file", spec)
    (tmp_path / "rows").mkdir()
    (tmp_path / "rows" / store.RESULTS_FILE).write_text("")
    with pytest.raises(SweepError, match="without sweep.json"):
        store.check_definition(tmp_path / "rows", spec)
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / store.DEFINITION_FILE).write_text("{")
    with pytest.raises(SweepError, match="readable"):
        store.check_definition(tmp_path / "bad", spec)


def test_resuming_keeps_finished_and_failed_runs_and_redoes_crashed_ones(base, tmp_path):
    out = tmp_path / "sweep"
    spec = store.definition(base, {"k": [1]}, [0, 1, 2, 3], ENV1)
    out_dir, rows, writer = store.open_results(out, spec)
    assert rows == [] and json.loads((out / store.DEFINITION_FILE).read_text()) == spec
    writer.write(_row({"k": 1}, 0))
    writer.write(_row({"k": 1}, 1, error="RuntimeError: boom (at x.py:1 in f)"))
    writer.write(_row({"k": 1}, 2, error="worker crashed (exit code -9)"))
    writer.close()
    with (out / store.RESULTS_FILE).open("ab") as f:
        f.write(b'{"cell": {"k": 1}, "seed": 3, "summ')  # killed while writing
    with pytest.warns(ResumeWarning, match="1 line dropped: 1 corrupt or cut short"):
        out_dir, rows, writer = store.open_results(out, spec)
    writer.close()
    assert out_dir == out
    assert [r["seed"] for r in rows] == [0, 1]
    lines = (out / store.RESULTS_FILE).read_text().splitlines()
    assert [json.loads(line)["seed"] for line in lines] == [0, 1]


def test_a_row_with_an_empty_summary_is_redone_and_told_in_one_line(tmp_path, capsys):
    """Such a row was trusted, and every rerun then died with a KeyError building the table."""
    from apf_mj.cli import main

    out = tmp_path / "sweep"
    argv = ["sweep", ENV1, "--set", "duration_s=1", "--seeds", "0-1", "--workers", "1",
            "--quiet", "--out", str(out)]
    assert main(argv) == 0
    results = out / store.RESULTS_FILE
    good, other = results.read_text().splitlines()
    emptied = json.dumps({**json.loads(other), "summary": {}})
    results.write_text(f"{good}\n{emptied}\n{good[:40]}")  # and a line cut short
    capsys.readouterr()
    assert main(argv) == 0
    captured = capsys.readouterr()
    assert captured.err.splitlines() == [
        f"warning: {results}: 2 lines dropped: 1 not of the row schema (a summary without every "
        "contract key, or no error text), 1 corrupt or cut short; the runs missing are run again"]
    assert "2 runs, " in captured.out and "success" in captured.out  # the table
    rows = [json.loads(line) for line in results.read_text().splitlines()]
    assert [r["seed"] for r in rows] == [0, 1]
    assert all(set(r["summary"]) == set(SUMMARY_KEYS) for r in rows)
