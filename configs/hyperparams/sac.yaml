# SAC hyper-parameters keyed by env id, for an MLP on the node table and globals: the same
# observation and budget as ppo.yaml's and tqc.yaml's DrawTrain-v0 sections, so that the three
# algorithms are compared on equal terms (README "Train your own corrector").
# In rl-baselines3-zoo's format: `python -m rl_zoo3.train --algo sac --env ENV --gym-packages
# robodraw_env -conf FILE`; `robodraw train --algo sac --config FILE` reads it too, and takes
# its own settings (envs, evaluation) from the `robodraw:` section, which the zoo ignores.
robodraw/DrawTrain-v0:
  n_envs: 1
  n_timesteps: 20000
  policy: MultiInputPolicy
  env_wrapper:  # the node table and globals, no image
    - gymnasium.wrappers.FilterObservation: {filter_keys: [nodes, globals]}
  learning_rate: 0.0003
  buffer_size: 50000
  learning_starts: 500
  batch_size: 256
  tau: 0.02
  gamma: 0.9
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[128, 64], log_std_init=-1.0)"
robodraw:
  robodraw/DrawTrain-v0:
    env_kwargs: {split: train}
    eval_env_kwargs: {split: val}
    eval_freq: 4000
    eval_episodes: 30
