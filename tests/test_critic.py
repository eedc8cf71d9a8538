"""POCACritic / ResidualSelfAttention: shapes, set semantics (permutation, dead agents), counterfactual
structure of the baselines, gradients, the agent-count buffer, and the attention formula itself."""

from __future__ import annotations

import math

import pytest
import torch

from inducenav.models.critic import POCACritic, ResidualSelfAttention

OBS_DIM, NVEC, H = 7, (5, 3, 2), 32


def make_critic(n_streams: int = 2, count_feature: bool = True, seed: int = 0, **kw) -> POCACritic:
    torch.manual_seed(seed)
    critic = POCACritic(OBS_DIM, NVEC, n_streams, hidden_units=H, count_feature=count_feature, **kw)
    # The T-Fixup init is tiny; enlarge the weights so that the tests below discriminate clearly.
    with torch.no_grad():
        for p in critic.parameters():
            p.add_(torch.randn_like(p) * 0.3)
    return critic.double()


def make_inputs(batch=(4,), n=5, seed=1, p_alive=0.7):
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(*batch, n, OBS_DIM, generator=g, dtype=torch.float64)
    actions = torch.stack([torch.randint(0, k, (*batch, n), generator=g) for k in NVEC], dim=-1)
    alive = torch.rand(*batch, n, generator=g) < p_alive
    return obs, actions, alive


def reference(critic: POCACritic, obs, actions, alive):
    """Per group, per agent, with explicit Python loops: the sets are built from the live agents only
    (dead agents are *dropped*, not masked), exactly as in the paper's equations."""
    obs, actions, alive = (
        obs.reshape(-1, *obs.shape[-2:]),
        actions.reshape(-1, *actions.shape[-2:]),
        alive.flatten(0, -2),
    )
    values, baselines = [], []
    for o, a, al in zip(obs, actions, alive, strict=True):
        live = al.nonzero().flatten().tolist()
        onehot = torch.cat([torch.nn.functional.one_hot(a[:, b], k).to(o.dtype) for b, k in enumerate(NVEC)], dim=-1)
        g = critic.obs_encoder(o)
        f = critic.obs_action_encoder(torch.cat([o, onehot], dim=-1))

        def q(z):
            pooled = critic.self_attn(z[None], torch.ones(1, z.shape[0], dtype=torch.bool))
            x = critic.linear_encoder(pooled)[0]
            if critic.count_feature:
                x = torch.cat([x, (2 * z.shape[0] / critic.n_max - 1).reshape(1).to(x.dtype)])
            return torch.cat([head(x) for head in critic.value_heads])

        values.append(q(g[live]) if live else None)
        row = []
        for i in range(o.shape[0]):
            if i in live:
                row.append(q(torch.stack([g[i]] + [f[j] for j in live if j != i])))
            else:
                row.append(torch.zeros(critic.n_streams, dtype=o.dtype))
        baselines.append(torch.stack(row))
    return values, torch.stack(baselines)


@pytest.mark.parametrize("n_streams", [1, 2])
@pytest.mark.parametrize("batch", [(), (3, 4)])
def test_shapes(n_streams, batch):
    critic = make_critic(n_streams)
    obs, actions, alive = make_inputs(batch)
    value, baseline = critic(obs, actions, alive)
    assert value.shape == (*batch, n_streams)
    assert baseline.shape == (*batch, 5, n_streams)
    assert critic.value(obs, alive).shape == (*batch, n_streams)
    torch.testing.assert_close(critic.value(obs, alive), value)
    assert torch.all(baseline[~alive] == 0)


@pytest.mark.parametrize("count_feature", [True, False])
def test_matches_loop_reference_with_dead_agents_dropped(count_feature):
    critic = make_critic(count_feature=count_feature)
    obs, actions, alive = make_inputs((6,), p_alive=0.6)
    alive[0] = True  # a full group, and a few partial ones
    critic(obs, actions, alive)  # settle n_max first, so the reference sees the same n_max
    value, baseline = critic(obs, actions, alive)
    ref_values, ref_baselines = reference(critic, obs, actions, alive)
    for v, rv in zip(value, ref_values, strict=True):
        if rv is not None:
            torch.testing.assert_close(v, rv, atol=1e-10, rtol=1e-9)
    torch.testing.assert_close(baseline, ref_baselines, atol=1e-10, rtol=1e-9)


