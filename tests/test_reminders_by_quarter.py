"""benchmarks/reminders_by_quarter.py against series worked out by hand, and on a run folder's CSV log."""

from __future__ import annotations

import json

import numpy as np
import pytest


@pytest.fixture(scope="module")
def quarters(load_benchmark):
    return load_benchmark("reminders_by_quarter")


def test_each_point_stands_for_its_episodes(quarters):
    # 1 episode at 4.0, 3 at 0.0, 4 at 1.0: 4,0,0,0,1,1,1,1 -> halves (4+0+0+0)/4, (1+1+1+1)/4
    assert quarters.by_parts(np.array([4.0, 0.0, 1.0]), np.array([1.0, 3.0, 4.0]), 2) == (8, [1.0, 1.0])
    # a plain mean of the points would give 5/3; four parts of 8 episodes are 2 each
    assert quarters.by_parts(np.array([4.0, 0.0, 1.0]), np.array([1.0, 3.0, 4.0]), 4) == (8, [2.0, 0.0, 1.0, 1.0])
    # 5 episodes in 2 parts: np.array_split gives the first part the odd one
    assert quarters.by_parts(np.array([3.0, 0.0]), np.array([2.0, 3.0]), 2) == (5, [2.0, 0.0])
    with pytest.raises(ValueError, match="3 episodes cannot be cut into 4 parts"):
        quarters.by_parts(np.array([1.0]), np.array([3.0]), 4)


def test_reads_a_run_log_and_its_tests(quarters, tmp_path, capsys):
    run = tmp_path / "run_a"
    for stage, reminders, counts in (
        ("stage1", "20,2.0\n10,6.0\n", "10,1\n20,3\n"),  # out of step order, as a resumed log may be
        ("stage2", "30,1.0\n30,0.5\n", "30,2\n30,4\n"),  # a step logged twice: the last value counts
    ):
        log = run / "logs" / "csv" / "exp" / "scalars" / stage / "episode"
        log.mkdir(parents=True)
        (log / "voice_reminders.csv").write_text(reminders)
        (log / "count.csv").write_text(counts)
    (run / "test").mkdir()
    counts = {
        "episodes": 10,
        "voice_reminders": 3,
        "voice_reminders_target": 1,
        "inducer_events": 3,
        "inducer_successes": 2,
        "inducee_events": 4,
        "inducee_successes": 1,
    }
    (run / "test" / "metrics.json").write_text(json.dumps({"counts": counts}))
    (tmp_path / "run_b").mkdir()
    quarters.main([str(run), str(tmp_path / "run_b"), "--parts", "2"])
    out = capsys.readouterr().out.splitlines()
    # stage 1: episodes 6, 2, 2, 2 -> halves 4.0, 2.0; stage 2: 0.5 for 4 episodes -> 0.5, 0.5
    assert "| run_a | stage1 | 4 | 4.000 | 2.000 |" in out
    assert "| run_a | stage2 | 4 | 0.500 | 0.500 |" in out
    assert "| run_b | stage1 | no log | | |" in out
    assert "| run_a | test | 10 | 3 (0.300) | 1 | 2 of 3 | 1 of 4 |" in out
    assert out[-1] == "| run_b | no test | | | | | |"
    with pytest.raises(SystemExit, match="not a run folder"):
        quarters.main([str(tmp_path / "nowhere")])
    with pytest.raises(SystemExit, match="--parts 0"):
        quarters.main([str(run), "--parts", "0"])


def test_a_point_without_its_episode_count_is_an_error(quarters, tmp_path):
    log = tmp_path / "run" / "logs" / "csv" / "exp" / "scalars" / "stage1" / "episode"
    log.mkdir(parents=True)
    (log / "voice_reminders.csv").write_text("10,1.0\n20,2.0\n")
    (log / "count.csv").write_text("10,1\n")
    with pytest.raises(SystemExit, match="step 20 without episode/count"):
        quarters.main([str(tmp_path / "run")])
