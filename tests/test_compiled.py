"""The compiled closed loop: every run bit for bit the interpreted loop's, and the fallbacks."""

from __future__ import annotations

import math
import signal
from pathlib import Path

import mujoco
import numpy as np
import pytest

from apf_mj import compiled
from apf_mj.runner import loop_config, make_policy
from apf_mj.scenario import load_scenario
from apf_mj.scene import WorldCache, build_world, configure, set_start_pose
from apf_mj.sim import ConstantWheelPolicy, LoopConfig, run_loop

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
ENV1 = SCENARIOS / "paper_b_env1.toml"
PERSON = SCENARIOS / "paper_a_person.toml"
ROUTE = SCENARIOS / "paper_a_warehouse_route.toml"
#: Measures that are timings, not results.
TIMINGS = ("wall_time_s", "real_time_factor")

pytestmark = pytest.mark.skipif(not compiled.available(), reason=str(compiled.status()))


@pytest.fixture(scope="module")
def cache() -> WorldCache:
    return WorldCache()


def _both(scenario, cache: WorldCache):
    """The scenario's run interpreted and compiled, and its policies afterwards."""
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    config = loop_config(scenario)
    p_interpreted = make_policy(scenario, world)
    p_compiled = make_policy(scenario, world)
    assert compiled.policy_kind(world, p_compiled) == scenario.controller.kind  # summed in C
    a = run_loop(world, config, p_interpreted, compiled=False)
    b = run_loop(world, config, p_compiled, compiled=True)
    return a, b, p_interpreted, p_compiled


def _assert_identical(a, b) -> None:
    np.testing.assert_array_equal(a.trace.data, b.trace.data)
    np.testing.assert_array_equal(a.trace.qpos, b.trace.qpos)
    np.testing.assert_array_equal(a.trace.mocap_pos, b.trace.mocap_pos)
    assert a.trace.events == b.trace.events
    assert {k: v for k, v in a.measures.items() if k not in TIMINGS} == {
        k: v for k, v in b.measures.items() if k not in TIMINGS}


def _controller_state(policy) -> tuple:
    c = policy.controller
    route = None
    if hasattr(c, "inner"):
        route = c.target_index
        c = c.inner
    state = [route, c.mode, c.goal_xy, c._active_stop_radius,
             tuple(c._obstacles._cxs), tuple(c._obstacles._cys), c._obstacles.centres.tolist()]
    if hasattr(c, "_history"):
        state += [tuple(c._history), c._head, c._count, c._escape_t0, c._escape_dg0]
    return tuple(state)


@pytest.mark.parametrize("name", sorted(p.name for p in SCENARIOS.glob("*.toml")))
def test_every_shipped_scenario_runs_bit_identical_compiled(name, cache) -> None:
    a, b, pa, pb = _both(load_scenario(SCENARIOS / name), cache)
    _assert_identical(a, b)
    assert _controller_state(pa) == _controller_state(pb)  # left as the interpreter leaves it


@pytest.mark.parametrize("overrides", [
    ["seed=1", "controller.k_att=2.0"],
    ["seed=2", "controller.k_att=0.5", "controller.stall_window_s=3.0"],
    ["seed=3", "sensors.gyro_noise_std_radps=0"],
    ["seed=4", "sensors.gyro_bias_radps=0.01", "controller.max_speed_mps=0.15"],
    ["sensors.heading_source=encoders", "sim.stuck_timeout_s=5", "duration_s=25",
     "controller.k_rep=1e-9"],
    ["sensors.heading_source=encoders", "sim.stuck_timeout_s=5", "duration_s=25",
     "controller.speed_gain_mps=1e-6"],
    ["sensors.encoder_bits=12", "seed=9"],
    ["sim.ctrl_dt_s=0.01", "sim.physics_dt_s=0.002", "duration_s=20"],
])
def test_paper_b_variants_run_bit_identical(overrides, cache) -> None:
    """Stalls and escapes, no noise, bias, collisions (field off), a stuck run, encoder heading,
    12-bit encoders that wrap, other time steps."""
    a, b, pa, pb = _both(load_scenario(ENV1, overrides), cache)
    _assert_identical(a, b)
    assert _controller_state(pa) == _controller_state(pb)


