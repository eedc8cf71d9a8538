"""The report across runs: grouping by experiment and seed, t-intervals, missing runs, figures, CLI."""

from __future__ import annotations

import json
import math

import pytest
import yaml

from inducenav.evaluation.intervals import t_interval, t_quantile
from inducenav.report import build_report, find_runs, main
from tests.test_evaluation import assert_png


def make_run(root, name, seed, scenario, inducement, metrics=None):
    """A run folder as the experiment code writes it; `metrics` {key: (mean, low, high)} for test results."""
    run = root / f"{name}_seed{seed}"
    run.mkdir(parents=True)
    config = {
        "name": name,
        "seed": seed,
        "scenario": {"name": scenario},
        "env": {"inducement": {"enabled": inducement}},
    }
    (run / "config.yaml").write_text(yaml.safe_dump(config))
    if metrics is not None:
        data = {k: {"mean": m, "ci_low": lo, "ci_high": hi} for k, (m, lo, hi) in metrics.items()}
        data |= {
            "episodes": 1000,
            "counts": {"episodes": 1000, "voice_reminders_target_histogram": [100, 300, 400, 200]},
        }
        (run / "test").mkdir()
        (run / "test" / "metrics.json").write_text(json.dumps(data))
    return run


def fake_metrics(success, conv, collisions, reminders):
    return {
        "success_rate": (success, success - 0.02, success + 0.02),
        "convergence_time": (conv, conv - 0.5, conv + 0.5),
        "collisions_per_50_episodes": (collisions, collisions - 1, collisions + 1),
        "voice_reminders_target": (reminders, reminders - 0.1, reminders + 0.1),
        "voice_reminders_per_episode": (2 * reminders, 2 * reminders - 0.2, 2 * reminders + 0.2),
        "arrival_time_0": (conv - 1, conv - 1.5, conv - 0.5),
        "arrival_rate_0": (success + 0.01, success, success + 0.02),
        "crash_rate_0": (1 - success - 0.01, 1 - success - 0.02, 1 - success),
        "inducer_success_rate": (0.5, 0.4, 0.6),
        "inducee_success_rate": (0.25, 0.2, 0.3),
    }


@pytest.fixture
def runs(tmp_path):
    root = tmp_path / "runs"
    make_run(root, "s3_inducement", 0, "s3", True, fake_metrics(0.60, 20.0, 10.0, 2.0))
    make_run(root, "s3_inducement", 1, "s3", True, fake_metrics(0.70, 18.0, 14.0, 2.5))
    missing = make_run(root, "s3_inducement", 2, "s3", True)  # trained, never tested
    make_run(root, "s3_no_inducement", 0, "s3", False, fake_metrics(0.03, 29.5, 11.0, 0.0))
    make_run(root, "s1_ideal", 4, "s1", False, fake_metrics(1.0, 5.0, 0.0, 0.0))
    return root, missing


def test_t_quantiles():
    # Student's t_{0.975}: scipy.stats.t.ppf(0.975, df) to ten decimals.
    assert t_quantile(1) == pytest.approx(12.7062047362, abs=1e-10)
    assert t_quantile(2) == pytest.approx(4.3026527297, abs=1e-10)  # four decimals gave 4.3027
    assert t_quantile(30) == pytest.approx(2.0422724563, abs=1e-10)
    assert t_quantile(31) == pytest.approx(2.0395134464, abs=2e-6)
    assert t_quantile(60) == pytest.approx(2.0002978220, abs=2e-6)
    assert t_quantile(120) == pytest.approx(1.9799304051, abs=2e-6)
    assert t_quantile(10**6) == pytest.approx(1.9599663568, abs=2e-6)
    with pytest.raises(ValueError):
        t_quantile(0)
    ci = t_interval([1.0, 2.0, 3.0])
    assert ci["mean"] == 2.0 and ci["ci_high"] - 2.0 == pytest.approx(4.3026527297 * 1.0 / math.sqrt(3), abs=1e-9)


