"""Batched runs: every run of a batch is bit for bit the run apf_mj.runner.run_scenario gives."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from apf_mj.batch import (
    MAX_BATCH,
    TRACE_BYTES_PER_BATCH,
    batch_key,
    batch_limit,
    batchable,
    numpy_matches_math,
    run_batch,
    run_scenarios,
)
from apf_mj.runner import loop_config, make_policy, run_scenario
from apf_mj.scenario import load_scenario
from apf_mj.scene import WorldCache

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
ENV1 = SCENARIOS / "paper_b_env1.toml"
#: Keys of a summary that are timings, not results.
TIMINGS = ("wall_time_s", "real_time_factor")


def _assert_same(single, batched) -> None:
    assert len(single) == len(batched)
    for a, b in zip(single, batched, strict=True):
        assert a.scenario == b.scenario
        np.testing.assert_array_equal(a.trace.data, b.trace.data)
        np.testing.assert_array_equal(a.trace.qpos, b.trace.qpos)
        assert a.trace.events == b.trace.events
        assert {k: v for k, v in a.summary.items() if k not in TIMINGS} == {
            k: v for k, v in b.summary.items() if k not in TIMINGS
        }


def _runs(overrides: list[list[str]], base: Path = ENV1) -> list:
    return [load_scenario(base, o) for o in overrides]


def test_numpy_matches_math_here() -> None:
    assert numpy_matches_math()


def test_a_batch_of_whole_paper_b_runs_is_bit_identical_to_single_runs() -> None:
    """Full runs of environment 1: stalls, escapes, arrival and settling at different ticks,
    gains, noise, bias and seeds differing run to run."""
    runs = _runs([
        ["seed=0"],
        ["seed=1", "controller.k_att=2.0"],
        ["seed=2", "controller.k_att=0.5", "controller.stall_window_s=3.0"],
        ["seed=3", "sensors.gyro_noise_std_radps=0"],
        ["seed=4", "sensors.gyro_bias_radps=0.01", "controller.max_speed_mps=0.15"],
    ])
    cache = WorldCache()
    single = [run_scenario(s, cache) for s in runs]
    batched = run_scenarios(runs, cache, batch_size=MAX_BATCH, min_batch=2)
    _assert_same(single, batched)
    events = {text for r in batched for _, text in r.trace.events}
    assert {"stall detected", "escape engaged", "escape ended", "goal reached"} <= events
    assert len({len(r.trace) for r in batched}) > 1  # the runs ended at different ticks
    assert sum(r.summary["reached"] for r in batched) >= 3


def test_collisions_stuck_runs_and_encoder_heading_in_a_batch() -> None:
    runs = _runs([
        ["sensors.heading_source=encoders", "sim.stuck_timeout_s=5", "duration_s=25"],
        ["sensors.heading_source=encoders", "sim.stuck_timeout_s=5", "duration_s=25",
         "controller.k_rep=1e-9"],
        ["sensors.heading_source=encoders", "sim.stuck_timeout_s=5", "duration_s=25",
         "controller.speed_gain_mps=1e-6"],
        ["sensors.heading_source=encoders", "sim.stuck_timeout_s=5", "duration_s=25",
         "sensors.encoder_bits=12", "seed=9"],
    ])
    cache = WorldCache()
    single = [run_scenario(s, cache) for s in runs]
    batched = run_scenarios(runs, cache, batch_size=MAX_BATCH, min_batch=2)
    _assert_same(single, batched)
    assert batched[1].summary["collisions"] >= 1
    assert batched[2].summary["failure"]["code"] == "stuck"


def test_paper_a_runs_with_a_walking_person_are_bit_identical_in_a_batch() -> None:
    """Paper A's controller, its control point, the mocap person placed every tick (and every
    physics step near the robot), collisions with the field off."""
    person = SCENARIOS / "paper_a_person.toml"
    runs = _runs([
        ["seed=0"],
        ["seed=1", "controller.eta=1e-6"],
        ["seed=2", "controller.influence_m=2.0", "controller.v_max_mps=0.8"],
        ["seed=3", "controller.omega_max_radps=0.4", "sensors.gyro_noise_std_radps=0"],
    ], person)
    cache = WorldCache()
    single = [run_scenario(s, cache) for s in runs]
    batched = run_scenarios(runs, cache, batch_size=MAX_BATCH, min_batch=2)
    _assert_same(single, batched)
    for a, b in zip(single, batched, strict=True):
        np.testing.assert_array_equal(a.trace.mocap_pos, b.trace.mocap_pos)
    assert batched[0].summary["passed"]
    assert batched[1].summary["collisions"] >= 1  # without the field the person walks into it
    assert np.ptp(batched[0].trace.mocap_pos[:, 0, :2], axis=0).max() > 5.0


def test_a_route_of_waypoints_in_a_batch_is_bit_identical() -> None:
    """Paper A's warehouse route: waypoints passed (re-targeting each run's controller), a
    pallet truck crossing, the field off in one run."""
    route = SCENARIOS / "paper_a_warehouse_route.toml"
    runs = _runs([["seed=0"], ["seed=1", "controller.eta=1e-6"],
                  ["seed=2", "controller.v_max_mps=0.6"]], route)
    cache = WorldCache()
    single = [run_scenario(s, cache) for s in runs]
    batched = run_scenarios(runs, cache, batch_size=MAX_BATCH, min_batch=2)
    _assert_same(single, batched)
    for r in batched:
        assert [text for _, text in r.trace.events if text.startswith("waypoint")] == [
            "waypoint 0 reached", "waypoint 1 reached", "waypoint 2 reached"]


def _crowded(seed: int) -> object:
    """Environment 1 with 24 more posts far away: the clearance goes numpy, batches do not."""
    posts = [f"obstacles.{1 + i}={{x_m = {5.0 + 0.3 * i}, y_m = 4.0, radius_m = 0.05}}"
             for i in range(24)]
    return load_scenario(ENV1, ["duration_s=5", f"seed={seed}", *posts])


def test_other_runs_go_one_by_one_and_keep_their_order() -> None:
    crowded = _crowded(0)
    env1 = _runs([["duration_s=5", "seed=1"], ["duration_s=5", "seed=2"]])
    cache = WorldCache()
    assert not batchable(crowded)
    assert batchable(env1[0])
    assert batchable(load_scenario(SCENARIOS / "paper_a_warehouse_route.toml"))
    order = [env1[0], crowded, env1[1]]
    single = [run_scenario(s, cache) for s in order]
    _assert_same(single, run_scenarios(order, cache, batch_size=MAX_BATCH, min_batch=2))
    # batch size 1: everything one by one, the same results
    _assert_same(single, run_scenarios(order, cache, batch_size=1))


def test_sweep_and_batch_agree_on_the_batch_sizes() -> None:
    from apf_mj import batch, sweep

    assert (sweep.AUTO_BATCH_MIN, sweep.AUTO_BATCH_MAX) == (batch.MIN_BATCH, batch.MAX_BATCH)


def test_batch_key_separates_what_a_batch_holds_equal() -> None:
    a, b, c = _runs([["seed=1"], ["seed=2", "controller.k_att=3"], ["sim.ctrl_dt_s=0.04"]])
    assert batch_key(a) == batch_key(b) != batch_key(c)


def test_run_batch_refuses_mixed_loops() -> None:
    a, c = _runs([["seed=1"], ["sim.ctrl_dt_s=0.04"]])
    cache = WorldCache()
    world = cache.get(a.robot, a.obstacles, (a.goal.x_m, a.goal.y_m), a.goal.tolerance_m)
    with pytest.raises(ValueError, match="ctrl_dt_s"):
        run_batch(world, [loop_config(a), loop_config(c)],
                  [make_policy(a, world), make_policy(c, world)])
    with pytest.raises(ValueError, match="one policy per config"):
        run_batch(world, [loop_config(a)], [])


def test_batches_of_long_runs_are_capped_by_their_traces_memory() -> None:
    short, long = _runs([["duration_s=120"], ["duration_s=3600"]])
    assert batch_limit(short) >= 128
    assert 1 <= batch_limit(long) < 32
    ticks = 3600 / long.sim.ctrl_dt_s + 1
    assert batch_limit(long) * ticks * (21 + 9) * 8 <= TRACE_BYTES_PER_BATCH


def test_run_scenarios_batches_by_default_only_without_the_compiled_loop(monkeypatch) -> None:
    """Batches beat only the interpreted loop: by default they form only where the compiled
    loop is not available; an explicit size still batches (and the tests above use one)."""
    import apf_mj.batch as batch_module
    from apf_mj import compiled

    calls: list[int] = []
    real = batch_module.run_batch

    def counting(world, configs, policies):
        calls.append(len(configs))
        return real(world, configs, policies)

    monkeypatch.setattr(batch_module, "run_batch", counting)
    runs = _runs([["duration_s=2", f"seed={i}"] for i in range(4)])
    cache = WorldCache()
    one_by_one = run_scenarios(runs, cache, min_batch=2)
    assert calls == ([] if compiled.available() else [4])
    calls.clear()
    monkeypatch.setattr(compiled, "available", lambda: False)
    batched = run_scenarios(runs, cache, min_batch=2)
    assert calls == [4]
    explicit = run_scenarios(runs, cache, batch_size=2, min_batch=2)
    assert calls == [4, 2, 2]
    _assert_same(one_by_one, batched)
    _assert_same(one_by_one, explicit)