def test_permutation_invariance():
    critic = make_critic()
    obs, actions, alive = make_inputs((8,))
    value, baseline = critic(obs, actions, alive)
    perm = torch.tensor([3, 0, 4, 1, 2])
    value_p, baseline_p = critic(obs[:, perm], actions[:, perm], alive[:, perm])
    torch.testing.assert_close(value_p, value, atol=1e-5, rtol=0)
    torch.testing.assert_close(baseline_p, baseline[:, perm], atol=1e-5, rtol=0)


@pytest.mark.parametrize("garbage", [math.nan, math.inf, -math.inf, 1e9])
def test_garbage_in_dead_slots_changes_nothing(garbage):
    critic = make_critic()
    obs, actions, alive = make_inputs((5,))
    alive[:, 1] = False
    alive[:, 0] = True
    value, baseline = critic(obs, actions, alive)
    obs_g, actions_g = obs.clone(), actions.clone()
    obs_g[~alive] = garbage
    actions_g[~alive] = torch.tensor([k - 1 for k in NVEC])  # any valid index
    obs_g.requires_grad_(True)
    value_g, baseline_g = critic(obs_g, actions_g, alive)
    assert torch.isfinite(value_g).all() and torch.isfinite(baseline_g).all()
    assert torch.equal(value_g, value)
    assert torch.equal(baseline_g, baseline)
    assert torch.all(baseline_g[~alive] == 0)
    assert torch.equal(critic.value(obs_g, alive), critic.value(obs, alive))
    # Gradients stay finite too (torch.where, not a product, keeps the NaN out of the backward pass).
    (value_g.sum() + baseline_g.sum()).backward()
    assert torch.isfinite(obs_g.grad).all() and torch.all(obs_g.grad[~alive] == 0)
    assert all(torch.isfinite(p.grad).all() for p in critic.parameters())


def test_all_dead_group_is_finite():
    critic = make_critic()
    obs, actions, _ = make_inputs((2,))
    alive = torch.zeros(2, 5, dtype=torch.bool)
    obs[0] = math.nan
    value, baseline = critic(obs, actions, alive)
    assert torch.isfinite(value).all()
    assert torch.all(baseline == 0)


@pytest.mark.parametrize("count_feature", [True, False])
def test_lone_agent_baseline_equals_value(count_feature):
    critic = make_critic(count_feature=count_feature)
    obs, actions, _ = make_inputs((5,))
    alive = torch.zeros(5, 5, dtype=torch.bool)
    alive[torch.arange(5), torch.tensor([0, 3, 4, 2, 1])] = True
    critic(obs, actions, torch.ones_like(alive))  # n_max = 5, so a lone agent's count feature is 2/5 - 1
    value, baseline = critic(obs, actions, alive)
    torch.testing.assert_close(baseline[alive], value, atol=1e-6, rtol=0)
    # In float32 too, the precision the training loop runs at.
    critic = critic.float()
    value, baseline = critic(obs.float(), actions, alive)
    torch.testing.assert_close(baseline[alive], value, atol=1e-6, rtol=0)


def test_counterfactual_structure():
    """B_i ignores a_i but not a_j (j live, j != i); V ignores every action."""
    critic = make_critic()
    obs, actions, _ = make_inputs((3,))
    alive = torch.tensor([True, True, True, False, True]).expand(3, 5)
    value, baseline = critic(obs, actions, alive)
    i = 2
    changed = actions.clone()
    changed[:, i] = (changed[:, i] + 1) % torch.tensor(NVEC)
    value_c, baseline_c = critic(obs, changed, alive)
    assert torch.equal(value_c, value)
    torch.testing.assert_close(baseline_c[:, i], baseline[:, i], atol=1e-12, rtol=0)
    others = [j for j in range(5) if j != i and alive[0, j]]
    assert (baseline_c[:, others] - baseline[:, others]).abs().amin() > 1e-6
    # A dead agent's action affects nobody.
    dead = actions.clone()
    dead[:, 3] = 0
    assert torch.equal(critic(obs, dead, alive)[1], baseline)
    # Each action branch matters (the one-hot is per branch).
    for b in range(len(NVEC)):
        changed = actions.clone()
        changed[:, i, b] = (changed[:, i, b] + 1) % NVEC[b]
        assert (critic(obs, changed, alive)[1][:, 0] - baseline[:, 0]).abs().amin() > 1e-6


