# PPO hyper-parameters keyed by env id (rl-baselines3-zoo style).
robodraw/DrawTrain-v0:
  n_envs: 4
  n_timesteps: 40000
  policy: MultiInputPolicy
  obs_keys: [nodes, globals]   # the node table and globals, no image: an MLP, ~10x faster
  n_steps: 64
  batch_size: 64
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.9
  gae_lambda: 0.9
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=dict(pi=[128, 64], vf=[128, 64]), log_std_init=-1.0)"
robodraw/Draw-v0:
  n_envs: 2
  n_timesteps: 5000
  policy: MultiInputPolicy
  n_steps: 32
  batch_size: 32
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.9
  gae_lambda: 0.9
  policy_kwargs: "dict(net_arch=dict(pi=[128, 64], vf=[128, 64]), log_std_init=-1.0)"
