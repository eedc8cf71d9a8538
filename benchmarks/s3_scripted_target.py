"""Do a trained S3 run's blockers open the door? Its learned blockers with a scripted target.

    python benchmarks/s3_scripted_target.py RUN [RUN ...] [--episodes 200] [--waits 0 0.5 1]
        [--call-distance 6.3] [--scenario s3] [--collision remove] [--out results/diagnostics/scripted_target.json]

For each run folder (or checkpoint), runs S3's set spawn first with the learned policy for every
agent, then with `inducenav.evaluation.scripted.InducingTarget` as the target (walk straight at
the goal, call 1.3 m before the door, wait, walk on) and the learned policy for the blockers.
If the scripted target gets through where the learned one does not, the blockers have learned to
step aside and what is missing is the target's half. Sampled actions, as in the paper's test.
"Blocker good responses" counts the blockers' inducee successes per episode, to anyone's call
(the blockers also call each other).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from inducenav.envs.torchrl_env import InduceNavEnv
from inducenav.evaluation import aggregate, run_episodes
from inducenav.evaluation.scripted import InducingTarget
from inducenav.experiment import load_policy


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
    parser.add_argument("--out", type=Path, default=None, help="also write the rows as JSON")
    args = parser.parse_args()

    rows = []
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
                acting = InducingTarget(env, policy, call_distance=args.call_distance, wait=wait)
            log = run_episodes(acting, scenario, env_config, args.episodes, env=env, seed=args.seed, trajectories=0)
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
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        settings = {k: str(v) for k, v in vars(args).items()}
        args.out.write_text(json.dumps({"args": settings, "rows": rows}, indent=2) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
