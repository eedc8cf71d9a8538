"""POCALoss against a hand-computed tiny batch: per-branch clipped surrogate, clipped value
and baseline regressions, entropy, and the dead-agent mask."""

import math

import pytest
import torch
from tensordict import TensorDict
from torch import nn

from inducenav.models.actor import MultiBranchCategorical
from inducenav.objectives.poca_loss import POCALoss

NVEC = (5, 3, 2)


class UniformActor(nn.Module):
    """Every branch uniform: log-probs log(1/5), log(1/3), log(1/2)."""

    def get_dist(self, td):
        return MultiBranchCategorical(torch.zeros(*td.batch_size, 2, sum(NVEC)), NVEC)


class GivenValues(nn.Module):
    def __init__(self, value, baseline):
        super().__init__()
        self.v, self.b = value, baseline

    def forward(self, obs, actions, alive):
        return self.v, self.b


def make_batch():
    uniform = torch.log(torch.tensor([1 / 5, 1 / 3, 1 / 2]))
    ratios = torch.tensor([[1.5, 0.9, 1.0], [1.5, 0.9, 1.0]])
    old = uniform - torch.log(ratios)  # so that exp(new - old) = ratios
    old_log_prob = torch.stack([old, torch.full((2, 3), 50.0)], dim=1)  # agent 1 dead: garbage
    return TensorDict(
        {
            "agents": TensorDict(
                {
                    "observation": {
                        "rays": torch.zeros(2, 2, 15, 5),
                        "goal": torch.zeros(2, 2, 2),
                        "status": torch.zeros(2, 2, 3),
                    },
                    "action": torch.zeros(2, 2, 3, dtype=torch.long),
                    "action_log_prob": old_log_prob,
                    "advantage": torch.tensor([[[2.0], [100.0]], [[-1.0], [100.0]]]),
                    "alive": torch.tensor([[[True], [False]], [[True], [False]]]),
                    "value_target": torch.tensor([[[1.0], [7.0]], [[0.0], [7.0]]]),
                    "baseline": torch.tensor([[[1.0], [0.0]], [[0.0], [0.0]]]),  # old baselines
                },
                batch_size=(2, 2),
            ),
            "state_value": torch.tensor([[0.0], [0.0]]),  # old values
        },
        batch_size=(2,),
    )


def test_clipped_losses_match_hand_computation():
    value = torch.tensor([[0.5], [0.1]])
    baseline = torch.tensor([[[1.0], [5.0]], [[0.3], [5.0]]])
    loss = POCALoss(UniformActor(), GivenValues(value, baseline), clip_epsilon=0.2, entropy_coeff=0.01)
    out = loss(make_batch())
    # Ratios [1.5, 0.9, 1.0] per branch, eps 0.2. A = 2: min(rA, clip(r)A) = [2.4, 1.8, 2.0];
    # A = -1: [-1.5, -0.9, -1.0]. Mean over the live agent's 6 entries: 2.8 / 6.
    assert out["loss_objective"].item() == pytest.approx(-2.8 / 6)
    # Value: G=1, V=0.5, old 0 -> clipped 0.2: max(0.25, 0.64); G=0, V=0.1 -> 0.01. Mean 0.325, x0.5.
    assert out["loss_value"].item() == pytest.approx(0.5 * 0.325)
    # Baseline: exact on step 0; B=0.3, old 0 -> clipped 0.2: max(0.09, 0.04). Mean 0.045, x0.25.
    assert out["loss_baseline"].item() == pytest.approx(0.25 * 0.045)
    # Entropy of uniform branches: log 5 + log 3 + log 2 = log 30.
    assert out["entropy"].item() == pytest.approx(math.log(30))
    assert out["loss_entropy"].item() == pytest.approx(-0.01 * math.log(30))
    # Branch 0 (ratio 1.5) is clipped on both steps: 2 of 6 entries.
    assert out["clip_fraction"].item() == pytest.approx(2 / 6)


def test_schedules_change_the_clip_range():
    value = torch.tensor([[0.5], [0.1]])
    baseline = torch.tensor([[[1.0], [5.0]], [[0.3], [5.0]]])
    loss = POCALoss(UniformActor(), GivenValues(value, baseline))
    loss.set_schedules(clip_epsilon=0.6, entropy_coeff=0.0)
    out = loss(make_batch())
    # eps 0.6: nothing is clipped: A = 2 -> [3, 1.8, 2]; A = -1 -> [-1.5, -0.9, -1]: sum 3.4.
    assert out["loss_objective"].item() == pytest.approx(-3.4 / 6)
    assert out["loss_entropy"].item() == 0.0
    assert "clip_epsilon" in loss.state_dict()
