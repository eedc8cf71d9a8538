"""What does a policy do once its agent has arrived? Its action probabilities by distance from the goal.

    python benchmarks/policy_at_goal.py RUN_OR_CHECKPOINT [--episodes 200] [--agent 0] [--seed 0] [--sweep-at S]

Loads a run's policy and plays `--episodes` set-spawn episodes with sampled actions (the protocol's
test, seed `--seed`, one episode per environment). From the step the `--agent` (default the target)
first stands on its goal until it crashes or the episode ends, each step's action probabilities are
kept with the agent's distance from its goal and the goal's angle from its heading, and one row is
printed per band of distance (in goal radii): how many steps, the mean probability of each linear
and rotation choice, how often the goal was behind it (more than 135 degrees off its heading), and
the mean probability of the rotation that turns towards the goal against the one that turns away.
Then how many of the agents that arrived left the goal disc again, and how many of those crashed.

`--sweep-at S`: also play 8 episodes for S seconds and, in the state each has reached, set the
agent's goal-angle observation to each of a row of values (nothing else changed) and print the mean
probabilities of its turns and linear choices: which way the policy turns for a goal on its left or
right, behind or ahead, where the agent stands then (typically on its goal).

A policy that holds its goal stands still on it; one that walks off shows it here: with the goal
behind it, it turns away from the goal rather than towards it (so it never faces it again), while a
small forward probability walks it further off (S2-1 seed 2 of `results/paper-study-imitation-s2-lane/`).
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence

import numpy as np

#: distance bands, in goal radii
BANDS = (0.0, 0.5, 1.0, 2.0, 4.0, np.inf)
#: the goal counts as behind beyond this angle from the heading (radians)
BEHIND = 0.75 * np.pi
LINEAR = ("none", "forward", "backward", "left", "right")
ROTATION = ("none", "clockwise", "counter-clockwise")


@dataclasses.dataclass
class AfterArrival:
    """One agent's steps after its first arrival, over many episodes (one row per step)."""

    distance: np.ndarray  # [S] metres from the goal's centre
    angle: np.ndarray  # [S] goal angle from the heading (radians, positive: to the left)
    linear: np.ndarray  # [S, 5] probabilities of the linear choices
    rotation: np.ndarray  # [S, 3] probabilities of none, clockwise, counter-clockwise


def table(steps: AfterArrival, goal_radius: float) -> str:
    """A markdown table: one row per distance band with steps, means of the probabilities, how often
    the goal was behind, and the mean probability of turning towards / away from the goal (ccw turns
    left, towards a goal at a positive angle)."""
    towards = np.where(steps.angle >= 0, steps.rotation[:, 2], steps.rotation[:, 1])
    away = np.where(steps.angle >= 0, steps.rotation[:, 1], steps.rotation[:, 2])
    behind = np.abs(steps.angle) > BEHIND
    lines = [
        "| distance (goal radii) | steps | "
        + " | ".join(f"P({c})" for c in LINEAR)
        + " | "
        + " | ".join(f"P(turn {c})" for c in ROTATION)
        + " | goal behind (%) | P(turn towards) | P(turn away) |",
        "|---|---:|" + "---:|" * (len(LINEAR) + len(ROTATION) + 3),
    ]
    bands = steps.distance / goal_radius
    for lo, hi in zip(BANDS[:-1], BANDS[1:], strict=True):
        m = (bands >= lo) & (bands < hi)
        if not m.any():
            continue
        cells = [f"{p:.2f}" for p in steps.linear[m].mean(0)] + [f"{p:.2f}" for p in steps.rotation[m].mean(0)]
        label = f"{lo:g}-{hi:g}" if np.isfinite(hi) else f">= {lo:g}"
        lines.append(
            f"| {label} | {int(m.sum())} | {' | '.join(cells)} | {100 * behind[m].mean():.1f} "
            f"| {towards[m].mean():.2f} | {away[m].mean():.2f} |"
        )
    return "\n".join(lines)


def play(policy, scenario, env_config, episodes: int, agent: int, seed: int) -> tuple[AfterArrival, dict[str, int]]:
    """Play one sampled set-spawn episode in each of `episodes` environments and keep `agent`'s steps
    from its first arrival on (see the module docstring); also count the arrivals, how many left the
    goal disc afterwards, and how many of those crashed afterwards."""
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

    from inducenav.envs.torchrl_env import InduceNavEnv
    from inducenav.evaluation.rollout import torch_threads
    from inducenav.sim.world import decode_goal_angle

    env = InduceNavEnv(scenario, env_config, num_envs=episodes, seed=seed)
    world = env.world
    arrived = np.zeros(episodes, dtype=bool)
    left = np.zeros(episodes, dtype=bool)
    crashed_after = np.zeros(episodes, dtype=bool)
    finished = np.zeros(episodes, dtype=bool)
    kept: dict[str, list[np.ndarray]] = {"distance": [], "angle": [], "linear": [], "rotation": []}
    with torch_threads(1), torch.random.fork_rng(devices=[]), torch.no_grad():
        torch.manual_seed(seed)
        with set_exploration_type(ExplorationType.RANDOM):
            td = env.reset()
            while not finished.all():
                distance = np.linalg.norm(world.pos[:, agent] - world.goal[:, agent], axis=-1)
                alive = world.alive[:, agent].copy()
                on_goal = alive & (distance < env_config.goal_radius)
                arrived |= on_goal & ~finished
                left |= arrived & alive & ~on_goal & ~finished
                td = policy(td)
                keep = arrived & alive & ~finished
                if keep.any():
                    linear, rotation = _branch_probs(td.get(("agents", "logits"))[:, agent])
                    kept["distance"].append(distance[keep])
                    goal = td.get(("agents", "observation", "goal"))[:, agent].numpy()
                    kept["angle"].append(decode_goal_angle(goal, env_config.goal_angle_encoding)[keep])
                    kept["linear"].append(linear[keep])
                    kept["rotation"].append(rotation[keep])
                td = env.step(td)
                crashed_after |= left & ~world.alive[:, agent] & ~finished
                done = td.get(("next", "done")).reshape(episodes).numpy()
                finished |= done
                td = step_mdp(td, exclude_action=True)
                if done.any() and not finished.all():
                    td = env.maybe_reset(td)  # a new episode where one ended (not kept)
    steps = AfterArrival(**{k: np.concatenate(v) if v else np.zeros((0,)) for k, v in kept.items()})
    counts = {"episodes": episodes, "arrived": int(arrived.sum()), "left": int(left.sum()),
              "crashed after leaving": int(crashed_after.sum())}  # fmt: skip
    return steps, counts


