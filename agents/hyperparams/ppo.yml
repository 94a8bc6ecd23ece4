# PPO (stable-baselines3), rl-baselines3-zoo layout: one entry per environment id.
# n_timesteps is the default budget of `agents/train.py` (override with --timesteps).
contactgym/WallReach-v0:
  n_envs: 2
  n_timesteps: 16000     # ~13 min at ~21 agent steps/s (2 envs) on the 2-core machine
  policy: MlpPolicy
  n_steps: 256           # per env: 512 transitions per update
  batch_size: 64
  n_epochs: 10
  gamma: 0.95            # the outcome of the first decision shows within ~2 s (20 steps)
  gae_lambda: 0.95
  learning_rate: 0.001
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: {net_arch: [64, 64]}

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
