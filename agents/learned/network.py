"""A policy network shaped like the observation: CNN on the overlap, one encoder for every node.

The action has one Δl per node slot, and slot order carries no meaning, so every slot is
encoded by the same small network (node features + globals) and its Δl is decoded by the
same head from that slot's code and a global code — the network is equivariant to slot
order. The global code (Δz, the value) pools the present slots (mean and max, padding masked
by the ``present`` column, HighwayEnv style) with the globals and a small CNN over the overlap
picture. Works with SB3's PPO (and A2C) through :class:`SlotActorCriticPolicy`.

Nothing in the weights depends on the slot count or the picture's size: the heads read the
slot count from their input, the CNN pools adaptively, and the action's spread is one
log-std for Δz and one shared by every Δl (not one per slot, as SB3's default). A model
trained on one canvas acts on any (:mod:`agents.learned.scale` gives it the same mm per
observation pixel).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import torch
from stable_baselines3.common.policies import MultiInputActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


def _mlp(sizes: list[int], out_act: bool = True) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(a, b))
        if out_act or i < len(sizes) - 2:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class SlotExtractor(BaseFeaturesExtractor):
    """features = [global code (glob_dim) | slot 1 code | … | slot J code (node_dim each)]."""

    def __init__(self, observation_space: gym.spaces.Dict, node_dim: int = 32,
                 glob_dim: int = 64, cnn_dim: int = 32) -> None:
        nodes = observation_space["nodes"]
        J, F = nodes.shape
        G = observation_space["globals"].shape[0]
        self.J, self.node_dim, self.glob_dim = J, node_dim, glob_dim
        super().__init__(observation_space, features_dim=glob_dim + J * node_dim)
        self.use_image = "overlap" in observation_space.spaces
        self.node_enc = _mlp([F + G, 64, node_dim])
        c_in = 0
        if self.use_image:
            ch = observation_space["overlap"].shape[0]
            self.cnn = nn.Sequential(
                nn.Conv2d(ch, 16, 5, stride=2, padding=2), nn.ReLU(),
                nn.Conv2d(16, 32, 3, stride=2, padding=1), nn.ReLU(),
                nn.Conv2d(32, 32, 3, stride=2, padding=1), nn.ReLU(),
                nn.AdaptiveAvgPool2d(2), nn.Flatten(), nn.Linear(32 * 4, cnn_dim), nn.ReLU())
            c_in = cnn_dim
        self.glob_enc = _mlp([G + 2 * node_dim + c_in, 128, glob_dim])

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        nodes, g = obs["nodes"].float(), obs["globals"].float()
        present = nodes[..., :1]  # (B, J, 1)
        x = torch.cat([nodes, g[:, None, :].expand(-1, nodes.shape[1], -1)], dim=-1)
        z = self.node_enc(x) * present  # padded slots encode to 0
        n = present.sum(dim=1).clamp(min=1.0)
        mean = z.sum(dim=1) / n
        mx = (z - 1e4 * (1.0 - present)).max(dim=1).values.clamp(min=0.0)
        parts = [g, mean, mx]
        if self.use_image:
            parts.append(self.cnn(obs["overlap"].float() / 255.0))
        gc = self.glob_enc(torch.cat(parts, dim=-1))
        return torch.cat([gc, z.flatten(1)], dim=-1)


class SlotActionHead(nn.Module):
    """Δz from the global code; Δl of every slot from (its code, the global code), shared."""

    def __init__(self, glob_dim: int, node_dim: int, J: int) -> None:
        super().__init__()
        self.glob_dim, self.node_dim, self.J = glob_dim, node_dim, J
        self.dz = nn.Linear(glob_dim, 1)
        self.dl = _mlp([node_dim + glob_dim, 64, 1], out_act=False)

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        gc = latent[:, : self.glob_dim]
        z = latent[:, self.glob_dim:].reshape(latent.shape[0], -1, self.node_dim)  # any J
        dl = self.dl(torch.cat([z, gc[:, None, :].expand(-1, z.shape[1], -1)], dim=-1))[..., 0]
        return torch.cat([self.dz(gc), dl], dim=-1)


class GlobalValueHead(nn.Module):
    def __init__(self, glob_dim: int) -> None:
        super().__init__()
        self.glob_dim = glob_dim
        self.v = _mlp([glob_dim, 64, 1], out_act=False)

    def forward(self, latent: torch.Tensor) -> torch.Tensor:
        return self.v(latent[:, : self.glob_dim])


#: the action's log-std groups: Δz, and every Δl
LOG_STD_GROUPS = 2


class SlotActorCriticPolicy(MultiInputActorCriticPolicy):
    """SB3 actor-critic whose heads keep the slot structure of :class:`SlotExtractor`, with
    one log-std for Δz and one shared by all Δl."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", SlotExtractor)
        kwargs.setdefault("net_arch", dict(pi=[], vf=[]))
        kwargs.setdefault("share_features_extractor", True)
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        fe: SlotExtractor = self.features_extractor  # type: ignore[assignment]
        self.action_net = SlotActionHead(fe.glob_dim, fe.node_dim, fe.J)
        self.value_net = GlobalValueHead(fe.glob_dim)
        self.log_std = nn.Parameter(torch.full((LOG_STD_GROUPS,), float(self.log_std_init)))
        self.optimizer = self.optimizer_class(self.parameters(), lr=lr_schedule(1),
                                              **self.optimizer_kwargs)
        self.log_std_converted = False

    def _get_action_dist_from_latent(self, latent_pi: torch.Tensor) -> Any:
        mean = self.action_net(latent_pi)
        std = torch.cat([self.log_std[:1], self.log_std[1:2].expand(mean.shape[-1] - 1)])
        return self.action_dist.proba_distribution(mean, std)

    def load_state_dict(self, state_dict: Mapping[str, Any], strict: bool = True,
                        assign: bool = False) -> Any:
        """Also loads a model saved with SB3's per-slot log-std (before it was shared): Δz's
        is kept and the Δl ones are averaged. Its optimizer state no longer fits: a resumed
        training starts a fresh optimizer (``log_std_converted``)."""
        ls = state_dict.get("log_std")
        if ls is not None and ls.numel() > LOG_STD_GROUPS:
            state_dict = dict(state_dict)
            state_dict["log_std"] = torch.stack([ls[0], ls[1:].mean()])
            out = super().load_state_dict(state_dict, strict=strict, assign=assign)
            self.log_std_converted = True
            return out
        return super().load_state_dict(state_dict, strict=strict, assign=assign)
