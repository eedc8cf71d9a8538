"""The paper's protocol for one experiment, in one run folder (DESIGN.md "Runs are folders").

    stage 1: train on the random-spawn variant for budget.stage1_frames (the ideal: set spawns)
    stage 2: continue on the set spawn for budget.stage2_episodes episodes
    test:    evaluate budget.test_episodes episodes on the set spawn

A run folder holds `config.yaml` (the resolved config), `meta.json` (git commit, package
versions, machine), `logs/`, `stage1/` and `stage2/` (checkpoints and `result.json`), and
`test/` (the evaluation). `resume=<run folder>` continues a killed run: a finished stage is
not redone, an unfinished one restarts from its last checkpoint.
"""

from __future__ import annotations

import fcntl
import json
import os
import platform
import random
import subprocess
import time
from importlib import metadata
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.checkpoint import CheckpointError, resolve_checkpoint_path

from inducenav.config import InduceNavConfig, to_objects
from inducenav.hardware import host
from inducenav.sim.config import ConfigError

RESULT_FILE = "result.json"


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def run_metadata() -> dict[str, Any]:
    """What reproduces the run: the code's commit and the versions of what it ran on."""
    repo = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, timeout=10).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    packages = {}
    for name in ("inducenav", "torch", "torchrl", "tensordict", "numpy", "hydra-core", "pettingzoo", "wandb"):
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            packages[name] = None
    return {
        "git_commit": git("rev-parse", "HEAD") or None,
        "git_dirty": bool(git("status", "--porcelain")),
        "packages": packages,
        **host(),
        "torch_threads": torch.get_num_threads(),
        "started": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def make_loggers(cfg: DictConfig, run_dir: Path) -> list:
    """The torchrl loggers the config enables (`logger=[csv,wandb]`; `logger=none`)."""
    from torchrl.record.loggers import CSVLogger, TensorboardLogger, WandbLogger

    loggers = []
    log_dir = run_dir / "logs"
    if cfg.logger.csv is not None and cfg.logger.csv.enabled:
        loggers.append(CSVLogger(exp_name=cfg.name, log_dir=str(log_dir / "csv")))
    if cfg.logger.tensorboard is not None and cfg.logger.tensorboard.enabled:
        loggers.append(TensorboardLogger(exp_name=cfg.name, log_dir=str(log_dir / "tensorboard")))
    wandb = cfg.logger.wandb
    if wandb is not None and wandb.mode != "disabled":
        os.environ.setdefault("WANDB_SILENT", "true")
        (log_dir / "wandb").mkdir(parents=True, exist_ok=True)
        run_id = f"{cfg.name}-{run_dir.name}".replace("/", "-")
        loggers.append(
            WandbLogger(
                exp_name=f"{cfg.name}/{run_dir.name}",
                offline=wandb.mode == "offline",
                save_dir=str(log_dir / "wandb"),
                id=run_id,
                project=wandb.project,
                resume="allow",
                config=OmegaConf.to_container(cfg, resolve=True),
            )
        )
    return loggers


def load_run_config(run_dir: Path) -> DictConfig:
    """The saved config of a run folder, checked against the schema."""
    path = run_dir / "config.yaml"
    if not run_dir.exists():
        raise ConfigError(f"resume={str(run_dir)!r} does not exist")
    if not path.exists():
        raise ConfigError(f"resume={str(run_dir)!r}: no config.yaml there; is it a run folder?")
    return OmegaConf.merge(OmegaConf.structured(InduceNavConfig), OmegaConf.load(path))


def build_trainer(cfg: DictConfig, loggers=()):
    from inducenav.training.trainer import POCATrainer

    objs = to_objects(cfg)
    trainer = POCATrainer(
        objs["scenario"],
        objs["env"],
        objs["algo"],
        objs["model"],
        objs["curiosity"],
        imitation=objs["imitation"],
        num_envs=objs["budget"].num_envs,
        seed=cfg.seed,
        device=cfg.device,
        loggers=loggers,
    )
    return trainer, objs


def _relative_to(path: Path, folder: Path) -> str:
    """`path` relative to `folder` when inside it (a run folder's own files move with it), else absolute."""
    try:
        return str(path.resolve().relative_to(folder.resolve()))
    except ValueError:
        return str(path.resolve())


def has_checkpoint(directory: Path) -> bool:
    return directory.is_dir() and any(p.name.startswith("checkpoint") for p in directory.iterdir())


def _write_json(path: Path, data: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, default=float))


