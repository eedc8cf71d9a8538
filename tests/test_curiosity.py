"""ICM (ML-Agents curiosity): shapes, learning, reward formula, masking, novelty."""

from __future__ import annotations

import math

import pytest
import torch

from inducenav.models.curiosity import ICM

OBS_DIM = 24
NVEC = (5, 3, 2)


def _shift_matrix(obs_dim: int = OBS_DIM, nvec=NVEC, seed: int = 123) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return torch.randn(sum(nvec), obs_dim, generator=g)


def _actions(shape, nvec=NVEC, gen=None) -> torch.Tensor:
    return torch.stack([torch.randint(0, n, tuple(shape), generator=gen) for n in nvec], dim=-1)


def _onehot(actions: torch.Tensor, nvec=NVEC) -> torch.Tensor:
    return torch.cat([torch.nn.functional.one_hot(actions[..., i], n).float() for i, n in enumerate(nvec)], dim=-1)


def _batch(shape, seed: int, obs_dim: int = OBS_DIM, nvec=NVEC):
    """Transitions where next_obs = obs + 0.1 * onehot(a) @ W: a deterministic function of (obs, action)."""
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(*shape, obs_dim, generator=g)
    actions = _actions(shape, nvec, g)
    next_obs = obs + 0.1 * _onehot(actions, nvec) @ _shift_matrix(obs_dim, nvec)
    return obs, next_obs, actions


def _train(icm: ICM, obs, next_obs, actions, mask=None, steps: int = 200, lr: float = 1e-3) -> list[float]:
    opt = torch.optim.Adam(icm.parameters(), lr=lr)
    if mask is None:
        mask = torch.ones(obs.shape[:-1], dtype=torch.bool)
    history = []
    for _ in range(steps):
        out = icm.loss(obs, next_obs, actions, mask)
        opt.zero_grad()
        out["loss"].backward()
        opt.step()
        icm.mark_updated()
        history.append(out["loss"].item())
    return history


def _inverse_accuracy(icm: ICM, obs, next_obs, actions) -> list[float]:
    with torch.no_grad():
        probs = icm.predict_action_probs(icm.encode(obs), icm.encode(next_obs))
    return [(p.argmax(-1) == actions[..., i]).float().mean().item() for i, p in enumerate(probs)]


def _hand_reward(icm: ICM, obs, next_obs, actions, strength: float) -> torch.Tensor:
    with torch.no_grad():
        phi, next_phi = icm.encode(obs), icm.encode(next_obs)
        pred = icm.forward_model(torch.cat([phi, _onehot(actions)], dim=-1))
        raw = 0.5 * ((next_phi - pred) ** 2).sum(-1)
    return strength * torch.minimum(raw, torch.full_like(raw, 1.0 / strength))


# ---------------------------------------------------------------------------------------------------------- shapes


@pytest.mark.parametrize("lead", [(7,), (3, 4, 2)])
def test_shapes_over_leading_dims(lead):
    torch.manual_seed(0)
    icm = ICM(OBS_DIM, NVEC, hidden_units=32, model_units=64)
    obs, next_obs, actions = _batch(lead, seed=1)
    mask = torch.ones(lead, dtype=torch.bool)

    assert icm.encode(obs).shape == (*lead, 32)
    assert icm.predict_next(icm.encode(obs), actions).shape == (*lead, 32)
    probs = icm.predict_action_probs(icm.encode(obs), icm.encode(next_obs))
    assert [p.shape for p in probs] == [(*lead, n) for n in NVEC]
    for p in probs:
        torch.testing.assert_close(p.sum(-1), torch.ones(lead))

    out = icm.loss(obs, next_obs, actions, mask)
    assert set(out) == {"loss", "forward_loss", "inverse_loss"}
    assert all(v.shape == () and torch.isfinite(v) for v in out.values())
    torch.testing.assert_close(out["loss"], 10.0 * (0.2 * out["forward_loss"] + 0.8 * out["inverse_loss"]))

    icm.mark_updated()
    assert icm.intrinsic_reward(obs, next_obs, actions, strength=0.1).shape == lead
    assert icm.intrinsic_reward(obs, next_obs, actions, strength=0.1, mask=mask).shape == lead


