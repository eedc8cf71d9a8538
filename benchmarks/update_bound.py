"""How fast the training loop could be on this machine: the update's matrix products, timed alone.

    python benchmarks/update_bound.py [--scenario s2_1] [--envs 64] [--precision auto] [--repeats 5]
                                      [--profile 12]

Why: the issue's speed target is 15,000 agent-steps/s of the whole loop at the paper's sizes, and
`train_throughput.py` measures far less. This asks whether any implementation of the same update could
reach it here. It runs the trainer of `train_throughput.py` (3 x 256 networks, 3 epochs, curiosity on,
2,048 env-steps per update, 256 per minibatch), records every matrix product (`mm`, `addmm`, `bmm`,
`baddbmm`, forward and backward) of one update iteration with a `TorchDispatchMode`, then replays each
distinct product alone on fresh tensors of the same shapes and strides, best of `--repeats`. Their sum
is what the update's matrix products alone cost on this machine, with no elementwise work, no
optimiser, no Python: a lower bound on the update's time for these FLOPs. Added to the measured
collection time it bounds the whole loop's agent-steps/s from above.

`--profile ROWS` plays one more update under `torch.profiler` and prints where its CPU time goes: the
matrix products' share, then the ROWS costliest other operators (what a faster implementation could
still remove).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import torch
from torch.profiler import ProfilerActivity, profile
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils.flop_counter import FlopCounterMode

from inducenav.models.layers import PRECISIONS
from inducenav.sim import SimConfig
from inducenav.training.config import algo_config, curiosity_config, model_config
from inducenav.training.trainer import POCATrainer

TARGET_AGENT_STEPS_PER_S = 15_000  # issue 4's speed target
MATMULS = {
    torch.ops.aten.mm.default,
    torch.ops.aten.addmm.default,
    torch.ops.aten.bmm.default,
    torch.ops.aten.baddbmm.default,
}

PROFILED_MATMULS = {f"aten::{op.__name__.split('.')[0]}" for op in MATMULS}  # their names in a profile

Signature = tuple[str, tuple[tuple[tuple[int, ...], tuple[int, ...], str], ...], tuple[tuple[str, float], ...]]


class MatmulRecorder(TorchDispatchMode):
    """Counts every matrix product by (op, each tensor argument's sizes, strides and dtype, scalar kwargs)."""

    def __init__(self) -> None:
        super().__init__()
        self.calls: Counter[Signature] = Counter()

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        if func in MATMULS:
            tensors = tuple((tuple(a.shape), tuple(a.stride()), str(a.dtype)) for a in args if torch.is_tensor(a))
            scalars = tuple(sorted((k, float(v)) for k, v in kwargs.items() if isinstance(v, (int, float))))
            self.calls[(func.__name__, tensors, scalars)] += 1
        return func(*args, **kwargs)


def replay_seconds(signature: Signature, repeats: int) -> float:
    """Best-of-`repeats` wall time of one product with this signature, on fresh random tensors."""
    name, tensors, scalars = signature
    op = getattr(torch.ops.aten, name.split(".")[0]).default
    args = []
    for shape, stride, dtype in tensors:
        storage = 1 + sum((s - 1) * st for s, st in zip(shape, stride, strict=True)) if all(shape) else 0
        base = torch.randn(storage, dtype=getattr(torch, dtype.removeprefix("torch.")))
        args.append(base.as_strided(shape, stride))
    kwargs = dict(scalars)
    op(*args, **kwargs)  # warm-up
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        op(*args, **kwargs)
        best = min(best, time.perf_counter() - start)
    return best


def self_cpu_seconds(averages) -> list[tuple[str, float]]:
    """Each operator's own CPU seconds in a profile (`key_averages()`), costliest first; they sum to the whole."""
    rows = [(event.key, event.self_cpu_time_total / 1e6) for event in averages if event.self_cpu_time_total > 0]
    return sorted(rows, key=lambda row: -row[1])


def peak_gflops(dtype: torch.dtype, size: int = 4096, repeats: int = 3) -> float:
    """This machine's rate on one large square product (the best case for a GEMM library)."""
    a, b = torch.randn(size, size, dtype=dtype), torch.randn(size, size, dtype=dtype)
    a @ b
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - start)
    return 2 * size**3 / best / 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="s2_1")
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--precision", default="auto", choices=PRECISIONS)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--profile", type=int, default=0, metavar="ROWS", help="profile one more update, print ROWS operators"
    )
    args = parser.parse_args()
    frames_per_batch = 2048
    trainer = POCATrainer(
        args.scenario,
        SimConfig.default(spawn="random"),
        algo_config(frames_per_batch=frames_per_batch, minibatch_size=256),
        model_config(precision=args.precision),
        curiosity_config("on"),
        num_envs=args.envs,
        seed=0,
    )

    # Three iterations: the first warms up, the second's update is timed, the third's is recorded
    # (the dispatch modes slow it down, so its own time is not used); with --profile a fourth is profiled.
    phases = iter(["warm-up", "timed", "recorded", "profiled"])
    timed: list[tuple[float, int, int]] = []
    profiled: list[list[tuple[str, float]]] = []
    recorder, flops = MatmulRecorder(), FlopCounterMode(display=False)
    update = trainer._update

    def instrumented(batch, buffer, iteration, ended=None):
        phase = next(phases)
        if phase == "recorded":
            with flops, recorder:
                return update(batch, buffer, iteration, ended)
        if phase == "profiled":
            with profile(activities=[ProfilerActivity.CPU]) as prof:
                metrics = update(batch, buffer, iteration, ended)
            profiled.append(self_cpu_seconds(prof.key_averages()))
            return metrics
        start = time.perf_counter()
        metrics = update(batch, buffer, iteration, ended)
        alive = batch.get(("agents", "alive")).squeeze(-1)  # [envs, T, agents]
        timed.append((time.perf_counter() - start, int(alive.sum()), alive.shape[-1]))
        return metrics

    trainer._update = instrumented
    trainer.fit((4 if args.profile else 3) * frames_per_batch, progress=False)
    update_s, agent_steps, n_agents = timed[1]
    collect_s = collection_seconds(trainer, args.envs)

    total_flop = flops.get_total_flops()
    matmul_s = 0.0
    rows = []
    for signature, count in recorder.calls.items():
        seconds = replay_seconds(signature, args.repeats)
        matmul_s += seconds * count
        rows.append((seconds * count, count, signature))
    rows.sort(reverse=True)

    dtype = torch.bfloat16 if trainer.precision == "bfloat16" else torch.float32
    peak = peak_gflops(dtype)
    peak_s = total_flop / 1e9 / peak
    print(
        f"scenario {args.scenario}, {args.envs} envs, 3 x 256 networks, 3 epochs, curiosity on, "
        f"precision {trainer.precision}, torch threads {torch.get_num_threads()}"
    )
    print(f"one iteration: {frames_per_batch} env-steps, {agent_steps:,} agent-steps")
    print()
    rows_out = [
        ("measured: collection + update", collect_s + update_s),
        ("  collection (measured)", None),
        ("  update (measured)", None),
        ("bound: collection + update's products alone", collect_s + matmul_s),
        ("bound: collection + update's FLOPs at peak", collect_s + peak_s),
        ("target (issue 4)", agent_steps / TARGET_AGENT_STEPS_PER_S),
    ]
    parts = {"  collection (measured)": collect_s, "  update (measured)": update_s}
    print(f"{'':<46} | {'seconds':>7} | {'agent-steps/s':>13} | {'env-steps/s':>11}")
    print(f"{'-' * 46}-+-{'-' * 7}-+-{'-' * 13}-+-{'-' * 11}")
    for label, seconds in rows_out:
        if seconds is None:
            print(f"{label:<46} | {parts[label]:>7.2f} |")
        else:
            rate = agent_steps / seconds
            print(f"{label:<46} | {seconds:>7.2f} | {rate:>13,.0f} | {frames_per_batch / seconds:>11,.0f}")
    print(f"(the update's products replayed alone take {matmul_s:.2f} s, at peak rate {peak_s:.2f} s)")
    print(
        f"agent-steps count live agents' decisions: {agent_steps / frames_per_batch:.2f} per env-step in this batch. "
        f"With all {n_agents} alive (the same products: every slot is multiplied, live or not), the bound at peak is "
        f"{n_agents * frames_per_batch / (collect_s + peak_s):,.0f} agent-steps/s"
    )
    print()
    calls = sum(recorder.calls.values())
    print(
        f"the update's matrix products: {total_flop / 1e9:,.1f} GFLOP in {calls:,} calls "
        f"({len(recorder.calls)} distinct), {total_flop / 1e9 / matmul_s:,.1f} GFLOP/s replayed alone, "
        f"{total_flop / 1e9 / update_s:,.1f} GFLOP/s over the measured update; "
        f"peak rate: {peak:,.1f} GFLOP/s on one 4096 x 4096 x 4096 {str(dtype).removeprefix('torch.')} product"
    )
    print("the five costliest products (seconds per iteration, calls, op and shapes):")
    for seconds, count, (name, tensors, _) in rows[:5]:
        shapes = " x ".join("[" + ",".join(map(str, shape)) + "]" for shape, _, _ in tensors)
        print(f"  {seconds:6.3f} s  {count:5d}  {name} {shapes}")
    if profiled:
        print_profile(profiled[0], args.profile)


