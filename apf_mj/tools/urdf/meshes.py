"""The meshes of an imported URDF: ``package://`` (and ``model://``, ``file://`` and relative)
URIs resolved to files MuJoCo can read, and what stands in for a mesh that is not found.

A ``package://PKG/REL`` mesh is looked for in the mesh folder the user gives (``DIR/PKG/REL``,
then ``DIR/REL`` with its leading folders dropped one by one, so that ``DIR`` may be a ROS
workspace's ``src``, the package itself or its ``meshes`` folder), then beside the URDF (a
folder above it named ``PKG``, as in a ROS package's ``PKG/urdf/robot.urdf``). Only formats
MuJoCo decodes are used (STL, OBJ, MSH); a mesh in another format (COLLADA ``.dae``) counts as
not found. Each mesh found is also decoded once, so a corrupt file counts as not found too.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import mujoco

__all__ = ["MESH_FORMATS", "MissingMesh", "resolve_mesh", "resolve_meshes"]

#: Mesh file formats MuJoCo decodes (lower-case suffixes).
MESH_FORMATS: frozenset[str] = frozenset({".stl", ".obj", ".msh"})
_PACKAGE_SCHEMES = ("package://", "model://")
_FILE_SCHEME = "file://"


@dataclass(frozen=True)
class MissingMesh:
    """A mesh geom removed because its file was not found (or could not be decoded)."""

    body: str
    """The link (body) whose geom it was."""
    uri: str
    """The file as the URDF names it."""
    collision: bool
    """A collision geom (True) or a visual one."""


def _candidates(uri: str, urdf_dir: Path, mesh_dir: Path | None) -> list[Path]:
    """Where the file of ``uri`` may be, in the order tried."""
    out: list[Path] = []
    for scheme in _PACKAGE_SCHEMES:
        if uri.startswith(scheme):
            package, _, rel = uri[len(scheme):].partition("/")
            parts = Path(rel).parts
            if mesh_dir is not None:
                out.append(mesh_dir / package / rel)
                out.extend(mesh_dir.joinpath(*parts[i:]) for i in range(len(parts)))
            out.extend(folder / rel for folder in (urdf_dir, *urdf_dir.parents)
                       if folder.name == package)
            out.append(urdf_dir.parent / rel)
            return out
    if uri.startswith(_FILE_SCHEME):
        return [Path(uri[len(_FILE_SCHEME):])]
    path = Path(uri).expanduser()
    if path.is_absolute():
        return [path]
    out.append(urdf_dir / path)
    if mesh_dir is not None:
        out.append(mesh_dir / path)
        out.append(mesh_dir / path.name)
    return out


def _decodes(path: Path, scale) -> bool:
    """MuJoCo reads ``path`` as a mesh."""
    spec = mujoco.MjSpec()
    spec.add_mesh(name="probe", file=str(path), scale=scale)
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname="probe")
    try:
        spec.compile()
    except Exception:  # MuJoCo's ValueError: a corrupt or empty file
        return False
    return True


def resolve_mesh(uri: str, urdf_dir: Path, mesh_dir: Path | None) -> Path | None:
    """The absolute path of the file MuJoCo can read for the mesh ``uri`` of a URDF in
    ``urdf_dir`` (``mesh_dir``: the folder the user points at), or None (see the module)."""
    for candidate in _candidates(uri, urdf_dir, mesh_dir):
        if candidate.suffix.lower() in MESH_FORMATS and candidate.is_file():
            return Path(os.path.abspath(candidate))
    return None


def resolve_meshes(spec: mujoco.MjSpec, urdf_dir: Path,
                   mesh_dir: Path | None) -> tuple[MissingMesh, ...]:
    """Point every mesh asset of ``spec`` (parsed with ``strippath="false"``) at its file by
    absolute path; remove the meshes not found and the geoms that use them, returned as
    :class:`MissingMesh` (collision geoms first)."""
    found: dict[str, bool] = {}
    for mesh in spec.meshes:
        path = resolve_mesh(mesh.file, urdf_dir, mesh_dir)
        found[mesh.name] = path is not None and _decodes(path, mesh.scale)
        if found[mesh.name]:
            mesh.file = str(path)
    missing: list[MissingMesh] = []
    uris = {mesh.name: mesh.file for mesh in spec.meshes}
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH and not found.get(geom.meshname, False):
            collision = bool(geom.contype or geom.conaffinity)
            missing.append(MissingMesh(geom.parent.name, uris.get(geom.meshname,
                                                                  geom.meshname), collision))
            spec.delete(geom)
    for mesh in list(spec.meshes):
        if not found[mesh.name]:
            spec.delete(mesh)
    return tuple(sorted(missing, key=lambda m: not m.collision))
