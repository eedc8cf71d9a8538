"""The whole run's configuration as Hydra structured configs (the schema in Hydra's ConfigStore).

The numbers live in `conf/` (one YAML per group option); the dataclasses here and in
`inducenav.sim.config` / `inducenav.training.config` declare every key and its type, so a typo
or a wrong type fails at composition naming the key, and `validate` runs the semantic checks
before anything is built.
"""

from __future__ import annotations

import dataclasses
import tempfile
from dataclasses import field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from inducenav.sim.config import SPAWN_VARIANTS, ConfigError, SimConfig
from inducenav.training.config import VALIDATION_CRITERIA, AlgoConfig, CuriosityConfig, ImitationConfig, ModelConfig


@dataclasses.dataclass
class ScenarioConfig:
    """A scenario layout (ENV_SPEC format); `path`, when set, loads that file instead."""

    name: str = MISSING
    situation: str | None = None  # the paper's situation the layout stands for; None: its name
    n_agents: int = MISSING
    room: list[float] = MISSING
    agents: list[dict[str, list[float]]] = MISSING
    walls: list[list[float]] = field(default_factory=list)
    random_spawn: dict[str, list[float]] | None = None
    path: str | None = None


@dataclasses.dataclass
class WandbConfig:
    project: str = MISSING
    mode: str = MISSING  # offline (default: no account, no network) | online | disabled


@dataclasses.dataclass
class CSVConfig:
    enabled: bool = True


@dataclasses.dataclass
class TensorboardConfig:
    enabled: bool = True


@dataclasses.dataclass
class LoggerConfig:
    """Each present entry is one logger: `logger=[csv,wandb]` enables both, `logger=none` none."""

    wandb: WandbConfig | None = None
    csv: CSVConfig | None = None
    tensorboard: TensorboardConfig | None = None


@dataclasses.dataclass
class BudgetConfig:
    num_envs: int = MISSING  # environments stepped together
    stage1_frames: int = MISSING  # env-steps of stage 1 (random spawns)
    stage2_episodes: int = MISSING  # episodes of stage 2 (set spawns)
    test_episodes: int = MISSING  # evaluation episodes on the set spawn
    checkpoint_interval: int = MISSING  # iterations between checkpoints
    # Defaults here, not MISSING: run folders saved before these keys existed still load and resume.
    validation_episodes: int = 100  # held-out episodes that choose the policy stage 2 keeps in stage2/best/ (0: none)
    validation_interval: int = 10  # iterations between those validations (and one at the end)
    validation_criterion: str = "success"  # what "best" means there: success | safe_success (no crash either)


@dataclasses.dataclass
class ProtocolConfig:
    stage1_spawn: str = MISSING  # random (the paper) | set (the "ideal" experiment)
    stage2: bool = MISSING
    test: bool = MISSING
    deterministic_test: bool = MISSING  # the paper's inference samples actions: false
    # Defaults here, not MISSING: run folders saved before these keys existed still load and resume.
    stage1: bool = True  # false: no stage 1; stage 2 starts from init_from's weights (fine-tune ablations)
    test_policy: str = "last"  # last (the paper: the end of training) | best (the one stage 2's validation kept)


