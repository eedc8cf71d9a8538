"""A PettingZoo `ParallelEnv` over the simulator: one environment (`World(..., num_envs=1)`).

    from inducenav.envs.pettingzoo_env import parallel_env

    env = parallel_env("s3", spawn="random", seed=0)
    observations, infos = env.reset()
    while env.agents:
        actions = {agent: env.action_space(agent).sample(mask=...) for agent in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

Agents are `agent_0`, `agent_1`, ... (agent 0 is the scenario's target agent). Each observes a
flat float32 vector: the ray sensor `[n_rays, 5]` flattened row-major (ray, feature), then
goal (distance, angle) and status (on goal, inducer, inducee): 15 * 5 + 2 + 3 = 80 floats with
the default sensor (81 with `goal_angle_encoding="cos_sin"`, the angle as its cosine and sine).
Each acts with `MultiDiscrete([5, 3, 2])` (linear, rotation, voice reminder).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import logger, spaces
from pettingzoo import ParallelEnv

from inducenav.sim import ACTION_NVEC, VOICE_INDEX, Scenario, SimConfig, World
from inducenav.sim.config import resolve_config
from inducenav.sim.world import RAY_FEATURES, STATUS_FEATURES, goal_features

__all__ = ["InduceNavParallelEnv", "parallel_env"]

AgentID = str

#: `action_mask_format`: gymnasium's per-branch tuple (PettingZoo's API test), or one flat bool array.
ACTION_MASK_FORMATS = ("branches", "flat")

#: The no-op action given to agents missing from `step`'s dict.
NOOP_ACTION = (0, 0, 0)


class InduceNavParallelEnv(ParallelEnv):
    """The inducement navigation world as a PettingZoo parallel environment.

    Rewards: PettingZoo has no channel for a group reward, so each agent's reward is its
    individual reward plus the group reward of that step (the group penalty while not every
    agent is on its goal). The two parts are in `infos[agent]` as `"individual_reward"` and
    `"group_reward"`; MA-POCA-style learners should read them from there.

    Infos: every agent's info has `"action_mask"` in gymnasium's `MultiDiscrete` mask format, a
    tuple of one int8 array per branch (5, 3 and 2 entries), so that
    `env.action_space(agent).sample(mask=info["action_mask"])` (as PettingZoo's API test does)
    draws an allowed action; with `action_mask_format="flat"`, one bool array of the 10 entries
    (the TorchRL env's layout), which is what TorchRL's `PettingZooWrapper(env, use_mask=True)`
    reads. All entries are 1, except the voice-reminder choice (entry 1 of the third array) in
    the no-inducement ablation (`inducement.enabled: false`) and, with
    `inducement.mask_unavailable: true`, while a press would do nothing (cooldown, use limit,
    being an inducee); without that option a reminder pressed when unavailable does nothing.
    On the step an episode ends, each agent in that step's dicts also gets `"episode"`: the
    episode's statistics (`World.episode_stats`), scalars for per-episode entries (success,
    convergence time, crash counts, group return, ...) and the agent's own value for per-agent
    entries (arrival time, voice reminders used, path length, individual return, ...). The whole
    record, per-agent arrays included, is kept in `last_episode`.

    Episode ends: an agent that crashes gets `terminations[agent] = True` on its crash step and
    leaves `agents` (in `collision: penalize` mode nobody leaves); the episode is over when
    every agent has crashed. At the time limit (`round(episode_length / dt)` steps) every
    remaining agent gets `truncations[agent] = True` and `agents` becomes empty.

    Actions: a dict of array-likes of 3 integers (linear, rotation, voice reminder); agents
    missing from it take the no-op action (0, 0, 0), and actions for agents that already left
    are ignored.

    Seeding: `reset(seed=s)` reseeds the world's spawn generator (the world's only randomness,
    used by random spawns); the constructor's `seed` does the same for the first `reset()`.
    """

    metadata = {
        "name": "inducenav_v0",
        "render_modes": ["rgb_array"],
        "render_fps": 1.0 / SimConfig.default().dt,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: Scenario | str | Any = "s3",
        config: SimConfig | Mapping[str, Any] | None = None,
        *,
        seed: int | None = None,
        render_mode: str | None = None,
        action_mask_format: str = "branches",
        **overrides: Any,
    ) -> None:
        if action_mask_format not in ACTION_MASK_FORMATS:
            raise ValueError(f"action_mask_format={action_mask_format!r} is not allowed: one of {ACTION_MASK_FORMATS}")
        self.action_mask_format = action_mask_format
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r} is not supported: one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.config = resolve_config(config, **overrides)
        self.world = World(scenario, self.config, num_envs=1, seed=seed)
        # `World` resets itself on construction; reseed so that the first `reset()` draws the
        # same spawns as `reset(seed=seed)` would.
        self.world.seed(seed)
        self.scenario = self.world.scenario
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.config.dt}

        n = self.world.n_agents
        self.possible_agents: list[AgentID] = [f"agent_{i}" for i in range(n)]
        self.agents: list[AgentID] = []
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}

        n_rays = self.config.sensor.n_rays
        n_ray_floats = n_rays * RAY_FEATURES
        n_goal_floats = goal_features(self.config)
        low = np.zeros(n_ray_floats + n_goal_floats + STATUS_FEATURES, dtype=np.float32)
        high = np.ones_like(low)
        low[n_ray_floats + 1 : n_ray_floats + n_goal_floats] = -1.0  # the goal angle's floats
        self.observation_spaces = {
            agent: spaces.Box(low=low, high=high, dtype=np.float32) for agent in self.possible_agents
        }
        self.action_spaces = {agent: spaces.MultiDiscrete(ACTION_NVEC) for agent in self.possible_agents}
        mask = np.ones(sum(ACTION_NVEC), dtype=bool)
        if not self.config.inducement.enabled:
            mask[VOICE_INDEX] = False
        self._action_mask = mask
        self.last_episode: dict[str, np.ndarray] | None = None

    def _action_masks(self) -> list[tuple[np.ndarray, ...]] | list[np.ndarray]:
        """Every agent's mask as gymnasium's `MultiDiscrete.sample` takes it (int8 per branch), or flat."""
        masks = np.broadcast_to(self._action_mask, (self.world.n_agents, self._action_mask.size)).copy()
        if self.config.inducement.mask_unavailable:  # (never available with inducement off)
            masks[:, VOICE_INDEX] = self.world.voice_available()[0]
        if self.action_mask_format == "flat":
            return list(masks)
        return [tuple(np.split(m.astype(np.int8), np.cumsum(ACTION_NVEC)[:-1])) for m in masks]

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: AgentID) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: AgentID) -> spaces.MultiDiscrete:
        return self.action_spaces[agent]

    # ------------------------------------------------------------------ API
    def reset(
        self, seed: int | None = None, options: dict | None = None
    ) -> tuple[dict[AgentID, np.ndarray], dict[AgentID, dict]]:
        """Start a new episode; `seed` reseeds the world first. `options` is accepted and unused."""
        if seed is not None:
            self.world.seed(seed)
        obs = self._flat_observations(self.world.reset())
        self.agents = list(self.possible_agents)
        observations = {agent: obs[i] for i, agent in enumerate(self.agents)}
        masks = self._action_masks()
        infos = {agent: {"action_mask": masks[i]} for i, agent in enumerate(self.agents)}
        return observations, infos

    def step(self, actions: Mapping[AgentID, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Advance by `config.dt`; returns dicts over the agents that were active before the step."""
        if not self.agents:
            raise RuntimeError("step() with no active agents: the episode has ended (or never began); call reset()")
        batch = np.zeros((1, self.world.n_agents, len(ACTION_NVEC)), dtype=np.int64)
        batch[0, :] = NOOP_ACTION
        active = set(self.agents)
        for agent, action in actions.items():
            if agent not in self._index:
                raise KeyError(f"unknown agent {agent!r}; agents are {self.possible_agents}")
            if agent not in active:
                continue
            a = np.asarray(action)
            if a.shape != (len(ACTION_NVEC),) or not np.issubdtype(a.dtype, np.integer):
                raise ValueError(f"action of {agent!r} must be {len(ACTION_NVEC)} integers, got {action!r}")
            batch[0, self._index[agent]] = a
        result = self.world.step(batch)

        obs = self._flat_observations(result.observation)
        group_reward = float(result.group_reward[0])
        truncated = bool(result.truncated[0])
        episode = None
        if result.episodes is not None:
            self.last_episode = {k: v[0] for k, v in result.episodes.items() if k != "env_index"}
            episode = self.last_episode

        masks = self._action_masks()
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        for agent in self.agents:
            i = self._index[agent]
            individual = float(result.reward[0, i])
            observations[agent] = obs[i]
            rewards[agent] = individual + group_reward
            terminations[agent] = bool(result.agent_terminated[0, i])
            truncations[agent] = truncated and not terminations[agent]
            info = {
                "action_mask": masks[i],
                "individual_reward": individual,
                "group_reward": group_reward,
            }
            if episode is not None:
                info["episode"] = {k: (v[i] if np.ndim(v) else v).item() for k, v in episode.items()}
            infos[agent] = info
        self.agents = [a for a in self.agents if not (terminations[a] or truncations[a])]
        return observations, rewards, terminations, truncations, infos

    def render(self) -> np.ndarray | None:
        """An RGB frame `[H, W, 3]` of the world (with `render_mode="rgb_array"`)."""
        if self.render_mode is None:
            logger.warn("render() called without a render_mode; create the env with render_mode='rgb_array'")
            return None
        from inducenav.envs.render import render_frame

        return render_frame(self.world, 0)

    def close(self) -> None:
        pass

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _flat_observations(observation: Mapping[str, np.ndarray]) -> np.ndarray:
        """`[n_agents, obs_dim]` float32: rays flattened (ray, feature), then goal, then status."""
        rays = observation["rays"][0]
        return np.concatenate(
            [rays.reshape(rays.shape[0], -1), observation["goal"][0], observation["status"][0]], axis=-1
        ).astype(np.float32)


def parallel_env(
    scenario: Scenario | str | Any = "s3",
    config: SimConfig | Mapping[str, Any] | None = None,
    *,
    seed: int | None = None,
    render_mode: str | None = None,
    action_mask_format: str = "branches",
    **overrides: Any,
) -> InduceNavParallelEnv:
    """The PettingZoo parallel environment of `scenario` (name, YAML path, mapping or `Scenario`).

    `config` is a `SimConfig`, a mapping of nested overrides of the defaults, or None (the
    defaults); `**overrides` are nested overrides merged on top, e.g.
    `parallel_env("s1", spawn="random", inducement={"enabled": False})`.
    See `InduceNavParallelEnv` for rewards, infos and episode ends.
    """
    return InduceNavParallelEnv(
        scenario, config, seed=seed, render_mode=render_mode, action_mask_format=action_mask_format, **overrides
    )
