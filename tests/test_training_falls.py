"""benchmarks/training_falls.py against series worked out by hand, and on a run folder's CSV log."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def training_falls(load_benchmark):
    return load_benchmark("training_falls")


def test_the_largest_fall_is_below_the_best_so_far(training_falls):
    # best so far 0.5, 0.9, 0.9, 1.0, 1.0, 1.0: falls 0, 0, 0.6, 0, 0.97, 0.2 -> 0.97 at point 5
    f = training_falls.falls(np.array([0.5, 0.9, 0.3, 1.0, 0.03, 0.8]), last=2)
    assert (f.points, f.best, f.last, f.fall_at) == (6, 1.0, 0.8, 5)
    assert f.last_mean == pytest.approx(0.415) and f.fall == pytest.approx(0.97)
    rising = training_falls.falls(np.array([0.1, 0.2, 0.2]), last=5)  # fewer points than `last`
    assert (rising.fall, rising.fall_at, rising.last_mean) == (0.0, None, pytest.approx(0.5 / 3))
    with pytest.raises(ValueError, match="no logged points"):
        training_falls.falls(np.array([]))


def test_reads_a_run_log_in_step_order(training_falls, tmp_path, capsys):
    log = tmp_path / "run_a" / "logs" / "csv" / "exp" / "scalars" / "stage2" / "episode"
    log.mkdir(parents=True)
    (log / "success_rate.csv").write_text("300,0.25\n100,1.0\n200,0.5\n")
    (log.parent / "loss").mkdir()
    (log.parent / "loss" / "kl_approx.csv").write_text("100,0.001\n150,0.02\n200,0.001\n250,0.001\n300,0.001\n")
    (tmp_path / "run_b").mkdir()
    training_falls.main([str(tmp_path / "run_a"), str(tmp_path / "run_b"), "--last", "2"])
    out = capsys.readouterr().out.splitlines()
    first = out.index("| run_a | 3 | 1.00 | 0.25 | 0.38 | 0.75 | 3 |")
    assert out[first + 1] == "| run_b | no log | | | | | |"
    # 1.0 -> 0.5 after step 150's large update; 0.5 -> 0.25 is less than --drop (0.3)
    assert "| run_a | 2 | 0.50 | 0.0200 |" in out
    assert out[-1] == "1 drops; 1 with a KL of 0.015 or more among the iterations before them"
    with pytest.raises(SystemExit, match="not a run folder"):
        training_falls.main([str(tmp_path / "nowhere")])


def test_each_drop_comes_with_the_largest_kl_of_the_two_rounds_up_to_it(training_falls):
    success = np.array([[10, 1.0], [20, 0.5], [30, 0.9], [40, 0.2]])
    steps = np.arange(5, 45, 5)
    kl = np.column_stack([steps, np.where(steps == 15, 0.05, np.where(steps == 35, 0.002, 0.001))])
    # point 2 fell 0.5 after the iterations up to step 20 (step 15's large update among them);
    # point 4 fell 0.7 after those in (20, 40], all small; point 3 rose.
    drops = training_falls.drops_with_kl(success, kl, drop=0.3)
    assert [(p, round(d, 6), k) for p, d, k in drops] == [(2, 0.5, 0.05), (4, 0.7, 0.002)]
    assert training_falls.drops_with_kl(success, kl, drop=0.6) == [(4, pytest.approx(0.7), 0.002)]