def test_the_report_of_fake_runs_has_the_right_means_and_intervals(runs, tmp_path):
    root, missing = runs
    out = tmp_path / "report"
    result = build_report([root], out)
    rows = {r["experiment"]: r for r in result["experiments"]}
    assert list(rows) == ["s1_ideal", "s3_no_inducement", "s3_inducement"]  # situation, then variant order

    ind = rows["s3_inducement"]
    assert ind["situation"] == "s3" and ind["variant"] == "inducement"
    assert ind["seeds"] == [0, 1, 2] and ind["seeds_tested"] == [0, 1] and ind["missing"] == [str(missing)]
    # By hand: two seeds, df 1, t = 12.7062047362; half width = t * sd / sqrt(2), sd = |a - b| / sqrt(2).
    for key, a, b in (("success_rate", 0.6, 0.7), ("convergence_time", 20.0, 18.0), ("voice_reminders_target", 2, 2.5)):
        half = 12.7062047362 * (abs(a - b) / math.sqrt(2)) / math.sqrt(2)
        m = ind["metrics"][key]
        assert m["method"] == "t" and m["n"] == 2
        assert m["mean"] == pytest.approx((a + b) / 2)
        assert m["ci_low"] == pytest.approx((a + b) / 2 - half) and m["ci_high"] == pytest.approx((a + b) / 2 + half)
    assert ind["paper"] == {
        "convergence_time": 17.4,
        "success_rate": 66.2,
        "collisions_per_50_episodes": 13.2,
        "voice_reminders_target": None,
    }
    # One seed: that run's bootstrap interval, as is.
    non = rows["s3_no_inducement"]["metrics"]["success_rate"]
    assert non["method"] == "bootstrap" and (non["mean"], non["ci_low"], non["ci_high"]) == (
        0.03,
        0.03 - 0.02,
        0.03 + 0.02,
    )
    assert rows["s1_ideal"]["variant"] == "ideal" and rows["s1_ideal"]["paper"]["convergence_time"] == 5.3

    md = (out / "report.md").read_text()
    # success in %: 65.0 +- 63.5; convergence 19.00 +- 12.71
    assert "65.0 [1.5, 128.5]" in md and "19.00 [6.29, 31.71]" in md
    assert "| 66.2 |" in md and "| 17.4 |" in md and "| 2.45 |" in md and "not given" in md
    assert "2/3 (missing test results)" in md
    # Further metrics, one seed: voice reminders (all), target's arrival time, reached (%), crashed (%), ...
    assert "| s3_no_inducement | 0.00 [-0.20, 0.20] | 28.50 [28.00, 29.00] | 4.0 [3.0, 5.0] | 96.0 [95.0, 97.0] |" in md
    assert str(missing) in md and "## Runs missing test results" in md
    assert result["missing"] == [
        {"path": str(missing), "experiment": "s3_inducement", "seed": 2, "problem": "missing test results"}
    ]
    assert json.loads((out / "report.json").read_text())["missing"][0]["path"] == str(missing)
    for name in ("convergence_time.png", "success_rate.png", "collisions_per_50_episodes.png", "fig9_voice_usage.png"):
        assert f"]({name})" in md
        assert_png(out / name)


def test_a_further_metric_missing_in_some_seeds_says_over_how_many(tmp_path):
    """A seed with no inducement event has no inducer success: the cell is the others' and says so."""
    root = tmp_path / "runs"
    quiet = fake_metrics(0.95, 8.0, 1.0, 0.0)
    quiet["inducer_success_rate"] = (None, None, None)
    make_run(root, "s1_inducement", 0, "s1", True, quiet)
    make_run(root, "s1_inducement", 1, "s1", True, fake_metrics(0.97, 7.5, 1.0, 0.2))
    make_run(root, "s1_inducement", 2, "s1", True, fake_metrics(0.99, 7.0, 1.0, 0.4))
    result = build_report([root], tmp_path / "report")
    inducer = result["experiments"][0]["metrics"]["inducer_success_rate"]
    assert inducer["n"] == 2 and inducer["seeds"] == [1, 2]
    md = (tmp_path / "report" / "report.md").read_text()
    # Both seeds' 50%: a zero-width t-interval; inducee success has every seed and no note.
    assert "| 50.0 [50.0, 50.0] (2 of 3 seeds) | 25.0 [25.0, 25.0] |" in md


