"""Whole-loop training throughput: collection and updates at the paper's network size.

    python benchmarks/train_throughput.py [--scenario s2_1] [--envs 64] [--iterations 4]
        [--curiosity on] [--precision auto]

MA-POCA with 3 x 256 actor and critic, 3 epochs, ML-Agents' minibatching; prints agent-steps/s
(live agent decisions, ML-Agents' step unit), env-steps/s, the collection / update split and
the process's peak memory.
"""

from __future__ import annotations

import argparse
import resource
import time

import torch

from inducenav.models.layers import PRECISIONS
from inducenav.sim import SimConfig
from inducenav.training.config import algo_config, curiosity_config, model_config
from inducenav.training.trainer import POCATrainer


class Timer:
    """A logger that keeps the per-iteration timings the trainer reports."""

    def __init__(self) -> None:
        self.rows: list[dict[str, float]] = []
        self._row: dict[str, float] = {}

    def log_scalar(self, name: str, value: float, step: int) -> None:
        key = name.split("/", 1)[1]
        self._row[key] = value
        if key == "counters/agent_steps":
            self.rows.append(self._row)
            self._row = {}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="s2_1")
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--iterations", type=int, default=4)
    parser.add_argument("--curiosity", default="on", choices=["on", "off"])
    parser.add_argument("--frames-per-batch", type=int, default=2048)
    parser.add_argument("--minibatch", type=int, default=256)
    parser.add_argument("--precision", default="auto", choices=PRECISIONS)
    args = parser.parse_args()
    timer = Timer()
    trainer = POCATrainer(
        args.scenario,
        SimConfig.default(spawn="random"),
        algo_config(frames_per_batch=args.frames_per_batch, minibatch_size=args.minibatch),
        model_config(precision=args.precision),
        curiosity_config(args.curiosity),
        num_envs=args.envs,
        seed=0,
        loggers=[timer],
    )
    total = args.frames_per_batch * (args.iterations + 1)
    start = time.perf_counter()
    trainer.fit(total, progress=False)
    wall = time.perf_counter() - start
    rows = timer.rows[1:]  # the first iteration warms up
    collect = sum(r["time/collect_s"] for r in rows)
    update = sum(r["time/update_s"] for r in rows)
    frames = args.frames_per_batch * len(rows)
    agent_steps = rows[-1]["counters/agent_steps"] - timer.rows[0]["counters/agent_steps"]
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(
        f"scenario {args.scenario}, {args.envs} envs, 3 x 256 networks, 3 epochs, curiosity {args.curiosity}, "
        f"precision {trainer.precision}, torch threads {torch.get_num_threads()}"
    )
    print(f"{'agent-steps/s':>14} | {'env-steps/s':>11} | {'collect s/it':>12} | {'update s/it':>11} | {'peak MB':>8}")
    print(f"{'-' * 14}-+-{'-' * 11}-+-{'-' * 12}-+-{'-' * 11}-+-{'-' * 8}")
    print(
        f"{agent_steps / (collect + update):>14,.0f} | {frames / (collect + update):>11,.0f} | "
        f"{collect / len(rows):>12.2f} | {update / len(rows):>11.2f} | {peak_mb:>8,.0f}"
    )
    print(f"(wall {wall:.1f} s for {args.iterations + 1} iterations including the warm-up)")


if __name__ == "__main__":
    main()
