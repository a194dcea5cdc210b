"""The controller registry: a name (``controller.kind``) to a factory and its parameters.

The built-in laws are data (:data:`apf_mj.control.builtins.BUILTIN_LAWS`, a name to
``module:Class``): a law's module is imported the first time its name is looked up, the others
not. An installed package adds its own through the entry-point group ``apf_mj.controllers`` (the
entry point names the class); a program calls :func:`register_controller`. An import path
``module:Class`` is resolved on demand (from the command line's ``--controller`` and from
Python, never from a scenario file).

A controller's parameters are a dataclass (units in the field names): ``params=`` at
registration, else a nested ``Params`` dataclass on the class. The scenario's ``[controller]``
keys fill it and the controller is built as ``factory(params)`` (``factory()`` without one). A
plain function ``obs -> Command`` (one required argument, no parameters) is no factory but the
controller itself: ``--controller law.py:fn`` runs ``fn`` every tick.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import inspect
import re
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from apf_mj.control.builtins import BUILTIN_LAWS
from apf_mj.errors import ControllerSpecError, did_you_mean

__all__ = [
    "ENTRY_POINT_GROUP", "ControllerSpec", "ControllerRegistry", "REGISTRY", "register_controller",
    "controller_spec", "controller_kinds", "is_import_path", "is_step_function"
]

#: Entry-point group through which installed packages register controllers.
ENTRY_POINT_GROUP = "apf_mj.controllers"

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
_IMPORT_PATH = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")
_FILE_PATH = re.compile(r"^[^:]+\.py:[A-Za-z_][\w.]*$")


@dataclass(frozen=True)
class ControllerSpec:
    """One registered controller: its name, how to build it and its parameter dataclass."""

    name: str
    factory: Callable[..., Any]
    params: type | None = None
    description: str = ""
    source: str = "registered"
    """``"built-in"``, ``"registered"``, ``"entry point <dist>"`` or ``"import path"``."""

    def default_params(self) -> Any:
        """The parameter dataclass with every default (None without parameters)."""
        return None if self.params is None else self.params()

    def build(self, params: Any = None) -> Any:
        """A new controller from ``params`` (the defaults when None); a plain function
        ``obs -> Command`` without parameters (:func:`is_step_function`) is the controller
        itself."""
        if self.params is None:
            return self.factory if is_step_function(self.factory) else self.factory()
        return self.factory(self.default_params() if params is None else params)


def is_step_function(factory: Any) -> bool:
    """True for a plain callable ``obs -> Command`` given where a class or factory is
    expected: not a class, and callable with one positional argument but not without one."""
    if isinstance(factory, type) or not callable(factory):
        return False
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):  # a builtin without a signature: a factory as before
        return False
    for args in ((), (None,)):
        try:
            signature.bind(*args)
        except TypeError:
            continue
        return len(args) == 1
    return False


def is_import_path(text: str) -> bool:
    """True for ``module:Class`` (``package.module:Outer.Inner`` too) and for a file
    ``path/to/law.py:Class``."""
    return bool(_IMPORT_PATH.match(text) or _FILE_PATH.match(text))


def _load_file(path: str, where: str) -> Any:
    """The module of a Python file, imported under its stem (so that its classes pickle to
    forked workers)."""
    file = Path(path).expanduser().resolve()
    if not file.is_file():
        raise ControllerSpecError(f"{where}: expected a Python file, got {path!r} (not found)")
    name = file.stem
    known = sys.modules.get(name)
    if known is not None and getattr(known, "__file__", None) == str(file):
        return known
    spec = importlib.util.spec_from_file_location(name, file)
    if spec is None or spec.loader is None:
        raise ControllerSpecError(f"{where}: cannot import {path!r}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as err:
        del sys.modules[name]
        raise ControllerSpecError(
            f"{where}: importing {path!r} raised {type(err).__name__}: {err}") from None
    return module


def _params_of(factory: Any, params: type | None, where: str) -> type | None:
    if params is None:
        params = getattr(factory, "Params", None)
    if params is not None and not (isinstance(params, type) and dataclasses.is_dataclass(params)):
        raise ControllerSpecError(
            f"{where}: expected the parameters as a dataclass, got {params!r}")
    return params


def _describe(factory: Any) -> str:
    doc = getattr(factory, "__doc__", None) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def _import(path: str, where: str) -> Any:
    module_name, _, attr = path.rpartition(":")
    try:
        obj: Any = (_load_file(module_name, where) if module_name.endswith(".py")
                    else importlib.import_module(module_name))
    except ImportError as err:
        raise ControllerSpecError(f"{where}: cannot import module {module_name!r} ({err})") \
            from None
    except Exception as err:  # the user's module raised while importing
        raise ControllerSpecError(
            f"{where}: importing {module_name!r} raised {type(err).__name__}: {err}") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ControllerSpecError(
                f"{where}: module {module_name!r} has no attribute {attr!r}") from None
    if not callable(obj):
        raise ControllerSpecError(f"{where}: expected a class or factory, got {obj!r}")
    return obj


class ControllerRegistry:
    """Names to :class:`ControllerSpec`; built-ins are imported on first lookup of their name,
    entry points read on first use."""

    def __init__(self) -> None:
        self._specs: dict[str, ControllerSpec] = {}
        self._pending: dict[str, tuple[str, str]] = {}  # entry points not imported yet
        self._entry_points_read = False

    def register(self, name: str, factory: Callable[..., Any], params: type | None = None, *,
                 description: str | None = None, source: str = "registered",
                 replace: bool = False) -> ControllerSpec:
        """Register ``factory`` (a class or callable) under ``name``; returns its spec."""
        if not isinstance(name, str) or not _NAME.match(name) or is_import_path(name):
            raise ControllerSpecError(
                f"register_controller: expected a name of letters, digits, '_', '-' or '.', "
                f"got {name!r}")
        if not callable(factory):
            raise ControllerSpecError(
                f"register_controller({name!r}): expected a class or factory, got {factory!r}")
        spec = ControllerSpec(
            name, factory, _params_of(factory, params, f"register_controller({name!r})"),
            _describe(factory) if description is None else description, source)
        old = self._specs.get(name)
        if old is None and name in BUILTIN_LAWS and not replace:
            old = self._builtin(name, f"register_controller({name!r})")
        self._pending.pop(name, None)
        if old is not None and not replace and old.factory is not factory:
            raise ControllerSpecError(
                f"register_controller: {name!r} is already registered ({old.source}); "
                "pass replace=True to replace it")
        self._specs[name] = spec
        return spec

    def _builtin(self, name: str, where: str) -> ControllerSpec:
        """The spec of the built-in ``name``, its module imported now (once)."""
        factory = _import(BUILTIN_LAWS[name], where)
        spec = ControllerSpec(name, factory, _params_of(factory, None, where),
                              _describe(factory), "built-in")
        self._specs[name] = spec
        return spec

    def _read_entry_points(self) -> None:
        if self._entry_points_read:
            return
        self._entry_points_read = True
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            if ep.name not in self._specs and ep.name not in BUILTIN_LAWS:
                dist = getattr(getattr(ep, "dist", None), "name", "?")
                self._pending[ep.name] = (ep.value, f"entry point {dist}")

    def get(self, name: str, where: str = "controller.kind") -> ControllerSpec:
        """The spec of ``name`` (a registered name, or ``module:Class``)."""
        if is_import_path(name):
            factory = _import(name, where)
            return ControllerSpec(name, factory, _params_of(factory, None, where),
                                  _describe(factory), "import path")
        spec = self._specs.get(name)
        if spec is not None:
            return spec
        if name in BUILTIN_LAWS:
            return self._builtin(name, where)
        self._read_entry_points()
        if name in self._pending:
            path, source = self._pending[name]
            factory = _import(path, f"{where} ({source} {name!r})")  # raises: stays pending
            del self._pending[name]
            self._specs[name] = ControllerSpec(name, factory, _params_of(factory, None, where),
                                               _describe(factory), source)
            return self._specs[name]
        names = self.names()
        raise ControllerSpecError(f"{where}: expected one of {', '.join(map(repr, names))}, "
                                  f"got {name!r}{did_you_mean(name, names)}")

    def names(self) -> tuple[str, ...]:
        """Every known name: built-ins first, then the registered ones in registration order,
        then the entry points not imported yet."""
        self._read_entry_points()
        return (*BUILTIN_LAWS, *(n for n in self._specs if n not in BUILTIN_LAWS),
                *(n for n in self._pending if n not in self._specs))

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and name in self.names()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())


#: The process's registry (what :func:`register_controller` writes to). Worker processes of a
#: local sweep inherit it; Ray workers see built-ins, entry points and import paths only.
REGISTRY = ControllerRegistry()


def register_controller(name: str, factory: Callable[..., Any], params: type | None = None, *,
                        description: str | None = None, replace: bool = False
                        ) -> ControllerSpec:
    """Register a controller: ``controller.kind = name`` in a scenario then builds it as
    ``factory(params)``, ``params`` (a dataclass; default: ``factory.Params``) filled from
    the scenario's ``[controller]`` keys."""
    return REGISTRY.register(name, factory, params, description=description, replace=replace)


def controller_spec(name: str, where: str = "controller.kind") -> ControllerSpec:
    """The :class:`ControllerSpec` of a registered name or a ``module:Class`` path."""
    return REGISTRY.get(name, where)


def controller_kinds() -> tuple[str, ...]:
    """Every registered controller name (built-ins, entry points, registered)."""
    return REGISTRY.names()
