"""`BehavioralCloningLoss`: imitation of recorded demonstrations, as ML-Agents' `behavioral_cloning`.

    L_BC = strength * mean over demonstration agent-steps of -sum_branches log pi(a_demo | o)

It is added to the POCA loss of every minibatch (ML-Agents runs it as its own update after the
PPO epochs; here it shares the minibatch step and the optimiser, see the README). `strength`
follows the trainer's schedule: linear to zero over `imitation.steps` env-steps, or constant.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.modules import ProbabilisticActor
from torchrl.objectives import LossModule


class BehavioralCloningLoss(LossModule):
    """Negative log-likelihood of the demonstrator's choices under the policy, per branch summed."""

    @dataclass
    class _AcceptedKeys:
        action: tuple = ("agents", "action")

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    in_keys = [("agents", "observation"), ("agents", "action_mask"), ("agents", "action")]
    out_keys = ["loss_bc", "bc_nll", "bc_accuracy"]

    def __init__(self, actor_network: ProbabilisticActor, *, strength: float = 0.5) -> None:
        super().__init__()
        self.actor_network = actor_network
        self.register_buffer("strength", torch.tensor(float(strength)))

    def set_strength(self, strength: float) -> None:
        self.strength.fill_(strength)

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        dist = self.actor_network.get_dist(tensordict)
        action = tensordict.get(self.tensor_keys.action)
        nll = -dist.log_prob(action).sum(-1).mean()
        with torch.no_grad():
            accuracy = (dist.mode == action).all(-1).float().mean()
        return TensorDict(
            {"loss_bc": self.strength * nll, "bc_nll": nll.detach(), "bc_accuracy": accuracy}, batch_size=[]
        )
