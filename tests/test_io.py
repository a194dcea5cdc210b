"""Output folders are checked before work; files are written atomically and as strict JSON."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from apf_mj.io import OutputError, json_ready, prepare_output_dir, write_json_atomic


def test_prepare_creates_and_rejects(tmp_path):
    assert prepare_output_dir(tmp_path / "a" / "b").is_dir()
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(OutputError, match="--out"):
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
