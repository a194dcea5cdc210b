"""The meshes of an imported URDF: ``package://`` (and ``model://``, ``file://`` and relative)
URIs resolved to files MuJoCo can read, and what stands in for a mesh that is not found
(:func:`stand_in_boxes`, :func:`missing_warning`).

A ``package://PKG/REL`` mesh is looked for in the mesh folder the user gives (``DIR/PKG/REL``,
then ``DIR/REL`` with its leading folders dropped one by one, so that ``DIR`` may be a ROS
workspace's ``src``, the package itself or its ``meshes`` folder), then beside the URDF (a
folder above it named ``PKG``, as in a ROS package's ``PKG/urdf/robot.urdf``). Only formats
MuJoCo decodes are used (STL, OBJ, MSH); a mesh in another format (COLLADA ``.dae``) counts as
not found. Each mesh found is also decoded once, so a corrupt file counts as not found too.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import mujoco

from apf_mj.errors import UsageError, Worded, one_line
from apf_mj.tools.urdf.layout import Rest
from apf_mj.tools.urdf.source import UrdfSource

__all__ = ["MESH_FORMATS", "MissingMesh", "mesh_file_name", "mesh_folder", "missing_warning",
           "resolve_mesh", "resolve_meshes", "stand_in_boxes"]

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


def _collides(geom: mujoco.MjsGeom) -> bool:
    return bool(geom.contype or geom.conaffinity)


def _inertia_box(model: mujoco.MjModel, body: int) -> tuple[list[float], list[float],
                                                            list[float]] | None:
    """The uniform box of a body's mass and inertia: half sizes, position, orientation."""
    mass = float(model.body_mass[body])
    if mass <= 1e-9:
        return None
    i = model.body_inertia[body]
    sides = [math.sqrt(max(6.0 * (i[(k + 1) % 3] + i[(k + 2) % 3] - i[k]) / mass, 1e-6))
             for k in range(3)]
    return ([0.5 * s for s in sides], model.body_ipos[body].tolist(),
            model.body_iquat[body].tolist())


def stand_in_boxes(spec: mujoco.MjSpec, rest: Rest, missing: tuple[MissingMesh, ...],
                   wheel_bodies: set[str]) -> int:
    """A link whose collision meshes were all missing collides as the box of its inertia (its
    wheels excepted: they get a tyre). Returns how many links got one."""
    count = 0
    lost = {m.body for m in missing if m.collision} - wheel_bodies
    for name in sorted(lost):
        body = spec.body(name)
        if any(_collides(g) for g in body.geoms):
            continue  # it has other collision geometry
        box = _inertia_box(rest.model, mujoco.mj_name2id(rest.model, mujoco.mjtObj.mjOBJ_BODY,
                                                         name))
        if box is None:
            continue
        size, pos, quat = box
        body.add_geom(name=f"{name}_collision", type=mujoco.mjtGeom.mjGEOM_BOX, size=size,
                      pos=pos, quat=quat, rgba=[0.5, 0.5, 0.5, 1.0])
        count += 1
    return count


def mesh_file_name(mesh: Path, folder: Path) -> str:
    """A mesh file as the robot file names it: relative to the file's folder where it lies
    inside it (the folder can move as a whole), else by its absolute path."""
    try:
        return mesh.relative_to(folder).as_posix()
    except ValueError:
        return str(mesh)


def mesh_folder(mesh_dir: str | os.PathLike[str] | None) -> Path | None:
    """The mesh folder the user gave (None: none), checked: a
    :class:`~apf_mj.errors.UsageError` about ``mesh_dir`` where it is not a folder."""
    if mesh_dir is None:
        return None
    folder = Path(os.fspath(mesh_dir)).expanduser()
    if not folder.is_dir():
        raise UsageError.about("mesh_dir", "expected a folder, got {got!r}",
                               got=os.fspath(mesh_dir))
    return folder


def missing_warning(source: UrdfSource, missing: tuple[MissingMesh, ...],
                    mesh_dir: Path | None) -> str:
    """The one warning naming the meshes not found and what to pass (a
    :class:`~apf_mj.errors.Worded`)."""
    uris = sorted({m.uri for m in missing})
    shown = ", ".join(uris[:3]) + (f" and {len(uris) - 3} more" if len(uris) > 3 else "")
    hint = "not found in {mesh_dir} {folder}" if mesh_dir is not None else \
        "not found (pass {mesh_dir}=DIR)"
    return Worded("{urdf_file}: " + f"{len(uris)} mesh file(s) " + hint + ": {uris}; their "
                  "links are drawn as their collision geometry, or collide as the box of "
                  "their inertia where that was a mesh too", urdf_file=one_line(source.shown),
                  folder=one_line(repr(str(mesh_dir))), uris=one_line(shown))
