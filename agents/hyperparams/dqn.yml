# DQN (stable-baselines3).
contactgym/WallReach-v0:
  n_envs: 1
  n_timesteps: 12000
  policy: MlpPolicy
  learning_rate: 0.0005
  buffer_size: 20000
  learning_starts: 500
  batch_size: 64
  gamma: 0.98
  train_freq: 4
  target_update_interval: 500
  exploration_fraction: 0.3
  exploration_final_eps: 0.05
  policy_kwargs: {net_arch: [64, 64]}

contactgym/Swing-v0:
  n_envs: 1
  n_timesteps: 20000
  policy: MlpPolicy
  learning_starts: 500
  gamma: 0.98

contactgym/Armchair-v0:
  n_envs: 1
  n_timesteps: 20000
  policy: MlpPolicy
  learning_starts: 500
  gamma: 0.98
