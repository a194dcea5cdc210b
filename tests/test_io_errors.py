"""Outputs the system cannot write (a full disk, a folder made read-only or removed meanwhile):
``apf-mj run``, ``sweep`` and ``benchmark`` say so in one line naming the file and the cause,
exit with status 74 and no traceback, keep what was complete, and a sweep or a benchmark
resumes once the fault is gone. The faults are made in-process (writes sent to /dev/full, whose
writes fail with ENOSPC, or an ``OSError`` raised where the file is opened); as root, one test
also fills a real tiny tmpfs."""

from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import uuid
from pathlib import Path

import pytest

from apf_mj import io as apf_io
from apf_mj.cli import EXIT_IO, main
from apf_mj.experiments.sweep import store
from apf_mj.lock import LOCK_FILE
from apf_mj.sim.summary import SUMMARY_KEYS

ROOT = Path(__file__).resolve().parents[1]
ENV1 = str(ROOT / "scenarios" / "paper_b_env1.toml")
FULL = "No space left on device"

needs_dev_full = pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")


def _dev_full() -> int:
    return os.open("/dev/full", os.O_WRONLY)


@pytest.fixture
def fault(monkeypatch, tmp_path_factory):
    """``fault(name, kind)``: the atomic writes of files called ``name`` fail: ``"full"`` (the
    bytes go to /dev/full), ``"readonly"`` (EROFS on opening) or ``"vanished"`` (the folder is
    removed just before); ``fault(None)`` lifts it."""
    real = apf_io.temporary_file
    spare = tmp_path_factory.mktemp("spare")

    def arm(name: str | None, kind: str = "full") -> None:
        if name is None:
            monkeypatch.setattr(apf_io, "temporary_file", real)
            return

        def temporary_file(target: Path) -> tuple[int, str]:
            if target.name != name:
                return real(target)
            if kind == "readonly":
                raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(target))
            if kind == "vanished":
                shutil.rmtree(target.parent)
                return real(target)
            dummy = spare / uuid.uuid4().hex  # what atomic_file removes after the failure
            dummy.touch()
            return _dev_full(), str(dummy)

        monkeypatch.setattr(apf_io, "temporary_file", temporary_file)

    yield arm
    monkeypatch.undo()


class _FullAfter(store.RowWriter):
    """The results file of a disk that fills up after ``ROOM`` rows."""

    ROOM = 2

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self._left = self.ROOM

    def write(self, row) -> None:
        if self._left == 0 and self._fd >= 0:
            os.close(self._fd)
            self._fd = _dev_full()
        self._left -= 1
        super().write(row)


def _one_error_line(capsys, caplog) -> str:
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    assert [r for r in caplog.records if r.name.startswith("foxglove")] == []
    assert lines[0].startswith("error: ")
    return lines[0]


@needs_dev_full
@pytest.mark.parametrize(("name", "kind", "cause"), [
    ("run.mcap", "full", FULL),
    ("plots.png", "readonly", "Read-only file system"),
    ("run.mcap", "vanished", "No such file or directory"),
])
def test_a_run_whose_artefact_cannot_be_written_says_which_in_one_line(
        tmp_path, capsys, caplog, fault, name, kind, cause):
    out = tmp_path / "run"
    fault(name, kind)
    other = "--no-plot" if name == "run.mcap" else "--no-mcap"  # the other artefact, not timed
    assert main(["run", ENV1, "--set", "duration_s=1", other, "--out", str(out)]) == EXIT_IO
    line = _one_error_line(capsys, caplog)
    assert line == (f"error: cannot write {out / name}: {cause} (summary.json and model.xml "
                    "are written)")
    assert capsys.readouterr().out == ""  # no verdict that the outputs do not back
    if kind != "vanished":
        assert set(json.loads((out / "summary.json").read_text())) == set(SUMMARY_KEYS)
        left = {p.name for p in out.iterdir()}
        assert name not in left and LOCK_FILE not in left and "model.xml" in left
        assert not [p for p in left if p.endswith(".tmp")]


@needs_dev_full
def test_a_run_whose_summary_cannot_be_written_writes_nothing(tmp_path, capsys, caplog, fault):
    out = tmp_path / "run"
    fault("summary.json")
    assert main(["run", ENV1, "--set", "duration_s=1", "--no-plot", "--out", str(out)]) == EXIT_IO
    assert _one_error_line(capsys, caplog) == f"error: cannot write {out / 'summary.json'}: {FULL}"
    assert list(out.iterdir()) == []