@dataclasses.dataclass
class InduceNavConfig:
    name: str = MISSING
    seed: int = MISSING
    device: str = MISSING
    progress: bool = MISSING
    resume: str | None = None
    init_from: str | None = None
    protocol: ProtocolConfig = MISSING
    scenario: ScenarioConfig = MISSING
    env: SimConfig = MISSING
    algo: AlgoConfig = MISSING
    model: ModelConfig = MISSING
    curiosity: CuriosityConfig = MISSING
    imitation: ImitationConfig = field(default_factory=ImitationConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    budget: BudgetConfig = MISSING


#: What `protocol.test_policy` may name: the policy at the end of training, or the one stage 2's validation kept.
TEST_POLICIES = ("last", "best")


def register_configs() -> None:
    """Put the schema in Hydra's ConfigStore (`conf/config.yaml` names it in its defaults)."""
    ConfigStore.instance().store(name="inducenav_schema", node=InduceNavConfig)


def hydra_run_dir(resume: str | None, name: str, stamp: str) -> str:
    """Hydra's run folder (`hydra.run.dir`): a new run's `runs/<name>/<time>`; for `resume=<run>`,
    `<run>/resumes/<time>`, so each resumed process's `.hydra/` and log stay with the run it continued
    (not in a new `runs/default/<time>` of their own). A `resume=` that names no run folder is refused
    as the run starts; Hydra's folder for it goes to the system's temporary directory, not into that path."""
    if not resume:
        return f"runs/{name}/{stamp}"
    if (Path(resume) / "config.yaml").is_file():
        return f"{resume}/resumes/{stamp}"
    return str(Path(tempfile.gettempdir()) / f"inducenav-refused-resume-{stamp}")


register_configs()
OmegaConf.register_new_resolver("inducenav_run_dir", hydra_run_dir, replace=True)


def to_objects(cfg: DictConfig) -> dict[str, Any]:
    """Typed objects of every part of a composed config, after the semantic checks."""
    env = SimConfig.from_dict(OmegaConf.to_container(cfg.env, resolve=True))
    algo = AlgoConfig(**OmegaConf.to_container(cfg.algo, resolve=True))
    model = OmegaConf.to_object(cfg.model)
    curiosity = OmegaConf.to_object(cfg.curiosity)
    imitation = OmegaConf.to_object(cfg.imitation)
    budget = OmegaConf.to_object(cfg.budget)
    protocol = OmegaConf.to_object(cfg.protocol)
    validate(cfg, env, algo, model, curiosity, imitation, budget, protocol)
    return {
        "env": env,
        "algo": algo,
        "model": model,
        "curiosity": curiosity,
        "imitation": imitation,
        "budget": budget,
        "protocol": protocol,
        "scenario": scenario_source(cfg),
    }


def scenario_source(cfg: DictConfig):
    """What `World` loads: the file at `scenario.path`, or the composed layout."""
    if cfg.scenario.get("path"):
        return cfg.scenario.path
    layout = OmegaConf.to_container(cfg.scenario, resolve=True)
    layout.pop("path", None)
    for optional in ("random_spawn", "situation"):
        if layout.get(optional) is None:
            layout.pop(optional, None)
    return layout


def validate(cfg, env, algo, model, curiosity, imitation, budget, protocol) -> None:
    """Semantic checks, each naming the key, the value and what is allowed."""
    from inducenav.evaluation.scripted import DEMONSTRATORS
    from inducenav.sim.scenario import load_scenario

    load_scenario(scenario_source(cfg), env)  # raises ScenarioError naming the problem
    for key in ("num_envs", "stage1_frames", "test_episodes", "checkpoint_interval"):
        if getattr(budget, key) <= 0:
            raise ConfigError(f"budget.{key}={getattr(budget, key)!r} must be > 0")
    algo.validate(budget.num_envs)
    model.validate()
    curiosity.validate()
    imitation.validate()
    if imitation.enabled and DEMONSTRATORS[imitation.demonstrator].calls and not env.inducement.enabled:
        raise ConfigError(
            f"imitation.demonstrator={imitation.demonstrator!r} calls with the voice reminder, but "
            "env.inducement.enabled=false masks it; use imitation=off or a demonstrator that does not call "
            f"({sorted(k for k, d in DEMONSTRATORS.items() if not d.calls)})"
        )
    if not protocol.stage1 and not cfg.get("init_from"):
        raise ConfigError(
            "protocol.stage1=false skips stage 1, so stage 2 must start from trained weights: set "
            "init_from=<run folder or checkpoint directory> (e.g. runs/x/stage1/checkpoints)"
        )
    if protocol.test_policy not in TEST_POLICIES:
        raise ConfigError(f"protocol.test_policy={protocol.test_policy!r} is not allowed: one of {TEST_POLICIES}")
    if budget.validation_episodes < 0 or budget.validation_interval < 1:
        raise ConfigError(
            f"budget.validation_episodes={budget.validation_episodes!r} must be >= 0 (0: no validation) and "
            f"budget.validation_interval={budget.validation_interval!r} >= 1"
        )
    if budget.validation_criterion not in VALIDATION_CRITERIA:
        raise ConfigError(
            f"budget.validation_criterion={budget.validation_criterion!r} is not allowed: one of {VALIDATION_CRITERIA}"
        )
    if protocol.test_policy == "best" and not (
        protocol.stage2 and budget.stage2_episodes > 0 and budget.validation_episodes > 0
    ):
        raise ConfigError(
            "protocol.test_policy=best tests the policy stage 2's validation kept, but this run keeps none "
            f"(protocol.stage2={protocol.stage2}, budget.stage2_episodes={budget.stage2_episodes}, "
            f"budget.validation_episodes={budget.validation_episodes}); use protocol.test_policy=last"
        )
    if env.spawn != "set":
        raise ConfigError(
            f"env.spawn={env.spawn!r} is not read by the protocol: stage 1 spawns as protocol.stage1_spawn says "
            f"(random, or set for the ideal experiment), stage 2 and the test on the set spawn; set "
            f"protocol.stage1_spawn={env.spawn} instead"
        )
    if protocol.stage1_spawn not in SPAWN_VARIANTS:
        raise ConfigError(f"protocol.stage1_spawn={protocol.stage1_spawn!r} is not allowed: one of {SPAWN_VARIANTS}")
    if cfg.seed < 0:
        raise ConfigError(f"seed={cfg.seed!r} must be >= 0 (numpy's generators take no negative seed)")
    if budget.stage2_episodes < 0:
        raise ConfigError(f"budget.stage2_episodes={budget.stage2_episodes!r} must be >= 0")
    if cfg.device not in ("cpu", "cuda") and not str(cfg.device).startswith("cuda:"):
        raise ConfigError(f"device={cfg.device!r} is not allowed: cpu, cuda or cuda:N")
    if cfg.logger.wandb is not None and cfg.logger.wandb.mode not in ("offline", "online", "disabled"):
        raise ConfigError(f"logger.wandb.mode={cfg.logger.wandb.mode!r} is not allowed: offline, online or disabled")
