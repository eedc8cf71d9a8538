"""Train a finished run's stage 2 again from its stage-1 checkpoint, and check it comes out the same.

    python benchmarks/repeat_stage2.py SOURCE_RUN NEW_RUN [--validation-criterion safe_success]

Copies the source run's `config.yaml`, `meta.json`, `stage1/` and stage-1 training log into
`NEW_RUN` (which must not exist), resumes it there (stage 2 and the test, with the source's config;
stage 2 starts from stage 1's last checkpoint and its random state, as the source's did), and then
compares: every stage-2 training-log series and the test's numbers, value for value. Writes
`NEW_RUN/repeat.json` (the source, this checkout's commit, the machine, what matched) and prints the
comparison. A repeat on the same kind of machine and precision should match to the bit; one that
does not says where it parted. The new run keeps what stage 2 now keeps besides (`stage2/best/`,
see `benchmarks/best_policy.py`), so repeating an older run adds its validated policy without changing it.
`--validation-criterion` keeps that policy by another `budget.validation_criterion` than the source's
(the only setting a repeat may change: validation leaves training alone, so the rest still repeats).
"""

from __future__ import annotations

import argparse
import json
import shutil
from collections.abc import Sequence
from pathlib import Path

from inducenav.evaluation.compare import compare_runs
from inducenav.training.config import VALIDATION_CRITERIA


def copy_stage1(source: Path, new: Path) -> None:
    """What the new run needs to begin at stage 2: the config, the metadata, stage 1 and its log."""
    new.mkdir(parents=True)
    for name in ("config.yaml", "meta.json"):
        shutil.copy(source / name, new / name)
    shutil.copytree(source / "stage1", new / "stage1")
    for log in source.glob("logs/csv/*/scalars/stage1"):
        shutil.copytree(log, new / log.relative_to(source))


def compare(source: Path, new: Path) -> dict[str, object]:
    """Which of `source`'s stage-2 series and test numbers `new` does not repeat (first differing line),
    and which series `new` logs besides (`inducenav.evaluation.compare`, on stage 2 alone: the repeat's
    stage 1 is the source's own, copied)."""
    result = compare_runs(source, new, stages=("stage2",))
    differing = {name.removeprefix("stage2/"): line for name, line in result["series_differing"].items()}
    return {
        "stage2_series": result["series"],
        "stage2_series_differing": differing,  # series -> first differing line (1-based)
        "stage2_series_added": [name.removeprefix("stage2/") for name in result["series_added"]],
        "test_keys_differing": result["test_keys_differing"],
        "identical": not differing and not result["test_keys_differing"],
    }


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="a finished run folder with stage1/ checkpoints and test/")
    parser.add_argument("new", type=Path, help="the new run folder (must not exist)")
    parser.add_argument(
        "--validation-criterion",
        choices=VALIDATION_CRITERIA,
        help="what the kept policy must do best (budget.validation_criterion); default: the source's",
    )
    args = parser.parse_args(argv)
    from inducenav.experiment import has_checkpoint, run_experiment, run_metadata

    needed = ["config.yaml", "meta.json", "test/metrics.json"]
    missing = [p for p in needed if not (args.source / p).exists()]
    if not has_checkpoint(args.source / "stage1" / "checkpoints"):
        missing.append("stage1/checkpoints")
    if missing:
        raise SystemExit(f"{args.source}: not a finished run with its stage-1 checkpoint: no {', '.join(missing)}")
    if args.new.exists():
        raise SystemExit(f"{args.new}: already exists; name a new folder")
    copy_stage1(args.source, args.new)
    from omegaconf import OmegaConf

    if args.validation_criterion is not None:
        config = OmegaConf.load(args.new / "config.yaml")
        config.budget.validation_criterion = args.validation_criterion
        OmegaConf.save(config, args.new / "config.yaml")

    started = run_metadata()  # the checkout as the repeat begins (it may change while it trains)
    run_experiment(OmegaConf.create({"resume": str(args.new), "progress": False}), args.new)
    result = {"source": str(args.source), "repeat": started, "validation_criterion": args.validation_criterion}
    result |= compare(args.source, args.new)
    (args.new / "repeat.json").write_text(json.dumps(result, indent=2))
    verdict = "identical" if result["identical"] else "DIFFERENT"
    print(f"{args.new}: stage 2 and test {verdict} to {args.source}")
    if not result["identical"]:
        print(json.dumps({k: result[k] for k in ("stage2_series_differing", "test_keys_differing")}, indent=2))


if __name__ == "__main__":
    main()
