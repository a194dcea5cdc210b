"""Tests of apf_mj.experiments.scenario with the controller registry: registered kinds with plain
parameter
dataclasses, import paths (``--controller``, ``allow_import``), the notes, describe_keys."""

from __future__ import annotations

import pickle
import subprocess
import sys
from dataclasses import dataclass
from importlib.metadata import EntryPoint
from pathlib import Path
from typing import Any

import pytest
from helpers import builtin_registry

from apf_mj.control import registry
from apf_mj.control.controllers import BUILTIN, ApfForceParams, DistanceVectorParams
from apf_mj.control.registry import controller_kinds, register_controller
from apf_mj.experiments.scenario import (
    ControllerConfig,
    Goal,
    Scenario,
    ScenarioError,
    describe_keys,
    load_scenario,
    parse_scenario,
    scenario_from_dict,
)
from apf_mj.experiments.scenario.controller import controller_params
from apf_mj.sim.names import ROBOT_NAMES

ROBOT = ROBOT_NAMES[0]
BASE = f'name = "t"\nrobot = "{ROBOT}"\nduration_s = 10.0\n[goal]\nx_m = 1.5\ny_m = 0.0\n'
USER_LAWS = Path(__file__).parent / "user_laws"
GAIN_LAW = "scenario_user_laws:GainLaw"
#: The built-in kinds as messages list them.
KINDS = ", ".join(f"'{k}'" for k in BUILTIN)
BUILTINS = f"one of {KINDS}"


def controller(kind: str, body: str = "") -> str:
    """The base scenario with ``[controller] kind = <kind>`` and ``body``'s keys."""
    return BASE + f'[controller]\nkind = "{kind}"\n' + body


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(autouse=True)
def fresh_registry(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test registers into a registry of its own (the built-ins plus what it adds; the
    installed entry points are not read)."""
    builtin_registry(monkeypatch)


@pytest.fixture
def user_laws(monkeypatch: pytest.MonkeyPatch) -> None:
    """``scenario_user_laws`` importable, as a user's module on the path."""
    monkeypatch.syspath_prepend(str(USER_LAWS))


@dataclass(frozen=True)
class PlainParams:
    """A user's parameters declared without apf_mj.control.keys.key."""

    gain: float = 2.0
    count: int = 3
    enabled: bool = True
    mode: str = "fast"
    limits: tuple[float, ...] = (1.0, 2.5)
    pair: tuple[int, int] = (0, 1)
    offset_m: float | None = None


class PlainLaw:
    """A user's law with plain parameters."""

    Params = PlainParams

    def __init__(self, params: PlainParams) -> None:
        self.params = params


class BareLaw:
    """A user's law without parameters."""


def register(name: str, factory: Any, params: type | None = None) -> str:
    register_controller(name, factory, params, replace=True)
    return name


# -------------------------------------------------------------------------------------------
# Registered kinds: plain parameter dataclasses
# -------------------------------------------------------------------------------------------


def test_plain_dataclass_params_are_keys_and_round_trip() -> None:
    kind = register("t_plain_round_trip", PlainLaw)
    assert kind in controller_kinds()
    s = parse_scenario(controller(kind))
    assert s.controller == ControllerConfig(kind, PlainParams())
    assert s.controller.params == PlainParams()
    body = 'gain = 3\ncount = 4\nenabled = false\nmode = "slow"\nlimits = [1, 2]\npair = [5, 6]\n'
    t = parse_scenario(controller(kind, body + "offset_m = 0.5\n"), "f.toml")
    assert t.controller.params == PlainParams(3.0, 4, False, "slow", (1.0, 2.0), (5, 6), 0.5)
    assert isinstance(t.controller.params.gain, float)
    d = t.to_dict()
    assert d["controller"] == {"kind": kind, "map": "known", "gain": 3.0, "count": 4,
                               "enabled": False, "mode": "slow", "limits": [1.0, 2.0],
                               "pair": [5, 6], "offset_m": 0.5}
    assert "offset_m" not in s.to_dict()["controller"]  # unset: left out, as for key()s
    assert scenario_from_dict(d) == t
    assert pickle.loads(pickle.dumps(t)) == t


@pytest.mark.parametrize(
    ("body", "key", "expected", "got"),
    [
        ('gain = "x"', "controller.gain", "a finite number", "'x'"),
        ("gain = nan", "controller.gain", "a finite number", "nan"),
        ("gain = true", "controller.gain", "a finite number", "True"),
        ("count = 1.5", "controller.count", "an integer", "1.5"),
        ("enabled = 1", "controller.enabled", "true or false", "1"),
        ("mode = 1", "controller.mode", "a string", "1"),
        ("limits = 3", "controller.limits", "an array of finite numbers", "3"),
        ('limits = [1, "a"]', "controller.limits[1]", "a finite number", "'a'"),
        ("pair = [1, 2, 3]", "controller.pair", "an array of 2 integers", "3 items"),
        ("offset_m = inf", "controller.offset_m", "a finite number", "inf"),
    ],
)
def test_plain_params_are_validated(body: str, key: str, expected: str, got: str) -> None:
    kind = register("t_plain_validated", PlainLaw)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind, body + "\n"), "f.toml")
    assert str(info.value) == f"f.toml: {key}: expected {expected}, got {got}"


