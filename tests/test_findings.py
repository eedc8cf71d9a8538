"""The paper's findings checked on hand-made summaries: each verdict, and the report's section."""

from __future__ import annotations

import json

import pytest

from inducenav.evaluation.findings import (
    DIRECTION_ONLY,
    FAILS,
    FINDINGS,
    HOLDS,
    MISSING,
    check_findings,
    lower,
    worst,
)
from inducenav.evaluation.intervals import seeds_to_part, t_interval
from inducenav.report import build_report
from tests.test_report import fake_metrics, make_run


def summ(mean: float, half: float = 0.5) -> dict[str, float]:
    return {"mean": mean, "ci_low": mean - half, "ci_high": mean + half}


def by_start(summaries, start: str) -> dict[str, str]:
    rows = [r for r in check_findings(summaries) if r["finding"].startswith(start)]
    assert len(rows) == 1, start
    return rows[0]


def test_a_comparison_holds_only_when_the_intervals_part():
    assert lower(summ(5.0), summ(7.0)) == HOLDS  # [4.5, 5.5] below [6.5, 7.5]
    assert lower(summ(5.0), summ(5.8)) == DIRECTION_ONLY  # [4.5, 5.5] meets [5.3, 6.3]
    assert lower(summ(7.0), summ(5.0)) == FAILS
    assert lower(summ(30.0, 0.0), summ(30.0, 0.0)) == FAILS  # equal means: not lower
    assert worst([HOLDS, DIRECTION_ONLY]) == DIRECTION_ONLY
    assert worst([HOLDS, FAILS, DIRECTION_ONLY]) == FAILS
    assert worst([FAILS, MISSING]) == MISSING


def paperlike() -> dict:
    """Summaries shaped like the paper's results (its means, intervals of +-0.5 or +-2 points)."""
    t, c, s, r = "convergence_time", "collisions_per_50_episodes", "success_rate", "voice_reminders_target"
    return {
        ("s1", "ideal"): {t: summ(5.3)},
        ("s1", "non_inducement"): {t: summ(7.4), c: summ(0.1, 0.1), s: summ(0.984, 0.01), r: summ(0.0, 0.0)},
        ("s1", "inducement"): {t: summ(8.0), c: summ(0.1, 0.1), s: summ(0.979, 0.01), r: summ(0.4, 0.1)},
        ("s2_1", "non_inducement"): {t: summ(11.0), c: summ(8.08), s: summ(0.835, 0.02), r: summ(0.0, 0.0)},
        ("s2_1", "inducement"): {t: summ(8.0), c: summ(3.16), s: summ(0.922, 0.02), r: summ(1.0, 0.1)},
        ("s2_2", "non_inducement"): {t: summ(12.4), c: summ(8.0), s: summ(0.922, 0.02), r: summ(0.0, 0.0)},
        ("s2_2", "inducement"): {t: summ(5.5), c: summ(3.0), s: summ(0.927, 0.02), r: summ(1.5, 0.1)},
        ("s3", "non_inducement"): {t: summ(29.9), c: summ(10.2), s: summ(0.0245, 0.01), r: summ(0.0, 0.0)},
        ("s3", "inducement"): {t: summ(17.4), c: summ(13.2), s: summ(0.662, 0.02), r: summ(2.0, 0.1)},
    }


def test_the_papers_own_numbers_reproduce_every_finding():
    rows = check_findings(paperlike())
    assert len(rows) == len(FINDINGS) == 6
    assert [r["verdict"] for r in rows] == [HOLDS] * 6, rows
    s3 = by_start(paperlike(), "S3")
    assert "2.5% [1.5, 3.5] (non-inducement) vs 66.2% [64.2, 68.2] (inducement)" in s3["ours"]
    assert "80% aim" not in s3["ours"]  # 66.2% is short of the aim


def test_each_finding_fails_the_way_its_text_says():
    data = paperlike()
    # S1: inducement clearly faster in the open contradicts "no gain"; slightly faster does not.
    data[("s1", "inducement")]["convergence_time"] = summ(6.0)
    assert by_start(data, "S1: inducement")["verdict"] == FAILS
    data[("s1", "inducement")]["convergence_time"] = summ(7.2)
    assert by_start(data, "S1: inducement")["verdict"] == HOLDS
    # S1 ideal: slower than one of the two.
    data[("s1", "ideal")]["convergence_time"] = summ(7.7)
    assert by_start(data, "S1: ideal")["verdict"] == FAILS
    # S2-1: faster but more collisions -> the conjunction fails.
    data[("s2_1", "inducement")]["collisions_per_50_episodes"] = summ(9.0)
    assert by_start(data, "S2-1")["verdict"] == FAILS
    # S2-2: neither converges (30 s each, as in this project's runs).
    data[("s2_2", "inducement")]["convergence_time"] = summ(30.0, 0.0)
    data[("s2_2", "non_inducement")]["convergence_time"] = summ(30.0, 0.0)
    assert by_start(data, "S2-2")["verdict"] == FAILS
    # S3: the thresholds, on the means, then the intervals apart.
    data[("s3", "inducement")]["success_rate"] = summ(0.65, 0.01)
    assert by_start(data, "S3")["verdict"] == FAILS
    data[("s3", "inducement")]["success_rate"] = summ(0.858, 0.3)  # [0.558, 1.158] clear of [0.0145, 0.0345]
    assert by_start(data, "S3")["verdict"] == HOLDS and "past the 80% aim" in by_start(data, "S3")["ours"]
    data[("s3", "inducement")]["success_rate"] = summ(0.70, 0.69)  # [0.01, 1.39] meets [0.0145, 0.0345]
    assert by_start(data, "S3")["verdict"] == DIRECTION_ONLY
    data[("s3", "inducement")]["success_rate"] = summ(0.858, 0.3)
    data[("s3", "non_inducement")]["success_rate"] = summ(0.11, 0.01)
    assert by_start(data, "S3")["verdict"] == FAILS
    # Fig. 9: S2-1 above S2-2 breaks the order; touching intervals weaken it.
    data[("s2_1", "inducement")]["voice_reminders_target"] = summ(1.6, 0.1)
    assert by_start(data, "Fig. 9")["verdict"] == FAILS
    data[("s2_1", "inducement")]["voice_reminders_target"] = summ(1.45, 0.1)
    assert by_start(data, "Fig. 9")["verdict"] == DIRECTION_ONLY


