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
    (tmp_path / "run_b").mkdir()
    training_falls.main([str(tmp_path / "run_a"), str(tmp_path / "run_b"), "--last", "2"])
    out = capsys.readouterr().out.splitlines()
    assert out[-2] == "| run_a | 3 | 1.00 | 0.25 | 0.38 | 0.75 | 3 |"
    assert out[-1] == "| run_b | no log | | | | | |"
    with pytest.raises(SystemExit, match="not a run folder"):
        training_falls.main([str(tmp_path / "nowhere")])
