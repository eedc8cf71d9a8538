"""Hydra composition: every experiment, overrides, type errors and semantic checks."""

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import ConfigCompositionException, MissingConfigException
from omegaconf import OmegaConf

import inducenav.config  # noqa: F401  (registers the schema)
from inducenav.config import to_objects
from inducenav.sim import ConfigError, ScenarioError
from inducenav.sim.scenario import load_scenario

CONF = str(Path(__file__).resolve().parents[1] / "conf")
EXPERIMENTS = {
    # name: (scenario, inducement, stage-1 spawn, curiosity strength)
    "s1_ideal": ("s1", False, "set", 0.02),
    "s1_no_inducement": ("s1", False, "random", 0.02),
    "s1_inducement": ("s1", True, "random", 0.02),
    "s2_1_no_inducement": ("s2_1", False, "random", 0.02),
    "s2_1_inducement": ("s2_1", True, "random", 0.02),
    "s2_2_no_inducement": ("s2_2", False, "random", 0.02),
    "s2_2_inducement": ("s2_2", True, "random", 0.02),
    "s3_no_inducement": ("s3", False, "random", 0.06),
    "s3_inducement": ("s3", True, "random", 0.06),
}


def composed(*overrides):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides))


def test_every_experiment_file_is_tested():
    assert {p.stem for p in (Path(CONF) / "experiment").glob("*.yaml")} == set(EXPERIMENTS)


def test_a_composed_variant_layout_keeps_the_situation_it_stands_for():
    wide = load_scenario(to_objects(composed("+experiment=s2_2_inducement", "scenario=s2_2_wide"))["scenario"])
    own = load_scenario(to_objects(composed("+experiment=s2_2_inducement"))["scenario"])
    assert (wide.name, wide.situation) == ("s2_2_wide", "s2_2") and (own.name, own.situation) == ("s2_2", "s2_2")


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_each_experiment_composes_what_it_says(name):
    scenario, inducement, spawn, strength = EXPERIMENTS[name]
    cfg = composed(f"+experiment={name}")
    assert cfg.name == name
    assert cfg.scenario.name == scenario
    assert cfg.env.inducement.enabled is inducement
    assert cfg.protocol.stage1_spawn == spawn
    assert cfg.curiosity.enabled is True and cfg.curiosity.strength == pytest.approx(strength)
    objs = to_objects(cfg)
    assert objs["env"].inducement.enabled is inducement
    # Everything else is the shared default: the experiments differ only in what they state.
    base = composed()
    for group in ("algo", "model", "budget"):
        assert OmegaConf.to_container(cfg[group]) == OmegaConf.to_container(base[group]), group


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_curiosity_off_overrides_any_experiment(name):
    cfg = composed(f"+experiment={name}", "curiosity=off")
    assert cfg.curiosity.enabled is False
    assert cfg.name == name


def test_defaults_are_the_papers_stated_values():
    cfg = composed()
    assert cfg.model.actor.hidden_units == 256 and cfg.model.actor.num_layers == 3
    assert cfg.model.actor.conditioning == "hyper"
    assert cfg.env.episode_length == 30.0 and cfg.env.inducement.cooldown == 8.0
    assert cfg.budget.test_episodes == 1000
    paper = composed("budget=paper")
    assert paper.budget.stage2_episodes == 3000 and paper.budget.stage1_frames == 7_500_000


def test_only_the_cpu_budget_adds_the_progress_reward_and_the_command_line_wins():
    assert composed("budget=cpu").env.rewards.goal_progress_per_metre == pytest.approx(0.1)
    assert composed("budget=cpu").env.rewards.progress_distance == "geodesic"
    assert composed("budget=paper").env.rewards.progress_distance == "euclidean"
    for budget in ("paper", "smoke"):
        assert composed(f"budget={budget}").env.rewards.goal_progress_per_metre == 0.0
    cfg = composed("+experiment=s3_inducement", "budget=cpu", "env.rewards.goal_progress_per_metre=0")
    assert cfg.env.rewards.goal_progress_per_metre == 0.0
    assert to_objects(cfg)["env"].rewards.goal_progress_per_metre == 0.0


