"""Fuzzed scenario input: every malformed or extreme file either loads or fails with one clear
message naming the key; through the CLI, exit status 2 writes nothing and never shows a
traceback. Fuzzed controllers: whatever a controller raises or returns, at whatever tick, the
run ends with a summary (``controller_error`` for a fault within the run), never an exception."""

from __future__ import annotations

import math
import string
import time

import pytest
from helpers import FAULTS, faulty_output
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from apf_mj.cli import main
from apf_mj.control.interface import Command
from apf_mj.experiments.runner import run_scenario
from apf_mj.experiments.scenario import ScenarioError, load_scenario, parse_scenario
from apf_mj.experiments.scenario.limits import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_ITEMS,
    MAX_NAME_CHARS,
    MAX_STRING_CHARS,
)
from apf_mj.experiments.scenario.schema import MAX_OBSTACLES, MAX_PATH_POINTS
from apf_mj.experiments.sweep.grid import toml_text
from apf_mj.sim.scene import WorldCache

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


# --- deep and huge input: every limit holds, in a moment, with one line ---

#: Sizes near each limit and far beyond it.
def _around(limit: int, far: int):
    return st.one_of(st.integers(max(1, limit - 3), limit + 3), st.integers(1, far))


@st.composite
def hostile_docs(draw) -> tuple[str, int, bytes]:
    """``(kind, size, file)``: BASE with one deep or huge part; ``size`` is the part's depth
    (levels of tables and arrays, the root 1) or length."""
    kind = draw(st.sampled_from(["tables", "arrays", "inline", "dotted", "name", "kind", "key",
                                 "seeds", "obstacles", "path", "bytes"]))
    doc = {k: (dict(v) if isinstance(v, dict) else [dict(o) for o in v] if isinstance(v, list)
               else v) for k, v in BASE.items()}
    head = ""
    tail = ""
    if kind in ("tables", "arrays", "inline", "dotted"):
        n = draw(_around(MAX_DEPTH, 3000))
        if kind == "tables":  # [t.t.t] holds x: n tables under the root
            tail, size = "[" + ".".join(["t"] * n) + "]\nx = 1\n", n + 1
        elif kind == "arrays":
            head, size = "x = " + "[" * n + "]" * n + "\n", n + 1
        elif kind == "inline":
            head, size = "x = " + "{a = " * n + "1" + "}" * n + "\n", n + 1
        else:  # t.t.t = 1: n - 1 tables under the root
            head, size = ".".join(["t"] * n) + " = 1\n", n
    elif kind == "name":
        size = draw(_around(MAX_NAME_CHARS, 300_000))
        doc["name"] = "n" * size
    elif kind == "kind":
        size = draw(_around(MAX_STRING_CHARS, 300_000))
        doc["controller"] = {"kind": "m" * (size - 2) + ":C"}
    elif kind == "key":
        size = draw(_around(MAX_STRING_CHARS, 300_000))
        doc["k" * size] = 1
    elif kind == "seeds":
        size = draw(_around(MAX_ITEMS, 20_000))
        doc["expect"] = {"seeds": list(range(size))}
    elif kind == "obstacles":
        size = draw(_around(MAX_OBSTACLES, 3000))
        doc["obstacles"] = [{"x_m": 5.0 + 0.01 * i, "y_m": 5.0, "radius_m": 0.001}
                            for i in range(size)]
    elif kind == "path":
        size = draw(_around(MAX_PATH_POINTS, 3000))
        doc["obstacles"] = [{"x_m": 3.0, "y_m": 3.0, "radius_m": 0.05, "speed_mps": 0.1,
                             "path": [[3.0 + 0.001 * i, 3.0] for i in range(size)]}]
    text = head + _toml(doc) + tail
    if kind == "bytes":  # padded to near the file limit or far beyond it
        size = draw(_around(MAX_FILE_BYTES, 8 * MAX_FILE_BYTES))
        pad = max(0, size - len(text.encode()) - 3)
        text += "#" + "c" * pad + "\n"
        size = len(text.encode())
    return kind, size, text.encode()


