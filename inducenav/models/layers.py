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
