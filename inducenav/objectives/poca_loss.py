"""`POCALoss`: the MA-POCA objective as a TorchRL `LossModule` (mlagents-poca.md 5).

    L = L_pi + value_coeff * L_V + baseline_coeff * L_B - entropy_coeff * H

with the PPO clipped surrogate taken per action branch, and the value and baseline regressed
to the same lambda-return, each clipped against its own old estimate. Defaults are ML-Agents'
weights 1 / 0.5 / 0.25. Inputs are group-steps `[M]` with an `"agents"` dim `[M, N]`; every
mean runs over the live agents only.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.modules import ProbabilisticActor
from torchrl.objectives import LossModule

from inducenav.models.value import POCAValueModel
from inducenav.objectives.advantage import ADVANTAGE_KEY, BASELINE_KEY, STATE_VALUE_KEY, VALUE_TARGET_KEY


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of `x` over entries where `mask` (broadcast to `x`) is true."""
    mask = mask.expand_as(x).to(x.dtype)
    return (x * mask).sum() / mask.sum().clamp_min(1.0)


def clipped_regression(target, estimate, old, clip):
    """ML-Agents' trust-region value loss: max((G - v)^2, (G - (v_old + clip(v - v_old)))^2)."""
    clipped = old + torch.clamp(estimate - old, -clip, clip)
    return torch.maximum((target - estimate) ** 2, (target - clipped) ** 2)


class POCALoss(LossModule):
    """PPO-style clipped surrogate with POCA's value and counterfactual-baseline losses."""

    @dataclass
    class _AcceptedKeys:
        action: tuple = ("agents", "action")
        sample_log_prob: tuple = ("agents", "action_log_prob")
        advantage: tuple = ADVANTAGE_KEY
        value_target: tuple = VALUE_TARGET_KEY
        state_value: str = STATE_VALUE_KEY
        baseline: tuple = BASELINE_KEY
        alive: tuple = ("agents", "alive")
        observation: tuple = ("agents", "observation")

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    in_keys = [
        ("agents", "observation"),
        ("agents", "action_mask"),
        ("agents", "action"),
        ("agents", "action_log_prob"),
        ("agents", "alive"),
        ADVANTAGE_KEY,
        VALUE_TARGET_KEY,
        BASELINE_KEY,
        STATE_VALUE_KEY,
    ]
    out_keys = [
        "loss_objective",
        "loss_value",
        "loss_baseline",
        "loss_entropy",
        "entropy",
        "clip_fraction",
        "kl_approx",
    ]

    def __init__(
        self,
        actor_network: ProbabilisticActor,
        value_model: POCAValueModel,
        *,
        clip_epsilon: float = 0.2,
        entropy_coeff: float = 5e-3,
        value_coeff: float = 0.5,
        baseline_coeff: float = 0.25,
    ) -> None:
        super().__init__()
        self.actor_network = actor_network
        self.value_model = value_model
        self.register_buffer("clip_epsilon", torch.tensor(float(clip_epsilon)))
        self.register_buffer("entropy_coeff", torch.tensor(float(entropy_coeff)))
        self.value_coeff = value_coeff
        self.baseline_coeff = baseline_coeff

    def set_schedules(self, clip_epsilon: float, entropy_coeff: float) -> None:
        """Set this step's clip range and entropy weight (the trainer's schedules)."""
        self.clip_epsilon.fill_(clip_epsilon)
        self.entropy_coeff.fill_(entropy_coeff)

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        keys = self.tensor_keys
        alive = tensordict.get(keys.alive)  # [M, N, 1]
        eps = self.clip_epsilon

        dist = self.actor_network.get_dist(tensordict)
        log_prob = dist.log_prob(tensordict.get(keys.action))  # [M, N, branches]
        old_log_prob = tensordict.get(keys.sample_log_prob)
        log_ratio = log_prob - old_log_prob
        ratio = log_ratio.exp()
        advantage = tensordict.get(keys.advantage)  # [M, N, 1]
        surrogate = torch.minimum(ratio * advantage, torch.clamp(ratio, 1 - eps, 1 + eps) * advantage)
        loss_objective = -masked_mean(surrogate, alive)
        entropy = masked_mean(dist.entropy().sum(-1, keepdim=True), alive)

        value, baseline = self.value_model(tensordict.get(keys.observation), tensordict.get(keys.action), alive[..., 0])
        target = tensordict.get(keys.value_target)  # [M, N, S]
        old_value = tensordict.get(keys.state_value).unsqueeze(-2).expand_as(target)
        value = value.unsqueeze(-2).expand_as(target)
        loss_value = masked_mean(clipped_regression(target, value, old_value, eps), alive)
        old_baseline = tensordict.get(keys.baseline)
        loss_baseline = masked_mean(clipped_regression(target, baseline, old_baseline, eps), alive)

        with torch.no_grad():
            clip_fraction = masked_mean(((ratio - 1).abs() > eps).float(), alive)
            kl_approx = masked_mean((ratio - 1) - log_ratio, alive)
        return TensorDict(
            {
                "loss_objective": loss_objective,
                "loss_value": self.value_coeff * loss_value,
                "loss_baseline": self.baseline_coeff * loss_baseline,
                "loss_entropy": -self.entropy_coeff * entropy,
                "entropy": entropy.detach(),
                "clip_fraction": clip_fraction,
                "kl_approx": kl_approx,
            },
            batch_size=[],
        )
