"""benchmarks/crossing.py against episodes worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from inducenav.evaluation.rollout import Trajectory


@pytest.fixture(scope="module")
def crossing(load_benchmark):
    return load_benchmark("crossing")


def walk(xs: list[float], ys: list[float], alive: list[bool] | None = None) -> Trajectory:
    """Agent 0 along (xs, ys); agent 1 stands at (5, 5) throughout."""
    positions = np.array([[[x, y], [5.0, 5.0]] for x, y in zip(xs, ys, strict=True)])
    live = np.ones((len(xs), 2), dtype=bool)
    if alive is not None:
        live[:, 0] = alive
    return Trajectory(episode=0, positions=positions, alive=live, events=[], goals=np.array([[9.0, 0.0], [5.0, 5.0]]))


def test_the_first_live_row_at_or_past_the_line(crossing):
    xs, ys = [-3.0, -2.1, -2.0, -1.9], [0.0, -0.07, -0.14, -0.21]
    assert crossing.crossing(walk(xs, ys), agent=0, x=-2.0) == pytest.approx(-0.14)  # x = -2.0 counts
    assert crossing.crossing(walk(xs, ys), agent=0, x=-1.95) == pytest.approx(-0.21)
    assert crossing.crossing(walk(xs, ys), agent=0, x=0.0) is None
    # removed from the world at row 2: the position it is carried at there is not a crossing
    assert crossing.crossing(walk(xs, ys, alive=[True, True, False, False]), agent=0, x=-2.0) is None
    assert crossing.crossing(walk(xs, ys), agent=1, x=4.0) == pytest.approx(5.0)


def test_bands_centre_on_whole_steps(crossing):
    step = 0.07
    assert [crossing.band(-0.07 * k, step) for k in range(9)] == pytest.approx([-0.07 * k for k in range(9)])
    assert crossing.band(-0.30, step) == pytest.approx(-0.28)  # 4.29 steps: the fourth band
    assert crossing.band(-0.32, step) == pytest.approx(-0.35)  # 4.57 steps: the fifth
    assert crossing.band(0.02, 0.1) == pytest.approx(0.0)
    assert f"{crossing.band(-0.01, step):+.2f}" == "+0.00"


def record(success: int, arrived: int, crashed: int, calls: int) -> dict[str, float]:
    return {"success": success, "arrived_0": arrived, "crashed_0": crashed, "voice_reminders_0": calls}


def test_table_counts_each_band_and_the_episodes_that_never_crossed(crossing):
    crossings = [-0.42, -0.43, -0.28, None, -0.41]
    records = [record(1, 1, 0, 1), record(0, 1, 0, 2), record(0, 0, 0, 3), record(0, 0, 1, 0), record(1, 1, 0, 1)]
    lines = crossing.crossing_table(crossings, records, agent=0, width=0.07).splitlines()
    assert lines[2:] == [
        "| -0.28 | 1 | 0 (0%) | 0 (0%) | 0 (0%) | 3.00 |",  # top band first
        "| -0.42 | 3 | 2 (67%) | 3 (100%) | 0 (0%) | 1.33 |",  # -0.41, -0.42 and -0.43 share it
        "| never | 1 | 0 (0%) | 0 (0%) | 1 (100%) | 0.00 |",
    ]


def test_a_band_width_that_is_not_positive_is_refused_before_anything_loads(crossing):
    with pytest.raises(SystemExit, match=r"--bin 0.0: a band width must be > 0"):
        crossing.main(["no/such/run", "--x", "-2.0", "--bin", "0"])
