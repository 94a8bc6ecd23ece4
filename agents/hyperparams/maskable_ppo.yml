# MaskablePPO (sb3-contrib): PPO that samples only the actions of env.action_masks().
contactgym/WallReach-v0:
  n_envs: 2
  n_timesteps: 12000
  policy: MlpPolicy
  n_steps: 256
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.01
  policy_kwargs: {net_arch: [64, 64]}

contactgym/Swing-v0:
  n_envs: 2
  n_timesteps: 20000
  # MuJoCo, as the WallReach main job (README, "Swing-v0 and Armchair-v0").
  env_kwargs: {physics: mujoco}
  normalize: {norm_obs: true, norm_reward: false}
  policy: MlpPolicy
  n_steps: 256
  batch_size: 128
  gamma: 0.98

contactgym/Armchair-v0:
  n_envs: 2
  n_timesteps: 20000
  env_kwargs: {physics: mujoco}
  normalize: {norm_obs: true, norm_reward: false}
  policy: MlpPolicy
  n_steps: 256
  batch_size: 128
  gamma: 0.98

contactgym/Brace-v0:
  n_envs: 2
  # 150 decisions per episode: 100 000 steps are about 670 episodes.
  n_timesteps: 100000
  env_kwargs: {physics: mujoco}
  normalize: {norm_obs: true, norm_reward: false}
  policy: MlpPolicy
  n_steps: 512
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.01
  policy_kwargs: {net_arch: [64, 64]}