def test_flattening_matches_per_sample_evaluation():
    """[B, T, N] evaluation equals evaluating the flattened batch (no hidden cross-sample coupling)."""
    torch.manual_seed(0)
    icm = ICM(OBS_DIM, NVEC, hidden_units=32, model_units=64)
    icm.mark_updated()
    obs, next_obs, actions = _batch((3, 4, 2), seed=2)
    r = icm.intrinsic_reward(obs, next_obs, actions, strength=0.01)
    r_flat = icm.intrinsic_reward(obs.reshape(-1, OBS_DIM), next_obs.reshape(-1, OBS_DIM), actions.reshape(-1, 3), 0.01)
    torch.testing.assert_close(r.reshape(-1), r_flat)
    first = icm.intrinsic_reward(obs[1, 2, 1], next_obs[1, 2, 1], actions[1, 2, 1], 0.01)
    torch.testing.assert_close(first, r[1, 2, 1])


def test_parameter_count_and_state_dict():
    icm = ICM(80, (5, 3, 2))
    phi = 80 * 128 + 128 + 128 * 128 + 128
    fwd = (128 + 10) * 256 + 256 + 256 * 128 + 128
    inv = 256 * 256 + 256 + 256 * 10 + 10
    assert sum(p.numel() for p in icm.parameters()) == phi + fwd + inv == 163_722
    sd = icm.state_dict()
    assert sd["updates"].dtype == torch.int64 and sd["updates"].item() == 0
    icm.mark_updated()
    icm.mark_updated()
    other = ICM(80, (5, 3, 2))
    other.load_state_dict(icm.state_dict())
    assert other.updates.item() == 2


def test_init_like_mlagents():
    torch.manual_seed(0)
    icm = ICM(200, NVEC, hidden_units=256, model_units=512)
    first = icm.state_encoder[0]
    assert torch.all(first.bias == 0)
    assert first.weight.std().item() == pytest.approx(1.0 / math.sqrt(200), rel=0.05)
    for lin in (icm.forward_model[-1], icm.inverse_model[-1]):
        assert torch.all(lin.bias == 0)


# -------------------------------------------------------------------------------------------------------- learning


def test_loss_falls_and_inverse_model_beats_chance():
    torch.manual_seed(0)
    icm = ICM(OBS_DIM, NVEC)
    obs, next_obs, actions = _batch((256,), seed=3)
    acc_before = _inverse_accuracy(icm, obs, next_obs, actions)
    history = _train(icm, obs, next_obs, actions, steps=200)
    final = icm.loss(obs, next_obs, actions, torch.ones(256, dtype=torch.bool))
    assert final["loss"].item() <= 0.5 * history[0], (history[0], final["loss"].item())
    assert final["inverse_loss"].item() < 0.5 * sum(math.log(n) for n in NVEC)
    acc = _inverse_accuracy(icm, obs, next_obs, actions)
    for a, n in zip(acc, NVEC, strict=True):
        assert a > 1.0 / n + 0.2, (acc, acc_before)


# ---------------------------------------------------------------------------------------------------------- reward


def test_reward_zero_before_first_update_then_matches_formula():
    torch.manual_seed(0)
    icm = ICM(OBS_DIM, NVEC)
    obs, next_obs, actions = _batch((4, 16), seed=4)
    # Fresh network: raw errors are O(1)-O(10), so a large strength exercises the clip and a small one does not.
    for strength in (0.01, 0.5, 2.0):
        r = icm.intrinsic_reward(obs, next_obs, actions, strength)
        assert torch.equal(r, torch.zeros(4, 16))
    icm.mark_updated()
    clipped_any = False
    for strength in (0.01, 0.5, 2.0):
        r = icm.intrinsic_reward(obs, next_obs, actions, strength)
        assert not r.requires_grad
        assert torch.all(r >= 0) and torch.all(r <= 1.0 + 1e-6)
        torch.testing.assert_close(r, _hand_reward(icm, obs, next_obs, actions, strength))
        clipped_any |= bool((r == 1.0).any())
    assert clipped_any
    with pytest.raises(ValueError):
        icm.intrinsic_reward(obs, next_obs, actions, 0.0)


