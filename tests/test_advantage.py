"""POCA advantage against hand-computed lambda-returns (gamma 0.9, lambda 0.5)."""

import pytest
import torch
from tensordict import TensorDict
from torch import nn

from inducenav.objectives.advantage import POCAAdvantage, lambda_returns, team_reward

GAMMA, LMBDA = 0.9, 0.5


class FixedValues(nn.Module):
    """A value model returning given V(s_t), V(s_{t+1}) and B_i(s_t): isolates the recursion."""

    def __init__(self, value, next_value, baseline):
        super().__init__()
        self.v, self.v_next, self.b = value, next_value, baseline

    def forward(self, obs, actions, alive):
        return self.v, self.b

    def value(self, obs, alive):
        return self.v_next


def batch(alive, next_alive, reward, group, done, terminated):
    """A collected batch [E=1, T] with N agents (observations are irrelevant to FixedValues)."""
    T, N = alive.shape
    obs = {"rays": torch.zeros(1, T, N, 15, 5), "goal": torch.zeros(1, T, N, 2), "status": torch.zeros(1, T, N, 3)}
    return TensorDict(
        {
            "agents": TensorDict(
                {
                    "observation": obs,
                    "action": torch.zeros(1, T, N, 3, dtype=torch.long),
                    "alive": alive[None, ..., None],
                },
                batch_size=(1, T, N),
            ),
            "next": TensorDict(
                {
                    "agents": TensorDict(
                        {"observation": obs, "alive": next_alive[None, ..., None], "reward": reward[None, ..., None]},
                        batch_size=(1, T, N),
                    ),
                    "group_reward": group[None, :, None],
                    "done": done[None, :, None],
                    "terminated": terminated[None, :, None],
                },
                batch_size=(1, T),
            ),
        },
        batch_size=(1, T),
    )


def test_team_reward_sums_the_live_agents_and_the_group_reward():
    individual = torch.tensor([[0.1, -1.0, 0.5]])
    alive = torch.tensor([[1.0, 1.0, 0.0]])  # agent 2 was removed earlier: its slot is ignored
    out = team_reward(individual, torch.tensor([[-0.01]]), alive)
    torch.testing.assert_close(out, torch.full((1, 3), 0.1 - 1.0 - 0.01))


def test_posthumous_bootstrap_for_an_agent_that_crashes_mid_way():
    # Two agents, three steps; agent 1 crashes on step t=1 (its -1 is in the team reward),
    # agent 0 plays on; the batch ends at t=2 without the episode ending.
    v_next = torch.tensor([1.0, 2.0, 3.0])
    r = torch.tensor([0.1, -1.0, 0.2])
    reward = r[None, :, None].expand(1, 3, 2)
    next_value = v_next[None, :, None].expand(1, 3, 2)
    agent_done = torch.tensor([[[False, False], [False, True], [False, False]]])
    terminated = torch.zeros(1, 3, 2, dtype=torch.bool)
    g = lambda_returns(reward, next_value, agent_done, terminated, GAMMA, LMBDA)
    # Agent 0: G2 = 0.2 + 0.9*3 = 2.9; G1 = -1 + 0.9*(0.5*2 + 0.5*2.9) = 1.205;
    #          G0 = 0.1 + 0.9*(0.5*1 + 0.5*1.205) = 1.09225.
    torch.testing.assert_close(g[0, :, 0], torch.tensor([1.09225, 1.205, 2.9]))
    # Agent 1 bootstraps from the value of the group it left: G1 = -1 + 0.9*2 = 0.8;
    #          G0 = 0.1 + 0.9*(0.5*1 + 0.5*0.8) = 0.91.
    torch.testing.assert_close(g[0, :2, 1], torch.tensor([0.91, 0.8]))


def test_time_limit_bootstraps_and_group_termination_does_not():
    v_next = torch.tensor([[1.0, 2.0]])[..., None]
    r = torch.tensor([[0.5, 0.5]])[..., None]
    done = torch.tensor([[[False], [True]]])
    # Truncation (done, not terminated): G1 = 0.5 + 0.9*2 = 2.3; G0 = 0.5 + 0.9*(0.5 + 0.5*2.3) = 1.985.
    g = lambda_returns(r, v_next, done, torch.zeros_like(done), GAMMA, LMBDA)
    torch.testing.assert_close(g[0, :, 0], torch.tensor([1.985, 2.3]))
    # The whole group terminated: no bootstrap at the end: G1 = 0.5; G0 = 0.5 + 0.9*(0.5 + 0.25) = 1.175.
    g = lambda_returns(r, v_next, done, done, GAMMA, LMBDA)
    torch.testing.assert_close(g[0, :, 0], torch.tensor([1.175, 0.5]))


def test_a_time_horizon_cuts_the_returns_and_bootstraps_each_piece():
    # One agent, four steps, rewards 0.5, V(s_{t+1}) = 1, 2, 3, 4; a second environment with other
    # numbers must be cut on its own. Cut every 2 steps: G1 = 0.5 + 0.9*2 = 2.3,
    # G0 = 0.5 + 0.9*(0.5*1 + 0.5*2.3) = 1.985; G3 = 0.5 + 0.9*4 = 4.1, G2 = 0.5 + 0.9*(0.5*3 + 0.5*4.1) = 3.695.
    reward = torch.tensor([[0.5] * 4, [1.0, -1.0, 2.0, 0.0]])[..., None]
    next_value = torch.tensor([[1.0, 2.0, 3.0, 4.0], [0.5, 1.5, -2.0, 1.0]])[..., None]
    never = torch.zeros_like(reward, dtype=torch.bool)
    cut = lambda_returns(reward, next_value, never, never, GAMMA, LMBDA, horizon=2)
    torch.testing.assert_close(cut[0, :, 0], torch.tensor([1.985, 2.3, 3.695, 4.1]))
    for half in (slice(0, 2), slice(2, 4)):
        piece = lambda_returns(reward[:, half], next_value[:, half], never[:, half], never[:, half], GAMMA, LMBDA)
        torch.testing.assert_close(cut[:, half], piece)
    # Uncut, G1 leans on G2: 0.5 + 0.9*(0.5*2 + 0.5*3.695) = 3.06275.
    whole = lambda_returns(reward, next_value, never, never, GAMMA, LMBDA)
    torch.testing.assert_close(whole[0, 1, 0], torch.tensor(3.06275))
    assert torch.equal(lambda_returns(reward, next_value, never, never, GAMMA, LMBDA, horizon=4), whole)
    with pytest.raises(ValueError, match="horizon 3 must be a positive divisor of the batch's 4 steps"):
        lambda_returns(reward, next_value, never, never, GAMMA, LMBDA, horizon=3)


