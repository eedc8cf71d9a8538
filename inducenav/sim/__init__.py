"""The batched NumPy simulator of the seed paper's world (pure NumPy: never imports torch)."""

from inducenav.sim.config import RAY_TAGS, ConfigError, SimConfig, resolve_config
from inducenav.sim.scenario import Scenario, ScenarioError, available_scenarios, load_scenario
from inducenav.sim.world import ACTION_NVEC, INDUCE_BRANCH, VOICE_INDEX, StepResult, World

__all__ = [
    "ACTION_NVEC",
    "INDUCE_BRANCH",
    "RAY_TAGS",
    "ConfigError",
    "Scenario",
    "ScenarioError",
    "SimConfig",
    "StepResult",
    "VOICE_INDEX",
    "World",
    "available_scenarios",
    "load_scenario",
    "resolve_config",
]
