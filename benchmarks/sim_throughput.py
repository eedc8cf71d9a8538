"""Simulator throughput: env-steps/s and agent-steps/s with random actions, one process.

    python benchmarks/sim_throughput.py [--scenario s2_1] [--envs 1 16 128 1024] [--seconds 3]

Actions are drawn beforehand so the table measures the simulator, not the sampler.
Finished episodes are reset in place (partial resets), as a collector would.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from inducenav.sim import ACTION_NVEC, SimConfig, World


def measure(scenario: str, num_envs: int, seconds: float, spawn: str, seed: int = 0) -> float:
    world = World(scenario, SimConfig.default(spawn=spawn), num_envs=num_envs, seed=seed)
    rng = np.random.default_rng(seed)
    pool = np.stack([rng.integers(0, n, size=(64, num_envs, world.n_agents)) for n in ACTION_NVEC], axis=-1)
    for i in range(10):  # warm up
        result = world.step(pool[i])
        ended = result.terminated | result.truncated
        if ended.any():
            world.reset(ended)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for i in range(64):
            result = world.step(pool[i])
            ended = result.terminated | result.truncated
            if ended.any():
                world.reset(ended)
        steps += 64
    return steps * num_envs / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="s2_1")
    parser.add_argument("--envs", type=int, nargs="+", default=[1, 16, 128, 1024])
    parser.add_argument("--seconds", type=float, default=3.0)
    parser.add_argument("--spawn", default="set", choices=["set", "random"])
    args = parser.parse_args()
    n_agents = World(args.scenario).n_agents
    print(f"scenario {args.scenario}, {n_agents} agents, spawn {args.spawn}, random actions")
    print(f"{'envs':>6} | {'env-steps/s':>12} | {'agent-steps/s':>13}")
    print(f"{'-' * 6}-+-{'-' * 12}-+-{'-' * 13}")
    for n in args.envs:
        rate = measure(args.scenario, n, args.seconds, args.spawn)
        print(f"{n:>6} | {rate:>12,.0f} | {rate * n_agents:>13,.0f}")


if __name__ == "__main__":
    main()