def test_a_run_tested_on_its_kept_policy_says_so(tmp_path):
    last = make_run(tmp_path, "s1_ideal", 0, "s1", False, fake_metrics(0.8, 12.0, 20.0, 0.0))
    kept = make_run(tmp_path, "s1_ideal", 1, "s1", False, fake_metrics(0.97, 9.6, 2.6, 0.0))
    for run, policy in ((last, "last"), (kept, "best")):
        data = json.loads((run / "test" / "metrics.json").read_text())
        data["tested_policy"] = {"policy": policy, "checkpoint": "stage2/best/checkpoint-000000000104"}
        (run / "test" / "metrics.json").write_text(json.dumps(data))
    safe = make_run(tmp_path, "s1_ideal", 2, "s1", False, fake_metrics(0.99, 9.0, 0.0, 0.0))
    data = json.loads((safe / "test" / "metrics.json").read_text())
    data["tested_policy"] = {"policy": "best", "checkpoint": "stage2/best/checkpoint-000000000120"}
    (safe / "test" / "metrics.json").write_text(json.dumps(data))
    config = yaml.safe_load((safe / "config.yaml").read_text())
    (safe / "config.yaml").write_text(yaml.safe_dump(config | {"budget": {"validation_criterion": "safe_success"}}))
    build_report([tmp_path], tmp_path / "report")
    rows = [line for line in (tmp_path / "report" / "report.md").read_text().splitlines() if "| tested (" in line]
    assert "tested (1000 episodes) |" in rows[0]
    assert "tested (1000 episodes; stage 2's kept policy, by success) |" in rows[1]  # the default criterion
    assert "tested (1000 episodes; stage 2's kept policy, by safe success) |" in rows[2]


def test_an_experiment_with_no_tested_run_is_listed_not_dropped(tmp_path):
    make_run(tmp_path, "s2_2_inducement", 0, "s2_2", True)
    result = build_report([tmp_path], tmp_path / "report")
    (row,) = result["experiments"]
    assert row["seeds_tested"] == [] and all(v is None for v in row["metrics"].values())
    md = (tmp_path / "report" / "report.md").read_text()
    assert "missing test results" in md and "0/1" in md


def test_a_scenario_file_run_is_filed_under_the_scenario_it_tested(tmp_path):
    # `scenario.path=one_agent.yaml` keeps the composed scenario's name (s3) in config.yaml;
    # the test metrics name the file's own scenario.
    run = make_run(tmp_path, "one_agent_check", 0, "s3", False, fake_metrics(1.0, 6.0, 0.0, 0.0))
    metrics = json.loads((run / "test" / "metrics.json").read_text())
    (run / "test" / "metrics.json").write_text(json.dumps(metrics | {"scenario": "one_agent"}))
    (row,) = build_report([tmp_path], tmp_path / "report")["experiments"]
    assert row["situation"] == "one_agent"


def _retag(run, **fields):
    """Add `fields` to a fake run's test metrics (as a test of a scenario file with `situation` writes)."""
    path = run / "test" / "metrics.json"
    path.write_text(json.dumps(json.loads(path.read_text()) | fields))


def test_a_variant_layout_is_checked_against_the_findings_of_the_situation_it_stands_for(tmp_path):
    root = tmp_path / "runs"
    _retag(make_run(root, "s2_2_inducement", 0, "corridor_2m5", True, fake_metrics(0.9, 8.0, 3.0, 1.0)),
           scenario="corridor_2m5", situation="s2_2")  # fmt: skip
    _retag(make_run(root, "s2_2_no_inducement", 0, "corridor_2m5", False, fake_metrics(0.9, 14.0, 1.0, 0.0)),
           scenario="corridor_2m5", situation="s2_2")  # fmt: skip
    result = build_report([root], tmp_path / "report")
    assert {(r["situation"], r["scenario"]) for r in result["experiments"]} == {("s2_2", "corridor_2m5")}
    assert all(r["paper"]["convergence_time"] in (5.5, 12.4) for r in result["experiments"])  # S2-2's numbers
    (s22,) = [f for f in result["findings"] if f["finding"].startswith("S2-2")]
    assert s22["verdict"] == "holds" and "8.00 s" in s22["ours"]
    md = (tmp_path / "report" / "report.md").read_text()
    assert "| S2-2 (large detours) on corridor_2m5 | inducement |" in md
    assert "S2-2 inducement is checked on the layout `corridor_2m5`" in md


def test_runs_tested_before_scenarios_had_a_situation_take_the_packaged_files(tmp_path):
    # s2_2_wide's file says `situation: s2_2`; its runs' metrics from before that have no situation
    make_run(tmp_path, "s2_2_inducement", 0, "s2_2_wide", True, fake_metrics(0.3, 24.0, 7.0, 0.8))
    (row,) = build_report([tmp_path], tmp_path / "report")["experiments"]
    assert (row["situation"], row["scenario"]) == ("s2_2", "s2_2_wide")


