"""apf-mj: a physics-based testbed in MuJoCo for potential-field navigation of wheeled robots.

The main entry points::

    from apf_mj.scenario import load_scenario
    from apf_mj.runner import run_scenario
    result = run_scenario(load_scenario("scenarios/paper_b_env1.toml"))

    import apf_mj
    results = apf_mj.run_scenarios([...])   # many at once (batched only without the compiled loop)
    rows = apf_mj.sweep("scenarios/paper_b_env1.toml", grid={"controller.k_att": [0.5, 1, 2]},
                        seeds=range(5))   # a pandas DataFrame when pandas is installed

Submodules are imported on first use, so ``import apf_mj`` is cheap.
"""

from __future__ import annotations

import importlib
import os
from typing import Any

# Headless rendering through EGL unless the user chose otherwise; must precede MuJoCo's GL setup.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"

__all__ = ["__version__", "load_scenario", "run_scenario", "run_scenarios", "sweep", "drive"]

_LAZY = {
    "load_scenario": ("apf_mj.scenario", "load_scenario"),
    "run_scenario": ("apf_mj.runner", "run_scenario"),
    "run_scenarios": ("apf_mj.batch", "run_scenarios"),
    "drive": ("apf_mj.drive", "drive"),
}


def __getattr__(name: str) -> Any:
    if name == "sweep":
        # the module itself: calling it runs apf_mj.sweep.sweep(...)
        return importlib.import_module("apf_mj.sweep")
    if name in _LAZY:
        module, attr = _LAZY[name]
        return getattr(importlib.import_module(module), attr)
    raise AttributeError(f"module 'apf_mj' has no attribute {name!r}")
