"""Reading and validating a scenario: :func:`load_scenario`, :func:`parse_scenario`,
:func:`scenario_from_dict` and :meth:`Scenario.replace`."""

from __future__ import annotations

import copy
import dataclasses
import functools
import os
import re
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from apf_mj.errors import ScenarioError
from apf_mj.registry import controller_kinds, is_import_path
from apf_mj.scenario.checks import cross_check
from apf_mj.scenario.controller import parse_controller
from apf_mj.scenario.geometry import OBSTACLE_SHAPES
from apf_mj.scenario.overrides import Applied, apply_override, attribute, override_value
from apf_mj.scenario.parse import parse_table
from apf_mj.scenario.schema import DEFAULT_KIND, ControllerConfig, Obstacle, Scenario
from apf_mj.scenario.shapes import common_keys, parse_obstacle
from apf_mj.scenario.spec import got

__all__ = ["load_scenario", "parse_scenario", "scenario_from_dict", "replace_scenario"]


def _build(
    data: Any,
    source: str,
    overrides: Sequence[str],
    *,
    allow_import: bool = False,
    applied: Sequence[Applied] = (),
    notes: tuple[str, ...] = (),
) -> Scenario:
    """Apply ``overrides`` to ``data``, validate it and build the scenario.

    ``applied`` are changes already made to ``data`` (``--controller``), blamed like overrides.
    """
    if isinstance(overrides, str):
        raise TypeError("overrides must be a sequence of 'dotted.key=value' strings, not a str")
    if not isinstance(data, Mapping):
        raise ScenarioError(source, "", "a table of scenario keys", got(data))
    raw: dict[str, Any] = copy.deepcopy(dict(data))
    applied = [*applied, *(apply_override(raw, text, source) for text in overrides)]
    special = {ControllerConfig: functools.partial(parse_controller, allow_import=allow_import),
               Obstacle: parse_obstacle}
    try:
        scenario: Scenario = parse_table(Scenario, raw, (), source, special=special)
        cross_check(scenario, source)
    except ScenarioError as err:
        label = attribute(err, applied)
        if label is None:
            raise
        raise ScenarioError(label, err.key, err.expected, err.got) from None
    return dataclasses.replace(scenario, source=source, notes=notes, allow_import=allow_import)


def _toml_error(err: tomllib.TOMLDecodeError, text: str, source: str) -> ScenarioError:
    message = str(err)
    match = re.search(r"\(at line (\d+), column \d+\)", message)
    if match:
        line: int | None = int(match.group(1))
    elif "end of document" in message:
        line = max(1, len(text.splitlines()))
    else:
        line = None
    return ScenarioError(source, "", "valid TOML", message, line=line)


def _read_toml(text: str, source: str) -> dict[str, Any]:
    text = text.removeprefix("\ufeff")  # tolerate a byte order mark
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise _toml_error(err, text, source) from None


def parse_scenario(
    text: str, source: str = "<string>", overrides: Sequence[str] = (), allow_import: bool = False
) -> Scenario:
    """Parse and validate scenario TOML ``text``; ``source`` names it in error messages.

    ``allow_import``: ``controller.kind`` may be an import path ``module:Class``.
    """
    return _build(_read_toml(text, source), source, overrides, allow_import=allow_import)


def _read_file(path: str | os.PathLike[str], source: str) -> str:
    file = Path(path)
    if file.is_dir():
        raise ScenarioError(source, "", "a scenario file", "a directory")
    try:
        data = file.read_bytes()
    except FileNotFoundError:
        raise ScenarioError(source, "", "an existing scenario file", "no such file") from None
    except OSError as err:
        raise ScenarioError(
            source, "", "a readable scenario file", f"{type(err).__name__}: {err.strerror}"
        ) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise ScenarioError(
            source, "", "UTF-8 text", f"byte 0x{data[err.start]:02x}", line=line
        ) from None


