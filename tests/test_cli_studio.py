"""``apf-mj studio`` as a command: bad input, a port in use, Ctrl-C, where it binds."""

from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from apf_mj.cli import main
from apf_mj.studio.server import exposed

ROOT = Path(__file__).resolve().parents[1]


def test_a_missing_scenario_is_one_line_and_exit_2(capsys, tmp_path):
    assert main(["studio", str(tmp_path / "nope.toml"), "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nope.toml" in err and "Traceback" not in err
    assert main(["studio", "--no-browser"]) == 2
    assert "scenario" in capsys.readouterr().err


def test_a_bad_set_is_one_line_and_exit_2(capsys):
    assert main(["studio", "paper_b_env4", "--set", "controller.k_att=-1", "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert "--set controller.k_att=-1" in err and "expected a finite number > 0" in err


def test_a_port_in_use_is_one_line_and_exit_2(capsys, tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        out = tmp_path / "out"
        status = main(["studio", "paper_b_env4", "--port", str(port), "--no-browser",
                       "--workers", "1", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2
    assert err.startswith(f"error: --port {port}: cannot listen on 127.0.0.1:{port}")
    assert err.count("\n") == 1


def test_ctrl_c_ends_it_with_130_and_removes_its_temporary_folder():
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "apf_mj.cli", "studio", "paper_b_env4",
                             "--port", "0", "--no-browser", "--workers", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=ROOT)
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 120)
        assert ready, "the studio printed nothing in 120 s"
        line = proc.stdout.readline()
        assert line.startswith("apf-mj studio: http://127.0.0.1:"), line
        folder = Path(line.rsplit("files in ", 1)[1].rstrip(")\n"))
        assert folder.is_dir()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    assert "Traceback" not in err
    assert not folder.exists()


@pytest.mark.parametrize("host, want", [("127.0.0.1", False), ("localhost", False),
                                        ("::1", False), ("0.0.0.0", True),
                                        ("192.168.1.5", True), ("myhost", True)])
def test_which_hosts_expose_it(host, want):
    assert exposed(host) is want


def test_another_host_warns_once_it_listens(capsys, monkeypatch):
    from apf_mj.studio import server

    def serve(session, host, port, opened, on_ready):
        on_ready("http://0.0.0.0:1/")
        raise KeyboardInterrupt

    monkeypatch.setattr(server, "serve_studio", serve)
    assert main(["studio", "paper_b_env4", "--host", "0.0.0.0", "--no-browser",
                 "--workers", "1"]) == 130
    err = capsys.readouterr().err
    assert "warning: --host 0.0.0.0: the studio is reachable from other machines" in err


def test_a_host_that_is_not_this_machines_is_one_line_and_exit_2(capsys):
    assert main(["studio", "paper_b_env4", "--host", "192.0.2.1", "--port", "0",
                 "--no-browser", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --host 192.0.2.1: expected an address of this machine")
    assert err.count("\n") == 1
