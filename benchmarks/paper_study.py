"""The paper's study in one command: every experiment and seed, then the report.

    python benchmarks/paper_study.py [--budget cpu] [--out results/paper-study] [--work runs/paper-study]
                                     [--only s3_inducement,s3_no_inducement] [--seeds 0,1,2] [--dry-run]

Runs `python -m inducenav +experiment=<name> seed=<seed> budget=<budget>` for the plan below (three
seeds for S3 and S2-2, one for the rest, as the study issue asks), one after another, each in its
own run folder under `--work` (checkpoints live there). A run folder with test results is skipped,
one without them is resumed, so a killed study continues where it stopped when rerun.

Into `--out` it copies what is worth committing (no checkpoints): each run's `config.yaml`,
`meta.json`, stage results, training log (CSV), `test/metrics.json` and the test figures;
`study.json` (each invocation's command, commit and machine, and each run's commit, CPU, precision
and wall time); then `python -m inducenav.report` writes `report/` there (tables, figures, curves).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

from inducenav.hardware import cpu_model

REPO = Path(__file__).resolve().parents[1]

#: (experiment, number of seeds): the study issue's plan.
PLAN = (
    ("s3_no_inducement", 3),
    ("s3_inducement", 3),
    ("s2_2_no_inducement", 3),
    ("s2_2_inducement", 3),
    ("s2_1_no_inducement", 1),
    ("s2_1_inducement", 1),
    ("s1_no_inducement", 1),
    ("s1_inducement", 1),
    ("s1_ideal", 1),
)

#: What is copied from a run folder into the results (relative paths; missing ones are skipped).
KEPT = (
    "config.yaml", "meta.json", "stage1/result.json", "stage2/result.json",
    "test/metrics.json", "test/figures", "logs/csv",
)  # fmt: skip


def planned_runs(only: set[str] | None, seeds: list[int] | None) -> list[tuple[str, int]]:
    known = {name for name, _ in PLAN}
    unknown = sorted((only or set()) - known)
    if unknown:
        raise SystemExit(f"--only: unknown experiment(s) {unknown}; allowed: {sorted(known)}")
    runs = []
    # Seed-major order: a study stopped early still has one seed of every experiment. Given
    # seeds replace the plan's (they may go past its three), for every selected experiment.
    for seed in seeds if seeds is not None else range(max(n for _, n in PLAN)):
        for name, n in PLAN:
            if (only is None or name in only) and (seeds is not None or seed < n):
                runs.append((name, seed))
    return runs


def git(*args: str) -> str:
    out = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True)
    return out.stdout.strip()


def machine() -> dict[str, object]:
    """What this invocation runs on (each invocation records its own: a study may span machines)."""
    return {
        "platform": platform.platform(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
    }


def run_one(name: str, seed: int, budget: str, work: Path, extra: list[str]) -> dict[str, object]:
    run_dir = work / f"{name}_seed{seed}"
    if (run_dir / "test" / "metrics.json").exists():
        return {"experiment": name, "seed": seed, "run_dir": str(run_dir), "skipped": "already finished"}
    if (run_dir / "config.yaml").exists():
        command = [sys.executable, "-m", "inducenav", f"resume={run_dir}", "progress=false"]
    else:
        command = [
            sys.executable, "-m", "inducenav", f"+experiment={name}", f"seed={seed}", f"budget={budget}",
            "logger=csv", "progress=false", f"hydra.run.dir={run_dir}", *extra,
        ]  # fmt: skip
    print(f"[study] {name} seed {seed}: {' '.join(command[1:])}", flush=True)
    start = time.perf_counter()
    result = subprocess.run(command, cwd=REPO)
    wall = time.perf_counter() - start
    print(f"[study] {name} seed {seed}: exit {result.returncode} after {wall / 60:.1f} min", flush=True)
    return {"experiment": name, "seed": seed, "run_dir": str(run_dir), "returncode": result.returncode, "wall_s": wall}


def copy_results(run_dir: Path, out: Path) -> None:
    target = out / "runs" / run_dir.name
    for rel in KEPT:
        src = run_dir / rel
        if src.is_dir():
            shutil.copytree(src, target / rel, dirs_exist_ok=True)
        elif src.exists():
            (target / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target / rel)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--budget", default="cpu")
    parser.add_argument("--out", type=Path, default=REPO / "results" / "paper-study")
    parser.add_argument("--work", type=Path, default=REPO / "runs" / "paper-study")
    parser.add_argument("--only", default=None, help="comma-separated experiment names")
    parser.add_argument(
        "--seeds", default=None, help="comma-separated seeds for every selected experiment (default: the plan's)"
    )
    parser.add_argument("--dry-run", action="store_true", help="print the plan and stop")
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides for every new run")
    args = parser.parse_args()
    only = set(args.only.split(",")) if args.only else None
    seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else None
    runs = planned_runs(only, seeds)
    if args.dry_run:
        for name, seed in runs:
            print(f"{name} seed {seed}")
        return

    work, out = args.work.resolve(), args.out.resolve()
    work.mkdir(parents=True, exist_ok=True)
    out.mkdir(parents=True, exist_ok=True)
    study_file = out / "study.json"
    study = json.loads(study_file.read_text()) if study_file.exists() else {"runs": {}}
    if "command" in study:  # written by an earlier version of this script
        study["invocations"] = [{k: study.pop(k) for k in ("command", "commit", "dirty") if k in study}]
    study.setdefault("invocations", []).append(
        {
            "command": " ".join(["python", "benchmarks/paper_study.py", *sys.argv[1:]]),
            "commit": git("rev-parse", "HEAD"),
            "dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
            "started": time.strftime("%Y-%m-%d %H:%M:%S"),
            "machine": machine(),
        }
    )
    # A top-level "machine" was written by earlier versions of this script: the machine of the last
    # invocation before each invocation recorded its own. It is left as it was, not overwritten.
    study["budget"] = args.budget
    for name, seed in runs:
        record = run_one(name, seed, args.budget, work, args.overrides)
        key = f"{name}_seed{seed}"
        if "skipped" not in record or key not in study["runs"]:
            meta_file = Path(record["run_dir"]) / "meta.json"
            meta = json.loads(meta_file.read_text()) if meta_file.exists() else {}
            ran_on = {k: meta[k] for k in ("cpu", "precision") if k in meta}  # where, and in what precision
            study["runs"][key] = record | {
                "commit": meta.get("git_commit"),
                **ran_on,
                "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
            }
        copy_results(Path(record["run_dir"]), out)
        study_file.write_text(json.dumps(study, indent=2))
    # Paths relative to the repository where they can be: the report is committed with them.
    runs_dir, report_dir = (os.path.relpath(p, REPO) for p in (out / "runs", out / "report"))
    report = [sys.executable, "-m", "inducenav.report", runs_dir, f"out={report_dir}"]
    print(f"[study] report: {' '.join(report[1:])}", flush=True)
    subprocess.run(report, cwd=REPO, check=True)


if __name__ == "__main__":
    main()
