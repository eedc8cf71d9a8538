"""Sweeps (`sweeps/`): every file composes, and the real CLI runs a basic multirun and an Optuna search.

The two smoke sweeps run `python -m inducenav --config-dir sweeps -m ...` in a subprocess, as a
user would, on the smoke budget with tiny networks and without stage 2 (the protocol itself,
stage 2 included, is tested in test_experiment.py); the whole file takes about a minute on a
quiet 2-core machine.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

import inducenav.config  # noqa: F401  (registers the schema)
import inducenav.experiment
from inducenav.config import to_objects

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"
SWEEPS = ROOT / "sweeps"
EXPERIMENTS = sorted(p.stem for p in (CONF / "experiment").glob("*.yaml"))
SWEEP_FILES = {"sweep/paper_study.yaml", "sweep/optuna.yaml", "hydra/launcher/local.yaml", "hydra/launcher/slurm.yaml"}
OPTUNA_KEYS = {"algo.learning_rate", "algo.entropy_coeff", "algo.lmbda", "curiosity.strength"}
# The smoke budget, tiny networks, no stage 2: a protocol run in a few seconds.
FAST = [
    "budget=smoke",
    "progress=false",
    "protocol.stage2=false",
    "model.actor.hidden_units=32",
    "model.actor.num_layers=2",
    "model.critic.hidden_units=32",
    "model.critic.num_layers=1",
    "budget.test_episodes=10",
]


def plugin_installed(name: str) -> bool:
    return any((Path(p) / "hydra_plugins" / name).is_dir() for p in sys.path if p)


needs_optuna = pytest.mark.skipif(
    not plugin_installed("hydra_optuna_sweeper"), reason="the sweep extra is not installed: pip install -e '.[sweep]'"
)


def composed(*overrides: str):
    """The config with `sweeps/` on the search path, as `--config-dir sweeps` puts it."""
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(
            config_name="config",
            overrides=[f"hydra.searchpath=[file://{SWEEPS}]", *overrides],
            return_hydra_config=True,
        )


def cli(cwd: Path, *args: str, timeout: float = 420, check: bool = True) -> subprocess.CompletedProcess:
    """`python -m inducenav --config-dir sweeps -m <args>` in `cwd`."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    env.setdefault("WANDB_MODE", "disabled")
    result = subprocess.run(
        [sys.executable, "-m", "inducenav", "--config-dir", str(SWEEPS), "-m", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    if check:
        assert result.returncode == 0, f"exit {result.returncode}\n{result.stdout[-3000:]}\n{result.stderr[-5000:]}"
    return result


def read_success_rate(job: Path) -> float:
    """The test success rate in a run folder's `test/metrics.json`."""
    return float(json.loads((job / "test" / "metrics.json").read_text())["success_rate"]["mean"])


def job_dirs(sweep_dir: Path) -> list[Path]:
    return sorted((p for p in sweep_dir.iterdir() if p.is_dir() and not p.name.startswith(".")), key=lambda p: p.name)


# --- every file composes ---------------------------------------------------------------------


def test_every_file_under_sweeps_is_tested():
    files = {str(p.relative_to(SWEEPS)) for p in SWEEPS.rglob("*.yaml")} - {"wandb_sweep.yaml"}
    assert files == SWEEP_FILES


def test_paper_study_composes_and_covers_every_experiment_and_seed():
    cfg = composed("+sweep=paper_study")
    assert cfg.hydra.sweeper._target_.endswith("BasicSweeper")
    params = OmegaConf.to_container(cfg.hydra.sweeper.params)
    overrides = OverridesParser.create().parse_overrides([f"{k}={v}" for k, v in params.items()])
    swept = {o.get_key_element(): list(o.sweep_string_iterator()) for o in overrides}
    # `+experiment` is a valid sweeper key: the override appends the experiment group.
    assert sorted(swept["+experiment"]) == EXPERIMENTS and len(EXPERIMENTS) == 9
    assert swept["seed"] == ["0", "1", "2"]


@pytest.mark.parametrize(
    "narrowed,experiments,seeds",
    [
        ([], EXPERIMENTS, range(3)),  # the file's grid: 27 jobs
        (["+experiment=s3_no_inducement,s3_inducement", "seed=4"], ["s3_no_inducement", "s3_inducement"], [4]),
    ],
    ids=["all_27_jobs", "narrowed_on_the_command_line"],
)
def test_paper_study_launches_its_grid_through_the_cli(tmp_path, narrowed, experiments, seeds):
    # device=tpu stops every job at the config check (nothing trains): the job folders show
    # what the sweep launched. Hydra reports the failures, so the exit status is not 0.
    sweep_dir = tmp_path / "multirun"
    result = cli(
        tmp_path,
        "+sweep=paper_study",
        *narrowed,
        f"hydra.sweep.dir={sweep_dir}",
        "device=tpu",
        "logger=none",
        check=False,
    )
    assert result.returncode != 0 and "device='tpu'" in result.stderr
    names = [p.name for p in job_dirs(sweep_dir)]
    expected = {f"{e}_seed{s}" for e in experiments for s in seeds}
    assert len(names) == len(expected) and {n.split("_", 1)[1] for n in names} == expected


@needs_optuna
def test_optuna_sweep_composes():
    cfg = composed("+sweep=optuna", "+experiment=s3_inducement")
    sweeper = cfg.hydra.sweeper
    assert sweeper._target_.endswith("OptunaSweeper")
    assert sweeper.sampler._target_ == "optuna.samplers.TPESampler" and sweeper.sampler.seed is not None
    assert sweeper.direction == "maximize" and sweeper.n_jobs == 1 and sweeper.n_trials > 2
    assert sweeper.study_name == "s3_inducement"
    assert set(sweeper.params) == OPTUNA_KEYS


@needs_optuna
@pytest.mark.parametrize("end", [0, 1])
def test_optuna_search_space_ends_are_valid_configs(end):
    """Each key of the search space is a real config key and both ends of each range pass the checks."""
    params = composed("+sweep=optuna").hydra.sweeper.params
    values = []
    for key, text in params.items():
        (override,) = OverridesParser.create().parse_overrides([f"{key}={text}"])
        interval = override.value()
        assert "log" in interval.tags or key == "algo.lmbda"
        values.append(f"{key}={(interval.start, interval.end)[end]}")
    to_objects(composed("+experiment=s3_inducement", *values))


@pytest.mark.parametrize(
    "name,plugin,target",
    [("local", "hydra_joblib_launcher", "JoblibLauncher"), ("slurm", "hydra_submitit_launcher", "SlurmLauncher")],
)
def test_launcher_presets_compose(name, plugin, target):
    if not plugin_installed(plugin):
        pytest.skip(f"{plugin} is not installed: pip install -e '.[sweep]'")
    launcher = composed("+sweep=paper_study", f"hydra/launcher={name}").hydra.launcher
    assert launcher._target_.endswith(target)
    if name == "local":
        assert launcher.n_jobs == 2
    else:
        assert launcher.timeout_min > 0 and launcher.cpus_per_task and launcher.mem_gb and launcher.array_parallelism
        assert "partition" in launcher
        setup = OmegaConf.to_container(launcher.setup, resolve=True)
        assert f"export OMP_NUM_THREADS={launcher.cpus_per_task}" in setup


def test_wandb_sweep_file_runs_the_module_with_hydra_overrides():
    sweep = yaml.safe_load((SWEEPS / "wandb_sweep.yaml").read_text())
    assert sweep["method"] == "bayes"
    # The metric is what the test stage logs: `test/{key}` for key success_rate.
    assert sweep["metric"] == {"name": "test/success_rate", "goal": "maximize"}
    source = Path(inducenav.experiment.__file__).read_text()
    assert 'f"test/{key}"' in source and '"success_rate"' in source
    command = sweep["command"]
    assert command[:4] == ["${env}", "${interpreter}", "-m", "inducenav"] and command[-1] == "${args_no_hyphens}"
    assert set(sweep["parameters"]) == OPTUNA_KEYS
    # What the agent would run: the fixed overrides, then `key=value` per sampled parameter.
    sampled = [f"{key}={spec['min']}" for key, spec in sweep["parameters"].items()]
    cfg = composed(*command[4:-1], *sampled)
    assert cfg.logger.wandb.mode == "online"
    objs = to_objects(cfg)
    assert objs["algo"].learning_rate == sweep["parameters"]["algo.learning_rate"]["min"]


# --- the smoke sweeps through the CLI ---------------------------------------------------------


def test_two_job_basic_multirun(tmp_path):
    # Two seeds with the basic sweeper, run side by side by the `local` joblib preset (Hydra's
    # in-process launcher, one job after the other, where the sweep extra is not installed).
    local = plugin_installed("hydra_joblib_launcher")
    sweep_dir = tmp_path / "multirun"
    launcher = ["hydra/launcher=local"] if local else []
    cli(
        tmp_path,
        "+experiment=s3_inducement",
        "seed=0,1",
        f"hydra.sweep.dir={sweep_dir}",
        "logger=[csv]",
        *launcher,
        *FAST,
    )
    jobs = job_dirs(sweep_dir)
    assert [p.name for p in jobs] == ["0_s3_inducement_seed0", "1_s3_inducement_seed1"]
    seeds = []
    for job in jobs:
        for path in ("config.yaml", "stage1/result.json", "test/metrics.json"):
            assert (job / path).exists(), job / path
        seeds.append(OmegaConf.load(job / "config.yaml").seed)
        assert 0.0 <= read_success_rate(job) <= 1.0
        # the metric that sweeps/wandb_sweep.yaml maximises is logged (here by the CSV logger)
        assert list((job / "logs" / "csv").rglob("test/success_rate.csv")), "test/success_rate was not logged"
        if local and "OMP_NUM_THREADS" not in os.environ and (os.cpu_count() or 1) >= 2:
            # joblib gives each of the n_jobs=2 workers its share of the cores, not all of them
            assert json.loads((job / "meta.json").read_text())["torch_threads"] <= os.cpu_count() // 2
    assert seeds == [0, 1]


@needs_optuna
def test_two_trial_optuna_sweep(tmp_path):
    sweep_dir = tmp_path / "multirun"
    cli(
        tmp_path,
        "+sweep=optuna",
        "+experiment=s3_inducement",
        "hydra.sweeper.n_trials=2",
        f"hydra.sweep.dir={sweep_dir}",
        "logger=none",
        *FAST,
    )
    results = OmegaConf.load(sweep_dir / "optimization_results.yaml")
    assert 0.0 <= results.best_value <= 1.0
    assert set(results.best_params) == OPTUNA_KEYS
    jobs = job_dirs(sweep_dir)
    assert [p.name for p in jobs] == ["0_s3_inducement_seed0", "1_s3_inducement_seed0"]
    trials = []
    for job in jobs:
        assert (job / "test" / "metrics.json").exists(), job
        cfg = OmegaConf.load(job / "config.yaml")
        trials.append({key: OmegaConf.select(cfg, key) for key in OPTUNA_KEYS})
        assert read_success_rate(job) <= results.best_value
    assert trials[0] != trials[1]  # two different proposals
    best = {key: float(value) for key, value in results.best_params.items()}
    assert any(all(trial[k] == pytest.approx(best[k]) for k in OPTUNA_KEYS) for trial in trials)


@pytest.fixture(scope="module")
def study(load_benchmark):
    return load_benchmark("paper_study")


def test_the_paper_study_plan_has_three_seeds_for_s3_and_s2_2_and_one_seed_of_all_first(study):
    plan = study.load_plan(study.DEFAULT_PLAN)
    assert plan.budget is None and all(p.overrides == () for p in plan.experiments.values())
    runs = study.planned_runs(plan, None, None)
    experiments = {p.stem for p in (Path(__file__).resolve().parents[1] / "conf" / "experiment").glob("*.yaml")}
    assert {name for name, _ in runs} == experiments  # every experiment of conf/experiment, no other
    assert len(runs) == len(set(runs)) == 17
    seeds = {name: sorted(s for n, s in runs if n == name) for name in experiments}
    assert all(seeds[n] == [0, 1, 2] for n in ("s3_inducement", "s3_no_inducement", "s2_2_inducement"))
    assert seeds["s2_2_no_inducement"] == [0, 1, 2] and seeds["s1_ideal"] == [0]
    assert [s for _, s in runs[:9]] == [0] * 9  # a study stopped early still has every experiment
    assert study.planned_runs(plan, {"s3_inducement"}, [1, 2]) == [("s3_inducement", 1), ("s3_inducement", 2)]
    # Given seeds replace the plan's, also for an experiment the plan runs once.
    assert study.planned_runs(plan, {"s1_ideal", "s1_inducement"}, [1, 2]) == [
        ("s1_inducement", 1), ("s1_ideal", 1), ("s1_inducement", 2), ("s1_ideal", 2),
    ]  # fmt: skip
    with pytest.raises(SystemExit, match="s3_inducment"):
        study.planned_runs(plan, {"s3_inducment"}, None)


def test_the_cloned_plan_runs_the_same_17_runs_at_cpu_finetune_cloning_each_walled_variant_its_own_way_and_s1_quiet(
    study,
):
    plan = study.load_plan(study.PLANS / "cloned.yaml")
    paper = study.load_plan(study.DEFAULT_PLAN)
    assert plan.budget == "cpu_finetune"
    assert study.planned_runs(plan, None, None) == study.planned_runs(paper, None, None)
    cloned = {name: dict(o.split("=", 1) for o in p.overrides) for name, p in plan.experiments.items()}
    assert cloned["s3_inducement"] == {"imitation": "s3_scripted"}
    assert cloned["s2_2_no_inducement"] == {"imitation": "s2_lower_route"}
    assert cloned["s2_1_no_inducement"] == {"imitation": "s2_upper_route"}
    lane = {"imitation": "s2_corridor", "imitation.options.lane_from_x": "-2.2"}
    assert cloned["s2_2_inducement"] == cloned["s2_1_inducement"] == lane
    assert cloned["s1_inducement"] == {"model.actor.voice_prior": "0.02"}
    assert not any(cloned[n] for n in ("s3_no_inducement", "s1_no_inducement", "s1_ideal"))


def _flat(tree, prefix=""):
    out = {}
    for key, value in tree.items():
        out |= _flat(value, f"{prefix}{key}.") if isinstance(value, dict) else {f"{prefix}{key}": value}
    return out


def test_the_runs_of_results_paper_study_cloned_are_what_the_cloned_plan_composes(study):
    """The combined report (`results/paper-study-cloned/sources.txt`: runs of several studies) stands for
    the cloned plan: each run's saved config is what the plan composes for its experiment and seed, up to
    the display keys and the demonstrator options a config file exposed after the run (which must then
    equal the demonstrator's own default)."""
    import inspect

    from inducenav.evaluation.scripted import S2Demonstrator, s3_demonstrator

    plan = study.load_plan(study.PLANS / "cloned.yaml")
    sources = (ROOT / "results" / "paper-study-cloned" / "sources.txt").read_text().split()
    assert {Path(s).name.rsplit("_seed", 1)[0] for s in sources} == set(plan.experiments)
    defaults = {
        name: param.default
        for build in (S2Demonstrator, s3_demonstrator)
        for name, param in inspect.signature(build).parameters.items()
        if param.default is not inspect.Parameter.empty
    }
    for source in sources:
        name, seed = Path(source).name.rsplit("_seed", 1)
        overrides = study.new_run_overrides(name, int(seed), plan.budget, list(plan.experiments[name].overrides))
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            planned = _flat(OmegaConf.to_container(compose(config_name="config", overrides=overrides), resolve=True))
        saved = _flat(OmegaConf.to_container(inducenav.experiment.load_run_config(ROOT / source), resolve=True))
        for key in sorted(set(planned) | set(saved)):
            if key == "progress" or key.startswith("logger."):
                continue
            if key.startswith("imitation.options.") and key not in saved:
                option = key.removeprefix("imitation.options.")
                assert np.allclose(planned[key], defaults[option]), (source, key)
                continue
            assert planned.get(key, "<absent>") == saved.get(key, "<absent>"), (source, key)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "experiments: {s3_inducment: {seeds: 1}}",
            "experiments.s3_inducment: unknown experiment; allowed: .*s3_inducement",
        ),
        ("experiments: {s3_inducement: {seeds: 0}}", r"experiments.s3_inducement.seeds=0: .*integer >= 1"),
        ("experiments: {s3_inducement: {seeds: two}}", r"experiments.s3_inducement.seeds='two'"),
        (
            "experiments: {s3_inducement: {seeds: 1, overrides: imitation=off}}",
            r"s3_inducement.overrides='imitation=off'",
        ),
        (
            "experiments: {s3_inducement: {seeds: 1, overrides: [imitation]}}",
            r"s3_inducement.overrides=\['imitation'\]",
        ),
        ("experiments: {s3_inducement: {seeds: 1, seed: 2}}", r"experiments.s3_inducement=.*'seeds' and optionally"),
        ("experiments: {s3_inducement: 3}", r"experiments.s3_inducement=3"),
        ("experiment: {s3_inducement: {seeds: 1}}", r"unknown key\(s\) \['experiment'\]"),
        ("budget: [cpu]\nexperiments: {s3_inducement: {seeds: 1}}", r"budget=\['cpu'\]"),
        ("experiments: {}", r"experiments=\{\}"),
        ("[1, 2]", "a plan is a mapping"),
        ("experiments: {s3_inducement: {seeds: 1}", "cannot read it"),
    ],
)
def test_a_bad_plan_file_is_refused_naming_the_file_the_key_and_what_is_allowed(study, tmp_path, text, message):
    path = tmp_path / "plan.yaml"
    path.write_text(text)
    with pytest.raises(SystemExit, match=message) as error:
        study.load_plan(path)
    assert str(path) in str(error.value)


