"""Which robots a scenario may name: the registry of robot names, and robot files.

A scenario's ``robot`` (and ``apf-mj drive --robot``) is either a name or an MJCF file:

- a name: a built-in (:data:`apf_mj.sim.names.ROBOT_NAMES`, ``apf_mj/models/<name>/robot.xml``),
  one registered by a program (:func:`register_robot`), or one an installed package declares
  in the entry-point group ``apf_mj.robots`` (read on first use; the entry point's object is
  imported when its name is first looked up, as the controllers' registry does,
  :mod:`apf_mj.control.registry`);
- a file: any text ending in ``.xml`` or holding a path separator, resolved relative to a base
  folder (a scenario's own folder; the current folder on the command line).

Either resolves to a :class:`RobotModel`: the robot's name and its file's absolute path. What
the file must contain is :mod:`apf_mj.sim.robot_contract` (``docs/robots.md``).
"""

from __future__ import annotations

import importlib
import os
import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from types import ModuleType
from typing import Any

from apf_mj.errors import RobotModelError, UsageError, did_you_mean, short_repr
from apf_mj.sim import names

__all__ = [
    "ENTRY_POINT_GROUP", "BUILT_IN", "RobotModel", "RobotRegistry", "REGISTRY", "register_robot",
    "robot_names", "is_robot_file", "resolve_robot"
]

#: Entry-point group through which installed packages declare robots.
ENTRY_POINT_GROUP = "apf_mj.robots"
#: :attr:`RobotModel.source` of the robots shipped in ``apf_mj/models``.
BUILT_IN = "built-in"

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
#: Longest path quoted in a message.
_MAX_PATH_CHARS = 300


@dataclass(frozen=True)
class RobotModel:
    """A robot resolved to its MJCF file.

    Hashable and picklable: a world cache keys on it, worker processes receive it.
    """

    name: str
    """The registered name, or for a file its absolute path (what outputs name the robot by)."""
    path: str
    """Absolute path of the robot's MJCF file."""
    source: str = "file"
    """``"built-in"``, ``"registered"``, ``"entry point <dist>"`` or ``"file"``."""
    given: str = field(default="", compare=False)
    """The file as it was given (relative, as a scenario or a command line wrote it), for
    messages; not part of the model's identity."""

    @property
    def shown(self) -> str:
        """The file as messages name it: as given, else its absolute path."""
        return self.given or self.path

    @property
    def builtin(self) -> bool:
        """One of the robots shipped in ``apf_mj/models`` (trusted: its contract is tested)."""
        return self.source == BUILT_IN

    @property
    def label(self) -> str:
        """A short name: the registered name, or the file's stem."""
        return Path(self.path).stem if self.source == "file" else self.name


def is_robot_file(text: str) -> bool:
    """True for a text that names an MJCF file rather than a registered robot: it ends in
    ``.xml`` or holds a path separator."""
    return text.lower().endswith(".xml") or "/" in text or os.sep in text


def _file_model(path: str | os.PathLike[str], base_dir: str | os.PathLike[str] | None,
                source: str = "file", name: str | None = None) -> RobotModel:
    """The model of the MJCF file ``path`` (relative to ``base_dir``, else the current
    folder); a :class:`RobotModelError` naming it if there is no such file."""
    given = os.fspath(path)
    file = Path(given).expanduser()
    if not file.is_absolute():
        file = Path(base_dir if base_dir is not None else os.getcwd()) / file
    file = Path(os.path.abspath(file))
    try:
        what = None if file.is_file() else "a folder" if file.is_dir() else "no such file"
    except OSError as err:  # a name too long
        what = err.strerror or type(err).__name__
    if what is not None:
        whose = "" if name is None else f" (robot {name!r}, {source})"
        text = f"{what}: {file}"
        text = text if len(text) <= _MAX_PATH_CHARS else text[: _MAX_PATH_CHARS - 3] + "..."
        raise RobotModelError(given, "", f"an existing MJCF file{whose}", text, inside=False)
    return RobotModel(str(file) if name is None else name, str(file), source, given)


def _entry_point_file(value: str, name: str) -> Path:
    """The file an entry point's ``module:attr`` names: the attribute (a path, or a function
    returning one; relative to the module's folder), or for a bare module its folder's
    ``robot.xml``."""
    module_name, _, attr = value.partition(":")
    where = f"robot {name!r} (entry point {value!r})"
    try:
        module: Any = importlib.import_module(module_name.strip())
    except Exception as err:
        raise UsageError(f"{where}: importing {module_name!r} raised "
                         f"{type(err).__name__}: {err}") from None
    folder = Path(getattr(module, "__file__", None) or ".").parent
    obj = module
    for part in filter(None, attr.strip().split(".")):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise UsageError(f"{where}: module {module_name!r} has no attribute {attr!r}") \
                from None
    if isinstance(obj, ModuleType):
        return Path(getattr(obj, "__file__", None) or ".").parent / names.ROBOT_FILE
    if callable(obj):
        try:
            obj = obj()
        except Exception as err:
            raise UsageError(f"{where}: calling it raised {type(err).__name__}: {err}") \
                from None
    if not isinstance(obj, (str, os.PathLike)):
        raise UsageError(f"{where}: expected a path to an MJCF file, got {short_repr(obj)}")
    return folder / Path(obj).expanduser()


