"""inducenav.evaluation.compare and benchmarks/compare_runs.py on run folders written by hand."""

from __future__ import annotations

import json
import shutil

import pytest

from inducenav.evaluation.compare import compare_runs


def make_run(root, name, *, kl=(0.01, 0.02), success=0.9, counters=None, test_success=0.95, extra_series=False):
    run = root / name
    scalars = run / "logs" / "csv" / "exp" / "scalars"
    for stage, series in (("stage1", "loss/kl_approx"), ("stage2", "loss/kl_approx")):
        path = scalars / stage / f"{series}.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("".join(f"{i},{v}\n" for i, v in enumerate(kl)))
    (scalars / "stage1" / "time").mkdir()
    (scalars / "stage1" / "time" / "update_s.csv").write_text(f"0,{len(name)}\n")  # the clock: never compared
    if extra_series:
        (scalars / "stage2" / "validation").mkdir()
        (scalars / "stage2" / "validation" / "success_rate.csv").write_text("0,1.0\n")
    for stage in ("stage1", "stage2"):
        result = {
            "metrics": {"episode/success_rate": success, "time/update_s": len(name)},
            "counters": counters or {"frames": 8},
        }
        (run / stage).mkdir()
        (run / stage / "result.json").write_text(json.dumps(result))
    (run / "test").mkdir()
    test = {"success_rate": {"mean": test_success}, "wall_time_s": len(name), "files": [name]}
    (run / "test" / "metrics.json").write_text(json.dumps(test))
    return run


def test_a_run_made_again_is_identical_whatever_its_clock_and_additions(tmp_path):
    source = make_run(tmp_path, "source")
    again = make_run(tmp_path, "made_again_later", extra_series=True)
    result = compare_runs(source, again)
    assert result["identical"] and result["series"] == 2  # stage 1 and stage 2's kl; the clock left out
    assert result["series_added"] == ["stage2/validation/success_rate.csv"]


@pytest.mark.parametrize(
    "change,key,expected",
    [
        ({"kl": (0.01, 0.03)}, "series_differing", {"stage1/loss/kl_approx.csv": 2, "stage2/loss/kl_approx.csv": 2}),
        ({"kl": (0.01,)}, "series_differing", {"stage1/loss/kl_approx.csv": 2, "stage2/loss/kl_approx.csv": 2}),
        (
            {"success": 0.8},
            "stage_results_differing",
            {"stage1": ["episode/success_rate"], "stage2": ["episode/success_rate"]},
        ),
        ({"counters": {"frames": 9}}, "stage_results_differing", {"stage1": ["counters"], "stage2": ["counters"]}),
        ({"test_success": 0.94}, "test_keys_differing", ["success_rate"]),
    ],
)
def test_where_a_run_parts_is_named(tmp_path, change, key, expected):
    result = compare_runs(make_run(tmp_path, "source"), make_run(tmp_path, "new", **change))
    assert not result["identical"] and result[key] == expected


def test_the_stages_compared_can_be_chosen(tmp_path):
    source = make_run(tmp_path, "source")
    new = make_run(tmp_path, "new", kl=(0.01, 0.03))
    stage2 = compare_runs(source, new, stages=["stage2"])
    assert stage2["series"] == 1 and stage2["series_differing"] == {"stage2/loss/kl_approx.csv": 2}


def test_the_command_exits_1_on_a_difference_and_writes_its_json(tmp_path, load_benchmark, capsys):
    cli = load_benchmark("compare_runs")
    source = make_run(tmp_path, "source")
    assert cli.main([str(source), str(make_run(tmp_path, "same"))]) == 0
    assert capsys.readouterr().out.startswith(f"{tmp_path / 'same'}: 2 log series, stage results and test identical")
    out = tmp_path / "comparison.json"
    assert cli.main([str(source), str(make_run(tmp_path, "other", test_success=0.5)), "--out", str(out)]) == 1
    assert json.loads(out.read_text())["test_keys_differing"] == ["success_rate"]
    shutil.rmtree(tmp_path / "same" / "test")
    with pytest.raises(SystemExit):
        cli.main([str(source), str(tmp_path / "same")])