def test_a_study_checks_every_new_run_before_the_first_starts_and_names_the_one_that_cannot(
    study, tmp_path, monkeypatch
):
    plan = tmp_path / "plan.yaml"
    # The second experiment's demonstrator scripts S3: it cannot solve S2-2, which is found before any run starts.
    plan.write_text(
        "experiments:\n"
        "  s3_inducement: {seeds: 1, overrides: [imitation=s3_scripted]}\n"
        "  s2_2_inducement: {seeds: 1, overrides: [imitation=s3_scripted, imitation.episodes=2]}\n"
    )
    started = []
    monkeypatch.setattr(study, "run_one", lambda *args: started.append(args))
    argv = ["paper_study.py", "--plan", str(plan), "--out", str(tmp_path / "out"), "--work", str(tmp_path / "work")]
    monkeypatch.setattr(sys, "argv", [*argv, "budget=smoke"])
    with pytest.raises(
        SystemExit, match=r"s2_2_inducement seed 0 \(.*\): imitation.demonstrator='s3_scripted' converges in 0%"
    ):
        study.main()
    # A bad option value, a bad override of the command line, each named.
    monkeypatch.setattr(sys, "argv", [*argv, "--only", "s3_inducement", "imitation.options.call_distance=far"])
    with pytest.raises(SystemExit, match="s3_inducement seed 0 .*call_distance"):
        study.main()
    monkeypatch.setattr(sys, "argv", [*argv, "--only", "s3_inducement", "budget.stage2_episodes=-1"])
    with pytest.raises(SystemExit, match=r"budget.stage2_episodes=-1 must be >= 0"):
        study.main()
    assert started == [] and not (tmp_path / "work").exists()  # nothing ran, nothing was made

    # Checked, they run with the plan's overrides, then those of the command line.
    monkeypatch.setattr(study, "run_one", lambda *args: started.append(args) or {"run_dir": str(tmp_path / "x")})
    monkeypatch.setattr(study, "git", lambda *args: "")
    monkeypatch.setattr(study, "host", lambda: {})
    monkeypatch.setattr(study.subprocess, "run", lambda *args, **kwargs: None)  # the report
    monkeypatch.setattr(sys, "argv", [*argv, "--only", "s3_inducement", "budget=smoke", "curiosity=off"])
    study.main()
    assert [(name, seed, budget, extra) for name, seed, budget, _, extra in started] == [
        ("s3_inducement", 0, "cpu", ["imitation=s3_scripted", "budget=smoke", "curiosity=off"])
    ]


