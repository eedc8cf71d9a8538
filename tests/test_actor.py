"""Actor: HyperNetwork goal conditioning, masks, per-branch log-probs; the normaliser."""

import numpy as np
import pytest
import torch

from inducenav.envs import InduceNavEnv
from inducenav.models.actor import ActorNetwork, HyperNetwork, MultiBranchCategorical, make_actor
from inducenav.models.normalizer import RunningNormalizer

GOAL = slice(75, 77)


def obs(batch=4, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.rand(batch, 15, 5, generator=g), torch.rand(batch, 2, generator=g), torch.rand(batch, 3, generator=g)


def test_hypernetwork_output_changes_with_the_goal_only_through_generated_weights():
    torch.manual_seed(0)
    hyper = HyperNetwork(16, 8, 2, hyper_units=8, rank=2)
    x = torch.randn(3, 16)
    y1 = hyper(x, torch.tensor([[0.1, 0.5]]).expand(3, 2))
    y2 = hyper(x, torch.tensor([[0.9, -0.5]]).expand(3, 2))
    assert not torch.allclose(y1, y2)
    # Linear in x for a fixed goal: y(a x) - b = a (y(x) - b), the generated layer has no x-dependence.
    g = torch.tensor([[0.3, 0.2]]).expand(3, 2)
    bias = hyper(torch.zeros(3, 16), g)
    torch.testing.assert_close(hyper(2 * x, g) - bias, 2 * (hyper(x, g) - bias), rtol=1e-5, atol=1e-5)


def test_voice_prior_sets_a_fresh_policys_chance_of_calling_and_nothing_else():
    rays, goal, status = obs(2048)
    mask = torch.ones(2048, 10, dtype=torch.bool)
    probs = {}
    for prior in (0.5, 0.02):
        torch.manual_seed(0)
        net = ActorNetwork(80, GOAL, (5, 3, 2), hidden_units=32, num_layers=3, voice_prior=prior)
        with torch.no_grad():
            probs[prior] = MultiBranchCategorical(net(rays, goal, status, mask), (5, 3, 2)).branches
    assert abs(probs[0.5][2].probs[:, 1].mean().item() - 0.5) < 0.02
    assert abs(probs[0.02][2].probs[:, 1].mean().item() - 0.02) < 0.005
    for branch in (0, 1):  # the same weights (same seed): motion is untouched
        torch.testing.assert_close(probs[0.5][branch].probs, probs[0.02][branch].probs)
    with pytest.raises(ValueError, match="voice_prior=0"):
        ActorNetwork(80, GOAL, (5, 3, 2), voice_prior=0.0)


def test_actor_goal_conditioning_changes_the_policy():
    torch.manual_seed(0)
    net = ActorNetwork(80, GOAL, (5, 3, 2), hidden_units=32, num_layers=3)
    rays, goal, status = obs()
    mask = torch.ones(4, 10, dtype=torch.bool)
    a = net(rays, goal, status, mask)
    # Same rays and status, another goal: logits differ, and also when the goal only reaches
    # the network through the HyperNetwork (plain layers see it too, so compare the hyper part).
    b = net(rays, 1 - goal, status, mask)
    assert not torch.allclose(a, b)
    h = net.body(net.normalizer(torch.cat([rays.flatten(-2), goal, status], -1)))
    assert not torch.allclose(net.hyper(h, goal), net.hyper(h, 1 - goal))


def test_action_mask_blocks_choices_and_log_probs_are_per_branch():
    torch.manual_seed(0)
    net = ActorNetwork(80, GOAL, (5, 3, 2), hidden_units=16, num_layers=2)
    rays, goal, status = obs(256)
    mask = torch.ones(256, 10, dtype=torch.bool)
    mask[:, 9] = False  # no voice reminder
    dist = MultiBranchCategorical(net(rays, goal, status, mask), (5, 3, 2))
    sample = dist.sample()
    assert sample.shape == (256, 3) and (sample[:, 2] == 0).all()
    lp = dist.log_prob(sample)
    assert lp.shape == (256, 3) and (lp[:, 2] > -1e-4).all()  # voice branch is certain
    assert dist.entropy().shape == (256, 3)


def test_policy_in_an_env_rollout():
    env = InduceNavEnv("s3", num_envs=2, seed=0, inducement={"enabled": False})
    net = ActorNetwork(80, GOAL, (5, 3, 2), hidden_units=16, num_layers=2)
    policy = make_actor(net)
    with torch.no_grad():  # as a collector runs it
        td = env.rollout(20, policy, break_when_any_done=False)
    assert td["agents", "action_log_prob"].shape == (2, 20, 3, 3)
    assert (td["agents", "action"][..., 2] == 0).all()


def test_normalizer_matches_numpy_statistics_and_clips():
    torch.manual_seed(0)
    norm = RunningNormalizer(3)
    data = torch.randn(500, 3) * torch.tensor([1.0, 5.0, 0.1]) + torch.tensor([2.0, -3.0, 0.0])
    mask = torch.rand(500) > 0.3
    norm.update(data[:200], mask[:200])
    norm.update(data[200:], mask[200:])
    live = data[mask].double().numpy()
    # ML-Agents starts at n = 1, mean 0, M2 = 1: the prior counts as one sample at 0 with var 1.
    n = live.shape[0] + 1
    mean = live.sum(0) / n
    np.testing.assert_allclose(norm.mean.numpy(), mean, rtol=1e-6, atol=1e-9)
    x = torch.tensor([[100.0, 0.0, 0.0]])
    assert norm(x)[0, 0].item() == 5.0  # clipped
    off = RunningNormalizer(3, enabled=False)
    torch.testing.assert_close(off(x), x)
    assert set(norm.state_dict()) == {"count", "mean", "m2"}
