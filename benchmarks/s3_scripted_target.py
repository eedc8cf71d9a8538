"""Do a trained S3 run's blockers open the door? Its learned blockers with a scripted target.

    python benchmarks/s3_scripted_target.py RUN [RUN ...] [--episodes 200] [--waits 0 0.5 1]
        [--call-distance 6.3] [--scenario s3] [--collision remove] [--probe]
        [--out results/diagnostics/scripted_target.json]

For each run folder (or checkpoint), runs S3's set spawn first with the learned policy for every
agent, then with `inducenav.evaluation.scripted.InducingTarget` as the target (walk straight at
the goal, call 1.3 m before the door, wait, walk on) and the learned policy for the blockers.
If the scripted target gets through where the learned one does not, the blockers have learned to
step aside and what is missing is the target's half. Sampled actions, as in the paper's test.
"Blocker good responses" counts the blockers' inducee successes per episode, to anyone's call
(the blockers also call each other). `--probe` also asks the learned policy, at every decision of
the scripted target's shortest wait after its call, how it would move the target from there.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from inducenav.envs.torchrl_env import InduceNavEnv
from inducenav.evaluation import aggregate, run_episodes
from inducenav.evaluation.scripted import InducingTarget
from inducenav.experiment import load_policy
from inducenav.models.actor import LOGITS_KEY
from inducenav.sim.world import LINEAR_CHOICES


class TargetProbe:
    """The learned policy, also recording the probabilities it gives the target's linear branch
    (none, forward, backward, left, right) at each decision after the target's first call, on
    the path the scripted target takes: would the learned target walk on from there?"""

    def __init__(self, policy, env: InduceNavEnv, horizon: int = 25) -> None:
        self.policy, self.env = policy, env
        self.sums = np.zeros((horizon, LINEAR_CHOICES))
        self.counts = np.zeros(horizon)

    def __call__(self, td):
        td = self.policy(td)
        w = self.env.world
        since = w.steps_since_reminder[:, 0]
        keep = (w.reminders_used[:, 0] == 1) & w.alive[:, 0] & (since < len(self.counts))
        probs = torch.softmax(td.get(LOGITS_KEY)[:, 0, :LINEAR_CHOICES].float(), dim=-1).numpy()
        np.add.at(self.sums, since[keep], probs[keep])
        np.add.at(self.counts, since[keep], 1)
        return td

    def rows(self) -> list[dict[str, float]]:
        names = ("none", "forward", "backward", "left", "right")
        return [
            {"decision_after_call": k, "samples": int(n), **dict(zip(names, (self.sums[k] / n).tolist(), strict=True))}
            for k, n in enumerate(self.counts)
            if n
        ]


def summarise(records: list[dict], n_agents: int) -> dict[str, float]:
    m = aggregate(records, n_agents, bootstrap=1000)
    blockers = range(1, n_agents)
    return {
        "success": m["success_rate"]["mean"],
        "success_low": m["success_rate"]["ci_low"],
        "success_high": m["success_rate"]["ci_high"],
        "convergence_time": m["convergence_time"]["mean"],
        "collisions_per_50": m["collisions_per_50_episodes"]["mean"],
        "target_crash_rate": m["crash_rate_0"]["mean"],
        "target_reminders": m["voice_reminders_target"]["mean"],
        "blocker_responses_that_succeed": float(
            np.mean([sum(r[f"inducee_successes_{i}"] for i in blockers) for r in records])
        ),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="run folders or checkpoints of S3 runs")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--waits", type=float, nargs="+", default=[0.0, 0.5, 1.0], help="seconds after the call")
    parser.add_argument(
        "--call-distance", type=float, default=6.3, help="metres from the goal (6.3: 1.3 m before the door)"
    )
    parser.add_argument("--num-envs", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenario", default=None, help="test on this scenario (name or YAML; default: the run's)")
    parser.add_argument(
        "--collision", choices=["remove", "penalize"], default=None, help="test with this rule (default: the run's)"
    )
    parser.add_argument(
        "--probe",
        action="store_true",
        help="also print the learned target's move probabilities along the scripted path",
    )
    parser.add_argument("--out", type=Path, default=None, help="also write the rows as JSON")
    args = parser.parse_args()

    rows, probes = [], {}
    for run in args.runs:
        policy, scenario, env_config, _ = load_policy(run)
        if args.scenario is not None:
            scenario = args.scenario
        if args.collision is not None:
            env_config = env_config.replace(collision=args.collision)
        num_envs = min(args.num_envs, args.episodes)
        variants: list[tuple[str, float | None]] = [("learned", None)] + [("scripted", w) for w in args.waits]
        for target, wait in variants:
            env = InduceNavEnv(scenario, env_config, num_envs=num_envs, seed=args.seed)
            if target == "learned":
                acting = policy
            else:
                probe = TargetProbe(policy, env) if args.probe and wait == min(args.waits) else None
                acting = InducingTarget(env, probe or policy, call_distance=args.call_distance, wait=wait)
            log = run_episodes(acting, scenario, env_config, args.episodes, env=env, seed=args.seed, trajectories=0)
            if target == "scripted" and probe is not None:
                probes[str(run)] = probe.rows()
            rows.append({"run": str(run), "target": target, "wait_s": wait, **summarise(log.records, log.n_agents)})

    print(
        f"set spawn of each run's scenario (or --scenario), {args.episodes} episodes each, sampled actions, "
        f"call {args.call_distance} m from the goal"
    )
    header = (
        f"{'run':<40} | {'target':<15} | {'success [95% CI]':<24} | {'conv. s':>7} | {'coll/50':>7} | "
        f"{'target crashed':>14} | {'blocker good responses/ep':>25}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        target = r["target"] if r["wait_s"] is None else f"scripted, {r['wait_s']:g} s"
        success = f"{r['success']:.1%} [{r['success_low']:.1%}, {r['success_high']:.1%}]"
        print(
            f"{Path(r['run']).name:<40} | {target:<15} | {success:<24} | {r['convergence_time']:>7.2f} | "
            f"{r['collisions_per_50']:>7.1f} | {r['target_crash_rate']:>14.1%} | "
            f"{r['blocker_responses_that_succeed']:>25.2f}"
        )
    for run, probe_rows in probes.items():
        print(f"\n{Path(run).name}: the learned policy's move probabilities for the target on the scripted path")
        print(f"{'decision':>8} | {'samples':>7} | {'none':>5} | {'fwd':>5} | {'back':>5} | {'left':>5} | {'right':>5}")
        for r in probe_rows[::3]:
            print(
                f"{r['decision_after_call']:>8} | {r['samples']:>7} | {r['none']:>5.2f} | {r['forward']:>5.2f} | "
                f"{r['backward']:>5.2f} | {r['left']:>5.2f} | {r['right']:>5.2f}"
            )
        walk_on = float(np.prod([r["forward"] for r in probe_rows if 1 <= r["decision_after_call"] <= 20]))
        print(f"product of P(forward) over decisions 1-20 (walking on the whole way): {walk_on:.1e}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        settings = {k: str(v) for k, v in vars(args).items()}
        args.out.write_text(json.dumps({"args": settings, "rows": rows, "probes": probes}, indent=2) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
