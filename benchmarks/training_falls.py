"""Does a stage's training success fall and stay down? The largest fall below the best so far, per run.

    python benchmarks/training_falls.py RUN [RUN ...] [--stage stage2] [--last 5] [--drop 0.3] [--kl 0.015]

Reads each run's CSV training log (`logs/csv/*/scalars/<stage>/episode/success_rate.csv`: one point
per iteration in which training episodes ended, the success over those episodes) and prints one row
per run: how many points, the best, the last and the mean of the last `--last`, and the largest fall
below the best seen so far, with the point where it happened. The test measures the policy at the
end of stage 2, so a run whose success fell late and did not recover tests below what it had learned;
one that fell and recovered does not.

Then, whether the falls came with large updates: every drop of at least `--drop` from one point to
the next, with the largest approximate KL (`loss/kl_approx`, one per iteration: how far that
iteration's updates moved the policy from the one that collected its batch) among the iterations
after the point before the previous one, up to the fallen point (the updates that shaped the policy
which played those episodes, and the one before). A KL limit (`algo.target_kl`) acts only on
updates past 1.5 x its value, so a fall with a small KL is one it would not have stopped.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from inducenav.report import training_curve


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


def read_series(run: Path, stage: str, name: str) -> np.ndarray | None:
    """A run's logged `name` in `stage` as [points, (step, value)], in step order (None if not logged)."""
    curve = training_curve(run, name, stages=(stage,))
    return None if curve is None else np.column_stack(curve)


def drops_with_kl(success: np.ndarray, kl: np.ndarray, drop: float) -> list[tuple[int, float, float]]:
    """(1-based point, drop, largest KL of the iterations after point - 2 up to the point, NaN if none)
    for every drop of at least `drop` from one point to the next. Both series are [points, (step, value)]."""
    out = []
    for i in range(1, len(success)):
        fell = success[i - 1, 1] - success[i, 1]
        if fell >= drop - 1e-12:
            start = success[i - 2, 0] if i >= 2 else -np.inf
            window = kl[(kl[:, 0] > start) & (kl[:, 0] <= success[i, 0]), 1]
            out.append((i + 1, float(fell), float(window.max()) if window.size else float("nan")))
    return out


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
    parser.add_argument("--drop", type=float, default=0.3, help="a drop from one point to the next (default 0.3)")
    parser.add_argument("--kl", type=float, default=0.015, help="a large iteration KL (default 0.015)")
    args = parser.parse_args(argv)
    if args.last < 1:
        raise SystemExit(f"--last {args.last}: must be at least 1")
    missing = [str(r) for r in args.runs if not r.is_dir()]
    if missing:
        raise SystemExit(f"not a run folder: {', '.join(missing)}")
    success = {run: read_series(run, args.stage, "episode/success_rate") for run in args.runs}
    rows = [(run.name, None if s is None or not len(s) else falls(s[:, 1], args.last)) for run, s in success.items()]
    print(f"{args.stage}: training success (`episode/success_rate`), one point per iteration that ended episodes")
    print(table(rows, args.last))
    print(f"\ndrops of {args.drop:g} or more from one point to the next, and the largest KL before each")
    print("| run | point | drop | largest KL of the two rounds up to it |\n|---|---:|---:|---:|")
    total = large = 0
    for run in args.runs:
        kl = read_series(run, args.stage, "loss/kl_approx")
        if success[run] is None or kl is None:
            continue
        for point, fell, worst in drops_with_kl(success[run], kl, args.drop):
            total, large = total + 1, large + int(worst >= args.kl)
            print(f"| {run.name} | {point} | {fell:.2f} | {worst:.4f} |")
    print(f"\n{total} drops; {large} with a KL of {args.kl:g} or more among the iterations before them")


if __name__ == "__main__":
    main()
