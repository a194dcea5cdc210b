"""A sweep's files: ``results.jsonl`` (one line per run, appended as runs finish) and
``sweep.json`` (the sweep's definition), and resuming a sweep from them.

Each line is appended with one ``write`` call and ``fsync``, so a crash leaves at most a partial
last line. Resuming keeps every (cell, seed) already in the file with a summary or an error
(failures are deterministic and final) except the runs whose worker crashed, and drops partial,
corrupt or repeated lines. A folder whose definition differs is refused rather than mixed.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from apf_mj.errors import SweepError
from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.sweep.grid import canonical
from apf_mj.experiments.sweep.task import CRASH_ERROR
from apf_mj.io import json_ready, prepare_output_dir, write_json_atomic, write_text_atomic

__all__ = [
    "DEFINITION_FILE", "RESULTS_FILE", "RowWriter", "check_definition", "definition",
    "open_results", "read_rows", "row_key", "sweep_key"
]

#: Result rows, one JSON line per run.
RESULTS_FILE = "results.jsonl"
#: The sweep's definition, checked when a sweep resumes into a folder.
DEFINITION_FILE = "sweep.json"
#: Parts of the definition that must match for a sweep to resume into a folder.
_COMPARED = ("scenario", "grid", "seeds", "controller")


def definition(
    base: Scenario,
    grid: dict[str, list[Any]],
    seeds: list[int],
    scenario_path: str | None,
    controller: str | None = None,
) -> dict[str, Any]:
    """The sweep's definition as ``sweep.json`` holds it."""
    return json_ready(
        {
            "version": 1,
            "scenario_path": scenario_path if scenario_path is not None else base.source,
            "scenario": base.to_dict(),
            "grid": grid,
            "seeds": seeds,
            "controller": controller,
        }
    )


def check_definition(out: Path, definition: dict[str, Any],
                     file: str = DEFINITION_FILE) -> None:
    """Refuse a folder that holds another sweep (read-only; nothing is written).

    The parts compared are the definition's ``"compared"`` list where it has one (a benchmark),
    else the sweep's scenario, grid, seeds and controller. ``file`` is the definition's name.
    """
    if out.exists() and not out.is_dir():
        raise SweepError.about("out", "expected a folder, got the file {got!r}", got=str(out))
    path = out / file
    what = "sweep" if file == DEFINITION_FILE else Path(file).stem
    if not path.exists():
        if (out / RESULTS_FILE).exists():
            raise SweepError.about(
                "out", "{results} exists without {file}; expected a folder of one {what} (use "
                "another {out})", value=out, results=RESULTS_FILE, file=file, what=what
            )
        return
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise SweepError.about(
            "out", "expected a readable {file}, got {kind}", value=out, file=file,
            kind=type(err).__name__
        ) from None
    new = json.loads(json.dumps(definition))
    for part in new.get("compared", _COMPARED):
        if not isinstance(old, dict) or old.get(part) != new.get(part):
            raise SweepError.about(
                "out", "{file} describes a different {what} (its {part!r} entry differs); "
                "expected the same {what} to resume, or use another {out}", value=out,
                file=file, what=what, part=part
            )


def row_key(cell: Mapping[str, Any], seed: int) -> tuple[str, int]:
    """The identity of a run in results.jsonl: its cell (canonical JSON) and its seed."""
    return canonical(dict(cell)), seed


def sweep_key(row: Mapping[str, Any]) -> tuple[str, int]:
    """A sweep row's identity (:func:`row_key` of its cell and seed); ``KeyError`` or
    ``TypeError`` for a row without them."""
    if not isinstance(row["cell"], dict) or not isinstance(row["seed"], int):
        raise TypeError("a row needs a cell table and an integer seed")
    return row_key(row["cell"], row["seed"])


def read_rows(path: Path, key_of: Callable[[Mapping[str, Any]], tuple[str, int]] = sweep_key
              ) -> tuple[list[dict[str, Any]], bool]:
    """Valid rows of a results file and whether the file needs rewriting (partial lines);
    ``key_of`` gives a row's identity (raising for a row that has none)."""
    if not path.exists():
        return [], False
    data = path.read_bytes()
    rows: list[dict[str, Any]] = []
    seen: set[tuple[str, int]] = set()
    dirty = bool(data) and not data.endswith(b"\n")
    for line in data.split(b"\n"):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except ValueError:
            dirty = True
            continue
        try:
            key = key_of(row)
        except (KeyError, TypeError):
            key = None
        ok = key is not None and (
            isinstance(row.get("summary"), dict) or isinstance(row.get("error"), str)
        )
        if not ok:
            dirty = True
            continue
        if key in seen:
            dirty = True
            continue
        seen.add(key)
        rows.append(row)
    return rows, dirty


def _line(row: Mapping[str, Any]) -> bytes:
    return (json.dumps(json_ready(dict(row)), allow_nan=False) + "\n").encode("utf-8")


class RowWriter:
    """Appends one line per row: one ``write`` call, then ``fsync``."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def write(self, row: Mapping[str, Any]) -> None:
        """Append ``row`` as one line and flush it to disk."""
        data = _line(row)
        written = os.write(self._fd, data)
        while written < len(data):  # a short write (disk nearly full): finish the line
            written += os.write(self._fd, data[written:])
        os.fsync(self._fd)

    def close(self) -> None:
        """Close the file."""
        os.close(self._fd)


def open_results(
    out: str | os.PathLike[str], definition: dict[str, Any],
    key_of: Callable[[Mapping[str, Any]], tuple[str, int]] = sweep_key,
    file: str = DEFINITION_FILE,
) -> tuple[Path, list[dict[str, Any]], RowWriter]:
    """Create or resume the sweep folder ``out`` (checked with :func:`check_definition`).

    Returns the folder, the rows it already holds (without the runs whose worker crashed: the
    cause may have been the machine's, a kill or memory, so they are redone; a run that raised
    is final, it would raise again) and a writer appending to its results file. The file is
    rewritten without partial, corrupt or dropped lines, so that appended lines stay lines, and
    the definition (``file``, ``sweep.json`` for a sweep) is written. ``key_of`` gives a row's
    identity.
    """
    out_dir = prepare_output_dir(out)
    results = out_dir / RESULTS_FILE
    old_rows, dirty = read_rows(results, key_of)
    kept = [r for r in old_rows if not str(r.get("error") or "").startswith(CRASH_ERROR)]
    if len(kept) != len(old_rows):
        old_rows, dirty = kept, True
    if dirty:
        write_text_atomic(results, b"".join(_line(r) for r in old_rows).decode())
    write_json_atomic(out_dir / file, definition)
    return out_dir, old_rows, RowWriter(results)