def test_gradients_reach_every_parameter():
    critic = make_critic().float()
    obs, actions, alive = make_inputs((4,))
    alive[:, :2] = True
    value, baseline = critic(obs.float(), actions, alive)
    (value.square().sum() + baseline.square().sum()).backward()
    for name, p in critic.named_parameters():
        assert p.grad is not None, name
        assert p.grad.abs().sum() > 0, name
    # Value alone trains obs_encoder but not obs_action_encoder; baselines alone train both.
    critic.zero_grad(set_to_none=True)
    critic.value(obs.float(), alive).sum().backward()
    assert critic.obs_action_encoder[0].weight.grad is None
    assert critic.obs_encoder[0].weight.grad.abs().sum() > 0


def test_n_max_buffer_grows_and_is_saved():
    critic = make_critic()
    assert critic.n_max.item() == 1 and not critic.n_max.requires_grad
    assert "n_max" in critic.state_dict() and "n_max" not in dict(critic.named_parameters())
    obs, actions, _ = make_inputs((3,), n=6)
    alive = torch.zeros(3, 6, dtype=torch.bool)
    alive[0, :2] = True
    critic(obs, actions, alive)
    assert critic.n_max.item() == 2
    alive[1, :4] = True
    critic.eval()
    with torch.no_grad():
        critic(obs, actions, alive)
    assert critic.n_max.item() == 4
    alive[1] = False
    alive[2, :3] = True
    critic.train()
    critic(obs, actions, alive)  # max live count 3 < 4: no shrink
    assert critic.n_max.item() == 4
    alive[2] = True
    with torch.inference_mode():
        critic.value(obs, alive)
    assert critic.n_max.item() == 6
    restored = POCACritic(OBS_DIM, NVEC, 2, hidden_units=H).double()
    restored.load_state_dict(critic.state_dict())
    assert restored.n_max.item() == 6


def test_count_feature_value():
    """The count feature 2n/n_max - 1 reaches the heads: +1 for a full group, 2/n_max - 1 for one agent."""
    critic = make_critic()
    obs, actions, _ = make_inputs((2,), n=4)
    alive = torch.tensor([[True] * 4, [True, False, False, False]])
    seen = []
    hook = critic.value_heads[0].register_forward_hook(lambda mod, args, out: seen.append(args[0][..., -1].clone()))
    critic.value(obs, alive)
    hook.remove()
    torch.testing.assert_close(seen[0], torch.tensor([1.0, 2 / 4 - 1], dtype=torch.float64))


def test_init_scales():
    torch.manual_seed(0)
    h = 256
    critic = POCACritic(80, NVEC, 2, hidden_units=h)
    target = math.sqrt(0.125 / h)
    for mod in [critic.obs_encoder[0], critic.obs_action_encoder[0], *critic.self_attn.children()]:
        assert abs(mod.weight.std().item() / target - 1) < 0.02
        assert torch.all(mod.bias == 0)
    for mod in critic.linear_encoder[::2]:
        assert abs(mod.weight.std().item() / (math.sqrt(0.125) / h) - 1) < 0.02
    for head in critic.value_heads:
        assert head.weight.shape == (1, h + 1)
        assert head.weight.abs().max() <= math.sqrt(6 / (h + 2))


