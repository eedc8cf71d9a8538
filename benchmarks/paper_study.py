"""The paper's study in one command: every experiment and seed, then the report.

    python benchmarks/paper_study.py [--plan benchmarks/plans/paper.yaml] [--budget cpu]
                                     [--out results/paper-study] [--work runs/paper-study]
                                     [--only s3_inducement,s3_no_inducement] [--seeds 0,1,2] [--dry-run]
                                     [override ...]

Runs `python -m inducenav +experiment=<name> seed=<seed> budget=<budget> <overrides>` for every run of
the plan, one after another, each in its own run folder under `--work` (checkpoints live there). A
plan (`benchmarks/plans/*.yaml`) names the experiments, in the order they run, with their number of
seeds and their own overrides, and may name a budget; the default plan is the study issue's (three
seeds for S3 and S2-2, one for the rest), `benchmarks/plans/cloned.yaml` the study as it reproduces
best here. Overrides given on the command line come after the plan's, for every new run. Every new
run's config is composed and checked before the first one starts, so a bad plan or override stops
the study at once, naming the run. A run folder with test results is skipped, one without them is
resumed, so a killed study continues where it stopped when rerun.

Into `--out` it copies what is worth committing (no checkpoints): each run's `config.yaml`,
`meta.json`, stage results, training log (CSV), `test/metrics.json` and the test figures (and the
kept policy's, where `benchmarks/best_policy.py` tested it: `inducenav.report.COMMITTED_RUN_PARTS`);
`study.json` (each invocation's command, commit and machine, and each run's commit, CPU, precision,
overrides and wall time); then `python -m inducenav.report` writes `report/` there (tables, figures,
curves).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from inducenav.hardware import host
from inducenav.report import copy_run_parts

REPO = Path(__file__).resolve().parents[1]

PLANS = REPO / "benchmarks" / "plans"
DEFAULT_PLAN = PLANS / "paper.yaml"
EXPERIMENTS = REPO / "conf" / "experiment"
DEFAULT_BUDGET = "cpu"


@dataclass(frozen=True)
class Planned:
    """One experiment of a plan: how many seeds (0, 1, ...) and its own Hydra overrides."""

    seeds: int
    overrides: tuple[str, ...] = ()


@dataclass(frozen=True)
class Plan:
    experiments: dict[str, Planned]  # in the order they run
    budget: str | None = None


def load_plan(path: Path) -> Plan:
    """A plan file, checked: each error names the file, the key, the value and what is allowed."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise SystemExit(f"--plan {path}: cannot read it: {error}") from None
    if not isinstance(data, dict):
        raise SystemExit(f"--plan {path}: a plan is a mapping with keys 'experiments' and 'budget', got {data!r}")
    unknown = sorted(set(data) - {"experiments", "budget"})
    if unknown:
        raise SystemExit(f"--plan {path}: unknown key(s) {unknown}; allowed: ['budget', 'experiments']")
    budget = data.get("budget")
    if budget is not None and not isinstance(budget, str):
        raise SystemExit(f"--plan {path}: budget={budget!r}: a budget is the name of a conf/budget/ file")
    entries = data.get("experiments")
    if not isinstance(entries, dict) or not entries:
        raise SystemExit(f"--plan {path}: experiments={entries!r}: a mapping of experiment name to its seeds")
    known = sorted(p.stem for p in EXPERIMENTS.glob("*.yaml"))
    experiments = {}
    for name, entry in entries.items():
        key = f"--plan {path}: experiments.{name}"
        if name not in known:
            raise SystemExit(f"{key}: unknown experiment; allowed: {known}")
        if not isinstance(entry, dict) or sorted(set(entry) - {"seeds", "overrides"}):
            raise SystemExit(f"{key}={entry!r}: a mapping with 'seeds' and optionally 'overrides'")
        seeds, overrides = entry.get("seeds"), entry.get("overrides", [])
        if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
            raise SystemExit(f"{key}.seeds={seeds!r}: the number of seeds, an integer >= 1")
        if not isinstance(overrides, list) or not all(isinstance(o, str) and "=" in o for o in overrides):
            raise SystemExit(f"{key}.overrides={overrides!r}: a list of Hydra overrides such as 'imitation=off'")
        experiments[name] = Planned(seeds, tuple(overrides))
    return Plan(experiments, budget)


def planned_runs(plan: Plan, only: set[str] | None, seeds: list[int] | None) -> list[tuple[str, int]]:
    known = set(plan.experiments)
    unknown = sorted((only or set()) - known)
    if unknown:
        raise SystemExit(f"--only: unknown experiment(s) {unknown}; allowed: {sorted(known)}")
    runs = []
    # Seed-major order: a study stopped early still has one seed of every experiment. Given
    # seeds replace the plan's (they may go past its three), for every selected experiment.
    most = max(p.seeds for p in plan.experiments.values())
    for seed in seeds if seeds is not None else range(most):
        for name, planned in plan.experiments.items():
            if (only is None or name in only) and (seeds is not None or seed < planned.seeds):
                runs.append((name, seed))
    return runs


def new_run_overrides(name: str, seed: int, budget: str, extra: list[str]) -> list[str]:
    """What a new run is composed from, after `python -m inducenav` (the run folder's path aside)."""
    return [f"+experiment={name}", f"seed={seed}", f"budget={budget}", "logger=csv", "progress=false", *extra]


