"""Env throughput through TorchRL: inducenav's `InduceNavEnv` beside VMAS's `navigation`.

    python benchmarks/env_throughput.py [--envs 16 128 1024] [--steps 200]

Both run `env.rollout(steps, policy, break_when_any_done=False)` with a policy that plays
actions drawn beforehand (never `rand_action`, which would time the sampler). inducenav runs
`s2_1` (5 agents, 15 rays); VMAS runs `navigation` with 5 agents and 15 lidar rays, when the
optional `bench` extra is installed (`pip install -e ".[bench]"`).
"""

from __future__ import annotations

import argparse
import importlib.util
import time

import torch

from inducenav.envs import InduceNavEnv


def replay_policy(actions: torch.Tensor, key):
    """Plays `actions[t % T]` at step t."""
    state = {"t": 0}

    def policy(td):
        td.set(key, actions[state["t"] % actions.shape[0]])
        state["t"] += 1
        return td

    return policy


def time_rollout(env, policy, steps: int, num_envs: int) -> float:
    env.rollout(10, policy, break_when_any_done=False)  # warm up
    start = time.perf_counter()
    env.rollout(steps, policy, break_when_any_done=False)
    return steps * num_envs / (time.perf_counter() - start)


def inducenav_rate(num_envs: int, steps: int, scenario: str = "s2_1") -> float:
    env = InduceNavEnv(scenario, num_envs=num_envs, seed=0)
    g = torch.Generator().manual_seed(0)
    actions = (torch.rand(64, num_envs, env.n_agents, 3, generator=g) * torch.tensor([5, 3, 2])).long()
    return time_rollout(env, replay_policy(actions, ("agents", "action")), steps, num_envs)


def vmas_rate(num_envs: int, steps: int) -> float:
    from torchrl.envs import VmasEnv

    env = VmasEnv("navigation", num_envs=num_envs, n_agents=5, lidar_range=5.0, seed=0, device="cpu")
    group = next(iter(env.group_map))
    spec = env.full_action_spec[group, "action"]
    g = torch.Generator().manual_seed(0)
    low, high = spec.space.low, spec.space.high
    actions = low + (high - low) * torch.rand((64, *spec.shape), generator=g)
    return time_rollout(env, replay_policy(actions, (group, "action")), steps, num_envs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--envs", type=int, nargs="+", default=[16, 128, 1024])
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    has_vmas = importlib.util.find_spec("vmas") is not None
    torch.set_num_threads(torch.get_num_threads())
    print(f"env-steps/s through TorchRL rollout, {args.steps} steps, torch threads {torch.get_num_threads()}")
    print(f"{'envs':>6} | {'inducenav s2_1':>14} | {'VMAS navigation':>15} | {'ratio':>6}")
    print(f"{'-' * 6}-+-{'-' * 14}-+-{'-' * 15}-+-{'-' * 6}")
    for n in args.envs:
        ours = inducenav_rate(n, args.steps)
        if has_vmas:
            theirs = vmas_rate(n, args.steps)
            print(f"{n:>6} | {ours:>14,.0f} | {theirs:>15,.0f} | {ours / theirs:>5.2f}x")
        else:
            print(f"{n:>6} | {ours:>14,.0f} | {'(not installed)':>15} | {'-':>6}")


if __name__ == "__main__":
    main()
