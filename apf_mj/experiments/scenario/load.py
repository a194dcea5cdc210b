"""Reading and validating a scenario: :func:`load_scenario`, :func:`parse_scenario`,
:func:`scenario_from_dict`."""

from __future__ import annotations

import os
import re
import sys
from collections.abc import Mapping, Sequence
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from apf_mj.errors import Argument, ScenarioError, Worded
from apf_mj.experiments.scenario.document import Scenario, build_scenario
from apf_mj.experiments.scenario.limits import loads, read_limited
from apf_mj.experiments.scenario.overrides import Applied
from apf_mj.experiments.scenario.schema import DEFAULT_KIND
from apf_mj.experiments.scenario.shipped import not_shipped, resolve_scenario_path
from apf_mj.experiments.scenario.spec import got

__all__ = ["load_scenario", "parse_scenario", "read_scenario_file", "scenario_from_dict"]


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
        return loads(text, source)
    except tomllib.TOMLDecodeError as err:
        raise _toml_error(err, text, source) from None


def parse_scenario(
    text: str, source: str = "<string>", overrides: Sequence[str] = (), allow_import: bool = False
) -> Scenario:
    """Parse and validate scenario TOML ``text``; ``source`` names it in error messages.

    ``allow_import``: ``controller.kind`` may be an import path ``module:Class``.
    """
    return build_scenario(_read_toml(text, source), source, overrides, allow_import=allow_import)


def _read_file(path: str | os.PathLike[str], source: str) -> str:
    if not os.path.lexists(path):
        raise ScenarioError(source, "", "an existing scenario file", "no such file"
                            + not_shipped(source))
    data = read_limited(path, source)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data[: err.start].count(b"\n") + 1
        raise ScenarioError(
            source, "", "UTF-8 text", f"byte 0x{data[err.start]:02x}", line=line
        ) from None


def read_scenario_file(path: str | os.PathLike[str], source: str | None = None) -> dict[str, Any]:
    """The TOML table of the scenario file at ``path``, read within the limits on input
    (:mod:`apf_mj.experiments.scenario.limits`: size, nesting) but not validated; a one-line
    :class:`ScenarioError` naming ``source`` (the path by default) where it cannot be read."""
    source = os.fspath(path) if source is None else source
    return _read_toml(_read_file(path, source), source)


def _replace_controller(data: dict[str, Any], controller: str, source: str) -> tuple[Worded, ...]:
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
        Worded("{file}: {controller} replaces controller.kind {old}; {its} {keys} {verb} dropped",
               file=source, controller=Argument("controller", controller), old=got(old),
               its=its, keys=", ".join(dropped), verb=verb),
    )


def load_scenario(
    path: str | os.PathLike[str], overrides: Sequence[str] = (), controller: str | None = None
) -> Scenario:
    """Read, validate and return the scenario file at ``path``, with ``overrides`` applied.

    ``controller`` (a registered name or an import path ``module:Class``; the command line's
    ``--controller``) replaces the file's ``[controller]`` table by ``{kind = controller}``
    before the overrides; the keys it drops are told in :attr:`Scenario.notes`
    (``"env.toml: controller: X replaces controller.kind 'apf_force'; its key k_att is
    dropped"``). An error caused by an override or by ``controller`` is blamed on it: its
    source is ``"env.toml (overrides: k=v)"`` or ``"env.toml (controller: X)"``.

    ``path`` may also be the name of a shipped scenario (``"paper_b_env4"``, ``"failures/gnron"``:
    :func:`~apf_mj.experiments.scenario.shipped.shipped_scenarios`) where no such file exists.
    """
    path = resolve_scenario_path(path)
    source = os.fspath(path)
    data = read_scenario_file(path, source)
    if controller is None:
        return build_scenario(data, source, overrides)
    return _with_controller(data, source, overrides, controller)


def _with_controller(data: dict[str, Any], source: str, overrides: Sequence[str],
                     controller: str) -> Scenario:
    """``data`` (changed) with its ``[controller]`` replaced by ``controller``, then
    ``overrides``."""
    if not isinstance(controller, str):
        raise TypeError(f"controller must be a str, got {controller!r}")
    notes = _replace_controller(data, controller, source)
    applied = [Applied(param="controller", value=controller, key="controller", created=None)]
    return build_scenario(data, source, overrides, allow_import=True, applied=applied, notes=notes)


def scenario_from_dict(
    data: dict[str, Any], source: str = "<dict>", *, allow_import: bool = False,
    overrides: Sequence[str] = (), controller: str | None = None,
) -> Scenario:
    """Validate a TOML-shaped dict (as from :meth:`Scenario.to_dict` or ``tomllib``), with
    ``overrides`` and ``controller`` as :func:`load_scenario` takes them (``data`` is not
    changed)."""
    if controller is None:
        return build_scenario(data, source, overrides, allow_import=allow_import)
    return _with_controller(dict(data), source, overrides, controller)