def test_plain_params_unknown_and_other_kinds_keys() -> None:
    kind = register("t_plain_unknown", PlainLaw)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind, "gian = 1\n"), "f.toml")
    assert str(info.value) == (
        "f.toml: controller.gian: expected one of the keys kind, map, gain, count, enabled, mode, "
        "limits, pair, offset_m, got unknown key 'gian' (did you mean 'gain'?)"
    )
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind, "k_att = 1\n"), "f.toml")
    assert str(info.value) == (
        f"f.toml: controller.k_att: expected one of the keys of kind {kind!r}: kind, map, gain, "
        "count, enabled, mode, limits, pair, offset_m, got 'k_att', a key of kind 'apf_force' and "
        "'apf_robust'"
    )
    # and the other way round: a registered kind's key under a built-in kind
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller("apf_force", "gain = 1\n"), "f.toml")
    assert str(info.value).endswith(f"got 'gain', a key of kind {kind!r}")


def test_other_kinds_include_registered_ones() -> None:
    @dataclass(frozen=True)
    class EtaParams:
        eta: float = 1.0

    kind = register("t_other_eta", BareLaw, EtaParams)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(BASE + "[controller]\neta = 100\n", "f.toml")
    assert str(info.value).endswith(f"got 'eta', a key of kind 'distance_vector' and {kind!r}")


def test_set_of_a_registered_kinds_key(tmp_path: Path) -> None:
    kind = register("t_plain_set", PlainLaw)
    path = write(tmp_path, controller(kind))
    s = load_scenario(path, ["controller.gain=5", "controller.limits=[3]"])
    assert s.controller.params == PlainParams(gain=5.0, limits=(3.0,))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["controller.gain=abc"])
    assert str(info.value) == (
        f"{path} (overrides: controller.gain=abc): controller.gain: expected a finite number, "
        "got 'abc'"
    )
    # from a built-in kind: the kind first, then its keys (the old kind's are dropped)
    t = parse_scenario(BASE).replace([f"controller.kind={kind}", "controller.count=9"])
    assert t.controller.params == PlainParams(count=9)
    assert t.replace(["controller.kind=apf_force"]).controller.params == ApfForceParams()


def test_required_key_without_default() -> None:
    @dataclass(frozen=True)
    class NeedsGain:
        gain_per_s: float
        mode: str = "slow"

    kind = register("t_required", BareLaw, NeedsGain)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind), "f.toml")
    assert str(info.value) == (
        "f.toml: controller.gain_per_s: expected a finite number (required), got nothing"
    )
    s = parse_scenario(controller(kind, "gain_per_s = 2\n"))
    assert s.controller.params == NeedsGain(2.0)
    assert scenario_from_dict(s.to_dict()) == s
    table = {key: (default, text) for key, default, text in describe_keys()}
    assert table["controller.gain_per_s"][0] == "(required)"
    with pytest.raises(TypeError):
        controller_params(ControllerConfig(kind))  # no defaults to fill in


