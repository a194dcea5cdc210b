"""apf_mj.gym.policy: a policy run as a controller gives the run of the equivalent controller,
sees the Features observation, a saved model round-trips, a bad model file is one clear error,
and the example's trained policy runs in ``apf-mj benchmark``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import apf_mj
from apf_mj.cli import main
from apf_mj.errors import ControllerSpecError
from apf_mj.gym import MlpPolicy, PolicyController, load_policy
from apf_mj.gym.features import FEATURE_KEYS, Features
from apf_mj.sim.scene import WorldCache

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "learned_policy"
ACTION = (0.5, -0.3)
#: Figures of a summary that differ between two runs of one scenario (or name the controller).
UNSTABLE = ("wall_time_s", "real_time_factor", "scenario", "controller")


@pytest.fixture(scope="module")
def env4():
    return apf_mj.load_scenario("paper_b_env4", ["sensors.lidar.enabled=true", "duration_s=3"])


class ConstantCommand(apf_mj.Controller):
    """The command a constant action means, written by hand."""

    def step(self, obs):
        robot = self.task.robot
        return apf_mj.Command(v_mps=ACTION[0] * robot.max_speed_mps,
                              omega_radps=ACTION[1] * robot.max_yaw_rate_radps, mode="policy")


def _figures(result) -> dict:
    return {k: v for k, v in result.summary.items() if k not in UNSTABLE}


def test_a_constant_policy_runs_as_the_controller_of_its_command(env4):
    cache = WorldCache()
    seen: list[dict] = []

    def policy(obs):
        seen.append(obs)
        return np.array(ACTION)

    mine = apf_mj.run_scenario(env4, cache, controller=PolicyController(policy))
    theirs = apf_mj.run_scenario(env4, cache, controller=ConstantCommand())
    assert _figures(mine) == _figures(theirs)
    assert np.array_equal(mine.trace["x_m"], theirs.trace["x_m"])
    assert mine.summary["path_length_m"] > 0.1
    # it saw the Features observation: every key, the lidar after the first scan, its actions
    assert all(list(o) == list(FEATURE_KEYS) for o in seen)
    assert seen[0]["lidar"].shape == (Features().beams,)
    assert np.any(seen[-1]["lidar"] < Features().range_max_m)  # env4's posts, in the scan
    assert np.allclose(seen[-1]["last_action"], ACTION)
    assert seen[-1]["target"][0] > 0 and np.any(seen[-1]["wheels"] != 0)


def test_it_declares_the_lidar_and_a_scenario_without_it_is_refused():
    assert PolicyController.sensors == ("lidar",)
    bare = apf_mj.load_scenario("paper_b_env4", ["duration_s=1"])
    with pytest.raises(apf_mj.ScenarioError, match="sensors.lidar.enabled = true"):
        apf_mj.Simulation(bare, PolicyController(lambda obs: np.zeros(2)))


def _random_model(rng, beams=5, action="wheels") -> MlpPolicy:
    n = beams + 6
    return MlpPolicy([(rng.normal(size=(4, n)), rng.normal(size=4)),
                      (rng.normal(size=(2, 4)), rng.normal(size=2))], beams=beams,
                     range_max_m=2.0, action=action, obs_offset=rng.normal(size=n),
                     obs_scale=rng.uniform(0.5, 2, size=n), obs_clip=2.5)


def test_a_saved_model_round_trips(tmp_path):
    rng = np.random.default_rng(3)
    model = _random_model(rng)
    model.save(tmp_path / "m.npz")
    again = load_policy(tmp_path / "m.npz")
    for _ in range(5):
        obs = {"lidar": rng.uniform(0, 2, 5), "target": rng.normal(size=2),
               "wheels": rng.normal(size=2), "last_action": rng.uniform(-1, 1, 2)}
        assert np.array_equal(model(obs), again(obs))
        assert np.all(np.abs(model(obs)) <= 1)
    controller = PolicyController(str(tmp_path / "m.npz"))
    assert controller.action == "wheels"
    assert (controller.features.beams, controller.features.range_max_m) == (5, 2.0)


def test_a_bad_model_file_is_one_error_naming_it(tmp_path):
    (tmp_path / "text.npz").write_text("not a model")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    for name, why in (("missing.npz", "not found"), ("text.npz", "not an .npz file"),
                      ("other.npz", "no format entry")):
        with pytest.raises(ControllerSpecError) as err:
            PolicyController(tmp_path / name)
        text = str(err.value)
        assert name in text and why in text and "\n" not in text
        assert text.startswith("model: expected an apf-mj policy file")
    with pytest.raises(ValueError, match="last layer"):
        MlpPolicy([(np.zeros((3, 42)), np.zeros(3))])


def _bench(tmp_path, folder: Path) -> tuple[int, Path]:
    """The example's policy in a benchmark of one short world (a folder family: paper B's
    environment 4, 4 s; its lidar off, as the generated worlds leave it)."""
    family = tmp_path / "short"
    family.mkdir(exist_ok=True)
    text = (ROOT / "scenarios" / "paper_b_env4.toml").read_text()
    (family / "env4.toml").write_text(text.replace("duration_s = ", "duration_s = 4 # ", 1))
    out = tmp_path / "bench"
    code = main([
        "benchmark", str(family), "--controllers", f"{folder / 'policy.py'}:Policy",
        "--worlds", "1", "--seeds", "0", "--workers", "1", "--stills", "0", "--quiet",
        "--out", str(out)])
    return code, out


@pytest.mark.slow
def test_the_example_policy_runs_in_apf_mj_benchmark(tmp_path):
    code, out = _bench(tmp_path, EXAMPLE)
    assert code == 0
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert len(rows) == 1 and rows[0]["error"] is None
    assert rows[0]["controller"].endswith("policy.py:Policy")
    assert rows[0]["summary"]["sim_time_s"] > 1.0  # it ran, with the lidar it declares
    assert rows[0]["summary"]["path_length_m"] > 0.05
    assert "policy.py:Policy" in (out / "leaderboard.md").read_text()


def test_the_example_without_its_weights_is_refused_before_any_run(tmp_path, capsys):
    folder = tmp_path / "copy"
    folder.mkdir()
    shutil.copy(EXAMPLE / "policy.py", folder / "policy.py")
    code, out = _bench(tmp_path, folder)
    assert code == 2 and not out.exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "weights.npz" in err[0] and "not found" in err[0]


def test_the_env_and_the_controller_see_the_same_with_narrow_encoders():
    """One scenario, seed and action sequence through NavigateEnv and through PolicyController:
    the same observations tick by tick (16-bit registers that wrap, 24 sectors)."""
    import numpy as np

    from apf_mj import load_scenario, run_scenario
    from apf_mj.gym.env import NavigateEnv
    from apf_mj.gym.features import Features
    from apf_mj.gym.policy import PolicyController

    overrides = ["duration_s=6", "sensors.lidar.enabled=true", "sensors.encoder_bits=8",
                 "start.heading_rad=1.5708", "goal.y_m=5"]
    actions = [np.array([0.8, 0.3 * np.sin(0.05 * k)], dtype=np.float32) for k in range(400)]
    env = NavigateEnv("paper_b_env4", overrides=overrides, beams=24)
    obs, _ = env.reset(seed=3)
    from_env = [obs]
    for a in actions:
        obs, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            break
        from_env.append(obs)
    seen: list[dict] = []

    def policy(o):
        seen.append(o)
        return actions[len(seen) - 1]

    scenario = load_scenario("paper_b_env4", [*overrides, "seed=3"])
    run_scenario(scenario, controller=PolicyController(policy, features=Features(beams=24)))
    assert len(seen) >= len(from_env) > 100
    for a, b in zip(from_env, seen, strict=False):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
    wheels = np.array([o["wheels"] for o in seen])
    assert np.abs(wheels).max() < 20.0  # an 8-bit register wraps every 1/16 turn: read right
