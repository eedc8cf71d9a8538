"""The repository keeps what the studies commit: run folders under results/ must not be git-ignored
(a `runs/` pattern once matched `results/paper-study/runs/` and every run's metrics.json was lost)."""

import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def ignored(path: str) -> bool:
    out = subprocess.run(["git", "check-ignore", "-q", "--no-index", path], cwd=REPO)
    if out.returncode not in (0, 1):
        pytest.skip("not a git checkout")
    return out.returncode == 0


@pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")
def test_study_results_are_kept_and_scratch_runs_are_not():
    for kept in (
        "results/paper-study/runs/s3_inducement_seed0/test/metrics.json",
        "results/paper-study/runs/s3_inducement_seed0/logs/csv/s3_inducement/scalars/stage1/loss/entropy.csv",
        "results/diagnostics/runs/s3_ideal/config.yaml",
    ):
        assert not ignored(kept), kept
    for scratch in (
        "runs/paper-study/s3_inducement_seed0/test/metrics.json",
        "multirun/2026-01-01_00-00-00/0_s3_inducement_seed0/meta.json",
        "results/paper-study/runs/s3_inducement_seed0/stage1/checkpoints/checkpoint-000000000010",
    ):
        assert ignored(scratch), scratch
