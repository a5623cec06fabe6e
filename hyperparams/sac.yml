WIGHeight-v0: &wig_sac
  n_timesteps: 100000
  policy: MlpPolicy
  n_envs: 1
  normalize: false
  learning_rate: 0.0003
  buffer_size: 100000
  batch_size: 256
  learning_starts: 1000
  gamma: 0.98
  tau: 0.02
  train_freq: 1
  gradient_steps: 1
  policy_kwargs: "dict(net_arch=[64, 64])"
WIGFlare-v0:
  <<: *wig_sac
WIGThrustAltitude-v0:
  <<: *wig_sac