def check_new_runs(runs: list[tuple[str, list[str]]]) -> None:
    """Check every `(label, overrides)` before any training starts, with what `python -m inducenav`
    does at its start (`build_trainer`, about a second each): the composed config against the schema
    and `to_objects`' semantic checks, the networks, and where it clones, its demonstrations (the
    demonstrator must build with its options and solve the scenario)."""
    if not runs:
        return
    from hydra import compose, initialize_config_dir

    from inducenav.__main__ import CONF_DIR
    from inducenav.experiment import build_trainer

    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        for label, overrides in runs:
            try:
                build_trainer(compose(config_name="config", overrides=overrides))
            except Exception as error:  # Hydra's, OmegaConf's and our ConfigError, each naming the key
                raise SystemExit(f"{label} ({' '.join(overrides)}): {error}") from None


def git(*args: str) -> str:
    out = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True)
    return out.stdout.strip()


def run_one(name: str, seed: int, budget: str, work: Path, extra: list[str]) -> dict[str, object]:
    run_dir = work / f"{name}_seed{seed}"
    if (run_dir / "test" / "metrics.json").exists():
        return {"experiment": name, "seed": seed, "run_dir": str(run_dir), "skipped": "already finished"}
    resumed = (run_dir / "config.yaml").exists()
    if resumed:
        command = [sys.executable, "-m", "inducenav", f"resume={run_dir}", "progress=false"]
    else:
        command = [
            sys.executable, "-m", "inducenav", *new_run_overrides(name, seed, budget, extra),
            f"hydra.run.dir={run_dir}",
        ]  # fmt: skip
    print(f"[study] {name} seed {seed}: {' '.join(command[1:])}", flush=True)
    start = time.perf_counter()
    result = subprocess.run(command, cwd=REPO)
    wall = time.perf_counter() - start
    print(f"[study] {name} seed {seed}: exit {result.returncode} after {wall / 60:.1f} min", flush=True)
    record = {"experiment": name, "seed": seed, "run_dir": str(run_dir), "returncode": result.returncode}
    record["wall_s"] = wall
    if resumed:
        record["resumed"] = True  # wall_s is this process's only; each stage's result.json has the stage's whole
    return record


def run_overrides(run_dir: Path) -> list[str] | None:
    """The command-line overrides a run folder was made with (Hydra keeps them in `.hydra/`)."""
    path = run_dir / ".hydra" / "overrides.yaml"
    return yaml.safe_load(path.read_text()) if path.exists() else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--plan", type=Path, default=DEFAULT_PLAN, help="a plan file (default: the study issue's)")
    parser.add_argument("--budget", default=None, help=f"default: the plan's, else {DEFAULT_BUDGET}")
    parser.add_argument("--out", type=Path, default=REPO / "results" / "paper-study")
    parser.add_argument("--work", type=Path, default=REPO / "runs" / "paper-study")
    parser.add_argument("--only", default=None, help="comma-separated experiment names")
    parser.add_argument(
        "--seeds", default=None, help="comma-separated seeds for every selected experiment (default: the plan's)"
    )
    parser.add_argument("--dry-run", action="store_true", help="check the plan, print its runs and stop")
    parser.add_argument("overrides", nargs="*", help="extra Hydra overrides for every new run (after the plan's)")
    args = parser.parse_args()
    plan = load_plan(args.plan)
    budget = args.budget or plan.budget or DEFAULT_BUDGET
    only = set(args.only.split(",")) if args.only else None
    seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else None
    runs = planned_runs(plan, only, seeds)
    work, out = args.work.resolve(), args.out.resolve()
    extra = {name: [*planned.overrides, *args.overrides] for name, planned in plan.experiments.items()}
    check_new_runs(
        [
            (f"{name} seed {seed}", new_run_overrides(name, seed, budget, extra[name]))
            for name, seed in runs
            if not (work / f"{name}_seed{seed}" / "config.yaml").exists()  # a resumed run keeps its config
        ]
    )
    if args.dry_run:
        for name, seed in runs:
            print(f"{name} seed {seed}: {' '.join(new_run_overrides(name, seed, budget, extra[name]))}")
        return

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
            "machine": host(),  # each invocation records its own: a study may span machines
        }
    )
    # A top-level "machine" was written by earlier versions of this script: the machine of the last
    # invocation before each invocation recorded its own. It is left as it was, not overwritten.
    study["budget"] = budget
    for name, seed in runs:
        record = run_one(name, seed, budget, work, extra[name])
        key, run_dir = f"{name}_seed{seed}", Path(record["run_dir"])
        if "skipped" not in record or key not in study["runs"]:
            meta_file = run_dir / "meta.json"
            meta = json.loads(meta_file.read_text()) if meta_file.exists() else {}
            # where, on what instructions, and in what precision
            ran_on = {k: meta[k] for k in ("hostname", "cpu", "cpu_flags", "precision") if k in meta}
            study["runs"][key] = record | {
                "overrides": run_overrides(run_dir),
                "commit": meta.get("git_commit"),
                **ran_on,
                "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
            }
        copy_run_parts(run_dir, out / "runs" / run_dir.name)
        study_file.write_text(json.dumps(study, indent=2))
    # Paths relative to the repository where they can be: the report is committed with them.
    runs_dir, report_dir = (os.path.relpath(p, REPO) for p in (out / "runs", out / "report"))
    report = [sys.executable, "-m", "inducenav.report", runs_dir, f"out={report_dir}"]
    print(f"[study] report: {' '.join(report[1:])}", flush=True)
    subprocess.run(report, cwd=REPO, check=True)


if __name__ == "__main__":
    main()
