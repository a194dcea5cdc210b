"""apf-mj: a physics-based testbed in MuJoCo for potential-field navigation of wheeled robots."""

from __future__ import annotations

import os

# Headless rendering through EGL unless the user chose otherwise; must precede MuJoCo's GL setup.
os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"

__all__ = ["__version__"]
