"""Writing run outputs safely: atomic files and output folders checked before any work."""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from apf_mj.errors import OutputError, OutputWriteError

__all__ = [
    "OutputError", "OutputWriteError", "prepare_output_dir", "write_json_atomic",
    "write_text_atomic", "json_ready", "temporary_file", "atomic_file", "writing",
    "GuardedStream"
]


def prepare_output_dir(path: str | os.PathLike[str], param: str = "out") -> Path:
    """Check that ``path`` can hold outputs, creating it; raise :class:`OutputError` (about
    the argument ``param``) if not.

    Called before any simulation time is spent so a bad folder fails fast.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise OutputError.about(param, "expected a folder, got the file {got!r}", got=str(out))
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=out, prefix=".write-test-", delete=True)
        probe.close()
    except OSError as error:
        raise OutputError.about(
            param, "expected a writable folder, got {got!r} ({why})", got=str(out),
            why=error.strerror
        ) from None
    return out


@contextlib.contextmanager
def writing(path: str | os.PathLike[str]) -> Iterator[None]:
    """A block that writes ``path``: an ``OSError`` raised in it (a full disk, a folder made
    read-only or removed meanwhile) is raised as :class:`OutputWriteError` naming ``path`` and
    the cause, in one line."""
    try:
        yield
    except OSError as error:
        raise OutputWriteError(os.fspath(path), error) from error


def json_ready(value: Any) -> Any:
    """Convert numpy scalars and non-finite floats so the value is strict JSON."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json_atomic(path: str | os.PathLike[str], payload: Any) -> None:
    """Write ``payload`` as indented JSON to ``path`` via a temporary file and a rename
    (:class:`OutputWriteError` if the system cannot)."""
    text = json.dumps(json_ready(payload), indent=2, sort_keys=False, allow_nan=False) + "\n"
    write_text_atomic(path, text)


def temporary_file(target: Path) -> tuple[int, str]:
    """A new temporary file beside ``target``, to be renamed onto it when complete: its open
    descriptor and path. It gets the permissions of a plainly created file (0666 less the
    umask), not ``mkstemp``'s owner-only 0600, so outputs are as readable as any other file."""
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    mask = os.umask(0o022)  # reading the umask means setting it; put it straight back
    os.umask(mask)
    os.fchmod(fd, 0o666 & ~mask)
    return fd, tmp


@contextlib.contextmanager
def atomic_file(path: str | os.PathLike[str], mode: str = "wb") -> Iterator[IO[Any]]:
    """A file opened for writing beside ``path`` that replaces ``path`` once the block ends
    without an exception (flushed and synced first); removed otherwise, leaving ``path`` as it
    was. An ``OSError`` on the way (the block's writes included) is raised as
    :class:`OutputWriteError` naming ``path``."""
    target = Path(path)
    with writing(target):
        fd, tmp = temporary_file(target)
    try:
        with writing(target):
            with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as handle:
                yield handle
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):  # a folder made read-only or removed keeps it
            Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename
    (:class:`OutputWriteError` if the system cannot)."""
    with atomic_file(path, "w") as handle:
        handle.write(text)


class GuardedStream:
    """A binary file handed to a writer that reports each failed write of its own (foxglove's
    MCAP writer logs one line per message after a full disk): the first ``OSError`` is kept
    instead of raised, and the writes after it are dropped while the position moves on as if
    they were made; the ``with`` block raises the error at its end, in place of whatever the
    writer raised for it. Offers ``write``, ``seek``, ``tell`` and ``flush``."""

    def __init__(self, stream: IO[bytes]) -> None:
        self._stream = stream
        self._pos = self._end = 0  # where the writer believes it is, and the file's end
        #: The first error, or None.
        self.error: OSError | None = None

    def __enter__(self) -> GuardedStream:
        return self

    def __exit__(self, kind: Any, value: Any, traceback: Any) -> None:
        if self.error is not None and not isinstance(
                value, (KeyboardInterrupt, SystemExit, GeneratorExit)):
            raise self.error

    def _real(self, method: str, *args: Any) -> bool:
        """Call the file's ``method``; False once an error has been kept."""
        if self.error is None:
            try:
                getattr(self._stream, method)(*args)
                return True
            except OSError as error:
                self.error = error
        return False

    def write(self, data: bytes) -> int:
        """Write ``data`` (dropped after an error)."""
        self._real("write", data)
        self._pos += len(data)
        self._end = max(self._end, self._pos)
        return len(data)

    def seek(self, offset: int, whence: int = os.SEEK_SET) -> int:
        """Move in the file (only the position, after an error)."""
        start = {os.SEEK_SET: 0, os.SEEK_CUR: self._pos, os.SEEK_END: self._end}[whence]
        self._pos = start + offset
        self._real("seek", self._pos)
        return self._pos

    def tell(self) -> int:
        """The position in the file."""
        return self._pos

    def flush(self) -> None:
        """Flush the file (nothing after an error)."""
        self._real("flush")
