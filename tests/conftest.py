"""Shared helpers: small hand-made scenarios whose geometry a test can compute by hand, and the
benchmark scripts (not a package) loaded as modules."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType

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


BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(scope="session")
def load_benchmark() -> Iterator[Callable[[str], ModuleType]]:
    """`load_benchmark("call_timing")` imports `benchmarks/call_timing.py` once per session, registered
    in `sys.modules` under its name (where its dataclasses look their annotations up); removed after."""
    loaded: dict[str, ModuleType] = {}

    def load(name: str) -> ModuleType:
        if name not in loaded:
            spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            spec.loader.exec_module(module)
            loaded[name] = module
        return loaded[name]

    yield load
    for name in loaded:
        sys.modules.pop(name, None)
