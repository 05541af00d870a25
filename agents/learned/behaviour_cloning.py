"""Behaviour cloning: the policy's mean action pre-trained on a hand-made corrector's actions."""

from __future__ import annotations

from typing import Any


def behaviour_clone(model: Any, env_id: str, env_kwargs: dict[str, Any], episodes: int,
                    epochs: int, seed: int, obs_keys: list[str] | None = None) -> dict[str, float]:
    """Pre-train the policy's mean action on the proportional corrector's actions.

    The hand-made corrector already knows how far to elongate (the measured gap) and how the
    width answers depth; starting RL from it spends the training budget on doing better than
    it rather than on rediscovering it.
    """
    import gymnasium as gym
    import numpy as np
    import torch

    from agents.proportional import ProportionalPolicy

    env = gym.make(env_id, **env_kwargs)
    teacher = ProportionalPolicy.for_env(env)
    obs_buf: dict[str, list[np.ndarray]] = {}
    act_buf: list[np.ndarray] = []
    for ep in range(episodes):
        teacher.reset()
        obs, _ = env.reset(seed=seed + 100_000 + ep)
        done = False
        while not done:
            a = teacher.predict(obs)
            for k, v in obs.items():
                if obs_keys is None or k in obs_keys:
                    obs_buf.setdefault(k, []).append(v)
            act_buf.append(a)
            obs, _, term, trunc, _ = env.step(a)
            done = term or trunc
    env.close()
    X = {k: torch.as_tensor(np.stack(v)) for k, v in obs_buf.items()}
    Y = torch.as_tensor(np.stack(act_buf), dtype=torch.float32)
    pol = model.policy
    opt = torch.optim.Adam(pol.parameters(), lr=1e-3)
    n = len(Y)
    gen = torch.Generator().manual_seed(seed)
    loss_v = float("nan")
    for _ in range(epochs):
        perm = torch.randperm(n, generator=gen)
        for i in range(0, n, 64):
            idx = perm[i:i + 64]
            mean = pol.get_distribution({k: v[idx] for k, v in X.items()}).distribution.mean
            loss = torch.mean((mean - Y[idx]) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            loss_v = float(loss.detach())
    return {"bc_samples": n, "bc_final_mse": loss_v}