def test_one_experiment_on_two_layouts_is_two_experiments_and_the_own_layout_is_checked(tmp_path):
    make_run(tmp_path / "a", "s2_2_inducement", 0, "s2_2", True, fake_metrics(0.5, 20.0, 9.0, 0.9))
    make_run(tmp_path / "b", "s2_2_inducement", 0, "s2_2_wide", True, fake_metrics(0.3, 24.0, 7.0, 0.8))
    make_run(tmp_path / "a", "s2_2_no_inducement", 0, "s2_2", False, fake_metrics(0.9, 15.0, 1.0, 0.0))
    result = build_report([tmp_path], tmp_path / "report")
    assert [(r["experiment"], r["scenario"]) for r in result["experiments"]] == [
        ("s2_2_no_inducement", "s2_2"), ("s2_2_inducement", "s2_2"), ("s2_2_inducement", "s2_2_wide")
    ]  # fmt: skip
    assert result["duplicates"] == []  # seed 0 of each layout is its own run, not a duplicate
    (s22,) = [f for f in result["findings"] if f["finding"].startswith("S2-2")]
    assert "20.00 s" in s22["ours"] and "24.00" not in s22["ours"]
    md = (tmp_path / "report" / "report.md").read_text()
    assert "`s2_2_inducement` on `s2_2_wide` is left out of the checks" in md


def test_runs_are_found_at_or_below_the_given_paths_and_hidden_folders_are_skipped(runs):
    root, _ = runs
    (root / "s1_ideal_seed4" / ".hydra").mkdir()
    (root / "s1_ideal_seed4" / ".hydra" / "config.yaml").write_text("name: hydra\n")
    found = find_runs([root, root / "s1_ideal_seed4"])
    assert len(found) == 5 and all(p.parent == root for p in found)


def test_a_folder_of_runs_named_test_is_searched_and_a_config_copy_inside_a_run_is_not_a_run(tmp_path):
    nested = make_run(tmp_path / "test", "s1_ideal", 0, "s1", False, fake_metrics(1.0, 5.0, 0.0, 0.0))
    (nested / "test" / "config.yaml").write_text((nested / "config.yaml").read_text())
    assert find_runs([tmp_path]) == [nested]
    assert find_runs([tmp_path / "test"]) == [nested]


def test_the_cli(runs, tmp_path, capsys):
    root, missing = runs
    assert main([str(root), f"out={tmp_path / 'r'}"]) == 0
    printed = capsys.readouterr().out
    assert "3 experiments" in printed and str(missing) in printed
    assert (tmp_path / "r" / "report.md").is_file()
    assert main([str(root), "outt=x"]) == 2
    assert "unknown option 'outt'" in capsys.readouterr().err
    assert main([str(tmp_path / "nowhere")]) == 2
    assert "does not exist" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main([str(tmp_path / "empty"), f"out={tmp_path / 'r2'}"]) == 2
    assert "no run folders (a folder holding config.yaml) at or below" in capsys.readouterr().err
    assert not (tmp_path / "r2").exists()
    assert main([]) == 2


def test_policy_best_reads_the_kept_policys_test_and_names_runs_without_one(tmp_path, capsys):
    """`policy=best`: `test_best/` where best_policy.py wrote it, `test/` where the run tested the kept policy
    itself, and a run with neither is listed as missing, not silently read from the last policy's test."""
    tested_later = make_run(tmp_path, "s1_ideal", 0, "s1", False, fake_metrics(0.80, 12.0, 20.0, 0.0))
    (tested_later / "test_best").mkdir()
    kept = {k: {"mean": m, "ci_low": lo, "ci_high": hi} for k, (m, lo, hi) in fake_metrics(1.0, 8.0, 0.0, 0.0).items()}
    (tested_later / "test_best" / "metrics.json").write_text(json.dumps(kept | {"episodes": 1000}))
    tested_itself = make_run(tmp_path, "s1_ideal", 1, "s1", False, fake_metrics(0.90, 10.0, 4.0, 0.0))
    metrics = json.loads((tested_itself / "test" / "metrics.json").read_text())
    metrics["tested_policy"] = {"policy": "best", "checkpoint": "stage2/best/checkpoint.pt"}
    (tested_itself / "test" / "metrics.json").write_text(json.dumps(metrics))
    untested = make_run(tmp_path, "s1_ideal", 2, "s1", False, fake_metrics(0.50, 20.0, 30.0, 0.0))

    (last,) = build_report([tmp_path], tmp_path / "last")["experiments"]
    assert last["metrics"]["convergence_time"]["mean"] == pytest.approx(14.0)  # seeds 12, 10, 20
    result = build_report([tmp_path], tmp_path / "best", policy="best")
    (best,) = result["experiments"]
    assert result["policy"] == "best" and best["seeds_tested"] == [0, 1]
    assert best["metrics"]["convergence_time"]["mean"] == pytest.approx(9.0)  # seeds 8 and 10
    assert [m["path"] for m in result["missing"]] == [str(untested)]
    assert "benchmarks/best_policy.py" in result["missing"][0]["problem"]
    assert "Tested policy: stage 2's kept one" in (tmp_path / "best" / "report.md").read_text()
    assert main([str(tmp_path), f"out={tmp_path / 'r'}", "policy=first"]) == 2
    assert "policy='first' is not one of last, best" in capsys.readouterr().err


