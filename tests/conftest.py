"""Shared fixtures: compiled worlds are cached per test session (compiling is the slow part)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

pytest_plugins = ["pytester"]


@pytest.fixture(scope="session")
def empty_world():
    """The ddmr_xl430 robot on an empty floor."""
    from apf_mj.scene import build_world

    return build_world("ddmr_xl430")
