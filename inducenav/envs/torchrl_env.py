"""`InduceNavEnv`: the batched simulator as a TorchRL `EnvBase`.

One instance holds `num_envs` environments (`batch_size=[num_envs]`) with an `"agents"` group
of shape `[num_envs, n_agents]`, the keys of DESIGN.md. Tensors are made from the simulator's
NumPy arrays with `torch.from_numpy` (no copy on the CPU) and cross to `device` once per step.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, MultiCategorical, Unbounded
from torchrl.envs import EnvBase

from inducenav.sim import ACTION_NVEC, VOICE_INDEX, SimConfig, World
from inducenav.sim.config import resolve_config
from inducenav.sim.world import RAY_FEATURES, STATUS_FEATURES, goal_features

#: Per-episode statistics (one value per environment) under the root `"episode"` key.
EPISODE_KEYS = {
    "success": torch.bool,
    "convergence_time": torch.float32,
    "episode_time": torch.float32,
    "crashes_wall": torch.int64,
    "crashes_agent": torch.int64,
    "group_return": torch.float32,
}
#: Per-agent statistics under `("agents", "episode")`.
AGENT_EPISODE_KEYS = {
    "arrived": torch.bool,
    "arrival_time": torch.float32,
    "crashed": torch.bool,
    "voice_reminders": torch.int64,
    "inducer_events": torch.int64,
    "inducer_successes": torch.int64,
    "inducee_events": torch.int64,
    "inducee_successes": torch.int64,
    "path_length": torch.float32,
    "return": torch.float32,
}


class InduceNavEnv(EnvBase):
    """`num_envs` environments of one scenario, stepped together.

    Args:
        scenario: a packaged name (`"s3"`), a YAML path, a mapping or a `Scenario`.
        config: a `SimConfig`, a mapping of overrides of `conf/env/default.yaml`, or None.
        num_envs: environments in the batch.
        seed: seed of the spawn generator (also settable with `set_seed`). The world spawns its first
            episodes from it as it is built, so the first `reset()` here draws the generator's second
            spawns, where `set_seed(seed)` then `reset()` draws its first (every run in `results/` was
            made this way, so it is kept; `InduceNavParallelEnv` reseeds after building instead).
        device: where the tensors live; the simulator itself runs on the CPU in NumPy.
        render_mode: `"rgb_array"` to enable `render()`; None costs nothing.
        **overrides: nested config overrides, e.g. `spawn="random"`, `inducement={"enabled": False}`.

    With inducement disabled (the *no-inducement* ablation) the voice choice is masked in
    `("agents", "action_mask")` and in the action spec, with the same shapes as with
    inducement, so networks and checkpoints fit both variants.
    """

    batch_locked = True

    def __init__(
        self,
        scenario: Any = "s3",
        config: SimConfig | Mapping[str, Any] | None = None,
        *,
        num_envs: int = 1,
        seed: int | None = None,
        device: torch.device | str = "cpu",
        render_mode: str | None = None,
        **overrides: Any,
    ) -> None:
        sim_config = resolve_config(config, **overrides)
        self.world = World(scenario, sim_config, num_envs=num_envs, seed=seed)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r} is not supported; use None or 'rgb_array'")
        self.render_mode = render_mode
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.sim_config = sim_config
        self.n_agents = self.world.n_agents
        self._action_mask = self._make_action_mask()
        self._last: TensorDictBase | None = None
        self._continue_on_reset = False  # set by `load_world_state`
        self._make_specs()

    # ------------------------------------------------------------------ specs
    def _make_action_mask(self) -> torch.Tensor:
        mask = torch.ones(self.batch_size[0], self.n_agents, sum(ACTION_NVEC), dtype=torch.bool)
        if not self.sim_config.inducement.enabled:
            mask[..., VOICE_INDEX] = False
        return mask

    def _current_action_mask(self) -> torch.Tensor:
        """This step's mask: the static one, with the voice choice masked where a press would do
        nothing when `inducement.mask_unavailable` is set."""
        mask = self._action_mask.clone()
        if self.sim_config.inducement.mask_unavailable:  # (never available with inducement off)
            mask[..., VOICE_INDEX] = torch.from_numpy(self.world.voice_available())
        return mask

    def _make_specs(self) -> None:
        B, N = self.batch_size[0], self.n_agents
        R = self.sim_config.sensor.n_rays
        dev = self.device
        agents = (B, N)

        def flag(*shape):
            return Categorical(2, shape=torch.Size(shape), dtype=torch.bool, device=dev)

        G = goal_features(self.sim_config)
        goal_low = torch.full((G,), -1.0)
        goal_low[0] = 0.0  # distance / room diagonal; the angle's floats are in [-1, 1]
        observation = Composite(
            rays=Bounded(0.0, 1.0, shape=(B, N, R, RAY_FEATURES), dtype=torch.float32, device=dev),
            goal=Bounded(
                goal_low.expand(B, N, G),
                torch.ones(G).expand(B, N, G),
                shape=(B, N, G),
                dtype=torch.float32,
                device=dev,
            ),
            status=Bounded(0.0, 1.0, shape=(B, N, STATUS_FEATURES), dtype=torch.float32, device=dev),
            shape=agents,
            device=dev,
        )

        def stats(keys, shape):
            return Composite(
                {
                    k: flag(*shape) if dtype is torch.bool else Unbounded(shape=shape, dtype=dtype, device=dev)
                    for k, dtype in keys.items()
                },
                shape=shape,
                device=dev,
            )

        self.observation_spec = Composite(
            agents=Composite(
                observation=observation,
                action_mask=flag(B, N, sum(ACTION_NVEC)),
                alive=flag(B, N, 1),
                episode=stats(AGENT_EPISODE_KEYS, agents),
                shape=agents,
                device=dev,
            ),
            episode=stats(EPISODE_KEYS, (B,)),
            shape=(B,),
            device=dev,
        )
        self.action_spec = Composite(
            agents=Composite(
                action=MultiCategorical(
                    nvec=list(ACTION_NVEC), shape=(B, N, len(ACTION_NVEC)), mask=self._action_mask.clone(), device=dev
                ),
                shape=agents,
                device=dev,
            ),
            shape=(B,),
            device=dev,
        )
        self.reward_spec = Composite(
            agents=Composite(reward=Unbounded(shape=(B, N, 1), device=dev), shape=agents, device=dev),
            group_reward=Unbounded(shape=(B, 1), device=dev),
            shape=(B,),
            device=dev,
        )
        self.done_spec = Composite(
            done=flag(B, 1),
            terminated=flag(B, 1),
            truncated=flag(B, 1),
            agents=Composite(
                done=flag(B, N, 1), terminated=flag(B, N, 1), truncated=flag(B, N, 1), shape=agents, device=dev
            ),
            shape=(B,),
            device=dev,
        )

    # ------------------------------------------------------------------ checkpointing
    def world_state(self) -> dict[str, Any]:
        """The simulator's running state (every environment mid-episode, the spawn generator), as tensors
        so that a checkpoint holding it loads with `torch.load(weights_only=True)`."""
        state = self.world.state_dict()
        return {"arrays": {k: torch.from_numpy(v) for k, v in state["arrays"].items()}, "rng": state["rng"]}

    def load_world_state(self, state: Mapping[str, Any]) -> None:
        """Restore `world_state()`. The next full `reset()` continues the restored episodes instead of
        starting new ones: TorchRL's collector begins with `env.reset()`, so this is how a resumed run
        picks up its environments where the checkpoint left them."""
        arrays = {k: v.numpy() if isinstance(v, torch.Tensor) else v for k, v in state["arrays"].items()}
        self.world.load_state_dict({"arrays": arrays, "rng": state["rng"]})
        self._continue_on_reset = True

    # ------------------------------------------------------------------ TorchRL API
    def _set_seed(self, seed: int | None) -> None:
        self.world.seed(seed)

    def _reset_mask(self, tensordict: TensorDictBase | None) -> np.ndarray | None:
        """Which environments a reset asks for (None: all). TorchRL sends the root `"_reset"`; given only
        the group's `("agents", "_reset")`, an environment resets when every one of its agents is flagged
        (the world resets whole environments; a crashed agent alone waits for its episode's end)."""
        if tensordict is None:
            return None
        if "_reset" in tensordict.keys():
            return tensordict.get("_reset").reshape(self.batch_size).cpu().numpy()
        if ("agents", "_reset") in tensordict.keys(include_nested=True):
            flags = tensordict.get(("agents", "_reset")).reshape(*self.batch_size, self.n_agents)
            return flags.all(-1).cpu().numpy()
        return None

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        mask = self._reset_mask(tensordict)
        partial = mask is not None
        if self._continue_on_reset:
            self._continue_on_reset = False
            if not partial:
                self._last = self._output(self.world.observe(), None, None)
                return self._last
        if partial:
            if not mask.any() and self._last is not None:
                # Only per-agent dones (crashed agents) asked for this reset: TorchRL keeps the
                # current data where "_reset" is false, so there is nothing to compute.
                return self._last
        observation = self.world.reset(mask)
        self._last = self._output(observation, None, None)
        return self._last

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get(("agents", "action"))
        result = self.world.step(action.cpu().numpy())
        self._last = self._output(result.observation, result, result.episodes)
        return self._last

    def _output(self, observation, result, episodes) -> TensorDictBase:
        B, N = self.batch_size[0], self.n_agents
        world = self.world
        # World arrays are updated in place; tensors must not share their memory.
        alive = torch.from_numpy(world.alive.copy() if result is None else result.alive).unsqueeze(-1)
        if result is None:
            terminated = torch.zeros(B, 1, dtype=torch.bool)
            truncated = torch.zeros(B, 1, dtype=torch.bool)
            agent_terminated = ~alive  # only after a per-agent-only reset: crashed agents stay out
        else:
            terminated = torch.from_numpy(result.terminated).unsqueeze(-1)
            truncated = torch.from_numpy(result.truncated).unsqueeze(-1)
            agent_terminated = torch.from_numpy(result.agent_terminated).unsqueeze(-1)
        agent_truncated = truncated.unsqueeze(1).expand(B, N, 1) & ~agent_terminated
        agent_td = {
            "observation": {k: torch.from_numpy(v) for k, v in observation.items()},
            "action_mask": self._current_action_mask(),
            "alive": alive,
            "done": agent_terminated | agent_truncated,
            "terminated": agent_terminated,
            "truncated": agent_truncated,
            "episode": self._episode_td(episodes, AGENT_EPISODE_KEYS, (B, N)),
        }
        out = {
            "agents": TensorDict(agent_td, batch_size=(B, N)),
            "done": terminated | truncated,
            "terminated": terminated,
            "truncated": truncated,
            "episode": self._episode_td(episodes, EPISODE_KEYS, (B,)),
        }
        if result is not None:
            reward = torch.from_numpy(result.reward.astype(np.float32)).unsqueeze(-1)
            out["agents"].set("reward", reward)
            out["group_reward"] = torch.from_numpy(result.group_reward.astype(np.float32)).unsqueeze(-1)
        td = TensorDict(out, batch_size=(B,))
        return td.to(self.device) if self.device != torch.device("cpu") else td

    @staticmethod
    def _episode_td(episodes, keys, shape) -> TensorDict:
        """Statistics of the episodes that ended on this step; zeros where none ended."""
        data = {k: torch.zeros(shape, dtype=dtype) for k, dtype in keys.items()}
        if episodes is not None:
            idx = torch.from_numpy(episodes["env_index"])
            for k, dtype in keys.items():
                data[k][idx] = torch.from_numpy(np.asarray(episodes[k])).to(dtype)
        return TensorDict(data, batch_size=shape)

    # ------------------------------------------------------------------ rendering
    def render(self, env_index: int = 0, show_rays: bool = False) -> np.ndarray:
        """An RGB frame `[H, W, 3]` of environment `env_index` (needs `render_mode="rgb_array"`)."""
        if self.render_mode != "rgb_array":
            raise RuntimeError("render() needs InduceNavEnv(..., render_mode='rgb_array')")
        from inducenav.envs.render import render_frame

        return render_frame(self.world, env_index, show_rays=show_rays)