def print_profile(rows: list[tuple[str, float]], shown: int) -> None:
    """The profiled update's CPU time: the matrix products' share, then the costliest other operators."""
    total = sum(seconds for _, seconds in rows)
    products = sum(seconds for name, seconds in rows if name in PROFILED_MATMULS)
    print()
    print(
        f"one more update under torch.profiler: {total:.2f} s of CPU time (the profiler's own cost included), "
        f"{100 * products / total:.1f}% of it in the matrix products; the costliest other operators:"
    )
    for name, seconds in [row for row in rows if row[0] not in PROFILED_MATMULS][:shown]:
        print(f"  {seconds:6.3f} s  {100 * seconds / total:5.1f}%  {name}")


def collection_seconds(trainer: POCATrainer, num_envs: int) -> float:
    """Seconds to collect one batch with the trained policy (the collector of `fit`, timed alone)."""
    from torchrl.collectors import Collector

    env = trainer.make_env(num_envs=num_envs, seed=1)
    collector = Collector(
        env,
        trainer.policy,
        frames_per_batch=trainer.algo.frames_per_batch,
        total_frames=-1,
        auto_register_policy_transforms=False,
    )
    times = []
    start = time.perf_counter()
    for i, _batch in enumerate(collector):
        times.append(time.perf_counter() - start)
        start = time.perf_counter()
        if i == 2:
            break
    collector.shutdown()
    return min(times[1:])


if __name__ == "__main__":
    main()
