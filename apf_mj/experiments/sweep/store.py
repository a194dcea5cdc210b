"""A sweep's files: ``results.jsonl`` (one line per run, appended as runs finish) and
``sweep.json`` (the sweep's definition), and resuming a sweep from them.

Each line is appended with one ``write`` call and ``fsync``, so a crash leaves at most a partial
last line, and a write the system refuses (a full disk) leaves none. Resuming keeps every
(cell, seed) already in the file with a whole summary (every contract key) or an error's text
(failures are deterministic and final) except the runs whose worker crashed, and drops partial,
corrupt, repeated lines and rows not of the row schema, saying how many and why
(:class:`~apf_mj.errors.ResumeWarning`). A folder whose definition differs is refused rather
than mixed.
"""

from __future__ import annotations

import contextlib
import json
import os
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

from apf_mj.errors import ResumeWarning, SweepError
from apf_mj.experiments.scenario import Scenario
from apf_mj.experiments.sweep.grid import canonical
from apf_mj.experiments.sweep.task import CRASH_ERROR
from apf_mj.io import json_ready, prepare_output_dir, write_json_atomic, write_text_atomic, writing
from apf_mj.sim.summary import SUMMARY_KEYS

__all__ = [
    "DEFINITION_FILE", "DROP_REASONS", "RESULTS_FILE", "RowWriter", "RowsRead",
    "check_definition", "definition", "dropped_text", "open_results", "read_rows", "row_key",
    "row_problem", "sweep_key"
]

#: Result rows, one JSON line per run.
RESULTS_FILE = "results.jsonl"
#: The sweep's definition, checked when a sweep resumes into a folder.
DEFINITION_FILE = "sweep.json"
#: Parts of the definition that must match for a sweep to resume into a folder.
_COMPARED = ("scenario", "grid", "seeds", "controller")
_SUMMARY_KEYS = frozenset(SUMMARY_KEYS)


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


class RowsRead(NamedTuple):
    """What :func:`read_rows` found in a results file."""

    rows: list[dict[str, Any]]
    """The valid rows, in file order, the first of each run only."""
    dirty: bool
    """Whether the file needs rewriting (a line dropped, or a last line without its newline)."""
    dropped: dict[str, int]
    """The lines dropped, counted by reason (a key of :data:`DROP_REASONS`)."""


#: Why a line of a results file is dropped on resume (its run is run again, except a repeat).
DROP_REASONS: dict[str, str] = {
    "corrupt": "corrupt or cut short",
    "no_key": "without its run's identity",
    "schema": "not of the row schema (a summary without every contract key, or no error text)",
    "repeated": "repeating a run",
}


def row_problem(row: Any) -> str | None:
    """Why ``row`` (a results line as JSON) does not hold a finished run, or None: a finished
    run has a summary with every key of :data:`~apf_mj.sim.summary.SUMMARY_KEYS` and no error,
    or no summary (``null``) and an error's text."""
    summary, error = row.get("summary"), row.get("error")
    if summary is None:
        return None if isinstance(error, str) and error.strip() else "schema"
    if error is not None or not isinstance(summary, dict) or not _SUMMARY_KEYS <= summary.keys():
        return "schema"
    return None


def read_rows(path: Path, key_of: Callable[[Mapping[str, Any]], tuple[str, int]] = sweep_key
              ) -> RowsRead:
    """The valid rows of a results file, whether it needs rewriting and the lines dropped by
    reason (:class:`RowsRead`); ``key_of`` gives a row's identity (raising ``KeyError`` or
    ``TypeError`` for a row that has none). A line is dropped if it is not a JSON object, has no
    identity, does not hold a finished run (:func:`row_problem`) or repeats a run already read."""
    if not path.exists():
        return RowsRead([], False, {})
    data = path.read_bytes()
    rows: list[dict[str, Any]] = []
    seen: set[tuple[str, int]] = set()
    dropped: dict[str, int] = {}
    for line in data.split(b"\n"):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except ValueError:
            row = None
        problem = "corrupt" if not isinstance(row, dict) else None
        key = None
        if problem is None:
            try:
                key = key_of(row)
            except (KeyError, TypeError):
                problem = "no_key"
        if problem is None:
            problem = row_problem(row) or ("repeated" if key in seen else None)
        if problem is not None:
            dropped[problem] = dropped.get(problem, 0) + 1
            continue
        seen.add(key)
        rows.append(row)
    dirty = bool(dropped) or (bool(data) and not data.endswith(b"\n"))
    return RowsRead(rows, dirty, dropped)


def dropped_text(path: Path, dropped: Mapping[str, int]) -> str:
    """One line saying how many lines of ``path`` were dropped and why."""
    count = sum(dropped.values())
    why = ", ".join(f"{n} {DROP_REASONS.get(reason, reason)}" for reason, n in dropped.items())
    return f"{path}: {count} line{'s' if count != 1 else ''} dropped: {why}; the runs missing " \
        "are run again"


def _line(row: Mapping[str, Any]) -> bytes:
    return (json.dumps(json_ready(dict(row)), allow_nan=False) + "\n").encode("utf-8")


class RowWriter:
    """Appends one line per row: one ``write`` call, then ``fsync``.

    A write the system refuses (a full disk, a folder made read-only) raises
    :class:`~apf_mj.errors.OutputWriteError` naming the file, after cutting off whatever part of
    the line was written, so the file keeps only whole lines.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        with writing(path):
            self._fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def write(self, row: Mapping[str, Any]) -> None:
        """Append ``row`` as one line and flush it to disk."""
        data = _line(row)
        with writing(self.path):
            start = os.lseek(self._fd, 0, os.SEEK_END)
            try:
                written = os.write(self._fd, data)
                while written < len(data):  # a short write (disk nearly full): finish the line
                    written += os.write(self._fd, data[written:])
                os.fsync(self._fd)
            except OSError:
                with contextlib.suppress(OSError):  # no part of the line stays
                    os.ftruncate(self._fd, start)
                raise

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
    old_rows, dirty, dropped = read_rows(results, key_of)
    if dropped:
        warnings.warn(dropped_text(results, dropped), ResumeWarning, stacklevel=2)
    kept = [r for r in old_rows if not str(r.get("error") or "").startswith(CRASH_ERROR)]
    if len(kept) != len(old_rows):
        old_rows, dirty = kept, True
    if dirty:
        write_text_atomic(results, b"".join(_line(r) for r in old_rows).decode())
    write_json_atomic(out_dir / file, definition)
    return out_dir, old_rows, RowWriter(results)
