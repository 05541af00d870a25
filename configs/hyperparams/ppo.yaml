# PPO hyper-parameters keyed by env id, for an MLP on the node table and globals.
# In rl-baselines3-zoo's format: the env id's section is what `python -m rl_zoo3.train
# --algo ppo --env ENV --gym-packages robodraw_env -conf FILE` reads (zoo keys and PPO's
# arguments); `robodraw train --config FILE` reads it too, and takes its own settings (envs,
# evaluation, the behaviour-cloning warm start) from the `robodraw:` section, which the zoo
# ignores.
robodraw/DrawTrain-v0:
  n_envs: 4
  n_timesteps: 40000
  policy: MultiInputPolicy
  env_wrapper:  # the node table and globals, no image: an MLP, ~10x faster
    - gymnasium.wrappers.FilterObservation: {filter_keys: [nodes, globals]}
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
robodraw:
  robodraw/DrawTrain-v0:  # as sac.yaml's and tqc.yaml's: the same splits and validation
    env_kwargs: {split: train}
    eval_env_kwargs: {split: val}
    eval_freq: 4000
    eval_episodes: 30
