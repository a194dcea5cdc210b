"""Build the repository's wheel and install it into a fresh virtual environment, for
tests/test_wheel.py: ``python tests/wheel_build.py WORKDIR`` writes ``WORKDIR/dist/*.whl``,
``WORKDIR/env`` and, last, ``WORKDIR/done.json`` (``{"ok": ..., "error": ...}``).

The conftest starts it in the background, at a low priority, as soon as the wheel test is
collected: the build is mostly the C compiler, which then runs while the rest of the suite
(mostly one core of Python) does, instead of after it. Run alone, the test builds inline.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import venv
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def clean_env() -> dict[str, str]:
    """The environment of the wheel's commands: no PYTHONPATH or virtual environment of ours."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["MUJOCO_GL"] = "egl"
    return env


def _run(args: list[str], cwd: Path, timeout: float) -> None:
    out = subprocess.run(args, cwd=cwd, env=clean_env(), capture_output=True, text=True,
                         timeout=timeout)
    if out.returncode != 0:
        raise RuntimeError(f"{args}: {out.stdout[-2000:]}\n{out.stderr[-4000:]}")


def build(workdir: Path) -> dict:
    """The wheel built and installed under ``workdir``; what ``done.json`` holds."""
    workdir.mkdir(parents=True, exist_ok=True)
    try:
        _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
              str(workdir / "dist"), str(REPO)], workdir, 1200)
        wheel = next((workdir / "dist").glob("apf_mj-*.whl"))
        env_dir = workdir / "env"
        venv.create(env_dir, with_pip=True)
        bin_dir = env_dir / ("Scripts" if os.name == "nt" else "bin")
        _run([str(bin_dir / "python"), "-m", "pip", "install", "-q", str(wheel)], workdir,
             1200)
        status = {"ok": True, "error": None}
    except Exception as err:  # the test reports it
        status = {"ok": False, "error": f"{type(err).__name__}: {err}"}
    (workdir / "done.json").write_text(json.dumps(status))
    return status


if __name__ == "__main__":
    if hasattr(os, "nice"):
        os.nice(10)  # the suite's own tests come first; the compiler takes what is left
    build(Path(sys.argv[1]))
