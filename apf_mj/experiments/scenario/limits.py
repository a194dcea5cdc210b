"""Limits on scenario input: a file's size, how deep its tables and arrays nest, how long its
strings and arrays are, checked before any expensive work (docs/reliability.md, "Limits").

A file is read no further than :data:`MAX_FILE_BYTES`; its text is scanned for its nesting
(:func:`scan_nesting`, one pass without recursion) before ``tomllib`` reads it, so that neither
tomllib's recursion (deep arrays and inline tables) nor its cost in long dotted keys (quadratic
in the number of parts) is ever reached; the parsed document, a dict given from Python and the
value of an override are checked again (:func:`check_nesting`) before anything copies or walks
them recursively. String and array lengths are checked where each key is parsed
(:mod:`.parse`), against the key's own bound or :data:`MAX_STRING_CHARS` and
:data:`MAX_ITEMS`.
"""

from __future__ import annotations

import os
import re
import stat
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

from apf_mj.errors import MAX_KEY_CHARS, ScenarioError
from apf_mj.experiments.scenario.spec import PathT, fmt_path

__all__ = [
    "MAX_FILE_BYTES", "MAX_DEPTH", "MAX_NAME_CHARS", "MAX_STRING_CHARS", "MAX_ITEMS",
    "MAX_VALUES", "LimitError", "read_limited", "check_text", "scan_nesting", "check_nesting",
    "loads", "toml_value", "short_key"
]

#: Largest scenario file read, in bytes (1 MiB; the shipped scenarios are under 2 KiB, 1000
#: obstacles take about 50 KiB, 1000 moving ones with 10-point paths about 480 KiB).
MAX_FILE_BYTES = 1 << 20
#: Deepest nesting of tables and arrays: the root table is level 1, ``obstacles`` 2, an
#: obstacle 3, its ``path`` 4 and a point of it 5.
MAX_DEPTH = 32
#: Longest ``name``, in characters.
MAX_NAME_CHARS = 200
#: Longest string of any other key (an import path ``module:Class`` included), and longest key.
MAX_STRING_CHARS = 1000
#: Longest array of a key that has no bound of its own (``obstacles``, ``waypoints`` and an
#: obstacle's ``path`` have theirs: 1000 items).
MAX_ITEMS = 10_000
#: Most values in one document (tables, arrays and scalars): a file of MAX_FILE_BYTES holds at
#: most about half a million; the bound is for dicts given from Python.
MAX_VALUES = 1_000_000

_DEPTH_EXPECTED = f"tables and arrays nested at most {MAX_DEPTH} levels deep"
_DEPTH_GOT = "deeper nesting"


class LimitError(ValueError):
    """A limit exceeded where no file is known yet (an override's value): ``key``, ``expected``
    and ``got`` as :class:`ScenarioError` takes them."""

    def __init__(self, key: str, expected: str, got: str, line: int | None = None) -> None:
        super().__init__(f"{key}: expected {expected}, got {got}" if key else
                         f"expected {expected}, got {got}")
        self.key, self.expected, self.got, self.line = key, expected, got, line

    def scenario_error(self, source: str) -> ScenarioError:
        """The same as a :class:`ScenarioError` of ``source``."""
        return ScenarioError(source, self.key, self.expected, self.got, line=self.line)


def short_key(text: str) -> str:
    """A dotted key as a message quotes it: at most :data:`apf_mj.errors.MAX_KEY_CHARS`."""
    if len(text) <= MAX_KEY_CHARS:
        return text
    return text[: MAX_KEY_CHARS - 3] + "..."


def _size_text(size: int) -> str:
    return f"{size} bytes" if size < 10 * 1024 else f"{size / (1 << 20):.1f} MiB"


