# The shipped learned corrector: PPO with the slot-equivariant network (agents/learned/network.py),
# behaviour-cloned from the proportional corrector first. Trained on the fast surrogate
# (DrawTrain-v0) with brush/paper randomisation, train split; validated on the val split.
# In rl-baselines3-zoo's format: the env id's section is what `python -m rl_zoo3.train
# --algo ppo --env ENV --gym-packages robodraw_env -conf FILE` reads (zoo keys and PPO's
# arguments); `robodraw train --config FILE` reads it too, and takes its own settings (envs,
# evaluation, the behaviour-cloning warm start) from the `robodraw:` section, which the zoo
# ignores.
robodraw/DrawTrain-v0:
  policy: agents.learned.network.SlotActorCriticPolicy
  n_envs: 2
  n_timesteps: 40000
  n_steps: 256
  batch_size: 128
  n_epochs: 5
  learning_rate: 0.0001
  gamma: 0.95
  gae_lambda: 0.9
  ent_coef: 0.0
  clip_range: 0.1
  policy_kwargs: "dict(log_std_init=-2.0)"
robodraw:
  robodraw/DrawTrain-v0:
    env_kwargs: {split: train}
    eval_env_kwargs: {split: val}
    eval_freq: 5000
    eval_episodes: 30
    checkpoint_freq: 10000
    bc_episodes: 400
    bc_epochs: 30
