"""benchmarks/call_timing.py against an episode worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from inducenav.evaluation.rollout import Trajectory


@pytest.fixture(scope="module")
def call_timing(load_benchmark):
    return load_benchmark("call_timing")


def episode(alive_0: list[bool] | None = None) -> Trajectory:
    """Agent 0 walks at 1 m/s, stands for three steps, walks on at 1.5 m/s onto its goal at (0.6, 0) at row 8; it
    calls at row 1 with agent 1 2 m ahead, which steps sideways from row 4 and is 0.25 m off at row 5;
    agent 1 calls at row 6."""
    x0 = [0.0, 0.1, 0.2, 0.3, 0.3, 0.3, 0.3, 0.45, 0.6]
    y1 = [0.0, 0.0, 0.0, 0.0, 0.1, 0.25, 0.3, 0.3, 0.3]
    positions = np.array([[[x, 0.0], [2.1, y]] for x, y in zip(x0, y1, strict=True)])
    alive = np.ones((9, 2), dtype=bool)
    if alive_0 is not None:
        alive[:, 0] = alive_0
    return Trajectory(
        episode=0,
        positions=positions,
        alive=alive,
        events=[(1, 0, (1,)), (6, 1, (0,))],
        goals=np.array([[0.6, 0.0], [2.1, 5.0]]),
    )


def test_one_call_timed_by_hand(call_timing):
    t = call_timing.call_timing(episode(), agent=0, dt=0.1, arrival=0.8)
    assert t.calls == 1  # agent 1's event is not agent 0's call
    assert t.first_call == pytest.approx(0.1)
    assert t.recipient_distance == pytest.approx(2.0)
    assert t.recipient_moved == pytest.approx(0.5)  # 0.1 m at row 4 is under the 0.2 m threshold
    assert t.still == pytest.approx(0.3)  # steps 4-6 (rows 3 -> 6), before the arrival at row 8
    early = call_timing.call_timing(episode(), agent=0, dt=0.1, arrival=0.5)
    assert early.still == pytest.approx(0.2)  # stood still is counted only until the arrival: steps 4-5
    assert (t.crash, t.crash_at, t.calls_before_crash) == (None, None, 0)


def test_the_other_agent_and_a_crash(call_timing):
    blue = call_timing.call_timing(episode(), agent=1, dt=0.1, arrival=None)
    assert (blue.calls, blue.first_call, blue.arrival) == (1, pytest.approx(0.6), None)
    assert blue.recipient_distance == pytest.approx(np.hypot(1.8, 0.3))
    assert blue.recipient_moved == pytest.approx(0.8)  # agent 0 is 0.15 m on at row 7, 0.3 m at row 8
    crashed = call_timing.call_timing(episode([True] * 5 + [False] * 4), agent=0, dt=0.1, arrival=None)
    assert crashed.still == pytest.approx(0.1)  # only the step into row 4 is stood alive
    assert crashed.crash == pytest.approx(0.5)  # removed at row 5
    assert crashed.crash_at == pytest.approx((0.3, 0.0))  # where it stood at row 4
    assert crashed.calls_before_crash == 1


def test_table_groups_by_outcome_and_calls(call_timing):
    T = call_timing.CallTiming
    rows = [
        T(1, 3.0, 2.0, 4.0, 0.5, 9.0),
        T(1, 3.2, 2.2, 4.2, 0.7, 9.4),
        T(2, 3.1, 2.3, 4.1, 8.4, 17.2),
        T(0, None, None, None, 0.0, None),
    ]
    text = call_timing.table(rows, [True, True, True, False])
    lines = text.splitlines()[2:]
    assert lines[0] == "| converged | 1 | 2 | 3.10 | 2.10 | 4.10 | 0.60 | 2 | 9.20 |"
    assert lines[1].startswith("| converged | 2 | 1 | 3.10 |")
    assert lines[2] == "| not converged | 0 | 1 | - | - | - | 0.00 | 0 | - |"
    assert len(lines) == 3


def test_crash_table_counts_by_square(call_timing):
    T = call_timing.CallTiming
    rows = [
        T(0, None, None, None, 0.0, None, 3.1, (-2.92, -0.63), 0),
        T(0, None, None, None, 0.0, None, 3.5, (-2.92, -0.98), 0),
        T(1, 3.2, 2.3, 4.1, 0.0, None, 5.2, (-0.26, -0.28), 1),
        T(1, 3.2, 2.3, 4.1, 0.5, 9.4),
    ]
    lines = call_timing.crash_table(rows).splitlines()[2:]
    assert lines == ["| (-2.75, -0.75) | 2 | 3.30 | 0 |", "| (-0.25, -0.25) | 1 | 5.20 | 1 |"]
