"""One writer per output folder: an exclusive lock held on a folder while a command writes it.

``apf-mj run``, ``sweep``, ``benchmark`` and ``drive``, and the Python functions they sit on
(:func:`apf_mj.experiments.runner.run_into`, :func:`apf_mj.experiments.sweep.sweep`,
:func:`apf_mj.experiments.benchmark.benchmark`), write their folder inside
:func:`output_lock`. A second process that asks for a folder in use is refused at once with
:class:`~apf_mj.errors.FolderInUseError` (one line naming the folder and the holder's pid; exit
status 2 on the command line), before it writes anything.

The lock is ``flock(LOCK_EX | LOCK_NB)`` on the file :data:`LOCK_FILE` inside the folder, which
holds the holder's pid for the message. The kernel releases it when the holder's process ends,
however it ends (``kill -9`` included), so a lock is never stale. The holder removes the file as
it ends (a killed one leaves it, empty of any lock, and the next command takes it over); a
process that locked a file so removed sees that it is no longer the folder's and locks the new
one instead, so two processes never hold two files of one name. A process forked by the holder
(a sweep's workers) closes its copy of the lock as it starts, so a worker that outlives a killed
sweep does not keep the folder locked. The lock is not re-entrant: a second
:func:`output_lock` on a folder, in any thread or process, is refused while the first holds it,
so a function that writes a folder its caller holds takes the folder without locking it (as
:func:`~apf_mj.experiments.runner.run_into` does with ``locked=True``).
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import os
import weakref
from collections.abc import Iterator
from pathlib import Path

from apf_mj.errors import FolderInUseError, OutputError
from apf_mj.io import prepare_output_dir

__all__ = ["LOCK_FILE", "output_lock"]

#: The lock file inside a locked folder (it holds the holder's pid).
LOCK_FILE = ".apf-mj.lock"


class _Held:
    """The open lock file of one :func:`output_lock` (weakly referenced by the fork hook)."""

    def __init__(self, fd: int) -> None:
        self.fd = fd

    def close(self) -> None:
        fd, self.fd = self.fd, -1
        if fd >= 0:
            with contextlib.suppress(OSError):
                os.close(fd)


def _close_in_child(ref: weakref.ref[_Held]) -> None:
    held = ref()
    if held is not None:
        held.close()


def _read_holder(fd: int) -> int | None:
    """The pid the lock file names, or None (empty, unreadable or being written)."""
    try:
        return int(os.pread(fd, 32, 0).decode("ascii").split("\n", 1)[0])
    except (OSError, UnicodeDecodeError, ValueError):
        return None


@contextlib.contextmanager
def output_lock(path: str | os.PathLike[str], param: str = "out") -> Iterator[Path]:
    """Hold the output folder ``path`` (made if need be, checked by
    :func:`~apf_mj.io.prepare_output_dir`) for the block; yields it as a ``Path``.

    Raises :class:`~apf_mj.errors.FolderInUseError` (about the argument ``param``) if another
    block holds it, in this process or another, :class:`~apf_mj.errors.OutputError` if it
    cannot be made or written.
    """
    out = prepare_output_dir(path, param)
    held = _acquire(out, param)
    # a forked child (a worker) must not keep the lock alive if this process is killed
    os.register_at_fork(after_in_child=functools.partial(_close_in_child, weakref.ref(held)))
    try:
        text = f"{os.getpid()}\n".encode("ascii")
        with contextlib.suppress(OSError):  # the pid is for the message only (a full disk)
            os.pwrite(held.fd, text, 0)
            os.ftruncate(held.fd, len(text))
        yield out
    finally:
        with contextlib.suppress(OSError):  # removed while held, so no one locks it after
            os.unlink(out / LOCK_FILE)
        held.close()


def _acquire(out: Path, param: str) -> _Held:
    """The lock of the folder ``out``."""
    lock_path = out / LOCK_FILE
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as error:
            raise OutputError.about(
                param, "expected a writable folder, got {got!r} ({why})", got=str(out),
                why=f"{LOCK_FILE}: {error.strerror}"
            ) from None
        held = _Held(fd)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read_holder(fd)
            held.close()
            raise _in_use(out, param, holder) from None
        except OSError as error:  # a file system without locks
            held.close()
            raise OutputError.about(
                param, "expected a folder that can be locked, got {got!r} ({why})",
                got=str(out), why=error.strerror
            ) from None
        try:
            same = os.stat(lock_path).st_ino == os.fstat(fd).st_ino
        except OSError:
            same = False
        if same:
            return held
        held.close()  # the file its last holder removed as it ended: lock the new one


def _in_use(out: Path, param: str, pid: int | None) -> FolderInUseError:
    who = "another apf-mj command" if pid is None else f"another apf-mj command (pid {pid})"
    error = FolderInUseError.about(
        param, "expected a folder no other command is writing, got one in use by {who}; wait "
        "for it to end or use another {out}", value=str(out), who=who
    )
    error.pid = pid
    return error