def test_masked_nan_samples_are_ignored():
    torch.manual_seed(0)
    icm = ICM(OBS_DIM, NVEC, hidden_units=32, model_units=64)
    obs, next_obs, actions = _batch((6, 5), seed=5)
    mask = torch.rand(6, 5, generator=torch.Generator().manual_seed(6)) < 0.6
    mask[0, 0], mask[0, 1] = True, False
    bad_obs, bad_next, bad_act = obs.clone(), next_obs.clone(), actions.clone()
    bad_obs[~mask] = float("nan")
    bad_next[~mask] = float("nan")
    bad_act[~mask] = -1  # invalid action index too

    out = icm.loss(bad_obs, bad_next, bad_act, mask)
    ref = icm.loss(obs[mask], next_obs[mask], actions[mask], torch.ones(int(mask.sum()), dtype=torch.bool))
    for k in out:
        assert torch.isfinite(out[k])
        torch.testing.assert_close(out[k], ref[k])
    # Gradients stay finite too.
    out["loss"].backward()
    assert all(torch.isfinite(p.grad).all() for p in icm.parameters() if p.grad is not None)

    icm.mark_updated()
    r = icm.intrinsic_reward(bad_obs, bad_next, bad_act, 0.05, mask=mask)
    assert torch.isfinite(r).all()
    assert torch.all(r[~mask] == 0)
    torch.testing.assert_close(r[mask], icm.intrinsic_reward(obs[mask], next_obs[mask], actions[mask], 0.05))

    # No live sample: zero loss, no NaN.
    none = icm.loss(bad_obs, bad_next, bad_act, torch.zeros(6, 5, dtype=torch.bool))
    assert all(v.item() == 0 for v in none.values())


def test_learned_transitions_are_less_curious_than_novel_ones():
    torch.manual_seed(0)
    icm = ICM(OBS_DIM, NVEC)
    obs_a, next_a, act_a = _batch((256,), seed=7)
    _train(icm, obs_a, next_a, act_a, steps=300)
    g = torch.Generator().manual_seed(8)
    obs_b = torch.randn(256, OBS_DIM, generator=g)
    next_b = torch.randn(256, OBS_DIM, generator=g)
    act_b = _actions((256,), gen=g)
    strength = 1e-3  # no clipping
    r_a = icm.intrinsic_reward(obs_a, next_a, act_a, strength)
    r_b = icm.intrinsic_reward(obs_b, next_b, act_b, strength)
    assert r_a.mean().item() < 0.5 * r_b.mean().item(), (r_a.mean().item(), r_b.mean().item())


def test_a_goal_conditioned_encoder_reads_the_goal_through_its_generated_layer():
    """With `conditioning="hyper"` φ depends on the goal even when the plain layer cannot see it (its input
    weights on the goal zeroed); without conditioning the same zeroing makes φ blind to the goal."""
    goal = slice(20, 22)
    obs = torch.randn(6, OBS_DIM, generator=torch.Generator().manual_seed(3))
    moved = obs.clone()
    moved[:, goal] += 1.0
    for conditioning in ("hyper", "none"):
        torch.manual_seed(0)
        icm = ICM(OBS_DIM, NVEC, hidden_units=16, num_layers=2, conditioning=conditioning, goal_slice=goal)
        first = icm.state_encoder.body[0] if conditioning == "hyper" else icm.state_encoder[0]
        with torch.no_grad():
            first.weight[:, goal] = 0.0
            changed = not torch.allclose(icm.encode(obs), icm.encode(moved))
        assert changed == (conditioning == "hyper")


def test_a_one_layer_goal_conditioned_encoder_is_the_generated_layer_alone():
    """`num_layers=1`: no plain layer before the generated one, which then reads the observation itself."""
    icm = ICM(OBS_DIM, NVEC, hidden_units=16, num_layers=1, conditioning="hyper", goal_slice=slice(20, 22))
    assert isinstance(icm.state_encoder.body, torch.nn.Identity)
    assert icm.state_encoder.hyper.in_features == OBS_DIM
    phi = icm.encode(torch.randn(4, 3, OBS_DIM))
    assert phi.shape == (4, 3, 16) and torch.isfinite(phi).all()


def test_goal_conditioning_needs_the_goal_and_a_known_name():
    with pytest.raises(ValueError, match="needs the goal's slice"):
        ICM(OBS_DIM, NVEC, conditioning="hyper")
    with pytest.raises(ValueError, match=r"curiosity.conditioning='film' is not allowed: one of \('none', 'hyper'\)"):
        ICM(OBS_DIM, NVEC, conditioning="film", goal_slice=slice(0, 2))
