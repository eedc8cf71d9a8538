"""Stage 2's held-out episodes along training: where each run's validation went, and whether it was still going.

    python benchmarks/validation_curves.py RUN [RUN ...] [--parts 4] [--figure PATH [--by-experiment]]

Reads each run's validation log (`logs/csv/*/scalars/stage2/validation/*.csv`: every
`budget.validation_interval` iterations and at the end, the same `budget.validation_episodes` held-out
set-spawn episodes each time) and prints one table row per run: its stage 2's length, the mean held-out
convergence time (a failed episode counts its full length) in each of `--parts` equal parts of stage 2,
the last and the best validation, and the safe success (converged, nothing crashed) of the last part.
The test measures one policy; the curve says whether more of the same training would have moved it:
a run whose last part is still well below the one before had not finished learning when stage 2 ended.
With `--figure`, the curves against stage-2 env-steps; with `--by-experiment` too, one colour and one
legend entry per experiment (as `inducenav.report` groups them), so that thirty seeds stay readable.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from inducenav.evaluation.figures import pyplot
from inducenav.experiment import RESULT_FILE
from inducenav.report import load_run, training_curve

VALIDATION = "validation"


@dataclasses.dataclass
class Curve:
    """One run's stage-2 validation: env-steps into stage 2, convergence time (s), safe success (None
    where the run predates its logging)."""

    steps: np.ndarray
    convergence_time: np.ndarray
    safe_success: np.ndarray | None


def stage1_frames(run: Path) -> int:
    """Where stage 2 starts on the run's frame counter (it keeps counting across stages): the env-steps
    stage 1 ran, as its `result.json` counted them (whole iterations, so not always `budget.stage1_frames`)."""
    return int(json.loads((run / "stage1" / RESULT_FILE).read_text())["counters"]["frames"])


def read_curve(run: Path) -> Curve | None:
    """The run's logged stage-2 validation (None if it logged none)."""
    time = training_curve(run, f"{VALIDATION}/convergence_time", stages=("stage2",))
    if time is None:
        return None
    safe = training_curve(run, f"{VALIDATION}/safe_success_rate", stages=("stage2",))
    return Curve(time[0] - stage1_frames(run), time[1], None if safe is None else safe[1])


def part_means(steps: np.ndarray, values: np.ndarray, parts: int) -> list[float]:
    """Mean of `values` in each of `parts` equal spans of (0, last step]; NaN where a span has no point."""
    edges = np.linspace(0.0, float(steps[-1]), parts + 1)
    which = np.clip(np.searchsorted(edges, steps, side="left") - 1, 0, parts - 1)
    return [float(values[which == k].mean()) if (which == k).any() else float("nan") for k in range(parts)]


def table(rows: Sequence[tuple[str, Curve | None]], parts: int) -> str:
    """A markdown table, one row per run (a run without a validation log says so)."""
    head = " | ".join(f"part {k + 1}" for k in range(parts))
    lines = [
        f"| run | stage-2 env-steps | points | held-out convergence time (s), mean by part: {head} "
        f"| last (s) | best (s) at env-step | safe success, last part |",
        "|---|---:|---:|" + "---:|" * parts + "---:|---:|---:|",
    ]
    for name, c in rows:
        if c is None:
            lines.append(f"| {name} | no validation log |" + " |" * (parts + 4))
            continue
        means = " | ".join(f"{m:.2f}" for m in part_means(c.steps, c.convergence_time, parts))
        best = int(np.argmin(c.convergence_time))
        safe = "n/a" if c.safe_success is None else f"{part_means(c.steps, c.safe_success, parts)[-1]:.2f}"
        lines.append(
            f"| {name} | {int(c.steps[-1]):,} | {c.steps.size} | {means} | {c.convergence_time[-1]:.2f} "
            f"| {c.convergence_time[best]:.2f} at {int(c.steps[best]):,} | {safe} |"
        )
    return "\n".join(lines)


def figure(rows: Sequence[tuple[str, Curve | None]], path: Path, groups: Sequence[str] | None = None) -> None:
    """Held-out convergence time and safe success against stage-2 env-steps, one line per run; with
    `groups` (one per row), the runs of a group share a colour and one legend entry."""
    plt = pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
    counts = Counter(groups or ())
    colours = {g: f"C{i}" for i, g in enumerate(counts)}  # in first-seen order
    labelled: set[str] = set()
    for i, (name, c) in enumerate(rows):
        if c is None:
            continue
        group = groups[i] if groups is not None else None
        style = {"lw": 1}
        if group is None:
            style["label"] = name
        else:
            style.update(color=colours[group], alpha=0.7)
            if group not in labelled:
                style["label"] = f"{group} ({counts[group]} run{'' if counts[group] == 1 else 's'})"
                labelled.add(group)
        (line,) = top.plot(c.steps, c.convergence_time, **style)
        if c.safe_success is not None:
            bottom.plot(c.steps, 100 * c.safe_success, lw=1, color=line.get_color(), alpha=line.get_alpha())
    top.set_ylabel("held-out convergence time (s)")
    bottom.set_ylabel("held-out safe success (%)")
    bottom.set_xlabel("stage-2 env-steps")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    top.legend(fontsize=7)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders")
    parser.add_argument("--parts", type=int, default=4, help="equal parts of stage 2 to average over (default 4)")
    parser.add_argument("--figure", type=Path, help="write the curves here (a .png)")
    parser.add_argument(
        "--by-experiment", action="store_true", help="with --figure: one colour and legend entry per experiment"
    )
    args = parser.parse_args(argv)
    if args.parts < 1:
        raise SystemExit(f"--parts {args.parts}: must be at least 1")
    if args.by_experiment and args.figure is None:
        raise SystemExit("--by-experiment colours the figure: give --figure PATH too")
    missing = [str(r) for r in args.runs if not (r / "config.yaml").is_file()]
    if missing:
        raise SystemExit(f"not a run folder (no config.yaml): {', '.join(missing)}")
    rows = [
        (str(run), read_curve(run))  # as given: the run folders compared often share their names
        for run in args.runs
    ]
    print("stage 2's validation episodes (`logs/csv/*/scalars/stage2/validation/`), by part of stage 2")
    print(table(rows, args.parts))
    if args.figure is not None:
        # the report's experiment of each run (config.yaml's `name`), so the colours match its tables
        figure(rows, args.figure, [load_run(run).name for run in args.runs] if args.by_experiment else None)
        print(f"\nfigure: {args.figure}")


if __name__ == "__main__":
    main()