def test_the_variants_cover_collisions_stalls_and_stuck_runs(cache) -> None:
    """The variants above do reach the branches they are there for."""
    _, off, _, _ = _both(load_scenario(ENV1, ["controller.k_rep=1e-9", "duration_s=25"]), cache)
    assert off.measures["collisions"] >= 1 and off.measures["first_collision_time_s"] > 0
    _, stuck, _, _ = _both(load_scenario(ENV1, [
        "sim.stuck_timeout_s=5", "duration_s=25", "controller.speed_gain_mps=1e-6"]), cache)
    assert stuck.measures["failure"]["code"] == "stuck"
    _, full, _, _ = _both(load_scenario(ENV1), cache)
    texts = {text for _, text in full.trace.events}
    assert {"stall detected", "escape engaged", "escape ended", "goal reached"} <= texts


@pytest.mark.parametrize("overrides", [
    ["seed=1", "controller.eta=1e-6"],
    ["seed=2", "controller.influence_m=2.0", "controller.v_max_mps=0.8"],
    ["obstacles.0.path_mode=loop", "duration_s=30", "controller.eta=1e-6"],
    ["obstacles.0.path_mode=reverse", "duration_s=30", "obstacles.0.start_time_s=0"],
])
def test_paper_a_with_a_walking_person_runs_bit_identical(overrides, cache) -> None:
    """Paper A's controller and control point, the person placed every tick and every physics
    step near the robot, collisions with the field off, the person's three path modes."""
    a, b, _, _ = _both(load_scenario(PERSON, overrides), cache)
    _assert_identical(a, b)
    assert np.ptp(b.trace.mocap_pos[:, 0, :2], axis=0).max() > 1.0


def test_a_route_with_the_field_off_runs_bit_identical(cache) -> None:
    a, b, pa, pb = _both(load_scenario(ROUTE, ["seed=1", "controller.eta=1e-6"]), cache)
    _assert_identical(a, b)
    assert b.measures["collisions"] >= 1
    assert [t for _, t in b.trace.events if t.startswith("waypoint")] == [
        "waypoint 0 reached", "waypoint 1 reached", "waypoint 2 reached"]
    assert _controller_state(pa) == _controller_state(pb)


def test_paper_b_on_a_route_runs_bit_identical(cache) -> None:
    """Paper B's controller re-targeted along waypoints (its stall history cleared each time)."""
    scenario = load_scenario(ENV1, ["waypoints=[{x_m = 1.0, y_m = 1.5}, {x_m = 2.0, y_m = 1.0}]"])
    a, b, pa, pb = _both(scenario, cache)
    _assert_identical(a, b)
    assert any(t.startswith("waypoint 1") for _, t in b.trace.events)
    assert _controller_state(pa) == _controller_state(pb)


def test_many_obstacles_use_the_vectorised_clearance_bit_identically(cache) -> None:
    """From 24 obstacles the clearance is numpy's (libm hypot); the compiled loop follows."""
    posts = [f"obstacles.{1 + i}={{x_m = {5.0 + 0.3 * i}, y_m = 4.0, radius_m = 0.05}}"
             for i in range(30)]
    a, b, _, _ = _both(load_scenario(ENV1, ["duration_s=10", *posts]), cache)
    _assert_identical(a, b)


def test_fields_summed_with_numpy_call_the_controller_bit_identically(cache) -> None:
    """From 128 obstacles the field sums with numpy: the compiled loop calls the Python
    controller every tick."""
    posts = [f"obstacles.{1 + i}={{x_m = {5.0 + 0.05 * i}, y_m = 6.0, radius_m = 0.01}}"
             for i in range(130)]
    scenario = load_scenario(ENV1, ["duration_s=3", *posts])
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    assert compiled.policy_kind(world, make_policy(scenario, world)) == "python"
    a = run_loop(world, loop_config(scenario), make_policy(scenario, world), compiled=False)
    b = run_loop(world, loop_config(scenario), make_policy(scenario, world), compiled=True)
    _assert_identical(a, b)


