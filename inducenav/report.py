"""The report across runs: `python -m inducenav.report <run dirs or parent dirs...> [out=DIR]`.

Finds runs (directories holding a `config.yaml` with `name`, `seed`, `scenario: {name}` and
`env: {inducement: {enabled}}`), reads each one's `test/metrics.json` (written by
`python -m inducenav.evaluate`), groups them by experiment name and seed, and writes
`report.md`, `report.json` and figures to `out` (default `./report`):

- the paper's results table: per situation and variant, convergence time, success, collisions
  per 50 episodes and voice reminders per episode, as the mean over seeds with a 95% t-interval
  (Student's t over the seeds' means, when there are >= 2 seeds) or, with a single seed, that
  run's 95% bootstrap interval over its episodes; the paper's numbers beside ours;
- Fig. 9 across situations: the target agent's voice reminders per episode, with the usage
  histogram;
- bar charts of convergence time, success and collisions per situation and variant;
- learning curves from the runs' CSV training logs (`logs/csv/`), where they have them;
- the paper's findings, each checked on these runs (`inducenav.evaluation.findings`): holds, holds in
  direction only, does not hold, or cannot be checked for want of an experiment.

A run without test results is listed as such (and counted in its experiment's row), never
dropped. `policy=best` reports each run's test of stage 2's kept policy (the one its validation
episodes chose; `benchmarks/best_policy.py` tests it) in place of the protocol's test of the last.
"""

from __future__ import annotations

import json
import shutil
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from inducenav.evaluation.cli import UsageError, directory, parse_args
from inducenav.evaluation.figures import pyplot
from inducenav.evaluation.findings import check_findings
from inducenav.evaluation.intervals import t_interval
from inducenav.evaluation.paper_results import (
    COMPARED,
    FIG9_ORDER,
    PAPER_RESULTS,
    RELATIVE_CLAIMS,
    RELATIVE_CONVERGENCE,
    SITUATION_LABELS,
    SITUATIONS,
    VARIANT_LABELS,
    VARIANTS,
)
from inducenav.sim.scenario import ScenarioError, available_scenarios, load_scenario

TEST_METRICS = Path("test") / "metrics.json"
#: Where `benchmarks/best_policy.py` writes the test of stage 2's kept policy (the one its validation chose).
KEPT_POLICY_TEST_DIR = "test_best"
#: How a report made with `policy=best` says so, first in its header (`benchmarks/regenerate_reports.py` reads it).
KEPT_POLICY_HEADER = "**Tested policy: stage 2's kept one** (`policy=best`)"
#: What of a run folder is committed with its results (relative paths; missing ones are skipped): what the
#: report reads and the figures, not checkpoints, per-episode CSVs or GIFs.
COMMITTED_RUN_PARTS = (
    "config.yaml", "meta.json", "stage1/result.json", "stage2/result.json",
    "stage1/started_from.json", "stage2/started_from.json",
    "test/metrics.json", "test/figures", "logs/csv",
    f"{KEPT_POLICY_TEST_DIR}/metrics.json", f"{KEPT_POLICY_TEST_DIR}/figures",
)  # fmt: skip


def copy_run_parts(run_dir: Path, target: Path, parts: Sequence[str] = COMMITTED_RUN_PARTS) -> None:
    """Copy `parts` of `run_dir` into `target` (a results folder's copy of the run), skipping missing ones."""
    for rel in parts:
        src = run_dir / rel
        if src.is_dir():
            shutil.copytree(src, target / rel, dirs_exist_ok=True)
        elif src.exists():
            (target / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target / rel)


#: Which test a report reads: the protocol's (`test/`, the last policy unless the run set
#: `protocol.test_policy=best`) or that of stage 2's kept policy.
POLICIES = ("last", "best")

#: Metrics summarised per experiment (the compared ones and a few more).
SUMMARISED = (
    *(m[0] for m in COMPARED),
    "voice_reminders_per_episode",
    "arrival_time_0",
    "arrival_rate_0",
    "crash_rate_0",
    "inducer_success_rate",
    "inducee_success_rate",
)


# ------------------------------------------------------------------------------------------ runs
@dataclass
class Run:
    path: Path
    name: str
    seed: Any
    scenario: str
    variant: str
    inducement: bool | None
    metrics: dict[str, Any] | None = None
    problem: str | None = None  # why there are no metrics
    situation: str = ""  # the paper's situation the layout stands for (its name unless the file says)
    validation_criterion: str = "success"  # what stage 2's kept policy did best (`budget.validation_criterion`)


