"""How far do MA-POCA's updates move a working policy? Continue a run on the set spawn and watch.

    python benchmarks/policy_drift.py RUN_OR_CHECKPOINT [--iterations 40] [--episodes 200] [algo.KEY=VALUE ...]

Loads a run's (or checkpoint's) learner (actor, critic, optimiser), trains it for `--iterations`
more iterations on its scenario's set spawn exactly as the training loop does (with the given
`algo.*` values in place of the run's, and no critic warm-up), and prints per iteration the
approximate KL between the collecting policy and the updated one (mean over the iteration's
minibatches, each measured before its step), how many of the iteration's steps moved the actor,
the policy's entropy and the training episodes' success; then tests the result on `--episodes`
set-spawn episodes (sampled actions, the protocol's test seed). First it takes one collected batch
and prints the KL after each of the first iteration's steps, the actor's gradient size beside it.
Meant for a run whose critic has learned the actor's returns (e.g. one trained with
`algo.critic_warmup_frames` covering the whole run): does reinforcement learning keep what works?
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import tempfile

import torch

from inducenav.evaluation import evaluate
from inducenav.evaluation.cli import parse_bool
from inducenav.experiment import TEST_SEED_OFFSET, load_trainer


class Rows:
    """A logger that keeps each iteration's scalars."""

    def __init__(self) -> None:
        self.rows: dict[int, dict[str, float]] = {}

    def log_scalar(self, name: str, value: float, step: int) -> None:
        self.rows.setdefault(step, {})[name.split("/", 1)[1]] = value


def algo_overrides(items: list[str]) -> dict:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.startswith("algo."):
            raise SystemExit(f"{item!r}: overrides are algo.KEY=VALUE")
        out[key.removeprefix("algo.")] = value
    return out


def first_iteration_steps(trainer, env_config, seed: int) -> list[tuple[int, float, float]]:
    """(step, KL before the step, actor gradient RMS) for each step of one iteration on a fresh batch,
    on a copy of the learner's state that is restored afterwards."""
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
    from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement

    states = {name: {k: v.clone() for k, v in m.state_dict().items()} for name, m in trainer.modules().items()}
    optimizer_state = copy.deepcopy(trainer.optimizer.state_dict())  # Adam updates its state in place
    algo = trainer.algo
    trainer.apply_schedules(trainer.schedules(algo.frames_per_batch), 0)  # a stage's first values, as `fit` sets
    env = trainer.make_env(env_config, seed=seed)
    collector = Collector(
        env,
        trainer.policy,
        frames_per_batch=algo.frames_per_batch,
        total_frames=-1,
        auto_register_policy_transforms=False,
    )
    batch = next(iter(collector))
    collector.shutdown()
    trainer.prepare_batch(batch)
    buffer = TensorDictReplayBuffer(
        storage=LazyTensorStorage(algo.frames_per_batch),
        sampler=SamplerWithoutReplacement(drop_last=True),
        batch_size=algo.minibatch_size,
    )
    buffer.extend(batch.reshape(-1))
    rows = []
    actor_params = list(trainer.actor_network.parameters())
    for _epoch in range(algo.num_epochs):
        for minibatch in buffer:
            losses = trainer.loss(minibatch)
            total = sum(v for k, v in losses.items() if k.startswith("loss_"))
            trainer.optimizer.zero_grad(set_to_none=True)
            total.backward()
            grad = torch.cat([p.grad.flatten() for p in actor_params if p.grad is not None])
            rows.append((len(rows) + 1, float(losses["kl_approx"]), float(grad.pow(2).mean().sqrt())))
            trainer.optimizer.step()
    for name, module in trainer.modules().items():
        module.load_state_dict(states[name])
    trainer.optimizer.load_state_dict(optimizer_state)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run")
    parser.add_argument("--iterations", type=int, default=40)
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=5, help="seeds the training environments")
    parser.add_argument("overrides", nargs="*", help="algo.KEY=VALUE in place of the run's")
    args = parser.parse_intermixed_args()  # overrides may follow the options
    trainer, objs, run_dir = load_trainer(args.run)
    fields = {f.name: f.type for f in dataclasses.fields(trainer.algo)}
    changes = {}
    for key, value in algo_overrides(args.overrides).items():
        if key not in fields:
            raise SystemExit(f"algo.{key}: not an algorithm key; one of {sorted(fields)}")
        current = getattr(trainer.algo, key)
        try:  # bool("false") is True: booleans go through the CLI's parser
            changes[key] = parse_bool(value) if isinstance(current, bool) else type(current)(value)
        except ValueError as err:
            raise SystemExit(f"algo.{key}={value!r}: {err}") from None
    trainer.algo = dataclasses.replace(trainer.algo, critic_warmup_frames=0, **changes)
    trainer.algo.validate(trainer.num_envs)
    set_spawn = objs["env"].replace(spawn="set")
    torch.manual_seed(args.seed)

    print(
        f"{run_dir}, algo changes {changes or 'none'}; the first iteration, step by step (learning rate "
        f"{trainer.algo.learning_rate:g}, no KL limit):"
    )
    print("| step | approximate KL before it | actor gradient RMS |")
    print("|---:|---:|---:|")
    for step, kl, grad in first_iteration_steps(trainer, set_spawn, args.seed):
        if step <= 4 or step % 4 == 0:
            print(f"| {step} | {kl:.4f} | {grad:.1e} |")

    rows = Rows()
    trainer.loggers = [rows]
    trainer.fit(args.iterations * trainer.algo.frames_per_batch, env_config=set_spawn, progress=False)
    print("\n| iteration | approximate KL | actor steps | entropy | training episodes ended | their success |")
    print("|---:|---:|---:|---:|---:|---:|")
    for i, (_, r) in enumerate(sorted(rows.rows.items()), start=1):
        ended = r.get("episode/count", 0.0)
        success = f"{100 * r['episode/success_rate']:.0f}%" if ended else ""
        print(
            f"| {i} | {r['loss/kl_approx']:.4f} | {r['loss/actor_steps']:.0f} | {r['loss/entropy']:.3f} | "
            f"{ended:.0f} | {success} |"
        )
    with tempfile.TemporaryDirectory() as tmp:
        metrics = evaluate(
            trainer.policy,
            objs["scenario"],
            set_spawn,
            tmp,
            episodes=args.episodes,
            seed=trainer.seed + TEST_SEED_OFFSET,
        )
    s, t = metrics["success_rate"], metrics["convergence_time"]
    print(
        f"\nafter {args.iterations} iterations: {100 * s['mean']:.1f}% "
        f"[{100 * s['ci_low']:.1f}, {100 * s['ci_high']:.1f}] of {args.episodes} set-spawn episodes converge, "
        f"in {t['mean']:.2f} s"
    )


if __name__ == "__main__":
    main()
