"""The user errors of apf-mj, in one place: each is one line for the user, exit status 2.

An error about an argument of a Python function names the argument (``"workers: expected an
integer >= 1, got 0"``) and keeps its name as ``param``; the command line writes the same
message with its own names for the arguments, its flags (:meth:`ApfError.worded`), so that
each check has one text and the library never names a flag.
"""

from __future__ import annotations

import string
from collections.abc import Mapping
from typing import Any

__all__ = [
    "ApfError", "ScenarioError", "UsageError", "SweepError", "OutputError", "ControllerSpecError",
    "one_line"
]


class _Wording(string.Formatter):
    """``{name}`` fields: the given values, else argument names as ``names`` writes them."""

    def __init__(self, names: Mapping[str, str] | None) -> None:
        self.names = names

    def get_value(self, key: Any, args: Any, kwargs: Mapping[str, Any]) -> Any:
        if key in kwargs:
            return kwargs[key]
        return key if self.names is None else self.names.get(key, key)


def _argument(param: str, value: Any, names: Mapping[str, str] | None) -> str:
    """The argument a message is about: ``param`` (``param: value``) in Python, its flag
    (``--flag value``) on the command line."""
    if names is None:
        return param if value is None else f"{param}: {value}"
    flag = names.get(param, param)
    return flag if value is None else f"{flag} {value}"


def _word(param: str, value: Any, detail: str, fields: Mapping[str, Any],
          names: Mapping[str, str] | None) -> str:
    return f"{_argument(param, value, names)}: {_Wording(names).vformat(detail, (), fields)}"


class ApfError(Exception):
    """Base of every user-facing error: its ``str`` is the one-line message."""

    #: The Python argument the error is about (:meth:`about`), or None.
    param: str | None = None

    @classmethod
    def about(cls, param: str, detail: str, /, value: Any = None, **fields: Any) -> Any:
        """The error of the argument ``param``: ``"param: detail"``, or ``"param: value:
        detail"`` where the message quotes the text given for it (``value``).

        ``detail`` is a :meth:`str.format` template whose fields are ``fields`` or, where no
        field has the name, the names of other arguments (``"expected {backend} ray"``).
        """
        error = cls(_word(param, value, detail, fields, None))
        error.param = param
        error._wording = (value, detail, fields)
        return error

    def worded(self, names: Mapping[str, str]) -> str:
        """The message with each argument written as ``names`` writes it (a command line's
        flags, ``{"workers": "--workers"}``): ``"--workers: expected ..."``, ``"--grid
        k=1:2:x: expected ..."``. The message itself where it names no argument."""
        if self.param is None:
            return str(self)
        value, detail, fields = self._wording
        return _word(self.param, value, detail, fields, names)


class UsageError(ApfError):
    """A user mistake: an invalid argument of a Python API or of the command line."""


class SweepError(UsageError, ValueError):
    """Invalid sweep input (grid, seeds, workers, backend, output folder): one-line message.

    Also a :class:`ValueError`, as invalid arguments of :func:`apf_mj.experiments.sweep.sweep`
    always were.
    """


class OutputError(ApfError):
    """An output folder or file that cannot be written."""


class ControllerSpecError(ApfError):
    """A controller that cannot be found, imported or built (registry, ``module:Class``)."""


def one_line(text: str) -> str:
    """``text`` with its control characters escaped, so an error message stays one line even
    when it quotes what the user typed (``--set $'a\\nb'``, a key ``"a\\nb"`` in a file)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class ScenarioError(ApfError):
    """One clear user-facing message: '<file>: <dotted.key>: expected <what>, got <value>'.

    The parts are kept as attributes: ``source`` (file path, possibly followed by the override
    that caused the error), ``key`` (dotted key, ``""`` for file-level errors), ``expected``,
    ``got`` and ``line`` (the line in the file, for TOML syntax and encoding errors, else None).
    """

    def __init__(
        self, source: str, key: str, expected: str, got: str, line: int | None = None
    ) -> None:
        super().__init__(source, key, expected, got, line)
        self.source = source
        self.key = key
        self.expected = expected
        self.got = got
        self.line = line
        #: Further keys the error is about (cross-field checks); used to attribute overrides.
        self.related: tuple[str, ...] = ()
        #: ``(file, param, value)`` when the error is blamed on an argument (:meth:`blamed_on`).
        self.blame: tuple[str | None, str, str] | None = None

    def blamed_on(self, param: str, value: str, file: str | None = None) -> ScenarioError:
        """This error as one of the argument ``param`` (the text ``value``), read with ``file``
        if given: its source is ``"file (param: value)"`` or ``"param: value"``, which
        :meth:`worded` writes with the argument's flag."""
        new = ScenarioError(self._source(None, (file, param, value)), self.key, self.expected,
                            self.got, self.line)
        new.related = self.related
        new.blame = (file, param, value)
        return new

    def _source(self, names: Mapping[str, str] | None,
                blame: tuple[str | None, str, str] | None) -> str:
        if blame is None:
            return self.source
        file, param, value = blame
        argument = _argument(param, value, names)
        return argument if file is None else f"{file} ({argument})"

    def worded(self, names: Mapping[str, str]) -> str:
        """The message with the argument it is blamed on written as ``names`` writes it."""
        return self._message(self._source(names, self.blame))

    def _message(self, source: str) -> str:
        where = source if self.line is None else f"{source}:{self.line}"
        head = f"{where}: {self.key}" if self.key else where
        return one_line(f"{head}: expected {self.expected}, got {self.got}")

    @property
    def message(self) -> str:
        """The one-line message."""
        return self._message(self.source)

    def __str__(self) -> str:
        return self.message