@dataclass
class Experiment:
    """An experiment's runs: one name on one layout (`scenario`), one run per seed."""

    name: str
    scenario: str
    variant: str
    runs: list[Run] = field(default_factory=list)
    situation: str = ""

    @property
    def label(self) -> str:
        """The situation as the paper names it, with the layout where it is a variant ("S2-2 (...) on s2_2_wide")."""
        label = SITUATION_LABELS.get(self.situation, self.situation)
        return label if self.scenario == self.situation else f"{label} on {self.scenario}"

    @property
    def situation_short(self) -> str:
        """The situation's short name ("S2-2")."""
        return SITUATION_LABELS.get(self.situation, self.situation).split(" ")[0]

    @property
    def short_label(self) -> str:
        """The short name: S2-2, or S2-2 on s2_2_wide for a variant layout."""
        return self.situation_short if self.scenario == self.situation else f"{self.situation_short} on {self.scenario}"

    @property
    def tested(self) -> list[Run]:
        return [r for r in self.runs if r.metrics is not None]


def find_runs(paths: Iterable[str | Path]) -> list[Path]:
    """Run directories at or below `paths` (a run holds `config.yaml`).

    Hidden folders are skipped, and so is a `config.yaml` inside a run (a copy in one of its subfolders is
    not a run of its own); a folder of runs may have any name, `test` included."""
    found: list[Path] = []
    for p in map(Path, paths):
        if not p.exists():
            raise UsageError(f"{str(p)!r} does not exist")
        if (p / "config.yaml").is_file():
            found.append(p)
            continue
        if p.is_dir():
            runs = {
                cfg.parent
                for cfg in p.rglob("config.yaml")
                if not any(part.startswith(".") for part in cfg.relative_to(p).parts[:-1])
            }
            found += sorted(run for run in runs if not any(parent in runs for parent in run.parents))
    out, seen = [], set()
    for p in found:
        key = p.resolve()
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out


def _variant(config: Mapping[str, Any], name: str, inducement: bool | None) -> str:
    if isinstance(config.get("variant"), str):
        return config["variant"]
    if "ideal" in name.lower():
        return "ideal"
    if inducement is None:
        return "unknown"
    return "inducement" if inducement else "non_inducement"


def load_run(path: Path, policy: str = "last") -> Run:
    """A run's identity from its `config.yaml` and its test metrics (or why there are none).

    `policy="best"` reads the test of stage 2's kept policy instead of the protocol's: `test_best/` where
    `benchmarks/best_policy.py` wrote it, else `test/` if the run itself tested that policy."""
    try:
        config = yaml.safe_load((path / "config.yaml").read_text()) or {}
    except yaml.YAMLError as err:
        config = {}
        problem = f"unreadable config.yaml ({err.__class__.__name__})"
    else:
        problem = None
    name = str(config.get("name") or path.name)
    scenario = config.get("scenario")
    scenario = str(scenario.get("name") if isinstance(scenario, Mapping) else scenario or "?")
    inducement = ((config.get("env") or {}).get("inducement") or {}) if isinstance(config.get("env"), Mapping) else {}
    enabled = inducement.get("enabled") if isinstance(inducement, Mapping) else None
    enabled = None if enabled is None else bool(enabled)
    run = Run(path, name, config.get("seed", "?"), scenario, _variant(config, name, enabled), enabled, problem=problem)
    budget = config.get("budget")
    if isinstance(budget, Mapping) and budget.get("validation_criterion"):
        run.validation_criterion = str(budget["validation_criterion"])
    metrics_path = path / TEST_METRICS
    if policy == "best" and not _tested_kept_policy(metrics_path):
        metrics_path = path / KEPT_POLICY_TEST_DIR / "metrics.json"
        if not metrics_path.is_file():
            run.problem = run.problem or (
                f"no test of stage 2's kept policy (no {KEPT_POLICY_TEST_DIR}/metrics.json: "
                "python benchmarks/best_policy.py RUN writes it)"
            )
            return run
    if not metrics_path.is_file():
        run.problem = run.problem or "missing test results"
        return run
    try:
        run.metrics = json.loads(metrics_path.read_text())
        if not isinstance(run.metrics, dict) or not isinstance(run.metrics.get("success_rate"), dict):
            raise KeyError("no success_rate aggregate")
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        rel = metrics_path.relative_to(path)
        run.metrics, run.problem = None, f"unreadable {rel} ({err.__class__.__name__}: {err})"
    else:
        # The situation the test really ran: a `scenario.path=...` run keeps the composed
        # scenario's name in config.yaml, the file's own name is in the metrics.
        if isinstance(run.metrics.get("scenario"), str):
            run.scenario = run.metrics["scenario"]
    run.situation = _situation(run, config)
    return run