class _Wrapped:
    """A policy of one's own: the built-in one behind a plain Python object, told of moving
    obstacles through set_obstacles only (all centres), with its own events."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.calls = 0
        self.told = 0

    def reset(self) -> None:
        self.calls = 0
        self.inner.reset()

    def set_obstacles(self, xy) -> None:
        self.told += 1
        self.inner.set_obstacles(xy)

    def __call__(self, t, x, y, heading):
        self.calls += 1
        out = self.inner(t, x, y, heading)
        if self.calls % 100 == 0:
            out = out._replace(events=(*out.events, f"tick {self.calls}"))
        return out


@pytest.mark.parametrize("path", [ENV1, PERSON, ROUTE])
def test_a_policy_of_ones_own_is_called_bit_identically(path, cache) -> None:
    scenario = load_scenario(path, ["duration_s=20"])
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    config = loop_config(scenario)
    pa, pb = _Wrapped(make_policy(scenario, world)), _Wrapped(make_policy(scenario, world))
    assert compiled.policy_kind(world, pb) == "python"
    a = run_loop(world, config, pa, compiled=False)
    b = run_loop(world, config, pb, compiled=True)
    _assert_identical(a, b)
    assert pa.calls == pb.calls == len(b.trace)
    assert pa.told == pb.told == (len(b.trace) if any(o.moving for o in scenario.obstacles)
                                  else 0)
    assert ("tick 100" in {text for _, text in b.trace.events}) == (len(b.trace) >= 100)
    # and the same run as the built-in policy summed in C (less the wrapper's own events)
    c = run_loop(world, config, make_policy(scenario, world), compiled=True)
    np.testing.assert_array_equal(b.trace.data, c.trace.data)
    np.testing.assert_array_equal(b.trace.qpos, c.trace.qpos)
    assert [e for e in b.trace.events if not e[1].startswith("tick")] == c.trace.events


def test_odd_policy_outputs_are_read_alike() -> None:
    """numpy and integer commands, a None force (NaN in the trace), done from the policy; an
    exception in the policy propagates from both loops."""
    from apf_mj.sim import PolicyOutput

    world = build_world("ddmr_xl430")

    class Odd:
        def reset(self) -> None:
            self.n = 0

        def __call__(self, t, x, y, heading):
            self.n += 1
            return PolicyOutput(np.float32(2.123456), 3, np.float64(0.1), 0, None, 1.5,
                                np.int64(1), ("odd",) if self.n == 3 else (), self.n > 40)

    config = LoopConfig(duration_s=2.0, settle_s=0.2)
    a = run_loop(world, config, Odd(), compiled=False)
    b = run_loop(world, config, Odd(), compiled=True)
    _assert_identical(a, b)
    assert np.isnan(b.trace["force_x"]).all() and b.measures["arrived"]
    assert b.trace.events == [(0.04, "odd")]

    class Failing(Odd):
        def __call__(self, t, x, y, heading):
            if t > 0.5:
                raise RuntimeError("policy failed")
            return super().__call__(t, x, y, heading)

    for flag in (False, True):
        with pytest.raises(RuntimeError, match="policy failed"):
            run_loop(world, config, Failing(), compiled=flag)


def test_open_loop_drives_and_long_runs_bit_identical(monkeypatch) -> None:
    """ConstantWheelPolicy (apf-mj drive), encoder offsets near the wrap, and a run longer than
    the first trace arrays (they grow)."""
    monkeypatch.setattr(compiled, "_FIRST_ROWS", 64)
    world = build_world("ddmr_xl430")
    h = world.handles
    policy = ConstantWheelPolicy(4.0, 2.5, h.wheel_radius_m, h.half_track_m)
    config = LoopConfig(duration_s=7.0, encoder_bits=12, encoder_offset_counts=(2040, -2040),
                        gyro_bias_radps=0.003, seed=5)
    a = run_loop(world, config, policy, compiled=False)
    b = run_loop(world, config, policy, compiled=True)
    assert len(b.trace) == 351
    _assert_identical(a, b)


def test_a_robot_leaving_the_floor_fails_alike() -> None:
    world = build_world("ddmr_xl430")
    h = world.handles
    policy = ConstantWheelPolicy(3.0, 3.0, h.wheel_radius_m, h.half_track_m)
    world.model.opt.gravity[:] = (0.0, 0.0, 9.81)  # falls upwards
    try:
        a = run_loop(world, LoopConfig(duration_s=10.0), policy, compiled=False)
        b = run_loop(world, LoopConfig(duration_s=10.0), policy, compiled=True)
    finally:
        world.model.opt.gravity[:] = (0.0, 0.0, -9.81)
    assert b.measures["failure"]["code"] == "left_floor"
    _assert_identical(a, b)


def test_a_physics_warning_fails_alike() -> None:
    """MuJoCo's warning (its handler runs from inside the compiled loop's mj_step) ends both
    runs the same way."""
    world = build_world("ddmr_xl430")
    h = world.handles
    policy = ConstantWheelPolicy(3.0, 3.0, h.wheel_radius_m, h.half_track_m)
    world.model.opt.gravity[:] = (0.0, 0.0, -1e30)  # diverges at once
    try:
        a = run_loop(world, LoopConfig(duration_s=2.0), policy, compiled=False)
        b = run_loop(world, LoopConfig(duration_s=2.0), policy, compiled=True)
    finally:
        world.model.opt.gravity[:] = (0.0, 0.0, -9.81)
    assert b.measures["failure"]["code"] == "physics_warning"
    assert "mjWARN_BADQACC" in b.measures["failure"]["text"]
    np.testing.assert_array_equal(a.trace.data, b.trace.data)
    assert a.measures["failure"] == b.measures["failure"]
    assert a.measures["mujoco_warnings"] == b.measures["mujoco_warnings"] >= 1


def test_an_interrupt_ends_a_compiled_run_with_the_trace_so_far() -> None:
    """SIGINT's KeyboardInterrupt reaches the compiled loop between two ticks."""
    world = build_world("ddmr_xl430")
    h = world.handles
    policy = ConstantWheelPolicy(3.0, 2.0, h.wheel_radius_m, h.half_track_m)

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 0.3)
    try:
        result = run_loop(world, LoopConfig(duration_s=5000.0), policy, compiled=True)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
    assert result.measures["failure"]["code"] == "interrupted"
    rows = len(result.trace)
    assert 0 < rows < 250_001
    assert result.measures["sim_time_s"] == pytest.approx((rows - 1) * 0.02 + 0.02)
    assert np.all(np.isfinite(result.trace.data[:, :16]))
    assert np.all(result.trace.qpos[:, 3] != 0.0)  # every row holds a real quaternion


