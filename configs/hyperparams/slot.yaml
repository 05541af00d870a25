# The shipped learned corrector: PPO with the slot-equivariant network (agents/learned/network.py),
# behaviour-cloned from the proportional corrector first. Trained on the fast surrogate
# (DrawTrain-v0) with brush/paper randomisation, train split; validated on the val split.
robodraw/DrawTrain-v0:
  policy: SlotPolicy
  n_envs: 2
  n_timesteps: 40000
  env_kwargs: {split: train}
  eval_env_kwargs: {split: val}
  eval_freq: 5000
  eval_episodes: 30
  checkpoint_freq: 10000
  bc_episodes: 400
  bc_epochs: 30
  n_steps: 256
  batch_size: 128
  n_epochs: 5
  learning_rate: 0.0001
  gamma: 0.95
  gae_lambda: 0.9
  ent_coef: 0.0
  clip_range: 0.1
  policy_kwargs: "dict(log_std_init=-2.0)"
