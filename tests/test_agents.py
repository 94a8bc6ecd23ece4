"""agents/train.py and the package's agents: a short training run of each
algorithm (learning runs: the policy's parameters change and the run directory
is complete), SubprocVecEnv training, the evaluation report
(:mod:`contactgym.evaluation`) and the baselines (:mod:`contactgym.baselines`)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from contactgym import baselines, evaluation

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "agents"))

import train  # noqa: E402  (agents/train.py, a script)

SMALL = {
    "ppo": "contactgym/WallReach-v0:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n  n_steps: 32\n  batch_size: 32\n  n_epochs: 2\n",
    "maskable_ppo": "contactgym/WallReach-v0:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n  n_steps: 32\n  batch_size: 32\n  n_epochs: 2\n",
    "dqn": "contactgym/WallReach-v0:\n  n_envs: 1\n  n_timesteps: 64\n  policy: MlpPolicy\n  learning_starts: 16\n  train_freq: 4\n  batch_size: 16\n  buffer_size: 1000\n  target_update_interval: 20\n",
}


def _params(model):
    return np.concatenate([p.detach().cpu().numpy().ravel() for p in model.policy.parameters()])


@pytest.mark.parametrize("algo", ["ppo", "maskable_ppo", "dqn"])
def test_short_training_runs(algo, tmp_path):
    from contactgym.algorithms import algorithms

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
    report = evaluation.evaluate("contactgym/WallReach-v0", None, None, 3, ["never_reach", "capture_point"], 1, out)
    saved = json.loads(out.read_text())
    assert saved == json.loads(json.dumps(report))
    assert saved["seeds"] == [evaluation.HELD_OUT_SEED + i for i in range(3)]
    for name in ("never_reach", "capture_point"):
        r = saved["agents"][name]
        assert 0.0 <= r["ci95"][0] <= r["success_rate"] <= r["ci95"][1] <= 1.0
        assert r["falls"] <= 3
    assert saved["agents"]["never_reach"]["contacts_used"] == 0.0
    assert "never_reach" in evaluation.format_table(report)


def test_summary_reports_the_seconds_with_a_hand_in_contact():
    """``hand_seconds`` (Brace-v0's info) is averaged over the episodes; an
    environment that does not report it gives ``None``, and the table's column
    then shows for the agents that have it only."""
    def outcome(hand_seconds):
        return dict(seed=0, success=True, fall=False, ret=1.0, length=10, contacts=1, hand_seconds=hand_seconds)

    braced = evaluation.summarize([outcome(1.5), outcome(0.0), outcome(3.0)])
    assert braced["hand_seconds"] == pytest.approx(1.5, abs=1e-12)
    assert evaluation.summarize([outcome(None), outcome(None)])["hand_seconds"] is None
    assert evaluation.summarize([outcome(2.0), outcome(None)])["hand_seconds"] is None
    free = evaluation.summarize([outcome(None)])
    report = {"env_id": "e", "episodes": 3, "seeds": [0, 1, 2], "physics": ["mujoco"],
              "agents": {"a": {**braced, "by_physics": {"mujoco": braced}}, "b": {**free, "by_physics": {"mujoco": free}}}}
    head, row_a, row_b = evaluation.format_table(report).splitlines()[1:]
    assert head.split()[-2:] == ["hand", "s"]
    assert row_a.split()[-1] == "1.50" and row_b.split()[-1] == "-"
    assert "hand s" not in evaluation.format_table({**report, "agents": {"b": report["agents"]["b"]}})


def test_evaluate_script_writes_the_report(tmp_path):
    """``agents/evaluate.py`` is the package's evaluation behind the same options."""
    import subprocess

    out = tmp_path / "eval.json"
    proc = subprocess.run(
        [sys.executable, str(ROOT / "agents" / "evaluate.py"), "--baselines", "never_reach", "--episodes", "1",
         "--workers", "1", "--out", str(out)], capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "never_reach" in proc.stdout and f"report written to {out}" in proc.stdout
    saved = json.loads(out.read_text())
    assert saved["seeds"] == [evaluation.HELD_OUT_SEED] and set(saved["agents"]) == {"never_reach"}


def test_evaluation_without_ray(tmp_path):
    """Ray is optional: with ``import ray`` failing, the evaluation runs serially
    and ``--ray`` exits with status 2 saying what to install (tests/test_ray.py
    runs it on a cluster)."""
    import subprocess

    out = tmp_path / "eval.json"
    code = (
        "import sys; sys.modules['ray'] = None\n"  # as if not installed: import ray raises ImportError
        "from contactgym import evaluation\n"
        "args = ['--baselines', 'never_reach', '--episodes', '1', '--workers', '1']\n"
        f"assert evaluation.main(args + ['--out', {str(out)!r}]) == 0\n"
        "sys.exit(evaluation.main(args + ['--ray']))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert json.loads(out.read_text())["agents"]["never_reach"]["success_rate"] >= 0.0
    assert proc.returncode == 2, proc.stderr
    assert "--ray needs Ray, which is not installed" in proc.stderr and "pip install 'ray[default]" in proc.stderr


def test_wilson_interval():
    lo, hi = evaluation.wilson_interval(90, 100)
    assert lo == pytest.approx(0.8256, abs=1e-3) and hi == pytest.approx(0.9448, abs=1e-3)
    assert evaluation.wilson_interval(0, 10)[0] == 0.0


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


def _probs(model, obs):
    return model.policy.get_distribution(model.policy.obs_to_tensor(obs)[0]).distribution.probs.detach().numpy()[0]


def test_prior_policy_starts_from_its_logits(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import PPO

    import contactgym  # noqa: F401  (registers the ids)
    from contactgym.policies import PriorMlpPolicy

    env = gym.make("contactgym/WallReach-v0")
    prior = [3.0, 0.0, 0.0, 0.0, 0.0]
    expected = np.exp(prior) / np.sum(np.exp(prior))  # wait 0.834, each other action 0.041
    model = PPO(PriorMlpPolicy, env, policy_kwargs={"action_prior": prior}, seed=0, device="cpu", n_steps=32, batch_size=32)
    uniform = PPO("MlpPolicy", env, seed=0, device="cpu", n_steps=32, batch_size=32)
    for seed in (1, 2, 3):
        obs, _ = env.reset(seed=seed)
        assert np.allclose(_probs(model, obs), expected, atol=0.02)
        assert np.allclose(_probs(uniform, obs), 0.2, atol=0.02)
    # Saved and loaded, the policy keeps its class, its prior and its probabilities.
    model.save(tmp_path / "m.zip")
    loaded = PPO.load(tmp_path / "m.zip", device="cpu")
    assert isinstance(loaded.policy, PriorMlpPolicy) and loaded.policy.action_prior == prior
    assert np.allclose(_probs(loaded, obs), _probs(model, obs), atol=1e-7)
    for bad in ([1.0, 2.0], [float("nan")] * 5):
        with pytest.raises(ValueError, match="action_prior"):
            PPO(PriorMlpPolicy, env, policy_kwargs={"action_prior": bad}, device="cpu")


def test_maskable_prior_policy_takes_the_softmax_over_the_valid_actions():
    """``MaskablePriorMlpPolicy``: MaskablePPO's probabilities are the prior's
    softmax over the actions the mask allows, and zero for the others."""
    import gymnasium as gym
    from sb3_contrib import MaskablePPO

    import contactgym  # noqa: F401  (registers the ids)
    from contactgym.policies import MaskablePriorMlpPolicy

    env = gym.make("contactgym/WallReach-v0")
    prior = np.array([3.0, 1.0, 0.0, -1.0, 0.5])
    model = MaskablePPO(MaskablePriorMlpPolicy, env, policy_kwargs={"action_prior": list(prior)}, seed=0, device="cpu",
                        n_steps=32, batch_size=32)
    obs, _ = env.reset(seed=1)
    for mask in (env.unwrapped.action_masks(), np.array([True, False, True, False, True])):
        expected = np.where(mask, np.exp(prior), 0.0)
        expected /= expected.sum()
        dist = model.policy.get_distribution(model.policy.obs_to_tensor(obs)[0], action_masks=mask[None])
        probs = dist.distribution.probs.detach().numpy()[0]
        assert np.allclose(probs, expected, atol=0.02) and np.all(probs[~mask] < 1e-7)
    with pytest.raises(ValueError, match="action_prior"):
        MaskablePPO(MaskablePriorMlpPolicy, env, policy_kwargs={"action_prior": [0.0] * 4}, device="cpu")


def test_train_resolves_the_prior_policy_by_name(tmp_path):
    from stable_baselines3 import PPO

    from contactgym.policies import PriorMlpPolicy

    hp = tmp_path / "hp.yml"
    hp.write_text(SMALL["ppo"].replace("policy: MlpPolicy", "policy: PriorMlpPolicy\n  policy_kwargs: {action_prior: [2.0, 0, 0, 0, 0]}"))
    run = train.train("ppo", "contactgym/WallReach-v0", vec="dummy", runs_dir=tmp_path, name="prior", eval_freq=10**6, progress=False, hyperparams_file=hp)
    model = PPO.load(run / "model.zip", device="cpu")
    assert isinstance(model.policy, PriorMlpPolicy) and model.policy.action_prior == [2.0, 0.0, 0.0, 0.0, 0.0]


def test_normalized_training_saves_and_applies_its_statistics(tmp_path):
    """With ``normalize`` the run keeps VecNormalize's observation statistics (run
    directory and checkpoints), and ``evaluation.ModelPolicy`` feeds the model the
    observations normalised with them."""
    import gymnasium as gym

    hp = tmp_path / "hp.yml"
    hp.write_text(SMALL["ppo"] + "  normalize: {norm_obs: true, norm_reward: false}\n")
    run = train.train(
        "ppo", "contactgym/WallReach-v0", vec="dummy", runs_dir=tmp_path, name="norm", eval_freq=10**6,
        checkpoint_freq=32, progress=False, hyperparams_file=hp,
    )
    stats = run / "vecnormalize.pkl"
    assert stats.is_file() and json.loads((run / "config.json").read_text())["normalize"]["norm_obs"] is True
    checkpoint = run / "checkpoints" / "ppo_64_steps.zip"
    assert evaluation.normalization_of(checkpoint) == run / "checkpoints" / "ppo_vecnormalize_64_steps.pkl"
    assert evaluation.normalization_of(run / "model.zip") == stats
    policy = evaluation.ModelPolicy(run / "model.zip", "ppo")
    env = gym.make("contactgym/WallReach-v0")
    obs, _ = env.reset(seed=4)
    normalized = policy.normalization.normalize_obs(obs)
    # 64 steps of statistics: the normalised observation is not the raw one.
    assert normalized.shape == obs.shape and not np.allclose(normalized, obs, atol=1e-3)
    expected, _ = policy.model.predict(normalized, deterministic=True)
    assert policy(obs, env.unwrapped) == int(expected)
    # A model trained without normalization has none.
    hp.write_text(SMALL["ppo"])
    plain = train.train("ppo", "contactgym/WallReach-v0", vec="dummy", runs_dir=tmp_path, name="plain", eval_freq=10**6, progress=False, hyperparams_file=hp)
    assert evaluation.normalization_of(plain / "model.zip") is None
    assert evaluation.ModelPolicy(plain / "model.zip", "ppo").normalization is None


def test_bad_normalize_setting_is_a_clear_error(tmp_path):
    hp = tmp_path / "hp.yml"
    for bad, match in (("'yes'", "normalize must be"), ("{no_such_argument: 1}", "normalize: ")):
        hp.write_text(SMALL["ppo"] + f"  normalize: {bad}\n")
        with pytest.raises(ValueError, match=match):
            train.train("ppo", "contactgym/WallReach-v0", vec="dummy", runs_dir=tmp_path, name="bad", eval_freq=10**6, progress=False, hyperparams_file=hp)


def test_linear_schedules(tmp_path):
    """rl-zoo's ``lin_<value>`` for the learning rate and the clip range: the value
    times the remaining fraction of training; a number YAML read as a string is a
    number; anything else is a ValueError before any environment starts."""
    hp = train.schedules({"learning_rate": "lin_1e-3", "clip_range": 0.2, "gamma": 0.95})
    assert hp["clip_range"] == 0.2 and hp["gamma"] == 0.95
    assert hp["learning_rate"](1.0) == pytest.approx(1e-3) and hp["learning_rate"](0.25) == pytest.approx(2.5e-4)
    assert train.schedules({"learning_rate": "1e-3"})["learning_rate"] == 1e-3  # YAML 1.1 reads 1e-3 as a string
    for bad in ("fast", "lin_x", "lin_-1", "lin_0", "-1e-3"):
        with pytest.raises(ValueError, match="learning_rate"):
            train.schedules({"learning_rate": bad})
    hp_file = tmp_path / "hp.yml"
    hp_file.write_text(SMALL["ppo"] + "  learning_rate: lin_3e-4\n")
    run = train.train("ppo", "contactgym/WallReach-v0", vec="dummy", runs_dir=tmp_path, name="lin", eval_freq=10**6, progress=False, hyperparams_file=hp_file)
    assert json.loads((run / "config.json").read_text())["hyperparams"]["learning_rate"] == "lin_3e-4"
    hp_file.write_text(SMALL["ppo"] + "  learning_rate: fast\n")
    with pytest.raises(ValueError, match="learning_rate"):
        train.train("ppo", "contactgym/WallReach-v0", vec="dummy", runs_dir=tmp_path, name="bad", eval_freq=10**6, progress=False, hyperparams_file=hp_file)


def test_evaluation_over_training_seeds(tmp_path):
    """``--seeds``: one model per training seed (``{seed}`` in ``--model``), each
    evaluated as on its own, the baselines once, and the IQM over the seeds with its
    stratified bootstrap interval."""
    from contactgym.seeds import iqm, stratified_bootstrap_ci

    hp = tmp_path / "hp.yml"
    hp.write_text(SMALL["ppo"])
    for seed in (0, 1):
        train.train("ppo", "contactgym/WallReach-v0", seed=seed, vec="dummy", runs_dir=tmp_path, name=f"ppo_s{seed}",
                    eval_freq=10**6, progress=False, hyperparams_file=hp)
    pattern = str(tmp_path / "ppo_s{seed}" / "model.zip")
    out = tmp_path / "seeds.json"
    assert evaluation.main(["--model", pattern, "--seeds", "0", "1", "--episodes", "2", "--baselines", "never_reach",
                            "--workers", "1", "--physics", "mujoco", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    assert list(report["agents"]) == ["ppo seed 0", "ppo seed 1", "never_reach"]
    # Each seed's figures are those of its model evaluated alone, in a fresh process
    # (the serial evaluations above ran in this one, one model after the other).
    import subprocess

    code = ("import json, sys; from pathlib import Path; from contactgym import evaluation\n"
            f"r = evaluation.evaluate('contactgym/WallReach-v0', Path({str(tmp_path / 'ppo_s1' / 'model.zip')!r}), 'ppo', 2, [], 1, None, physics=['mujoco'])\n"
            "print(json.dumps(r['agents']['ppo']['by_physics']['mujoco']))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    alone = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["agents"]["ppo seed 1"]["by_physics"]["mujoco"] == alone
    # And in this process too: the worker state follows the model and the environment.
    again = evaluation.evaluate("contactgym/WallReach-v0", tmp_path / "ppo_s1" / "model.zip", "ppo", 2, [], 1, None,
                                physics=["mujoco"])
    assert again["agents"]["ppo"]["by_physics"]["mujoco"] == alone
    evaluation.evaluate("contactgym/Brace-v0", None, None, 1, ["never_reach"], 1, None, physics=["mujoco"])
    assert evaluation._W["envs"]["mujoco"].spec.id == "contactgym/Brace-v0"
    agg = report["training_seeds"]
    assert agg["seeds"] == [0, 1] and agg["algo"] == "ppo"
    rates = [report["agents"][f"ppo seed {s}"]["by_physics"]["mujoco"]["success_rate"] for s in (0, 1)]
    s = agg["by_physics"]["mujoco"]["success_rate"]
    assert s["per_seed"] == {"0": rates[0], "1": rates[1]}
    assert s["iqm"] == pytest.approx(iqm(rates)) and s["ci95"] == pytest.approx(list(stratified_bootstrap_ci({"contactgym/WallReach-v0": rates})))
    # Bad uses are clear errors.
    assert evaluation.main(["--model", str(tmp_path / "ppo_s0" / "model.zip"), "--seeds", "0", "--episodes", "1"]) == 2
    assert evaluation.main(["--model", pattern, "--seeds", "0", "7", "--episodes", "1"]) == 2
    assert evaluation.main(["--model", pattern, "--seeds", "0", "0", "--episodes", "1"]) == 2
