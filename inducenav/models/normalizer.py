"""Running observation normaliser, as ML-Agents' `Normalizer` (mlagents-poca.md 3.1)."""

from __future__ import annotations

import torch
from torch import nn


class RunningNormalizer(nn.Module):
    """`clamp((x - mean) / std, -clip, clip)` with running statistics held in buffers.

    The statistics change only through `update` (called on collected data, never inside a
    gradient step), so they are saved in checkpoints with the rest of the module. They start
    at n = 1, mean 0, M2 = 1 as in ML-Agents. `enabled=False` makes it the identity.
    """

    def __init__(self, size: int, clip: float = 5.0, enabled: bool = True) -> None:
        super().__init__()
        self.clip = clip
        self.enabled = enabled
        self.register_buffer("count", torch.ones((), dtype=torch.float64))
        self.register_buffer("mean", torch.zeros(size, dtype=torch.float64))
        self.register_buffer("m2", torch.ones(size, dtype=torch.float64))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not self.enabled:
            return x
        std = torch.sqrt(self.m2 / self.count).to(x.dtype)
        return torch.clamp((x - self.mean.to(x.dtype)) / std, -self.clip, self.clip)

    @torch.no_grad()
    def update(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> None:
        """Fold the rows of `x` [*, size] where `mask` [*] is true into the statistics."""
        rows = x.reshape(-1, x.shape[-1]).to(torch.float64)
        if mask is not None:
            rows = rows[mask.reshape(-1)]
        if rows.shape[0] == 0:
            return
        new_count = self.count + rows.shape[0]
        delta = rows - self.mean
        new_mean = self.mean + delta.sum(0) / new_count
        self.m2 += (delta * (rows - new_mean)).sum(0)
        self.mean.copy_(new_mean)
        self.count.copy_(new_count)