def test_a_mean_that_is_not_a_number_cannot_be_checked():
    # A NaN compares false both ways: read as a measurement it would turn S1's "no gain" into "holds".
    data = paperlike()
    data[("s1", "inducement")]["convergence_time"] = summ(float("nan"))
    data[("s3", "non_inducement")]["success_rate"] = summ(float("nan"))
    assert by_start(data, "S1: inducement")["verdict"] == MISSING
    assert by_start(data, "S3")["verdict"] == MISSING


@pytest.mark.parametrize("absent", [("s1", "ideal"), ("s2_2", "inducement"), ("s3", "non_inducement")])
def test_a_finding_without_its_experiments_cannot_be_checked(absent):
    data = paperlike()
    del data[absent]
    rows = {r["finding"]: r for r in check_findings(data)}
    missing = [r for r in rows.values() if r["verdict"] == MISSING]
    assert missing and all("no tested" in r["ours"] for r in missing)
    assert all(r["verdict"] == HOLDS for r in rows.values() if r not in missing)


def test_the_report_checks_the_findings_on_its_runs(tmp_path):
    root = tmp_path / "runs"
    make_run(root, "s3_inducement", 0, "s3", True, fake_metrics(0.90, 9.0, 5.0, 2.0))
    make_run(root, "s3_inducement", 1, "s3", True, fake_metrics(0.80, 11.0, 7.0, 2.0))
    make_run(root, "s3_no_inducement", 0, "s3", False, fake_metrics(0.02, 29.8, 40.0, 0.0))
    result = build_report([root], tmp_path / "report")
    s3 = next(f for f in result["findings"] if f["finding"].startswith("S3"))
    assert s3["verdict"] == HOLDS
    # Two seeds: t-interval 85.0 +- 12.7062 * 5 = [21.5, 148.5]; one seed: its bootstrap interval.
    assert "2.0% [0.0, 4.0] (non-inducement) vs 85.0% [21.5, 148.5] (inducement)" in s3["ours"]
    others = [f["verdict"] for f in result["findings"] if f is not s3]
    assert others == [MISSING] * 5
    md = (tmp_path / "report" / "report.md").read_text()
    assert "## The paper's findings, checked" in md and "| **holds** |" in md
    assert "| finding | criterion | verdict | ours | seeds to part |" in md
    assert json.loads((tmp_path / "report" / "report.json").read_text())["findings"] == result["findings"]


def seeds(values: list[float]) -> dict:
    """A summary over seeds as the report makes it (t-interval, the seeds' means kept)."""
    return {**t_interval(values), "values": values}


def test_a_finding_in_direction_only_says_how_many_seeds_would_part_it():
    data = paperlike()
    assert all(r["to_part"] == "" for r in check_findings(data))  # every finding holds: nothing to project
    # S2-2 with means 2 and 6 s, both spreads sqrt(2): 5 seeds a side, 6 for four times in five
    # (tests/test_intervals.py computes both by hand).
    data[("s2_2", "inducement")]["convergence_time"] = seeds([1.0, 3.0])
    data[("s2_2", "non_inducement")]["convergence_time"] = seeds([5.0, 7.0])
    row = by_start(data, "S2-2")
    assert row["verdict"] == DIRECTION_ONLY
    assert row["to_part"] == "5 seeds a side as measured; 6 to part 80% of the time"
    # A side of one seed has no spread over seeds to project from.
    data[("s2_2", "inducement")]["convergence_time"] = summ(5.0, 4.0)
    assert by_start(data, "S2-2")["to_part"].startswith("not projected: one seed")
    # S2-1's two comparisons: the finding parts when the slower of them does (collisions here, nearer).
    data[("s2_1", "inducement")]["convergence_time"] = seeds([1.0, 3.0])
    data[("s2_1", "non_inducement")]["convergence_time"] = seeds([5.0, 7.0])
    data[("s2_1", "inducement")]["collisions_per_50_episodes"] = seeds([1.0, 3.0])
    data[("s2_1", "non_inducement")]["collisions_per_50_episodes"] = seeds([3.0, 5.0])
    assert by_start(data, "S2-1")["to_part"].startswith(f"{seeds_to_part(seeds([1.0, 3.0]), seeds([3.0, 5.0]))} ")
    assert seeds_to_part(seeds([1.0, 3.0]), seeds([3.0, 5.0])) > 5
    # S1's "no gain" is a claim of no effect: overlapping intervals hold it, and no count is given.
    data[("s1", "inducement")]["convergence_time"] = seeds([6.0, 8.0])
    data[("s1", "non_inducement")]["convergence_time"] = seeds([7.0, 9.0])
    assert by_start(data, "S1: inducement")["verdict"] == HOLDS
    assert by_start(data, "S1: inducement")["to_part"] == ""
