"""How many seeds would part two t-intervals: hand-computed cases, and the report's own rule as the check."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from inducenav.evaluation.intervals import seeds_to_part, t_interval


def summary(values: list[float]) -> dict:
    return {**t_interval(values), "values": values}


def test_the_point_projection_by_hand():
    # Means 2 and 6, both standard deviations sqrt(2): part when 4 sqrt(n) > t_{n-1} * 2 sqrt(2).
    # n = 4: 8.000 against 3.1824 * 2.8284 = 9.001, not yet; n = 5: 8.944 against 2.7764 * 2.8284 = 7.853.
    assert seeds_to_part(summary([1.0, 3.0]), summary([5.0, 7.0])) == 5


def test_four_times_in_five_by_hand():
    # The margin adds z_0.8 * sqrt(2 + 2) = 0.8416 * 2 = 1.683: n = 5 needs 7.853 + 1.683 = 9.536 > 8.944;
    # n = 6: 2.5706 * 2.8284 + 1.683 = 8.954 < 4 sqrt(6) = 9.798.
    assert seeds_to_part(summary([1.0, 3.0]), summary([5.0, 7.0]), chance=0.8) == 6


def test_what_cannot_be_projected():
    assert seeds_to_part({"mean": 2.0, "ci_low": 1.0, "ci_high": 3.0}, summary([5.0, 7.0])) is None  # one seed
    assert seeds_to_part(summary([5.0, 7.0]), summary([1.0, 3.0])) is None  # the wrong way round
    assert seeds_to_part(summary([1.0, 3.0]), summary([1.0, 3.0])) is None  # equal means
    assert seeds_to_part(summary([0.0, 10.0]), summary([0.01, 10.01]), most=50) is None  # beyond `most`
    assert seeds_to_part(summary([1.0, 1.0]), summary([2.0, 2.0])) == 2  # no spread: apart at once
    with pytest.raises(ValueError, match="chance=1.0"):
        seeds_to_part(summary([1.0, 3.0]), summary([5.0, 7.0]), chance=1.0)


def with_moments(mean: float, sd: float, n: int) -> list[float]:
    """n values with exactly this mean and sample standard deviation."""
    base = np.arange(n, dtype=np.float64)
    base = (base - base.mean()) / base.std(ddof=1)
    return list(mean + sd * base)


@settings(max_examples=60, deadline=None)
@given(
    low=st.lists(st.floats(0.0, 20.0), min_size=2, max_size=8),
    high=st.lists(st.floats(0.0, 20.0), min_size=2, max_size=8),
)
# Found by hypothesis: no spread, the means one ulp apart (of 2 and of 3 equal values); rebuilding the
# samples at n = 2 rounds them back the other way.
@example(low=[15.028708633724808] * 2, high=[15.028708633724808] * 3)
def test_at_the_projected_count_the_reports_intervals_part_and_one_fewer_they_do_not(low, high):
    n = seeds_to_part(summary(low), summary(high), most=2_000)
    a, b = np.asarray(low), np.asarray(high)
    if not b.mean() > a.mean():
        assert n is None
        return
    if n is None:  # too close for 2,000 seeds
        return
    sd_a, sd_b = a.std(ddof=1), b.std(ddof=1)
    lo, hi = t_interval(with_moments(a.mean(), sd_a, n)), t_interval(with_moments(b.mean(), sd_b, n))
    assert lo["ci_high"] < hi["ci_low"] + 1e-9  # round-off in rebuilding the samples, as below
    if n > 2:
        fewer = n - 1
        lo, hi = t_interval(with_moments(a.mean(), sd_a, fewer)), t_interval(with_moments(b.mean(), sd_b, fewer))
        assert not lo["ci_high"] < hi["ci_low"] - 1e-9