def read_limited(path: str | os.PathLike[str], source: str) -> bytes:
    """The bytes of the file at ``path``, refused (one-line :class:`ScenarioError`) when it is
    larger than :data:`MAX_FILE_BYTES` before anything of it is read (``os.stat``), and read no
    further than that in any case (a file that grows, a device, a pipe)."""
    file = Path(path)
    try:
        info = file.stat()
    except OSError as err:
        raise _read_error(source, err) from None
    if stat.S_ISDIR(info.st_mode):
        raise ScenarioError(source, "", "a scenario file", "a directory")
    expected = f"a scenario file of at most {MAX_FILE_BYTES} bytes ({_size_text(MAX_FILE_BYTES)})"
    if info.st_size > MAX_FILE_BYTES:
        raise ScenarioError(source, "", expected, f"a file of {_size_text(info.st_size)}")
    try:
        with open(file, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except OSError as err:
        raise _read_error(source, err) from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(source, "", expected, f"more than {MAX_FILE_BYTES} bytes")
    return data


def _read_error(source: str, err: OSError) -> ScenarioError:
    """The one-line error of a scenario file that cannot be stated or read: missing, or the
    system's reason."""
    if isinstance(err, FileNotFoundError):
        return ScenarioError(source, "", "an existing scenario file", "no such file")
    return ScenarioError(source, "", "a readable scenario file",
                         f"{type(err).__name__}: {err.strerror}")


def check_text(text: str, source: str) -> None:
    """Scenario TOML ``text`` within :data:`MAX_FILE_BYTES` (counted in characters, which are
    never more than its bytes) and :data:`MAX_DEPTH` (:func:`scan_nesting`)."""
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError(source, "", f"scenario text of at most {MAX_FILE_BYTES} bytes",
                            f"{len(text)} characters")
    found = scan_nesting(text, MAX_DEPTH)
    if found is not None:
        line, key = found
        raise ScenarioError(source, short_key(key), _DEPTH_EXPECTED, _DEPTH_GOT, line=line)


# --------------------------------------------------------------------------------------------
# The text's nesting, scanned without parsing

_TOKENS = re.compile(
    r'"""(?:[^\\"]|\\.|"(?!""))*"""(?:""?)?'  # a multi-line basic string (with its end quotes)
    r"|'''(?:[^']|'(?!''))*'''(?:''?)?"  # a multi-line literal string
    r'|"(?:[^"\\\n]|\\.)*"'  # a basic string
    r"|'[^'\n]*'"  # a literal string
    r"|#[^\n]*"  # a comment
    r"|[\[\]{}=,.\n]",  # what opens, closes or separates
    re.DOTALL,
)


def _line_key(text: str, pos: int) -> str:
    """The key text of the line holding ``pos`` (up to its ``=``, or its table header)."""
    start = text.rfind("\n", 0, pos) + 1
    end = text.find("\n", start)
    line = text[start: end if end >= 0 else len(text)]
    head = line[: MAX_KEY_CHARS * 2]
    if head.lstrip().startswith("["):
        return head.strip().strip("[]").strip()
    return head.partition("=")[0].strip()


def scan_nesting(text: str, limit: int) -> tuple[int, str] | None:
    """Where TOML ``text`` first nests deeper than ``limit`` levels: ``(line, key)`` (the key as
    the line writes it), or None. One pass over the text's strings, comments and punctuation,
    no recursion, stopping at the first level too deep.

    Levels count as in the parsed document (the root table is 1): a table header's parts and
    a dotted key's parts are tables, ``[[...]]`` adds the array of tables, and each ``[`` and
    ``{`` of a value one more. Text that is not TOML is left to the parser: the scan only
    ever stops too deep nesting.
    """
    base = 1  # the level of the table the current header opened
    stack: list[tuple[str, int]] = []  # open arrays ("a") and inline tables ("t") with levels
    mode = "key"  # "key" (before =), "value" or "header"
    table = base  # the level of the table the current key is in
    parts = 0  # dots seen in the current key or header
    aot = 0  # 1 in an [[array of tables]] header
    parent = base  # the level a value opened now is inside of
    for match in _TOKENS.finditer(text):
        token = match.group()
        if len(token) != 1:
            continue  # a string or a comment
        if token == "\n":
            if not stack:
                mode, table, parts = "key", base, 0
        elif mode == "header":
            if token == ".":
                parts += 1
                if 2 + parts + aot > limit:
                    return text.count("\n", 0, match.start()) + 1, _line_key(text, match.start())
            elif token == "]":
                base = table = 2 + parts + aot
                mode, parts = "key", 0
        elif mode == "key":
            if token == ".":
                parts += 1
                if table + parts > limit:
                    return text.count("\n", 0, match.start()) + 1, _line_key(text, match.start())
            elif token == "=":
                mode, parent = "value", table + parts
            elif token == "[" and not stack:
                aot = 1 if text.startswith("[[", match.start()) else 0
                mode, parts = "header", 0
                if 2 + aot > limit:
                    return text.count("\n", 0, match.start()) + 1, _line_key(text, match.start())
            elif token == "}" and stack:  # an empty inline table, or one ending on a comma
                stack.pop()
                mode = "value"
                parent = stack[-1][1] if stack else base
        elif token in "[{":
            level = parent + 1
            if level > limit:
                return text.count("\n", 0, match.start()) + 1, _line_key(text, match.start())
            stack.append(("a" if token == "[" else "t", level))
            if token == "[":
                parent = level
            else:
                mode, table, parts = "key", level, 0
        elif token in "]}":
            if not stack:
                return None  # not TOML: the parser says where
            stack.pop()
            parent = stack[-1][1] if stack else base
        elif token == "," and stack and stack[-1][0] == "t":
            mode, table, parts = "key", stack[-1][1], 0
    return None


# --------------------------------------------------------------------------------------------
# A parsed value's nesting


def check_nesting(value: Any, path: PathT = ()) -> None:
    """``value``, found at ``path`` (the root table at ``()``), nests at most
    :data:`MAX_DEPTH` levels deep and holds at most :data:`MAX_VALUES` values; else
    :class:`LimitError` naming the first key too deep. No recursion; a value reached twice (a
    dict shared from Python) is counted twice, so nothing is walked without end."""
    todo: list[tuple[Any, PathT]] = [(value, path)]
    count = 0
    while todo:
        item, where = todo.pop()
        count += 1
        if count > MAX_VALUES:
            raise LimitError("", f"a scenario of at most {MAX_VALUES} values", "more values")
        if isinstance(item, Mapping):
            children: Any = ((str(k), v) for k, v in item.items())
        elif isinstance(item, (list, tuple)):
            children = enumerate(item)
        else:
            continue
        if len(where) + 1 > MAX_DEPTH:
            raise LimitError(short_key(fmt_path(where)), _DEPTH_EXPECTED, _DEPTH_GOT)
        todo.extend((v, (*where, k)) for k, v in children)


def loads(text: str, source: str) -> dict[str, Any]:
    """Scenario TOML ``text`` read within the limits: :func:`check_text`, then ``tomllib``
    (its syntax errors are left to the caller, a ``RecursionError`` becomes the nesting
    error), then :func:`check_nesting`."""
    check_text(text, source)
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise ScenarioError(source, "", _DEPTH_EXPECTED, _DEPTH_GOT) from None
    try:
        check_nesting(data)
    except LimitError as err:
        raise err.scenario_error(source) from None
    return data


def toml_value(text: str) -> Any:
    """The value of an override or a grid value: TOML (``2``, ``"a"``, ``[0, 1]``), else the
    bare text. :class:`LimitError` for text longer than :data:`MAX_FILE_BYTES` or nested
    deeper than :data:`MAX_DEPTH` (the value itself, not yet placed under its key)."""
    if len(text) > MAX_FILE_BYTES:
        raise LimitError("", f"a value of at most {MAX_FILE_BYTES} characters",
                         f"{len(text)} characters")
    toml = "v = " + text
    if scan_nesting(toml, MAX_DEPTH) is not None:
        raise LimitError("", _DEPTH_EXPECTED, _DEPTH_GOT)
    try:
        doc = tomllib.loads(toml)
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        raise LimitError("", _DEPTH_EXPECTED, _DEPTH_GOT) from None
    return doc["v"] if set(doc) == {"v"} else text
