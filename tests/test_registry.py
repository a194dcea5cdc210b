"""The controller registry: names, import paths, files, entry points, parameter dataclasses and
one-line errors."""

from __future__ import annotations

import sys
import textwrap
import uuid
from dataclasses import dataclass
from types import SimpleNamespace

import pytest

from apf_mj.control import controllers, registry
from apf_mj.control.controllers import ApfForceController, ApfForceParams
from apf_mj.control.interface import Command, Controller
from apf_mj.control.registry import (
    ENTRY_POINT_GROUP,
    ControllerRegistry,
    ControllerSpec,
    controller_kinds,
    controller_spec,
    is_import_path,
    register_controller,
)
from apf_mj.errors import ApfError, ControllerSpecError

BUILTINS = tuple(controllers.BUILTIN)


@dataclass(frozen=True)
class Gains:
    k: float = 1.5
    limit_mps: float = 0.2


class NestedLaw(Controller):
    """A law with a nested Params dataclass."""

    Params = Gains

    def step(self, obs):
        return Command(v_mps=min(self.params.k, self.params.limit_mps), omega_radps=0.0)


class Plain:
    """A law without parameters.

    More text after the first line.
    """

    def step(self, obs):
        return Command(v_mps=0.0, omega_radps=0.0)


class Outer:
    class Inner(Plain):
        """Nested class."""


NOT_CALLABLE = 42


def one_line(err: pytest.ExceptionInfo) -> str:
    message = str(err.value)
    assert "\n" not in message and message.strip() == message
    assert isinstance(err.value, ApfError)
    return message


@pytest.fixture()
def fresh() -> ControllerRegistry:
    return ControllerRegistry()


@pytest.fixture()
def no_entry_points(monkeypatch):
    monkeypatch.setattr(registry, "entry_points", lambda group: [])


@pytest.fixture()
def modules(tmp_path, monkeypatch):
    """Write a module ``name.py`` into a folder on sys.path: ``write(text) -> name``; the
    modules imported are forgotten afterwards."""
    monkeypatch.syspath_prepend(str(tmp_path))
    names: list[str] = []

    def write(text: str, name: str | None = None) -> str:
        name = name or f"user_law_{uuid.uuid4().hex[:10]}"
        (tmp_path / f"{name}.py").write_text(textwrap.dedent(text))
        names.append(name)
        return name

    yield write
    for name in names:
        sys.modules.pop(name, None)


LAW_MODULE = """
    from dataclasses import dataclass
    from apf_mj.control.interface import Command

    class Law:
        '''A user's law.'''

        @dataclass
        class Params:
            speed_mps: float = 0.1

        def __init__(self, params):
            self.params = params

        def step(self, obs):
            return Command(v_mps=self.params.speed_mps, omega_radps=0.0)

    class Box:
        class Inside:
            def step(self, obs):
                return None

    NUMBER = 3
"""


# --- registering ---


def test_built_ins_come_first_and_registered_names_follow_in_order(fresh, no_entry_points):
    fresh.register("zeta_law", Plain)  # registering first still lists the built-ins first
    fresh.register("alpha_law", NestedLaw)
    assert fresh.names() == (*BUILTINS, "zeta_law", "alpha_law")
    assert list(fresh) == list(fresh.names())
    assert "alpha_law" in fresh and "apf_force" in fresh
    assert "nope" not in fresh and 3 not in fresh
    assert fresh.get("apf_force").source == "built-in"
    assert fresh.get("apf_force").factory is ApfForceController
    assert fresh.get("apf_force").params is ApfForceParams


def test_a_registered_spec_builds_new_controllers(fresh):
    spec = fresh.register("plain", Plain)
    assert isinstance(spec, ControllerSpec)
    assert fresh.get("plain") is spec
    assert spec.name == "plain" and spec.factory is Plain and spec.params is None
    assert spec.source == "registered"
    assert spec.description == "A law without parameters."
    assert spec.default_params() is None
    a, b = spec.build(), spec.build()
    assert isinstance(a, Plain) and a is not b
    custom = fresh.register("described", Plain, description="mine", replace=True)
    assert custom.description == "mine"


def test_params_come_from_a_nested_params_dataclass(fresh):
    spec = fresh.register("nested", NestedLaw)
    assert spec.params is Gains
    assert spec.default_params() == Gains()
    assert spec.build().params == Gains()
    assert spec.build(Gains(k=0.1)).params == Gains(k=0.1)


def test_params_given_at_registration_win(fresh):
    @dataclass
    class Other:
        speed_mps: float = 0.3

    seen = []

    def factory(params):
        seen.append(params)
        return Plain()

    spec = fresh.register("by_factory", factory, params=Other)
    assert spec.params is Other
    assert isinstance(spec.build(), Plain) and seen == [Other()]
    assert fresh.register("nested_other", NestedLaw, params=Other).params is Other