def test_a_tick_hook_runs_interpreted(cache) -> None:
    scenario = load_scenario(ENV1, ["duration_s=2"])
    world = cache.get(scenario.robot, scenario.obstacles, (scenario.goal.x_m, scenario.goal.y_m),
                      scenario.goal.tolerance_m)
    seen: list[int] = []
    hooked = run_loop(world, loop_config(scenario), make_policy(scenario, world),
                      on_tick=seen.append)
    assert seen == list(range(len(hooked.trace)))
    with pytest.raises(ValueError, match="on_tick"):
        run_loop(world, loop_config(scenario), make_policy(scenario, world),
                 on_tick=seen.append, compiled=True)
    plain = run_loop(world, loop_config(scenario), make_policy(scenario, world))
    _assert_identical(hooked, plain)


def test_an_interrupt_from_a_policy_keeps_the_trace_so_far() -> None:
    """KeyboardInterrupt raised by the policy itself, as tests/test_sim.py does it."""
    from apf_mj.sim import PolicyOutput

    world = build_world("ddmr_xl430")

    class Interrupting:
        def reset(self) -> None:
            self.n = 0

        def __call__(self, t, x, y, heading):
            self.n += 1
            if self.n > 50:
                raise KeyboardInterrupt
            return PolicyOutput(2.0, 2.0, 0.0, 0.0)

    a = run_loop(world, LoopConfig(duration_s=100.0), Interrupting(), compiled=False)
    b = run_loop(world, LoopConfig(duration_s=100.0), Interrupting(), compiled=True)
    assert b.measures["failure"]["code"] == "interrupted" and len(b.trace) == 50
    _assert_identical(a, b)


