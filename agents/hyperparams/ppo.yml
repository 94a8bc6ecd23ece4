# PPO (stable-baselines3), rl-baselines3-zoo layout: one entry per environment id.
# n_timesteps is the default budget of `agents/train.py` (override with --timesteps).
contactgym/WallReach-v0:
  n_envs: 2
  n_timesteps: 36000
  # Trained on MuJoCo (the environments' default stays rapier): its step is several
  # times cheaper, which fits the main job in its budget; `make run` then evaluates
  # the agent on both engines (sim-to-sim).
  env_kwargs: {physics: mujoco}
  policy: PriorMlpPolicy # agents/policies.py: MlpPolicy starting from action_prior
  # Observations normalised by running statistics (agents/train.py): raw, the
  # entries that decide (CoM velocity ~0.1 m/s, hand-to-wall ~1 m) vary by a few
  # hundredths between episodes and the policy does not see them.
  normalize: {norm_obs: true, norm_reward: false}
  n_steps: 256           # per env: 512 transitions per update
  batch_size: 64
  n_epochs: 10
  gamma: 0.95            # the outcome of the first decision shows within ~2 s (20 steps)
  gae_lambda: 0.95
  learning_rate: 0.001
  ent_coef: 0.0
  clip_range: 0.2
  # Initial logits (agents/policies.py) of wait, reach left, right, both, release:
  # per decision wait 0.79, reach with both hands 0.18, with one 0.015 each,
  # release 0.002. From a uniform start PPO never saw an all-wait episode or a
  # held catch (three actions of five reach, one releases).
  policy_kwargs: {net_arch: [64, 64], action_prior: [3.0, -1.0, -1.0, 1.5, -3.0]}

contactgym/Swing-v0:
  n_envs: 2
  n_timesteps: 20000
  policy: MlpPolicy
  n_steps: 256
  batch_size: 128
  gamma: 0.98
  ent_coef: 0.01

contactgym/Armchair-v0:
  n_envs: 2
  n_timesteps: 20000
  policy: MlpPolicy
  n_steps: 256
  batch_size: 128
  gamma: 0.98
  ent_coef: 0.01