@pytest.mark.parametrize("params", [int, dict, "Gains", Gains()])
def test_params_that_are_not_a_dataclass_are_refused(fresh, params):
    with pytest.raises(ControllerSpecError) as err:
        fresh.register("bad_params", Plain, params=params)
    assert "dataclass" in one_line(err)


def test_a_nested_params_that_is_not_a_dataclass_is_refused(fresh):
    class Law(Plain):
        Params = dict

    with pytest.raises(ControllerSpecError, match="dataclass"):
        fresh.register("bad_nested", Law)


def test_a_name_is_registered_once_unless_replaced(fresh):
    fresh.register("once", Plain)
    fresh.register("once", Plain)  # the same factory again: no change
    with pytest.raises(ControllerSpecError) as err:
        fresh.register("once", NestedLaw)
    message = one_line(err)
    assert "'once' is already registered" in message and "replace=True" in message
    assert fresh.get("once").factory is Plain
    fresh.register("once", NestedLaw, replace=True)
    assert fresh.get("once").factory is NestedLaw
    with pytest.raises(ControllerSpecError, match="already registered"):
        fresh.register("apf_force", Plain)  # built-ins are protected alike


@pytest.mark.parametrize("name", ["", "9lives", "with space", "mod:Class", "a/b", "x.py:C", 7,
                                  None])
def test_bad_names_are_refused(fresh, name):
    with pytest.raises(ControllerSpecError) as err:
        fresh.register(name, Plain)
    assert "expected a name" in one_line(err)


@pytest.mark.parametrize("name", ["my_law", "Law2", "team.law-v2", "_private"])
def test_good_names(fresh, name):
    assert fresh.register(name, Plain).name == name
    assert name in fresh.names()


def test_a_factory_must_be_callable(fresh):
    with pytest.raises(ControllerSpecError) as err:
        fresh.register("not_callable", 42)
    assert "expected a class or factory" in one_line(err)


def test_unknown_names_list_the_known_ones(fresh, no_entry_points):
    fresh.register("mine", Plain)
    with pytest.raises(ControllerSpecError) as err:
        fresh.get("nope")
    message = one_line(err)
    assert message.startswith("controller.kind: expected one of ")
    known = ", ".join(f"'{k}'" for k in (*BUILTINS, "mine"))
    assert known in message and "got 'nope'" in message
    with pytest.raises(ControllerSpecError, match="^--controller: "):
        fresh.get("nope", where="--controller")
    with pytest.raises(ControllerSpecError) as err:
        fresh.get("mien")
    assert one_line(err).endswith("got 'mien' (did you mean 'mine'?)")


# --- the process's registry ---


def test_the_module_functions_use_the_process_registry(monkeypatch):
    monkeypatch.setattr(registry, "REGISTRY", ControllerRegistry())  # nothing leaks out
    name = f"test_registry_{uuid.uuid4().hex[:8]}"
    spec = register_controller(name, NestedLaw, replace=True)
    assert controller_spec(name) is spec
    assert name in controller_kinds() and controller_kinds()[:len(BUILTINS)] == BUILTINS
    assert register_controller(name, Plain, replace=True).factory is Plain


def test_a_scenario_fills_the_params_of_a_registered_kind(tmp_path, monkeypatch):
    from apf_mj.control.factory import make_controller
    from apf_mj.experiments.scenario import load_scenario

    monkeypatch.setattr(registry, "REGISTRY", ControllerRegistry())
    register_controller("test_registry_nested", NestedLaw, replace=True)
    path = tmp_path / "s.toml"
    path.write_text('name = "t"\nrobot = "ddmr_xl430"\nduration_s = 1.0\n'
                    '[goal]\nx_m = 1.0\ny_m = 0.0\n')
    s = load_scenario(path, ["controller.kind=test_registry_nested", "controller.k=0.05"])
    assert s.controller.params == Gains(k=0.05)
    law = make_controller(s)
    assert isinstance(law, NestedLaw) and law.params == Gains(k=0.05)


# --- import paths ---


@pytest.mark.parametrize(("text", "expected"), [
    ("module:Class", True), ("package.module:Outer.Inner", True), ("a_b.c:_D", True),
    ("path/to/law.py:Law", True), ("law.py:Law", True), ("package.module:Class", True),
    ("apf_force", False), ("module:", False), (":Class", False), ("mod:1Class", False),
    ("mod:Cls:More", False), ("law txt:Law", False), ("law.py", False),
])
def test_is_import_path(text, expected):
    assert is_import_path(text) is expected


