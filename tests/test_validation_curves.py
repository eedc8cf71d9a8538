"""benchmarks/validation_curves.py on a run folder's validation log worked out by hand."""

from __future__ import annotations

import json

import numpy as np
import pytest


@pytest.fixture(scope="module")
def validation_curves(load_benchmark):
    return load_benchmark("validation_curves")


def test_part_means_split_stage_2_into_equal_spans(validation_curves):
    steps = np.array([10, 20, 30, 40, 70, 80])  # spans (0, 40] and (40, 80]
    values = np.array([9.0, 7.0, 5.0, 3.0, 2.0, 1.0])
    assert validation_curves.part_means(steps, values, 2) == [6.0, 1.5]
    gap = validation_curves.part_means(np.array([10, 80]), np.array([4.0, 2.0]), 4)  # nothing in (20, 60]
    assert gap[0] == 4.0 and np.isnan(gap[1]) and np.isnan(gap[2]) and gap[3] == 2.0


def write_run(path, stage1_frames, rows, safe=True):
    """A run folder whose stage 1 counted `stage1_frames` env-steps, with a stage-2 validation log of
    (env-step, time, safe success); without safe success where `safe` is false, as runs before its logging."""
    log = path / "logs" / "csv" / "exp" / "scalars" / "stage2" / "validation"
    log.mkdir(parents=True)
    (path / "config.yaml").write_text("budget:\n  stage1_frames: 1\n")  # what was asked, not what ran
    (path / "stage1").mkdir()
    (path / "stage1" / "result.json").write_text(json.dumps({"counters": {"frames": stage1_frames}}))
    (log / "convergence_time.csv").write_text("".join(f"{s},{t}\n" for s, t, _ in rows))
    if safe:
        (log / "safe_success_rate.csv").write_text("".join(f"{s},{p}\n" for s, _, p in rows))


def test_reads_stage_2_from_where_stage_1_ended(validation_curves, tmp_path, capsys):
    # stage 1 ends at 1,000 env-steps; validation at 100, 200, 300, 400 env-steps into stage 2
    write_run(tmp_path / "a", 1000, [(1400, 8.0, 1.0), (1100, 30.0, 0.0), (1300, 9.0, 0.9), (1200, 12.0, 0.5)])
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "config.yaml").write_text("budget:\n  stage1_frames: 5\n")  # no validation log
    write_run(tmp_path / "c", 0, [(50, 9.0, None), (100, 7.0, None)], safe=False)
    validation_curves.main([str(tmp_path / "a"), str(tmp_path / "b"), str(tmp_path / "c"), "--parts", "2"])
    out = capsys.readouterr().out.splitlines()
    row = f"| {tmp_path / 'a'} | 400 | 4 | 21.00 | 8.50 | 8.00 | 8.00 at 400 | 0.95 |"
    assert out[out.index(row) + 1] == f"| {tmp_path / 'b'} | no validation log | | | | | | |"
    assert out[out.index(row) + 2] == f"| {tmp_path / 'c'} | 100 | 2 | 9.00 | 7.00 | 7.00 | 7.00 at 100 | n/a |"
    with pytest.raises(SystemExit, match="not a run folder"):
        validation_curves.main([str(tmp_path / "nowhere")])
    with pytest.raises(SystemExit, match="--parts 0"):
        validation_curves.main([str(tmp_path / "a"), "--parts", "0"])


def test_draws_the_curves(validation_curves, tmp_path):
    write_run(tmp_path / "a", 0, [(10, 20.0, 0.5), (20, 10.0, 1.0)])
    validation_curves.main([str(tmp_path / "a"), "--figure", str(tmp_path / "curves.png")])
    assert (tmp_path / "curves.png").stat().st_size > 0


def test_by_experiment_colours_each_experiment_once(validation_curves, tmp_path, monkeypatch):
    for folder, name in (("a", "s1_ideal"), ("b", "s1_ideal"), ("c", "s1_inducement")):
        write_run(tmp_path / folder, 0, [(10, 20.0, 0.5), (20, 10.0, 1.0)])
        (tmp_path / folder / "config.yaml").write_text(f"name: {name}\nbudget:\n  stage1_frames: 1\n")
    drawn = {}
    real = validation_curves.figure

    def spy(rows, path, groups=None):
        drawn["groups"] = groups
        real(rows, path, groups)

    monkeypatch.setattr(validation_curves, "figure", spy)
    runs = [str(tmp_path / f) for f in "abc"]
    validation_curves.main([*runs, "--figure", str(tmp_path / "curves.png"), "--by-experiment"])
    assert drawn["groups"] == ["s1_ideal", "s1_ideal", "s1_inducement"]
    assert (tmp_path / "curves.png").stat().st_size > 0
    with pytest.raises(SystemExit, match="--by-experiment"):
        validation_curves.main([runs[0], "--by-experiment"])


def test_by_experiment_legend_has_one_entry_per_experiment(validation_curves, tmp_path, monkeypatch):
    rows = [(name, validation_curves.Curve(np.array([1, 2]), np.array([9.0, 8.0]), None)) for name in "abc"]
    legends = []
    plt = validation_curves.pyplot()
    real_savefig = plt.Figure.savefig

    colours = []

    def keep_labels(fig, *args, **kwargs):
        legends.append([t.get_text() for t in fig.axes[0].get_legend().get_texts()])
        colours.append([line.get_color() for line in fig.axes[0].get_lines()])
        return real_savefig(fig, *args, **kwargs)

    monkeypatch.setattr(plt.Figure, "savefig", keep_labels)
    validation_curves.figure(rows, tmp_path / "one.png", ["x", "x", "y"])
    validation_curves.figure(rows, tmp_path / "each.png")
    assert legends == [["x (2 runs)", "y (1 run)"], ["a", "b", "c"]]
    grouped, each = colours
    assert grouped[0] == grouped[1] != grouped[2]  # a group shares its colour, the next has its own
    assert len(set(each)) == 3
