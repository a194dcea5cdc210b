"""A URDF file as the importer reads it: its links, its joints and the text MuJoCo's own URDF
compiler is given.

The URDF is read as ``xacro`` leaves it (a ``<robot>`` root, comments, ``<gazebo>``,
``<transmission>`` and ``<ros2_control>`` blocks, which MuJoCo ignores). The only change to it
before MuJoCo parses it is the ``<mujoco><compiler .../></mujoco>`` element MuJoCo reads from a
URDF, so that the visual geoms are kept (``discardvisual="false"``), mesh paths keep their
``package://`` URIs (``strippath="false"``, resolved by :mod:`.meshes`) and the links stay
bodies of their own (``fusestatic="false"``: their names are read back).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from apf_mj.errors import Argument, UsageError, Worded, one_line

__all__ = ["UrdfJoint", "UrdfSource", "read_urdf"]

#: The compiler settings MuJoCo is given inside the URDF (see the module).
_COMPILER = {"discardvisual": "false", "strippath": "false", "fusestatic": "false"}
#: Blocks of a URDF that are for other programs, removed before MuJoCo parses it.
_FOREIGN = ("gazebo", "transmission", "ros2_control")


@dataclass(frozen=True)
class UrdfJoint:
    """One ``<joint>`` of the URDF."""

    name: str
    type: str
    """``continuous``, ``revolute``, ``prismatic``, ``fixed``, ``floating`` or ``planar``."""
    parent: str
    child: str


@dataclass(frozen=True)
class UrdfSource:
    """A parsed URDF: what the importer needs of it besides MuJoCo's own reading."""

    path: Path
    shown: str
    """The file as messages name it (as given)."""
    name: str
    """The ``<robot name>``."""
    links: tuple[str, ...]
    joints: dict[str, UrdfJoint]
    text: str
    """The URDF text for MuJoCo (:func:`read_urdf`)."""

    @property
    def continuous(self) -> tuple[str, ...]:
        """The names of the continuous joints, in file order."""
        return tuple(j.name for j in self.joints.values() if j.type == "continuous")

    def error(self, template: str, **fields: str | Argument) -> UsageError:
        """The one-line error ``"<urdf>: <template>"``: the template's fields are ``fields``
        (what the user gave, inserted as is; an :class:`~apf_mj.errors.Argument` is an
        argument's name, ``left_wheel`` in Python, ``--left-wheel`` on the command line) or
        argument names (``{mesh_dir}``)."""
        return UsageError(Worded("{urdf_file}: " + template, urdf_file=one_line(self.shown),
                                 **{k: one_line(v) if isinstance(v, str) else v
                                    for k, v in fields.items()}))

    def joint_list(self, names: tuple[str, ...] | None = None) -> str:
        """``a, b, c`` (at most eight, then ``...``): the joints a message offers."""
        names = tuple(self.joints) if names is None else names
        shown = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
        return shown or "none"


def _error(shown: str, what: str) -> UsageError:
    return UsageError(one_line(f"{shown}: {what}"))


def read_urdf(path: str | os.PathLike[str]) -> UrdfSource:
    """Read the URDF file ``path``; a :class:`~apf_mj.errors.UsageError` naming it where it is
    missing or is not a URDF."""
    shown = os.fspath(path)
    file = Path(shown).expanduser()
    if not file.is_file():
        raise _error(shown, "expected a URDF file, got " + ("a folder" if file.is_dir()
                                                           else "no such file"))
    try:
        root = ET.parse(file).getroot()
    except ET.ParseError as err:
        raise _error(shown, f"expected a URDF file (XML), got {err}") from None
    except OSError as err:
        raise _error(shown, f"cannot read it: {err.strerror or err}") from None
    if root.tag != "robot":
        raise _error(shown, f"expected a URDF file (a <robot> root element), got <{root.tag}>")
    links = tuple(link.get("name", "") for link in root.findall("link"))
    joints: dict[str, UrdfJoint] = {}
    for joint in root.findall("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        name = joint.get("name", "")
        joints[name] = UrdfJoint(name, joint.get("type", ""),
                                 "" if parent is None else parent.get("link", ""),
                                 "" if child is None else child.get("link", ""))
    for tag in _FOREIGN:
        for element in root.findall(tag):
            root.remove(element)
    mujoco_element = root.find("mujoco")
    if mujoco_element is None:
        mujoco_element = ET.SubElement(root, "mujoco")
    compiler = mujoco_element.find("compiler")
    if compiler is None:
        compiler = ET.SubElement(mujoco_element, "compiler")
    for key, value in _COMPILER.items():
        compiler.set(key, value)
    return UrdfSource(path=file.resolve(), shown=shown, name=root.get("name") or file.stem,
                      links=links, joints=joints,
                      text=ET.tostring(root, encoding="unicode"))
