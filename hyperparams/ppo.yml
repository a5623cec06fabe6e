# rl-baselines3-zoo format: python -m rl_zoo3.train --algo ppo --env WIGHeight-v0 --gym-packages wig_gym
WIGHeight-v0: &wig_ppo
  n_timesteps: 1000000  # the budget the shipped policies used (agents/pretrained)
  policy: MlpPolicy
  n_envs: 16
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=[64, 64])"
WIGFlare-v0:
  <<: *wig_ppo
WIGThrustAltitude-v0:
  <<: *wig_ppo
