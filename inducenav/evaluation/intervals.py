"""Student's t-intervals over seeds, and how many seeds would part two of them.

The report summarises an experiment of several seeds by the mean of the seeds' test means and a 95%
Student's t-interval over them; `inducenav.evaluation.findings` reads a finding as holding when two
such intervals do not overlap. When they overlap, `seeds_to_part` says how many seeds a side would
part them if the seeds' means and spread stayed as measured: what a finding in direction only would
cost to settle, the compute a result needs past the budget.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from statistics import NormalDist
from typing import Any

import numpy as np

#: Two-sided 95% Student's t quantiles t_{0.975, df} for df = 1 .. 30.
T_975 = (
    12.7062047362, 4.3026527297, 3.1824463053, 2.7764451052, 2.5705818356,
    2.4469118511, 2.3646242516, 2.3060041352, 2.2621571628, 2.2281388520,
    2.2009851601, 2.1788128297, 2.1603686565, 2.1447866879, 2.1314495456,
    2.1199052992, 2.1098155778, 2.1009220402, 2.0930240544, 2.0859634473,
    2.0796138447, 2.0738730679, 2.0686576104, 2.0638985616, 2.0595385528,
    2.0555294386, 2.0518305165, 2.0484071418, 2.0452296421, 2.0422724563,
)  # fmt: skip
Z_975 = 1.959963984540054


def t_quantile(df: int) -> float:
    """t_{0.975, df}: the table for df <= 30, a Cornish-Fisher expansion
    beyond (error < 2e-6). Four decimals had moved a report's last digit."""
    if df < 1:
        raise ValueError(f"df={df} must be >= 1")
    if df <= len(T_975):
        return T_975[df - 1]
    z = Z_975
    return (
        z
        + (z**3 + z) / (4 * df)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * df**3)
    )


def t_interval(values: Sequence[float]) -> dict[str, float]:
    """Mean and 95% t-interval of `values` (>= 2 of them)."""
    x = np.asarray(values, dtype=np.float64)
    if x.size < 2:
        raise ValueError("a t-interval needs at least 2 values")
    mean = float(x.mean())
    half = t_quantile(x.size - 1) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return {"mean": mean, "ci_low": mean - half, "ci_high": mean + half}


#: Seeds a side beyond which `seeds_to_part` gives up (the answer is then "more than this").
MOST_SEEDS = 10_000


def seeds_to_part(
    low: Mapping[str, Any], high: Mapping[str, Any], chance: float = 0.5, most: int = MOST_SEEDS
) -> int | None:
    """The fewest seeds a side at which `low`'s 95% t-interval would end below `high`'s.

    `low` and `high` are summaries with the seeds' means under "values" (as `inducenav.report.summarise`
    gives them for two or more seeds). With `chance=0.5` this is the point projection: the seeds'
    means and standard deviations held as measured, n seeds on each side part the intervals when
    `(mean_high - mean_low) * sqrt(n) > t_{0.975, n-1} * (sd_low + sd_high)`. A larger `chance` asks
    for n at which a new set of n seeds a side would part them that often, treating the measured
    means and deviations as the true ones and the seeds' means as normal (the deviations' own
    spread ignored, so it is approximate): the difference of two means of n seeds has standard
    deviation `sqrt((sd_low^2 + sd_high^2) / n)`, and z_chance of those is added to the margin.

    None where it cannot be said: fewer than two seeds on a side (no spread over seeds to project
    from), `low`'s mean not below `high`'s, or more than `most` seeds needed.
    """
    if not 0.0 < chance < 1.0:
        raise ValueError(f"chance={chance!r} must be strictly between 0 and 1")
    a, b = (np.asarray(s.get("values") or [], dtype=np.float64) for s in (low, high))
    if a.size < 2 or b.size < 2:
        return None
    gap = float(b.mean() - a.mean())
    if not gap > 0.0:
        return None
    sd_a, sd_b = float(a.std(ddof=1)), float(b.std(ddof=1))
    margin = NormalDist().inv_cdf(chance) * math.hypot(sd_a, sd_b)
    for n in range(2, most + 1):
        if gap * math.sqrt(n) > t_quantile(n - 1) * (sd_a + sd_b) + margin:
            return n
    return None
