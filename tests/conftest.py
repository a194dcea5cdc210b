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