def test_the_finetune_budget_is_the_cpu_budget_with_a_long_set_spawn_stage():
    cpu, finetune = composed("budget=cpu"), composed("budget=cpu_finetune")
    assert finetune.budget.stage2_episodes == 1792 and cpu.budget.stage2_episodes == 128
    finetune.budget.stage2_episodes = cpu.budget.stage2_episodes
    assert OmegaConf.to_container(finetune) == OmegaConf.to_container(cpu)


def test_loggers_compose_several_at_once_or_none():
    cfg = composed("logger=[csv,tensorboard,wandb]")
    assert cfg.logger.csv is not None and cfg.logger.tensorboard is not None and cfg.logger.wandb.mode == "offline"
    cfg = composed("logger=none")
    assert cfg.logger.csv is None and cfg.logger.tensorboard is None and cfg.logger.wandb is None


@pytest.mark.parametrize(
    "override,key",
    [
        ("env.dt=abc", "env.dt"),
        ("env.agent.widht=1.0", "widht"),
        ("algo.learning_rat=0.1", "learning_rat"),
        ("model.actor.num_layers=three", "model.actor.num_layers"),
        ("env.inducement.enabled=maybe", "env.inducement.enabled"),
    ],
)
def test_typos_and_wrong_types_fail_at_composition_naming_the_key(override, key):
    with pytest.raises(ConfigCompositionException) as info:
        composed(override)
    message = str(info.value) + str(info.value.__cause__)
    assert key in message


def test_an_unknown_group_option_fails():
    with pytest.raises(MissingConfigException, match="scenario/s9"):
        composed("scenario=s9")


