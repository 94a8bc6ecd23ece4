"""PPO from RLlib (Ray's new API stack) on the contactgym environments, on one
machine or a Ray cluster (``agents/train_rllib.py``), and the trained policy as
an evaluation agent (:class:`RLlibPolicy`, ``evaluate.py --algo rllib_ppo``).

    python agents/train_rllib.py [--env contactgym/WallReach-v0] [--timesteps 36000]
        [--seed 0] [--num-env-runners 2] [--address HOST:PORT] [--physics mujoco] [--out runs/rllib]

Action masks are honoured: each environment is wrapped by
:class:`MaskedObservations`, whose observation is ``{"observations": obs,
"action_mask": env.action_masks()}``, and the policy is RLlib's
``ActionMaskingTorchRLModule`` (a PPO module that sets the logits of the masked
actions to the float minimum before sampling, in exploration, inference and
training alike). :class:`PriorMaskingModule` adds an action prior (the initial
bias of the action head), as the SB3 agent's ``PriorMlpPolicy`` does. With
``normalize_obs`` the observation (not the mask) goes through RLlib's running
mean/std filter, as SB3's ``VecNormalize`` does for the SB3 agent.

Hyperparameters: :data:`DEFAULTS`, overridden per environment by
``agents/hyperparams/rllib_ppo.yml`` (``agents/train_rllib.py``).

The run directory holds ``config.json`` (``"algo": "rllib_ppo"`` and the
hyperparameters), ``checkpoint_<steps>/`` every ``--checkpoint-every`` sampled
steps and ``checkpoint/`` at the end (``Algorithm.save_to_path``); the policy of
a checkpoint is its ``learner_group/learner/rl_module/default_policy``
component and the observation filter's statistics its
``env_runner/env_to_module_connector`` component, which :class:`RLlibPolicy`
loads without Ray's runtime.

Ray's ``rllib`` extra (``ray[rllib]==2.61.0``) pins ``gymnasium==1.2.2``: the
``.venv`` uses that version, which stable-baselines3 accepts.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

#: Prefix of the names the masked environments are registered under with Ray Tune.
MASKED_PREFIX = "contactgym-masked:"
#: The algorithm's name in run configs and ``evaluate.py --algo``.
ALGO = "rllib_ppo"
#: The checkpoint component holding the policy (the RLModule of the default module id).
POLICY_COMPONENT = Path("learner_group") / "learner" / "rl_module" / "default_policy"
#: The checkpoint file holding the statistics of the observation filter (``normalize_obs``).
FILTER_STATE = Path("env_runner") / "env_to_module_connector" / "ObservationsFilter" / "state.pkl"

#: Hyperparameters of a run that its configuration does not give
#: (``agents/hyperparams/rllib_ppo.yml`` gives them per environment). RLlib's names;
#: ``train_batch_size`` is per learner (there is one), ``hiddens`` the sizes of the
#: policy's and value function's hidden layers, ``action_prior`` the initial logits
#: of the action head (``None``: zero), ``normalize_obs`` a running mean/std filter of
#: the environment's observation (the mask is left as is); ``use_kl_loss``,
#: ``grad_clip`` and ``vf_loss_coeff`` as RLlib's (its defaults).
DEFAULTS = dict(
    timesteps=20000, physics="rapier", lr=3e-4, gamma=0.98, lambda_=0.95, train_batch_size=512, minibatch_size=128,
    num_epochs=10, clip_param=0.2, entropy_coeff=0.01, hiddens=[64, 64], action_prior=None, normalize_obs=False,
    use_kl_loss=True, grad_clip=None, vf_loss_coeff=1.0, action_head_gain=None,
)


def hyperparams(overrides: dict | None = None) -> dict:
    """:data:`DEFAULTS` updated by ``overrides``; ``ValueError`` naming an unknown key."""
    overrides = dict(overrides or {})
    unknown = sorted(set(overrides) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"unknown RLlib hyperparameters {unknown}; expected some of {sorted(DEFAULTS)}")
    return {**DEFAULTS, **overrides}


class MaskedObservations(gym.ObservationWrapper):
    """The environment's observation with its action mask, as RLlib's action-masking
    module reads it: ``{"observations": obs, "action_mask": 0/1 per action}``. The
    mask's space is ``MultiDiscrete([2] * n)``, so that RLlib's ``MeanStdFilter``,
    which filters the Boxes of a Dict observation, leaves it as it is."""

    def __init__(self, env: gym.Env):
        super().__init__(env)
        if not isinstance(env.action_space, gym.spaces.Discrete):
            raise ValueError(f"action masks need a Discrete action space, not {env.action_space}")
        n = int(env.action_space.n)
        self.observation_space = gym.spaces.Dict(
            {"observations": env.observation_space, "action_mask": gym.spaces.MultiDiscrete(np.full(n, 2))}
        )

    def observation(self, obs):
        return {"observations": obs, "action_mask": np.asarray(self.env.unwrapped.action_masks(), dtype=np.int64)}


def masked_env_name(env_id: str) -> str:
    """Registers the masked ``env_id`` with Ray Tune (once per process) and returns its name."""
    from ray.tune.registry import register_env

    import contactgym  # noqa: F401  (registers the environments in the env runners too)

    name = MASKED_PREFIX + env_id
    register_env(name, lambda config: MaskedObservations(gym.make(env_id, **dict(config))))
    return name


def _module_class():
    """:class:`contactgym.rllib_module.PriorMaskingModule` (imported on first use:
    RLlib and torch are slow imports)."""
    from contactgym.rllib_module import PriorMaskingModule

    return PriorMaskingModule


def _observation_filter(env=None, spaces=None, device=None):
    """The env-to-module connector of ``normalize_obs``:
    :class:`contactgym.rllib_module.ObservationsFilter`, a running mean/std filter of
    the observation (not the mask), synchronised across the env runners after each
    iteration and saved with the checkpoints."""
    from contactgym.rllib_module import ObservationsFilter

    return ObservationsFilter()


def ppo_config(env_id: str, hp: dict, num_env_runners: int, seed: int):
    """The RLlib ``PPOConfig`` of a run (new API stack, one local learner)."""
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    env_config = {"physics": hp["physics"]} if hp.get("physics") else {}
    # sample_timeout_s=None: PPO waits for every env runner's fragment. RLlib's default
    # (60 s) discards a fragment that takes longer, and a fragment of hard-tick
    # episodes on a loaded machine does: seed 2 of WallReach on rapier sampled nothing
    # for 12 minutes, each fragment thrown away when it arrived.
    runners = dict(num_env_runners=num_env_runners, num_envs_per_env_runner=1, num_cpus_per_env_runner=1,
                   sample_timeout_s=None)
    if hp["normalize_obs"]:
        runners["env_to_module_connector"] = _observation_filter
    return (
        PPOConfig()
        .environment(env=masked_env_name(env_id), env_config=env_config)
        .env_runners(**runners)
        .learners(num_learners=0)
        .training(
            lr=hp["lr"], gamma=hp["gamma"], lambda_=hp["lambda_"], train_batch_size_per_learner=hp["train_batch_size"],
            minibatch_size=hp["minibatch_size"], num_epochs=hp["num_epochs"], clip_param=hp["clip_param"],
            entropy_coeff=hp["entropy_coeff"], use_kl_loss=hp["use_kl_loss"], grad_clip=hp["grad_clip"],
            vf_loss_coeff=hp["vf_loss_coeff"],
        )
        .rl_module(
            rl_module_spec=RLModuleSpec(
                module_class=_module_class(),
                model_config={"fcnet_hiddens": list(hp["hiddens"]), "head_fcnet_hiddens": [], "action_prior": hp["action_prior"],
                              "action_head_gain": hp["action_head_gain"]},
            )
        )
        .debugging(seed=seed)
    )


def _sampled(result: dict) -> int:
    """Environment steps sampled so far, from a training result."""
    return int(result.get("env_runners", {}).get("num_env_steps_sampled_lifetime", 0) or result.get("num_env_steps_sampled_lifetime", 0))


def train(env_id: str, timesteps: int, seed: int, num_env_runners: int, address: str | None, out: Path,
          checkpoint_every: int = 0, overrides: dict | None = None, progress: bool = True) -> dict:
    """Trains PPO until ``timesteps`` environment steps are sampled (whole
    iterations: the last one may go past), checkpointing into ``out``; returns
    the run summary (also ``out/summary.json``). The hyperparameters are
    :data:`DEFAULTS` with ``overrides``."""
    import ray
    from tqdm import tqdm

    hp = hyperparams(overrides)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps({"algo": ALGO, "env": env_id, "seed": seed, "timesteps": timesteps,
                                                 "num_env_runners": num_env_runners, "hyperparams": hp}, indent=2))
    started = not ray.is_initialized()
    if started:
        ray.init(address=address, log_to_driver=False, include_dashboard=False) if address else ray.init(log_to_driver=False, include_dashboard=False)
    algo = ppo_config(env_id, hp, num_env_runners, seed).build_algo()
    history, steps, next_checkpoint = [], 0, checkpoint_every
    t0 = time.monotonic()
    try:
        with tqdm(total=timesteps, unit="step", desc=f"rllib ppo {env_id}", disable=not progress) as bar:
            while steps < timesteps:
                result = algo.train()
                new = _sampled(result)
                bar.update(min(new, timesteps) - min(steps, timesteps))
                steps = new
                ret = result.get("env_runners", {}).get("episode_return_mean")
                history.append({"steps": steps, "episode_return_mean": None if ret is None or not np.isfinite(ret) else float(ret)})
                if checkpoint_every and steps >= next_checkpoint:
                    algo.save_to_path(str((out / f"checkpoint_{steps}").resolve()))
                    next_checkpoint = steps + checkpoint_every
        algo.save_to_path(str((out / "checkpoint").resolve()))
    finally:
        algo.stop()
        if started:
            ray.shutdown()
    summary = {"algo": ALGO, "env": env_id, "steps": steps, "iterations": len(history), "wall_s": time.monotonic() - t0,
               "history": history, "checkpoint": str(out / "checkpoint")}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


def policy_dir(path: Path) -> Path:
    """The RLModule directory of a checkpoint (or of a run directory's final checkpoint)."""
    path = Path(path)
    for candidate in (path / POLICY_COMPONENT, path / "checkpoint" / POLICY_COMPONENT, path):
        if (candidate / "module_state.pkl").exists() or (candidate / "module_state").exists() or (candidate / "class_and_ctor_args.pkl").is_file():
            return candidate
    raise FileNotFoundError(f"{path}: no RLlib policy (expected a checkpoint with {POLICY_COMPONENT}/)")


def observation_filter(path: Path):
    """The observation filter a checkpoint (or a run directory's final checkpoint)
    was trained with, as ``obs -> filtered obs`` with its statistics frozen, or
    ``None`` if it was trained without ``normalize_obs``."""
    import pickle

    from ray.rllib.utils.filter import MeanStdFilter, RunningStat

    path = Path(path)
    for candidate in (path / FILTER_STATE, path / "checkpoint" / FILTER_STATE):
        if candidate.is_file():
            with open(candidate, "rb") as f:
                state = pickle.load(f)[None]
            f = MeanStdFilter(tuple(state["shape"]), demean=state["de_mean_to_zero"], destd=state["de_std_to_one"],
                              clip=state["clip_by_value"])
            f.running_stats = RunningStat.from_state(state["running_stats"][0])
            return lambda obs: np.asarray(f(np.asarray(obs, np.float64), update=False), dtype=np.float32)
    return None


class RLlibPolicy:
    """A trained RLlib PPO policy as an evaluation agent ``(obs, env) -> action``:
    the greedy action (largest logit) among those the environment's mask allows,
    on the observation filtered as in training (:func:`observation_filter`)."""

    name = ALGO

    def __init__(self, path: Path):
        import torch
        from ray.rllib.core.rl_module.rl_module import RLModule

        _module_class()
        self.module = RLModule.from_checkpoint(str(policy_dir(path).resolve()))
        self.filter = observation_filter(path)
        self.torch = torch

    def reset(self) -> None:
        pass

    def __call__(self, obs, env) -> int:
        torch = self.torch
        mask = np.asarray(env.action_masks(), dtype=np.float32)
        obs = self.filter(obs) if self.filter is not None else np.asarray(obs, np.float32)
        batch = {"obs": {"observations": torch.as_tensor(obs[None]), "action_mask": torch.as_tensor(mask[None])}}
        with torch.no_grad():
            logits = self.module.forward_inference(batch)["action_dist_inputs"][0].numpy()
        logits = np.where(mask > 0, logits, -np.inf)
        return int(np.argmax(logits))


def main(argv=None, entries: dict | None = None) -> int:
    """The command line of ``agents/train_rllib.py``; ``entries`` maps environment
    ids to their hyperparameters (``agents/hyperparams/rllib_ppo.yml``), which
    override :data:`DEFAULTS`."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="contactgym/WallReach-v0")
    p.add_argument("--timesteps", type=int, default=None, help="environment steps to sample (default: the environment's budget)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--num-env-runners", type=int, default=2, help="Ray actors sampling episodes, one CPU each")
    p.add_argument("--address", default=None, help="a Ray cluster (HOST:PORT or auto); default: a new local instance")
    p.add_argument("--physics", default=None, help="rapier or mujoco (default: the environment's hyperparameters)")
    p.add_argument("--checkpoint-every", type=int, default=0, help="also checkpoint every N sampled steps (0: only at the end)")
    p.add_argument("--out", type=Path, default=None, help="run directory (default: runs/rllib_ppo_<env>_<time>)")
    args = p.parse_args(argv)
    try:
        import ray  # noqa: F401
        import ray.rllib  # noqa: F401
    except ImportError as e:
        print(f"error: RLlib is not installed ({e}); pip install 'ray[default,rllib]==2.61.0'", file=sys.stderr)
        return 2
    if args.env not in gym.registry:
        import contactgym  # noqa: F401
    if args.env not in gym.registry:
        print(f"error: unknown environment {args.env!r}", file=sys.stderr)
        return 2
    overrides = dict((entries or {}).get(args.env, {}))
    if args.physics:
        overrides["physics"] = args.physics
    try:
        hp = hyperparams(overrides)
    except ValueError as e:
        print(f"error: {args.env}: {e}", file=sys.stderr)
        return 2
    timesteps = args.timesteps if args.timesteps is not None else hp["timesteps"]
    if timesteps <= 0 or args.num_env_runners < 0:
        print("error: --timesteps must be > 0 and --num-env-runners >= 0", file=sys.stderr)
        return 2
    out = args.out or Path("runs") / f"{ALGO}_{args.env.split('/')[-1]}_{time.strftime('%Y%m%d-%H%M%S')}"
    summary = train(args.env, timesteps, args.seed, args.num_env_runners, args.address, out, args.checkpoint_every, overrides)
    print(f"{summary['steps']} steps in {summary['iterations']} iterations, {summary['wall_s']:.0f} s; checkpoint {summary['checkpoint']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