class RobotRegistry:
    """Robot names to :class:`RobotModel`: the built-ins, registered names, and entry points
    (read on first use, each imported when its name is first looked up)."""

    def __init__(self) -> None:
        self._models: dict[str, RobotModel] = {}
        self._pending: dict[str, tuple[str, str]] = {}  # entry points not imported yet
        self._entry_points_read = False

    def register(self, name: str, path: str | os.PathLike[str], *,
                 replace: bool = False) -> RobotModel:
        """Register the MJCF file ``path`` (relative to the current folder) as ``name``; the
        file is checked against the robot contract now. Returns its model."""
        from apf_mj.sim.robot_contract import check_robot_file

        if not isinstance(name, str) or not _NAME.match(name):
            raise UsageError.about("name", "expected a name of letters, digits, '_' or '-', "
                                   "got {name!r}", name=name)
        if not isinstance(path, (str, os.PathLike)):
            raise UsageError.about("path", "expected the path of an MJCF file, got {path!r}",
                                   path=path)
        known = self._models.get(name)
        if known is None and name in names.ROBOT_NAMES:
            known = self._builtin(name)
        model = _file_model(path, None, "registered", name)
        if known is not None and not replace and known.path != model.path:
            raise UsageError(f"register_robot: {name!r} is already registered ({known.source}: "
                             f"{known.path}); pass replace=True to replace it")
        check_robot_file(model.path, model.shown)
        self._pending.pop(name, None)
        self._models[name] = model
        return model

    def _builtin(self, name: str) -> RobotModel:
        return RobotModel(name, str(names.robot_model_path(name)), BUILT_IN)

    def _read_entry_points(self) -> None:
        if self._entry_points_read:
            return
        self._entry_points_read = True
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            if ep.name not in self._models and ep.name not in names.ROBOT_NAMES:
                dist = getattr(getattr(ep, "dist", None), "name", "?")
                self._pending[ep.name] = (ep.value, f"entry point {dist}")

    def get(self, name: str, where: str = "robot") -> RobotModel:
        """The model of the robot ``name``; a one-line :class:`UsageError` about ``where``
        (with the nearest name) for an unknown one."""
        model = self._models.get(name)
        if model is not None:
            return model
        if name in names.ROBOT_NAMES:
            return self._builtin(name)
        self._read_entry_points()
        if name in self._pending:
            value, source = self._pending[name]
            file = _entry_point_file(value, name)  # raises: stays pending
            model = _file_model(file, None, source, name)
            del self._pending[name]
            self._models[name] = model
            return model
        raise UsageError.about(where, "expected {choices}, got {name!r}{near}",
                               choices=self.expected(), name=name,
                               near=did_you_mean(name, self.names()))

    def expected(self) -> str:
        """What a robot may be, in words: the known names or an MJCF file."""
        return (f"one of {', '.join(map(repr, self.names()))} or an MJCF file "
                "(a path ending in .xml)")

    def names(self) -> tuple[str, ...]:
        """Every known name: built-ins first, then the registered ones in registration order,
        then the entry points not imported yet."""
        self._read_entry_points()
        return (*names.ROBOT_NAMES, *(n for n in self._models if n not in names.ROBOT_NAMES),
                *(n for n in self._pending if n not in self._models))

    def resolve(self, robot: str | os.PathLike[str] | RobotModel,
                base_dir: str | os.PathLike[str] | None = None,
                where: str = "robot") -> RobotModel:
        """``robot`` as a :class:`RobotModel`: a model as it is, a name through the registry,
        a file (:func:`is_robot_file`, or any path object) relative to ``base_dir`` (None: the
        current folder)."""
        if isinstance(robot, RobotModel):
            return robot
        if isinstance(robot, os.PathLike):
            return _file_model(robot, base_dir)
        if not isinstance(robot, str):
            raise UsageError.about(where, "expected a robot name or an MJCF file, got {got}",
                                   got=short_repr(robot))
        if is_robot_file(robot):
            return _file_model(robot, base_dir)
        return self.get(robot, where)

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self.names()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())


#: The process's registry (what :func:`register_robot` writes to). Worker processes of a local
#: sweep inherit it; scenarios carry their robot resolved to its file, so Ray workers need
#: nothing registered.
REGISTRY = RobotRegistry()


def register_robot(name: str, path: str | os.PathLike[str], *, replace: bool = False
                   ) -> RobotModel:
    """Register the robot MJCF file ``path`` as ``name``: ``robot = "name"`` in a scenario
    (and ``apf-mj drive --robot name``) then uses it.

    The file is a pure robot model that keeps the contract of ``docs/robots.md`` (checked now:
    a :class:`~apf_mj.errors.RobotModelError` naming the missing element); ``path`` is relative
    to the current folder. A name already taken (a built-in, or registered with another file)
    needs ``replace=True``.
    """
    return REGISTRY.register(name, path, replace=replace)


def robot_names() -> tuple[str, ...]:
    """Every robot name a scenario may use (built-ins, registered, entry points)."""
    return REGISTRY.names()


def resolve_robot(robot: str | os.PathLike[str] | RobotModel,
                  base_dir: str | os.PathLike[str] | None = None,
                  where: str = "robot") -> RobotModel:
    """``robot`` (a name, an MJCF file relative to ``base_dir``, or a model) as a
    :class:`RobotModel` (:meth:`RobotRegistry.resolve`); not checked against the contract
    (:func:`apf_mj.sim.robot_contract.check_robot_file` does)."""
    return REGISTRY.resolve(robot, base_dir, where)
