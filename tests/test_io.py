"""Output folders are checked before work; files are written atomically and as strict JSON."""

from __future__ import annotations

import errno
import io
import json
import math
import os
import stat

import numpy as np
import pytest

from apf_mj.io import (
    GuardedStream,
    OutputError,
    OutputWriteError,
    atomic_file,
    json_ready,
    prepare_output_dir,
    temporary_file,
    write_json_atomic,
    write_text_atomic,
)


def test_prepare_creates_and_rejects(tmp_path):
    assert prepare_output_dir(tmp_path / "a" / "b").is_dir()
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(OutputError, match="^out: expected a folder"):
        prepare_output_dir(f)
    if os.geteuid() != 0:  # root may write anywhere
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        with pytest.raises(OutputError, match="writable"):
            prepare_output_dir(ro / "x")


def test_json_is_strict_and_atomic(tmp_path):
    target = tmp_path / "s.json"
    write_json_atomic(target, {"a": np.float64(1.5), "b": math.inf, "c": [np.int64(2)]})
    assert json.loads(target.read_text()) == {"a": 1.5, "b": None, "c": [2]}
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]  # no temporary left behind
    with pytest.raises(TypeError):
        write_json_atomic(target, {"x": object()})
    assert json.loads(target.read_text())["a"] == 1.5  # the old file survives a failed write
    assert json_ready((1, np.nan)) == [1, None]


def test_outputs_get_the_permissions_of_a_plainly_created_file(tmp_path):
    """Not mkstemp's owner-only 0600: 0666 less the umask, like any file the user creates."""
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    atomic = tmp_path / "atomic.txt"
    write_text_atomic(atomic, "x")
    assert stat.S_IMODE(atomic.stat().st_mode) == stat.S_IMODE(plain.stat().st_mode)
    old = os.umask(0o077)
    try:
        fd, tmp = temporary_file(tmp_path / "private.txt")
        os.close(fd)
        assert stat.S_IMODE(os.stat(tmp).st_mode) == 0o600
    finally:
        os.umask(old)
    assert os.umask(old) == old  # the umask was put back


def test_a_write_the_system_refuses_is_one_error_naming_the_file(tmp_path):
    target = tmp_path / "s.json"
    target.write_text("old")
    with pytest.raises(OutputWriteError) as caught:
        with atomic_file(target) as handle:
            handle.write(b"new, half")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert str(caught.value) == f"cannot write {target}: No space left on device"
    assert caught.value.errno == errno.ENOSPC and caught.value.path == str(target)
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["s.json"]
    gone = tmp_path / "gone" / "summary.json"  # a folder removed meanwhile
    with pytest.raises(OutputWriteError, match=f"^cannot write {gone}: No such file or directory$"):
        write_text_atomic(gone, "x")
    noted = caught.value.noted("summary.json is written")
    assert str(noted) == f"cannot write {target}: No space left on device (summary.json is written)"
    assert noted.errno == errno.ENOSPC


def test_a_guarded_stream_keeps_the_first_error_and_the_position():
    class Full(io.BytesIO):
        def write(self, data):
            if self.tell() + len(data) > 10:
                raise OSError(errno.ENOSPC, "full")
            return super().write(data)

    raw = Full()
    with pytest.raises(OSError, match="full"):
        with GuardedStream(raw) as stream:
            assert stream.write(b"12345678") == 8
            assert stream.write(b"abcdef") == 6  # refused, kept quiet
            assert stream.write(b"xy") == 2 and stream.tell() == 16
            assert stream.seek(0, os.SEEK_END) == 16 and stream.seek(4) == 4
            stream.flush()
            raise RuntimeError("the writer's own words for it")
    assert raw.getvalue() == b"12345678"
    with GuardedStream(io.BytesIO()) as stream:  # no error: nothing raised
        stream.write(b"ok")
