"""When does an agent call, and what happens then? A run's test episodes, grouped by how often it called.

    python benchmarks/call_timing.py RUN_OR_CHECKPOINT [--episodes 200] [--agent 0] [--seed 0]

Loads a run's policy, runs `--episodes` set-spawn episodes with sampled actions (the protocol's
test, seed `--seed`), keeps every episode's trajectory, and prints one row per number of voice
reminders the `--agent` (default the target) used, over the converged episodes and the others:
when it first called and how far its nearest recipient was, when a recipient of that call first
stood 0.2 m from where it stood at the call, how long the agent stood still (under 0.5 m/s, alive, not yet
on its goal) and when it arrived; then where it crashed, if it did. `episodes.csv` says how often
an agent calls; this says when, which is what tells a policy that waits for its blocker from one
that waits for its own next call, and where, which tells a crash in a doorway from one beside a
blocker.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence

import numpy as np

from inducenav.evaluation.rollout import Trajectory

#: a recipient has moved once it is this far from where it stood at the call (metres)
MOVED = 0.2
#: the agent stands still below this speed (m/s)
STILL = 0.5


@dataclasses.dataclass
class CallTiming:
    """One episode of one agent's calls (times in seconds from the start; None where it did not happen)."""

    calls: int
    first_call: float | None
    recipient_distance: float | None  # to the nearest recipient of the first call, at the call
    recipient_moved: float | None  # when a recipient of the first call first stood MOVED away
    still: float  # time the agent stood still while alive and not yet arrived
    arrival: float | None
    crash: float | None = None  # when it crashed (removed from the world)
    crash_at: tuple[float, float] | None = None  # where it stood the step before
    calls_before_crash: int = 0


def call_timing(trajectory: Trajectory, agent: int, dt: float, arrival: float | None) -> CallTiming:
    """`agent`'s calls in one recorded episode (`dt`: seconds per step; `arrival`: when the agent first
    stood on its goal, None if never, as the episode's record says: `arrived_i`, `arrival_time_i`)."""
    pos = trajectory.positions  # [T + 1, N, 2]
    own = [(row, recipients) for row, inducer, recipients in trajectory.events if inducer == agent]
    arrival_row = round(arrival / dt) if arrival is not None else None
    first_call = distance = moved = None
    if own:
        row, recipients = own[0]
        first_call = row * dt
        if recipients:
            idx = list(recipients)
            distance = float(np.linalg.norm(pos[row, idx] - pos[row, agent], axis=-1).min())
            away = np.linalg.norm(pos[row:, idx] - pos[row, idx], axis=-1).max(axis=1)
            later = np.flatnonzero(away >= MOVED)
            moved = (row + int(later[0])) * dt if later.size else None
    speed = np.linalg.norm(np.diff(pos[:, agent], axis=0), axis=-1) / dt  # [T]
    before = np.arange(speed.size) < (arrival_row if arrival_row is not None else speed.size)
    still = float(((speed < STILL) & trajectory.alive[1:, agent] & before).sum() * dt)
    removed = np.flatnonzero(~trajectory.alive[:, agent])
    if not removed.size:
        return CallTiming(len(own), first_call, distance, moved, still, arrival)
    row = int(removed[0])
    x, y = (float(v) for v in pos[row - 1, agent])
    before_crash = sum(1 for r, _ in own if r < row)
    return CallTiming(len(own), first_call, distance, moved, still, arrival, row * dt, (x, y), before_crash)


def _median(values: Sequence[float | None]) -> str:
    kept = [v for v in values if v is not None]
    return f"{np.median(kept):.2f}" if kept else "-"


def table(timings: Sequence[CallTiming], converged: Sequence[bool]) -> str:
    """A markdown table: one row per (converged or not, number of calls), medians over its episodes
    (arrival over those that reached the goal, counted in "reached its goal")."""
    lines = [
        "| episodes | calls | n | first call (s) | nearest recipient (m) | recipient moved (s) "
        "| stood still (s) | reached its goal | arrived (s) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for ok in (True, False):
        for calls in sorted({t.calls for t in timings}):
            group = [t for t, c in zip(timings, converged, strict=True) if c == ok and t.calls == calls]
            if not group:
                continue
            lines.append(
                f"| {'converged' if ok else 'not converged'} | {calls} | {len(group)} "
                f"| {_median([t.first_call for t in group])} | {_median([t.recipient_distance for t in group])} "
                f"| {_median([t.recipient_moved for t in group])} | {_median([t.still for t in group])} "
                f"| {sum(t.arrival is not None for t in group)} | {_median([t.arrival for t in group])} |"
            )
    return "\n".join(lines)


def crash_table(timings: Sequence[CallTiming], cell: float = 0.5) -> str:
    """A markdown table of where the agent crashed: one row per `cell`-metre square, most crashes first."""
    crashed = [t for t in timings if t.crash_at is not None]
    cells: dict[tuple[float, float], list[CallTiming]] = {}
    for t in crashed:
        x, y = t.crash_at
        cells.setdefault(((np.floor(x / cell) + 0.5) * cell, (np.floor(y / cell) + 0.5) * cell), []).append(t)
    lines = [
        f"| crashed near (x, y), {cell} m squares | n | when (s) | after a call |",
        "|---|---:|---:|---:|",
    ]
    for (x, y), group in sorted(cells.items(), key=lambda item: -len(item[1])):
        after = sum(t.calls_before_crash > 0 for t in group)
        lines.append(f"| ({x:.2f}, {y:.2f}) | {len(group)} | {_median([t.crash for t in group])} | {after} |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder or one of its checkpoints")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--agent", type=int, default=0, help="whose calls (default 0, the target)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    from inducenav.evaluation.rollout import run_episodes
    from inducenav.experiment import load_policy
    from inducenav.sim.scenario import load_scenario

    policy, scenario, env_config, run_dir = load_policy(args.run)
    n_agents = load_scenario(scenario, env_config).n_agents
    if not 0 <= args.agent < n_agents:  # before the episodes are played, not after
        raise SystemExit(f"--agent {args.agent}: the scenario has agents 0-{n_agents - 1}")
    log = run_episodes(policy, scenario, env_config, args.episodes, seed=args.seed, trajectories=args.episodes)
    records = {r["episode"]: r for r in log.records}
    arrival = {e: r[f"arrival_time_{args.agent}"] if r[f"arrived_{args.agent}"] else None for e, r in records.items()}
    timings = [call_timing(t, args.agent, env_config.dt, arrival[t.episode]) for t in log.trajectories]
    print(f"{run_dir}: {args.episodes} set-spawn episodes of {log.scenario}, agent {args.agent}, seed {args.seed}")
    print(table(timings, [bool(records[t.episode]["success"]) for t in log.trajectories]))
    crashes = sum(t.crash is not None for t in timings)
    print(f"\nagent {args.agent} crashed in {crashes} of {len(timings)} episodes")
    if crashes:
        print(crash_table(timings))


if __name__ == "__main__":
    main()
