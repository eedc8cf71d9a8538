"""TorchRL and PettingZoo environments over the simulator, and rendering.

Imports are lazy, so `parallel_env` users do not pay for TorchRL and vice versa.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "InduceNavEnv": "inducenav.envs.torchrl_env",
    "parallel_env": "inducenav.envs.pettingzoo_env",
    "InduceNavParallelEnv": "inducenav.envs.pettingzoo_env",
    "render_frame": "inducenav.envs.render",
    "EpisodeRecorder": "inducenav.envs.render",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'inducenav.envs' has no attribute {name!r}")
