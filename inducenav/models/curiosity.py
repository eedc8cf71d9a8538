"""Intrinsic Curiosity Module, as ML-Agents' curiosity reward provider implements it.

Reference: ``ml-agents/mlagents/trainers/torch_entities/components/reward_providers/curiosity_reward_provider.py``
(see ``shared/reference/mlagents-poca.md`` sections 3.1 and 7). Discrete (multi-branch) actions only.

* State encoder φ: the actor-body encoder on the agent's own vector obs, i.e. ``num_layers`` x [Linear, Swish] to
  ``hidden_units`` (no normalisation, no memory), with separate weights. ``conditioning="hyper"`` makes its last
  layer goal-generated, as ML-Agents' ``NetworkBody`` does with goal-signal observations (the actor's low-rank
  ``HyperNetwork``, conditioned on the observation's goal slice); ``"none"`` (the default) keeps plain layers.
* Forward model: ``LinearEncoder(φ + Σ branches → model_units, 1)`` then ``Linear(model_units → φ)``, fed with
  ``[φ(s), onehot(a_1), ..., onehot(a_k)]``.
* Inverse model: ``LinearEncoder(2φ → model_units, 1)`` then ``Linear(model_units → Σ branches)`` with a softmax
  per branch.
* Losses (masked means): forward ½‖φ(s′) − f̂‖² with **no** stop-gradient on φ(s′); inverse
  Σ_branches −Σ onehot·log(p̂ + 1e-10); total ``loss_multiplier · (β · L_fwd + (1 − β) · L_inv)``.
* Reward: ``strength · min(½‖φ(s′) − f̂‖², 1 / strength)`` (so ≤ 1), zero until the first ICM update.

Initialisation follows ML-Agents: the ``LinearEncoder`` layers use Kaiming-He normal with ``nonlinearity="linear"``
(std 1/sqrt(fan_in)), the two output heads use ``linear_layer``'s default Xavier-Glorot uniform, all biases zero.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from inducenav.models.actor import HyperNetwork
from inducenav.models.layers import check_precision, linear_encoder, mixed_precision, xavier_linear

__all__ = ["CONDITIONINGS", "ICM"]

EPSILON = 1e-10
CONDITIONINGS = ("none", "hyper")


class GoalConditionedEncoder(nn.Module):
    """`num_layers - 1` plain [Linear, Swish] layers, then a goal-generated one (ML-Agents' `ConditionalEncoder`)."""

    def __init__(
        self, obs_dim: int, goal_slice: slice, num_layers: int, hidden_units: int, hyper_units: int, hyper_rank: int
    ) -> None:
        super().__init__()
        self.goal_slice = goal_slice
        self.body = linear_encoder(obs_dim, num_layers - 1, hidden_units) if num_layers > 1 else nn.Identity()
        width = hidden_units if num_layers > 1 else obs_dim
        goal_dim = goal_slice.stop - goal_slice.start
        self.hyper = HyperNetwork(width, hidden_units, goal_dim, hyper_units, hyper_rank)

    def forward(self, obs: Tensor) -> Tensor:
        return nn.functional.silu(self.hyper(self.body(obs), obs[..., self.goal_slice]))


class ICM(nn.Module):
    """Intrinsic Curiosity Module (Pathak et al. 2017) as ML-Agents' curiosity reward provider.

    All methods broadcast over arbitrary leading dims ``[*]`` (e.g. ``[B, T, N]``): ``obs``/``next_obs`` are
    ``[*, obs_dim]`` float, ``actions`` ``[*, n_branches]`` int64, ``mask`` ``[*]`` bool (True = live sample).
    Masked-out samples may hold garbage (NaN obs, invalid actions); they are zeroed before the networks and
    contribute nothing to losses or rewards.
    """

    def __init__(
        self,
        obs_dim: int,
        action_nvec: Sequence[int],
        hidden_units: int = 128,
        num_layers: int = 2,
        model_units: int = 256,
        forward_weight: float = 0.2,
        loss_multiplier: float = 10.0,
        precision: str = "float32",
        conditioning: str = "none",
        goal_slice: slice | None = None,
        hyper_units: int = 32,
        hyper_rank: int = 4,
    ) -> None:
        super().__init__()
        if conditioning not in CONDITIONINGS:
            raise ValueError(f"curiosity.conditioning={conditioning!r} is not allowed: one of {CONDITIONINGS}")
        if conditioning == "hyper" and goal_slice is None:
            raise ValueError("conditioning='hyper' needs the goal's slice of the observation (goal_slice)")
        self.precision = check_precision(precision)
        nvec = tuple(int(n) for n in action_nvec)
        if not nvec or min(nvec) < 1:
            raise ValueError(f"action_nvec must be a non-empty sequence of positive ints, got {action_nvec!r}")
        if not 0.0 <= forward_weight <= 1.0:
            raise ValueError(f"forward_weight must lie in [0, 1], got {forward_weight}")
        self.obs_dim = int(obs_dim)
        self.action_nvec = nvec
        self.n_branches = len(nvec)
        self.action_flat_dim = sum(nvec)
        self.hidden_units = int(hidden_units)
        self.forward_weight = float(forward_weight)
        self.loss_multiplier = float(loss_multiplier)

        if conditioning == "hyper":
            self.state_encoder = GoalConditionedEncoder(
                self.obs_dim, goal_slice, num_layers, self.hidden_units, hyper_units, hyper_rank
            )
        else:
            self.state_encoder = linear_encoder(self.obs_dim, num_layers, self.hidden_units)
        self.forward_model = nn.Sequential(
            linear_encoder(self.hidden_units + self.action_flat_dim, 1, model_units),
            xavier_linear(model_units, self.hidden_units),
        )
        self.inverse_model = nn.Sequential(
            linear_encoder(2 * self.hidden_units, 1, model_units),
            xavier_linear(model_units, self.action_flat_dim),
        )
        # Number of optimiser steps taken on `loss`; rewards are zero while it is 0 (ML-Agents' _has_updated_once).
        self.register_buffer("updates", torch.zeros((), dtype=torch.int64))

    # ------------------------------------------------------------------ building blocks

    def encode(self, obs: Tensor) -> Tensor:
        """φ(s): ``[*, obs_dim]`` → ``[*, hidden_units]`` (float32 whatever the matmul precision)."""
        with mixed_precision(self.precision, obs.device.type):
            return self.state_encoder(obs).float()

    def flatten_actions(self, actions: Tensor, dtype: torch.dtype | None = None) -> Tensor:
        """``[*, n_branches]`` int → concatenated per-branch one-hots ``[*, Σ branches]`` (float)."""
        onehots = [nn.functional.one_hot(actions[..., i].long(), n) for i, n in enumerate(self.action_nvec)]
        return torch.cat(onehots, dim=-1).to(dtype or torch.get_default_dtype())

    def predict_next(self, phi: Tensor, actions: Tensor) -> Tensor:
        """Forward model f̂(φ(s), a): ``[*, hidden_units]``."""
        flat = self.flatten_actions(actions, phi.dtype)
        with mixed_precision(self.precision, phi.device.type):
            return self.forward_model(torch.cat([phi, flat], dim=-1)).float()

    def predict_action_probs(self, phi: Tensor, next_phi: Tensor) -> list[Tensor]:
        """Inverse model: one ``[*, n_i]`` softmax per action branch."""
        with mixed_precision(self.precision, phi.device.type):
            logits = self.inverse_model(torch.cat([phi, next_phi], dim=-1)).float()
        return [torch.softmax(b, dim=-1) for b in logits.split(self.action_nvec, dim=-1)]

    def _clean(self, obs: Tensor, next_obs: Tensor, actions: Tensor, mask: Tensor | None):
        """Zero masked-out samples (which may be NaN / invalid) before they reach the networks."""
        if mask is None:
            return obs, next_obs, actions, None
        mask = mask.bool()
        m = mask.unsqueeze(-1)
        obs = torch.where(m, obs, torch.zeros((), dtype=obs.dtype, device=obs.device))
        next_obs = torch.where(m, next_obs, torch.zeros((), dtype=next_obs.dtype, device=next_obs.device))
        actions = torch.where(m, actions, torch.zeros((), dtype=actions.dtype, device=actions.device))
        return obs, next_obs, actions, mask

    @staticmethod
    def _masked_mean(x: Tensor, mask: Tensor | None) -> Tensor:
        if mask is None:
            return x.mean()
        x = torch.where(mask, x, torch.zeros((), dtype=x.dtype, device=x.device))
        return x.sum() / mask.sum().clamp(min=1).to(x.dtype)

    # ------------------------------------------------------------------ training / reward

    def loss(self, obs: Tensor, next_obs: Tensor, actions: Tensor, mask: Tensor | None = None) -> dict[str, Tensor]:
        """Returns ``{"loss", "forward_loss", "inverse_loss"}`` (scalars, masked means over ``mask``).

        ``loss = loss_multiplier * (forward_weight * forward_loss + (1 - forward_weight) * inverse_loss)``.
        With no live sample every term is 0 (ML-Agents would give NaN).
        """
        obs, next_obs, actions, mask = self._clean(obs, next_obs, actions, mask)
        phi = self.encode(obs)
        next_phi = self.encode(next_obs)

        # Forward: no stop-gradient on φ(s′), exactly as ML-Agents.
        sq = 0.5 * (next_phi - self.predict_next(phi, actions)).pow(2).sum(dim=-1)
        forward_loss = self._masked_mean(sq, mask)

        probs = torch.cat(self.predict_action_probs(phi, next_phi), dim=-1)
        true = self.flatten_actions(actions, probs.dtype)
        cross_entropy = (-torch.log(probs + EPSILON) * true).sum(dim=-1)  # summed over branches
        inverse_loss = self._masked_mean(cross_entropy, mask)

        total = self.loss_multiplier * (self.forward_weight * forward_loss + (1.0 - self.forward_weight) * inverse_loss)
        return {"loss": total, "forward_loss": forward_loss, "inverse_loss": inverse_loss}

    @torch.no_grad()
    def intrinsic_reward(
        self, obs: Tensor, next_obs: Tensor, actions: Tensor, strength: float, mask: Tensor | None = None
    ) -> Tensor:
        """``[*]`` per-sample ``strength * min(0.5 * ||φ(s′) − f̂(φ(s), a)||², 1 / strength)`` (so ≤ 1).

        All zeros until ``mark_updated`` has been called once; masked-out samples get 0.
        """
        if strength <= 0:
            raise ValueError(f"strength must be > 0, got {strength}")
        obs, next_obs, actions, mask = self._clean(obs, next_obs, actions, mask)
        dtype = obs.dtype if obs.is_floating_point() else torch.get_default_dtype()
        if int(self.updates) == 0:
            return torch.zeros(obs.shape[:-1], dtype=dtype, device=obs.device)
        phi = self.encode(obs)
        next_phi = self.encode(next_obs)
        r = 0.5 * (next_phi - self.predict_next(phi, actions)).pow(2).sum(dim=-1)
        r = torch.clamp(r, max=1.0 / strength) * strength
        if mask is not None:
            r = torch.where(mask, r, torch.zeros((), dtype=r.dtype, device=r.device))
        return r

    def mark_updated(self) -> None:
        """Record one optimiser step on ``loss`` (enables the reward after the first)."""
        with torch.no_grad():
            self.updates += 1

    def extra_repr(self) -> str:
        return (
            f"obs_dim={self.obs_dim}, action_nvec={self.action_nvec}, hidden_units={self.hidden_units}, "
            f"forward_weight={self.forward_weight}, loss_multiplier={self.loss_multiplier}"
        )
