"""Stage 2's last policy against the one its validation kept, on the same test.

    python benchmarks/best_policy.py RUN [RUN ...]

The protocol tests the policy at the end of stage 2, so a run whose training success fell late
and stayed down tests below what it had learned (`benchmarks/training_falls.py`). Stage 2 also
keeps, in `stage2/best/`, the policy that did best on its validation episodes (`budget.validation_*`:
held-out episodes played every few iterations; the highest success, or with
`budget.validation_criterion=safe_success` the most episodes converged with no crash, ties broken by
the shortest convergence time). For each run folder this prints when that policy was kept (its stage-2
iteration) and its validation numbers, then the test of both policies: the last from
`test/metrics.json` (the protocol's), the kept one from `test_best/metrics.json`, evaluated here when
missing with the protocol's own test (the run's `budget.test_episodes`, sampled or deterministic as
its `protocol.deterministic_test`, the same seed). The choice is made on validation episodes and
the test is on others, so the kept policy's test is not inflated by the choice; but a run tested
that way is not the paper's protocol, which tests the last. `python -m inducenav.report RUN ...
policy=best` builds the report across runs from these tests.

    python benchmarks/best_policy.py runs/study/* --copy-to results/study

puts each kept policy's test (metrics and figures, not the per-episode CSV) beside the study's copy of
the run, `results/study/runs/<run>/test_best/`, as `benchmarks/paper_study.py --out` copies the rest.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from torchrl.checkpoint import resolve_checkpoint_path

from inducenav.experiment import BEST_DIR, has_checkpoint, load_policy, load_run_config, protocol_test
from inducenav.report import COMMITTED_RUN_PARTS, copy_run_parts
from inducenav.report import KEPT_POLICY_TEST_DIR as BEST_TEST
from inducenav.training.config import VALIDATION_CRITERIA


def best_test(run: Path) -> dict:
    """The kept policy's test metrics of `run`, evaluated (and saved under `test_best/`) if missing."""
    path = run / BEST_TEST / "metrics.json"
    if not path.exists():
        kept = run / "stage2" / BEST_DIR
        policy, scenario, set_spawn, _ = load_policy(kept)
        checkpoint = resolve_checkpoint_path(kept)
        protocol_test(
            policy,
            load_run_config(run),
            scenario,
            set_spawn,
            run / BEST_TEST,
            tested="best",
            checkpoint=checkpoint,
            run_dir=run,
        )
    return json.loads(path.read_text())


def copy_best_test(run: Path, out: Path) -> Path:
    """Copy `run`'s kept-policy test into `out/runs/<run name>/test_best/` (a study's `--out` layout): the
    committed parts of it (`COMMITTED_RUN_PARTS`, the same a study copies), not its CSV or GIF."""
    copy_run_parts(run, out / "runs" / run.name, [p for p in COMMITTED_RUN_PARTS if p.startswith(f"{BEST_TEST}/")])
    return out / "runs" / run.name / BEST_TEST


def _cell(metrics: dict, key: str, scale: float = 1.0, digits: int = 2) -> str:
    m = metrics[key]
    if m.get("mean") is None:
        return "n/a"
    return f"{scale * m['mean']:.{digits}f} [{scale * m['ci_low']:.{digits}f}, {scale * m['ci_high']:.{digits}f}]"


def _kept_score(best: dict) -> str:
    """The kept policy's validation rate, named by the criterion that chose it (`budget.validation_criterion`)."""
    for criterion in VALIDATION_CRITERIA:
        if f"best/{criterion}_rate" in best:
            return f"{100 * best[f'best/{criterion}_rate']:.0f}% {criterion.replace('_', ' ')}"
    raise KeyError(f"no best/<criterion>_rate among {sorted(best)}")


def row(run: Path) -> str:
    """One markdown row: when the kept policy was kept, then the last and the kept policy's test."""
    best = json.loads((run / "stage2" / "result.json").read_text())["metrics"]
    last, kept = json.loads((run / "test" / "metrics.json").read_text()), best_test(run)
    cells = [
        run.name,
        f"{best['best/iteration']:.0f}",
        _kept_score(best),
        f"{best['best/convergence_time']:.2f}",
    ]
    for m in (last, kept):
        cells += [
            _cell(m, "success_rate", 100.0, 1),
            _cell(m, "convergence_time"),
            _cell(m, "collisions_per_50_episodes"),
        ]
    return "| " + " | ".join(cells) + " |"


HEADER = (
    "| run | kept at stage-2 iteration | its validation score | its validation convergence (s) "
    "| last: success (%) | last: convergence (s) | last: collisions / 50 "
    "| kept: success (%) | kept: convergence (s) | kept: collisions / 50 |\n"
    "|---|---:|---:|---:|---|---|---|---|---|---|"
)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run folders with stage2/best/ and test/")
    parser.add_argument(
        "--copy-to",
        type=Path,
        default=None,
        help="a study's --out: copy each kept policy's test (metrics, figures) into OUT/runs/<run>/test_best/",
    )
    args = parser.parse_args(argv)
    for run in args.runs:
        missing = [p for p in ("stage2/result.json", "test/metrics.json") if not (run / p).exists()]
        if missing or not has_checkpoint(run / "stage2" / BEST_DIR):
            what = ", ".join(missing) or f"checkpoint in stage2/{BEST_DIR}/ (stage 2 ran without validation)"
            raise SystemExit(f"{run}: not a finished run with a kept policy: no {what}")
        if args.copy_to is not None and not (args.copy_to / "runs" / run.name).is_dir():
            raise SystemExit(f"--copy-to {args.copy_to}: no runs/{run.name}/ there (the study's copy of {run})")
    print(HEADER)
    for run in args.runs:
        print(row(run), flush=True)
    if args.copy_to is not None:
        for run in args.runs:
            print(f"copied to {copy_best_test(run, args.copy_to)}")


if __name__ == "__main__":
    main()
