"""The scenarios shipped with apf-mj: package data in ``apf_mj/scenarios/`` (the repository's
``scenarios/`` is a link to that folder), listed by ``apf-mj scenarios`` and loaded by name.

A shipped scenario's name is its path in that folder without ``.toml`` (``paper_b_env4``,
``failures/gnron``); :func:`load_scenario` takes such a name where no file of that name exists
(:func:`resolve_scenario_path`), so ``apf-mj run paper_b_env4`` works from an installed wheel.
Its description is the first sentence of the comment the file starts with.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from apf_mj.errors import did_you_mean

__all__ = ["SCENARIOS_DIR", "ShippedScenario", "describe_file", "not_shipped",
           "resolve_scenario_path", "shipped_scenario", "shipped_scenarios"]

SCENARIOS_DIR: Path = Path(str(resources.files("apf_mj").joinpath("scenarios")))
"""The shipped scenario files, package data of apf_mj (``apf_mj/scenarios``)."""

#: A description longer than this is cut at a word and ends with "...".
_DESCRIPTION_MAX_CHARS = 100
_SENTENCE_END = re.compile(r"\.(?=\s+[A-Z(]|\s*$)")


@dataclass(frozen=True)
class ShippedScenario:
    """One shipped scenario: its ``name`` (``paper_b_env4``, ``failures/gnron``), its file and
    a one-line description."""

    name: str
    path: Path
    description: str


def describe_file(text: str, max_chars: int = _DESCRIPTION_MAX_CHARS) -> str:
    """The first sentence of the comment lines a scenario file starts with, on one line and at
    most ``max_chars`` long (cut at a word, ending in ``...``); ``""`` without a comment."""
    words: list[str] = []
    for line in text.removeprefix("\ufeff").splitlines():
        stripped = line.strip()
        if not stripped.startswith("#"):
            break
        body = stripped.lstrip("#").strip()
        if not body:
            if words:
                break  # the first paragraph only
            continue
        words.append(body)
    paragraph = " ".join(words)
    end = _SENTENCE_END.search(paragraph)
    sentence = paragraph[: end.start() + 1] if end else paragraph
    if len(sentence) <= max_chars:
        return sentence
    cut = sentence[: max_chars - 3].rsplit(" ", 1)[0].rstrip(",;:")
    return cut + "..."


def _name(path: Path) -> str:
    return path.relative_to(SCENARIOS_DIR).with_suffix("").as_posix()


def shipped_scenarios() -> list[ShippedScenario]:
    """Every shipped scenario, the top folder's first, then the sub-folders' (``failures/``),
    each in name order."""
    files = sorted(SCENARIOS_DIR.rglob("*.toml"),
                   key=lambda p: (len(p.relative_to(SCENARIOS_DIR).parts), p.as_posix()))
    return [ShippedScenario(_name(p), p, describe_file(p.read_text(encoding="utf-8")))
            for p in files if p.is_file()]


def shipped_scenario(name: str) -> Path | None:
    """The file of the shipped scenario ``name`` (``paper_b_env4``, ``failures/gnron``), or
    None where there is none."""
    if not isinstance(name, str) or not name or name.endswith(".toml") or "\\" in name:
        return None
    parts = name.split("/")
    if any(p in ("", ".", "..") for p in parts):
        return None
    path = SCENARIOS_DIR.joinpath(*parts).with_name(parts[-1] + ".toml")
    return path if path.is_file() else None


def resolve_scenario_path(path: str | os.PathLike[str]) -> str | os.PathLike[str]:
    """``path`` itself where it exists or names no shipped scenario; else the shipped file of
    that name (``paper_b_env4`` is ``apf_mj/scenarios/paper_b_env4.toml`` unless the working
    folder holds a file ``paper_b_env4``)."""
    text = os.fspath(path)
    if not isinstance(text, str) or os.path.lexists(text):
        return path
    shipped = shipped_scenario(text)
    return path if shipped is None else shipped


def not_shipped(path: str) -> str:
    """What a message about a missing file ``path`` adds where it could have been a shipped
    scenario's name (no ``.toml``): ``", nor a shipped scenario of that name"``, with the
    nearest name; ``""`` otherwise."""
    if Path(path).suffix == ".toml":
        return ""
    names = [s.name for s in shipped_scenarios()]
    return ", nor a shipped scenario of that name" + did_you_mean(path, names)
