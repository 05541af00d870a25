# The canvas-independent learned corrector: the slot network seeing every canvas at 0.9 mm per
# overlap pixel (agents/learned/scale.py), fine-tuned from the 192 px model on a mixture of
# canvases and slot counts (192 px / 24 slots, 288 / 36, and the thesis's 580 / 48) on the
# fast surrogate, train split; validated on the same mixture's val split. On --resume the step
# count continues from the resumed model's (70000 for the shipped 192 px model), so
# n_timesteps is the total: 30000 more. (The 580 px variant resets in ~0.2 s, a 192 px one in
# 0.05 s: episodes are 1-3 executions long, so the resets, which plan each new drawing, set
# the pace; with the compiled order search the mixture runs at ~20 steps/s on the 2 cores.)
# A small learning rate: the first update at 1e-4 moved the policy by a KL of 0.07 (clip
# fraction 0.7).
# In rl-baselines3-zoo's format: the env id's section is what `python -m rl_zoo3.train
# --algo ppo --env ENV --gym-packages robodraw_env -conf FILE` reads (zoo keys and PPO's
# arguments: the zoo trains on one canvas through the wrapper); `robodraw train --config FILE`
# reads it too, and takes its own settings (the canvas mixture, evaluation, the
# behaviour-cloning warm start) from the `robodraw:` section, which the zoo ignores.
robodraw/DrawTrain-v0:
  policy: agents.learned.network.SlotActorCriticPolicy
  n_envs: 2
  n_timesteps: 100000
  env_wrapper:
    - agents.learned.scale.ScaleFreeObservation: {mm_per_obs_px: 0.9}
  n_steps: 256
  batch_size: 128
  n_epochs: 3
  learning_rate: 0.00003
  gamma: 0.95
  gae_lambda: 0.9
  ent_coef: 0.0
  clip_range: 0.1
  policy_kwargs: "dict(log_std_init=-2.0)"
robodraw:
  robodraw/DrawTrain-v0:
    canvas_mix:
      - {canvas_px: 192, j_max: 24, obs_size: 64}
      - {canvas_px: 288, j_max: 36, obs_size: 96}
      - {canvas_px: 580, j_max: 48, obs_size: 128}
    env_kwargs: {split: train, reward: {w_overlap: 6.0}}
    eval_env_kwargs: {split: val, reward: {w_overlap: 6.0}}
    eval_freq: 5000
    eval_episodes: 30
    checkpoint_freq: 5000
    bc_episodes: 400
    bc_epochs: 30