def test_kind_without_params() -> None:
    kind = register("t_bare", BareLaw)
    s = parse_scenario(controller(kind))
    assert s.controller == ControllerConfig(kind) and s.controller.params is None
    assert s.to_dict()["controller"] == {"kind": kind, "map": "known"}
    assert scenario_from_dict(s.to_dict()) == s
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind, "gain = 1\n"), "f.toml")
    assert str(info.value) == (
        "f.toml: controller.gain: expected one of the keys kind, map, got unknown key 'gain'"
    )
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind, "k_att = 1\n"), "f.toml")
    assert str(info.value) == (
        f"f.toml: controller.k_att: expected one of the keys of kind {kind!r}: kind, map, got "
        "'k_att', a key of kind 'apf_force' and 'apf_robust'"
    )


def test_params_of_an_unsupported_type_are_an_error_and_skipped_elsewhere() -> None:
    @dataclass(frozen=True)
    class ListParams:
        weights: list[float]  # not a scenario type
        eta: float = 1.0

    kind = register("t_unsupported", BareLaw, ListParams)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind), "f.toml")
    message = str(info.value)
    assert message.startswith("f.toml: controller.kind: expected a controller with parameters ")
    assert "ListParams.weights" in message and "\n" not in message
    # its keys are not another kind's (eta is only distance_vector's) and not described
    with pytest.raises(ScenarioError) as info:
        parse_scenario(BASE + "[controller]\neta = 1\n", "f.toml")
    assert str(info.value).endswith("got 'eta', a key of kind 'distance_vector'")
    assert "controller.weights" not in {key for key, _, _ in describe_keys()}


def test_params_own_checks_become_scenario_errors() -> None:
    @dataclass(frozen=True)
    class Checked:
        low: float = 0.0
        high: float = 1.0

        def __post_init__(self) -> None:
            if self.low > self.high:
                raise ValueError("low above high")

    kind = register("t_checked", BareLaw, Checked)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind, "low = 2\n"), "f.toml")
    assert str(info.value) == (
        "f.toml: controller: expected parameters that "
        "test_params_own_checks_become_scenario_errors.<locals>.Checked accepts, "
        "got ValueError: low above high"
    )


def test_describe_keys_lists_registered_kinds_after_the_builtins() -> None:
    @dataclass(frozen=True)
    class Shared:
        stop_fraction: float = 0.5  # the built-ins' key, undescribed here
        k_att: float = 1.0  # the same default as apf_force's but another description

    plain = register("t_describe_plain", PlainLaw)
    shared = register("t_describe_shared", BareLaw, Shared)
    rows = describe_keys()
    table = {key: (default, text) for key, default, text in rows}
    keys = [key for key, _, _ in rows]
    assert len(keys) == len(set(keys))
    assert keys.index("controller.gain") > keys.index("controller.control_point_offset_m")
    assert table["controller.gain"] == (
        "2.0", f'(kind = "{plain}") Parameter gain of PlainParams. Expected: a finite number.'
    )
    assert table["controller.limits"][0] == "[1.0, 2.5]"
    assert table["controller.mode"][0] == '"fast"'
    assert table["controller.enabled"][0] == "true"
    assert table["controller.offset_m"][0] == "(unset)"
    assert table["controller.pair"][1].endswith("Expected: an array of 2 integers.")
    assert f"{plain!r}, {shared!r}" in table["controller.kind"][1]
    assert table["controller.stop_fraction"][0] == "(per kind)"
    assert table["controller.k_att"][0] == "(per kind)"
    text = table["controller.stop_fraction"][1]
    assert text.startswith('(kind = "apf_force", default 0.5) Stop once ')
    assert f'(kind = "{shared}", default 0.5) Parameter stop_fraction of ' in text


