"""SIGTERM while the outputs are written (apf_mj/outputs/interrupts.py and the writers): the
run ends within a moment, exit status 130, and no output is left half-written."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import time

import pytest

from apf_mj import io as apf_io
from apf_mj.cli import main
from apf_mj.outputs import mcap_log, plots
from apf_mj.outputs.interrupts import held_interrupts

ENV1 = "scenarios/paper_b_env1.toml"


class _Interrupted(Exception):
    pass


def _raise(signum, frame):
    raise _Interrupted(signum)


@pytest.fixture
def sigterm_handler():
    """SIGTERM raises :class:`_Interrupted` during the test (never the default: it would end
    pytest), and its handler is put back afterwards."""
    old = signal.signal(signal.SIGTERM, _raise)
    yield
    signal.signal(signal.SIGTERM, old)


def test_signals_pass_until_held_then_wait_for_check(sigterm_handler):
    with pytest.raises(_Interrupted), held_interrupts():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1)  # the handler runs here: nothing held yet
    with held_interrupts() as held:
        held.hold()
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.05)
        with pytest.raises(_Interrupted):
            held.check()
        held.check()  # delivered once
    assert signal.getsignal(signal.SIGTERM) is _raise


def test_a_signal_held_is_delivered_at_the_end_of_the_block(sigterm_handler):
    reached = False
    with pytest.raises(_Interrupted), held_interrupts() as held:
        held.hold()
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.05)
        reached = True
    assert reached and signal.getsignal(signal.SIGTERM) is _raise


class _SignalOnWrite:
    """A stream that sends this process SIGTERM on its ``at``-th write (the signal's handler
    runs inside that write, as when it comes while a native writer calls Python)."""

    def __init__(self, raw, at: int) -> None:
        self.raw, self.at, self.writes = raw, at, 0
        self.sent_at: float | None = None

    def write(self, data):
        self.writes += 1
        if self.writes == self.at:
            self.sent_at = time.monotonic()
            os.kill(os.getpid(), signal.SIGTERM)
        return self.raw.write(data)

    def __getattr__(self, name):
        return getattr(self.raw, name)


def _sigterm_while_writing(module, at, monkeypatch, tmp_path, capsys, flags):
    streams: list[_SignalOnWrite] = []

    @contextlib.contextmanager
    def atomic_file(path, mode="wb"):
        with apf_io.atomic_file(path, mode) as handle:
            streams.append(_SignalOnWrite(handle, at))
            yield streams[-1]

    monkeypatch.setattr(module, "atomic_file", atomic_file)
    out = tmp_path / "out"
    code = main(["run", ENV1, "--out", str(out), "--set", "duration_s=0.3", *flags])
    ended = time.monotonic()
    err = capsys.readouterr().err
    assert streams and streams[0].sent_at is not None, "the signal was never sent"
    assert code == 130, err
    assert ended - streams[0].sent_at < 3
    assert "interrupted" in err and "Traceback" not in err and "Error" not in err
    assert sorted(p.name for p in out.iterdir()) == ["model.xml", "summary.json"]
    assert json.loads((out / "summary.json").read_text())["failure"]["code"] == "timeout"
    return err


@pytest.mark.parametrize("at", [1, 8, 16])
def test_sigterm_while_the_mcap_log_is_written_ends_the_run_and_removes_it(
        sigterm_handler, monkeypatch, tmp_path, capsys, at):
    """The Rust writer once swallowed the interrupt (an I/O error of its own, logged) and
    went on, or ended in a RuntimeError's traceback."""
    _sigterm_while_writing(mcap_log, at, monkeypatch, tmp_path, capsys, ["--no-plot"])


def test_sigterm_while_the_plots_are_written_ends_the_run_and_removes_them(
        sigterm_handler, monkeypatch, tmp_path, capsys):
    _sigterm_while_writing(plots, 1, monkeypatch, tmp_path, capsys, ["--no-mcap"])
