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

from inducenav.models.layers import kaiming_linear, normal_linear, xavier_linear

MASKED_SCORE = -1e6  # ML-Agents `MultiHeadAttention.NEG_INF`: the score given to masked keys
POOL_EPS = 1e-7  # ML-Agents `ResidualSelfAttention.EPSILON`: added to the pooling denominator
LN_EPS = 1e-5  # ML-Agents `LayerNorm`: no affine parameters


def _layer_norm(x: Tensor) -> Tensor:
    return nn.functional.layer_norm(x, x.shape[-1:], eps=LN_EPS)


class ResidualSelfAttention(nn.Module):
    """ML-Agents' `ResidualSelfAttention` + `MultiHeadAttention` with masked mean pooling (mlagents-poca.md 3.3).

    Why its own class rather than `nn.MultiheadAttention`: ML-Agents' block differs in ways that change
    results (checklist 12.3) - LayerNorm without affine parameters, the residual added to the *normalised*
    input, scores divided by sqrt(h) (the total width, not the head width), masked keys given -1e6, the
    T-Fixup-style N(0, 0.125/h) init, and masked mean pooling with +1e-7.

    `pool_sets` runs many sets that share their entities at once (the POCA value and baselines: N + 1 sets
    drawn from 2N embeddings) without materialising the sets; `forward` is the plain single-set case.
    """

    def __init__(self, embedding_size: int, num_heads: int = 4) -> None:
        super().__init__()
        if embedding_size % num_heads:
            raise ValueError(f"embedding_size {embedding_size} is not divisible by num_heads {num_heads}")
        self.embedding_size, self.num_heads = embedding_size, num_heads
        self.head_size = embedding_size // num_heads
        std = math.sqrt(0.125 / embedding_size)
        self.fc_q = normal_linear(embedding_size, embedding_size, std)
        self.fc_k = normal_linear(embedding_size, embedding_size, std)
        self.fc_v = normal_linear(embedding_size, embedding_size, std)
        self.fc_out = normal_linear(embedding_size, embedding_size, std)

    def forward(self, z: Tensor, mask: Tensor) -> Tensor:
        """`z [*, N, h]`, `mask [*, N]` bool (True = entity present) -> pooled `[*, h]`.
        A set with no entity present pools to exactly 0."""
        sel = torch.zeros(1, z.shape[-2], dtype=torch.long, device=z.device)
        return self.pool_sets(z[..., None, :], sel, mask)[..., 0, :]

    def pool_sets(self, z: Tensor, sel: Tensor, mask: Tensor) -> Tensor:
        """Attention, residual, LayerNorm and masked mean pooling of S sets over the same N entities.

        `z [*, N, C, h]`: C alternative embeddings of each entity; `sel [S, N]` long: set s holds embedding
        `sel[s, a]` of entity a; `mask [*, N]` bool: entity present (in every set). Returns `[*, S, h]`.

        Same numbers (up to float round-off) as building each set and running `forward` on it, but the sets
        are never built: LayerNorm and Q/K/V run once per embedding (N*C rows, not S*N), every set's scores are
        read off one [N*C, N*C] product per group and head, and sets select their embeddings by masking.
        """
        *batch, n, c, h = z.shape
        s, nh, d, nc = sel.shape[0], self.num_heads, self.head_size, n * c
        z = z.reshape(-1, nc, h)  # row e = a * C + (embedding index) holds embedding e % C of entity e // C
        m = z.shape[0]
        mask = mask.reshape(m, n)
        row = torch.arange(n, device=z.device) * c + sel  # [S, N]: the row that set s uses for entity a

        u = _layer_norm(z)
        # One GEMM for Q, K and V (the weights are tiny next to the activations).
        qkv = nn.functional.linear(
            u,
            torch.cat([self.fc_q.weight, self.fc_k.weight, self.fc_v.weight]),
            torch.cat([self.fc_q.bias, self.fc_k.bias, self.fc_v.bias]),
        ).view(m, nc, 3, nh, d)
        q, k, v = qkv.unbind(2)  # [M, NC, heads, d] each
        # Scores of every embedding against every embedding of the group (tiny), keys first: [M, heads, NC, NC],
        # then each set's query columns. The set's keys are all NC embeddings, with those it does not hold masked
        # like absent entities: they get exactly 0 weight, so each column is the softmax over the set's N keys.
        # (Keys first because softmax over a short last dim is ~20x slower on CPU than over a middle one.)
        g = k.transpose(1, 2) @ q.permute(0, 2, 3, 1)
        held = sel.repeat_interleave(c, dim=1) == torch.arange(c, device=z.device).repeat(n)  # [S, NC]
        keep = held.T & mask.repeat_interleave(c, dim=1)[:, :, None]  # [M, NC, S]
        # The mask is added, where ML-Agents replaces ((1 - M) * S + M * NEG_INF): the same weights (exactly 0 for
        # a masked key) whenever a set has a key left; a set with none pools to 0 below anyway. Adding saves two
        # passes forward and backward, and folds in the 1/sqrt(h) scale.
        key_bias = (~keep).to(u.dtype)[:, None, :, :, None] * MASKED_SCORE  # [M, 1, NC, S, 1]
        trivial = s == 1 and c == 1  # one set holding the only embedding of each entity: nothing to gather
        if not trivial:
            # The sets' query columns, as a matmul with a one-hot [NC, S*N]: exact, and ~20x faster than
            # index_select on CPU (forward + backward).
            g = g @ (torch.arange(nc, device=z.device)[:, None] == row.flatten()).to(g.dtype)
        scores = g.view(m, nh, nc, s, n)
        att = torch.softmax(torch.add(key_bias, scores, alpha=1 / math.sqrt(self.embedding_size)), dim=2)
        att = att.view(m, nh * nc, s * n)  # [M, (heads, key), (set, query)]

        if s > c:
            # Many sets over few embeddings (the baselines): fc_out(concat_heads(att @ V)) + U as ONE batched matmul
            # per group with K = (heads + 1) * NC. fc_out is linear, so each head's values are projected first,
            # P[hd, e] = W_out[:, hd] V[e, hd], on NC rows instead of S*N; the residual U of each set's own rows
            # rides along as a one-hot extra "head".
            w_out = self.fc_out.weight.view(h, nh, d).permute(1, 2, 0)  # [heads, d, h]
            p = torch.bmm(v.permute(2, 0, 1, 3).reshape(nh, m * nc, d), w_out).view(nh, m, nc, h)
            values = torch.cat([p.transpose(0, 1), u[:, None]], dim=1).view(m, (nh + 1) * nc, h)
            own = (torch.arange(nc, device=z.device)[:, None] == row.flatten()).to(u.dtype)  # [NC, S*N]
            weights = torch.cat([att, own.expand(m, nc, s * n)], dim=1)  # [M, (heads + 1) * NC, S*N]
            out = torch.baddbmm(self.fc_out.bias, weights.transpose(1, 2), values)  # [M, S*N, h]
        else:
            # Few sets (the value alone): plain att @ V per head, then fc_out, is fewer FLOPs.
            o = att.view(m, nh, nc, s * n).transpose(-1, -2) @ v.transpose(1, 2)  # [M, heads, S*N, d]
            out = self.fc_out(o.transpose(1, 2).reshape(m, s * n, h))
            out = out + (u if trivial else u.index_select(1, row.flatten()))
        out = _layer_norm(out)

        # Masked mean over each set's entities as one matmul with block-diagonal weights [M, S, S*N] (cheaper
        # than S*M products of [1, N] x [N, h], in the backward pass especially).
        pool = mask.to(u.dtype) / (mask.sum(dim=-1, keepdim=True).to(u.dtype) + POOL_EPS)  # [M, N]
        pool = torch.eye(s, dtype=u.dtype, device=z.device)[:, :, None] * pool[:, None, None, :]  # [M, S, S, N]
        return torch.bmm(pool.view(m, s, s * n), out).view(*batch, s, h)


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
        self.obs_encoder = nn.Sequential(normal_linear(obs_dim, h, embed_std), nn.SiLU())
        self.obs_action_encoder = nn.Sequential(normal_linear(obs_dim + sum(action_nvec), h, embed_std), nn.SiLU())
        self.self_attn = ResidualSelfAttention(h, num_heads)
        layers: list[nn.Module] = []
        for _ in range(num_layers):
            layers += [kaiming_linear(h, h, gain=embed_std), nn.SiLU()]
        self.linear_encoder = nn.Sequential(*layers)
        head_in = h + 1 if count_feature else h
        self.value_heads = nn.ModuleList(xavier_linear(head_in, 1) for _ in range(n_streams))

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
        """pooled `[*, h]`, live counts `n` (broadcastable to `[*]`) -> MLP, count feature, value heads ->
        `[*, n_streams]`."""
        x = self.linear_encoder(pooled)
        if self.count_feature:
            count = (2.0 * n / self.n_max - 1.0).to(x.dtype)[..., None].expand(*x.shape[:-1], 1)
            x = torch.cat([x, count], dim=-1)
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
        n_agents = alive.shape[1]
        z_o = self.obs_encoder(obs)  # [M, N, h]
        z_oa = self.obs_action_encoder(torch.cat([obs, self._one_hot(actions, alive, obs.dtype)], dim=-1))
        n = self._update_count(alive)

        # N + 1 sets over the same entities, run together: set i < N (baseline of agent i) holds z^o_i and z^oa_j
        # for every j != i; set N (the value) holds z^o_j for every j. Entity j is present iff alive_j in every
        # set. The sets are never materialised (`pool_sets`), and all N + 1 share the MLP and heads call.
        sel = torch.ones(n_agents + 1, n_agents, dtype=torch.long, device=obs.device)  # 1 = z^oa
        sel[:n_agents].fill_diagonal_(0)
        sel[n_agents] = 0
        pooled = self.self_attn.pool_sets(torch.stack([z_o, z_oa], dim=2), sel, alive)  # [M, N + 1, h]
        # A live agent i's set holds exactly the live agents, so its count equals the value set's count.
        out = self._heads(pooled, n[:, None])  # [M, N + 1, n_streams]
        value = out[:, n_agents]
        baseline = torch.where(alive[..., None], out[:, :n_agents], 0.0)
        return value.reshape(*batch, self.n_streams), baseline.reshape(*batch, n_agents, self.n_streams)
