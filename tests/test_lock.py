"""apf_mj.lock: one writer per output folder. A second block on a folder in use is refused with
the holder's pid, a killed holder never blocks a rerun (nor do the workers it leaves behind),
and two sweeps started into one folder run once between them."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from apf_mj.cli import EXIT_USAGE, main
from apf_mj.errors import FolderInUseError, OutputError
from apf_mj.lock import LOCK_FILE, output_lock

ROOT = Path(__file__).resolve().parents[1]
ENV1 = str(ROOT / "scenarios" / "paper_b_env1.toml")

#: A controller that takes its time to start (so a sweep holds its folder long enough to be
#: seen holding it), then stands still.
SLOW_LAW = '''
import time
from apf_mj import Command

class Slow:
    def reset(self, task):
        time.sleep(0.3)

    def step(self, obs):
        return Command(v_mps=0.0, omega_radps=0.0)
'''


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), *sys.path])}


def _wait_for(predicate, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)


def _holder(out: Path) -> int | None:
    try:
        return int((out / LOCK_FILE).read_text())
    except (OSError, ValueError):
        return None


def _keys(out: Path) -> list[tuple[str, int]]:
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    return [(json.dumps(r["cell"], sort_keys=True), r["seed"]) for r in rows]


def test_a_folder_in_use_is_refused_with_its_holders_pid(tmp_path):
    out = tmp_path / "out"
    with output_lock(out) as held:
        assert held == out and out.is_dir()
        assert _holder(out) == os.getpid()
        with pytest.raises(FolderInUseError) as caught:  # not re-entrant
            with output_lock(out):
                pass
        assert caught.value.pid == os.getpid() and caught.value.param == "out"
        assert str(caught.value) == (
            f"out: {out}: expected a folder no other command is writing, got one in use by "
            f"another apf-mj command (pid {os.getpid()}); wait for it to end or use another out")
        assert caught.value.worded({"out": "--out"}).startswith(f"--out {out}: expected")
        refused: list[BaseException] = []

        def other() -> None:
            try:
                with output_lock(out, param="folder"):
                    pass
            except FolderInUseError as error:
                refused.append(error)

        thread = threading.Thread(target=other)
        thread.start()
        thread.join()
        assert len(refused) == 1 and str(refused[0]).startswith("folder: ")
    assert list(out.iterdir()) == []  # the lock file goes with the lock
    with output_lock(out):
        pass
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match="expected a folder"):
        with output_lock(tmp_path / "file"):
            pass


def test_a_killed_holder_never_blocks_even_with_its_workers_alive(tmp_path):
    """kill -9 leaves the lock file, without a lock: the kernel released it. The holder's forked
    worker lives on, and has closed its copy of the lock as it started."""
    out = tmp_path / "out"
    code = f"""
import multiprocessing, os, sys, time
from apf_mj.lock import output_lock

def worker():
    open({str(tmp_path / "ready")!r}, "w").close()  # after the fork hook has closed the lock
    time.sleep(60)

with output_lock({str(out)!r}):
    child = multiprocessing.get_context("fork").Process(target=worker, daemon=True)
    child.start()
    print(child.pid, flush=True)
    time.sleep(60)
"""
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                            env=_env())
    child = int(proc.stdout.readline())
    try:
        deadline = time.monotonic() + 30.0  # the child runs when the scheduler lets it
        while not (tmp_path / "ready").exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert (tmp_path / "ready").exists()
        assert _holder(out) == proc.pid
        with pytest.raises(FolderInUseError, match=f"pid {proc.pid}"):
            with output_lock(out):
                pass
        proc.kill()
        proc.wait()
        os.kill(child, 0)  # the worker is still there
        assert (out / LOCK_FILE).exists()
        with output_lock(out):
            assert _holder(out) == os.getpid()
    finally:
        proc.kill()
        proc.wait()
        os.kill(child, signal.SIGKILL)


def _sweep_argv(out: Path, law: Path, seeds: str = "0-1", workers: str = "1") -> list[str]:
    return ["sweep", ENV1, "--set", "duration_s=1", "--seeds", seeds, "--workers", workers,
            "--controller", f"{law}:Slow", "--quiet", "--out", str(out)]


def test_two_sweeps_into_one_folder_one_runs_the_other_exits_2(tmp_path, capsys):
    law = tmp_path / "slow.py"
    law.write_text(SLOW_LAW)
    out = tmp_path / "sweep"
    argv = _sweep_argv(out, law)
    first = subprocess.Popen([sys.executable, "-m", "apf_mj.cli", *argv], cwd=ROOT, env=_env(),
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: _holder(out) == first.pid or first.poll() is not None)
        assert main(argv) == EXIT_USAGE  # the same sweep, started while the first runs
        assert first.wait(timeout=60) == 0, first.stderr.read()
    finally:
        first.kill()
        first.wait()
    errors = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert errors == [f"error: --out {out}: expected a folder no other command is writing, got "
                      f"one in use by another apf-mj command (pid {first.pid}); wait for it to "
                      "end or use another --out"]
    keys = _keys(out)
    assert len(keys) == 2 and len(set(keys)) == 2  # each run once
    assert (out / "sweep.png").exists() and not (out / LOCK_FILE).exists()


def test_a_sweep_killed_with_kill_9_resumes_though_its_workers_live_on(tmp_path, capsys):
    law = tmp_path / "slow.py"
    law.write_text(SLOW_LAW)
    out = tmp_path / "sweep"
    argv = _sweep_argv(out, law, seeds="0-3", workers="2")
    results = out / "results.jsonl"
    first = subprocess.Popen([sys.executable, "-m", "apf_mj.cli", *argv], cwd=ROOT, env=_env(),
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_for(lambda: results.exists() and results.read_text().count("\n") >= 1)
    finally:
        first.kill()  # SIGKILL to the sweep's own process only: its workers are orphaned
        first.wait()
    done = results.read_text().count("\n")
    assert 1 <= done < 4
    workers = {json.loads(line)["worker"]["pid"] for line in results.read_text().splitlines()}
    assert main(argv) == 0
    keys = _keys(out)
    assert len(keys) == 4 and len(set(keys)) == 4
    assert "error" not in capsys.readouterr().err
    for pid in workers:  # the orphans end by themselves once they see their parent gone
        _wait_for(lambda pid=pid: not Path(f"/proc/{pid}").exists()
                  or "Z" in Path(f"/proc/{pid}/stat").read_text().split(")")[-1][:3], 10.0)


def test_every_api_that_writes_a_folder_refuses_one_in_use_writing_nothing(tmp_path):
    from apf_mj.experiments.benchmark import benchmark
    from apf_mj.experiments.runner import run_into
    from apf_mj.experiments.scenario import load_scenario
    from apf_mj.experiments.sweep import sweep

    family = tmp_path / "tiny"
    family.mkdir()
    (family / "env1.toml").write_text(
        Path(ENV1).read_text().replace("duration_s = 120.0", "duration_s = 1.0"))
    out = tmp_path / "held"
    scenario = load_scenario(ENV1, ["duration_s=1"])
    with output_lock(out):
        for write in (
            lambda: run_into(out, scenario),
            lambda: sweep(scenario, seeds=[0], out=out, workers=1),
            lambda: benchmark(str(family), "apf_force", worlds=1, seeds=[0], out=out,
                              workers=1, stills=0),
        ):
            with pytest.raises(FolderInUseError, match=f"pid {os.getpid()}"):
                write()
            assert [p.name for p in out.iterdir()] == [LOCK_FILE]
