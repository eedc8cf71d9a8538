"""Shared helpers: small hand-made scenarios whose geometry a test can compute by hand."""

from __future__ import annotations

import numpy as np
import pytest

from inducenav.sim import SimConfig, World


def room(agents, walls=(), name="test_room", region=None):
    """A 15 x 15 m scenario dict; `agents` is a list of ((x, y, heading_deg), (gx, gy))."""
    data = {
        "name": name,
        "n_agents": len(agents),
        "room": [15.0, 15.0],
        "walls": [list(w) for w in walls],
        "agents": [{"spawn": list(s), "goal": list(g)} for s, g in agents],
    }
    if region is not None:
        data["random_spawn"] = {"region": list(region)}
    return data


def make_world(agents, walls=(), num_envs=1, seed=0, **overrides) -> World:
    return World(room(agents, walls), SimConfig.default(**overrides), num_envs=num_envs, seed=seed)


def act(world: World, linear=0, rotation=0, induce=0) -> np.ndarray:
    """Actions [num_envs, n_agents, 3] from per-agent lists (or scalars)."""
    a = np.zeros((world.num_envs, world.n_agents, 3), dtype=np.int64)
    a[..., 0] = linear
    a[..., 1] = rotation
    a[..., 2] = induce
    return a


@pytest.fixture
def default_config() -> SimConfig:
    return SimConfig.default()