def _is_kept_policy_test(metrics: Any) -> bool:
    """Whether test metrics measured stage 2's kept policy (a run's own `protocol.test_policy=best`)."""
    tested = metrics.get("tested_policy") if isinstance(metrics, dict) else None
    return isinstance(tested, dict) and tested.get("policy") == "best"


def _tested_kept_policy(metrics_path: Path) -> bool:
    """Whether the protocol's test file (`test/metrics.json`) measured stage 2's kept policy."""
    try:
        return _is_kept_policy_test(json.loads(metrics_path.read_text()))
    except (OSError, json.JSONDecodeError):
        return False


def _situation(run: Run, config: Mapping[str, Any]) -> str:
    """The paper's situation a run's layout stands for: as its test recorded it, else as its config's
    scenario says, else as the packaged scenario of that name says (runs tested before scenario files
    had `situation`), else the layout's own name."""
    if run.metrics and isinstance(run.metrics.get("situation"), str):
        return run.metrics["situation"]
    scenario = config.get("scenario")
    if isinstance(scenario, Mapping) and scenario.get("name") == run.scenario and scenario.get("situation"):
        return str(scenario["situation"])
    if run.scenario in available_scenarios():
        try:
            return load_scenario(run.scenario).situation
        except ScenarioError:  # a packaged file broken since: the report still lists the run
            pass
    return run.scenario


def group(runs: Sequence[Run]) -> tuple[list[Experiment], list[tuple[Run, str]]]:
    """Experiments by name and layout, each with one run per seed; duplicates (same name, layout and
    seed) set aside. Within a situation the layout of its own name comes first, then its variants."""
    experiments: dict[tuple[str, str], Experiment] = {}
    duplicates: list[tuple[Run, str]] = []
    for run in sorted(runs, key=lambda r: (r.name, r.scenario, str(r.seed), str(r.path))):
        exp = experiments.setdefault(
            (run.name, run.scenario), Experiment(run.name, run.scenario, run.variant, situation=run.situation)
        )
        same = [r for r in exp.runs if str(r.seed) == str(run.seed)]
        if same:
            # Prefer a tested run over an untested one; otherwise keep the first.
            if same[0].metrics is None and run.metrics is not None:
                exp.runs[exp.runs.index(same[0])] = run
                duplicates.append((same[0], f"duplicate of seed {run.seed}; {run.path} used"))
            else:
                duplicates.append((run, f"duplicate of seed {run.seed}; {same[0].path} used"))
            continue
        exp.runs.append(run)
    order = {s: i for i, s in enumerate(SITUATIONS)}
    vorder = {v: i for i, v in enumerate(VARIANTS)}
    exps = sorted(
        experiments.values(),
        key=lambda e: (
            order.get(e.situation, len(order)),
            e.situation,
            e.scenario != e.situation,
            e.scenario,
            vorder.get(e.variant, len(vorder)),
            e.name,
        ),
    )
    return exps, duplicates


def summarise(exp: Experiment, metric: str) -> dict[str, Any] | None:
    """Mean and 95% interval of `metric` for an experiment, and how the interval was made."""
    values = []
    for r in exp.tested:
        m = r.metrics.get(metric)
        if m and m.get("mean") is not None:
            values.append((r, m))
    if not values:
        return None
    if len(values) == 1:
        r, m = values[0]
        return {**{k: m[k] for k in ("mean", "ci_low", "ci_high")}, "n": 1, "method": "bootstrap", "seeds": [r.seed]}
    return {
        **t_interval([m["mean"] for _, m in values]),
        "n": len(values),
        "method": "t",
        "seeds": [r.seed for r, _ in values],
        "values": [m["mean"] for _, m in values],
    }


def usage_histogram(exp: Experiment) -> np.ndarray | None:
    """Mean over seeds of the fraction of episodes in which the target used k reminders."""
    hists = []
    for r in exp.tested:
        h = r.metrics.get("counts", {}).get("voice_reminders_target_histogram")
        if h:
            h = np.asarray(h, dtype=np.float64)
            hists.append(h / max(h.sum(), 1.0))
    if not hists:
        return None
    width = max(len(h) for h in hists)
    return np.mean([np.pad(h, (0, width - len(h))) for h in hists], axis=0)


