"""Reading a folder that the studio opens (:mod:`apf_mj.studio.opened`): its definition
(``sweep.json`` or ``benchmark.json``) and its rows (``results.jsonl``, read as a resume reads
it), each problem one line naming the folder and what was expected (:func:`folder_error`)."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from apf_mj.errors import UsageError
from apf_mj.experiments.sweep.store import RESULTS_FILE, dropped_text, read_rows

__all__ = ["EXPECTED", "folder_error", "read_definition", "read_results"]

#: What a folder to open must hold (the errors' words).
EXPECTED = ("a sweep's folder (sweep.json and results.jsonl) or a benchmark's (benchmark.json "
            "and results.jsonl)")


def folder_error(folder: str | os.PathLike[str], got: str) -> UsageError:
    """The one-line error of a folder that cannot be opened: ``open_dir: DIR: expected ...,
    got <got>``."""
    return UsageError.about("open_dir", "expected {what}, got {got}", value=os.fspath(folder),
                            what=EXPECTED, got=got)


def read_definition(folder: Path, file: str) -> dict[str, Any]:
    """``folder/file`` (a definition of version 1, a JSON object) with its rows' file beside
    it; a :func:`folder_error` otherwise."""
    path = folder / file
    try:
        spec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise folder_error(folder, f"an unreadable {file} ({type(err).__name__})") from None
    except ValueError:
        raise folder_error(folder, f"a {file} that is not valid JSON") from None
    if not isinstance(spec, dict):
        raise folder_error(folder, f"a {file} that is not a JSON object")
    if spec.get("version") != 1:
        raise folder_error(folder, f"a {file} of version {spec.get('version')!r}, not 1")
    if not (folder / RESULTS_FILE).is_file():
        raise folder_error(folder, f"{file} without {RESULTS_FILE}")
    return spec


def read_results(folder: Path, key_of: Callable[[Mapping[str, Any]], tuple[str, int]]
                 ) -> tuple[list[dict[str, Any]], str]:
    """The whole rows of ``folder/results.jsonl`` and a line saying how many lines were left
    out and why (``""`` for none)."""
    path = folder / RESULTS_FILE
    try:
        found = read_rows(path, key_of)
    except OSError as err:
        raise folder_error(folder, f"an unreadable {RESULTS_FILE} ({type(err).__name__})"
                           ) from None
    note = dropped_text(path, found.dropped).split("; ")[0] if found.dropped else ""
    return found.rows, note
