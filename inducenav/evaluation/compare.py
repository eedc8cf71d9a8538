"""Whether two run folders hold the same numbers: every training-log series, stage result and test figure.

Why: a run is deterministic on one kind of machine and precision, so a run made again (after a change
to the code, or from a stage-1 checkpoint) should match its source to the bit. Where it does not,
this says where it parted: the first differing line of each log series, the stage metrics and the
test numbers that differ. Timings (the clock) and file lists are left out.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

#: Test entries not compared: the clock, the output files, and which checkpoint (a path) was tested.
NOT_COMPARED = ("rollout_time_s", "wall_time_s", "files", "tested_policy")
STAGES = ("stage1", "stage2")


def logged_series(run: Path, stages: Sequence[str] = STAGES) -> dict[str, list[str]]:
    """Each CSV series the run logged in `stages` (`stage/name.csv` -> lines), timing series left out."""
    series = {}
    for stage in stages:
        for path in sorted(run.glob(f"logs/csv/*/scalars/{stage}/**/*.csv")):
            name = str(path.relative_to(run)).split("/scalars/", 1)[1]
            if not name.split("/", 1)[1].startswith("time/"):
                series[name] = path.read_text().splitlines()
    return series


def _stage_differences(source: Path, new: Path, stage: str) -> list[str]:
    """The counters and (non-timing) metrics of a stage's `result.json` that differ, or are in one only."""
    paths = [run / stage / "result.json" for run in (source, new)]
    if not all(p.is_file() for p in paths):
        return [] if not any(p.is_file() for p in paths) else ["result.json"]
    old, fresh = (json.loads(p.read_text()) for p in paths)
    differing = ["counters"] if old.get("counters") != fresh.get("counters") else []
    a, b = old.get("metrics", {}), fresh.get("metrics", {})
    # A metric the source never had (a newer run's additions, such as validation) is an addition, not a difference.
    return differing + sorted(k for k in a if not k.startswith("time/") and a[k] != b.get(k))


def compare_runs(source: Path, new: Path, stages: Sequence[str] = STAGES) -> dict[str, Any]:
    """Which of `source`'s log series, stage results and test numbers `new` does not repeat, and which
    series `new` logs besides. `identical` when nothing of the source's differs."""
    old_logs, new_logs = logged_series(source, stages), logged_series(new, stages)
    parted = {}
    for name in sorted(old_logs):
        a, b = old_logs[name], new_logs.get(name, [])
        if a != b:
            differing = [i for i, (x, y) in enumerate(zip(a, b, strict=False)) if x != y]
            parted[name] = (differing[0] if differing else min(len(a), len(b))) + 1
    stage_results = {stage: diff for stage in stages if (diff := _stage_differences(source, new, stage))}
    old_test = json.loads((source / "test" / "metrics.json").read_text())
    new_test = json.loads((new / "test" / "metrics.json").read_text())
    test_differs = sorted(
        k for k in set(old_test) | set(new_test) if k not in NOT_COMPARED and old_test.get(k) != new_test.get(k)
    )
    return {
        "stages": list(stages),
        "series": len(old_logs),
        "series_differing": parted,  # stage/series -> first differing line (1-based)
        "series_added": sorted(set(new_logs) - set(old_logs)),
        "stage_results_differing": stage_results,
        "test_keys_differing": test_differs,
        "identical": not parted and not stage_results and not test_differs,
    }