def test_each_paper_study_invocation_records_its_machine_and_each_run_where_it_ran(study, tmp_path, monkeypatch):
    out, work = tmp_path / "out", tmp_path / "work"
    out.mkdir()
    (out / "study.json").write_text(json.dumps({"runs": {}, "machine": {"cpu": "written by an old version"}}))

    def fake_run(name, seed, budget, work_dir, extra):  # a finished run, as the experiment writes it
        run_dir = work_dir / f"{name}_seed{seed}"
        run_dir.mkdir(parents=True)
        meta = {
            "git_commit": f"c{seed}",
            "cpu": f"cpu{seed}",
            "precision": ["bfloat16", "float32"][seed],
            "hostname": f"host{seed}",
            "cpu_flags": [["avx2", "avx512_bf16"], ["avx2"]][seed],
        }
        (run_dir / "meta.json").write_text(json.dumps(meta))
        (run_dir / ".hydra").mkdir()
        (run_dir / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump([f"seed={seed}", *extra]))
        return {"experiment": name, "seed": seed, "run_dir": str(run_dir), "returncode": 0, "wall_s": 1.0}

    monkeypatch.setattr(study, "run_one", fake_run)
    monkeypatch.setattr(study, "git", lambda *args: "")
    monkeypatch.setattr(study.subprocess, "run", lambda *args, **kwargs: None)  # the report
    for seed, cpu in ((0, "first machine"), (1, "second machine")):
        monkeypatch.setattr(study, "host", lambda cpu=cpu: {"cpu": cpu})
        monkeypatch.setattr(sys, "argv", ["paper_study.py", "--out", str(out), "--work", str(work),
                                          "--only", "s3_inducement", "--seeds", str(seed)]
                                          + ["curiosity=off"] * seed)  # fmt: skip
        study.main()
    saved = json.loads((out / "study.json").read_text())
    assert saved["machine"] == {"cpu": "written by an old version"}  # kept, not overwritten
    assert [inv["machine"]["cpu"] for inv in saved["invocations"]] == ["first machine", "second machine"]
    runs = saved["runs"]
    assert (runs["s3_inducement_seed0"]["cpu"], runs["s3_inducement_seed0"]["precision"]) == ("cpu0", "bfloat16")
    assert (runs["s3_inducement_seed1"]["cpu"], runs["s3_inducement_seed1"]["commit"]) == ("cpu1", "c1")
    # hosts that share a processor name differ in what they multiply with, and the record says so
    assert (runs["s3_inducement_seed0"]["hostname"], runs["s3_inducement_seed0"]["cpu_flags"]) == (
        "host0",
        ["avx2", "avx512_bf16"],
    )
    assert runs["s3_inducement_seed1"]["cpu_flags"] == ["avx2"]
    # ... and what each run was made with, as Hydra kept it (the default plan adds nothing; the command line, its own)
    assert runs["s3_inducement_seed0"]["overrides"] == ["seed=0"]
    assert runs["s3_inducement_seed1"]["overrides"] == ["seed=1", "curiosity=off"]


def test_a_run_the_study_resumes_is_marked_so_its_wall_time_reads_as_partial(study, tmp_path, monkeypatch):
    commands = []

    def run(command, **kwargs):
        commands.append(command)
        return SimpleNamespace(returncode=0)

    monkeypatch.setattr(study.subprocess, "run", run)
    fresh = study.run_one("s3_inducement", 0, "smoke", tmp_path, [])
    (tmp_path / "s3_inducement_seed1").mkdir()
    (tmp_path / "s3_inducement_seed1" / "config.yaml").write_text("name: s3_inducement\n")  # begun, not finished
    resumed = study.run_one("s3_inducement", 1, "smoke", tmp_path, [])
    assert "resumed" not in fresh and resumed["resumed"] is True
    assert commands[1][3] == f"resume={tmp_path / 's3_inducement_seed1'}"