def test_entry_point_that_fails_to_import(monkeypatch: pytest.MonkeyPatch) -> None:
    broken = EntryPoint("t_broken_ep", "no_such_module_for_apf_mj_tests:Law",
                        registry.ENTRY_POINT_GROUP)
    monkeypatch.setattr(registry, "entry_points", lambda group: [broken])
    assert "t_broken_ep" in controller_kinds()
    with pytest.raises(ScenarioError) as info:  # other kinds: skipped, not an error
        parse_scenario(BASE + "[controller]\neta = 1\n", "f.toml")
    assert str(info.value).endswith("got 'eta', a key of kind 'distance_vector'")
    assert {key for key, _, _ in describe_keys()} >= {"controller.k_att", "controller.eta"}
    # the registry forgets an entry point once its import failed; a fresh one has it again
    monkeypatch.setattr(registry, "REGISTRY", registry.ControllerRegistry())
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller("t_broken_ep"), "f.toml")
    message = str(info.value)
    assert message.startswith("f.toml: controller.kind: expected a controller kind that loads, ")
    assert "cannot import module 'no_such_module_for_apf_mj_tests'" in message
    assert "\n" not in message


class LidarLaw:
    """A user's law that reads obs.scan and says so."""

    sensors = ("lidar",)


NEEDS_LIDAR = ("sensors.lidar.enabled: expected true, as controller.kind 't_lidar' needs the "
               "lidar (its sensors = ('lidar',)); set sensors.lidar.enabled = true, got false")


def test_a_kind_that_needs_the_lidar_is_refused_without_it(tmp_path: Path) -> None:
    kind = register("t_lidar", LidarLaw)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind), "f.toml")
    assert str(info.value) == f"f.toml: {NEEDS_LIDAR}"
    with_lidar = parse_scenario(controller(kind) + "[sensors.lidar]\nenabled = true\n")
    assert with_lidar.sensors.lidar.enabled
    # blamed on what brought it in: the controller argument, an override
    path = write(tmp_path, BASE)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, controller=kind)
    assert str(info.value) == f"{path} (controller: {kind}): {NEEDS_LIDAR}"
    with pytest.raises(ScenarioError) as info:
        with_lidar.replace(["sensors.lidar.enabled=false"])
    assert str(info.value).startswith(
        "<string> (overrides: sensors.lidar.enabled=false): sensors.lidar.enabled: expected true")


def test_a_kind_with_a_bad_sensors_declaration_is_refused() -> None:
    class Typo:
        sensors = "lidar"

    kind = register("t_typo", Typo)
    with pytest.raises(ScenarioError) as info:
        parse_scenario(controller(kind), "f.toml")
    assert str(info.value) == (
        "f.toml: controller.kind: expected a controller that declares sensors as a tuple of "
        "'encoders', 'gyro', 'lidar' (such as sensors = ('lidar',)), got sensors = 'lidar'")


# -------------------------------------------------------------------------------------------
# Import paths: only from a controller argument (--controller) or with allow_import
# -------------------------------------------------------------------------------------------

REFUSED = (
    f"expected a registered controller kind ({BUILTINS}); an import "
    "path is accepted only from a controller argument or with allow_import=True, "
    f"got {GAIN_LAW!r}"
)


