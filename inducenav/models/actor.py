"""The decentralised actor: one network shared by all agents, conditioned on the goal by a
HyperNetwork (the paper's "HyperNetworks ... conditioning ... using goal observations").

Each agent sees only its own observation. The last hidden layer's weights are generated from
the goal observation, as ML-Agents' `ConditionalEncoder` (mlagents-poca.md 8); one categorical
head per action branch, with the action mask applied to the logits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torch.distributions import Categorical
from torchrl.modules import ProbabilisticActor

from inducenav.models.layers import check_precision, kaiming_linear, mixed_precision
from inducenav.models.normalizer import RunningNormalizer

OBS_KEYS = (("agents", "observation", "rays"), ("agents", "observation", "goal"), ("agents", "observation", "status"))
ACTION_KEY = ("agents", "action")
LOG_PROB_KEY = ("agents", "action_log_prob")
MASK_KEY = ("agents", "action_mask")
LOGITS_KEY = ("agents", "logits")
MASKED_LOGIT = -1e8  # ML-Agents: logits * mask - 1e8 * (1 - mask)


def flatten_observation(rays: torch.Tensor, goal: torch.Tensor, status: torch.Tensor) -> torch.Tensor:
    """One vector per agent: rays (row-major), goal, status; `[*, R*5 + G + 3]` (G = 2, or 3 with the
    goal angle as cosine and sine)."""
    return torch.cat([rays.flatten(-2), goal, status], dim=-1)


class HyperNetwork(nn.Module):
    """A linear layer whose weights are generated from a conditioning input: `y = x W(g) + b`.

    ML-Agents generates the full `in x out` matrix from a hidden layer of `hidden_units`, which
    costs `in * out * hidden_units` multiply-adds per sample (17 M at 256 units). We generate a
    static part plus a rank-`rank` part, `W(g) = W0 + U(g) V(g)^T`, which keeps the weights a
    function of the goal at `(in + out) * rank * hyper_units` cost (a README difference).
    """

    def __init__(self, in_features: int, out_features: int, cond_features: int, hyper_units: int, rank: int) -> None:
        super().__init__()
        self.in_features, self.out_features, self.rank = in_features, out_features, rank
        self.static = kaiming_linear(in_features, out_features)  # W0 and the plain bias b
        self.cond = nn.Sequential(
            kaiming_linear(cond_features, hyper_units),
            nn.SiLU(),
            kaiming_linear(hyper_units, hyper_units),
            nn.SiLU(),
            nn.LayerNorm(hyper_units, elementwise_affine=False),
        )
        self.to_u = nn.Linear(hyper_units, in_features * rank)
        self.to_v = nn.Linear(hyper_units, out_features * rank)
        bound = math.sqrt(1.0 / (hyper_units * in_features))  # ML-Agents' re-initialisation of the output layer
        for layer in (self.to_u, self.to_v):
            nn.init.uniform_(layer.weight, -bound, bound)
            nn.init.zeros_(layer.bias)

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        z = self.cond(cond)
        u = self.to_u(z).unflatten(-1, (self.in_features, self.rank))
        v = self.to_v(z).unflatten(-1, (self.out_features, self.rank))
        low_rank = ((x.unsqueeze(-2) @ u) @ v.transpose(-1, -2)).squeeze(-2)  # x U(g) V(g)^T
        return self.static(x) + low_rank


class ActorNetwork(nn.Module):
    """Observation -> masked logits `[*, sum(nvec)]` for one agent (shared by all agents)."""

    def __init__(
        self,
        obs_dim: int,
        goal_slice: slice,
        action_nvec: Sequence[int],
        hidden_units: int = 256,
        num_layers: int = 3,
        conditioning: str = "hyper",
        hyper_units: int = 32,
        hyper_rank: int = 4,
        normalize: bool = True,
        precision: str = "float32",
        voice_prior: float = 0.5,
    ) -> None:
        super().__init__()
        self.precision = check_precision(precision)
        if not 0.0 < voice_prior < 1.0:
            raise ValueError(f"model.actor.voice_prior={voice_prior!r} must be in (0, 1)")
        if conditioning not in ("hyper", "none"):
            raise ValueError(f"model.actor.conditioning={conditioning!r}: allowed 'hyper' or 'none'")
        if num_layers < 1:
            raise ValueError(f"model.actor.num_layers={num_layers!r} must be >= 1")
        self.goal_slice = goal_slice
        self.action_nvec = tuple(int(n) for n in action_nvec)
        self.normalizer = RunningNormalizer(obs_dim, enabled=normalize)
        plain = num_layers - 1 if conditioning == "hyper" else num_layers
        layers: list[nn.Module] = []
        width = obs_dim
        for _ in range(plain):
            layers += [kaiming_linear(width, hidden_units), nn.SiLU()]
            width = hidden_units
        self.body = nn.Sequential(*layers)
        goal_dim = goal_slice.stop - goal_slice.start
        self.hyper = (
            HyperNetwork(width, hidden_units, goal_dim, hyper_units, hyper_rank) if plain < num_layers else None
        )
        # One head per branch (ML-Agents: KaimingHeNormal gain 0.1), stored as one layer.
        self.heads = kaiming_linear(hidden_units, sum(self.action_nvec), gain=0.1)
        # The last branch is the voice reminder (none, voice). A fresh policy presses it with
        # probability `voice_prior` at each decision (the heads' small weights leave the bias in
        # charge): 0.5 is the uniform start of ML-Agents, with which at 10 Hz every agent spends
        # its three reminders within the first ~16 s of every episode (the 8 s cooldown apart).
        with torch.no_grad():
            self.heads.bias[-1] = self.heads.bias[-2] + math.log(voice_prior / (1.0 - voice_prior))

    def forward(self, rays, goal, status, mask) -> torch.Tensor:
        x = self.normalizer(flatten_observation(rays, goal, status))
        with mixed_precision(self.precision, x.device.type):
            h = self.body(x)
            if self.hyper is not None:
                h = nn.functional.silu(self.hyper(h, x[..., self.goal_slice]))
            logits = self.heads(h).float()  # log-probabilities and PPO ratios in float32
        return torch.where(mask, logits, torch.full_like(logits, MASKED_LOGIT))


class MultiBranchCategorical(torch.distributions.Distribution):
    """Independent categoricals over the action branches, with one log-probability per branch.

    `log_prob` and `entropy` return `[*, n_branches]`: POCA takes the PPO ratio per branch
    (mlagents-poca.md 12.6) and sums branch entropies.
    """

    arg_constraints: dict = {}

    def __init__(self, logits: torch.Tensor, nvec: Sequence[int] = (5, 3, 2)) -> None:
        self.nvec = tuple(int(n) for n in nvec)
        self.branches = [Categorical(logits=part) for part in logits.split(self.nvec, dim=-1)]
        super().__init__(batch_shape=logits.shape[:-1], validate_args=False)

    def sample(self, sample_shape: tuple[int, ...] = ()) -> torch.Tensor:
        return torch.stack([d.sample(torch.Size(sample_shape)) for d in self.branches], dim=-1)

    @property
    def mode(self) -> torch.Tensor:
        return torch.stack([d.probs.argmax(-1) for d in self.branches], dim=-1)

    @property
    def deterministic_sample(self) -> torch.Tensor:
        return self.mode

    def log_prob(self, value: torch.Tensor) -> torch.Tensor:
        return torch.stack([d.log_prob(value[..., i]) for i, d in enumerate(self.branches)], dim=-1)

    def entropy(self) -> torch.Tensor:
        return torch.stack([d.entropy() for d in self.branches], dim=-1)


def make_actor(network: ActorNetwork, action_spec=None) -> ProbabilisticActor:
    """The TorchRL policy: reads the observation and mask, writes action and per-branch log-probs."""
    module = TensorDictModule(network, in_keys=[*OBS_KEYS, MASK_KEY], out_keys=[LOGITS_KEY])
    return ProbabilisticActor(
        module,
        in_keys={"logits": LOGITS_KEY},
        out_keys=[ACTION_KEY],
        spec=action_spec,
        distribution_class=MultiBranchCategorical,
        distribution_kwargs={"nvec": network.action_nvec},
        return_log_prob=True,
        log_prob_key=LOG_PROB_KEY,
    )