def test_poca_advantage_module_end_to_end():
    alive = torch.tensor([[True, True], [True, True], [True, False]])
    next_alive = torch.tensor([[True, True], [True, False], [True, False]])
    # Individual rewards: agent 1 crashes on t=1 (-1); the group penalty is -0.1 every step.
    reward = torch.tensor([[0.1, 0.1], [0.0, -1.0], [0.3, 0.0]])
    group = torch.full((3,), -0.1)
    no = torch.zeros(3, dtype=torch.bool)
    td = batch(alive, next_alive, reward, group, no, no)
    value = torch.tensor([[[0.5], [1.0], [2.0]]])  # V(s_t)
    v_next = torch.tensor([[[1.0], [2.0], [3.0]]])
    baseline = torch.tensor([[[[0.2], [0.4]], [[0.6], [0.8]], [[1.0], [9.0]]]])
    adv = POCAAdvantage(FixedValues(value, v_next, baseline), [GAMMA], LMBDA)
    adv(td)
    # Team rewards: 0.1 + 0.1 - 0.1 = 0.1; 0 - 1 - 0.1 = -1.1; 0.3 - 0.1 = 0.2 (agent 1 is gone).
    g0 = [0.1 + 0.9 * (0.5 * 1 + 0.5 * (-1.1 + 0.9 * (0.5 * 2 + 0.5 * (0.2 + 2.7)))), -1.1 + 0.9 * 2.45, 2.9]
    g1 = [0.1 + 0.9 * (0.5 * 1 + 0.5 * (-1.1 + 1.8)), -1.1 + 1.8]
    target = td["agents", "value_target"][0, ..., 0]
    torch.testing.assert_close(target[:, 0], torch.tensor(g0))
    torch.testing.assert_close(target[:2, 1], torch.tensor(g1))
    # Advantage = G - B on live agent-steps, normalised over them; dead slots are 0.
    raw = torch.tensor([g0[0] - 0.2, g1[0] - 0.4, g0[1] - 0.6, g1[1] - 0.8, g0[2] - 1.0])
    expected = (raw - raw.mean()) / raw.std(unbiased=False)
    a = td["agents", "advantage"][0, ..., 0]
    torch.testing.assert_close(torch.stack([a[0, 0], a[0, 1], a[1, 0], a[1, 1], a[2, 0]]), expected)
    assert a[2, 1] == 0
    torch.testing.assert_close(td["state_value"], value)
    # The other normalisations: divide only (each advantage keeps its sign), or leave them raw.
    for normalization, want in (("std", raw / raw.std(unbiased=False)), ("none", raw)):
        td = batch(alive, next_alive, reward, group, no, no)
        POCAAdvantage(FixedValues(value, v_next, baseline), [GAMMA], LMBDA, normalization=normalization)(td)
        a = td["agents", "advantage"][0, ..., 0]
        torch.testing.assert_close(torch.stack([a[0, 0], a[0, 1], a[1, 0], a[1, 1], a[2, 0]]), want)
    with pytest.raises(ValueError, match="'median' is not allowed"):
        POCAAdvantage(FixedValues(value, v_next, baseline), [GAMMA], LMBDA, normalization="median")


def test_two_streams_average_and_curiosity_ignores_termination():
    alive = torch.ones(2, 1, dtype=torch.bool)
    reward = torch.tensor([[0.0], [1.0]])
    done = torch.tensor([False, True])
    td = batch(alive, torch.tensor([[True], [False]]), reward, torch.zeros(2), done, done)
    v = torch.zeros(1, 2, 2)
    v_next = torch.tensor([[[1.0, 10.0], [1.0, 10.0]]])
    b = torch.zeros(1, 2, 1, 2)

    def intrinsic(obs, next_obs, actions, mask):
        return torch.full(mask.shape, 0.5)

    adv = POCAAdvantage(FixedValues(v, v_next, b), [GAMMA, 0.5], LMBDA, ignore_done=[False, True], intrinsic=intrinsic)
    adv(td)
    g = td["agents", "value_target"][0, :, 0]
    # Extrinsic terminates: G1 = 1.0, G0 = 0 + 0.9*(0.5*1 + 0.5*1) = 0.9.
    torch.testing.assert_close(g[:, 0], torch.tensor([0.9, 1.0]))
    # Curiosity bootstraps through the end: G1 = 0.5 + 0.5*10 = 5.5; G0 = 0.5 + 0.5*(5 + 2.75) = 4.375.
    torch.testing.assert_close(g[:, 1], torch.tensor([4.375, 5.5]))


def test_stream_count_must_match():
    with pytest.raises(ValueError, match="one discount per reward stream"):
        POCAAdvantage(FixedValues(None, None, None), [0.9, 0.9], 0.5)