#: goal angles (radians) at which `angle_sweep` asks the policy
SWEEP = tuple(np.pi * a for a in (-1.0, -0.95, -0.9, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 0.9, 0.95, 1.0))


def angle_sweep(policy, scenario, env_config, agent: int, at_s: float, seed: int, envs: int = 8) -> str:
    """Play `envs` sampled set-spawn episodes for `at_s` seconds, then ask the policy again in each
    environment's state with only `agent`'s goal-angle observation replaced by each of `SWEEP`: a
    markdown table of the mean turn and linear probabilities per angle, and the agent's distance
    from its goal in that state."""
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

    from inducenav.envs.torchrl_env import InduceNavEnv
    from inducenav.evaluation.rollout import torch_threads
    from inducenav.sim.world import encode_goal_angle

    steps = round(at_s / env_config.dt)
    if not 0 <= steps < round(env_config.episode_length / env_config.dt):
        raise ValueError(f"--sweep-at {at_s}: must be in [0, {env_config.episode_length}) seconds")
    env = InduceNavEnv(scenario, env_config, num_envs=envs, seed=seed)
    key = ("agents", "observation", "goal")
    with torch_threads(1), torch.random.fork_rng(devices=[]), torch.no_grad():
        torch.manual_seed(seed)
        with set_exploration_type(ExplorationType.RANDOM):
            td = env.reset()
            for _ in range(steps):
                td = step_mdp(env.step(policy(td)), exclude_action=True)
            distance = np.linalg.norm(env.world.pos[:, agent] - env.world.goal[:, agent], axis=-1)
            alive = env.world.alive[:, agent]
            lines = [
                f"after {steps * env_config.dt:g} s: agent {agent} alive in {int(alive.sum())} of {envs} "
                f"environments, {np.median(distance):.2f} m from its goal (median)",
                "",
                "| goal angle / pi | " + " | ".join(f"P(turn {c})" for c in ROTATION) + " | "
                + " | ".join(f"P({c})" for c in LINEAR) + " |",
                "|---:|" + "---:|" * (len(ROTATION) + len(LINEAR)),
            ]  # fmt: skip
            for angle in SWEEP:
                asked = td.clone()
                goal = asked.get(key).clone()
                goal[:, agent, 1:] = torch.from_numpy(encode_goal_angle(angle, env_config.goal_angle_encoding))
                asked.set(key, goal)
                linear, turn = (p.mean(0) for p in _branch_probs(policy(asked).get(("agents", "logits"))[:, agent]))
                cells = [f"{p:.2f}" for p in (*turn, *linear)]
                lines.append(f"| {angle / np.pi:+.2f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _branch_probs(logits) -> tuple[np.ndarray, np.ndarray]:
    """The linear and rotation choices' probabilities under the distribution the policy samples from."""
    from inducenav.models.actor import MultiBranchCategorical
    from inducenav.sim.world import ACTION_NVEC

    branches = MultiBranchCategorical(logits.float(), nvec=ACTION_NVEC).branches
    return branches[0].probs.numpy(), branches[1].probs.numpy()


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", help="a run folder or one of its checkpoints")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--agent", type=int, default=0, help="whose steps (default 0, the target)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sweep-at", type=float, default=None, metavar="S",
                        help="also sweep the goal-angle observation in the states reached after S seconds")  # fmt: skip
    args = parser.parse_args(argv)
    if args.episodes < 1:
        raise SystemExit(f"--episodes {args.episodes}: must be at least 1")

    from inducenav.experiment import load_policy
    from inducenav.sim.scenario import load_scenario

    policy, scenario, env_config, run_dir = load_policy(args.run)
    n_agents = load_scenario(scenario, env_config).n_agents
    if not 0 <= args.agent < n_agents:  # before the episodes are played, not after
        raise SystemExit(f"--agent {args.agent}: the scenario has agents 0-{n_agents - 1}")
    if args.sweep_at is not None and not 0 <= args.sweep_at < env_config.episode_length:
        raise SystemExit(f"--sweep-at {args.sweep_at}: must be in [0, {env_config.episode_length}) seconds")
    steps, counts = play(policy, scenario, env_config, args.episodes, args.agent, args.seed)
    print(f"{run_dir}: {args.episodes} set-spawn episodes, agent {args.agent}, seed {args.seed}, "
          f"goal radius {env_config.goal_radius} m")  # fmt: skip
    print(table(steps, env_config.goal_radius))
    print(
        f"\nagent {args.agent} arrived in {counts['arrived']} of {counts['episodes']} episodes, left the goal disc "
        f"again in {counts['left']} and crashed after leaving it in {counts['crashed after leaving']}"
    )
    if args.sweep_at is not None:
        print("\n" + angle_sweep(policy, scenario, env_config, args.agent, args.sweep_at, args.seed))


if __name__ == "__main__":
    main()
