"""Evaluation throughput: 1,000 test episodes with a freshly initialised paper-size policy.

    python benchmarks/eval_throughput.py [--scenarios s3 s2_1] [--episodes 1000] [--num-envs 250] [--threads N]

Builds `POCATrainer` with the default configs (`conf/algo/poca.yaml`, `conf/model/default.yaml`:
3 x 256 actor with the HyperNetwork) and runs `inducenav.evaluation.evaluate` on the set spawn,
stochastic actions, writing everything (`episodes.csv`, `metrics.json`, figures, GIF) to a
temporary folder. Prints the time of the episodes alone and of the whole evaluation.
Target: 1,000 episodes in under 60 s.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import torch

from inducenav.evaluation import evaluate
from inducenav.sim import SimConfig
from inducenav.training.config import algo_config, curiosity_config, model_config
from inducenav.training.trainer import POCATrainer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenarios", nargs="+", default=["s3", "s2_1"])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--num-envs", type=int, default=None, help="default: evaluate's (250)")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads during the episodes (default 1)")
    args = parser.parse_args()
    print(f"torch threads: {args.threads} (of {torch.get_num_threads()}), episodes: {args.episodes}")
    print("| scenario | agents | envs | batched steps | episodes (s) | total with files (s) | env-steps/s |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for scenario in args.scenarios:
        config = SimConfig.default(spawn="set")
        trainer = POCATrainer(scenario, config, algo_config(), model_config(), curiosity_config(), num_envs=16, seed=0)
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            m = evaluate(
                trainer.policy,
                scenario,
                config,
                out,
                episodes=args.episodes,
                num_envs=args.num_envs,
                threads=args.threads,
            )
            total = time.perf_counter() - start
        env_steps = m["num_envs"] * m["batched_steps"]
        print(
            f"| {scenario} | {m['n_agents']} | {m['num_envs']} | {m['batched_steps']} | {m['rollout_time_s']:.1f} | "
            f"{total:.1f} | {env_steps / m['rollout_time_s']:,.0f} |"
        )


if __name__ == "__main__":
    main()
