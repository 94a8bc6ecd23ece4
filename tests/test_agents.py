"""agents/: a short training run of each algorithm (learning runs: the policy's
parameters change and the run directory is complete), SubprocVecEnv training,
the evaluation report and the baselines."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "agents"))

import baselines  # noqa: E402
import evaluate  # noqa: E402
import train  # noqa: E402

SMALL = {
    "ppo": "contactgym/WallReach-v0:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n  n_steps: 32\n  batch_size: 32\n  n_epochs: 2\n",
    "maskable_ppo": "contactgym/WallReach-v0:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n  n_steps: 32\n  batch_size: 32\n  n_epochs: 2\n",
    "dqn": "contactgym/WallReach-v0:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n  learning_starts: 16\n  train_freq: 4\n  batch_size: 16\n  buffer_size: 1000\n  target_update_interval: 20\n",
}


def _params(model):
    return np.concatenate([p.detach().cpu().numpy().ravel() for p in model.policy.parameters()])


@pytest.mark.parametrize("algo", ["ppo", "maskable_ppo", "dqn"])
def test_short_training_runs(algo, tmp_path):
    from common import algorithms

    hp = tmp_path / "hp.yml"
    hp.write_text(SMALL[algo])
    run = train.train(
        algo, "contactgym/WallReach-v0", vec="dummy", runs_dir=tmp_path, name="run", eval_freq=10**6,
        checkpoint_freq=32, progress=False, hyperparams_file=hp,
    )
    assert (run / "model.zip").is_file() and (run / "checkpoints").is_dir() and any((run / "tb").iterdir())
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["algo"] == algo and cfg["timesteps"] == 64
    assert (tmp_path / "latest").resolve() == run.resolve()
    # Learning ran: the trained parameters differ from a fresh model's with the same seed.
    cls = algorithms()[algo]
    trained = cls.load(str(run / "model.zip"), device="cpu")
    import gymnasium as gym

    fresh = cls("MlpPolicy", gym.make("contactgym/WallReach-v0"), seed=0, device="cpu")
    assert not np.allclose(_params(trained), _params(fresh))


def test_subproc_training_runs(tmp_path):
    hp = tmp_path / "hp.yml"
    hp.write_text(SMALL["ppo"].replace("n_envs: 1", "n_envs: 2"))
    run = train.train("ppo", "contactgym/WallReach-v0", vec="subproc", runs_dir=tmp_path, name="sub", eval_freq=10**6, progress=False, hyperparams_file=hp)
    assert json.loads((run / "config.json").read_text())["n_envs"] == 2


def test_evaluation_report(tmp_path):
    out = tmp_path / "eval.json"
    report = evaluate.evaluate("contactgym/WallReach-v0", None, None, 3, ["never_reach", "capture_point"], 1, out)
    saved = json.loads(out.read_text())
    assert saved == json.loads(json.dumps(report))
    assert saved["seeds"] == [evaluate.HELD_OUT_SEED + i for i in range(3)]
    for name in ("never_reach", "capture_point"):
        r = saved["agents"][name]
        assert 0.0 <= r["ci95"][0] <= r["success_rate"] <= r["ci95"][1] <= 1.0
        assert r["falls"] <= 3
    assert saved["agents"]["never_reach"]["contacts_used"] == 0.0
    assert "never_reach" in evaluate.format_table(report)


def test_wilson_interval():
    lo, hi = evaluate.wilson_interval(90, 100)
    assert lo == pytest.approx(0.8256, abs=1e-3) and hi == pytest.approx(0.9448, abs=1e-3)
    assert evaluate.wilson_interval(0, 10)[0] == 0.0


def test_baselines():
    class Env:
        def action_masks(self):
            return np.array([True] * 5)

    obs = np.zeros(33, dtype=np.float32)
    obs[baselines.CP_MARGIN] = 0.05
    cp = baselines.make_baseline("capture_point")
    cp.reset()
    assert cp(obs, Env()) == baselines.WAIT
    obs[baselines.CP_MARGIN] = -0.01
    assert cp(obs, Env()) == baselines.REACH_BOTH
    assert cp(obs, Env()) == baselines.WAIT  # once
    ri = baselines.make_baseline("reach_immediately")
    ri.reset()
    assert ri(obs, Env()) == baselines.REACH_BOTH and ri(obs, Env()) == baselines.WAIT
    with pytest.raises(ValueError):
        baselines.make_baseline("nope")
