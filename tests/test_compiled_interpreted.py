"""One text, two ways of running it: the compiled extensions and their own .py files
(APF_MJ_INTERPRETED=1) give every shipped scenario the same verdicts and figures within 1e-9."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from test_golden import assert_close

from apf_mj._sources import ENV_VAR
from apf_mj.sim import driver

ROOT = Path(__file__).resolve().parent.parent
RECORD = f"""
import json, runpy, sys
import apf_mj.sim.driver as d
module = runpy.run_path({str(ROOT / "tools" / "record_golden.py")!r})
print(json.dumps({{"compiled": d.COMPILED, "figures": module["record"]()}}))
"""


def _interpreted(code: str) -> dict:
    env = {**os.environ, ENV_VAR: "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         cwd=ROOT, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.splitlines()[-1])


def test_the_switch_loads_every_module_from_its_source():
    code = ("import json, sys, apf_mj.sim.driver, apf_mj.experiments.runner\n"
            "mods = [m for n, m in sys.modules.items() if n.startswith('apf_mj')]\n"
            "print(json.dumps([getattr(m, '__file__', '') or '' for m in mods]))")
    files = _interpreted(code)
    assert files and all(not f.endswith((".so", ".pyd")) for f in files), files


@pytest.mark.skipif(not driver.COMPILED, reason="the extensions are not built: only one way")
def test_compiled_and_interpreted_runs_agree_within_1e_9(shipped_figures):
    other = _interpreted(RECORD)
    assert other["compiled"] is False
    assert sorted(other["figures"]) == sorted(shipped_figures)
    for key, want in shipped_figures.items():
        assert_close(other["figures"][key], want, key, tol=1e-9)
