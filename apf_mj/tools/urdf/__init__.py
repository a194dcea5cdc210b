"""``apf-mj robot import``: a robot's URDF (as ``xacro`` leaves it) made into a robot file of
the robot contract, through MuJoCo's own URDF compiler and MjSpec edits.

:func:`import_urdf` (:mod:`.build`) is the whole of it; :mod:`.source` reads the URDF,
:mod:`.meshes` resolves its ``package://`` meshes, :mod:`.layout` finds its wheels, casters,
IMU and scan links, :mod:`.motor` gives the wheels their servo and :mod:`.skid` chains a
skid-steer's wheels. ``docs/robots.md`` (From a URDF) is the user's guide.
"""

from __future__ import annotations

from apf_mj.tools.urdf.build import UrdfImport, import_urdf

__all__ = ["UrdfImport", "import_urdf"]