def test_the_compiled_arithmetic_is_the_interpreters() -> None:
    """hypot, remainder, atan2 and the angle wrap against :mod:`math` over many magnitudes,
    and the libm hypot against numpy's (what the clearance uses from 24 obstacles)."""
    from apf_mj import _cloop
    from apf_mj.metrics import wrap_angle

    rng = np.random.default_rng(7)
    n = 200_000
    scale = 10.0 ** rng.uniform(-8, 6, n)
    a = rng.standard_normal(n) * scale
    b = rng.standard_normal(n) * scale[::-1]
    b[:1000] = a[:1000] * 0.75  # exact Pythagorean ratios
    out = np.empty((n, 5))
    _cloop.probe_math(a, b, out)
    tau = 2.0 * math.pi
    expected = np.array([(math.hypot(x, y), math.remainder(x, tau), math.atan2(x, y),
                          wrap_angle(x)) for x, y in zip(a.tolist(), b.tolist(), strict=True)])
    np.testing.assert_array_equal(out[:, [0, 1, 2, 4]], expected)
    np.testing.assert_array_equal(out[:, 3], np.hypot(a, b))
    specials = np.array([0.0, -0.0, math.inf, -math.inf, math.nan, 5e-324, 1e308])
    sa, sb = (np.ascontiguousarray(v.ravel()) for v in np.meshgrid(specials, specials))
    out = np.empty((sa.size, 5))
    _cloop.probe_math(sa, sb, out)
    for i, (x, y) in enumerate(zip(sa.tolist(), sb.tolist(), strict=True)):
        for got, want in ((out[i, 0], math.hypot(x, y)), (out[i, 2], math.atan2(x, y))):
            assert got == want or (math.isnan(got) and math.isnan(want)), (x, y)
    assert compiled._arithmetic_matches(_cloop)


def test_replay_steps_as_mj_step_does() -> None:
    world = build_world("ddmr_xl430")
    model = world.model
    configure(world, 1.0, 0.005)
    h = world.handles
    ctrl = np.c_[np.linspace(0.0, 5.0, 100), np.linspace(0.0, -3.0, 100)]
    by_python = mujoco.MjData(model)
    by_c = mujoco.MjData(model)
    for d in (by_python, by_c):
        set_start_pose(world, d, 0.0, 0.0, 0.0)
    for left, right in ctrl.tolist():
        by_python.ctrl[h.left_actuator] = left
        by_python.ctrl[h.right_actuator] = right
        mujoco.mj_step(model, by_python, 4)
    compiled.replay(model, by_c, ctrl, h.left_actuator, h.right_actuator, 4)
    np.testing.assert_array_equal(by_python.qpos, by_c.qpos)
    np.testing.assert_array_equal(by_python.qvel, by_c.qvel)
    assert by_c.time == pytest.approx(2.0)


def test_without_the_extension_runs_are_interpreted(monkeypatch) -> None:
    """status() names the reason; the default falls back, compiled=True refuses."""
    monkeypatch.setattr(compiled, "_library",
                        lambda: (None, 0, "the extension apf_mj._cloop is not built (test)"))
    assert not compiled.available()
    assert "not built" in compiled.status()
    world = build_world("ddmr_xl430")
    h = world.handles
    policy = ConstantWheelPolicy(3.0, 3.0, h.wheel_radius_m, h.half_track_m)
    assert len(run_loop(world, LoopConfig(duration_s=0.2), policy).trace) == 11
    with pytest.raises(RuntimeError, match="not built"):
        run_loop(world, LoopConfig(duration_s=0.2), policy, compiled=True)


def test_an_extension_built_for_another_mujoco_is_refused(monkeypatch) -> None:
    monkeypatch.setattr(mujoco, "mj_version", lambda: 1)
    module, address, why = compiled._library.__wrapped__()
    assert module is None and "built for MuJoCo" in why and "reinstall" in why


def test_the_environment_switch_turns_it_off(monkeypatch) -> None:
    monkeypatch.setenv(compiled.ENV_SWITCH, "0")
    module, _, why = compiled._library.__wrapped__()
    assert module is None and why == "turned off by APF_MJ_COMPILED=0"
    monkeypatch.setenv(compiled.ENV_SWITCH, "1")
    assert compiled._library.__wrapped__()[0] is not None


def test_a_process_with_the_switch_off_runs_interpreted_and_alike(tmp_path) -> None:
    """A whole CLI run with APF_MJ_COMPILED=0 gives the summary a compiled run gives."""
    import json
    import os
    import subprocess
    import sys

    exe = Path(sys.executable).with_name("apf-mj")
    results = {}
    for switch in ("0", "1"):
        out = tmp_path / switch
        env = {**os.environ, compiled.ENV_SWITCH: switch}
        subprocess.run([str(exe), "run", str(ENV1), "--out", str(out), "--no-mcap", "--no-plot"],
                       env=env, check=True, capture_output=True)
        summary = json.loads((out / "summary.json").read_text())
        results[switch] = {k: v for k, v in summary.items() if k not in TIMINGS}
    assert results["0"] == results["1"]
