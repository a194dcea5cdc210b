"""The user errors of apf-mj, in one place: each is one line for the user, exit status 2."""

from __future__ import annotations

__all__ = [
    "ApfError", "ScenarioError", "UsageError", "SweepError", "OutputError", "ControllerSpecError",
    "one_line"
]


class ApfError(Exception):
    """Base of every user-facing error: its ``str`` is the one-line message."""


class UsageError(ApfError):
    """A user mistake on the command line."""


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

    @property
    def message(self) -> str:
        """The one-line message."""
        where = self.source if self.line is None else f"{self.source}:{self.line}"
        head = f"{where}: {self.key}" if self.key else where
        return one_line(f"{head}: expected {self.expected}, got {self.got}")

    def __str__(self) -> str:
        return self.message
