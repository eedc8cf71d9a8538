"""ML-Agents' layer initialisations (mlagents-poca.md 3.1), shared by every network here."""

from __future__ import annotations

import torch
from torch import nn


def kaiming_linear(in_features: int, out_features: int, gain: float = 1.0) -> nn.Linear:
    """`linear_layer(kernel_init=KaimingHeNormal, kernel_gain=gain)`: std gain/sqrt(fan_in), zero bias."""
    layer = nn.Linear(in_features, out_features)
    nn.init.kaiming_normal_(layer.weight, nonlinearity="linear")
    with torch.no_grad():
        layer.weight.mul_(gain)
    nn.init.zeros_(layer.bias)
    return layer


def normal_linear(in_features: int, out_features: int, std: float) -> nn.Linear:
    """`linear_layer(kernel_init=Normal, kernel_gain=std)`: W ~ N(0, std^2), zero bias."""
    layer = nn.Linear(in_features, out_features)
    nn.init.normal_(layer.weight, mean=0.0, std=std)
    nn.init.zeros_(layer.bias)
    return layer


def xavier_linear(in_features: int, out_features: int) -> nn.Linear:
    """`linear_layer` defaults: Xavier-uniform weight, zero bias."""
    layer = nn.Linear(in_features, out_features)
    nn.init.xavier_uniform_(layer.weight)
    nn.init.zeros_(layer.bias)
    return layer


def linear_encoder(in_features: int, num_layers: int, hidden_units: int, gain: float = 1.0) -> nn.Sequential:
    """`LinearEncoder`: `[Linear(in -> h), Swish] + (num_layers - 1) x [Linear(h -> h), Swish]`."""
    if num_layers < 1:
        raise ValueError(f"num_layers must be >= 1, got {num_layers}")
    layers: list[nn.Module] = []
    for i in range(num_layers):
        layers += [kaiming_linear(in_features if i == 0 else hidden_units, hidden_units, gain), nn.SiLU()]
    return nn.Sequential(*layers)


PRECISIONS = ("auto", "float32", "bfloat16")
RESOLVED_PRECISIONS = ("float32", "bfloat16")


def check_precision(precision: str) -> str:
    """A network's precision must be resolved (`resolve_precision`): `float32` or `bfloat16`."""
    if precision not in RESOLVED_PRECISIONS:
        raise ValueError(f"precision must be resolved to 'float32' or 'bfloat16', got {precision!r}")
    return precision


def resolve_precision(precision: str, device: torch.device | str = "cpu") -> str:
    """`auto` -> `bfloat16` where the hardware multiplies bfloat16 natively (CPUs with AVX512-BF16/AMX,
    CUDA GPUs that support it), else `float32`; the other values pass through, checked."""
    if precision not in PRECISIONS:
        raise ValueError(f"model.precision={precision!r} is not allowed: one of {PRECISIONS}")
    if precision != "auto":
        return precision
    device = torch.device(device)
    if device.type == "cuda":
        return "bfloat16" if torch.cuda.is_bf16_supported() else "float32"
    native = torch.backends.mkldnn.is_available() and torch.ops.mkldnn._is_mkldnn_bf16_supported()
    return "bfloat16" if native else "float32"


def mixed_precision(precision: str, device_type: str) -> torch.autocast:
    """The autocast context a network's forward runs in: with `bfloat16`, matrix products run in
    bfloat16 (one 2,560 x 256 x 768 product: 1,400 vs 101 GFLOP/s on this project's AMX CPU) while
    weights, optimiser state and normalisers stay float32, and the networks' outputs are cast to float32
    for the losses (after the heads' own bfloat16 products have rounded them). `float32`
    disables it. `precision` must be resolved (no `auto`)."""
    return torch.autocast(device_type, dtype=torch.bfloat16, enabled=check_precision(precision) == "bfloat16")
