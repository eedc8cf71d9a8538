"""The protocol end to end on the smoke budget: run folder, reproducibility, resume."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

import inducenav.config  # noqa: F401
from inducenav.experiment import load_policy, run_experiment
from inducenav.hardware import MATMUL_FLAGS

CONF = str(Path(__file__).resolve().parents[1] / "conf")
FAST = [
    "budget=smoke",
    "logger=[csv]",
    "progress=false",
    "model.actor.hidden_units=32",
    "model.actor.num_layers=2",
    "model.critic.hidden_units=32",
    "model.critic.num_layers=1",
    "budget.test_episodes=12",
]


def composed(*overrides):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose(config_name="config", overrides=[*FAST, *overrides])


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("runs") / "s3"
    value = run_experiment(composed("+experiment=s3_inducement", "seed=5"), run_dir)
    return run_dir, value


def test_the_run_folder_is_complete(smoke_run):
    run_dir, value = smoke_run
    for path in (
        "config.yaml",
        "meta.json",
        "stage1/result.json",
        "stage2/result.json",
        "test/metrics.json",
        "test/episodes.csv",
        "logs/csv",
    ):
        assert (run_dir / path).exists(), path
    assert any((run_dir / "stage1" / "checkpoints").iterdir())
    meta = json.loads((run_dir / "meta.json").read_text())
    assert meta["packages"]["torch"] and "git_commit" in meta
    assert isinstance(meta["cpu"], str) and meta["cpu_count"] >= 1
    assert isinstance(meta["hostname"], str) and set(meta["cpu_flags"]) <= set(MATMUL_FLAGS)
    metrics = json.loads((run_dir / "test" / "metrics.json").read_text())
    assert value == metrics["success_rate"]["mean"]
    stage2 = json.loads((run_dir / "stage2" / "result.json").read_text())
    stage1 = json.loads((run_dir / "stage1" / "result.json").read_text())
    # Stage 2 ran its budget of episodes (counters are cumulative over the stages).
    assert stage2["counters"]["episodes"] - stage1["counters"]["episodes"] >= 8


def test_stage2_keeps_its_best_validated_policy_beside_its_last(smoke_run):
    from inducenav.experiment import BEST_DIR, has_checkpoint

    run_dir, _ = smoke_run
    assert has_checkpoint(run_dir / "stage2" / BEST_DIR)
    stage2 = json.loads((run_dir / "stage2" / "result.json").read_text())
    stage1 = json.loads((run_dir / "stage1" / "result.json").read_text())
    best = stage2["metrics"]
    assert 1 <= best["best/iteration"] <= stage2["counters"]["iterations"] - stage1["counters"]["iterations"]
    assert 0.0 <= best["best/success_rate"] <= 1.0 and 0.0 < best["best/convergence_time"] <= 30.0
    # Validated every iteration (budget=smoke) and logged: the kept one is the best of them.
    logged = next(run_dir.glob("logs/csv/*/scalars/stage2/validation/success_rate.csv")).read_text().splitlines()
    assert len(logged) == stage2["counters"]["iterations"] - stage1["counters"]["iterations"]
    assert best["best/success_rate"] == max(float(line.split(",")[1]) for line in logged)
    # Beside it, the same episodes' safe success (never above success) and collisions.
    folder = next(run_dir.glob("logs/csv/*/scalars/stage2/validation"))
    series = {
        name: [float(line.split(",")[1]) for line in (folder / f"{name}.csv").read_text().splitlines()]
        for name in ("success_rate", "safe_success_rate", "collisions_per_50_episodes")
    }
    assert len(series["safe_success_rate"]) == len(logged) == len(series["collisions_per_50_episodes"])
    for success, safe, collisions in zip(*series.values(), strict=True):
        assert 0.0 <= safe <= success and collisions >= 0.0
    # The test measures the last policy unless told otherwise, and says so.
    tested = json.loads((run_dir / "test" / "metrics.json").read_text())["tested_policy"]
    assert tested["policy"] == "last" and tested["checkpoint"].startswith("stage2/checkpoints/checkpoint-")


def test_validation_ranks_success_first_then_convergence_time():
    from inducenav.training.trainer import Validation, validation_rates, validation_score

    def score(records):
        return validation_score(validation_rates(records))

    def episodes(*outcomes):
        return [{"success": ok, "convergence_time": t, "crashes_wall": 0, "crashes_agent": 0} for ok, t in outcomes]

    fast_fail = score(episodes((True, 9.0), (False, 30.0)))
    slow_win = score(episodes((True, 20.0), (True, 22.0)))
    fast_win = score(episodes((True, 12.0), (True, 12.0)))
    assert fast_fail == (0.5, -19.5) and fast_fail < slow_win < fast_win
    with pytest.raises(ValueError, match="episodes >= 1 and interval >= 1"):
        Validation(episodes=0, interval=10, seed=0)
    with pytest.raises(ValueError, match=r"criterion 'fastest' is not allowed: one of \('success', 'safe_success'\)"):
        Validation(episodes=10, interval=10, seed=0, criterion="fastest")


def test_safe_success_counts_an_episode_only_if_nothing_crashed_in_it():
    from inducenav.training.trainer import validation_rates, validation_score

    def score(records, criterion):
        return validation_score(validation_rates(records), criterion)

    def episode(success, time, wall=0, agent=0):
        return {"success": success, "convergence_time": time, "crashes_wall": wall, "crashes_agent": agent}

    # converged, then an agent walked off its goal into a wall; converged cleanly; two agents collided and failed
    records = [episode(True, 9.0, wall=1), episode(True, 10.0), episode(False, 30.0, agent=2)]
    assert score(records, "success") == (pytest.approx(2 / 3), pytest.approx(-49 / 3))
    assert score(records, "safe_success") == (pytest.approx(1 / 3), pytest.approx(-49 / 3))
    assert validation_rates(records)["collisions_per_50_episodes"] == pytest.approx(50.0)  # 3 crashes in 3 episodes
    # the crash-free policy ranks above the faster one whose converged group later crashes, only by safe success
    crashing = [episode(True, 9.0, wall=1), episode(True, 9.0)]
    clean = [episode(True, 11.0), episode(True, 11.0)]
    assert score(crashing, "success") > score(clean, "success")
    assert score(crashing, "safe_success") < score(clean, "safe_success")
    with pytest.raises(ValueError, match="criterion 'fastest' is not allowed"):
        score(clean, "fastest")


def test_validation_only_watches_training(smoke_run, tmp_path):
    # The same run without validation trains to the same numbers: validating leaves training's
    # random state and data alone. It keeps no best policy then.
    run_dir, _ = smoke_run
    plain = tmp_path / "plain"
    run_experiment(composed("+experiment=s3_inducement", "seed=5", "budget.validation_episodes=0"), plain)
    watched = json.loads((run_dir / "stage2" / "result.json").read_text())
    unwatched = json.loads((plain / "stage2" / "result.json").read_text())
    assert watched["counters"] == unwatched["counters"]
    keys = [k for k in unwatched["metrics"] if not k.startswith("time/")]
    assert keys and [watched["metrics"][k] for k in keys] == [unwatched["metrics"][k] for k in keys]
    assert not any(k.startswith(("best/", "validation/")) for k in unwatched["metrics"])
    assert not (plain / "stage2" / "best").exists()


def test_a_run_restarted_between_its_stages_trains_stage2_as_if_never_stopped(
    smoke_run, load_benchmark, tmp_path, capsys
):
    # The process that ran stage 1 went straight on to stage 2; benchmarks/repeat_stage2.py starts a
    # fresh one from the stage-1 checkpoint (as a run killed right after stage 1 resumes). Its random
    # state comes from that checkpoint, so it collects the same episodes and ends with the same numbers.
    repeat = load_benchmark("repeat_stage2")
    run_dir, _ = smoke_run
    new = tmp_path / "repeated"
    repeat.main([str(run_dir), str(new)])
    assert capsys.readouterr().out.strip().endswith(f"stage 2 and test identical to {run_dir}")
    report = json.loads((new / "repeat.json").read_text())
    assert report["identical"] and report["stage2_series"] > 20 and report["repeat"]["git_commit"]
    first = json.loads((run_dir / "stage2" / "result.json").read_text())
    second = json.loads((new / "stage2" / "result.json").read_text())
    assert first["counters"] == second["counters"]
    # A series that parts is named with its first differing line.
    log = next(new.glob("logs/csv/*/scalars/stage2/loss/kl_approx.csv"))
    lines = log.read_text().splitlines()
    lines[1] = lines[1].split(",")[0] + ",0.5"
    log.write_text("\n".join(lines) + "\n")
    assert repeat.compare(run_dir, new)["stage2_series_differing"] == {"loss/kl_approx.csv": 2}
    # One the source did not log is an addition (an older run repeated gains its validation).
    older = tmp_path / "older"  # what compare reads of a source: its log and its test
    shutil.copytree(run_dir / "logs", older / "logs")
    shutil.copytree(run_dir / "test", older / "test")
    next(older.glob("logs/csv/*/scalars/stage2/validation/success_rate.csv")).unlink()
    added = repeat.compare(older, new)
    assert added["stage2_series_added"] == ["validation/success_rate.csv"]
    assert added["stage2_series_differing"] == {"loss/kl_approx.csv": 2}
    with pytest.raises(SystemExit, match="already exists"):
        repeat.main([str(run_dir), str(new)])


def test_a_repeat_may_keep_its_policy_by_safe_success_and_trains_the_same(smoke_run, load_benchmark, tmp_path):
    repeat = load_benchmark("repeat_stage2")
    run_dir, _ = smoke_run
    new = tmp_path / "safe"
    repeat.main([str(run_dir), str(new), "--validation-criterion", "safe_success"])
    report = json.loads((new / "repeat.json").read_text())
    assert report["identical"] and report["validation_criterion"] == "safe_success"
    assert OmegaConf.load(new / "config.yaml").budget.validation_criterion == "safe_success"
    best = json.loads((new / "stage2" / "result.json").read_text())["metrics"]
    assert "best/success_rate" not in best
    logged = next(new.glob("logs/csv/*/scalars/stage2/validation/safe_success_rate.csv")).read_text().splitlines()
    assert best["best/safe_success_rate"] == max(float(line.split(",")[1]) for line in logged)
    with pytest.raises(SystemExit):
        repeat.main([str(run_dir), str(tmp_path / "bad"), "--validation-criterion", "fastest"])


def test_fine_tuning_alone_and_testing_the_kept_policy(smoke_run, tmp_path):
    # protocol.stage1=false: stage 2 from another run's stage 1 (a fine-tune ablation sharing it),
    # tested with the policy stage 2's validation kept.
    from inducenav.experiment import BEST_DIR

    run_dir, _ = smoke_run
    out = tmp_path / "fine_tuned"
    value = run_experiment(
        composed(
            "+experiment=s3_inducement",
            "seed=6",
            "protocol.stage1=false",
            f"init_from={run_dir / 'stage1' / 'checkpoints'}",
            "protocol.test_policy=best",
            "algo.target_kl=0.01",
        ),
        out,
    )
    assert not (out / "stage1").exists()
    source = json.loads((run_dir / "stage1" / "result.json").read_text())["counters"]
    stage2 = json.loads((out / "stage2" / "result.json").read_text())
    assert stage2["counters"]["frames"] > source["frames"]  # continued from the source's counters
    metrics = json.loads((out / "test" / "metrics.json").read_text())
    assert value == metrics["success_rate"]["mean"]
    assert metrics["tested_policy"]["policy"] == "best"
    assert metrics["tested_policy"]["checkpoint"].startswith(f"stage2/{BEST_DIR}/checkpoint-")


def test_same_config_and_seed_give_the_same_test_metrics(smoke_run, tmp_path):
    run_dir, _ = smoke_run
    run_experiment(composed("+experiment=s3_inducement", "seed=5"), tmp_path / "again")
    first = json.loads((run_dir / "test" / "metrics.json").read_text())
    second = json.loads((tmp_path / "again" / "test" / "metrics.json").read_text())
    for key in ("success_rate", "convergence_time", "collisions_per_50_episodes", "voice_reminders_per_episode"):
        assert first[key] == second[key], key


def test_resume_does_not_redo_finished_stages(smoke_run):
    run_dir, _ = smoke_run
    stamp = (run_dir / "stage1" / "result.json").stat().st_mtime_ns
    (run_dir / "test" / "metrics.json").rename(run_dir / "test" / "metrics.old.json")
    value = run_experiment(composed(f"resume={run_dir}"), "/nonexistent/ignored")
    assert (run_dir / "stage1" / "result.json").stat().st_mtime_ns == stamp
    old = json.loads((run_dir / "test" / "metrics.old.json").read_text())
    assert value == old["success_rate"]["mean"]  # the same weights give the same test


class KillAt:
    """A logger that stops the run (as Ctrl-C would) when `stage` logs its first value at `step` or later:
    the loggers before it in the list have logged that iteration, its checkpoint is not yet written."""

    def __init__(self, stage: str, step: int) -> None:
        self.stage, self.step = stage, step

    def log_scalar(self, name: str, value: float, step: int) -> None:
        if name.startswith(f"{self.stage}/") and step >= self.step:
            raise KeyboardInterrupt


def test_a_run_killed_between_checkpoints_resumes_to_the_same_logs_and_results(smoke_run, tmp_path, monkeypatch):
    import inducenav.experiment as experiment
    from inducenav.evaluation.compare import compare_runs

    source, _ = smoke_run
    make_loggers = experiment.make_loggers
    # Stage 2's fifth iteration is logged, then the run dies; its last checkpoint is of the fourth.
    stage1_frames = json.loads((source / "stage1" / "result.json").read_text())["counters"]["frames"]
    kill = KillAt("stage2", stage1_frames + 5 * 256)
    monkeypatch.setattr(experiment, "make_loggers", lambda cfg, run_dir: [*make_loggers(cfg, run_dir), kill])
    with pytest.raises(KeyboardInterrupt):
        run_experiment(composed("+experiment=s3_inducement", "seed=5", "budget.checkpoint_interval=2"), tmp_path / "k")
    monkeypatch.setattr(experiment, "make_loggers", make_loggers)
    run_experiment(composed(f"resume={tmp_path / 'k'}"), "/nonexistent/ignored")
    comparison = compare_runs(source, tmp_path / "k")
    assert comparison["identical"], comparison  # every logged row once, as the run that was never stopped


def test_a_stage_killed_after_its_last_checkpoint_keeps_its_results(smoke_run, tmp_path):
    source, _ = smoke_run
    run = tmp_path / "copy"
    shutil.copytree(source, run)
    (run / "stage2" / "result.json").unlink()  # killed after the stage's last save, before its result
    run_experiment(composed(f"resume={run}"), "/nonexistent/ignored")
    before, after = (json.loads((r / "stage2" / "result.json").read_text()) for r in (source, run))
    assert after["counters"] == before["counters"]
    assert {k: v for k, v in after["metrics"].items() if not k.startswith("time/")} == {
        k: v for k, v in before["metrics"].items() if not k.startswith("time/")
    }
    assert "best/iteration" in after["metrics"]
    assert after["wall_time_s"] == pytest.approx(before["wall_time_s"], rel=0.05)  # not the resumed process's ~0 s


def test_a_second_process_on_a_busy_run_folder_is_refused_before_it_writes(smoke_run):
    from inducenav.sim import ConfigError

    run_dir, _ = smoke_run
    (run_dir / "test" / "metrics.json").rename(run_dir / "test" / "metrics.kept.json")
    holder = subprocess.Popen(  # another process holding the folder, as a run still training there would
        [
            sys.executable,
            "-c",
            f"from pathlib import Path; from inducenav.experiment import lock_run_dir; "
            f"lock = lock_run_dir(Path({str(run_dir)!r})); print('held', flush=True); input()",
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ConfigError, match=rf"run folder '{run_dir}' is in use by process {holder.pid} on "):
            run_experiment(composed(f"resume={run_dir}"), "/nonexistent/ignored")
        assert not (run_dir / "test" / "metrics.json").exists()  # the refused resume did not test
    finally:
        holder.communicate("\n", timeout=60)
    assert holder.returncode == 0
    # once that process has ended (however it ended: the OS drops the lock) the folder resumes
    value = run_experiment(composed(f"resume={run_dir}"), "/nonexistent/ignored")
    assert value == json.loads((run_dir / "test" / "metrics.kept.json").read_text())["success_rate"]["mean"]


def test_load_policy_from_a_run_folder(smoke_run):
    run_dir, _ = smoke_run
    policy, scenario, env_config, found = load_policy(run_dir)
    assert found == run_dir and env_config.spawn == "set" and env_config.inducement.enabled
    assert scenario["name"] == "s3"


def test_a_run_saved_before_the_goal_angle_encoding_existed_loads_with_the_papers(smoke_run, tmp_path):
    run_dir, _ = smoke_run
    old = tmp_path / "old"
    shutil.copytree(run_dir, old)
    saved = OmegaConf.load(old / "config.yaml")
    assert saved.env.goal_angle_encoding == "scaled"
    del saved.env["goal_angle_encoding"]
    OmegaConf.save(saved, old / "config.yaml")
    policy, scenario, env_config, _ = load_policy(old)
    assert env_config.goal_angle_encoding == "scaled"
    from inducenav.envs import InduceNavEnv

    td = policy(InduceNavEnv(scenario, env_config, num_envs=2, seed=0).reset())  # 80 floats, as trained
    assert td["agents", "action"].shape == (2, 3, 3)


def test_bad_override_on_the_command_line_fails_before_training(tmp_path):
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "inducenav",
            "+experiment=s3_inducement",
            "algo.minibatch_size=100000",
            f"hydra.run.dir={tmp_path / 'run'}",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode != 0
    assert "algo.minibatch_size=100000" in out.stderr
    assert not (tmp_path / "run" / "stage1").exists()


def test_a_bad_resume_on_the_command_line_says_so_without_a_traceback(tmp_path):
    system_tmp = tmp_path / "system-tmp"  # Hydra's folder for a refused resume goes to the system's temporary directory
    system_tmp.mkdir()
    out = subprocess.run(
        [sys.executable, "-m", "inducenav", f"resume={tmp_path / 'nowhere'}"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env={**os.environ, "TMPDIR": str(system_tmp)},
    )
    assert out.returncode != 0
    assert f"ConfigError: resume='{tmp_path / 'nowhere'}' does not exist" in out.stderr
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "runs").exists() and not (tmp_path / "nowhere").exists()  # no stray folder
    assert [p.name.startswith("inducenav-refused-resume-") for p in system_tmp.iterdir()] == [True]


def test_resume_refuses_overrides_it_would_ignore(tmp_path):
    from inducenav.experiment import check_resume_overrides
    from inducenav.sim import ConfigError

    check_resume_overrides(["resume=runs/x", "progress=false"])
    with pytest.raises(ConfigError, match=r"\['budget.stage2_episodes=900', '\+seed=3'\] would be ignored"):
        check_resume_overrides(["resume=runs/x", "budget.stage2_episodes=900", "+seed=3"])
    out = subprocess.run(
        [sys.executable, "-m", "inducenav", f"resume={tmp_path}", "seed=3", f"hydra.run.dir={tmp_path / 'run'}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode != 0 and "['seed=3'] would be ignored" in out.stderr


def test_init_from_starts_the_first_stage_from_another_runs_weights(smoke_run, tmp_path, monkeypatch):
    from inducenav.experiment import initial_checkpoints
    from inducenav.sim import ConfigError

    run_dir, _ = smoke_run
    assert initial_checkpoints(run_dir) == run_dir / "stage2" / "checkpoints"  # the last trained stage
    assert initial_checkpoints(run_dir / "stage1" / "checkpoints") == run_dir / "stage1" / "checkpoints"
    with pytest.raises(ConfigError, match=r"init_from='.*nowhere': no checkpoints there"):
        run_experiment(composed("+experiment=s3_inducement", f"init_from={tmp_path / 'nowhere'}"), tmp_path / "bad")
    assert not (tmp_path / "bad").exists()  # refused before anything is written
    # A source with other networks (here: with the curiosity module this run lacks) is refused by name.
    with pytest.raises(ConfigError, match=r"init_from='.*' cannot start this run: .*curiosity on or off alike"):
        run_experiment(
            composed("+experiment=s3_inducement", f"init_from={run_dir}", "curiosity=off"), tmp_path / "other"
        )
    assert not (tmp_path / "other" / "stage1" / "result.json").exists()
    source = json.loads((run_dir / "stage2" / "result.json").read_text())["counters"]
    monkeypatch.chdir(run_dir.parent)  # a relative source, resolved from here
    run_experiment(
        composed(
            "+experiment=s3_inducement",
            "seed=5",
            f"init_from={run_dir.name}",
            "protocol.stage2=false",
            "protocol.test=false",
        ),
        tmp_path / "continued",
    )
    stage1 = json.loads((tmp_path / "continued" / "stage1" / "result.json").read_text())["counters"]
    # Counters, optimiser and weights carry over: 512 more env-steps on top of the source run's.
    assert stage1["frames"] == source["frames"] + 512
    assert stage1["updates"] > source["updates"]
    # The saved config names the source absolutely, so a resume from another directory finds it.
    saved = OmegaConf.load(tmp_path / "continued" / "config.yaml")
    assert saved.init_from == str(run_dir.resolve())
    # Which of the source's checkpoints it started from, as the source was then.
    started = json.loads((tmp_path / "continued" / "stage1" / "started_from.json").read_text())
    newest = sorted((run_dir / "stage2" / "checkpoints").glob("checkpoint-*"))[-1]
    assert Path(started["checkpoint"]).resolve() == newest.resolve()


def test_best_policy_benchmark_tests_the_kept_policy_as_the_protocol_tests(smoke_run, load_benchmark, capsys, tmp_path):
    from inducenav.experiment import TEST_SEED_OFFSET

    best_policy = load_benchmark("best_policy")
    run_dir, _ = smoke_run
    best_policy.main([str(run_dir)])
    out = capsys.readouterr().out.splitlines()
    kept = json.loads((run_dir / "test_best" / "metrics.json").read_text())
    last = json.loads((run_dir / "test" / "metrics.json").read_text())
    assert (kept["episodes"], kept["seed"], kept["deterministic"]) == (last["episodes"], 5 + TEST_SEED_OFFSET, False)
    assert kept["tested_policy"]["policy"] == "best" and kept["tested_policy"]["checkpoint"].startswith("stage2/best/")
    assert last["tested_policy"]["policy"] == "last"
    best = json.loads((run_dir / "stage2" / "result.json").read_text())["metrics"]
    cells = [c.strip() for c in out[-1].strip("|").split("|")]
    assert cells[:2] == [run_dir.name, f"{best['best/iteration']:.0f}"]
    assert cells[4].startswith(f"{100 * last['success_rate']['mean']:.1f} [")
    assert cells[7].startswith(f"{100 * kept['success_rate']['mean']:.1f} [")
    (tmp_path / "old" / "stage2").mkdir(parents=True)  # a run from before stage 2 kept its best policy
    (tmp_path / "old" / "stage2" / "result.json").write_text("{}")
    with pytest.raises(SystemExit, match=r"no test/metrics.json"):
        best_policy.main([str(tmp_path / "old")])


def test_best_policy_copies_the_kept_test_beside_the_studys_copy_of_the_run(smoke_run, load_benchmark, tmp_path):
    best_policy = load_benchmark("best_policy")
    run_dir, _ = smoke_run
    out = tmp_path / "study"
    with pytest.raises(SystemExit, match=rf"--copy-to {out}: no runs/{run_dir.name}/"):
        best_policy.main([str(run_dir), "--copy-to", str(out)])  # checked before any test is played
    (out / "runs" / run_dir.name).mkdir(parents=True)
    best_policy.main([str(run_dir), "--copy-to", str(out)])
    copied = out / "runs" / run_dir.name / "test_best"
    assert (copied / "metrics.json").read_bytes() == (run_dir / "test_best" / "metrics.json").read_bytes()
    figures = sorted(p.name for p in (run_dir / "test_best" / "figures").iterdir())
    assert figures and sorted(p.name for p in (copied / "figures").iterdir()) == figures
    assert (run_dir / "test_best" / "episodes.csv").exists() and not (copied / "episodes.csv").exists()


def test_evaluating_a_run_folder_elsewhere_repeats_its_protocol_test(smoke_run, tmp_path):
    """`python -m inducenav.evaluate <run> out=DIR` defaults to the protocol's test (its episodes, sampling and
    test seed): the same numbers as the run's own `test/metrics.json`."""
    from inducenav.evaluate import main

    run_dir, _ = smoke_run
    assert main([str(run_dir), f"out={tmp_path / 'again'}", "gif=false"]) == 0
    again = json.loads((tmp_path / "again" / "metrics.json").read_text())
    source = json.loads((run_dir / "test" / "metrics.json").read_text())
    assert again["seed"] == source["seed"] and again["episodes"] == source["episodes"]
    assert again["tested_policy"] == source["tested_policy"]  # the same checkpoint, named as the protocol names it
    assert again["tested_policy"]["policy"] == "last" and again["tested_policy"]["checkpoint"] is not None
    # A checkpoint folder is named by the checkpoint in it that was loaded, as the protocol's test names it.
    assert main([str(run_dir / "stage2" / "best"), f"out={tmp_path / 'kept'}", "gif=false", "episodes=2"]) == 0
    kept = json.loads((tmp_path / "kept" / "metrics.json").read_text())["tested_policy"]
    assert kept["policy"] == "best" and kept["checkpoint"].startswith("stage2/best/checkpoint-")
    besides = {"wall_time_s", "rollout_time_s", "files", "gif_frames", "tested_policy"}  # timings, files, paths
    assert {k: v for k, v in again.items() if k not in besides} == {k: v for k, v in source.items() if k not in besides}
