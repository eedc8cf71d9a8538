"""Test-time evaluation: scripted policies with known outcomes, a smoke-trained run's files, the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch
import yaml
from PIL import Image

from inducenav.evaluation import (
    aggregate,
    evaluate,
    format_summary,
    metric_names,
    read_csv,
    record_columns,
    run_episodes,
)
from inducenav.evaluation.metrics import write_csv
from inducenav.sim import SimConfig


def scripted(linear=0, rotation=0, voice=0, moving_envs=slice(None)):
    """A policy writing the same action for every agent (`linear` only in `moving_envs`)."""

    def policy(td):
        B, N = td.get(("agents", "alive")).shape[:2]
        action = torch.zeros(B, N, 3, dtype=torch.int64)
        action[moving_envs, :, 0] = linear
        action[..., 1] = rotation
        action[..., 2] = voice
        return td.set(("agents", "action"), action)

    return policy


def degenerate(metric, value):
    assert metric == {"mean": value, "ci_low": value, "ci_high": value}


def assert_png(path, min_colors=50):
    with Image.open(path) as im:
        assert im.format == "PNG"
        im.verify()
    with Image.open(path) as im:
        rgb = np.asarray(im.convert("RGB"))
    assert rgb.shape[0] > 100 and rgb.shape[1] > 100
    colors = np.unique(rgb.reshape(-1, 3), axis=0)
    assert len(colors) >= min_colors, f"{path}: only {len(colors)} colours"
    assert rgb.std() > 10, f"{path} looks blank"


def test_a_policy_that_never_moves_never_succeeds():
    config = SimConfig.default()
    # 20 episodes on 8 environments: quotas 3,3,3,3,2,2,2,2 per environment.
    log = run_episodes(scripted(), "s3", config, 20, num_envs=8, trajectories=3)
    assert len(log.records) == 20 and [r["episode"] for r in log.records] == list(range(20))
    limit = config.episode_length
    for r in log.records:
        assert r["success"] is False and r["convergence_time"] == limit and r["episode_time"] == limit
        assert r["crashes_wall"] == r["crashes_agent"] == 0
        assert r["arrival_time_0"] == limit and not r["arrived_0"]
        assert r["arrival_time_1"] == r["arrival_time_2"] == 0.0  # s3: blue and purple start on their goals
        assert all(r[f"voice_reminders_{i}"] == 0 and r[f"path_length_{i}"] == 0.0 for i in range(3))
    m = aggregate(log.records, 3)
    degenerate(m["success_rate"], 0.0)
    degenerate(m["convergence_time"], limit)
    degenerate(m["arrival_time_0"], limit)
    degenerate(m["collisions_per_50_episodes"], 0.0)
    degenerate(m["voice_reminders_target"], 0.0)
    degenerate(m["voice_reminders_per_episode"], 0.0)
    assert m["inducer_success_rate"] == {"mean": None, "ci_low": None, "ci_high": None}  # no events
    assert m["counts"]["voice_reminders_target_histogram"] == [20]
    assert set(metric_names(3)) <= set(m)
    assert len(log.trajectories) == 3
    for t in log.trajectories:
        assert t.positions.shape == (config.max_steps + 1, 3, 2) and not t.events
        assert np.all(t.positions == t.positions[0])


def test_a_policy_that_always_reminds_uses_every_reminder_it_may():
    config = SimConfig.default()
    ind = config.inducement
    expected = min(ind.max_uses, math.ceil(config.episode_length / ind.cooldown))  # 3 at 8 s over 30 s
    log = run_episodes(scripted(voice=1), "s3", config, 6, num_envs=3, trajectories=1)
    assert all(r["voice_reminders_0"] == expected for r in log.records)
    m = aggregate(log.records)
    degenerate(m["voice_reminders_target"], float(expected))
    degenerate(m["voice_reminders_per_episode"], float(3 * expected))  # nobody is ever blocked by an event
    degenerate(m["success_rate"], 0.0)
    degenerate(m["inducer_success_rate"], 0.0)  # nobody moves, so no inducer comes 1 m closer
    # The trajectory records each event where it started: agent 0 alone, 1 and 2 each other's recipients.
    events = log.trajectories[0].events
    starts = [round(k * ind.cooldown / config.dt) for k in range(expected)]
    assert sorted(events) == sorted(
        [(s, 0, ()) for s in starts] + [(s, 1, (2,)) for s in starts] + [(s, 2, (1,)) for s in starts]
    )


def test_each_environment_contributes_its_quota_so_short_episodes_are_not_oversampled():
    # In odd environments every agent drives forward and crashes within seconds; even ones stand still.
    log = run_episodes(scripted(linear=1, moving_envs=slice(1, None, 2)), "s3", SimConfig.default(), 12, num_envs=4)
    short = [r for r in log.records if r["episode_time"] < 30.0]
    assert len(log.records) == 12 and len(short) == 6  # stopping at the first 12 would keep 9 or more short ones
    assert all(r["crashed_0"] and r["crashed_1"] and r["crashed_2"] for r in short)
    m = aggregate(log.records)
    crashes = sum(r["crashes_wall"] + r["crashes_agent"] for r in log.records)
    assert m["collisions_per_50_episodes"]["mean"] == pytest.approx(crashes / 12 * 50)
    assert m["counts"]["crashes"] == crashes == 18


def test_sampled_episodes_are_reproducible_and_leave_the_global_state_alone():
    def random_policy(td):
        B, N = td.get(("agents", "alive")).shape[:2]
        a = torch.stack([torch.randint(0, n, (B, N)) for n in (5, 3, 2)], dim=-1)
        return td.set(("agents", "action"), a)

    config = SimConfig.default(episode_length=3.0)
    torch.manual_seed(123)
    state, threads = torch.get_rng_state(), torch.get_num_threads()
    first = run_episodes(random_policy, "s2_1", config, 8, num_envs=4, seed=7, threads=1)
    assert torch.equal(torch.get_rng_state(), state) and torch.get_num_threads() == threads
    second = run_episodes(random_policy, "s2_1", config, 8, num_envs=4, seed=7)
    assert first.records == second.records


def test_the_bootstrap_interval_brackets_the_mean_and_shrinks_with_more_episodes():
    rng = np.random.default_rng(0)

    def fake(n):
        out = []
        for k in range(n):
            r = {"episode": k, "success": bool(rng.random() < 0.5), "convergence_time": float(rng.uniform(5, 30))}
            r |= {
                "episode_time": 30.0,
                "crashes_wall": int(rng.integers(0, 2)),
                "crashes_agent": 0,
                "group_return": 0.0,
            }
            for key in ("arrived", "crashed"):
                r[f"{key}_0"] = False
            for key in ("voice_reminders", "inducer_events", "inducer_successes", "inducee_events"):
                r[f"{key}_0"] = 1
            r |= {"inducee_successes_0": 0, "arrival_time_0": 30.0, "path_length_0": 1.0, "return_0": 0.0}
            out.append(r)
        return out

    small, large = aggregate(fake(100)), aggregate(fake(2000))
    for m in (small, large):
        for key in ("success_rate", "convergence_time", "collisions_per_50_episodes"):
            assert m[key]["ci_low"] <= m[key]["mean"] <= m[key]["ci_high"]
    width = lambda m: m["convergence_time"]["ci_high"] - m["convergence_time"]["ci_low"]  # noqa: E731
    assert width(large) < width(small) / 3
    records = fake(50)
    assert aggregate(records, seed=3) == aggregate(records, seed=3) != aggregate(records, seed=4)
    with pytest.raises(ValueError, match="bootstrap=0"):
        aggregate(records, bootstrap=0)  # it gave intervals of zero width, as if exact


@pytest.fixture(scope="module")
def smoke_evaluation(tmp_path_factory):
    from tests.test_training import TWO_GOALS, tiny_trainer

    trainer = tiny_trainer()
    trainer.fit(256 * 2, progress=False)  # two iterations
    out = tmp_path_factory.mktemp("run") / "test"
    metrics = evaluate(trainer.policy, TWO_GOALS, trainer.env_config, out, episodes=40, seed=3)
    return out, metrics, trainer


def test_a_smoke_trained_run_writes_files_that_agree(smoke_evaluation):
    out, metrics, trainer = smoke_evaluation
    assert set(metrics["files"]) == {"episodes", "metrics", "trajectories", "windows", "voice_usage", "gif"}
    for name in metrics["files"].values():
        assert (out / name).is_file(), name
    records = read_csv(out / "episodes.csv")
    assert len(records) == 40 and list(records[0]) == record_columns(2)
    saved = json.loads((out / "metrics.json").read_text())
    assert saved["episodes"] == 40 and saved["scenario"] == "two_goals" and saved["deterministic"] is False
    assert saved["situation"] == "two_goals"  # its file names no situation: it stands for itself
    assert saved["seed"] == 3 and saved["wall_time_s"] > 0
    again = aggregate(records, 2, bootstrap=saved["bootstrap"]["resamples"], seed=3, max_uses=3)
    assert json.loads(json.dumps(again)) == {k: saved[k] for k in again}
    # And by hand, without the aggregation code:
    assert saved["success_rate"]["mean"] == pytest.approx(np.mean([r["success"] for r in records]))
    assert saved["convergence_time"]["mean"] == pytest.approx(np.mean([r["convergence_time"] for r in records]))
    crashes = [r["crashes_wall"] + r["crashes_agent"] for r in records]
    assert saved["collisions_per_50_episodes"]["mean"] == pytest.approx(50 * np.mean(crashes))
    assert saved["counts"]["successes"] == sum(r["success"] for r in records)
    assert all(r["convergence_time"] == 4.0 for r in records if not r["success"])  # the episode length
    summary = format_summary(saved)
    assert "success rate" in summary and "collisions per 50 episodes" in summary


def test_the_figures_are_valid_and_not_blank(smoke_evaluation):
    out, metrics, _ = smoke_evaluation
    for name in metrics["files"].values():
        if name.endswith(".png"):
            assert_png(out / name)
    with Image.open(out / "episode.gif") as gif:
        assert gif.n_frames == metrics["gif_frames"] > 1


def test_csv_round_trip_is_exact(tmp_path):
    log = run_episodes(scripted(linear=1), "s2_1", SimConfig.default(episode_length=2.0), 5)
    write_csv(log.records, tmp_path / "e.csv")
    assert read_csv(tmp_path / "e.csv") == log.records


# ----------------------------------------------------------------------------------------------- CLI
def test_bad_command_lines_give_clear_errors(tmp_path, capsys):
    from inducenav.evaluate import main

    assert main([str(tmp_path), "episodez=10"]) == 2
    err = capsys.readouterr().err
    assert "unknown option 'episodez'" in err and "episodes=" in err
    assert main([str(tmp_path), "episodes=ten"]) == 2
    assert "bad value for episodes: 'ten'" in capsys.readouterr().err
    assert main([str(tmp_path), "deterministic=maybe"]) == 2
    assert "deterministic" in capsys.readouterr().err
    assert main([str(tmp_path), "bootstrap=0"]) == 2  # no resamples: intervals of zero width
    assert "bad value for bootstrap: '0'" in capsys.readouterr().err
    assert main([str(tmp_path / "nowhere")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main([]) == 2


def test_the_cli_evaluates_a_run_into_its_test_folder(tmp_path, monkeypatch, capsys):
    experiment = pytest.importorskip("inducenav.experiment")
    from inducenav.evaluate import main

    config = SimConfig.default(episode_length=2.0)
    calls = []

    def load_policy(path):
        calls.append(path)
        return scripted(voice=1), "s3", config, tmp_path

    monkeypatch.setattr(experiment, "load_policy", load_policy, raising=False)
    run_config = {"seed": 4, "budget": {"test_episodes": 6}, "protocol": {"deterministic_test": False}}
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(run_config))
    # By default, the run's own protocol test: its episodes, its sampling, its test seed.
    assert main([str(tmp_path), f"out={tmp_path / 'protocol'}", "gif=false", "num_envs=3"]) == 0
    protocol = json.loads((tmp_path / "protocol" / "metrics.json").read_text())
    assert (protocol["episodes"], protocol["deterministic"], protocol["seed"]) == (6, False, 4 + 1_000_003)
    assert main([str(tmp_path), "episodes=7", "deterministic=true", "seed=2", "gif=false", "num_envs=3"]) == 0
    saved = json.loads((tmp_path / "test" / "metrics.json").read_text())
    assert saved["episodes"] == 7 and saved["deterministic"] is True and saved["seed"] == 2
    assert saved["voice_reminders_target"]["mean"] == 1.0  # 2 s allow one reminder
    assert not (tmp_path / "test" / "episode.gif").exists()
    assert "success rate" in capsys.readouterr().out
    # A second evaluation does not overwrite the test that is there (the protocol's, say) unless out= is given.
    before = (tmp_path / "test" / "metrics.json").read_bytes()
    assert main([str(tmp_path), "episodes=2", "gif=false"]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'test' / 'metrics.json'} exists" in err and "out=<dir>" in err
    assert (tmp_path / "test" / "metrics.json").read_bytes() == before
    assert main([str(tmp_path), "out=", "episodes=2"]) == 2
    assert "bad value for out: ''" in capsys.readouterr().err
    assert main([str(tmp_path), f"out={tmp_path / 'elsewhere'}", "episodes=2", "gif=false"]) == 0
    assert (tmp_path / "elsewhere" / "episodes.csv").is_file()
    # inducement=false: the same policy, its voice choice masked (it presses it at every step).
    assert main([str(tmp_path), f"out={tmp_path / 'muted'}", "episodes=7", "gif=false", "inducement=false"]) == 0
    muted = json.loads((tmp_path / "muted" / "metrics.json").read_text())
    assert muted["inducement_enabled"] is False and muted["voice_reminders_target"]["mean"] == 0.0
    assert main([str(tmp_path), "inducement=sometimes"]) == 2
    assert "inducement" in capsys.readouterr().err
    assert json.loads((tmp_path / "elsewhere" / "metrics.json").read_text())["tested_policy"]["policy"] == "last"
    # A checkpoint is not the run's last policy: it needs out=, and its metrics say which weights they are of.
    (tmp_path / "stage2" / "best").mkdir(parents=True)
    assert main([str(tmp_path / "stage2" / "best"), "episodes=2", "gif=false"]) == 2
    assert "is a checkpoint, not the run folder: give out=<dir>" in capsys.readouterr().err
    assert main([str(tmp_path / "stage2" / "best"), f"out={tmp_path / 'kept'}", "episodes=2", "gif=false"]) == 0
    kept = json.loads((tmp_path / "kept" / "metrics.json").read_text())["tested_policy"]
    assert kept == {"policy": "best", "checkpoint": "stage2/best"}
    # mute=0: only the target is silenced; the others still call.
    assert main([str(tmp_path), f"out={tmp_path / 'target'}", "episodes=7", "gif=false", "mute=0"]) == 0
    target = json.loads((tmp_path / "target" / "metrics.json").read_text())
    assert target["voice_reminders_target"]["mean"] == 0.0 and target["voice_reminders_per_episode"]["mean"] == 2.0
    assert main([str(tmp_path), "mute=3"]) == 2
    assert "mute=3 is not an agent of 3 (allowed: 0-2)" in capsys.readouterr().err
    assert main([str(tmp_path), "mute=0,0"]) == 2
    assert "bad value for mute" in capsys.readouterr().err


def stepping_aside_blockers(env):
    """S3's blockers as the paper's learn them: back away from each other for the 2 s after the
    target calls, walk back to their goals once it is past."""
    w = env.world

    def policy(td):
        action = torch.zeros(w.num_envs, w.n_agents, 3, dtype=torch.int64)
        called = w.reminders_used[:, 0] > 0
        aside = called & (w.steps_since_reminder[:, 0] < 20)
        off_goal = np.linalg.norm(w.goal[:, 1:] - w.pos[:, 1:], axis=-1) > 0.1
        back = called[:, None] & ~aside[:, None] & (w.pos[:, 0, 0] > 2.0)[:, None] & off_goal
        action[:, 1:, 0] = torch.from_numpy(np.where(aside[:, None], 2, np.where(back, 1, 0)))
        return td.set(("agents", "action"), action)

    return policy


def test_the_scripted_target_gets_through_s3_when_the_blockers_step_aside():
    from inducenav.envs.torchrl_env import InduceNavEnv
    from inducenav.evaluation.scripted import InducingTarget

    config = SimConfig.default()
    env = InduceNavEnv("s3", config, num_envs=3)
    target = InducingTarget(env, stepping_aside_blockers(env), call_distance=6.3, wait=0.5)
    log = run_episodes(target, "s3", config, 3, env=env)
    assert [r["success"] for r in log.records] == [True] * 3
    # the path of tests/test_scenario.py's scripted solution: call at x = -1.22, converge at 7.3 s
    assert all(r["convergence_time"] == pytest.approx(7.3) for r in log.records)
    assert all(r["inducer_successes_0"] == 1 and not r["crashed_0"] for r in log.records)


def test_the_scripted_target_cannot_pass_s3s_blockers_when_they_stay():
    from inducenav.envs.torchrl_env import InduceNavEnv
    from inducenav.evaluation.scripted import InducingTarget

    config = SimConfig.default()
    env = InduceNavEnv("s3", config, num_envs=2)
    log = run_episodes(InducingTarget(env), "s3", config, 2, env=env)
    for r in log.records:
        assert not r["success"] and r["crashed_0"] and r["voice_reminders_0"] == 1
        assert r["inducer_successes_0"] == 0  # it came no closer to its goal before it crashed


def test_the_scripted_target_rejects_bad_settings():
    from inducenav.envs.torchrl_env import InduceNavEnv
    from inducenav.evaluation.scripted import InducingTarget

    env = InduceNavEnv("s3", SimConfig.default(), num_envs=1)
    with pytest.raises(ValueError, match="call_distance=0"):
        InducingTarget(env, call_distance=0)
    with pytest.raises(ValueError, match="wait=-1"):
        InducingTarget(env, wait=-1)
    with pytest.raises(ValueError, match="more than episodes=1"):
        two = InduceNavEnv("s3", SimConfig.default(), num_envs=2)
        run_episodes(InducingTarget(two), "s3", SimConfig.default(), 1, env=two)


def test_window_statistics_scale_a_short_last_window_to_a_whole_one():
    from inducenav.evaluation.figures import window_stats

    # 120 episodes in windows of 50: 50, 50 and 20; one crash in every episode of the last window.
    records = [
        {"arrival_time_0": 5.0, "convergence_time": 9.0, "crashes_wall": int(k >= 100), "crashes_agent": 0}
        for k in range(120)
    ]
    w = window_stats(records, 50)
    assert w["end"].tolist() == [50, 100, 120] and w["size"].tolist() == [50, 50, 20]
    assert w["collisions"].tolist() == [0, 0, 20]
    assert w["collisions_per_window"].tolist() == [0.0, 0.0, 50.0]  # 20 in 20 episodes: 50 per 50
