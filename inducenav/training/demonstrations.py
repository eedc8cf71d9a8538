"""Demonstrations for behavioural cloning: a scripted demonstrator's choices at the states it visits.

`record_demonstrations` runs the demonstrator on the scenario's set spawn and keeps one sample per
live agent-step: the observation and action mask the policy would see, and the demonstrator's
choice. With `noise > 0` the environment executes, for each agent and step with that probability,
a random motion choice instead, while the sample keeps the demonstrator's own choice (noise
injection as in DART, Laskey et al. 2017): the demonstrations then also show how to get back on
course from the small slips a sampling policy makes.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from inducenav.envs.torchrl_env import InduceNavEnv
from inducenav.evaluation.scripted import DEMONSTRATORS
from inducenav.sim import ACTION_NVEC, SimConfig
from inducenav.sim.config import ConfigError


@dataclasses.dataclass
class Demonstrations:
    """Samples `[M, 1]` (one agent each; the `"agents"` layout the policy reads) and how the
    demonstrator's own episodes went."""

    samples: TensorDict
    episodes: int
    success_rate: float
    convergence_time: float
    dropped_masked: int  # samples whose demonstrated choice the mask forbade (left out)


def record_demonstrations(
    scenario,
    env_config: SimConfig,
    demonstrator: str,
    *,
    episodes: int,
    noise: float = 0.0,
    seed: int = 0,
    options: Mapping[str, Any] | None = None,
) -> Demonstrations:
    """`episodes` full-length episodes of `demonstrator` (a name in `DEMONSTRATORS`, built with the
    keyword `options` of its geometry) on the set spawn."""
    if demonstrator not in DEMONSTRATORS:
        raise ConfigError(f"imitation.demonstrator={demonstrator!r} is not allowed: one of {sorted(DEMONSTRATORS)}")
    options = dict(options or {})
    env = InduceNavEnv(scenario, env_config.replace(spawn="set"), num_envs=episodes, seed=seed)
    try:
        DEMONSTRATORS[demonstrator].check_options(options)
        policy = DEMONSTRATORS[demonstrator].build(env, **options)
    except ValueError as error:
        raise ConfigError(
            f"imitation.demonstrator={demonstrator!r} with imitation.options={options!r} cannot run: {error}"
        ) from error
    rng = np.random.default_rng(seed)
    keep: list[TensorDict] = []
    running = torch.ones(episodes, dtype=torch.bool)  # each environment records its first episode only
    success = torch.zeros(episodes, dtype=torch.bool)
    convergence = torch.zeros(episodes)
    td = env.reset()
    with torch.no_grad():
        while running.any():
            td = policy(td)
            shown = td.get(("agents", "action")).clone()
            alive = td.get(("agents", "alive")).squeeze(-1) & running[:, None]
            agents = td.get("agents")
            step = TensorDict(
                {"observation": agents.get("observation"), "action_mask": agents.get("action_mask"), "action": shown},
                batch_size=alive.shape,
            )
            keep.append(step[alive].clone())
            if noise > 0:
                slip = torch.from_numpy(rng.random(alive.shape) < noise)
                random_motion = torch.from_numpy(rng.integers(0, ACTION_NVEC[0], size=alive.shape))
                executed = shown.clone()
                executed[..., 0] = torch.where(slip, random_motion, shown[..., 0])
                td.set(("agents", "action"), executed)
            out, td = env.step_and_maybe_reset(td)
            ended = out.get(("next", "done")).reshape(-1) & running
            episode = out.get(("next", "episode"))
            success[ended] = episode.get("success").reshape(-1)[ended]
            convergence[ended] = episode.get("convergence_time").reshape(-1)[ended].float()
            running &= ~ended
    samples = torch.cat(keep)
    allowed = _allowed(samples)
    return Demonstrations(
        samples=TensorDict({"agents": samples[allowed].unsqueeze(-1)}, batch_size=[int(allowed.sum())]),
        episodes=episodes,
        success_rate=float(success.float().mean()),
        convergence_time=float(convergence.mean()),
        dropped_masked=int((~allowed).sum()),
    )


def _allowed(samples: TensorDict) -> torch.Tensor:
    """Whether each sample's demonstrated choice is allowed by its action mask (every branch)."""
    mask, action = samples.get("action_mask"), samples.get("action")
    offsets = torch.tensor(np.concatenate([[0], np.cumsum(ACTION_NVEC)[:-1]]))
    return torch.gather(mask, -1, action + offsets).all(-1)
