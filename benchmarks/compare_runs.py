"""Whether a run made again holds its source's numbers, to the bit.

    python benchmarks/compare_runs.py SOURCE_RUN NEW_RUN [--stages stage1,stage2] [--out FILE.json]

Compares every training-log series (CSV, timings left out), each stage's `result.json` (counters and
metrics) and the test's numbers (`test/metrics.json`) of two run folders: a run made again on the same
kind of machine and precision, after a change to the code, should match its source exactly. Prints
`identical`, or where the new run parted (each series' first differing line, the stage entries and
test keys that differ); series and metrics the source never had (later additions, such as validation)
are listed as added, not as differences. Exits 1 when they differ.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from inducenav.evaluation.compare import STAGES, compare_runs


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="a finished run folder (with test/metrics.json)")
    parser.add_argument("new", type=Path, help="the run made again")
    parser.add_argument("--stages", default=",".join(STAGES), help="stages whose logs and results are compared")
    parser.add_argument("--out", type=Path, help="also write the comparison there (JSON)")
    args = parser.parse_args(argv)
    for run in (args.source, args.new):
        if not (run / "test" / "metrics.json").is_file():
            parser.error(f"{run}: no test/metrics.json (not a finished run folder)")
    result = {"source": str(args.source), "new": str(args.new)}
    result |= compare_runs(args.source, args.new, stages=[s for s in args.stages.split(",") if s])
    if args.out is not None:
        args.out.write_text(json.dumps(result, indent=2) + "\n")
    verdict = "identical" if result["identical"] else "DIFFERENT"
    print(f"{args.new}: {result['series']} log series, stage results and test {verdict} to {args.source}")
    if result["series_added"]:
        print(f"added (not in the source): {', '.join(result['series_added'])}")
    if not result["identical"]:
        keys = ("series_differing", "stage_results_differing", "test_keys_differing")
        print(json.dumps({k: result[k] for k in keys}, indent=2))
    return 0 if result["identical"] else 1


if __name__ == "__main__":
    sys.exit(main())