def _too_big(kind: str, size: int) -> str | None:
    """The words of the error a part of ``size`` must give, or None within the limits."""
    if kind in ("tables", "arrays", "inline", "dotted"):
        return f"nested at most {MAX_DEPTH} levels deep" if size > MAX_DEPTH else None
    limits = {"name": (MAX_NAME_CHARS, "name: expected a non-empty string of at most"),
              "kind": (MAX_STRING_CHARS, "controller.kind: expected a controller kind of"),
              "seeds": (MAX_ITEMS, "expect.seeds: expected an array of distinct integers"),
              "obstacles": (MAX_OBSTACLES, "obstacles: expected an array of tables"),
              "path": (MAX_PATH_POINTS, "obstacles[0].path: expected an array of"),
              "bytes": (MAX_FILE_BYTES, "expected a scenario file of at most")}
    if kind not in limits:
        return None
    most, words = limits[kind]
    return words if size > most else None


@settings(max_examples=120, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(hostile=hostile_docs())
def test_deep_and_huge_files_load_or_fail_with_one_line_in_a_moment(tmp_path, hostile):
    kind, size, data = hostile
    path = tmp_path / "s.toml"
    path.write_bytes(data)
    start = time.perf_counter()
    try:
        load_scenario(path)
        error = None
    except ScenarioError as err:
        error = str(err)
    elapsed = time.perf_counter() - start
    assert elapsed < 5, (kind, size, elapsed)
    words = _too_big(kind, size)
    event(f"{kind} {'beyond' if words else 'within'} the limit")
    if error is None:
        assert words is None and kind not in ("tables", "arrays", "inline", "dotted", "key")
        return
    assert error.startswith(str(path)) and "\n" not in error and len(error) < 1500
    if words is not None:
        assert words in error, (kind, size, error)
    else:
        assert "nested at most" not in error and f"at most {MAX_FILE_BYTES} bytes" not in error


_deep_values = st.builds(lambda n, brace: "{a=" * n + "1" + "}" * n if brace else "[" * n + "]" * n,
                         st.integers(1, 3000), st.booleans())


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(key=st.sampled_from(["name", "controller.k_att", "start.x_m", "sensors", "x"])
       .flatmap(lambda k: st.builds(lambda n: k + ".a" * n, st.integers(0, 60))),
       value=st.one_of(_deep_values, st.integers(1, 300_000).map(lambda n: '"' + "v" * n + '"')))
def test_the_cli_refuses_deep_and_huge_overrides_with_one_line(tmp_path_factory, capsys, key,
                                                                 value):
    out = tmp_path_factory.mktemp("fuzz") / "out"
    argv = ["run", "scenarios/paper_b_env1.toml", "--out", str(out), "--no-plot", "--no-mcap",
            "--set", "duration_s=0.2", "--set", f"{key}={value}"]
    start = time.perf_counter()
    code = main(argv)
    err = capsys.readouterr().err
    assert time.perf_counter() - start < 5
    assert "Traceback" not in err and code in (0, 1, 2)
    if code == 2:
        assert err.count("\n") == 1 and err.startswith("error: ") and len(err) < 1500
        assert not out.exists()


# --- faulty controllers ---

#: 0.5 s at 20 ms: ticks 0 to 25.
FUZZ_RUN = """
name = "fuzz-controller"
robot = "ddmr_xl430"
duration_s = 0.5
[goal]
x_m = 1.0
y_m = 0.0
[[obstacles]]
x_m = 0.6
y_m = 0.4
radius_m = 0.05
"""
LAST_TICK = 25
_CACHE = WorldCache()

any_float = st.floats(allow_nan=False, allow_infinity=False)
non_finite = st.sampled_from([math.nan, math.inf, -math.inf])
exceptions = st.sampled_from([ValueError, RuntimeError, ZeroDivisionError, KeyError, TypeError,
                              AssertionError, NotImplementedError, OverflowError, IndexError,
                              ArithmeticError, LookupError, StopIteration])


@st.composite
def good_commands(draw) -> Command:
    """A valid command: finite numbers of any size, any mode text, events, a force or none."""
    extra = {
        "mode": draw(st.sampled_from(["drive", "escape"]) | st.text(max_size=8)),
        "events": tuple(draw(st.lists(st.text(max_size=6), max_size=2))),
        "force_xy": draw(st.none() | st.tuples(any_float, any_float)),
    }
    if draw(st.booleans()):
        return Command(v_mps=draw(any_float), omega_radps=draw(any_float), **extra)
    return Command(left_radps=draw(any_float), right_radps=draw(any_float), **extra)


@st.composite
def faults(draw):
    """``(kind, detail)``: what the controller does wrong."""
    kind = draw(st.sampled_from(["raise", "non_finite", "named", "reset"]))
    if kind == "raise":
        return kind, draw(exceptions)
    if kind == "non_finite":
        field = draw(st.sampled_from(["v_mps", "omega_radps", "left_radps", "right_radps",
                                      "force_x", "force_y"]))
        return kind, (field, draw(non_finite))
    if kind == "named":
        return kind, draw(st.sampled_from(FAULTS))
    return kind, None


def _non_finite_command(field: str, value: float) -> Command:
    if field in ("v_mps", "omega_radps"):
        return Command(**{"v_mps": 0.1, "omega_radps": 0.0, field: value})
    if field in ("left_radps", "right_radps"):
        return Command(**{"left_radps": 1.0, "right_radps": 1.0, field: value})
    force = (value, 0.0) if field == "force_x" else (0.0, value)
    return Command(v_mps=0.1, omega_radps=0.0, force_xy=force)


class Fuzzed:
    """Answers ``commands`` in turn (cycling); at step ``at`` (0-based) commits ``fault``."""

    def __init__(self, commands, fault, at) -> None:
        self.commands = commands
        self.kind, self.detail = fault
        self.at = at
        self.n = 0

    def reset(self, task) -> None:
        self.n = 0
        if self.kind == "reset":
            raise RuntimeError("reset fault")

    def step(self, obs):
        n = self.n
        self.n += 1
        if n != self.at:
            return self.commands[n % len(self.commands)]
        if self.kind == "raise":
            raise self.detail("fuzzed fault")
        if self.kind == "non_finite":
            return _non_finite_command(*self.detail)
        return faulty_output(self.detail)


@settings(max_examples=150, deadline=None)
@given(commands=st.lists(good_commands(), min_size=1, max_size=4), fault=faults(),
       at=st.integers(0, LAST_TICK + 15), plain=st.booleans())
def test_a_faulty_controller_always_ends_with_a_summary(commands, fault, at, plain):
    scenario = parse_scenario(FUZZ_RUN, "fuzz.toml")
    law = Fuzzed(commands, fault, at)
    controller = law.step if plain and fault[0] != "reset" else law  # a callable, no reset
    result = run_scenario(scenario, _CACHE, controller=controller)
    summary = result.summary
    failure = summary["failure"]
    assert failure is not None  # 0.5 s never reaches the goal 1 m away
    if fault[0] == "reset":
        assert failure["code"] == "controller_error" and "tick 0 " in failure["text"]
        assert len(result.trace) == 0
    elif at <= LAST_TICK:
        assert failure["code"] == "controller_error", failure
        assert f"tick {at} " in failure["text"]
        assert len(result.trace) == at
    else:
        assert failure["code"] != "controller_error", failure
        assert len(result.trace) == LAST_TICK + 1
    assert summary["passed"] is False and summary["reached"] is False
    assert math.isfinite(summary["final_goal_error_m"])
    assert summary["mujoco_warnings"] == 0