def _sweep(out: Path) -> list[str]:
    return ["sweep", ENV1, "--set", "duration_s=1", "--seeds", "0-3", "--workers", "1",
            "--quiet", "--out", str(out)]


@needs_dev_full
def test_a_sweep_stops_at_the_first_row_it_cannot_write_and_resumes(
        tmp_path, capsys, caplog, monkeypatch):
    out = tmp_path / "sweep"
    results = out / store.RESULTS_FILE
    monkeypatch.setattr(store, "RowWriter", _FullAfter)
    assert main(_sweep(out)) == EXIT_IO
    assert _one_error_line(capsys, caplog) == (
        f"error: cannot write {results}: {FULL} (the finished runs are kept; the same command "
        "resumes)")
    assert capsys.readouterr().out == ""  # no table
    lines = results.read_bytes().split(b"\n")
    assert lines[-1] == b"" and len(lines) == _FullAfter.ROOM + 1  # whole rows only
    assert not (out / "sweep.png").exists()
    monkeypatch.undo()  # space again
    assert main(_sweep(out)) == 0
    seeds = [json.loads(line)["seed"] for line in results.read_text().splitlines()]
    assert sorted(seeds) == [0, 1, 2, 3]
    assert capsys.readouterr().err == ""  # nothing dropped: the file was left whole
    assert (out / "sweep.png").exists()


@needs_dev_full
def test_a_benchmark_that_cannot_write_its_table_keeps_its_runs_and_resumes(
        tmp_path, capsys, caplog, fault):
    family = tmp_path / "tiny"
    family.mkdir()
    text = Path(ENV1).read_text().replace("duration_s = 120.0", "duration_s = 1.0")
    assert "duration_s = 1.0" in text
    (family / "env1.toml").write_text(text)
    out = tmp_path / "bench"
    argv = ["benchmark", str(family), "--controllers", "apf_force", "--worlds", "1", "--seeds",
            "0,1", "--stills", "0", "--workers", "1", "--quiet", "--out", str(out)]
    fault("leaderboard.md")
    assert main(argv) == EXIT_IO
    assert _one_error_line(capsys, caplog) == (
        f"error: cannot write {out / 'leaderboard.md'}: {FULL} (the finished runs are kept; "
        "the same command resumes)")
    rows = (out / store.RESULTS_FILE).read_text()
    assert len(rows.splitlines()) == 2 and not (out / "leaderboard.md").exists()
    fault(None)  # space again
    assert main(argv) == 0
    assert (out / store.RESULTS_FILE).read_text() == rows  # resumed: no run again
    assert (out / "leaderboard.md").exists()


@pytest.fixture
def tiny_tmpfs(tmp_path):
    """A real tmpfs of 48 KiB (root only; skipped where it cannot be mounted)."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    point = tmp_path / "tmpfs"
    point.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=48k", "tmpfs", str(point)],
                             capture_output=True)
    if mounted.returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield point
    finally:
        subprocess.run(["umount", "-l", str(point)], check=False)


def test_a_real_full_disk_stops_a_sweep_and_a_run_and_the_sweep_resumes(
        tiny_tmpfs, capsys, caplog):
    out = tiny_tmpfs / "sweep"
    argv = ["sweep", ENV1, "--set", "duration_s=1", "--seeds", "0-23", "--workers", "1",
            "--quiet", "--out", str(out)]
    assert main(argv) == EXIT_IO
    line = _one_error_line(capsys, caplog)
    assert line.startswith(f"error: cannot write {out}") and FULL in line
    data = (out / store.RESULTS_FILE).read_bytes()
    assert data.endswith(b"\n") and all(json.loads(r) for r in data.splitlines())
    kept = len(data.splitlines())
    assert 0 < kept < 24
    run = tiny_tmpfs / "run"
    assert main(["run", ENV1, "--set", "duration_s=1", "--no-plot", "--out", str(run)]) == EXIT_IO
    assert FULL in _one_error_line(capsys, caplog)
    shutil.rmtree(run)
    subprocess.run(["mount", "-o", "remount,size=4m", str(tiny_tmpfs)], check=True)
    assert main(argv) == 0
    seeds = [json.loads(r)["seed"] for r in (out / store.RESULTS_FILE).read_text().splitlines()]
    assert sorted(seeds) == list(range(24))
