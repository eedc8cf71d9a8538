"""Test-time evaluation of a trained policy: batched episodes, metrics with intervals, figures.

    from inducenav.evaluation import evaluate, format_summary
    metrics = evaluate(policy, "s3", env_config, "runs/x/test", episodes=1000)
    print(format_summary(metrics))

writes `episodes.csv` (one row per episode), `metrics.json`, `figures/trajectories.png`,
`figures/windows.png`, `figures/voice_usage.png` and `episode.gif` under the output directory.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from inducenav.evaluation.metrics import aggregate, metric_names, read_csv, read_metrics, write_csv, write_metrics
from inducenav.evaluation.rollout import EpisodeLog, Trajectory, record_columns, run_episodes
from inducenav.sim import SimConfig

if TYPE_CHECKING:
    import torch

__all__ = [
    "EpisodeLog",
    "Trajectory",
    "aggregate",
    "evaluate",
    "format_summary",
    "metric_names",
    "read_csv",
    "read_metrics",
    "record_columns",
    "run_episodes",
    "write_csv",
    "write_metrics",
]


def evaluate(
    policy,
    scenario: Any,
    env_config: SimConfig,
    out_dir: str | Path,
    episodes: int = 1000,
    deterministic: bool = False,
    seed: int = 0,
    gif: bool = True,
    *,
    num_envs: int | None = None,
    trajectories: int = 20,
    bootstrap: int = 2000,
    figures: bool = True,
    threads: int | None = 1,
    device: torch.device | str | None = None,
) -> dict[str, Any]:
    """Run `episodes` test episodes, write every file under `out_dir` and return the metrics.

    `threads`: torch CPU threads while the episodes run (default 1, see
    `inducenav.evaluation.rollout.torch_threads`; None leaves torch's setting). `device`: the policy's
    (`run_episodes`).
    """
    from inducenav.evaluation import figures as fig

    start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    log = run_episodes(
        policy,
        scenario,
        env_config,
        episodes,
        num_envs=num_envs,
        deterministic=deterministic,
        seed=seed,
        trajectories=trajectories,
        threads=threads,
        device=device,
    )
    rollout_s = time.perf_counter() - start
    write_csv(log.records, out / "episodes.csv")
    max_uses = int(env_config.inducement.max_uses)
    result: dict[str, Any] = {
        "scenario": log.scenario,
        "situation": log.situation,
        "episodes": episodes,
        "deterministic": bool(deterministic),
        "seed": int(seed),
        "n_agents": log.n_agents,
        "episode_length_s": float(env_config.episode_length),
        "inducement_enabled": bool(env_config.inducement.enabled),
        "max_voice_reminders": max_uses,
        "spawn": str(env_config.spawn),
        "num_envs": log.num_envs,
        "batched_steps": log.steps,
        **aggregate(log.records, log.n_agents, bootstrap=bootstrap, seed=seed, max_uses=max_uses),
    }
    files = {"episodes": "episodes.csv", "metrics": "metrics.json"}
    if figures:
        fdir = out / "figures"
        fig.plot_trajectories(log, scenario, fdir / "trajectories.png", max_episodes=trajectories, config=env_config)
        fig.plot_windows(log.records, fdir / "windows.png")
        fig.plot_voice_usage(log.records, fdir / "voice_usage.png", max_uses=max_uses)
        files.update(
            trajectories="figures/trajectories.png",
            windows="figures/windows.png",
            voice_usage="figures/voice_usage.png",
        )
    if gif:
        _, frames = fig.episode_gif(
            policy, scenario, env_config, out / "episode.gif", seed=seed, deterministic=deterministic
        )
        files["gif"] = "episode.gif"
        result["gif_frames"] = frames
    result["files"] = files
    result["rollout_time_s"] = rollout_s
    result["wall_time_s"] = time.perf_counter() - start
    write_metrics(result, out / "metrics.json")
    return result


def _fmt(m: dict | None, scale: float = 1.0, digits: int = 2, unit: str = "") -> str:
    if not m or m.get("mean") is None:
        return "n/a (no events)"
    f = f"{{:.{digits}f}}"
    return f"{f.format(m['mean'] * scale)}{unit}  [{f.format(m['ci_low'] * scale)}, {f.format(m['ci_high'] * scale)}]"


def format_summary(metrics: dict[str, Any]) -> str:
    """A plain-text table of the main metrics with their 95% intervals."""
    m = metrics
    n = metrics["counts"]["n_agents"]
    rows = [
        ("success rate", _fmt(m["success_rate"], 100.0, 1, " %")),
        ("group convergence time", _fmt(m["convergence_time"], unit=" s")),
        *[(f"arrival time, agent {i}" + (" (target)" if i == 0 else ""), _fmt(m[f"arrival_time_{i}"], unit=" s"))
          for i in range(n)],
        ("collisions per 50 episodes", _fmt(m["collisions_per_50_episodes"])),
        ("voice reminders per episode, target", _fmt(m["voice_reminders_target"])),
        ("voice reminders per episode, all", _fmt(m["voice_reminders_per_episode"])),
        ("inducer success rate", _fmt(m["inducer_success_rate"], 100.0, 1, " %")),
        ("inducee success rate", _fmt(m["inducee_success_rate"], 100.0, 1, " %")),
    ]  # fmt: skip
    c = metrics["counts"]
    header = (
        f"{metrics.get('scenario', '?')}: {c['episodes']} episodes, "
        f"{'deterministic' if metrics.get('deterministic') else 'stochastic'} actions, seed {metrics.get('seed', '?')}"
    )
    width = max(len(r[0]) for r in rows)
    lines = [header, f"{'metric'.ljust(width)}  mean  [95% bootstrap interval]", "-" * (width + 40)]
    lines += [f"{name.ljust(width)}  {value}" for name, value in rows]
    lines.append(
        f"counts: {c['successes']} successes, {c['crashes']} crashes, {c['voice_reminders']} reminders, "
        f"{c['inducer_successes']}/{c['inducer_events']} inducer and "
        f"{c['inducee_successes']}/{c['inducee_events']} inducee successes"
    )
    wall = metrics.get("wall_time_s")
    if wall is not None and math.isfinite(wall):
        lines.append(f"evaluated in {wall:.1f} s (episodes {metrics.get('rollout_time_s', float('nan')):.1f} s)")
    return "\n".join(lines)
