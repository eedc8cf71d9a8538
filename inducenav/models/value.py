"""The centralised value model: the critic's observation normaliser plus the POCA critic."""

from __future__ import annotations

import torch
from torch import nn

from inducenav.models.actor import flatten_observation
from inducenav.models.critic import POCACritic
from inducenav.models.layers import check_precision, mixed_precision
from inducenav.models.normalizer import RunningNormalizer


class POCAValueModel(nn.Module):
    """Normalises every agent's observation with the critic's own statistics, then runs the
    POCA critic: the group value V(s) and the counterfactual baselines B_i(s, a_-i)."""

    def __init__(self, critic: POCACritic, obs_dim: int, normalize: bool = True, precision: str = "float32") -> None:
        super().__init__()
        self.precision = check_precision(precision)
        self.normalizer = RunningNormalizer(obs_dim, enabled=normalize)
        self.critic = critic

    def forward(self, observation: dict, actions: torch.Tensor, alive: torch.Tensor):
        obs = self.normalizer(flatten_observation(observation["rays"], observation["goal"], observation["status"]))
        with mixed_precision(self.precision, obs.device.type):
            value, baseline = self.critic(obs, actions, alive)
        return value.float(), baseline.float()

    def value(self, observation: dict, alive: torch.Tensor) -> torch.Tensor:
        obs = self.normalizer(flatten_observation(observation["rays"], observation["goal"], observation["status"]))
        with mixed_precision(self.precision, obs.device.type):
            return self.critic.value(obs, alive).float()
