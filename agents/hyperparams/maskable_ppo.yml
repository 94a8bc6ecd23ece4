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
  # 150 decisions per episode: 60 000 steps are about 400 episodes (45 min per seed
  # with three seeds side by side on the 2-core machine, README).
  n_timesteps: 60000
  env_kwargs: {physics: mujoco}
  normalize: {norm_obs: true, norm_reward: false}
  # The prior (initial logits, ids as in BraceEnv): mostly wait (its deterministic
  # start is never-reach), reach with both hands to the wall ahead rather than one,
  # a side wall with its near hand, seldom release, recover when leaning. With
  # uniform logits a pilot's deterministic evaluations still fell within 3 s after
  # 66 000 steps.
  policy: MaskablePriorMlpPolicy
  n_steps: 512
  batch_size: 128
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.01
  policy_kwargs:
    net_arch: [64, 64]
    #              wait  ahead L, R, both  left L, R, both  right L, R, both  release L, R  recover
    action_prior: [3.5,  -2.0, -2.0, 0.5,  -0.5, -2.0, -2.0,  -2.0, -0.5, -2.0,  -2.0, -2.0,   1.5]
