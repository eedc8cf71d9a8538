"""Does a stage's training success fall and stay down? The largest fall below the best so far, per run.

    python benchmarks/training_falls.py RUN [RUN ...] [--stage stage2] [--last 5]

Reads each run's CSV training log (`logs/csv/*/scalars/<stage>/episode/success_rate.csv`: one point
per iteration in which training episodes ended, the success over those episodes) and prints one row
per run: how many points, the best, the last and the mean of the last `--last`, and the largest fall
below the best seen so far, with the point where it happened. The test measures the policy at the
end of stage 2, so a run whose success fell late and did not recover tests below what it had learned;
one that fell and recovered does not.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np


@dataclasses.dataclass
class Falls:
    """One run's logged success in one stage."""

    points: int
    best: float
    last: float
    last_mean: float  # mean of the last `last` points
    fall: float  # largest drop below the running best
    fall_at: int | None  # 1-based point of that drop (None: it never fell)


def falls(success: np.ndarray, last: int = 5) -> Falls:
    """The summary of one logged success series (see the module docstring)."""
    if success.size == 0:
        raise ValueError("no logged points")
    below = np.maximum.accumulate(success) - success
    worst = int(np.argmax(below))
    fall = float(below[worst])
    return Falls(
        points=int(success.size),
        best=float(success.max()),
        last=float(success[-1]),
        last_mean=float(success[-last:].mean()),
        fall=fall,
        fall_at=worst + 1 if fall > 0 else None,
    )


def read_success(run: Path, stage: str) -> np.ndarray | None:
    """A run's logged success in `stage`, in logged order (None if the run has no such log)."""
    paths = sorted(run.glob(f"logs/csv/*/scalars/{stage}/episode/success_rate.csv"))
    if not paths:
        return None
    data = np.loadtxt(paths[0], delimiter=",", ndmin=2)
    return data[np.argsort(data[:, 0], kind="stable"), 1]


def table(rows: Sequence[tuple[str, Falls | None]], last: int) -> str:
    """A markdown table, one row per run (a run without the log says so)."""
    lines = [
        f"| run | points | best | last | mean of last {last} | largest fall below the best | at point |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, f in rows:
        if f is None:
            lines.append(f"| {name} | no log | | | | | |")
            continue
        at = "-" if f.fall_at is None else str(f.fall_at)
        lines.append(f"| {name} | {f.points} | {f.best:.2f} | {f.last:.2f} | {f.last_mean:.2f} | {f.fall:.2f} | {at} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders")
    parser.add_argument("--stage", default="stage2", choices=("stage1", "stage2"))
    parser.add_argument("--last", type=int, default=5, help="points averaged at the end (default 5)")
    args = parser.parse_args(argv)
    if args.last < 1:
        raise SystemExit(f"--last {args.last}: must be at least 1")
    missing = [str(r) for r in args.runs if not r.is_dir()]
    if missing:
        raise SystemExit(f"not a run folder: {', '.join(missing)}")
    rows = []
    for run in args.runs:
        success = read_success(run, args.stage)
        rows.append((run.name, None if success is None or success.size == 0 else falls(success, args.last)))
    print(f"{args.stage}: training success (`episode/success_rate`), one point per iteration that ended episodes")
    print(table(rows, args.last))


if __name__ == "__main__":
    main()
