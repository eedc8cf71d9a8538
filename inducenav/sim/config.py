"""Typed, validated simulator configuration.

The numbers themselves live in `conf/env/default.yaml` (one source); these dataclasses only
declare what each key is and check values, so a typo or a bad value fails with the key named.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"
DEFAULT_ENV_FILE = CONF_DIR / "env" / "default.yaml"

SPAWN_VARIANTS = ("set", "random")
COLLISION_MODES = ("remove", "penalize")
PROGRESS_DISTANCES = ("euclidean", "geodesic")
#: How the goal's angle enters the observation: `scaled` is the paper's angle / pi (one float, which
#: jumps from +1 to -1 as the goal crosses behind the agent); `cos_sin` its cosine and sine (two floats,
#: continuous all round).
GOAL_ANGLE_ENCODINGS = ("scaled", "cos_sin")
#: Ray tags in one-hot order (ENV_SPEC conventions); fixed because observation shapes depend on it.
RAY_TAGS = ("wall", "agent", "inducer")


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


@dataclasses.dataclass
class AgentConfig:
    width: float
    depth: float
    forward_speed: float
    backward_speed: float
    side_speed: float
    rotation_speed_deg: float

    @property
    def half_extents(self) -> tuple[float, float]:
        """(half depth along forward, half width along left)."""
        return (self.depth / 2.0, self.width / 2.0)

    @property
    def circumradius(self) -> float:
        return math.hypot(self.depth / 2.0, self.width / 2.0)


@dataclasses.dataclass
class SensorConfig:
    n_rays: int
    fov_deg: float
    ray_length: float


@dataclasses.dataclass
class InducementConfig:
    enabled: bool
    radius: float
    duration: float
    cooldown: float
    max_uses: int
    inducer_min_progress: float
    inducee_min_separation_gain: float
    inducee_min_displacement: float
    mask_unavailable: bool


@dataclasses.dataclass
class RewardConfig:
    on_goal_per_second: float
    collision: float
    inducer_success: float
    inducer_failure: float
    inducee_success: float
    inducee_failure: float
    group_penalty_per_second: float
    goal_progress_per_metre: float
    progress_distance: str
    geodesic_clearance: float
    inducee_separation_per_metre: float


@dataclasses.dataclass
class SimConfig:
    dt: float
    substeps: int
    episode_length: float
    spawn: str
    collision: str
    min_goal_distance: float
    goal_radius: float
    agent: AgentConfig
    sensor: SensorConfig
    inducement: InducementConfig
    rewards: RewardConfig
    # Last, with the paper's value as its default, so that a run's config.yaml saved before the key
    # existed still loads (and means what it meant).
    goal_angle_encoding: str = "scaled"

    # --- derived step counts: every duration is in seconds in the config -------------
    def steps(self, seconds: float) -> int:
        """Whole decision steps in `seconds` (at least 1)."""
        return max(1, int(round(seconds / self.dt)))

    @property
    def max_steps(self) -> int:
        return self.steps(self.episode_length)

    @classmethod
    def default(cls, **overrides: Any) -> SimConfig:
        """The packaged defaults (`conf/env/default.yaml`), with nested `overrides` merged in."""
        with open(DEFAULT_ENV_FILE) as f:
            base = yaml.safe_load(f)
        return cls.from_dict(merge(base, overrides))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> SimConfig:
        config = build_dataclass(cls, data, "env")
        config.validate()
        return config

    def replace(self, **overrides: Any) -> SimConfig:
        """A copy with nested overrides, validated: `cfg.replace(inducement={"enabled": False})`."""
        return SimConfig.from_dict(merge(dataclasses.asdict(self), overrides))

    def validate(self) -> None:
        def need(ok: bool, key: str, value: Any, allowed: str) -> None:
            if not ok:
                raise ConfigError(f"env.{key}={value!r} is not allowed: {allowed}")

        need(self.dt > 0, "dt", self.dt, "must be > 0")
        need(self.substeps >= 1, "substeps", self.substeps, "must be >= 1")
        need(self.episode_length >= self.dt, "episode_length", self.episode_length, f"must be >= dt ({self.dt})")
        need(self.spawn in SPAWN_VARIANTS, "spawn", self.spawn, f"one of {SPAWN_VARIANTS}")
        need(self.collision in COLLISION_MODES, "collision", self.collision, f"one of {COLLISION_MODES}")
        need(self.min_goal_distance >= 0, "min_goal_distance", self.min_goal_distance, "must be >= 0")
        need(self.goal_radius > 0, "goal_radius", self.goal_radius, "must be > 0")
        need(
            self.goal_angle_encoding in GOAL_ANGLE_ENCODINGS,
            "goal_angle_encoding",
            self.goal_angle_encoding,
            f"one of {GOAL_ANGLE_ENCODINGS}",
        )
        for key in ("width", "depth", "forward_speed", "backward_speed", "side_speed", "rotation_speed_deg"):
            value = getattr(self.agent, key)
            need(value > 0, f"agent.{key}", value, "must be > 0")
        rw = self.rewards
        need(
            rw.progress_distance in PROGRESS_DISTANCES,
            "rewards.progress_distance",
            rw.progress_distance,
            f"one of {PROGRESS_DISTANCES}",
        )
        need(rw.geodesic_clearance > 0, "rewards.geodesic_clearance", rw.geodesic_clearance, "must be > 0")
        need(
            rw.inducee_separation_per_metre >= 0,
            "rewards.inducee_separation_per_metre",
            rw.inducee_separation_per_metre,
            "must be >= 0 (a reward for stepping aside when asked)",
        )
        need(self.sensor.n_rays >= 1, "sensor.n_rays", self.sensor.n_rays, "must be >= 1")
        need(
            0 < self.sensor.fov_deg < 360,
            "sensor.fov_deg",
            self.sensor.fov_deg,
            "must be in (0, 360): the rays span the fan edge to edge, so at 360 the two edge rays coincide",
        )
        need(self.sensor.ray_length > 0, "sensor.ray_length", self.sensor.ray_length, "must be > 0")
        ind = self.inducement
        for key in (
            "radius",
            "duration",
            "inducer_min_progress",
            "inducee_min_separation_gain",
            "inducee_min_displacement",
        ):
            value = getattr(ind, key)
            need(value >= 0, f"inducement.{key}", value, "must be >= 0")
        need(ind.duration >= self.dt, "inducement.duration", ind.duration, f"must be >= dt ({self.dt})")
        need(
            ind.cooldown >= ind.duration,
            "inducement.cooldown",
            ind.cooldown,
            f"must be >= inducement.duration ({ind.duration}): an agent holds one event at a time, and a press "
            "before its event ends would replace it unjudged",
        )
        need(ind.max_uses >= 0, "inducement.max_uses", ind.max_uses, "must be >= 0")
        speed = max(self.agent.forward_speed, self.agent.backward_speed, self.agent.side_speed)
        max_step_move = speed * self.dt / self.substeps
        need(
            max_step_move < min(self.agent.width, self.agent.depth) / 2,
            "substeps",
            self.substeps,
            f"too few: an agent would move {max_step_move:.3f} m per sub-step, more than half its box, "
            "and could tunnel through walls; raise env.substeps or lower env.dt",
        )


def resolve_config(config: SimConfig | Mapping[str, Any] | None = None, **overrides: Any) -> SimConfig:
    """A validated `SimConfig` from a config, a mapping of overrides of the defaults, or None,
    with nested `overrides` merged on top (what the env constructors accept)."""
    if config is None:
        return SimConfig.default(**overrides)
    if isinstance(config, SimConfig):
        return config.replace(**overrides) if overrides else config
    if isinstance(config, Mapping):
        return SimConfig.default(**merge(config, overrides))
    raise TypeError(f"config must be a SimConfig, a mapping of overrides or None, got {type(config).__name__}")


def merge(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def build_dataclass(cls: type, data: Mapping[str, Any], path: str) -> Any:
    """Construct dataclass `cls` from `data`, naming the dotted key of any problem."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path} must be a mapping, got {data!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise ConfigError(f"unknown key {path}.{unknown[0]}; allowed keys: {sorted(fields)}")
    optional = {f.name for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING}
    missing = sorted(fields - optional - set(data))
    if missing:
        raise ConfigError(f"missing key {path}.{missing[0]}")
    kwargs = {}
    for name in fields & set(data):  # an absent optional key keeps its dataclass default
        kind, value, key = hints[name], data[name], f"{path}.{name}"
        if dataclasses.is_dataclass(kind):
            kwargs[name] = build_dataclass(kind, value, key)
        elif kind is bool:
            if not isinstance(value, bool):
                raise ConfigError(f"{key}={value!r} must be true or false")
            kwargs[name] = value
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"{key}={value!r} must be an integer")
            kwargs[name] = value
        elif kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"{key}={value!r} must be a finite number")
            kwargs[name] = float(value)
        elif kind is str:
            if not isinstance(value, str):
                raise ConfigError(f"{key}={value!r} must be a string")
            kwargs[name] = value
        else:  # pragma: no cover - a new field type must be added above
            raise TypeError(f"unsupported config field type {kind} for {key}")
    return cls(**kwargs)