def write_log(run, stage, scalar, rows):
    path = run / "logs" / "csv" / "exp" / "scalars" / stage / f"{scalar}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{step},{value}\n" for step, value in rows))


def test_learning_curves_join_the_stages_of_the_csv_logs(tmp_path):
    from inducenav.report import _smooth, training_curve

    run = make_run(tmp_path, "s3_inducement", 0, "s3", True, fake_metrics(0.6, 20.0, 10.0, 2.0))
    assert training_curve(run, "episode/success_rate") is None  # no logs: no curve, no figure
    write_log(run, "stage2", "episode/success_rate", [(6144, 0.5), (8192, 1.0)])
    write_log(run, "stage1", "episode/success_rate", [(2048, 0.0), (4096, 0.25)])
    steps, values = training_curve(run, "episode/success_rate")
    assert steps.tolist() == [2048, 4096, 6144, 8192] and values.tolist() == [0.0, 0.25, 0.5, 1.0]
    assert _smooth(values, window=2).tolist() == [0.0, 0.125, 0.375, 0.75]
    result = build_report([tmp_path], tmp_path / "report")
    assert result["figures"]["learning_curves"] == "learning_curves.png"
    assert_png(tmp_path / "report" / "learning_curves.png")
    assert "learning_curves.png" in (tmp_path / "report" / "report.md").read_text()


def test_committed_reports_are_made_again_from_the_runs_their_tables_list(tmp_path, monkeypatch, load_benchmark):
    regenerate = load_benchmark("regenerate_reports")
    monkeypatch.chdir(tmp_path)
    study = tmp_path / "results" / "study"
    make_run(study / "runs", "s1_ideal", 0, "s1", False, fake_metrics(0.9, 8.0, 1.0, 0.0))
    make_run(study / "runs", "s1_ideal", 1, "s1", False, fake_metrics(0.8, 9.0, 2.0, 0.0))
    build_report(["results/study/runs"], "results/study/report")
    report = study / "report" / "report.md"
    made = report.read_text()
    assert regenerate.report_command(report, tmp_path) == [
        "results/study/runs/s1_ideal_seed0",
        "results/study/runs/s1_ideal_seed1",
        "out=results/study/report",
        "policy=last",
    ]
    assert "8.50 [" in made  # the two seeds' mean convergence time
    report.write_text(made.replace("8.50 [", "0.00 ["))  # as if an older report code had written it
    gone = tmp_path / "results" / "old"  # a study whose runs were never committed
    make_run(gone / "runs", "s1_ideal", 0, "s1", False, fake_metrics(0.9, 8.0, 1.0, 0.0))
    build_report(["results/old/runs"], "results/old/report")
    (gone / "runs" / "s1_ideal_seed0" / "config.yaml").unlink()
    (gone / "runs" / "s1_ideal_seed0" / "test" / "metrics.json").unlink()
    (gone / "runs" / "s1_ideal_seed0" / "test").rmdir()
    (gone / "runs" / "s1_ideal_seed0").rmdir()
    assert regenerate.report_command(gone / "report" / "report.md", tmp_path) is None
    nested = study / "report-two-seeds" / "ideal" / "report.md"  # a report in a subfolder of a subfolder
    build_report(["results/study/runs"], nested.parent)
    nested.write_text(made.replace("8.50 [", "0.00 ["))
    monkeypatch.setattr("sys.argv", ["regenerate_reports.py"])
    assert regenerate.main() == 0
    assert report.read_text() == made
    assert "8.50 [" in nested.read_text()
