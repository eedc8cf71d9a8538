"""How often a run's agents called, by quarter of each stage's training episodes, and in its tests.

    python benchmarks/reminders_by_quarter.py RUN [RUN ...] [--parts 4] [--target]

Does a run give the call up, and when? The trainer logs, for every iteration in which training
episodes ended, how many ended (`episode/count`) and their mean reminders per episode among all
agents (`episode/voice_reminders`; the target's alone with `--target`). A plain mean of the logged
points would weigh an iteration that ended 10 episodes like one that ended 300, so each point
stands for its episodes here: the series is repeated by `episode/count`, in the order the episodes
ended, cut into `--parts` near-equal parts (`np.array_split`), and each part's mean printed.

Then each test folder of the run (`test*/metrics.json`): the reminders in its episodes, the target's,
and how many calls met the inducer's rule and how many inducees met the inducee's.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from inducenav.report import training_curve

STAGES = ("stage1", "stage2")


def logged(run: Path, stage: str, scalar: str) -> dict[float, float]:
    """`step -> value` of one logged scalar in one stage (a step logged twice, as after a resume, keeps
    its last value); empty if the run did not log it."""
    curve = training_curve(run, scalar, stages=(stage,))  # in step order, a step's repeats in file order
    return {} if curve is None else dict(zip(curve[0].tolist(), curve[1].tolist(), strict=True))


def by_parts(per_episode: np.ndarray, episodes: np.ndarray, parts: int) -> tuple[int, list[float]]:
    """(episodes, mean of each part) of a series of per-iteration means, each weighted by the episodes
    it stands for, cut into `parts` near-equal runs of episodes in the order they ended."""
    counts = np.rint(episodes).astype(int)
    if (counts < 0).any() or counts.sum() < parts:
        raise ValueError(f"{counts.sum()} episodes cannot be cut into {parts} parts")
    every = np.repeat(per_episode, counts)
    return int(every.size), [float(p.mean()) for p in np.array_split(every, parts)]


def stage_parts(run: Path, stage: str, scalar: str, parts: int) -> tuple[int, list[float]] | None:
    """`by_parts` of a run's stage (None if that stage logged no episodes)."""
    values, counts = logged(run, stage, scalar), logged(run, stage, "episode/count")
    steps = sorted(values)
    if not steps:
        return None
    missing = [s for s in steps if s not in counts]
    if missing:
        raise SystemExit(f"{run}: {stage}/{scalar} logged at step {missing[0]:.0f} without episode/count")
    return by_parts(np.array([values[s] for s in steps]), np.array([counts[s] for s in steps]), parts)


def test_rows(run: Path) -> list[str]:
    """One markdown row per test folder of the run."""
    rows = []
    for path in sorted(run.glob("test*/metrics.json")):
        c = json.loads(path.read_text()).get("counts", {})
        n = c.get("episodes", 0)
        if "voice_reminders" not in c:
            rows.append(f"| {run.name} | {path.parent.name} | {n} | no counts | | | |")
            continue
        per = c["voice_reminders"] / n if n else float("nan")
        rows.append(
            f"| {run.name} | {path.parent.name} | {n} | {c['voice_reminders']} ({per:.3f}) | "
            f"{c['voice_reminders_target']} | {c['inducer_successes']} of {c['inducer_events']} | "
            f"{c['inducee_successes']} of {c['inducee_events']} |"
        )
    return rows


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders")
    parser.add_argument("--parts", type=int, default=4, help="parts of each stage's episodes (default 4)")
    parser.add_argument("--target", action="store_true", help="the target's reminders, not all agents'")
    args = parser.parse_args(argv)
    if args.parts < 1:
        raise SystemExit(f"--parts {args.parts}: must be at least 1")
    missing = [str(r) for r in args.runs if not r.is_dir()]
    if missing:
        raise SystemExit(f"not a run folder: {', '.join(missing)}")
    scalar = "episode/voice_reminders_target" if args.target else "episode/voice_reminders"
    who = "the target's" if args.target else "all agents'"
    print(f"training: {who} reminders per episode (`{scalar}`), by part of each stage's episodes")
    heads = " | ".join(f"part {i + 1}" for i in range(args.parts))
    print(f"| run | stage | episodes | {heads} |\n|---|---|---:|{'---:|' * args.parts}")
    for run in args.runs:
        for stage in STAGES:
            got = stage_parts(run, stage, scalar, args.parts)
            if got is None:
                print(f"| {run.name} | {stage} | no log |{' |' * args.parts}")
                continue
            episodes, means = got
            print(f"| {run.name} | {stage} | {episodes} | {' | '.join(f'{m:.3f}' for m in means)} |")
    print("\ntests: reminders among all agents (per episode), the target's, calls meeting the inducer's rule,")
    print("inducees meeting the inducee's")
    print("| run | test | episodes | reminders | target's | inducer's rule | inducee's rule |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for run in args.runs:
        print("\n".join(test_rows(run)) or f"| {run.name} | no test | | | | | |")


if __name__ == "__main__":
    main()
