"""Typed configuration of the learner: algorithm, networks, curiosity and the run itself.

As for the simulator, the numbers live in `conf/` (`conf/algo/poca.yaml`, `conf/model/`,
`conf/curiosity/`); these dataclasses declare and check them, naming the key of any problem.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from inducenav.models.layers import PRECISIONS
from inducenav.objectives.schedules import SCHEDULES
from inducenav.sim.config import CONF_DIR, ConfigError, build_dataclass, merge

#: `success`: the share of episodes in which the group converged (the paper's success), whatever crashed
#: before or after; `safe_success`: the share that converged with no agent crashing at any time in them
#: (the paper reports collisions beside success, and a crash after convergence counts among them).
VALIDATION_CRITERIA = ("success", "safe_success")


@dataclasses.dataclass
class AlgoConfig:
    gamma: float
    lmbda: float
    learning_rate: float
    learning_rate_schedule: str
    clip_epsilon: float
    epsilon_schedule: str
    entropy_coeff: float
    beta_schedule: str
    num_epochs: int
    frames_per_batch: int
    minibatch_size: int
    value_coeff: float
    baseline_coeff: float
    max_grad_norm: float
    critic_warmup_frames: int = 0
    advantage_normalization: str = "mean_std"
    target_kl: float = 0.0
    stagger_episodes: bool = False
    time_horizon: int = 0

    def validate(self, num_envs: int) -> None:
        from inducenav.objectives.advantage import ADVANTAGE_NORMALIZATIONS

        if num_envs < 1:
            raise ConfigError(f"the number of environments ({num_envs}) must be >= 1")
        if self.advantage_normalization not in ADVANTAGE_NORMALIZATIONS:
            raise ConfigError(
                f"algo.advantage_normalization={self.advantage_normalization!r} is not allowed: "
                f"one of {ADVANTAGE_NORMALIZATIONS}"
            )
        for key in ("learning_rate_schedule", "epsilon_schedule", "beta_schedule"):
            if getattr(self, key) not in SCHEDULES:
                raise ConfigError(f"algo.{key}={getattr(self, key)!r} is not allowed: one of {SCHEDULES}")
        for key in ("gamma", "lmbda"):
            if not 0.0 <= getattr(self, key) <= 1.0:
                raise ConfigError(f"algo.{key}={getattr(self, key)!r} must be in [0, 1]")
        for key in ("learning_rate", "clip_epsilon", "num_epochs", "frames_per_batch", "minibatch_size"):
            if getattr(self, key) <= 0:
                raise ConfigError(f"algo.{key}={getattr(self, key)!r} must be > 0")
        if self.frames_per_batch % num_envs:
            raise ConfigError(
                f"algo.frames_per_batch={self.frames_per_batch} must be a multiple of the number of "
                f"environments ({num_envs}), so every environment contributes the same number of steps"
            )
        steps = self.frames_per_batch // num_envs
        if self.time_horizon < 0:
            raise ConfigError(f"algo.time_horizon={self.time_horizon} must be >= 0 (0: the batch's whole length)")
        if self.time_horizon > 0 and steps % self.time_horizon:
            raise ConfigError(
                f"algo.time_horizon={self.time_horizon} must divide the steps each environment collects per "
                f"batch, algo.frames_per_batch / environments = {self.frames_per_batch} / {num_envs} = {steps}: "
                f"the returns are cut within a batch, never across two (for a longer horizon, raise "
                f"algo.frames_per_batch or lower budget.num_envs)"
            )
        if self.minibatch_size > self.frames_per_batch:
            raise ConfigError(
                f"algo.minibatch_size={self.minibatch_size} must not exceed "
                f"algo.frames_per_batch={self.frames_per_batch}"
            )
        if self.frames_per_batch % self.minibatch_size:
            raise ConfigError(
                f"algo.minibatch_size={self.minibatch_size} must divide algo.frames_per_batch={self.frames_per_batch}: "
                f"each epoch's last {self.frames_per_batch % self.minibatch_size} env-steps would go unused"
            )
        for key in ("entropy_coeff", "value_coeff", "baseline_coeff"):
            if getattr(self, key) < 0:
                raise ConfigError(f"algo.{key}={getattr(self, key)!r} must be >= 0: a negative weight reverses a loss")
        if self.max_grad_norm < 0:
            raise ConfigError(f"algo.max_grad_norm={self.max_grad_norm} must be >= 0 (0 disables clipping)")
        if self.critic_warmup_frames < 0:
            raise ConfigError(f"algo.critic_warmup_frames={self.critic_warmup_frames} must be >= 0 (0: no warm-up)")
        if self.target_kl < 0:
            raise ConfigError(f"algo.target_kl={self.target_kl} must be >= 0 (0: no limit)")


@dataclasses.dataclass
class ActorConfig:
    hidden_units: int
    num_layers: int
    conditioning: str
    hyper_units: int
    hyper_rank: int
    voice_prior: float = 0.5


@dataclasses.dataclass
class CriticConfig:
    hidden_units: int
    num_layers: int
    num_heads: int
    count_feature: bool


@dataclasses.dataclass
class ModelConfig:
    normalize: bool
    precision: str
    actor: ActorConfig
    critic: CriticConfig

    def validate(self) -> None:
        if self.precision not in PRECISIONS:
            raise ConfigError(f"model.precision={self.precision!r} is not allowed: one of {PRECISIONS}")
        if self.actor.conditioning not in ("hyper", "none"):
            raise ConfigError(f"model.actor.conditioning={self.actor.conditioning!r} is not allowed: 'hyper' or 'none'")
        if not 0.0 < self.actor.voice_prior < 1.0:
            raise ConfigError(
                f"model.actor.voice_prior={self.actor.voice_prior!r} must be in (0, 1): the probability that a "
                "freshly initialised policy presses the voice reminder at a decision (0.5: uniform, ML-Agents')"
            )
        sizes = [(part, key) for part in ("actor", "critic") for key in ("hidden_units", "num_layers")]
        sizes += [("critic", "num_heads")] + [("actor", key) for key in ("hyper_units", "hyper_rank")]
        for part, key in sizes:
            value = getattr(getattr(self, part), key)
            if value < 1:
                raise ConfigError(f"model.{part}.{key}={value!r} must be >= 1")
        if self.critic.hidden_units % self.critic.num_heads:
            raise ConfigError(
                f"model.critic.hidden_units={self.critic.hidden_units} must be divisible by "
                f"model.critic.num_heads={self.critic.num_heads}"
            )


CURIOSITY_LR_SCHEDULES = ("follow", "constant")


@dataclasses.dataclass
class CuriosityConfig:
    enabled: bool
    strength: float
    gamma: float
    hidden_units: int
    num_layers: int
    model_units: int
    forward_weight: float
    loss_multiplier: float
    # follow: the ICM learns at the policy's scheduled rate (algo.learning_rate_schedule), as every run in
    # results/ did; constant: at algo.learning_rate throughout, as ML-Agents' curiosity provider's own Adam.
    # A default, so run configs saved before the key existed load as they ran.
    learning_rate_schedule: str = "follow"
    # none: plain encoder layers, as every run in results/; hyper: the encoder's last layer goal-generated,
    # as ML-Agents' NetworkBody with goal-signal observations. A default, as the key above.
    conditioning: str = "none"

    def validate(self) -> None:
        from inducenav.models.curiosity import CONDITIONINGS

        if self.conditioning not in CONDITIONINGS:
            raise ConfigError(f"curiosity.conditioning={self.conditioning!r} is not allowed: one of {CONDITIONINGS}")
        if self.learning_rate_schedule not in CURIOSITY_LR_SCHEDULES:
            raise ConfigError(
                f"curiosity.learning_rate_schedule={self.learning_rate_schedule!r} is not allowed: "
                f"one of {CURIOSITY_LR_SCHEDULES}"
            )
        if self.enabled and self.strength <= 0:
            raise ConfigError(f"curiosity.strength={self.strength!r} must be > 0 when curiosity is enabled")
        if not 0.0 <= self.gamma <= 1.0:
            raise ConfigError(f"curiosity.gamma={self.gamma!r} must be in [0, 1]")
        if not 0.0 <= self.forward_weight <= 1.0:
            raise ConfigError(f"curiosity.forward_weight={self.forward_weight!r} must be in [0, 1]")
        for key in ("hidden_units", "num_layers", "model_units"):
            if getattr(self, key) < 1:
                raise ConfigError(f"curiosity.{key}={getattr(self, key)!r} must be >= 1")
        if self.loss_multiplier < 0:
            raise ConfigError(
                f"curiosity.loss_multiplier={self.loss_multiplier!r} must be >= 0: a negative weight makes the "
                "ICM maximise its own loss"
            )


@dataclasses.dataclass
class ImitationConfig:
    """Behavioural cloning from a scripted demonstrator (`conf/imitation/`); off by default.

    The defaults are `conf/imitation/off.yaml`'s, so run configs saved before the group existed
    load as runs without imitation.
    """

    enabled: bool = False
    demonstrator: str = "s3_scripted"
    episodes: int = 16
    noise: float = 0.0
    strength: float = 0.5
    steps: int = 0
    batch_size: int = 256
    min_success: float = 0.9
    options: dict[str, Any] = dataclasses.field(default_factory=dict)  # the demonstrator's geometry

    def validate(self) -> None:
        from inducenav.evaluation.scripted import DEMONSTRATORS

        if self.demonstrator not in DEMONSTRATORS:
            raise ConfigError(
                f"imitation.demonstrator={self.demonstrator!r} is not allowed: one of {sorted(DEMONSTRATORS)}"
            )
        try:
            DEMONSTRATORS[self.demonstrator].check_options(self.options)
        except ValueError as error:
            raise ConfigError(f"imitation.options for imitation.demonstrator={self.demonstrator!r}: {error}") from None
        for key in ("episodes", "batch_size"):
            if getattr(self, key) <= 0:
                raise ConfigError(f"imitation.{key}={getattr(self, key)!r} must be > 0")
        if self.strength < 0:
            raise ConfigError(f"imitation.strength={self.strength!r} must be >= 0")
        if self.steps < 0:
            raise ConfigError(f"imitation.steps={self.steps!r} must be >= 0 (0: constant strength)")
        if not 0.0 <= self.noise < 1.0:
            raise ConfigError(
                f"imitation.noise={self.noise!r} must be in [0, 1): the chance of a random motion per agent-step"
            )
        if not 0.0 <= self.min_success <= 1.0:
            raise ConfigError(f"imitation.min_success={self.min_success!r} must be in [0, 1]")


def load_group(group: str, name: str, conf_dir: Path = CONF_DIR) -> dict[str, Any]:
    """Read `conf/<group>/<name>.yaml`, following a `defaults:` list of sibling files as Hydra does."""
    path = conf_dir / group / f"{name}.yaml"
    if not path.exists():
        options = sorted(p.stem for p in (conf_dir / group).glob("*.yaml"))
        raise ConfigError(f"{group}={name!r} does not exist; available: {options}")
    with open(path) as f:
        data = yaml.safe_load(f) or {}
    result: dict[str, Any] = {}
    for entry in data.pop("defaults", []):
        if entry == "_self_":
            result = merge(result, data)
            data = {}
        else:
            result = merge(result, load_group(group, entry, conf_dir))
    return merge(result, data)


def _load(cls, group: str, name: str, overrides: Mapping[str, Any] | None):
    return build_dataclass(cls, merge(load_group(group, name), dict(overrides or {})), group)


def algo_config(name: str = "poca", **overrides: Any) -> AlgoConfig:
    return _load(AlgoConfig, "algo", name, overrides)


def model_config(name: str = "default", **overrides: Any) -> ModelConfig:
    config = _load(ModelConfig, "model", name, overrides)
    config.validate()
    return config


def curiosity_config(name: str = "on", **overrides: Any) -> CuriosityConfig:
    config = _load(CuriosityConfig, "curiosity", name, overrides)
    config.validate()
    return config