def test_a_module_class_path_is_imported(fresh, modules):
    name = modules(LAW_MODULE)
    spec = fresh.get(f"{name}:Law")
    assert spec.source == "import path" and spec.name == f"{name}:Law"
    assert spec.description == "A user's law."
    assert spec.params is sys.modules[name].Law.Params
    law = spec.build()
    assert law.params.speed_mps == 0.1
    inner = fresh.get(f"{name}:Box.Inside")
    assert inner.params is None and inner.factory is sys.modules[name].Box.Inside
    assert f"{name}:Law" not in fresh.names()  # looked up, not registered


def test_a_module_of_the_package_is_an_import_path(fresh):
    spec = fresh.get("apf_mj.control.controllers:ApfForceController")
    assert spec.factory is ApfForceController and spec.params is ApfForceParams
    assert fresh.get(f"{__name__}:Outer.Inner").factory is Outer.Inner


def test_a_file_path_is_imported(fresh, tmp_path):
    stem = f"law_file_{uuid.uuid4().hex[:10]}"
    file = tmp_path / "laws" / f"{stem}.py"
    file.parent.mkdir()
    file.write_text(textwrap.dedent(LAW_MODULE))
    try:
        spec = fresh.get(f"{file}:Law")
        assert spec.source == "import path"
        assert spec.build().params.speed_mps == 0.1
        # imported under its stem, once
        module = sys.modules[stem]
        assert module.__file__ == str(file.resolve())
        assert fresh.get(f"{file}:Law").factory is module.Law
    finally:
        sys.modules.pop(stem, None)


@pytest.mark.parametrize(("path", "needle"), [
    ("no_such_module_for_apf_tests:Law", "cannot import module 'no_such_module_for_apf_tests'"),
    ("apf_mj.control.interface:NoSuchClass", "has no attribute 'NoSuchClass'"),
    ("apf_mj.control.interface:Command.nope", "has no attribute 'Command.nope'"),
    (f"{__name__}:NOT_CALLABLE", "expected a class or factory, got 42"),
])
def test_import_errors_are_one_line_controller_spec_errors(fresh, path, needle):
    with pytest.raises(ControllerSpecError) as err:
        fresh.get(path, where="--controller")
    message = one_line(err)
    assert message.startswith("--controller: ")
    assert needle in message


def test_a_module_that_raises_on_import_is_a_controller_spec_error(fresh, modules):
    raising = modules("x = 1 / 0\n")
    with pytest.raises(ControllerSpecError) as err:
        fresh.get(f"{raising}:Law")
    assert f"importing {raising!r} raised ZeroDivisionError" in one_line(err)
    missing_dep = modules("import no_such_dependency_for_apf_tests\n")
    with pytest.raises(ControllerSpecError) as err:
        fresh.get(f"{missing_dep}:Law")
    message = one_line(err)
    assert f"cannot import module {missing_dep!r}" in message
    assert "no_such_dependency_for_apf_tests" in message


def test_a_file_that_is_missing_or_raises_is_a_controller_spec_error(fresh, tmp_path):
    with pytest.raises(ControllerSpecError) as err:
        fresh.get(f"{tmp_path / 'missing.py'}:Law")
    assert "not found" in one_line(err)
    stem = f"raising_file_{uuid.uuid4().hex[:10]}"
    bad = tmp_path / f"{stem}.py"
    bad.write_text("raise RuntimeError('no import for you')\n")
    with pytest.raises(ControllerSpecError) as err:
        fresh.get(f"{bad}:Law")
    message = one_line(err)
    assert "raised RuntimeError: no import for you" in message
    assert stem not in sys.modules
    ok = tmp_path / f"ok_{stem}.py"
    ok.write_text("NUMBER = 1\n")
    try:
        with pytest.raises(ControllerSpecError, match="has no attribute 'Law'"):
            fresh.get(f"{ok}:Law")
    finally:
        sys.modules.pop(ok.stem, None)


# --- entry points ---


class FakeEntryPoint:
    def __init__(self, name: str, value: str, dist: str | None = "user-laws") -> None:
        self.name = name
        self.value = value
        self.dist = None if dist is None else SimpleNamespace(name=dist)


def _entry_points(monkeypatch, *eps: FakeEntryPoint) -> list[str]:
    groups: list[str] = []

    def fake(group):
        groups.append(group)
        return list(eps)

    monkeypatch.setattr(registry, "entry_points", fake)
    return groups


