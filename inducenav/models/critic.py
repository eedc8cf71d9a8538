"""The MA-POCA centralised critic: group value V(s) and per-agent counterfactual baselines B_i(s, a_-i).

A rebuild of ML-Agents' `POCAValueNetwork` (`MultiAgentNetworkBody` + `ValueHeads`, mlagents-poca.md 3.3):

- every agent is an *entity*; an entity is embedded either from its observation alone (`obs_encoder`, g) or
  from its observation and one-hot action (`obs_action_encoder`, f);
- a residual self-attention block (RSA) over the live entities, masked mean pooling, an MLP, the optional
  normalised agent count, and one linear value head per reward stream;
- the value V uses every live agent as an observation-only entity; the baseline of agent i uses agent i
  observation-only and every other live agent j as an (observation, action) entity. The two share every
  weight except the two entity embeddings (heads included).

Dead agents are masked out of the attention and of the pooling, never padded into a dense layer, so the
network sees a variable-size set (the paper's answer to absorbing states).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from torch import Tensor, nn

MASKED_SCORE = -1e6  # ML-Agents `MultiHeadAttention.NEG_INF`: the score given to masked keys
POOL_EPS = 1e-7  # ML-Agents `ResidualSelfAttention.EPSILON`: added to the pooling denominator
LN_EPS = 1e-5  # ML-Agents `LayerNorm`: no affine parameters


def _normal_linear(in_features: int, out_features: int, std: float) -> nn.Linear:
    """ML-Agents `linear_layer(kernel_init=Normal, kernel_gain=std)`: W ~ N(0, std^2), zero bias."""
    layer = nn.Linear(in_features, out_features)
    nn.init.normal_(layer.weight, mean=0.0, std=std)
    nn.init.zeros_(layer.bias)
    return layer


def _kaiming_linear(in_features: int, out_features: int, gain: float) -> nn.Linear:
    """ML-Agents `linear_layer(kernel_init=KaimingHeNormal, kernel_gain=gain)`: std gain/sqrt(fan_in), zero bias."""
    layer = nn.Linear(in_features, out_features)
    nn.init.kaiming_normal_(layer.weight, nonlinearity="linear")
    with torch.no_grad():
        layer.weight.mul_(gain)
    nn.init.zeros_(layer.bias)
    return layer


def _xavier_linear(in_features: int, out_features: int) -> nn.Linear:
    """ML-Agents `linear_layer` defaults: Xavier-uniform weight, zero bias."""
    layer = nn.Linear(in_features, out_features)
    nn.init.xavier_uniform_(layer.weight)
    nn.init.zeros_(layer.bias)
    return layer


def _layer_norm(x: Tensor) -> Tensor:
    return nn.functional.layer_norm(x, x.shape[-1:], eps=LN_EPS)


class ResidualSelfAttention(nn.Module):
    """ML-Agents' `ResidualSelfAttention` + `MultiHeadAttention` with masked mean pooling (mlagents-poca.md 3.3).

    Why its own class rather than `nn.MultiheadAttention`: ML-Agents' block differs in ways that change
    results (checklist 12.3) - LayerNorm without affine parameters, the residual added to the *normalised*
    input, scores divided by sqrt(h) (the total width, not the head width), masked keys set to -1e6, the
    T-Fixup-style N(0, 0.125/h) init, and masked mean pooling with +1e-7.

    The computation is split in two so that a caller can reuse work: `project` is position-wise (LayerNorm
    and the Q/K/V projections act on each entity on its own), so it can run once per entity and its results
    be gathered into many sets; `attend_pool` mixes the entities of a set. `forward` is the two in a row.
    """

    def __init__(self, embedding_size: int, num_heads: int = 4) -> None:
        super().__init__()
        if embedding_size % num_heads:
            raise ValueError(f"embedding_size {embedding_size} is not divisible by num_heads {num_heads}")
        self.embedding_size, self.num_heads = embedding_size, num_heads
        self.head_size = embedding_size // num_heads
        std = math.sqrt(0.125 / embedding_size)
        self.fc_q = _normal_linear(embedding_size, embedding_size, std)
        self.fc_k = _normal_linear(embedding_size, embedding_size, std)
        self.fc_v = _normal_linear(embedding_size, embedding_size, std)
        self.fc_out = _normal_linear(embedding_size, embedding_size, std)

    def project(self, z: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """`z [*, N, h]` -> `(U, Q, K, V)`, each `[*, N, h]`, with U = LayerNorm(z)."""
        u = _layer_norm(z)
        return u, self.fc_q(u), self.fc_k(u), self.fc_v(u)

    def attend_pool(self, u: Tensor, q: Tensor, k: Tensor, v: Tensor, mask: Tensor) -> Tensor:
        """Multi-head attention over the entities present in `mask [*, N]` (bool), residual, LayerNorm,
        masked mean pool -> `[*, h]`. A set with no entity present pools to exactly 0."""
        *batch, n, h = u.shape

        def heads(x: Tensor) -> Tensor:  # [*, N, h] -> [*, heads, N, head_size]
            return x.reshape(*batch, n, self.num_heads, self.head_size).transpose(-2, -3)

        scores = heads(q) @ heads(k).transpose(-1, -2) / math.sqrt(self.embedding_size)  # [*, heads, N, N]
        # Replace (not add), as ML-Agents' (1 - M) * S + M * NEG_INF does for finite S; a row whose keys are all
        # masked gets uniform weights (finite), and is dropped by the pooling below anyway.
        scores = scores.masked_fill(~mask[..., None, None, :], MASKED_SCORE)
        att = torch.softmax(scores, dim=-1) @ heads(v)  # [*, heads, N, head_size]
        att = att.transpose(-2, -3).reshape(*batch, n, h)
        out = _layer_norm(self.fc_out(att) + u)
        num = torch.where(mask[..., None], out, 0.0).sum(dim=-2)
        den = mask.sum(dim=-1, keepdim=True).to(out.dtype) + POOL_EPS
        return num / den

    def forward(self, z: Tensor, mask: Tensor) -> Tensor:
        """`z [*, N, h]`, `mask [*, N]` bool (True = entity present) -> pooled `[*, h]`."""
        return self.attend_pool(*self.project(z), mask)


class POCACritic(nn.Module):
    """MA-POCA's one critic module for both the group value and the counterfactual baselines.

    Why one module with two embeddings: POCA's advantage A_i = G - B_i compares the return with what the
    group is expected to get when agent i's own action is marginalised out; sharing everything downstream of
    the entity embeddings (attention, MLP, heads) keeps V and B_i on the same scale, exactly as ML-Agents
    does (checklist 12.2). Why attention over live agents: dead agents drop out of the set instead of being
    fed as absorbing-state padding, so a variable number of agents costs no extra sample complexity.

    Inputs are already normalised by the caller. Discrete actions only (`action_nvec` branch sizes); an
    action outside its branch's range one-hot-encodes to all zeros for that branch (no check, no sync).

    `n_max` (buffer, saved in `state_dict`) is the largest number of live agents seen in any set so far; it
    starts at 1, only grows, and is updated on every call (`forward` and `value`) in train or eval mode,
    under `no_grad` too, as ML-Agents' `_current_max_agents` is.
    """

    def __init__(
        self,
        obs_dim: int,
        action_nvec: Sequence[int],
        n_streams: int,
        hidden_units: int = 256,
        num_layers: int = 2,
        num_heads: int = 4,
        count_feature: bool = True,
    ) -> None:
        super().__init__()
        action_nvec = tuple(int(n) for n in action_nvec)
        if not action_nvec or min(action_nvec) < 1:
            raise ValueError(f"action_nvec must be a non-empty list of positive sizes, got {action_nvec}")
        if n_streams < 1 or num_layers < 1:
            raise ValueError("n_streams and num_layers must be >= 1")
        self.obs_dim, self.action_nvec, self.n_streams = obs_dim, action_nvec, n_streams
        self.n_branches, self.hidden_units, self.count_feature = len(action_nvec), hidden_units, count_feature
        h = hidden_units
        embed_std = math.sqrt(0.125 / h)  # T-Fixup: N(0, 0.125/h) regardless of fan-in

        # g: observation-only entities; f: (observation, one-hot action) entities.
        self.obs_encoder = nn.Sequential(_normal_linear(obs_dim, h, embed_std), nn.SiLU())
        self.obs_action_encoder = nn.Sequential(_normal_linear(obs_dim + sum(action_nvec), h, embed_std), nn.SiLU())
        self.self_attn = ResidualSelfAttention(h, num_heads)
        layers: list[nn.Module] = []
        for _ in range(num_layers):
            layers += [_kaiming_linear(h, h, gain=embed_std), nn.SiLU()]
        self.linear_encoder = nn.Sequential(*layers)
        head_in = h + 1 if count_feature else h
        self.value_heads = nn.ModuleList(_xavier_linear(head_in, 1) for _ in range(n_streams))

        self.register_buffer("n_max", torch.ones(()))
        # One-hot without a loop or a host sync: column c of the flat one-hot is 1 iff action[branch[c]] == cls[c].
        branch = torch.repeat_interleave(torch.arange(len(action_nvec)), torch.tensor(action_nvec))
        cls = torch.cat([torch.arange(n) for n in action_nvec])
        self.register_buffer("_onehot_branch", branch, persistent=False)
        self.register_buffer("_onehot_class", cls, persistent=False)

    # ------------------------------------------------------------------ helpers
    def _flatten(self, obs: Tensor, alive: Tensor) -> tuple[tuple[int, ...], Tensor, Tensor]:
        if obs.shape[-1] != self.obs_dim:
            raise ValueError(f"obs last dim {obs.shape[-1]} != obs_dim {self.obs_dim}")
        if alive.shape != obs.shape[:-1]:
            raise ValueError(f"alive shape {tuple(alive.shape)} != obs shape without its last dim {obs.shape[:-1]}")
        batch, n = tuple(obs.shape[:-2]), obs.shape[-2]
        alive = alive.reshape(-1, n).to(torch.bool)
        # torch.where, not a product: NaN/inf in a dead slot must not reach the embeddings (or their gradients).
        obs = torch.where(alive[..., None], obs.reshape(-1, n, self.obs_dim), 0.0)
        return batch, obs, alive

    def _one_hot(self, actions: Tensor, alive: Tensor, dtype: torch.dtype) -> Tensor:
        """`actions [M, N, n_branches]` int -> `[M, N, sum(action_nvec)]`; dead agents' actions become 0."""
        if actions.shape[-1] != self.n_branches:
            raise ValueError(f"actions last dim {actions.shape[-1]} != number of branches {self.n_branches}")
        actions = actions.reshape(*alive.shape, self.n_branches)
        actions = torch.where(alive[..., None], actions, torch.zeros_like(actions))
        return (actions[..., self._onehot_branch] == self._onehot_class).to(dtype)

    def _update_count(self, alive: Tensor) -> Tensor:
        """Number of live entities per set `[M]`; grows `n_max` (in place, no host sync)."""
        n = alive.sum(dim=-1).to(self.n_max.dtype)
        if n.numel():
            self.n_max.copy_(torch.maximum(self.n_max, n.max().detach()))
        return n

    def _heads(self, pooled: Tensor, n: Tensor) -> Tensor:
        """pooled `[*, h]` -> MLP, count feature, value heads -> `[*, n_streams]`."""
        x = self.linear_encoder(pooled)
        if self.count_feature:
            x = torch.cat([x, (2.0 * n / self.n_max - 1.0).to(x.dtype)[..., None]], dim=-1)
        return torch.cat([head(x) for head in self.value_heads], dim=-1)

    # ------------------------------------------------------------------ API
    def value(self, obs: Tensor, alive: Tensor) -> Tensor:
        """Group value V(s) over the live agents only, `[*B, n_streams]` (no baselines: for bootstrapping)."""
        batch, obs, alive = self._flatten(obs, alive)
        n = self._update_count(alive)
        v = self._heads(self.self_attn(self.obs_encoder(obs), alive), n)
        return v.reshape(*batch, self.n_streams)

    def forward(self, obs: Tensor, actions: Tensor, alive: Tensor) -> tuple[Tensor, Tensor]:
        """obs [*B, N, obs_dim] float (already normalised by the caller), actions [*B, N, n_branches] int64,
        alive [*B, N] bool. Returns value [*B, n_streams] (the group value V(s) over the live agents) and
        baseline [*B, N, n_streams] (B_i(s, a_-i): agent i as an observation-only entity, every other LIVE
        agent j as an (observation, action) entity). Rows of dead agents in the baseline output are 0."""
        batch, obs, alive = self._flatten(obs, alive)
        m, n_agents = alive.shape
        z_o = self.obs_encoder(obs)  # [M, N, h]
        z_oa = self.obs_action_encoder(torch.cat([obs, self._one_hot(actions, alive, obs.dtype)], dim=-1))
        n = self._update_count(alive)

        # Value: every live agent as an observation-only entity.
        p_o = self.self_attn.project(z_o)
        value = self._heads(self.self_attn.attend_pool(*p_o, alive), n)

        # Baselines: N leave-one-out sets as one batch [M*N, N, h]; set i holds z^o_i at slot i and z^oa_j at
        # every slot j != i, with entity j present iff alive_j. LayerNorm and Q/K/V are per entity, so they are
        # computed once for z^o and once for z^oa and gathered into the sets: same numbers, on 2N instead of N^2
        # rows per group (about 20% off this call's forward + backward at N = 5, h = 256 on CPU).
        p_oa = self.self_attn.project(z_oa)
        self_slot = torch.eye(n_agents, dtype=torch.bool, device=obs.device)[None, :, :, None]  # [1, N(set), N, 1]
        sets = [torch.where(self_slot, a[:, None], b[:, None]).flatten(0, 1) for a, b in zip(p_o, p_oa, strict=True)]
        set_mask = alive[:, None, :].expand(m, n_agents, n_agents).flatten(0, 1)  # [M*N, N]
        pooled = self.self_attn.attend_pool(*sets, set_mask)  # [M*N, h]
        # A live agent i's set holds exactly the live agents, so its count equals the value set's count.
        baseline = self._heads(pooled, n.repeat_interleave(n_agents)).reshape(m, n_agents, self.n_streams)
        baseline = torch.where(alive[..., None], baseline, 0.0)
        return value.reshape(*batch, self.n_streams), baseline.reshape(*batch, n_agents, self.n_streams)
