"""Builds the compiled closed loop (``apf_mj._cloop``); everything else is in pyproject.toml.

The extension is optional: without a C compiler, Cython or MuJoCo's headers the package
installs without it and runs the interpreted loop, with the same results (see
``apf_mj.compiled``).
"""

import importlib.util
import os
import sys

from setuptools import Extension, setup


def _mujoco_include() -> str | None:
    spec = importlib.util.find_spec("mujoco")
    if spec is None or spec.origin is None:
        return None
    path = os.path.join(os.path.dirname(spec.origin), "include")
    return path if os.path.isfile(os.path.join(path, "mujoco", "mujoco.h")) else None


def _extensions() -> list:
    include = _mujoco_include()
    if include is None:
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:  # a build without isolation and without Cython: no extension
        return []

    # the loop must round like the interpreter: no fused multiply-add contractions, no
    # fast-math (apf_mj/_cloop.pyx)
    args = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off", "-fno-fast-math"]
    ext = Extension(
        "apf_mj._cloop", ["apf_mj/_cloop.pyx"], include_dirs=[include],
        extra_compile_args=args, optional=True,
    )
    built = cythonize([ext], language_level=3, quiet=True)
    for extension in built:  # cythonize drops the flag
        extension.optional = True
    return built


setup(ext_modules=_extensions())
