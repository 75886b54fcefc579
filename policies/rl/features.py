"""A PointNet feature extractor for stable-baselines3's ``MultiInputPolicy``.

``points`` (N, 3) goes through a shared per-point MLP and a max pool over the points (Qi et al.,
PointNet, 2017: invariant to the points' order); every other key of the observation (``robot``,
and in ``obs_mode="state"`` the object's vertices, flattened) through its own small MLP. The
features are the concatenation.
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


class PointNetExtractor(BaseFeaturesExtractor):
    """Features of a Dict observation with a ``points`` (N, 3) entry (see the module).

    Args:
        observation_space: the env's Dict space.
        point_sizes: widths of the shared per-point MLP (its last is the cloud's feature size).
        other_size: feature size of each other entry.
    """

    def __init__(self, observation_space: gym.spaces.Dict, point_sizes: tuple[int, ...] = (64, 128),
                 other_size: int = 64) -> None:
        keys = sorted(observation_space.spaces)
        others = [k for k in keys if k != "points"]
        dim = (point_sizes[-1] if "points" in keys else 0) + other_size * len(others)
        super().__init__(observation_space, features_dim=dim)
        self.point_net = _mlp([3, *point_sizes]) if "points" in keys else None
        self.others = nn.ModuleDict({k: _mlp([int(torch.tensor(observation_space[k].shape).prod()), other_size])
                                     for k in others})

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        parts = []
        if self.point_net is not None:
            parts.append(self.point_net(observations["points"]).max(dim=1).values)
        for k, net in self.others.items():
            parts.append(net(observations[k].flatten(start_dim=1)))
        return torch.cat(parts, dim=1)
