"""Which way does MA-POCA push a working S3 policy? Its advantages on that policy's own episodes.

    python benchmarks/s3_advantages.py RUN_OR_CHECKPOINT [--envs 64] [--seed 5]

Loads a run's (or checkpoint's) actor and critic, collects one full-length set-spawn episode in
each of `--envs` environments with the actor, and computes the POCA advantages exactly as the
training loop does (lambda-returns against each agent's counterfactual baseline, normalised over
the batch's live agent-steps). It prints their mean over agent-steps grouped by what the agent
was doing: the target's moves in the doorway (x from -1.5 to 2.5 m, forward or not), the
blockers' moves while they are called (inducees) and while they are not. A group whose mean is
clearly negative is being made less likely by the policy update. Meant for a run whose critic
has learned the actor's returns, such as one trained with `algo.critic_warmup_frames` covering
the whole run (the actor frozen).
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from inducenav.experiment import load_trainer
from inducenav.objectives.advantage import ADVANTAGE_KEY

FORWARD, BACKWARD = 1, 2


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run")
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args()
    trainer, objs, run_dir = load_trainer(args.run)
    env = trainer.make_env(objs["env"].replace(spawn="set"), num_envs=args.envs, seed=args.seed)
    xs: list[np.ndarray] = []

    def acting(td):  # the policy, noting every agent's x before it acts
        xs.append(env.world.pos[:, :, 0].copy())
        return trainer.policy(td)

    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        batch = env.rollout(env.world.max_steps, acting, break_when_any_done=False)
        trainer.advantage(batch)
    x = torch.from_numpy(np.stack(xs, axis=1))  # [E, T, N]
    success = batch.get(("next", "episode", "success"))[:, -1].float().mean().item()
    advantage = batch.get(ADVANTAGE_KEY).squeeze(-1)  # [E, T, N]
    alive = batch.get(("agents", "alive")).squeeze(-1)
    action = batch.get(("agents", "action"))
    status = batch.get(("agents", "observation", "status"))  # on goal, inducer, inducee
    rows = []

    def group(name: str, mask: torch.Tensor) -> None:
        mask = mask & alive
        n = int(mask.sum())
        mean = float(advantage[mask].mean()) if n else float("nan")
        sem = float(advantage[mask].std() / np.sqrt(n)) if n > 1 else float("nan")
        rows.append((name, n, mean, sem))

    linear = action[..., 0]
    inducee = status[..., 2] > 0.5
    inducer = status[..., 1] > 0.5
    target, blockers = torch.zeros_like(alive), torch.zeros_like(alive)
    target[..., 0] = True
    blockers[..., 1:] = True
    doorway = (x > -1.5) & (x < 2.5)
    group("target in the doorway, forward", target & doorway & (linear == FORWARD))
    group("target in the doorway, any other move", target & doorway & (linear != FORWARD))
    group("target while its call is on, forward", target & inducer & (linear == FORWARD))
    group("target while its call is on, any other move", target & inducer & (linear != FORWARD))
    group("target, all", target)
    group("blockers while called, backing away", blockers & inducee & (linear == BACKWARD))
    group("blockers while called, any other move", blockers & inducee & (linear != BACKWARD))
    group("blockers not called, no move", blockers & ~inducee & (linear == 0))
    group("blockers not called, moving", blockers & ~inducee & (linear != 0))
    voice = action[..., 2] == 1
    group("target pressing the voice reminder", target & voice)
    group("blockers pressing the voice reminder", blockers & voice)
    group("blockers not pressing it", blockers & ~voice)
    print(f"{run_dir}: {args.envs} set-spawn episodes, success {100 * success:.1f}%")
    print("| agent-steps | n | mean normalised advantage | standard error |")
    print("|---|---:|---:|---:|")
    for name, n, mean, sem in rows:
        print(f"| {name} | {n} | {mean:+.3f} | {sem:.3f} |")


if __name__ == "__main__":
    main()