def test_import_path_in_a_file_is_refused(tmp_path: Path, user_laws: None) -> None:
    path = write(tmp_path, controller(GAIN_LAW))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(info.value) == f"{path}: controller.kind: {REFUSED}"
    base = write(tmp_path, BASE, "base.toml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(base, [f"controller.kind={GAIN_LAW}"])
    assert str(info.value) == f"{base} (overrides: controller.kind={GAIN_LAW}): controller.kind: " \
        + REFUSED
    with pytest.raises(ScenarioError):
        scenario_from_dict({**parse_scenario(BASE).to_dict(), "controller": {"kind": GAIN_LAW}})


def test_import_path_from_python(user_laws: None) -> None:
    from scenario_user_laws import GainParams  # type: ignore[import-not-found]

    s = parse_scenario(controller(GAIN_LAW, "gain = 4\n"), allow_import=True)
    assert s.controller.kind == GAIN_LAW and s.controller.params == GainParams(gain=4.0)
    assert s.allow_import
    assert scenario_from_dict(s.to_dict(), allow_import=True) == s
    assert s.replace(["controller.count=5"]).controller.params == GainParams(4.0, 5)
    # a scenario built in Python with an import path kind can be replaced too
    t = Scenario(name="p", robot=ROBOT, duration_s=5.0, goal=Goal(1.0, 0.0),
                 controller=ControllerConfig(GAIN_LAW))
    assert t.controller.params is None  # a plain record: the loader fills it
    assert controller_params(t.controller) == GainParams()
    assert t.replace([]).controller.params == GainParams()
    assert t.to_dict() == t.replace([]).to_dict()  # to_dict writes the kind's defaults
    assert t.to_dict()["controller"]["gain"] == 2.0
    assert t.replace(["controller.gain=7"]).controller.params == GainParams(gain=7.0)


def test_controller_option_replaces_the_table_and_notes_it(
    tmp_path: Path, user_laws: None
) -> None:
    from scenario_user_laws import GainParams

    path = write(tmp_path, BASE + "[controller]\nk_att = 2\nk_rep = 0.1\n")
    s = load_scenario(path, ["controller.gain=4", "seed=3"], controller=GAIN_LAW)
    assert s.controller == ControllerConfig(GAIN_LAW, GainParams(gain=4.0))
    assert s.seed == 3 and s.source == str(path)
    assert s.notes == (
        f"{path}: controller: {GAIN_LAW} replaces controller.kind 'apf_force'; its keys "
        "k_att, k_rep are dropped",
    )
    assert "notes" not in s.to_dict() and s.to_dict()["controller"]["kind"] == GAIN_LAW
    # replace keeps working (import paths stay allowed) and keeps the notes
    t = s.replace(["controller.mode=slow"])
    assert t.controller.params == GainParams(gain=4.0, mode="slow")
    assert t.notes == s.notes and t.allow_import
    # picklable, as sweeps send scenarios to worker processes
    again = pickle.loads(pickle.dumps(s))
    assert again == s and again.notes == s.notes and again.allow_import
    assert again.replace(["controller.gain=1"]).controller.params.gain == 1.0


def test_controller_option_notes(tmp_path: Path) -> None:
    one = write(tmp_path, controller("distance_vector", "eta = 100\n"))
    s = load_scenario(one, controller="apf_force")
    assert s.controller.params == ApfForceParams()
    assert s.notes == (
        f"{one}: controller: apf_force replaces controller.kind 'distance_vector'; its key "
        "eta is dropped",
    )
    only_kind = write(tmp_path, controller("apf_force"), "kind.toml")
    assert load_scenario(only_kind, controller="distance_vector").notes == ()
    s = load_scenario(write(tmp_path, BASE, "base.toml"), controller="distance_vector")
    assert s.notes == () and s.controller.params == DistanceVectorParams()
    assert load_scenario(one).notes == ()


@pytest.mark.parametrize(
    ("option", "expected", "got"),
    [
        ("pid", f"{BUILTINS} or an import path module:Class", "'pid'"),
        ("apf_robst", f"{BUILTINS} or an import path module:Class",
         "'apf_robst' (did you mean 'apf_robust'?)"),
        (
            "no_such_module_for_apf_mj_tests:Law",
            "an importable controller (module:Class)",
            "cannot import module 'no_such_module_for_apf_mj_tests' (No module named "
            "'no_such_module_for_apf_mj_tests')",
        ),
        (
            "scenario_user_laws:Nope",
            "an importable controller (module:Class)",
            "module 'scenario_user_laws' has no attribute 'Nope'",
        ),
    ],
)
def test_controller_option_errors_name_the_option(
    tmp_path: Path, user_laws: None, option: str, expected: str, got: str
) -> None:
    path = write(tmp_path, BASE)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["seed=1"], controller=option)
    assert str(info.value) == f"{path} (controller: {option}): controller.kind: expected " \
        f"{expected}, got {got}"
    assert info.value.key == "controller.kind"


