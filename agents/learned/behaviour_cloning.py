"""Behaviour cloning: the policy's mean action pre-trained on a hand-made corrector's actions."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def teacher_env(env: Any) -> Any:
    """The robodraw env whose settings the teacher takes (a canvas mixture's first)."""
    inner = getattr(env.unwrapped, "envs", None)
    return inner[0] if inner else env


def behaviour_clone(model: Any, make_env: Callable[[], Any], episodes: int, epochs: int,
                    seed: int) -> dict[str, float]:
    """Pre-train the policy's mean action on the proportional corrector's actions.

    The hand-made corrector already knows how far to elongate (the measured gap) and how the
    width answers depth; starting RL from it spends the training budget on doing better than
    it rather than on rediscovering it. ``make_env`` builds the env exactly as training sees
    it (wrappers, canvas mixture), so the teacher acts on the observation the model reads.
    """
    import numpy as np
    import torch

    from agents.proportional import ProportionalPolicy

    env = make_env()
    teacher = ProportionalPolicy.for_env(teacher_env(env))
    keys = list(model.observation_space.spaces)
    obs_buf: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    act_buf: list[np.ndarray] = []
    n_act = model.action_space.shape[0]
    for ep in range(episodes):
        teacher.reset()
        obs, _ = env.reset(seed=seed + 100_000 + ep)
        done = False
        while not done:
            a = teacher.predict(obs)
            for k in keys:
                obs_buf[k].append(obs[k])
            act_buf.append(a[:n_act])
            obs, _, term, trunc, _ = env.step(a[:n_act])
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
