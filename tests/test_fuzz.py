"""Fuzzed scenario input: every malformed or extreme file either loads or fails with one clear
message naming the key; through the CLI, exit status 2 writes nothing and never shows a
traceback."""

from __future__ import annotations

import math
import string

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from apf_mj.cli import main
from apf_mj.scenario import ScenarioError, load_scenario
from apf_mj.sweep.grid import toml_text

BASE: dict = {
    "name": "fuzz",
    "robot": "ddmr_xl430",
    "seed": 0,
    "duration_s": 1.0,
    "start": {"x_m": 0.0, "y_m": 0.0, "heading_rad": 0.0},
    "goal": {"x_m": 1.0, "y_m": 0.0, "tolerance_m": 0.1},
    "floor": {"friction": 1.0},
    "controller": {"kind": "apf_force", "k_att": 1.0},
    "sim": {"physics_dt_s": 0.005, "ctrl_dt_s": 0.02},
    "sensors": {"gyro_noise_std_radps": 0.002},
    "obstacles": [{"x_m": 0.5, "y_m": 0.3, "radius_m": 0.05}],
}

KEYS = [
    ("name",), ("robot",), ("seed",), ("duration_s",), ("start",), ("start", "x_m"),
    ("start", "heading_rad"), ("goal",), ("goal", "x_m"), ("goal", "tolerance_m"), ("floor",),
    ("floor", "friction"), ("controller",), ("controller", "kind"), ("controller", "k_att"),
    ("controller", "safe_distance_m"), ("sim", "physics_dt_s"), ("sim", "ctrl_dt_s"),
    ("sensors", "heading_source"), ("sensors", "encoder_bits"), ("obstacles",),
    ("expect",), ("waypoints",),
]

junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, -1.0, 1e308, -1e308, 5e-324, math.nan, math.inf, -math.inf]),
    st.text(max_size=12),
    st.lists(st.floats(allow_nan=True), max_size=3),
    st.dictionaries(st.text(string.ascii_lowercase, min_size=1, max_size=6),
                    st.integers(), max_size=2),
)

obstacle = st.fixed_dictionaries(
    {},
    optional={
        "x_m": junk | st.floats(-2, 2),
        "y_m": junk | st.floats(-2, 2),
        "radius_m": junk | st.floats(0, 1),
        "height_m": junk,
        "path": st.lists(st.lists(st.floats(-3, 3), min_size=0, max_size=3), max_size=3) | junk,
        "speed_mps": junk | st.floats(0, 3),
        "path_mode": st.sampled_from(["stop", "loop", "reverse", "bounce"]) | junk,
        "colour": junk,
    },
)


def _toml_value(value) -> str:
    if value is None:
        return '"none"'  # TOML has no null: a string where a number belongs
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return toml_text(value)


def _toml(doc: dict) -> str:
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items()
             if not isinstance(v, dict) and not (isinstance(v, list) and v
                                                 and all(isinstance(i, dict) for i in v))]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f'"{kk}" = {_toml_value(vv)}' for kk, vv in v.items()]
        elif isinstance(v, list) and v and all(isinstance(i, dict) for i in v):
            for item in v:
                lines.append(f"[[{k}]]")
                lines += [f'"{kk}" = {_toml_value(vv)}' for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


@st.composite
def scenario_docs(draw) -> bytes:
    doc = {k: (dict(v) if isinstance(v, dict) else [dict(o) for o in v] if isinstance(v, list)
               else v) for k, v in BASE.items()}
    for _ in range(draw(st.integers(0, 4))):
        action = draw(st.sampled_from(["set", "delete", "unknown", "obstacles", "waypoint",
                                       "on_start"]))
        if action in ("set", "delete"):
            key = draw(st.sampled_from(KEYS))
            table = doc
            for part in key[:-1]:
                table = table.setdefault(part, {}) if isinstance(table, dict) else {}
            if not isinstance(table, dict):
                continue
            if action == "set":
                table[key[-1]] = draw(junk)
            else:
                table.pop(key[-1], None)
        elif action == "unknown":
            doc[draw(st.text(string.ascii_lowercase, min_size=1, max_size=8))] = draw(junk)
        elif action == "obstacles":
            doc["obstacles"] = draw(st.lists(obstacle, max_size=4))
        elif action == "waypoint":
            doc["waypoints"] = [{"x_m": draw(junk | st.floats(-2, 2)), "y_m": 0.0}]
        else:
            doc["obstacles"] = [{"x_m": 0.0, "y_m": 0.0, "radius_m": draw(st.floats(0, 0.5))}]
    try:
        text = _toml(doc)
    except (TypeError, ValueError):
        text = "name = 1\n"
    data = text.encode("utf-8", "surrogatepass")
    mangle = draw(st.sampled_from(["none", "none", "none", "truncate", "bytes", "duplicate"]))
    if mangle == "truncate":
        data = data[: draw(st.integers(0, len(data)))]
    elif mangle == "bytes":
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=4)) + data[at:]
    elif mangle == "duplicate":
        data = data + b"name = \"again\"\n"
    return data


@settings(max_examples=1000, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=scenario_docs())
def test_any_file_loads_or_fails_with_one_message_naming_the_key(tmp_path, data):
    path = tmp_path / "s.toml"
    path.write_bytes(data)
    try:
        scenario = load_scenario(path)
    except ScenarioError as error:
        message = str(error)
        assert message.startswith(str(path))
        assert "\n" not in message
        assert "expected" in message
        return
    assert scenario.duration_s > 0 and math.isfinite(scenario.duration_s)
    assert all(math.isfinite(o.x_m) and o.radius_m >= 0 for o in scenario.obstacles)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=scenario_docs(), sets=st.lists(st.text(string.printable, max_size=20), max_size=2))
def test_the_cli_exits_0_1_or_2_and_2_writes_nothing(tmp_path_factory, capsys, data, sets):
    folder = tmp_path_factory.mktemp("fuzz")
    path = folder / "s.toml"
    path.write_bytes(data)
    out = folder / "out"
    argv = ["run", str(path), "--out", str(out), "--no-plot", "--no-mcap",
            "--set", "duration_s=0.5"]
    for text in sets:
        argv += ["--set", text]
    code = main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert code in (0, 1, 2)
    if code == 2:
        assert err.strip().count("\n") == 0 and err.startswith("error: ")
        assert not out.exists()
    else:
        assert (out / "summary.json").is_file()
        assert not [p for p in out.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("make", ["dir", "missing", "binary"])
def test_not_a_scenario_file(tmp_path, capsys, make):
    path = tmp_path / "s.toml"
    if make == "dir":
        path.mkdir()
    elif make == "binary":
        path.write_bytes(b"\xff\xfe\x00garbage\x80")
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and err.strip().count("\n") == 0
    assert not (tmp_path / "o").exists()
