"""Compiles the hot modules with Cython (pure-Python mode); everything else is in pyproject.toml.

The modules listed in :data:`COMPILED` are ordinary Python files that Cython also compiles to
extension modules, which Python imports in their place. The compilation is optional: without a
C compiler or Cython the package installs and runs the same files interpreted, only slower.
"""

import os
import sys

from setuptools import Extension, setup

#: The closed loop and everything it calls every tick: one text each, run compiled or not.
COMPILED = (
    "apf_mj/sim/simulation.py",
    "apf_mj/sim/driver.py",
    "apf_mj/sim/command.py",
    "apf_mj/sim/monitors.py",
    "apf_mj/sim/recorder.py",
    "apf_mj/sim/sensors/suite.py",
    "apf_mj/control/interface.py",
    "apf_mj/control/fields.py",
    "apf_mj/sim/kinematics.py",
    "apf_mj/sim/odometry.py",
    "apf_mj/sim/actuators.py",
    "apf_mj/sim/metrics.py",
    "apf_mj/sim/motion.py",
    "apf_mj/sim/sensors/encoders.py",
    "apf_mj/sim/sensors/gyro.py",
    "apf_mj/sim/sensors/lidar.py",
    "apf_mj/control/perception.py",
    "apf_mj/control/navfield.py",
    "apf_mj/control/controllers/stop.py",
    "apf_mj/control/controllers/apf_force.py",
    "apf_mj/control/controllers/distance_vector.py",
    "apf_mj/control/controllers/apf_robust.py",
    "apf_mj/control/controllers/dwa.py",
)


def _extensions() -> list:
    try:
        from Cython.Build import cythonize
    except ImportError:  # a build without isolation and without Cython: interpreted
        return []
    args = [] if sys.platform == "win32" else ["-O2"]
    exts = [Extension(path[:-3].replace("/", "."), [path], extra_compile_args=args,
                      optional=True) for path in COMPILED]
    # translated in parallel too (apf_robust and dwa take the longest)
    built = cythonize(exts, language_level=3, quiet=True, nthreads=os.cpu_count() or 1,
                      compiler_directives={"binding": False, "embedsignature": True})
    for extension in built:  # cythonize drops the flag
        extension.optional = True
    return built


# the extensions compile in parallel, one per core
setup(ext_modules=_extensions(), options={"build_ext": {"parallel": os.cpu_count() or 1}})
