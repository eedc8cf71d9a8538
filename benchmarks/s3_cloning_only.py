"""How far does imitation alone go? The actor trained on the demonstrations only, then tested.

    python benchmarks/s3_cloning_only.py [--updates 1500] [--episodes 1000] [--seeds 0 1 2]
        [--out results/paper-study-imitation/cloning_only.json] [--save runs/cloned] [hydra overrides ...]

Builds the learner as `python -m inducenav +experiment=s3_inducement imitation=s3_scripted`
would (the same networks, demonstrations, demonstration batch size and learning rate), fits the
actor's normaliser to the demonstrations' observations (a training run fits it to the data it
collects), takes `--updates` Adam steps on the cloning loss alone (strength 1; no reinforcement
learning, no critic, no environment interaction) and tests the policy on the set spawn as the
protocol's test does (sampled actions, seed + 1,000,003). Set beside a cloned-and-trained run,
it says how much of that run's result is the demonstrator's. `--save DIR` writes each seed's
cloned learner as a checkpoint (`DIR/seed<N>`, the critic untrained) that `init_from=` starts a
run from: does reinforcement learning keep what cloning taught?
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from torchrl.checkpoint import RunCheckpointer

from inducenav.evaluation import evaluate
from inducenav.experiment import TEST_SEED_OFFSET, build_trainer, seed_everything
from inducenav.models.actor import flatten_observation

CONF = str(Path(__file__).resolve().parents[1] / "conf")


def clone_and_test(overrides: list[str], seed: int, updates: int, episodes: int, save: Path | None = None) -> dict:
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        cfg = compose(config_name="config", overrides=[*overrides, f"seed={seed}"])
    seed_everything(seed)
    start = time.perf_counter()
    trainer, objs = build_trainer(cfg)
    if trainer.demonstrations is None:
        raise SystemExit("imitation is off in this config: add imitation=s3_scripted (or another demonstrator)")
    obs = trainer.demonstrations.samples.get(("agents", "observation"))
    trainer.actor_network.normalizer.update(flatten_observation(obs["rays"], obs["goal"], obs["status"]))
    optimizer = torch.optim.Adam(trainer.actor_network.parameters(), lr=objs["algo"].learning_rate)
    trainer.bc_loss.set_strength(1.0)
    for _ in range(updates):
        out = trainer.bc_loss(trainer.demo_buffer.sample())
        optimizer.zero_grad(set_to_none=True)
        out["loss_bc"].backward()
        optimizer.step()
    trained_s = time.perf_counter() - start
    if save is not None:
        RunCheckpointer(trainer.checkpoint(), directory=save / f"seed{seed}", interval=1).save(1, force=True)
    with tempfile.TemporaryDirectory() as tmp:
        metrics = evaluate(
            trainer.policy,
            objs["scenario"],
            objs["env"].replace(spawn="set"),
            tmp,
            episodes=episodes,
            deterministic=cfg.protocol.deterministic_test,
            seed=seed + TEST_SEED_OFFSET,
            gif=False,
            figures=False,
        )
    keep = (
        "success_rate",
        "convergence_time",
        "collisions_per_50_episodes",
        "voice_reminders_target",
        "inducer_success_rate_target",
    )
    return {
        "seed": seed,
        "final_bc_nll": float(out["bc_nll"]),
        "final_bc_accuracy": float(out["bc_accuracy"]),
        "demonstration_samples": trainer.demonstrations.samples.numel(),
        "train_s": trained_s,
        **{k: metrics[k] for k in keep if k in metrics},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--updates", type=int, default=1500)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--save", type=Path, default=None, help="write each cloned learner's checkpoint here")
    parser.add_argument("overrides", nargs="*", default=["+experiment=s3_inducement", "imitation=s3_scripted"])
    args = parser.parse_args()
    rows = [clone_and_test(args.overrides, s, args.updates, args.episodes, args.save) for s in args.seeds]
    print(f"cloning only, {args.updates} updates, {args.episodes} set-spawn test episodes, overrides {args.overrides}")
    print(
        "| seed | success | convergence time | collisions / 50 ep. | target's reminders / ep. | final NLL | train s |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        sr, ct = r["success_rate"], r["convergence_time"]
        print(
            f"| {r['seed']} | {100 * sr['mean']:.1f}% [{100 * sr['ci_low']:.1f}, {100 * sr['ci_high']:.1f}] "
            f"| {ct['mean']:.2f} s | {r['collisions_per_50_episodes']['mean']:.1f} "
            f"| {r['voice_reminders_target']['mean']:.2f} "
            f"| {r['final_bc_nll']:.3f} | {r['train_s']:.0f} |"
        )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(
            json.dumps({"args": {k: str(v) for k, v in vars(args).items()}, "rows": rows}, indent=2) + "\n"
        )
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
