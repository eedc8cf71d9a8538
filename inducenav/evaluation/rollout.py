"""Batched test episodes: a policy on `InduceNavEnv`, the env's per-episode statistics collected.

`run_episodes` steps `num_envs` environments together with partial auto-reset until exactly
`episodes` episodes have ended, and returns their statistics as flat records (one dict per
episode, the columns of `episodes.csv`) plus, for a few of them, the per-step positions and the
inducement events that the trajectory figure draws.

Which episodes are kept: environment `e` contributes a quota fixed in advance
(`episodes // num_envs`, one more for the first `episodes % num_envs` environments) and its
episodes beyond the quota are discarded. Stopping at the first `episodes` finished episodes
instead would over-sample short ones (episodes that end early because every agent crashed);
a fixed quota per environment keeps every kept episode an ordinary draw. Records are numbered
in the order the episodes ended (finish step, then environment index).
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from inducenav.envs.torchrl_env import AGENT_EPISODE_KEYS, EPISODE_KEYS, InduceNavEnv
from inducenav.sim import SimConfig

Policy = Callable[[TensorDictBase], TensorDictBase]

#: Default number of environments stepped together.
DEFAULT_NUM_ENVS = 250


def record_columns(n_agents: int) -> list[str]:
    """The columns of a record (and of `episodes.csv`), in order."""
    cols = ["episode", *EPISODE_KEYS]
    for key in AGENT_EPISODE_KEYS:
        cols += [f"{key}_{i}" for i in range(n_agents)]
    return cols


@dataclasses.dataclass
class Trajectory:
    """One recorded episode: positions after reset and after every step, and its inducement events."""

    episode: int  # the record's `episode` index
    positions: np.ndarray  # [T + 1, N, 2] (metres); row 0 is the spawn
    alive: np.ndarray  # [T + 1, N]
    #: (row of `positions` where the event started, inducer index, recipient indices)
    events: list[tuple[int, int, tuple[int, ...]]]
    goals: np.ndarray  # [N, 2]


@dataclasses.dataclass
class EpisodeLog:
    """What `run_episodes` returns."""

    records: list[dict[str, Any]]
    trajectories: list[Trajectory]
    n_agents: int
    scenario: str
    situation: str  # the paper's situation the layout stands for (`Scenario.situation`)
    num_envs: int
    steps: int  # batched steps taken
    wall_time_s: float


@contextlib.contextmanager
def torch_threads(threads: int | None) -> Iterator[None]:
    """Run with `threads` torch CPU threads (None: as set), restoring the previous number after.

    Evaluation defaults to one: the policy's matrices (a few thousand agents x 256 units) gain
    little from intra-op threads, and on a shared 2-core machine two threads slowed 1,000
    episodes from about 26 s to as much as 130 s when other processes competed for the cores.
    """
    before = torch.get_num_threads()
    if threads is not None and threads != before:
        torch.set_num_threads(int(threads))
    try:
        yield
    finally:
        if torch.get_num_threads() != before:
            torch.set_num_threads(before)


def _quota(episodes: int, num_envs: int) -> np.ndarray:
    q = np.full(num_envs, episodes // num_envs, dtype=np.int64)
    q[: episodes % num_envs] += 1
    return q


def run_episodes(
    policy: Policy,
    scenario: Any,
    env_config: SimConfig,
    episodes: int,
    *,
    num_envs: int | None = None,
    deterministic: bool = False,
    seed: int = 0,
    trajectories: int = 20,
    threads: int | None = 1,
    env: InduceNavEnv | None = None,
    device: torch.device | str | None = None,
) -> EpisodeLog:
    """Run `policy` for exactly `episodes` episodes of `scenario` and collect their statistics.

    `policy` is any callable TensorDict -> TensorDict that writes `("agents", "action")` (a
    TorchRL actor or a scripted function). Actions are sampled (`ExplorationType.RANDOM`, the
    paper's inference) unless `deterministic`, which takes each branch's most likely choice.
    `seed` seeds the spawn generator and torch's CPU generator for the sampling (inside
    `torch.random.fork_rng`, so the caller's random state is left as it was). `threads` torch
    threads are used meanwhile (see `torch_threads`; None leaves torch's setting).
    `env`: step this environment (built by the caller from `scenario` and `env_config`, with
    `num_envs` environments) instead of a new one, for a policy that reads its world, such as
    `inducenav.evaluation.scripted.InducingTarget`; its spawn generator is reseeded with `seed`.
    The first `trajectories` episodes in (episode of the environment, environment) order also
    keep their per-step positions, alive flags and inducement events.
    `device`: where the environment's tensors live, the policy's device (default: the CPU, or `env`'s);
    on a GPU the sampling draws from that device's generator, seeded and forked as the CPU's.
    """
    import time

    if episodes < 1:
        raise ValueError(f"episodes={episodes!r} must be >= 1")
    if env is not None:
        num_envs = int(env.batch_size[0])
        if num_envs > episodes:
            raise ValueError(f"env has {num_envs} environments, more than episodes={episodes!r}")
    num_envs = min(episodes, num_envs or DEFAULT_NUM_ENVS)
    if num_envs < 1:
        raise ValueError(f"num_envs={num_envs!r} must be >= 1")
    start = time.perf_counter()
    if env is None:
        env = InduceNavEnv(scenario, env_config, num_envs=num_envs, seed=seed, device=device or "cpu")
    else:
        env.world.seed(seed)
    rng_devices = [env.device] if env.device.type == "cuda" else []
    world = env.world
    N = env.n_agents
    quota = _quota(episodes, num_envs)
    done_count = np.zeros(num_envs, dtype=np.int64)  # episodes ended so far per environment

    # Trajectory slots: episode k of environment e is slot k * num_envs + e.
    n_traj = min(int(trajectories), episodes)
    tracked: dict[int, dict[str, Any]] = {}  # env -> the recording under way

    def start_tracking(e: int) -> None:
        k = int(done_count[e])
        if k < quota[e] and k * num_envs + e < n_traj:
            tracked[e] = {
                "slot": k * num_envs + e,
                "pos": [world.pos[e].copy()],
                "alive": [world.alive[e].copy()],
                "events": [],
                "goals": world.goal[e].copy(),
                "prev_events": world.inducer_events[e].copy(),
            }

    rows: list[tuple[int, int, int, dict[str, Any]]] = []  # (finish step, env, slot, record)
    finished_traj: dict[int, Trajectory] = {}  # slot -> trajectory (episode index set later)
    exploration = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    step = 0
    with (
        torch_threads(threads),
        torch.random.fork_rng(devices=rng_devices),
        torch.no_grad(),
        set_exploration_type(exploration),
    ):
        torch.manual_seed(seed)  # sampled actions are reproducible; the caller's RNG is untouched
        td = env.reset()
        for e in range(num_envs):
            start_tracking(e)
        while (done_count < quota).any():
            td = policy(td)
            td = env.step(td)
            step += 1
            nxt = td.get("next")
            for e, rec in tracked.items():
                rec["pos"].append(world.pos[e].copy())
                rec["alive"].append(world.alive[e].copy())
                started = np.flatnonzero(world.inducer_events[e] > rec["prev_events"])
                for i in started:
                    recipients = tuple(int(j) for j in np.flatnonzero(world.event_recipients[e, i]))
                    rec["events"].append((len(rec["pos"]) - 2, int(i), recipients))
                rec["prev_events"] = world.inducer_events[e].copy()
            done = nxt.get("done").reshape(num_envs).cpu().numpy()
            if done.any():
                ended = np.flatnonzero(done)
                keep = ended[done_count[ended] < quota[ended]]
                if keep.size:
                    ep = {k: nxt.get(("episode", k))[keep].cpu().numpy() for k in EPISODE_KEYS}
                    ag = {k: nxt.get(("agents", "episode", k))[keep].cpu().numpy() for k in AGENT_EPISODE_KEYS}
                    for j, e in enumerate(keep):
                        record: dict[str, Any] = {k: _py(ep[k][j]) for k in EPISODE_KEYS}
                        for k in AGENT_EPISODE_KEYS:
                            for i in range(N):
                                record[f"{k}_{i}"] = _py(ag[k][j, i])
                        slot = int(done_count[e]) * num_envs + int(e)
                        rows.append((step, int(e), slot, record))
                for e in ended:
                    rec = tracked.pop(int(e), None)
                    if rec is not None:
                        finished_traj[rec["slot"]] = Trajectory(
                            episode=-1,
                            positions=np.stack(rec["pos"]),
                            alive=np.stack(rec["alive"]),
                            events=rec["events"],
                            goals=rec["goals"],
                        )
                done_count[ended] += 1
                if not (done_count < quota).any():
                    break
                td = env.maybe_reset(step_mdp(td, exclude_action=True))
                for e in ended:
                    start_tracking(int(e))
            else:
                td = step_mdp(td, exclude_action=True)
    rows.sort(key=lambda r: (r[0], r[1]))
    records, trajs = [], []
    for index, (_, _, slot, record) in enumerate(rows):
        records.append({"episode": index, **record})
        if slot in finished_traj:
            t = finished_traj[slot]
            t.episode = index
            trajs.append(t)
    trajs.sort(key=lambda t: t.episode)
    assert len(records) == episodes, (len(records), episodes)
    return EpisodeLog(
        records=records,
        trajectories=trajs,
        n_agents=N,
        scenario=world.scenario.name,
        situation=world.scenario.situation,
        num_envs=num_envs,
        steps=step,
        wall_time_s=time.perf_counter() - start,
    )


def _py(value: Any) -> Any:
    """A NumPy scalar as a plain Python bool, int or float (float32 widened exactly)."""
    if isinstance(value, np.bool_ | bool):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    return float(value)
