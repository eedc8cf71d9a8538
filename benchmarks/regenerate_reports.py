"""Make every committed report again with the current report code, from the runs its own table lists.

    python benchmarks/regenerate_reports.py [--results results] [--dry-run]

Why: a report (`python -m inducenav.report ...`) is a file written once, and the report code goes on
changing (a column, a label, a criterion). Each report's "Runs" table names every run it read, and its
header says which policy it tested, so the command that makes it again is in the report itself. This
runs that command for each `report.md` under `<results>`, at any depth (`goal-angle/` keeps reports in
subfolders of subfolders), whose runs are all there, in place, and prints which reports it skipped
because their runs were never committed. Run it from the repository root (the tables hold paths
relative to it); `git diff` then shows what the current code changes.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

from inducenav.report import KEPT_POLICY_HEADER

#: A row of the report's "Runs" table: | experiment | seed | `run path` | status | ...
RUN_ROW = re.compile(r"^\| [^|]+ \| [^|]+ \| `([^`]+)` \|", flags=re.M)


def report_command(report_md: Path, root: Path) -> list[str] | None:
    """The `inducenav.report` arguments that make `report_md` again, or None if a run it lists is gone."""
    text = report_md.read_text()
    runs = list(dict.fromkeys(RUN_ROW.findall(text)))
    if not runs or not all((root / run).exists() for run in runs):
        return None
    policy = "best" if KEPT_POLICY_HEADER in text else "last"
    return [*runs, f"out={report_md.parent.resolve().relative_to(root.resolve())}", f"policy={policy}"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--results", default="results", help="folder searched for report.md files, at any depth")
    parser.add_argument("--dry-run", action="store_true", help="print the commands, run none")
    args = parser.parse_args()
    root = Path.cwd()
    reports = sorted(Path(args.results).rglob("report.md"))
    if not reports:
        print(f"no report.md under {args.results}/", file=sys.stderr)
        return 2
    skipped, failed = [], 0
    for report_md in reports:
        command = report_command(report_md, root)
        if command is None:
            skipped.append(str(report_md.parent))
            continue
        if args.dry_run:
            print("python -m inducenav.report " + " ".join(command))
            continue
        done = subprocess.run([sys.executable, "-m", "inducenav.report", *command], capture_output=True, text=True)
        failed += done.returncode != 0
        said = (done.stdout or done.stderr).strip().splitlines()
        print(f"{report_md.parent}: {said[0] if said else f'exit {done.returncode}'}", flush=True)
    if skipped:
        print(f"skipped (a listed run is not there): {', '.join(skipped)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