def _replace_controller(data: dict[str, Any], controller: str, source: str) -> tuple[str, ...]:
    """Replace the file's ``[controller]`` table by ``{"kind": controller}``; the note saying
    which of its keys are dropped (none when it had only ``kind``)."""
    table = data.get("controller")
    if isinstance(table, Mapping) and table.get("kind") == controller:
        return ()  # the file's own kind: its keys stay
    data["controller"] = {"kind": controller}
    if not isinstance(table, Mapping):
        return ()
    if "map" in table:  # not a parameter of the kind: it stays
        data["controller"]["map"] = table["map"]
    dropped = [str(k) for k in table if k not in ("kind", "map")]
    if not dropped:
        return ()
    its = "its key" if len(dropped) == 1 else "its keys"
    verb = "is" if len(dropped) == 1 else "are"
    old = table.get("kind", DEFAULT_KIND)
    return (
        f"{source}: --controller {controller} replaces controller.kind {got(old)}; "
        f"{its} {', '.join(dropped)} {verb} dropped",
    )


def load_scenario(
    path: str | os.PathLike[str], overrides: Sequence[str] = (), controller: str | None = None
) -> Scenario:
    """Read, validate and return the scenario file at ``path``, with ``overrides`` applied.

    ``controller`` (the command line's ``--controller``: a registered name or an import path
    ``module:Class``) replaces the file's ``[controller]`` table by ``{kind = controller}``
    before the overrides; the keys it drops are told in :attr:`Scenario.notes`.
    """
    source = os.fspath(path)
    data = _read_toml(_read_file(path, source), source)
    if controller is None:
        return _build(data, source, overrides)
    if not isinstance(controller, str):
        raise TypeError(f"controller must be a str, got {controller!r}")
    notes = _replace_controller(data, controller, source)
    applied = [Applied(label=f"{source} (--controller {controller})", key="controller",
                       created=None)]
    return _build(data, source, overrides, allow_import=True, applied=applied, notes=notes)


def scenario_from_dict(
    data: dict[str, Any], source: str = "<dict>", *, allow_import: bool = False
) -> Scenario:
    """Validate a TOML-shaped dict (as from :meth:`Scenario.to_dict` or ``tomllib``)."""
    return _build(data, source, (), allow_import=allow_import)


def replace_scenario(scenario: Scenario, overrides: Sequence[str]) -> Scenario:
    """:meth:`Scenario.replace`: ``scenario`` with ``overrides`` applied, validated anew.

    An override ``controller.kind=<another kind>`` first drops the parameters of the old kind
    (``controller.map`` stays); ``obstacles.<i>.shape=<another shape>`` first drops the keys of
    obstacle i's old shape that the new one does not take (``x_m``, ``y_m`` and ``height_m``
    stay).
    """
    data = scenario.to_dict()
    if not isinstance(overrides, str):
        kind_seen = False
        shapes = {i: o.shape for i, o in enumerate(scenario.obstacles)}
        for text in overrides:
            key, sep, value = text.partition("=")
            key = key.strip()
            if not sep:
                continue
            if key == "controller.kind" and not kind_seen:
                kind_seen = True
                kind = override_value(value.strip())
                if kind != scenario.controller.kind and isinstance(kind, str) and (
                    kind in controller_kinds() or is_import_path(kind)
                ):
                    data["controller"] = {"kind": scenario.controller.kind,
                                          "map": scenario.controller.map}
            match = re.fullmatch(r"obstacles\.([0-9]+)\.shape", key)
            if match and int(match.group(1)) in shapes:
                index, shape = int(match.group(1)), override_value(value.strip())
                old = shapes[index]
                if shape != old and shape in OBSTACLE_SHAPES:
                    item = data["obstacles"][index]
                    data["obstacles"][index] = {k: item[k] for k in common_keys(old, shape)
                                                if k in item}
                    shapes[index] = shape
    allow = scenario.allow_import or is_import_path(scenario.controller.kind)
    return _build(data, scenario.source, overrides, allow_import=allow, notes=scenario.notes)
