"""The user errors of apf-mj, in one place: each is one line for the user, exit status 2
(:class:`OutputWriteError`, an output the machine could not write, exit status 74).

An error about an argument of a Python function names the argument (``"workers: expected an
integer >= 1, got 0"``) and keeps its name as ``param``; the command line writes the same
message with its own names for the arguments, its flags (:meth:`ApfError.worded`), so that
each check has one text and the library never names a flag. Other library text that names
arguments (a scenario's notes, part of a message) is a :class:`Worded` string, worded the same
way.
"""

from __future__ import annotations

import difflib
import reprlib
import string
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = [
    "ApfError", "ScenarioError", "UsageError", "SweepError", "OutputError", "ControllerSpecError",
    "RobotModelError", "FolderInUseError", "OutputWriteError", "ResumeWarning", "Argument",
    "Worded", "did_you_mean", "one_line", "short_repr", "wording", "MotorError"
]

#: Longest text of an argument quoted in a message (an override, a grid value, a path).
MAX_QUOTED_CHARS = 300
#: Longest dotted key quoted in a message.
MAX_KEY_CHARS = 120


def short_repr(value: Any, limit: int = MAX_QUOTED_CHARS) -> str:
    """``repr(value)`` of at most ``limit`` characters, bounded in time too: a value nested
    deep, a long string or a huge list is never written out in full (``reprlib``, no unbounded
    recursion), and a value whose ``repr`` fails is named by its type."""
    r = reprlib.Repr()
    r.maxlevel = 6
    r.maxdict = r.maxlist = r.maxtuple = r.maxset = r.maxfrozenset = r.maxdeque = 40
    r.maxarray = 40
    r.maxstring = r.maxother = r.maxlong = 2 * limit
    try:
        text = r.repr(value)
    except Exception:  # a repr that raises, an int too long to write
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _shorten(text: str, limit: int) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


#: Longer words get no suggestion (difflib's cost grows with the word's length).
_SUGGEST_MAX_CHARS = 100


@dataclass(frozen=True)
class Argument:
    """A field of a message that quotes an argument: ``param: value`` in Python, ``--flag
    value`` on the command line (``param`` alone, or its flag, without a value)."""

    param: str
    value: Any = None


class _Wording(string.Formatter):
    """``{name}`` fields: the given values (an :class:`Argument` as ``names`` writes it), else
    argument names as ``names`` writes them, else the library's ``phrases``, else the name."""

    def __init__(self, names: Mapping[str, str] | None,
                 phrases: Mapping[str, str] | None = None) -> None:
        self.names = names
        self.phrases = phrases or {}

    def get_value(self, key: Any, args: Any, kwargs: Mapping[str, Any]) -> Any:
        if key in kwargs:
            value = kwargs[key]
            if isinstance(value, Argument):
                return _argument(value.param, value.value, self.names)
            return value
        if self.names is not None and key in self.names:
            return self.names[key]
        return self.phrases.get(key, key)

    def convert_field(self, value: Any, conversion: str | None) -> Any:
        if conversion == "r":  # a value the user gave: quoted, shortened
            return short_repr(value)
        return super().convert_field(value, conversion)