@pytest.mark.parametrize(
    "override,error,match",
    [
        ("env.dt=-0.1", ConfigError, "env.dt=-0.1"),
        (
            "env.inducement.cooldown=1.5",
            ConfigError,
            r"inducement.cooldown=1.5 is not allowed: must be >= inducement.duration \(2.0\)",
        ),
        ("env.rewards.progress_distance=manhattan", ConfigError, "env.rewards.progress_distance='manhattan'"),
        (
            "env.goal_angle_encoding=degrees",
            ConfigError,
            r"env.goal_angle_encoding='degrees' is not allowed: one of \('scaled', 'cos_sin'\)",
        ),
        ("env.rewards.inducee_separation_per_metre=-0.1", ConfigError, "env.rewards.inducee_separation_per_metre=-0.1"),
        ("algo.minibatch_size=4096", ConfigError, "algo.minibatch_size=4096"),
        ("algo.frames_per_batch=1000", ConfigError, "algo.frames_per_batch=1000"),
        ("algo.time_horizon=64", ConfigError, r"algo.time_horizon=64 must divide .* = 2048 / 64 = 32"),
        ("algo.time_horizon=-1", ConfigError, r"algo.time_horizon=-1 must be >= 0"),
        ("budget.stage1_frames=0", ConfigError, "budget.stage1_frames=0"),
        ("budget.num_envs=0", ConfigError, r"budget.num_envs=0 must be > 0"),
        ("protocol.stage1_spawn=sometimes", ConfigError, "protocol.stage1_spawn"),
        ("env.spawn=random", ConfigError, r"env.spawn='random' is not read .* protocol.stage1_spawn=random instead"),
        ("protocol.stage1=false", ConfigError, r"protocol.stage1=false skips stage 1.*set init_from="),
        ("protocol.test_policy=first", ConfigError, r"test_policy='first' is not allowed: one of \('last', 'best'\)"),
        ("protocol.test_policy=best protocol.stage2=false", ConfigError, r"test_policy=best .*protocol.stage2=False"),
        ("protocol.test_policy=best budget.validation_episodes=0", ConfigError, r"validation_episodes=0\); use"),
        ("budget.validation_interval=0", ConfigError, "budget.validation_interval=0"),
        (
            "budget.validation_criterion=fastest",
            ConfigError,
            r"budget.validation_criterion='fastest' is not allowed: one of \('success', 'safe_success'\)",
        ),
        ("model.critic.num_heads=3", ConfigError, "num_heads"),
        ("model.critic.num_heads=0", ConfigError, r"model.critic.num_heads=0 must be >= 1"),
        ("model.critic.num_heads=-4", ConfigError, r"model.critic.num_heads=-4 must be >= 1"),
        ("model.actor.hyper_units=0", ConfigError, r"model.actor.hyper_units=0 must be >= 1"),
        ("model.actor.hyper_rank=0", ConfigError, r"model.actor.hyper_rank=0 must be >= 1"),
        ("curiosity.hidden_units=0", ConfigError, r"curiosity.hidden_units=0 must be >= 1"),
        ("curiosity.model_units=0", ConfigError, r"curiosity.model_units=0 must be >= 1"),
        ("curiosity.loss_multiplier=-1", ConfigError, r"curiosity.loss_multiplier=-1.0 must be >= 0"),
        ("algo.entropy_coeff=-0.01", ConfigError, r"algo.entropy_coeff=-0.01 must be >= 0"),
        ("algo.baseline_coeff=-1", ConfigError, r"algo.baseline_coeff=-1.0 must be >= 0"),
        ("algo.minibatch_size=200", ConfigError, r"algo.minibatch_size=200 must divide .*last 48 env-steps"),
        ("seed=-1", ConfigError, r"seed=-1 must be >= 0"),
        ("env.agent.side_speed=20", ConfigError, r"substeps=.*tunnel"),
        ("env.sensor.fov_deg=360", ConfigError, r"sensor.fov_deg=360.* must be in \(0, 360\)"),
        ("model.actor.voice_prior=1.0", ConfigError, "model.actor.voice_prior=1.0"),
        ("curiosity.gamma=1.5", ConfigError, "curiosity.gamma"),
        ("curiosity.learning_rate_schedule=linear", ConfigError, "curiosity.learning_rate_schedule='linear'"),
        ("device=tpu", ConfigError, "device='tpu'"),
        ("scenario.path=/nonexistent/room.yaml", ScenarioError, "room.yaml"),
    ],
)
def test_semantic_checks_fail_before_anything_is_built(override, error, match):
    with pytest.raises(error, match=match):
        to_objects(composed(*override.split()))


def test_scenario_path_loads_any_file(tmp_path):
    room = tmp_path / "room.yaml"
    room.write_text(
        "name: mine\nn_agents: 1\nroom: [15.0, 15.0]\nagents:\n  - {spawn: [0.0, 0.0, 0.0], goal: [3.0, 0.0]}\n"
    )
    objs = to_objects(composed(f"scenario.path={room}"))
    assert objs["scenario"] == str(room)


@pytest.mark.parametrize(
    "overrides,expected",
    [
        (["+experiment=s3_inducement"], r"runs/s3_inducement/\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d"),
        (["resume=RUN"], r"RUN/resumes/\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d"),
        (["resume=RUN/nowhere"], r".*/inducenav-refused-resume-\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d"),
    ],
)
def test_hydra_writes_a_resumed_process_into_the_run_it_continues(overrides, expected, tmp_path):
    import re

    from hydra.core.hydra_config import HydraConfig

    (tmp_path / "config.yaml").write_text("name: old\n")  # a run folder
    overrides = [o.replace("RUN", str(tmp_path)) for o in overrides]
    expected = expected.replace("RUN", re.escape(str(tmp_path)))

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose(config_name="config", overrides=overrides, return_hydra_config=True)
        HydraConfig.instance().set_config(cfg)  # what hydra.main does before it makes the folder
        assert re.fullmatch(expected, cfg.hydra.run.dir)