def test_rsa_matches_hand_written_formula():
    """ResidualSelfAttention against the formulas of mlagents-poca.md 3.3 step 4, written out with loops:
    scores divided by sqrt(h), the full width, NOT sqrt(h / heads)."""
    torch.manual_seed(0)
    h, heads, n = 8, 4, 3
    d = h // heads
    rsa = ResidualSelfAttention(h, heads).double()
    with torch.no_grad():
        for p in rsa.parameters():
            p.copy_(torch.randn_like(p))  # large weights, so the scale matters a lot
    z = torch.randn(n, h, dtype=torch.float64) * 2
    mask = torch.tensor([True, False, True])

    def ln(x):
        mu = sum(x) / len(x)
        var = sum((xi - mu) ** 2 for xi in x) / len(x)
        return [(xi - mu) / math.sqrt(var + 1e-5) for xi in x]

    def lin(layer, x):
        w, b = layer.weight.tolist(), layer.bias.tolist()
        return [sum(w[r][c] * x[c] for c in range(len(x))) + b[r] for r in range(len(w))]

    def expected(scale):
        u = [ln(z[e].tolist()) for e in range(n)]
        q, k, v = ([lin(fc, u[e]) for e in range(n)] for fc in (rsa.fc_q, rsa.fc_k, rsa.fc_v))
        out = []
        for e in range(n):
            att = []
            for hd in range(heads):
                sl = slice(hd * d, (hd + 1) * d)
                s = [sum(a * b for a, b in zip(q[e][sl], k[j][sl], strict=True)) / scale for j in range(n)]
                s = [s[j] if mask[j] else -1e6 for j in range(n)]
                mx = max(s)
                w = [math.exp(sj - mx) for sj in s]
                w = [wj / sum(w) for wj in w]
                att += [sum(w[j] * v[j][sl][c] for j in range(n)) for c in range(d)]
            o = lin(rsa.fc_out, att)
            out.append(ln([o[c] + u[e][c] for c in range(h)]))
        live = [e for e in range(n) if mask[e]]
        return torch.tensor([sum(out[e][c] for e in live) / (len(live) + 1e-7) for c in range(h)], dtype=torch.float64)

    got = rsa(z[None], mask[None])[0]
    torch.testing.assert_close(got, expected(math.sqrt(h)), atol=1e-9, rtol=1e-9)
    assert (got - expected(math.sqrt(d))).abs().max() > 1e-3  # the head-width scale gives a different answer
    # Masked entity content is irrelevant; a fully masked set pools to 0 without NaN.
    z2 = z.clone()
    z2[1] = 1e9
    torch.testing.assert_close(rsa(z2[None], mask[None])[0], got, atol=1e-9, rtol=1e-9)
    empty = rsa(z[None], torch.zeros(1, n, dtype=torch.bool))
    assert torch.equal(empty, torch.zeros(1, h, dtype=torch.float64))


@pytest.mark.parametrize("n_sets,n_emb", [(6, 2), (3, 3), (1, 2), (4, 1)])
def test_pool_sets_matches_explicitly_built_sets(n_sets, n_emb):
    """`pool_sets` (sets never materialised; two code paths, S > C and S <= C) against building every set
    and running the plain block on it, with partial and empty masks."""
    torch.manual_seed(0)
    h, n, batch = 16, 5, (3, 2)
    rsa = ResidualSelfAttention(h, 4).double()
    with torch.no_grad():
        for p in rsa.parameters():
            p.copy_(torch.randn_like(p))
    z = torch.randn(*batch, n, n_emb, h, dtype=torch.float64) * 2
    sel = torch.randint(0, n_emb, (n_sets, n))
    mask = torch.rand(*batch, n) < 0.6
    mask[0, 0] = False  # an empty set
    mask[0, 1] = True  # a full one
    got = rsa.pool_sets(z, sel, mask)
    assert got.shape == (*batch, n_sets, h)
    for s in range(n_sets):
        z_s = z[..., torch.arange(n), sel[s], :]  # [*batch, N, h]: entity a as embedding sel[s, a]
        torch.testing.assert_close(got[..., s, :], rsa(z_s, mask), atol=1e-10, rtol=1e-9)
    assert torch.equal(got[0, 0], torch.zeros(n_sets, h, dtype=torch.float64))


def test_float32_matches_float64():
    """The training precision: value, baselines and every gradient within float32 round-off of float64."""
    critic64 = make_critic()
    critic32 = make_critic().float()
    obs, actions, alive = make_inputs((16,), p_alive=0.7)
    alive[0] = False
    out64 = critic64(obs, actions, alive)
    out32 = critic32(obs.float(), actions, alive)
    for a, b in zip(out32, out64, strict=True):
        torch.testing.assert_close(a.double(), b, atol=1e-4, rtol=1e-4)
    (out64[0].square().sum() + out64[1].square().sum()).backward()
    (out32[0].square().sum() + out32[1].square().sum()).backward()
    for (name, p32), p64 in zip(critic32.named_parameters(), critic64.parameters(), strict=True):
        scale = p64.grad.abs().max().item()
        if name == "self_attn.fc_k.bias":  # exactly 0 in exact arithmetic (softmax is shift-invariant): noise
            continue
        torch.testing.assert_close(p32.grad.double(), p64.grad, atol=1e-4 * scale, rtol=0, msg=name)