@dataclass(frozen=True)
class _Required:
    gain: float


def test_controller_option_blames_the_override_that_caused_it(
    tmp_path: Path, user_laws: None
) -> None:
    path = write(tmp_path, BASE)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["controller.kind=scenario_user_laws:Nope"], controller="apf_force")
    assert str(info.value).startswith(
        f"{path} (overrides: controller.kind=scenario_user_laws:Nope): controller.kind: expected "
    )
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, ["controller.gain=x"], controller=GAIN_LAW)
    assert str(info.value).startswith(f"{path} (overrides: controller.gain=x): controller.gain: ")
    # a required key the new controller lacks is the option's doing
    register("t_option_required", BareLaw, _Required)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, controller="t_option_required")
    assert str(info.value) == (
        f"{path} (controller: t_option_required): controller.gain: expected a finite number "
        "(required), got nothing"
    )
    assert load_scenario(path, ["controller.gain=1"], controller="t_option_required")


def test_controller_option_with_the_other_kinds_keys_in_the_file(tmp_path: Path) -> None:
    path = write(tmp_path, BASE + "[controller]\nk_att = 2\n")
    with pytest.raises(ScenarioError):
        load_scenario(path, ["controller.kind=distance_vector"])
    s = load_scenario(path, ["controller.eta=50"], controller="distance_vector")
    assert s.controller.params == DistanceVectorParams(eta=50.0)
    assert s.replace(["controller.kind=apf_force"]).controller.params == ApfForceParams()


def test_scenario_and_controllers_import_no_cycle() -> None:
    code = (
        "import sys, apf_mj.experiments.scenario\n"
        "assert 'apf_mj.control.controllers' not in sys.modules, 'scenario imports controllers'\n"
        "import apf_mj.control.controllers\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    code = (
        "import sys, apf_mj.control.controllers, apf_mj.control.registry\n"
        "assert 'apf_mj.experiments.scenario' not in sys.modules, 'controllers import scenario'\n"
        "apf_mj.control.registry.controller_kinds()\n"
        "assert 'apf_mj.experiments.scenario' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_scenario_and_a_default_controller_config_import_no_law() -> None:
    code = (
        "import sys, apf_mj.experiments.scenario as sc\n"
        "c = sc.ControllerConfig()\n"
        f"s = sc.Scenario(name='n', robot={ROBOT!r}, duration_s=1.0, goal=sc.Goal(1.0, 0.0))\n"
        "assert c.params is None and s.controller == c\n"
        "laws = [m for m in sys.modules if m.startswith('apf_mj.control.controllers')]\n"
        "assert not laws, laws\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_looking_up_one_builtin_imports_only_its_law() -> None:
    code = (
        "import sys, apf_mj.control.registry as r\n"
        "kinds = r.controller_kinds()\n"
        "assert kinds[:4] == ('apf_force', 'distance_vector', 'apf_robust', 'dwa'), kinds\n"
        "assert not [m for m in sys.modules if m.startswith('apf_mj.control.controllers')]\n"
        "spec = r.controller_spec('dwa')\n"
        "assert spec.source == 'built-in' and spec.params.__name__ == 'DwaParams'\n"
        "laws = sorted(m for m in sys.modules if m.startswith('apf_mj.control.controllers'))\n"
        "assert laws == ['apf_mj.control.controllers', 'apf_mj.control.controllers.dwa',\n"
        "                'apf_mj.control.controllers.stop'], laws\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