# --------------------------------------------------------------------------------------- figures
VARIANT_COLORS = {"ideal": "#7f8c8d", "non_inducement": "#2864e6", "inducement": "#2ca05a"}


def _bar_chart(exps: Sequence[Experiment], metric: str, label: str, scale: float, path: Path) -> Path | None:
    """One bar per experiment (coloured by variant), grouped by situation; the paper's values as diamonds."""
    plt = pyplot()
    layouts = list(dict.fromkeys(e.scenario for e in exps))  # one group of bars per layout
    if not any(summarise(e, metric) for e in exps):
        return None
    by_layout = {s: [e for e in exps if e.scenario == s] for s in layouts}
    most = max(len(v) for v in by_layout.values())
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * most * len(layouts) + 2), 4.4), layout="constrained")
    width = 0.8 / most
    for i, s in enumerate(layouts):
        for k, e in enumerate(by_layout[s]):
            xi = i - 0.4 + width * (k + 0.5)
            color = VARIANT_COLORS.get(e.variant, "0.5")
            summ = summarise(e, metric)
            if summ is not None:
                mean = summ["mean"] * scale
                err = np.maximum([[mean - summ["ci_low"] * scale], [summ["ci_high"] * scale - mean]], 0.0)
                ax.bar(xi, mean, width * 0.9, color=color, alpha=0.9, label=VARIANT_LABELS.get(e.variant, e.variant))
                ax.errorbar(xi, mean, yerr=err, color="black", capsize=3, lw=1)
            else:
                ax.text(xi, 0, "no\nresults", ha="center", va="bottom", fontsize=7, color="0.4")
            paper = PAPER_RESULTS.get((e.situation, e.variant), {}).get(metric)  # already in display units
            if paper is not None:
                ax.plot(xi, paper, marker="D", color="black", ms=6, ls="", label="paper")
    ax.set_xticks(np.arange(len(layouts)))
    ax.set_xticklabels([by_layout[s][0].label for s in layouts])
    ax.set_ylabel(label)
    ax.grid(alpha=0.3, axis="y")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles, strict=True))
    rank = {VARIANT_LABELS.get(v, v): i for i, v in enumerate(VARIANTS)}
    keys = sorted(uniq, key=lambda k: rank.get(k, len(rank)))
    if keys:
        ax.legend([uniq[k] for k in keys], keys, fontsize=9)
    ax.set_title(f"{label} per situation and variant (95% intervals)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _fig9(exps: Sequence[Experiment], path: Path) -> Path | None:
    plt = pyplot()
    shown = [e for e in exps if any(r.inducement for r in e.tested)]  # models that can use the reminder
    if not shown:
        return None
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    labels = [f"{e.short_label}\n{e.name}" for e in shown]
    x = np.arange(len(shown))
    for i, e in enumerate(shown):
        summ = summarise(e, "voice_reminders_target")
        if summ is None:
            continue
        err = [[summ["mean"] - summ["ci_low"]], [summ["ci_high"] - summ["mean"]]]
        left.bar(i, summ["mean"], 0.7, color=VARIANT_COLORS.get(e.variant, "0.5"), edgecolor="black")
        left.errorbar(i, summ["mean"], yerr=np.maximum(err, 0), color="black", capsize=3, lw=1)
    left.set_xticks(x)
    left.set_xticklabels(labels, fontsize=8)
    left.set_ylabel("voice reminders per episode (target)")
    left.set_title("Fig. 9: target agent's voice reminder usage")
    left.grid(alpha=0.3, axis="y")
    width = 0.8 / len(shown)
    for i, e in enumerate(shown):
        h = usage_histogram(e)
        if h is None:
            continue
        k = np.arange(len(h))
        right.bar(k - 0.4 + width * (i + 0.5), h * 100.0, width * 0.95, label=labels[i].replace("\n", " "))
    right.set_xticks(np.arange(max((len(h) for e in shown if (h := usage_histogram(e)) is not None), default=1)))
    right.set_xlabel("voice reminders used by the target in an episode")
    right.set_ylabel("episodes (%)")
    right.set_title("usage distribution (mean over seeds)")
    right.legend(fontsize=8)
    right.grid(alpha=0.3, axis="y")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


#: Training-log curves drawn by `_learning_curves`: (logged scalar under `<stage>/`, axis label, scale).
CURVES = (
    ("episode/success_rate", "training success (%)", 100.0),
    ("episode/collisions", "collisions / episode", 1.0),
    ("episode/voice_reminders_target", "target's reminders / episode", 1.0),
)
STAGES = ("stage1", "stage2")


def training_curve(run_dir: Path, scalar: str, stages: Sequence[str] = STAGES) -> tuple[np.ndarray, np.ndarray] | None:
    """A scalar of a run's CSV training log over `stages`: (env-steps, values), or None if not logged.

    The trainer logs `<stage>/<scalar>` against its frame counter, which keeps counting across
    stages, so stage 2 continues stage 1's axis.
    """
    steps, values = [], []
    for stage in stages:
        for path in sorted(run_dir.glob(f"logs/csv/*/scalars/{stage}/{scalar}.csv")):
            data = np.loadtxt(path, delimiter=",", ndmin=2)
            if data.size:
                steps.append(data[:, 0])
                values.append(data[:, 1])
    if not steps:
        return None
    x, y = np.concatenate(steps), np.concatenate(values)
    order = np.argsort(x, kind="stable")
    return x[order], y[order]


def _smooth(y: np.ndarray, window: int = 5) -> np.ndarray:
    """Trailing moving average (the curves are per-iteration means over few episodes)."""
    c = np.cumsum(np.insert(y, 0, 0.0))
    k = np.minimum(np.arange(1, y.size + 1), window)
    return (c[1:] - c[np.arange(1, y.size + 1) - k]) / k


def _learning_curves(exps: Sequence[Experiment], path: Path) -> Path | None:
    """Per situation (columns) and training metric (rows), one line per run coloured by variant."""
    curves = {(id(r), m): training_curve(r.path, m) for e in exps for r in e.runs for m, _, _ in CURVES}
    if not any(c is not None for c in curves.values()):
        return None
    plt = pyplot()
    layouts = list(dict.fromkeys(e.scenario for e in exps))  # one column per layout
    fig, axes = plt.subplots(
        len(CURVES), len(layouts), figsize=(3.6 * len(layouts) + 1, 2.6 * len(CURVES)),
        layout="constrained", squeeze=False,
    )  # fmt: skip
    for col, s in enumerate(layouts):
        for row, (metric, label, scale) in enumerate(CURVES):
            ax = axes[row][col]
            for e in (e for e in exps if e.scenario == s):
                for k, r in enumerate(e.runs):
                    c = curves[(id(r), metric)]
                    if c is not None:
                        label_ = VARIANT_LABELS.get(e.variant, e.variant) if k == 0 else None
                        color = VARIANT_COLORS.get(e.variant, "0.5")
                        ax.plot(c[0], _smooth(c[1]) * scale, color=color, lw=1, alpha=0.85, label=label_)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(next(e for e in exps if e.scenario == s).label)
            if col == 0:
                ax.set_ylabel(label)
            if row == len(CURVES) - 1:
                ax.set_xlabel("env-steps (stage 1, then stage 2)")
            if row == 0 and ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------- report
def _fmt(summ: Mapping[str, Any] | None, scale: float, digits: int) -> str:
    if summ is None:
        return "n/a"
    f = f"{{:.{digits}f}}"
    return f"{f.format(summ['mean'] * scale)} [{f.format(summ['ci_low'] * scale)}, {f.format(summ['ci_high'] * scale)}]"


def _paper(value: float | None) -> str:
    return "not given" if value is None else f"{value:g}"


DIGITS = {"convergence_time": 2, "success_rate": 1, "collisions_per_50_episodes": 2, "voice_reminders_target": 2}


def _relative_section(exps: Sequence[Experiment]) -> list[str]:
    """Non-inducement's convergence time relative to inducement's, per situation, with the paper's."""
    lines = [
        "## Inducement against non-inducement",
        "",
        "Convergence time of non-inducement relative to inducement, (t_non - t_ind) / t_ind: positive where",
        "inducement is faster. Ours from the experiments' means (the first experiment of each variant).",
        "",
        "| situation | non-inducement (s) | inducement (s) | ours | paper |",
        "|---|---|---|---|---|",
    ]
    rows = 0
    for s in dict.fromkeys(e.scenario for e in exps):  # per layout
        means = {}
        for v in ("non_inducement", "inducement"):
            e = next((e for e in exps if e.scenario == s and e.variant == v), None)
            summ = summarise(e, "convergence_time") if e is not None else None
            means[v] = None if summ is None else summ["mean"]
        first = next(e for e in exps if e.scenario == s)
        paper = RELATIVE_CONVERGENCE.get(first.situation)
        if means["non_inducement"] is None and means["inducement"] is None and paper is None:
            continue
        ours = (
            f"{(means['non_inducement'] - means['inducement']) / means['inducement'] * 100:+.1f} %"
            if None not in means.values() and means["inducement"] > 0
            else "n/a"
        )
        cells = [first.label]
        cells += ["n/a" if means[v] is None else f"{means[v]:.2f}" for v in ("non_inducement", "inducement")]
        cells += [ours, "not given" if paper is None else f"{paper:+g} %"]
        lines.append("| " + " | ".join(cells) + " |")
        rows += 1
    return [*lines, ""] if rows else []


def _further_cell(exp: Experiment, summary: dict[str, Any] | None, scale: float, digits: int) -> str:
    """A Further-metrics cell; one summarising fewer seeds than were tested names how many."""
    if not exp.tested:
        return "missing test results"
    cell = _fmt(summary, scale, digits)
    if summary is not None and summary["n"] < len(exp.tested):
        cell += f" ({summary['n']} of {len(exp.tested)} seeds)"
    return cell


def _findings_section(findings: Sequence[Mapping[str, str]]) -> list[str]:
    lines = [
        "## The paper's findings, checked",
        "",
        "Each finding as the paper states it, checked on the experiments above (the first experiment of each",
        "situation and variant): 'holds' when the means go the paper's way (S3's past its thresholds) and the",
        "95% intervals do not overlap, 'direction only' when they overlap, 'does not hold' otherwise (S1's",
        "'no gain', a claim of no effect, the other way round: it holds unless inducement is faster beyond the",
        "intervals); 'cannot check'",
        "when an experiment it needs was not run or not tested (`inducenav/evaluation/findings.py`). An experiment",
        "with one seed has a bootstrap interval over its test episodes, which says nothing of how another seed",
        "would do: a verdict on one seed per experiment is one training run's. A finding in direction only says",
        "how many seeds a side would part its intervals: with the seeds' means and spread as measured, and how",
        "many a new set of seeds would need to part them 80% of the time (`inducenav/evaluation/intervals.py`,",
        "normal seeds' means assumed).",
        "",
        "| finding | criterion | verdict | ours | seeds to part |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {f['finding']} | {f['criterion']} | **{f['verdict']}** | {f['ours']} | {f.get('to_part') or '—'} |"
        for f in findings
    ]
    return [*lines, ""]


def findings_of(exps: Sequence[Experiment]) -> list[dict[str, str]]:
    """The findings' verdicts from the first tested experiment of each (situation, variant)."""
    return check_findings(
        {(e.situation, e.variant): {m[0]: summarise(e, m[0]) for m in COMPARED} for e in _checked(exps)}
    )


def _checked(exps: Sequence[Experiment]) -> list[Experiment]:
    """The experiments the findings are checked on: the first tested one of each (situation, variant),
    in `group`'s order (so a situation's own layout before its variants)."""
    first: dict[tuple[str, str], Experiment] = {}
    for e in exps:
        if e.tested:
            first.setdefault((e.situation, e.variant), e)
    return list(first.values())


def _layout_notes(exps: Sequence[Experiment]) -> list[str]:
    """Which layout stands for a situation in the findings where it is not the situation's own, and
    which tested experiments the findings leave out (another layout of the same situation and variant)."""
    checked = {(e.situation, e.variant): e for e in _checked(exps)}
    notes = []
    for e in exps:
        if not e.tested:
            continue
        used = checked[(e.situation, e.variant)]
        what = f"{e.situation_short} {VARIANT_LABELS.get(e.variant, e.variant)}"
        if used is e and e.scenario != e.situation:
            notes.append(f"- {what} is checked on the layout `{e.scenario}` (`{e.name}`), a variant of it.")
        elif used is not e:
            notes.append(
                f"- `{e.name}` on `{e.scenario}` is left out of the checks: {what} is checked on "
                f"`{used.name}` on `{used.scenario}`."
            )
    return [*notes, ""] if notes else []


def build_report(paths: Sequence[str | Path], out: str | Path, policy: str = "last") -> dict[str, Any]:
    """Find, read and group the runs; write `report.md`, `report.json` and the figures to `out`.

    `policy` chooses each run's test: "last" (the protocol's, `test/`) or "best" (stage 2's kept policy)."""
    if policy not in POLICIES:
        raise UsageError(f"policy={policy!r} is not one of {', '.join(POLICIES)}")
    found = find_runs(paths)
    if not found:
        shown = ", ".join(repr(str(p)) for p in paths)
        raise UsageError(f"no run folders (a folder holding config.yaml) at or below {shown}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [load_run(p, policy) for p in found]
    exps, duplicates = group(runs)
    figures = {}
    for metric, label, unit, scale in COMPARED[:3]:
        p = _bar_chart(exps, metric, f"{label} ({unit})" if unit else label, scale, out / f"{metric}.png")
        if p:
            figures[metric] = p.name
    p = _fig9(exps, out / "fig9_voice_usage.png")
    if p:
        figures["fig9"] = p.name
    p = _learning_curves(exps, out / "learning_curves.png")
    if p:
        figures["learning_curves"] = p.name

    rows = []
    for e in exps:
        row = {
            "experiment": e.name,
            "situation": e.situation,
            "scenario": e.scenario,
            "variant": e.variant,
            "seeds": [r.seed for r in e.runs],
            "seeds_tested": [r.seed for r in e.tested],
            "missing": [str(r.path) for r in e.runs if r.metrics is None],
            "metrics": {m: summarise(e, m) for m in SUMMARISED},
            "paper": {m[0]: PAPER_RESULTS.get((e.situation, e.variant), {}).get(m[0]) for m in COMPARED},
            "paper_notes": PAPER_RESULTS.get((e.situation, e.variant), {}).get("notes"),
        }
        rows.append(row)

    lines = ["# Results across runs", ""]
    lines += [
        f"{len(runs)} runs in {len(exps)} experiments; {sum(len(e.tested) for e in exps)} with test results.",
        "",
        *(
            [
                f"{KEPT_POLICY_HEADER}: the policy its validation episodes chose",
                f"(`stage2/best/`, tested in `{KEPT_POLICY_TEST_DIR}/` or by `protocol.test_policy=best`), not",
                "the last one the paper's protocol tests. The status column names what it did best there",
                "(`budget.validation_criterion`: success, or safe success with nothing crashed).",
                "",
            ]
            if policy == "best"
            else []
        ),
        "Ours: mean over seeds with a 95% Student's t-interval over the seeds' means when an experiment has",
        "two or more seeds with test results (`t`); with one seed, that run's 95% percentile-bootstrap interval",
        "over its test episodes (`bootstrap`). Paper: the numbers its text gives (1,000 inference episodes);",
        "'not given' where it gives none (see the notes). Collisions per 50 episodes (the paper's 'episode",
        "summary'); voice reminders per episode of the target (white) agent, 0 by construction without",
        "inducement. t-intervals are not clipped to a metric's range (with 2 seeds, t = 12.7 makes them wide).",
        "",
    ]
    header = ["situation", "variant", "experiment", "seeds", "interval"]
    for _, label, unit, _ in COMPARED:
        header += [f"{label}{f' ({unit})' if unit else ''}", "paper"]
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "---|" * len(header))
    for e, row in zip(exps, rows, strict=True):
        tested = len(e.tested)
        seeds = f"{tested}/{len(e.runs)}" + (" (missing test results)" if tested < len(e.runs) else "")
        methods = {row["metrics"][m[0]]["method"] for m in COMPARED if row["metrics"][m[0]]}
        interval = ("t" if "t" in methods else "bootstrap") if methods else "—"
        cells = [e.label, VARIANT_LABELS.get(e.variant, e.variant), e.name,
                 seeds, interval]  # fmt: skip
        for metric, _, _, scale in COMPARED:
            d = DIGITS[metric]
            cells.append(_fmt(row["metrics"][metric], scale, d) if tested else "missing test results")
            cells.append(_paper(row["paper"][metric]))
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines += _relative_section(exps)
    findings = findings_of(exps)
    lines += _findings_section(findings)
    lines += _layout_notes(exps)

    more = [("voice_reminders_per_episode", "voice reminders / ep. (all agents)", 1.0, 2),
            ("arrival_time_0", "arrival time, target (s)", 1.0, 2),
            ("arrival_rate_0", "target reached its goal (%)", 100.0, 1),
            ("crash_rate_0", "target crashed (%)", 100.0, 1),
            ("inducer_success_rate", "inducer success (%)", 100.0, 1),
            ("inducee_success_rate", "inducee success (%)", 100.0, 1)]  # fmt: skip
    lines += [
        "## Further metrics",
        "",
        "A tested seed without an inducement event has no inducer or inducee success; a cell made of fewer",
        "seeds than its experiment has tested says how many.",
        "",
    ]
    lines.append("| experiment | " + " | ".join(m[1] for m in more) + " |")
    lines.append("|---|" + "---|" * len(more))
    for e, row in zip(exps, rows, strict=True):
        cells = [e.name] + [_further_cell(e, row["metrics"][m], s, d) for m, _, s, d in more]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")

    lines += [
        "## Per run",
        "",
        "| experiment | seed | path | status | success (%) | convergence time (s) |",
        "|---|---|---|---|---|---|",
    ]
    for e in exps:
        for r in e.runs:
            if r.metrics is None:
                lines.append(f"| {e.name} | {r.seed} | `{r.path}` | {r.problem} | | |")
            else:
                m = r.metrics
                eps = r.metrics.get("episodes", r.metrics.get("counts", {}).get("episodes", "?"))
                # The protocol tests the last policy; say so where a run tested stage 2's kept one instead.
                kept = policy == "best" or _is_kept_policy_test(r.metrics)
                criterion = r.validation_criterion.replace("_", " ")
                which = f"; stage 2's kept policy, by {criterion}" if kept else ""
                lines.append(
                    f"| {e.name} | {r.seed} | `{r.path}` | tested ({eps} episodes{which}) | "
                    f"{_fmt(m.get('success_rate'), 100.0, 1)} | {_fmt(m.get('convergence_time'), 1.0, 2)} |"
                )
    lines.append("")
    missing = [r for r in runs if r.metrics is None]
    if missing:
        lines += ["## Runs missing test results", ""]
        lines += [f"- `{r.path}` ({r.name}, seed {r.seed}): {r.problem}" for r in missing]
        lines.append("")
    if duplicates:
        lines += ["## Duplicate runs (same experiment and seed), not used", ""]
        lines += [f"- `{r.path}`: {why}" for r, why in duplicates]
        lines.append("")

    lines += ["## Figures", ""]
    captions = {
        "convergence_time": "Group convergence time (30 s for failures) per situation and variant; diamonds: paper.",
        "success_rate": "Success rate per situation and variant; diamonds: paper.",
        "collisions_per_50_episodes": "Collisions per 50 episodes per situation and variant; diamonds: paper.",
        "fig9": "Fig. 9 across situations: the target agent's voice reminders per episode (paper ordering: "
        + " > ".join(SITUATION_LABELS[s].split(" ")[0] for s in FIG9_ORDER)
        + ").",
        "learning_curves": "Training logs (CSV), one line per run: success rate, collisions and the target's voice "
        "reminders per episode ended in each iteration (5-iteration moving average), over stage 1 and stage 2.",
    }
    for key, name in figures.items():
        lines += [f"![{key}]({name})", "", captions[key], ""]
    lines += ["## The paper's results in its words", ""]
    lines += [f"- {c}" for c in RELATIVE_CLAIMS]
    notes = [(k, v["notes"]) for k, v in PAPER_RESULTS.items() if v.get("notes")]
    lines += [""] + [f"- {SITUATION_LABELS[s]}, {VARIANT_LABELS[v]}: {n}" for (s, v), n in notes]
    lines.append("")
    (out / "report.md").write_text("\n".join(lines))
    result = {
        "policy": policy,
        "experiments": rows,
        "findings": findings,
        "missing": [{"path": str(r.path), "experiment": r.name, "seed": r.seed, "problem": r.problem} for r in missing],
        "duplicates": [{"path": str(r.path), "why": why} for r, why in duplicates],
        "figures": figures,
    }
    (out / "report.json").write_text(json.dumps(result, indent=2, default=str) + "\n")
    return result


OPTIONS = {
    "out": (directory, "output directory, default ./report"),
    "policy": (str, "the test read per run: last (the protocol's test/, default) or best (stage 2's kept policy)"),
}
USAGE = "usage: python -m inducenav.report <run dirs or parent dirs...> [out=DIR] [policy=last|best]"


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(USAGE)
        return 0
    try:
        paths, opts = parse_args(argv, OPTIONS)
        if not paths:
            raise UsageError("no run directories given")
        result = build_report(paths, opts.get("out", "report"), opts.get("policy", "last"))
    except UsageError as err:
        print(f"error: {err}\n{USAGE}", file=sys.stderr)
        return 2
    out = Path(opts.get("out", "report"))
    n = len(result["experiments"])
    print(f"wrote {out / 'report.md'} ({n} experiments, {len(result['missing'])} runs missing test results)")
    for m in result["missing"]:
        print(f"  missing test results: {m['path']} ({m['problem']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
