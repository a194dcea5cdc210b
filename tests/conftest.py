"""Shared fixtures: compiled worlds are cached per test session (compiling is the slow part)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

pytest_plugins = ["pytester"]

# CI replays the same generated cases every run (a failure there is reproducible and cannot
# come and go with the seed); developers' runs explore new cases each time.
from hypothesis import settings as _hypothesis_settings  # noqa: E402

_hypothesis_settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    _hypothesis_settings.load_profile("ci")


_WHEEL_BUILD = pytest.StashKey[dict]()


def pytest_collection_finish(session):
    """Start the wheel's build in the background once tests/test_wheel.py is collected
    (tests/wheel_build.py says why)."""
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    if not any(item.nodeid.startswith("tests/test_wheel.py") for item in session.items):
        return
    here = Path(__file__).resolve().parent
    workdir = Path(tempfile.mkdtemp(prefix="apf-mj-wheel-"))
    log = open(workdir / "build.log", "w")  # noqa: SIM115 - closed at the end of the session
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    process = subprocess.Popen([sys.executable, str(here / "wheel_build.py"), str(workdir)],
                               stdout=log, stderr=subprocess.STDOUT, env=env)
    session.config.stash[_WHEEL_BUILD] = {"process": process, "workdir": workdir, "log": log}


def pytest_unconfigure(config):
    import shutil

    build = config.stash.get(_WHEEL_BUILD, None)
    if build is None:
        return
    if build["process"].poll() is None:
        build["process"].kill()
        build["process"].wait()
    build["log"].close()
    shutil.rmtree(build["workdir"], ignore_errors=True)


@pytest.fixture(scope="session")
def wheel_build(request, tmp_path_factory):
    """The folder of the built and installed wheel (``dist/``, ``env/``): the background
    build's, waited for, or one made now."""
    import json
    import sys
    from pathlib import Path

    build = request.config.stash.get(_WHEEL_BUILD, None)
    if build is None:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from wheel_build import build as build_now

        workdir = tmp_path_factory.mktemp("wheel")
        status = build_now(workdir)
    else:
        build["process"].wait(timeout=2400)
        workdir = build["workdir"]
        status = json.loads((workdir / "done.json").read_text())
    assert status["ok"], status["error"]
    return workdir


@pytest.fixture(scope="session")
def empty_world():
    """The ddmr_xl430 robot on an empty floor."""
    from apf_mj.sim.scene import build_world

    return build_world("ddmr_xl430")


@pytest.fixture(scope="session")
def shipped_figures():
    """The figures of every shipped scenario, seeds 0-1 (tools/record_golden.py), as JSON has
    them: run once per session, for tests/test_golden.py and test_compiled_interpreted.py."""
    import importlib.util
    import json
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "tools" / "record_golden.py"
    spec = importlib.util.spec_from_file_location("record_golden", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return json.loads(json.dumps(module.record()))
