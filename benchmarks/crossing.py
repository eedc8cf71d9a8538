"""Where does an agent cross a line, and how does each crossing point end? A run's test episodes,
grouped by the lateral position at which the agent first crossed `x = --x`.

    python benchmarks/crossing.py RUN_OR_CHECKPOINT --x X [--bin B] [--episodes 200] [--agent 0] [--seed 0]

Loads a run's policy, runs `--episodes` set-spawn episodes with sampled actions (the protocol's
test, seed `--seed`), keeps every episode's trajectory, finds the first step at which the `--agent`
(default the target), still alive, stood at `x >= X`, and prints one row per `--bin`-metre band of
its `y` there (default: one sideways step, `side_speed x dt`, 0.07 m; on the set spawn an agent that
keeps its heading along x stands on a multiple of it): how many episodes, how many converged, in how
many the agent reached its goal or crashed, and its calls; then the episodes in which it never got
there. In a doorway or a corridor a lane one step off can decide an episode, and the mean success
rate cannot show that; this can.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence

import numpy as np

from inducenav.evaluation.rollout import Trajectory


def crossing(trajectory: Trajectory, agent: int, x: float) -> float | None:
    """`agent`'s y at the first row where it is alive at `x` or beyond (None if it never is)."""
    pos, alive = trajectory.positions[:, agent], trajectory.alive[:, agent]
    rows = np.flatnonzero((pos[:, 0] >= x) & alive)
    return float(pos[rows[0], 1]) if rows.size else None


def band(y: float, width: float) -> float:
    """The centre of `y`'s band: bands are `width` wide and centred on multiples of it (so that a
    lateral position reached in whole sideways steps from 0 sits in the middle of one)."""
    return float(np.round(y / width) * width) + 0.0  # + 0.0: the band at 0 prints as +0.00, not -0.00


def crossing_table(
    crossings: Sequence[float | None], records: Sequence[Mapping[str, float]], agent: int, width: float
) -> str:
    """A markdown table: one row per band of the crossing point (top to bottom), then the episodes
    that never crossed; `records` are the episodes' rows (`success`, `arrived_i`, `crashed_i`,
    `voice_reminders_i`), in the same order."""
    groups: dict[float | None, list[Mapping[str, float]]] = {}
    for y, record in zip(crossings, records, strict=True):
        groups.setdefault(None if y is None else band(y, width), []).append(record)
    lines = [
        "| crossed at y (m) | n | converged | reached its goal | crashed | calls (mean) |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    keys = sorted((k for k in groups if k is not None), reverse=True) + ([None] if None in groups else [])
    for key in keys:
        group = groups[key]
        calls = np.mean([float(r[f"voice_reminders_{agent}"]) for r in group])
        where = "never" if key is None else f"{key:+.2f}"
        lines.append(
            f"| {where} | {len(group)} | {_share(group, 'success')} | {_share(group, f'arrived_{agent}')} "
            f"| {_share(group, f'crashed_{agent}')} | {calls:.2f} |"
        )
    return "\n".join(lines)


def _share(group: Sequence[Mapping[str, float]], column: str) -> str:
    """How many of `group`'s records have `column` set, and what share."""
    count = sum(bool(r[column]) for r in group)
    return f"{count} ({count / len(group):.0%})"


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder or one of its checkpoints")
    parser.add_argument("--x", type=float, required=True, help="the line x = X (metres) the agent crosses")
    parser.add_argument("--bin", type=float, default=None, help="band width in y (default: one sideways step)")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--agent", type=int, default=0, help="whose crossing (default 0, the target)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    if args.bin is not None and not args.bin > 0:
        raise SystemExit(f"--bin {args.bin}: a band width must be > 0 (metres)")
    from inducenav.evaluation.rollout import run_episodes
    from inducenav.experiment import load_policy
    from inducenav.sim.scenario import load_scenario

    policy, scenario, env_config, run_dir = load_policy(args.run)
    layout = load_scenario(scenario, env_config)
    if not 0 <= args.agent < layout.n_agents:  # before the episodes are played, not after
        raise SystemExit(f"--agent {args.agent}: the scenario has agents 0-{layout.n_agents - 1}")
    half = layout.room[0] / 2.0
    if not -half < args.x < half:
        raise SystemExit(f"--x {args.x}: the line must lie inside the room (x in ({-half}, {half}))")
    width = args.bin if args.bin is not None else env_config.agent.side_speed * env_config.dt
    log = run_episodes(policy, scenario, env_config, args.episodes, seed=args.seed, trajectories=args.episodes)
    records = {r["episode"]: r for r in log.records}
    crossings = [crossing(t, args.agent, args.x) for t in log.trajectories]
    print(
        f"{run_dir}: {args.episodes} set-spawn episodes of {log.scenario}, agent {args.agent} crossing "
        f"x = {args.x} m, bands of {width:.3f} m, seed {args.seed}"
    )
    print(crossing_table(crossings, [records[t.episode] for t in log.trajectories], args.agent, width))


if __name__ == "__main__":
    main()
