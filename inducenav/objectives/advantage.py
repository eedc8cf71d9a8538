"""The POCA advantage: lambda-returns bootstrapped from the group value V, against each agent's
counterfactual baseline B_i (mlagents-poca.md 2, 4, 12).

Per reward stream k (extrinsic; curiosity when enabled):

- the extrinsic reward of a live agent is the team's: the individual rewards of every agent
  that acted this step plus the group reward;
- each agent's lambda-return runs over its own live segment, bootstrapped from V (never B):
  `G_t = r_t + gamma [(1 - lambda) V(s_{t+1}) + lambda G_{t+1}]`;
- an agent that crashed at t while others play on gets `G_t = r_t + gamma V(s_{t+1})`, the
  value of the group it left (its posthumous credit); only when the whole group terminates is
  the bootstrap zero; a time limit or the end of the collected batch always bootstraps;
- `A_i = mean_k (G^k_i - B^k_i)`, normalised over the live agent-steps of the batch.

The recursion is TorchRL's `vec_td_lambda_return_estimate`, run per agent with the agent's own
`done` (crash or episode end) and the group's `terminated`.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.objectives.value.functional import vec_td_lambda_return_estimate

from inducenav.models.actor import flatten_observation
from inducenav.models.value import POCAValueModel

ADVANTAGE_KEY = ("agents", "advantage")
VALUE_TARGET_KEY = ("agents", "value_target")
BASELINE_KEY = ("agents", "baseline")
STATE_VALUE_KEY = "state_value"
INTRINSIC_KEY = ("agents", "intrinsic_reward")
#: How advantages are normalised over a batch's live agent-steps: ML-Agents subtracts the mean and
#: divides by the standard deviation; "std" only divides (keeps each advantage's sign); "none".
ADVANTAGE_NORMALIZATIONS = ("mean_std", "std", "none")


def team_reward(individual: torch.Tensor, group: torch.Tensor, alive: torch.Tensor) -> torch.Tensor:
    """`[*, N]`: for every agent, the sum of the individual rewards of the agents that acted
    this step plus the group reward (ML-Agents' extrinsic reward with groupmate rewards)."""
    team = (individual * alive).sum(-1, keepdim=True) + group
    return team.expand_as(individual)


def lambda_returns(
    reward: torch.Tensor,
    next_value: torch.Tensor,
    agent_done: torch.Tensor,
    terminated: torch.Tensor,
    gamma: float,
    lmbda: float,
    horizon: int | None = None,
) -> torch.Tensor:
    """Per-agent lambda-returns; every argument is `[E, T, N]` (time on dim 1).

    The recursion runs over each environment's `T` steps and bootstraps from `next_value` at the
    last. `horizon` (a divisor of `T`) cuts it every `horizon` steps instead, each piece bootstrapping
    at its end as ML-Agents' trajectories do at `time_horizon`; None: the batch's `T`."""
    e, t, n = reward.shape
    if horizon is not None and horizon != t:
        if horizon <= 0 or t % horizon:
            raise ValueError(f"horizon {horizon} must be a positive divisor of the batch's {t} steps")

        def pieces(x):  # [E, T, N] -> [E * T / horizon, horizon, N]
            return x.reshape(e * (t // horizon), horizon, n)

        g = lambda_returns(pieces(reward), pieces(next_value), pieces(agent_done), pieces(terminated), gamma, lmbda)
        return g.reshape(e, t, n)

    def agent_major(x):  # [E, T, N] -> [E, N, T, 1]
        return x.transpose(1, 2).unsqueeze(-1)

    g = vec_td_lambda_return_estimate(
        gamma,
        lmbda,
        agent_major(next_value),
        agent_major(reward),
        agent_major(agent_done),
        agent_major(terminated),
        time_dim=-2,
    )
    return g.squeeze(-1).transpose(1, 2)


class POCAAdvantage(nn.Module):
    """Writes old values, old baselines, per-stream returns and advantages into a collected batch.

    The batch is `[num_envs, T]` as a TorchRL collector returns it. `intrinsic` is an optional
    callable `(obs, next_obs, actions, mask) -> [E, T, N]` giving the curiosity stream's reward.
    `horizon`: where the returns are cut and bootstrapped (`lambda_returns`); None: at the batch's end.
    """

    def __init__(
        self,
        value_model: POCAValueModel,
        gammas: Sequence[float],
        lmbda: float,
        ignore_done: Sequence[bool] | None = None,
        intrinsic=None,
        normalization: str = "mean_std",
        horizon: int | None = None,
    ) -> None:
        super().__init__()
        if normalization not in ADVANTAGE_NORMALIZATIONS:
            raise ValueError(
                f"advantage normalization {normalization!r} is not allowed: one of {ADVANTAGE_NORMALIZATIONS}"
            )
        self.normalization = normalization
        self.horizon = horizon
        self.value_model = value_model
        self.gammas = tuple(gammas)
        self.lmbda = lmbda
        self.ignore_done = tuple(ignore_done) if ignore_done is not None else (False,) * len(self.gammas)
        self.intrinsic = intrinsic
        if (intrinsic is None) != (len(self.gammas) == 1):
            raise ValueError("one discount per reward stream: 1 without curiosity, 2 with it")

    @torch.no_grad()
    def forward(self, td: TensorDictBase) -> TensorDictBase:
        obs = td.get(("agents", "observation"))
        next_obs = td.get(("next", "agents", "observation"))
        actions = td.get(("agents", "action"))
        alive = td.get(("agents", "alive")).squeeze(-1)
        next_alive = td.get(("next", "agents", "alive")).squeeze(-1)
        value, baseline = self.value_model(obs, actions, alive)  # [E, T, S], [E, T, N, S]
        next_value = self.value_model.value(next_obs, next_alive)  # [E, T, S]

        rewards = [
            team_reward(
                td.get(("next", "agents", "reward")).squeeze(-1), td.get(("next", "group_reward")), alive.float()
            )
        ]
        if self.intrinsic is not None:
            mask = alive & next_alive
            flat = flatten_observation(obs["rays"], obs["goal"], obs["status"])
            next_flat = flatten_observation(next_obs["rays"], next_obs["goal"], next_obs["status"])
            intrinsic = self.intrinsic(flat, next_flat, actions, mask)
            td.set(INTRINSIC_KEY, intrinsic.unsqueeze(-1))
            rewards.append(intrinsic)

        episode_done = td.get(("next", "done")).expand_as(alive)
        group_terminated = td.get(("next", "terminated")).expand_as(alive)
        agent_done = (alive & ~next_alive) | episode_done
        never = torch.zeros_like(agent_done)
        returns = []
        for k, (gamma, reward) in enumerate(zip(self.gammas, rewards, strict=True)):
            v_next = next_value[..., k].unsqueeze(-1).expand_as(reward)
            terminated = never if self.ignore_done[k] else group_terminated
            returns.append(lambda_returns(reward, v_next, agent_done, terminated, gamma, self.lmbda, self.horizon))
        returns = torch.stack(returns, dim=-1)  # [E, T, N, S]
        advantage = (returns - baseline).mean(-1)  # [E, T, N]
        live = advantage[alive]
        if live.numel() > 1 and self.normalization != "none":
            shift = live.mean() if self.normalization == "mean_std" else 0.0
            advantage = (advantage - shift) / (live.std(unbiased=False) + 1e-10)
        advantage = torch.where(alive, advantage, torch.zeros_like(advantage))

        td.set(STATE_VALUE_KEY, value)
        td.set(BASELINE_KEY, baseline)
        td.set(VALUE_TARGET_KEY, returns)
        td.set(ADVANTAGE_KEY, advantage.unsqueeze(-1))
        return td
