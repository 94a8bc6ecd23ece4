# PPO from RLlib (agents/train_rllib.py): one entry per environment id, RLlib's names;
# what an entry leaves out is contactgym.rllib.DEFAULTS. `timesteps` is the default
# budget (override with --timesteps); train_batch_size is per update, over all env
# runners.
contactgym/WallReach-v0:
  # The SB3 agent's settings (ppo.yml): trained on MuJoCo, observations normalised
  # by running statistics, the same network and initial action prior.
  timesteps: 36000
  physics: mujoco
  normalize_obs: true
  lr: 0.001
  gamma: 0.95
  lambda_: 0.95
  train_batch_size: 512
  minibatch_size: 64
  num_epochs: 10
  clip_param: 0.2
  entropy_coeff: 0.0
  hiddens: [64, 64]
  action_prior: [3.0, -1.0, -1.0, 1.5, -3.0]
