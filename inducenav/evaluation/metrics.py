"""Aggregates of test episodes with 95% percentile-bootstrap intervals, and their files.

`aggregate(records, n_agents)` turns the per-episode records of `run_episodes` (or the rows of
`episodes.csv`) into the metrics of ENV_SPEC's "What an episode reports". Every metric is
`{"mean", "ci_low", "ci_high"}`; the interval is the percentile bootstrap over episodes, all
metrics from the same resamples: `resamples` multinomial weight vectors `W [B, n]` make every
resampled mean one matrix product `W @ X / n` (no `[B, n]` index arrays per metric). Ratios
(inducement success rates) are pooled, `sum(successes) / sum(events)` within each resample;
they are `None` when no event happened. Values are plain floats, so `metrics.json` round-trips.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from inducenav.envs.torchrl_env import AGENT_EPISODE_KEYS, EPISODE_KEYS

#: Columns read back as booleans and integers from `episodes.csv` (the rest are floats).
BOOL_KEYS = {k for k, v in {**EPISODE_KEYS, **AGENT_EPISODE_KEYS}.items() if str(v) == "torch.bool"}
INT_KEYS = {k for k, v in {**EPISODE_KEYS, **AGENT_EPISODE_KEYS}.items() if str(v) == "torch.int64"} | {"episode"}

#: The paper counts collisions per "episode summary" of 50 episodes.
COLLISION_WINDOW = 50
LEVEL = 0.95


def _base(column: str) -> str:
    """`arrival_time_3` -> `arrival_time` (agent columns end in `_<index>`)."""
    head, _, tail = column.rpartition("_")
    return head if tail.isdigit() and head in AGENT_EPISODE_KEYS else column


def column(records: Sequence[Mapping[str, Any]], key: str) -> np.ndarray:
    """One column of the records as a float64 array."""
    return np.array([float(r[key]) for r in records], dtype=np.float64)


def agent_matrix(records: Sequence[Mapping[str, Any]], key: str, n_agents: int) -> np.ndarray:
    """A per-agent statistic as `[episodes, n_agents]` float64."""
    return np.array([[float(r[f"{key}_{i}"]) for i in range(n_agents)] for r in records], dtype=np.float64)


def n_agents_of(records: Sequence[Mapping[str, Any]]) -> int:
    """The number of agents a record describes (its `arrival_time_<i>` columns)."""
    return sum(1 for k in records[0] if k.startswith("arrival_time_") and k[len("arrival_time_") :].isdigit())


def metric_names(n_agents: int) -> list[str]:
    """The metrics `aggregate` returns, in order."""
    per_agent = lambda key: [f"{key}_{i}" for i in range(n_agents)]  # noqa: E731
    return [
        "success_rate",
        "convergence_time",
        *per_agent("arrival_time"),
        *per_agent("arrival_rate"),
        *per_agent("crash_rate"),
        "collisions_per_50_episodes",
        "voice_reminders_per_episode",
        "voice_reminders_target",
        *per_agent("path_length"),
        "group_return",
        "inducer_success_rate",
        "inducee_success_rate",
        "inducer_success_rate_target",
    ]


def _interval(mean: float, boot: np.ndarray) -> dict[str, float | None]:
    if not math.isfinite(mean):
        return {"mean": None, "ci_low": None, "ci_high": None}
    boot = boot[np.isfinite(boot)]
    alpha = (1.0 - LEVEL) / 2.0
    low, high = np.quantile(boot, [alpha, 1.0 - alpha]) if boot.size else (mean, mean)
    return {"mean": float(mean), "ci_low": float(low), "ci_high": float(high)}


def aggregate(
    records: Sequence[Mapping[str, Any]],
    n_agents: int | None = None,
    *,
    bootstrap: int = 2000,
    seed: int = 0,
    max_uses: int | None = None,
) -> dict[str, Any]:
    """Metrics of the episodes with 95% bootstrap intervals, and their counts.

    Returns `{name: {"mean", "ci_low", "ci_high"}, ..., "counts": {...}, "bootstrap": {...}}`
    (`metric_names(n_agents)` lists them). Metric names: `success_rate`, `convergence_time`
    (30 s, the episode length, for failures, as the env reports it), `arrival_time_<i>`,
    `arrival_rate_<i>`, `crash_rate_<i>`,
    `collisions_per_50_episodes` (mean crashes, wall and agent, per episode x 50),
    `voice_reminders_per_episode` (all agents), `voice_reminders_target` (agent 0),
    `inducer_success_rate`, `inducee_success_rate` (pooled over agents),
    `inducer_success_rate_target`, `path_length_<i>`, `group_return`.
    `max_uses` sets the length of the target's usage histogram (default: the largest count seen).
    """
    if not records:
        raise ValueError("no episodes to aggregate")
    if bootstrap < 1:
        # With none, every interval would be the mean alone: read as exact by whoever compares them.
        raise ValueError(f"bootstrap={bootstrap!r}: the 95% intervals need at least 1 resample")
    n = len(records)
    N = n_agents_of(records) if n_agents is None else int(n_agents)
    success = column(records, "success")
    crashes = column(records, "crashes_wall") + column(records, "crashes_agent")
    reminders = agent_matrix(records, "voice_reminders", N)
    arrival = agent_matrix(records, "arrival_time", N)
    arrived = agent_matrix(records, "arrived", N)
    crashed = agent_matrix(records, "crashed", N)
    path = agent_matrix(records, "path_length", N)
    ind_ev = agent_matrix(records, "inducer_events", N)
    ind_ok = agent_matrix(records, "inducer_successes", N)
    ee_ev = agent_matrix(records, "inducee_events", N)
    ee_ok = agent_matrix(records, "inducee_successes", N)

    means: dict[str, np.ndarray] = {
        "success_rate": success,
        "convergence_time": column(records, "convergence_time"),
        **{f"arrival_time_{i}": arrival[:, i] for i in range(N)},
        **{f"arrival_rate_{i}": arrived[:, i] for i in range(N)},
        **{f"crash_rate_{i}": crashed[:, i] for i in range(N)},
        "collisions_per_50_episodes": crashes * COLLISION_WINDOW,
        "voice_reminders_per_episode": reminders.sum(1),
        "voice_reminders_target": reminders[:, 0],
        **{f"path_length_{i}": path[:, i] for i in range(N)},
        "group_return": column(records, "group_return"),
    }
    ratios: dict[str, tuple[np.ndarray, np.ndarray]] = {
        "inducer_success_rate": (ind_ok.sum(1), ind_ev.sum(1)),
        "inducee_success_rate": (ee_ok.sum(1), ee_ev.sum(1)),
        "inducer_success_rate_target": (ind_ok[:, 0], ind_ev[:, 0]),
    }
    names = list(means)
    X = np.stack([means[k] for k in names] + [a for pair in ratios.values() for a in pair], axis=1)  # [n, k]
    rng = np.random.default_rng(seed)
    W = rng.multinomial(n, np.full(n, 1.0 / n), size=bootstrap).astype(np.float64)  # [B, n]
    sums = W @ X  # [B, k]
    totals = X.sum(0)
    metrics: dict[str, Any] = {}
    constant = (X == X[:1]).all(0)  # a constant metric gets its value as interval, free of round-off
    for j, k in enumerate(names):
        mean = float(X[0, j]) if constant[j] else float(X[:, j].mean())
        metrics[k] = _interval(mean, np.full(len(sums), mean) if constant[j] else sums[:, j] / n)
    base = len(names)
    for m, k in enumerate(ratios):
        num_j, den_j = base + 2 * m, base + 2 * m + 1
        mean = totals[num_j] / totals[den_j] if totals[den_j] > 0 else math.nan
        with np.errstate(invalid="ignore", divide="ignore"):
            boot = sums[:, num_j] / sums[:, den_j]
        metrics[k] = _interval(float(mean), boot)

    target = reminders[:, 0].astype(np.int64)
    top = int(max(target.max(initial=0), max_uses or 0))
    counts = {
        "episodes": n,
        "n_agents": N,
        "successes": int(success.sum()),
        "crashes": int(crashes.sum()),
        "crashes_wall": int(column(records, "crashes_wall").sum()),
        "crashes_agent": int(column(records, "crashes_agent").sum()),
        "voice_reminders": int(reminders.sum()),
        "voice_reminders_target": int(target.sum()),
        "inducer_events": int(ind_ev.sum()),
        "inducer_successes": int(ind_ok.sum()),
        "inducee_events": int(ee_ev.sum()),
        "inducee_successes": int(ee_ok.sum()),
        #: episodes in which the target used 0, 1, ..., `top` voice reminders (Fig. 9)
        "voice_reminders_target_histogram": np.bincount(target, minlength=top + 1).tolist(),
    }
    return {
        **metrics,
        "counts": counts,
        "bootstrap": {"resamples": int(bootstrap), "seed": int(seed), "level": LEVEL, "method": "percentile"},
    }


# ------------------------------------------------------------------------------------------ files
def write_csv(records: Sequence[Mapping[str, Any]], path: str | Path) -> Path:
    """One row per episode; floats written with `repr` so they read back exactly."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = list(records[0])
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for r in records:
            writer.writerow([_cell(r[c]) for c in columns])
    return path


def _cell(value: Any) -> str:
    if isinstance(value, bool | np.bool_):
        return "1" if value else "0"
    if isinstance(value, float | np.floating):
        return repr(float(value))
    return str(value)


def read_csv(path: str | Path) -> list[dict[str, Any]]:
    """The records `write_csv` wrote, with their types back (bool, int, float)."""
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            rec: dict[str, Any] = {}
            for k, v in row.items():
                base = _base(k)
                if base in BOOL_KEYS:
                    rec[k] = v.strip().lower() in ("1", "true")
                elif base in INT_KEYS:
                    rec[k] = int(v)
                else:
                    rec[k] = float(v)
            out.append(rec)
    return out


def write_metrics(metrics: Mapping[str, Any], path: str | Path) -> Path:
    """`metrics.json` (NaN and infinity written as null, so the file is strict JSON)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(metrics), indent=2, allow_nan=False) + "\n")
    return path


def read_metrics(path: str | Path) -> dict[str, Any]:
    return json.loads(Path(path).read_text())


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value