def test_entry_points_are_listed_and_imported_on_first_use(monkeypatch, modules):
    name = modules(LAW_MODULE)
    groups = _entry_points(monkeypatch, FakeEntryPoint("ep_law", f"{name}:Law"),
                           FakeEntryPoint("ep_anon", f"{name}:Box.Inside", dist=None))
    fresh = ControllerRegistry()
    fresh.register("later", Plain)
    assert fresh.names() == (*BUILTINS, "later", "ep_law", "ep_anon")
    assert groups == [ENTRY_POINT_GROUP]  # read once
    assert name not in sys.modules  # not imported until asked for
    spec = fresh.get("ep_law")
    assert spec.source == "entry point user-laws" and spec.name == "ep_law"
    assert spec.factory is sys.modules[name].Law and spec.params is sys.modules[name].Law.Params
    assert spec.build().params.speed_mps == 0.1
    assert fresh.get("ep_law") is spec
    assert fresh.get("ep_anon").source == "entry point ?"
    assert fresh.names() == (*BUILTINS, "later", "ep_law", "ep_anon")
    assert groups == [ENTRY_POINT_GROUP]


def test_an_entry_point_does_not_shadow_a_built_in_or_a_registered_name(monkeypatch):
    _entry_points(monkeypatch, FakeEntryPoint("apf_force", f"{__name__}:Plain"),
                  FakeEntryPoint("taken", f"{__name__}:Plain"))
    fresh = ControllerRegistry()
    fresh.register("taken", NestedLaw)
    assert fresh.get("apf_force").factory is ApfForceController
    assert fresh.get("taken").factory is NestedLaw
    assert fresh.names().count("taken") == 1 and fresh.names().count("apf_force") == 1


def test_registering_a_pending_entry_points_name_replaces_it(monkeypatch):
    _entry_points(monkeypatch, FakeEntryPoint("pending", "no_such_module_for_apf_tests:Law"))
    fresh = ControllerRegistry()
    assert "pending" in fresh.names()
    fresh.register("pending", Plain)
    assert fresh.get("pending").factory is Plain
    assert fresh.names().count("pending") == 1


def test_a_broken_entry_point_fails_when_used_and_stays_listed(monkeypatch):
    _entry_points(monkeypatch, FakeEntryPoint("broken", "no_such_module_for_apf_tests:Law",
                                              dist="broken-dist"))
    fresh = ControllerRegistry()
    for _ in range(2):
        with pytest.raises(ControllerSpecError) as err:
            fresh.get("broken")
        message = one_line(err)
        assert "entry point broken-dist 'broken'" in message
        assert "cannot import module 'no_such_module_for_apf_tests'" in message
    assert "broken" in fresh.names()
    assert fresh.get("apf_force").factory is ApfForceController  # the rest still works


def test_the_real_entry_points_are_read_from_the_group(fresh):
    """No fake: whatever the installed packages declare (maybe nothing) lists without error."""
    names = fresh.names()
    assert names[:len(BUILTINS)] == BUILTINS
    assert len(set(names)) == len(names)


#: The suite's tests that spell out the list of kinds or a kind's keys (each isolates itself from
#: the installed entry points through helpers.builtin_registry, or lists only the built-ins).
KIND_SENSITIVE = ("tests/test_cli.py::test_scenario_keys_doc_is_current",
                  "tests/test_scenario_controllers.py", "tests/test_scenario.py")
KIND_SENSITIVE_K = "keys_doc or kind or describe or import_path or controller_option or params"


def test_the_suites_kind_checks_pass_with_an_extra_kind_installed(pytester, monkeypatch):
    """As after ``pip install`` of a package adding a controller through the entry point (one
    whose name and keys collide with the built-ins'): the suite's own checks still pass."""
    from pathlib import Path

    from helpers import install_extra_kind

    from apf_mj.cli import keys_markdown

    extra = install_extra_kind(monkeypatch)
    assert extra in controller_kinds() and f'"{extra}"' in keys_markdown()  # really installed
    assert f'"{extra}"' not in keys_markdown(builtin=True)
    root = Path(__file__).resolve().parent.parent
    monkeypatch.chdir(root)
    result = pytester.runpytest_inprocess(
        "-q", "-p", "no:cacheprovider", f"--rootdir={root}", "-k", KIND_SENSITIVE_K,
        *(str(root / path) for path in KIND_SENSITIVE))
    outcomes = result.parseoutcomes()
    assert outcomes.get("passed", 0) >= 30 and "failed" not in outcomes, result.outlines[-20:]


def test_a_plain_function_is_the_controller_not_a_factory():
    def law(obs):
        return Command(v_mps=0.1, omega_radps=0.0)

    def with_default(obs, gain=2.0):  # pragma: no cover - never stepped
        return None

    def factory():
        return Plain()

    assert registry.is_step_function(law) and registry.is_step_function(with_default)
    assert not registry.is_step_function(factory) and not registry.is_step_function(Plain)
    assert not registry.is_step_function(lambda a, b: None)
    fresh = ControllerRegistry()
    assert fresh.register("fn_law", law).build() is law
    assert isinstance(fresh.register("fn_factory", factory).build(), Plain)