def _argument(param: str, value: Any, names: Mapping[str, str] | None) -> str:
    """The argument a message is about: ``param`` (``param: value``) in Python, its flag
    (``--flag value``) on the command line."""
    if value is not None:
        value = _shorten(str(value), MAX_QUOTED_CHARS)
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
        k=1:2:x: expected ..."``. A message that is a :class:`Worded` string, its
        :meth:`Worded.worded`; the message itself where it names no argument."""
        if self.param is None:
            message = self.args[0] if len(self.args) == 1 else None
            return message.worded(names) if isinstance(message, Worded) else str(self)
        value, detail, fields = self._wording
        return _word(self.param, value, detail, fields, names)


class Worded(str):
    """Library text that names arguments (a :attr:`Scenario.notes` line, part of a message):
    as a ``str`` the Python wording, :meth:`worded` the command line's.

    ``template`` is a :meth:`str.format` template whose fields are ``fields`` (an
    :class:`Argument` quotes an argument), else argument names, else ``phrases``: what the
    library says of something the command line may say its own way (``names`` then gives
    the command line's words for it).
    """

    _template: str
    _phrases: dict[str, str]
    _fields: dict[str, Any]

    def __new__(cls, template: str, /, phrases: Mapping[str, str] | None = None,
                **fields: Any) -> Worded:
        phrases = dict(phrases or {})
        self = super().__new__(cls, _Wording(None, phrases).vformat(template, (), fields))
        self._template, self._phrases, self._fields = template, phrases, fields
        return self

    def worded(self, names: Mapping[str, str]) -> str:
        """The text with arguments and phrases written as ``names`` writes them."""
        return _Wording(names, self._phrases).vformat(self._template, (), self._fields)

    def __reduce__(self) -> Any:
        return _worded, (type(self), self._template, self._phrases, self._fields)


def _worded(cls: type[Worded], template: str, phrases: dict[str, str],
            fields: dict[str, Any]) -> Worded:
    return cls(template, phrases, **fields)


def wording(text: Any, names: Mapping[str, str]) -> str:
    """``text`` as ``names`` words it: a :class:`Worded` string or an :class:`ApfError` through
    their ``worded``, anything else as ``str`` gives it."""
    if isinstance(text, (Worded, ApfError)):
        return text.worded(names)
    return str(text)


class UsageError(ApfError):
    """A user mistake: an invalid argument of a Python API or of the command line."""


class SweepError(UsageError, ValueError):
    """Invalid sweep input (grid, seeds, workers, backend, output folder): one-line message.

    Also a :class:`ValueError`, as invalid arguments of :func:`apf_mj.experiments.sweep.sweep`
    always were.
    """


class MotorError(UsageError):
    """A wheel motor that cannot be found or is ill-described (:mod:`apf_mj.sim.motors`): an
    unknown motor named in a robot file (``"my_robot.xml: text 'motor': expected the name of
    a motor (one of ...), got 'xm43' (did you mean 'xm430_w210_12v'?)"``), a robot's actuator
    that is not the motor it names, invalid figures given to ``Motor`` or ``register_motor``."""


class OutputError(ApfError):
    """An output folder or file that cannot be written."""


class FolderInUseError(OutputError):
    """An output folder that another apf-mj command (another process) is writing; ``pid`` is
    that process's id, or None where it could not be read."""

    pid: int | None = None


class OutputWriteError(ApfError):
    """An output that could not be written while a command ran: a full disk, a folder made
    read-only or removed meanwhile. Not a user mistake: exit status 74 (sysexits' EX_IOERR).

    ``str`` is one line naming the file and the cause (``"cannot write out/run.mcap: No space
    left on device"``), then ``note`` where there is one (what was kept); ``path``, ``errno``
    (None where the cause is not an ``OSError``) and ``cause`` (the system's words) are kept.
    """

    def __init__(self, path: object, cause: BaseException | str, note: str | None = None
                 ) -> None:
        self.path = str(path)
        self.errno: int | None = getattr(cause, "errno", None)
        if isinstance(cause, OSError) and cause.strerror:
            self.cause = cause.strerror
        else:
            lines = str(cause).strip().splitlines()
            self.cause = lines[0] if lines else type(cause).__name__
        self.note = note
        message = f"cannot write {self.path}: {self.cause}"
        super().__init__(one_line(message if note is None else f"{message} ({note})"))

    def noted(self, note: str) -> OutputWriteError:
        """The same error with ``note`` (what the command kept, how to resume) added."""
        new = OutputWriteError(self.path, self.cause, note)
        new.errno = self.errno
        return new


class ResumeWarning(UserWarning):
    """Rows of a results file that resuming could not use (corrupt, partial or not of the row
    schema): they are dropped, and their runs are run again (``warnings.warn``; the command
    line prints it as one line)."""


class ControllerSpecError(ApfError):
    """A controller that cannot be found, imported or built (registry, ``module:Class``)."""


class RobotModelError(UsageError):
    """A robot's MJCF file that breaks the robot contract (``docs/robots.md``): missing, not
    valid MJCF, or lacking an element the testbed reads.

    One line naming the file, the element and what was expected: ``"my_robot.xml: joint
    'left_wheel': expected a hinge joint named 'left_wheel' (the left wheel), got none"``.
    The parts are kept: ``file`` (the path as given), ``element`` (``"joint 'left_wheel'"``;
    ``""`` for the file as a whole), ``expected``, ``got`` and ``inside`` (False where the
    file itself is missing).
    """

    def __init__(self, file: str, element: str, expected: str, got: str, *,
                 inside: bool = True) -> None:
        self.file, self.element, self.expected, self.got = str(file), element, expected, got
        self.inside = inside
        shown = _shorten(self.file, MAX_QUOTED_CHARS)
        head = f"{shown}: {element}" if element else shown
        super().__init__(one_line(f"{head}: expected {expected}, got {got}"))

    def scenario_error(self, source: str, key: str = "robot") -> ScenarioError:
        """The same fault as a scenario's: ``"env.toml: robot: expected <what> in <file>, got
        <what>"``."""
        shown = _shorten(self.file, MAX_QUOTED_CHARS)
        expected = f"{self.expected} in {shown}" if self.inside else self.expected
        return ScenarioError(source, key, expected, self.got)


def did_you_mean(word: Any, choices: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the choice nearest ``word``
    (:func:`difflib.get_close_matches`), ``""`` where none is near or ``word`` is not a short
    string: what a message about an unknown key, kind or name appends to its ``got``."""
    if not isinstance(word, str) or not word or len(word) > _SUGGEST_MAX_CHARS:
        return ""
    near = difflib.get_close_matches(word, [c for c in choices if isinstance(c, str)], n=1)
    return f" (did you mean {near[0]!r}?)" if near else ""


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
        """The message with the argument it is blamed on (and any argument its ``expected``
        names, a :class:`Worded` string) written as ``names`` writes it."""
        return self._message(self._source(names, self.blame), wording(self.expected, names))

    def _message(self, source: str, expected: str) -> str:
        where = source if self.line is None else f"{source}:{self.line}"
        head = f"{where}: {_shorten(self.key, MAX_KEY_CHARS)}" if self.key else where
        return one_line(f"{head}: expected {expected}, got {self.got}")

    @property
    def message(self) -> str:
        """The one-line message."""
        return self._message(self.source, self.expected)

    def __str__(self) -> str:
        return self.message