#: The only command-line keys that may accompany `resume=`: the rest of a resumed run's config is the one
#: saved in its folder.
RESUME_KEYS = ("resume", "progress")


def check_resume_overrides(overrides: list[str]) -> None:
    """Refuse overrides that `resume=` would silently ignore (a resumed run keeps its saved config)."""
    ignored = [o for o in overrides if o.split("=", 1)[0].lstrip("+~") not in RESUME_KEYS]
    if ignored:
        raise ConfigError(
            f"resume= continues a run with the config saved in its folder, so {ignored} would be ignored; "
            f"only {', '.join(RESUME_KEYS)} may go with it. To change the config, start a new run."
        )


def initial_checkpoints(path: str | Path) -> Path:
    """The checkpoints `init_from=path` starts from: a run folder's last trained stage (stage2, else
    stage1), or a checkpoint directory itself."""
    path = Path(path)
    for candidate in (path / "stage2" / "checkpoints", path / "stage1" / "checkpoints", path):
        if has_checkpoint(candidate):
            return candidate
    if (path / "manifest.json").exists():
        return path
    raise ConfigError(
        f"init_from={str(path)!r}: no checkpoints there; expected a run folder (with stage1/ or stage2/ "
        "checkpoints) or a checkpoint directory"
    )


#: The test's episodes draw from seed `cfg.seed + TEST_SEED_OFFSET`: a stream no training stage uses.
TEST_SEED_OFFSET = 1_000_003
#: Stage 2's validation episodes draw from `cfg.seed + VALIDATION_SEED_OFFSET`: neither training's nor the test's.
VALIDATION_SEED_OFFSET = 2_000_003
LOCK_FILE = ".lock"
#: Under the first stage's folder of an `init_from=` run: the checkpoint it started from.
STARTED_FROM_FILE = "started_from.json"
#: Under `stage2/`: the checkpoint that scored best on the validation episodes (`Validation`).
BEST_DIR = "best"


def lock_run_dir(run_dir: Path) -> TextIO:
    """Hold `run_dir/.lock` exclusively while this process runs there; returns the open lock file.

    Why: two processes training in one run folder (a resume started while the run still trains, a
    study restarted beside its first invocation) would interleave checkpoints and results. The
    second is refused before it writes anything. An OS lock (`flock`), so a killed process never
    leaves a stale one behind.
    """
    handle = open(run_dir / LOCK_FILE, "a+")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        holder = handle.read().strip() or "another process"
        handle.close()
        raise ConfigError(
            f"run folder {str(run_dir)!r} is in use by {holder}: one process at a time may train or resume "
            "there; wait for it to end (or stop it) and resume then"
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"process {os.getpid()} on {platform.node()}\n")
    handle.flush()
    return handle


def protocol_test(
    policy, cfg: DictConfig, scenario, set_spawn, out_dir: Path, *, tested: str, checkpoint: Path | None, run_dir: Path
) -> dict[str, Any]:
    """The protocol's test of `policy` into `out_dir`: the run's `budget.test_episodes` set-spawn
    episodes, sampled or deterministic as its `protocol.deterministic_test`, from its test seed.
    `metrics.json` also says which weights the numbers are of (`tested_policy`): `tested` (last or
    best) and the `checkpoint` they were loaded from, relative to `run_dir`."""
    from inducenav.evaluation import evaluate
    from inducenav.evaluation.metrics import write_metrics

    metrics = evaluate(policy, scenario, set_spawn, out_dir, **protocol_test_settings(cfg), device=cfg.device)
    metrics["tested_policy"] = {
        "policy": tested,
        "checkpoint": None if checkpoint is None else _relative_to(Path(checkpoint), run_dir),
    }
    write_metrics(metrics, out_dir / "metrics.json")
    return metrics


def protocol_test_settings(cfg: DictConfig) -> dict[str, Any]:
    """The run's test episodes as `evaluate` takes them: `budget.test_episodes` of them, sampled or
    deterministic as `protocol.deterministic_test`, from the run's test seed."""
    return {
        "episodes": int(cfg.budget.test_episodes),
        "deterministic": bool(cfg.protocol.deterministic_test),
        "seed": int(cfg.seed) + TEST_SEED_OFFSET,
    }


