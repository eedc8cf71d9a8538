"""bfloat16 matmuls (`model.precision`): float32 outputs, close to the float32 networks, checked config."""

import pytest
import torch

from inducenav.models.actor import ActorNetwork
from inducenav.models.critic import POCACritic
from inducenav.models.curiosity import ICM
from inducenav.models.layers import mixed_precision, resolve_precision
from inducenav.models.value import POCAValueModel
from inducenav.sim import ACTION_NVEC, ConfigError
from inducenav.training.config import model_config

OBS_DIM, GOAL = 80, slice(75, 77)


def observation(batch, n=5, seed=0):
    g = torch.Generator().manual_seed(seed)
    return {
        "rays": torch.rand(batch, n, 15, 5, generator=g),
        "goal": torch.rand(batch, n, 2, generator=g) * 2 - 1,
        "status": torch.rand(batch, n, 3, generator=g),
    }


def test_resolve_precision():
    assert resolve_precision("float32") == "float32"
    assert resolve_precision("bfloat16") == "bfloat16"
    assert resolve_precision("auto") in ("float32", "bfloat16")
    with pytest.raises(ValueError, match="model.precision='half'"):
        resolve_precision("half")
    with pytest.raises(ValueError, match="resolved"):
        mixed_precision("auto", "cpu")


def test_bad_precision_in_config_names_the_key():
    with pytest.raises(ConfigError, match=r"model.precision='fp8'.*auto"):
        model_config(precision="fp8")


def _pair(make):
    torch.manual_seed(0)
    full = make("float32")
    torch.manual_seed(0)
    half = make("bfloat16")
    half.load_state_dict(full.state_dict())
    return full, half


def test_actor_in_bfloat16_gives_float32_logits_close_to_float32():
    full, half = _pair(lambda p: ActorNetwork(OBS_DIM, GOAL, ACTION_NVEC, hidden_units=256, num_layers=3, precision=p))
    o = observation(64)
    mask = torch.ones(64, 5, sum(ACTION_NVEC), dtype=torch.bool)
    a, b = full(o["rays"], o["goal"], o["status"], mask), half(o["rays"], o["goal"], o["status"], mask)
    assert b.dtype == torch.float32
    assert not torch.equal(a, b)  # the bfloat16 path really ran
    torch.testing.assert_close(b, a, atol=0.02 * a.abs().max().item() + 1e-3, rtol=0.05)
    b.sum().backward()
    assert all(p.grad is not None and p.grad.dtype == torch.float32 for p in half.parameters())


def test_value_model_in_bfloat16_is_close_and_ignores_dead_slots():
    def make(p):
        return POCAValueModel(POCACritic(OBS_DIM, ACTION_NVEC, 2, hidden_units=256, num_layers=3), OBS_DIM, precision=p)

    full, half = _pair(make)
    o = observation(32, seed=1)
    actions = torch.stack([torch.randint(0, n, (32, 5)) for n in ACTION_NVEC], dim=-1)
    alive = torch.rand(32, 5, generator=torch.Generator().manual_seed(2)) > 0.3
    o["rays"][~alive] = float("nan")
    (v_full, b_full), (v_half, b_half) = full(o, actions, alive), half(o, actions, alive)
    assert v_half.dtype == b_half.dtype == torch.float32
    assert torch.isfinite(v_half).all() and torch.isfinite(b_half).all()
    scale = v_full.abs().max().item() + 1e-3
    torch.testing.assert_close(v_half, v_full, atol=0.05 * scale, rtol=0.05)
    torch.testing.assert_close(b_half, b_full, atol=0.05 * scale, rtol=0.05)
    torch.testing.assert_close(half.value(o, alive), v_half, atol=1e-2 * scale, rtol=1e-2)


def test_icm_in_bfloat16_loss_is_close_to_float32():
    full, half = _pair(lambda p: ICM(OBS_DIM, ACTION_NVEC, precision=p))
    g = torch.Generator().manual_seed(3)
    obs, nxt = torch.randn(256, OBS_DIM, generator=g), torch.randn(256, OBS_DIM, generator=g)
    actions = torch.stack([torch.randint(0, n, (256,), generator=g) for n in ACTION_NVEC], dim=-1)
    a, b = full.loss(obs, nxt, actions), half.loss(obs, nxt, actions)
    for key in ("loss", "forward_loss", "inverse_loss"):
        assert b[key].dtype == torch.float32
        torch.testing.assert_close(b[key], a[key], rtol=0.02, atol=1e-3)