def tested_policy(path: Path, run_dir: Path) -> dict[str, str | None]:
    """Which weights an evaluation of `path` (the run folder or one of its checkpoints) measures, in the
    protocol test's `tested_policy` form: the run's last policy, stage 2's kept one, or another checkpoint,
    named as the checkpoint `load_trainer` restores (the protocol's test names the one it loaded)."""
    if path.resolve() == run_dir.resolve():
        checkpoints = last_policy_checkpoints(run_dir)
        named = None if checkpoints is None else _relative_to(resolve_checkpoint_path(checkpoints), run_dir)
        return {"policy": "last", "checkpoint": named}
    try:
        path = resolve_checkpoint_path(path)
    except FileNotFoundError:  # not a checkpoint itself: named as given
        pass
    checkpoint = _relative_to(path, run_dir)
    policy = "best" if Path(checkpoint).parts[:2] == ("stage2", BEST_DIR) else "checkpoint"
    return {"policy": policy, "checkpoint": checkpoint}


def run_experiment(cfg: DictConfig, run_dir: str | Path) -> float:
    """Run (or resume) the protocol; returns the test success rate (the sweepers' objective)."""
    run_dir = Path(run_dir)
    progress = cfg.progress
    if cfg.resume:
        run_dir = Path(cfg.resume)
        cfg = load_run_config(run_dir)
        cfg.progress = progress
    trainer, objs = build_trainer(cfg)  # every check runs here, before anything is written
    # init_from: the first stage starts from another run's weights, normalisers, optimiser and counters
    # (checked only while that stage has not begun: a resumed run no longer needs its source).
    first_stage = "stage1" if cfg.protocol.stage1 else "stage2"
    first_stage_begun = (
        has_checkpoint(run_dir / first_stage / "checkpoints") or (run_dir / first_stage / RESULT_FILE).exists()
    )
    init = initial_checkpoints(cfg.init_from) if cfg.get("init_from") and not first_stage_begun else None
    seed_everything(cfg.seed)
    run_dir.mkdir(parents=True, exist_ok=True)
    with lock_run_dir(run_dir):
        return _run_protocol(cfg, run_dir, trainer, objs, init, progress)


def _run_protocol(cfg: DictConfig, run_dir: Path, trainer, objs: dict, init: Path | None, progress: bool) -> float:
    """The stages and the test in a run folder this process holds: a finished stage is not redone, a
    begun one resumes from its checkpoints, the test runs once."""
    if not (run_dir / "config.yaml").exists():
        if cfg.get("init_from"):  # saved absolute: a resume from another directory finds the same source
            cfg.init_from = str(Path(cfg.init_from).resolve())
        OmegaConf.save(cfg, run_dir / "config.yaml", resolve=True)
        _write_json(run_dir / "meta.json", run_metadata() | {"precision": trainer.precision})
    trainer.loggers = make_loggers(cfg, run_dir)
    budget, protocol, env = objs["budget"], objs["protocol"], objs["env"]
    set_spawn = env.replace(spawn="set")
    stages = []
    if protocol.stage1:
        stages.append(("stage1", env.replace(spawn=protocol.stage1_spawn), budget.stage1_frames, None))
    if protocol.stage2 and budget.stage2_episodes > 0:
        # Episodes end at the time limit or earlier: budget the frames of full-length episodes.
        frames = budget.stage2_episodes * set_spawn.max_steps
        stages.append(("stage2", set_spawn, frames, budget.stage2_episodes))
    validation = None
    if budget.validation_episodes > 0:
        from inducenav.training.trainer import Validation

        validation = Validation(
            episodes=budget.validation_episodes,
            interval=budget.validation_interval,
            seed=cfg.seed + VALIDATION_SEED_OFFSET,
            deterministic=protocol.deterministic_test,
            criterion=budget.validation_criterion,
        )
    last_checkpoints = init
    finished = []  # the parts an earlier process had finished, not redone
    try:
        for stage, stage_env, frames, episodes in stages:
            stage_dir = run_dir / stage
            checkpoints = stage_dir / "checkpoints"
            if (stage_dir / RESULT_FILE).exists():  # finished: not redone
                last_checkpoints = checkpoints
                finished.append(stage)
                continue
            if last_checkpoints is not None and not has_checkpoint(checkpoints):
                try:
                    # Start from the end of the previous stage, with its random state when it is this run's
                    # own (so a run restarted between its stages draws what it would have drawn).
                    loaded = trainer.load(last_checkpoints, rng=last_checkpoints is not init)
                    if last_checkpoints is init:  # which of the source's checkpoints, as it was then
                        source = {"init_from": cfg.init_from, "checkpoint": str(loaded)}
                        _write_json(stage_dir / STARTED_FROM_FILE, source)
                        print(f"{stage} starts from {loaded}")
                except CheckpointError as error:
                    if last_checkpoints is not init:
                        raise
                    raise ConfigError(
                        f"init_from={cfg.init_from!r} cannot start this run: {error}. The source must have "
                        "this run's networks and optimiser: the same model.* sizes and curiosity on or off alike"
                    ) from error
            metrics = trainer.fit(
                frames,
                env_config=stage_env,
                stage=stage,
                checkpoint_dir=checkpoints,
                checkpoint_interval=budget.checkpoint_interval,
                resume=checkpoints if has_checkpoint(checkpoints) else None,
                progress=progress,
                max_episodes=episodes,
                # Stage 2 keeps its best policy on held-out episodes beside its last (protocol.test_policy picks).
                best_dir=stage_dir / BEST_DIR if stage == "stage2" else None,
                validation=validation,
            )
            _write_json(
                stage_dir / RESULT_FILE,
                # The stage's seconds over every process that trained it (a resumed stage's too).
                {"metrics": metrics, "counters": dict(trainer.counters), "wall_time_s": metrics["time/stage_s"]},
            )
            last_checkpoints = checkpoints
        if not protocol.test:
            return float("nan")
        test_dir = run_dir / "test"
        if not (test_dir / "metrics.json").exists():
            if protocol.test_policy == "best":
                best = run_dir / "stage2" / BEST_DIR
                if not has_checkpoint(best):
                    raise ConfigError(
                        f"protocol.test_policy=best: {str(best)!r} holds no checkpoint (a run folder from before "
                        "stage 2 kept its best policy); test it with protocol.test_policy=last"
                    )
                tested = trainer.load(best)
            else:
                tested = trainer.load(last_checkpoints) if last_checkpoints is not None else None
            from inducenav.evaluation import format_summary

            metrics = protocol_test(
                trainer.policy,
                cfg,
                objs["scenario"],
                set_spawn,
                test_dir,
                tested=protocol.test_policy,
                checkpoint=tested,
                run_dir=run_dir,
            )
            print(format_summary(metrics))
            for logger in trainer.loggers:
                for key in ("success_rate", "convergence_time", "collisions_per_50_episodes", "voice_reminders_target"):
                    if isinstance(metrics.get(key), dict) and metrics[key].get("mean") is not None:
                        logger.log_scalar(f"test/{key}", float(metrics[key]["mean"]), step=trainer.counters["frames"])
        else:
            finished.append("test")
        metrics = json.loads((test_dir / "metrics.json").read_text())
        if len(finished) == len(stages) + 1:
            print(f"{run_dir}: {', '.join(finished)} were already done; nothing to resume")
        return float(metrics["success_rate"]["mean"])
    finally:
        for logger in trainer.loggers:
            experiment = getattr(logger, "experiment", None)
            if hasattr(experiment, "finish"):
                experiment.finish()


def find_run_dir(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if (candidate / "config.yaml").exists():
            return candidate
    raise FileNotFoundError(f"{str(path)!r} is not inside a run folder (no config.yaml found above it)")


def load_trainer(path: str | Path):
    """`(trainer, objs, run dir)` of a run folder or one of its checkpoints, networks restored:
    the newest checkpoint of the last stage that has one, unless one is given."""
    path = Path(path)
    run_dir = find_run_dir(path)
    cfg = load_run_config(run_dir)
    trainer, objs = build_trainer(cfg)
    if path == run_dir:
        checkpoints = last_policy_checkpoints(run_dir)
        if checkpoints is None:
            raise FileNotFoundError(f"run folder {str(run_dir)!r} has no checkpoint yet")
        trainer.load(checkpoints)
    else:
        trainer.load(path)
    return trainer, objs, run_dir


def last_policy_checkpoints(run_dir: Path) -> Path | None:
    """The checkpoint folder of a run's last policy: its last stage's that holds one (None if none does)."""
    for stage in ("stage2", "stage1"):
        if has_checkpoint(run_dir / stage / "checkpoints"):
            return run_dir / stage / "checkpoints"
    return None


def load_policy(path: str | Path):
    """`(policy, scenario, set-spawn env config, run dir)` of a run folder or one of its
    checkpoints (see `load_trainer`)."""
    trainer, objs, run_dir = load_trainer(path)
    return trainer.policy, objs["scenario"], objs["env"].replace(spawn="set"), run_dir
