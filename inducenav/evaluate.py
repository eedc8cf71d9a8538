"""Test a trained run: `python -m inducenav.evaluate <run dir or checkpoint> [key=value ...]`.

    python -m inducenav.evaluate runs/s3_inducement/seed0                 # the protocol's test, again
    python -m inducenav.evaluate runs/x/ckpt episodes=200 deterministic=true out=/tmp/test
    python -m inducenav.evaluate runs/s2_1_inducement/seed0 inducement=false out=/tmp/muted   # calls masked
    python -m inducenav.evaluate runs/s2_1_inducement/seed0 mute=0 out=/tmp/target_muted      # the target's only

Loads the policy, its scenario and the set-spawn env config with
`inducenav.experiment.load_policy`, runs the episodes batched (by default the run's protocol test:
its number of episodes, its sampled or deterministic actions, its test seed; so an evaluation of a run
folder into `out=` repeats its `test/`, and an ablation below plays the same draws), writes
`episodes.csv`, `metrics.json`, `figures/*.png` and
`episode.gif` to `<run dir>/test/` (or `out=`), and prints a summary table. It does not overwrite a
test that is there already (the protocol's, say): give `out=`. A checkpoint (`stage2/best`, say) is
evaluated into `out=` only, and `metrics.json` says which weights it measured (`tested_policy`).

`inducement=false` tests an inducement policy with its voice reminder masked, as the no-inducement
ablation masks it: whether what it learned depends on its calls (the policy is the same; only the
choice is taken away). `inducement=true` on a no-inducement run unmasks a choice it never learned.
`mute=0` (or `mute=1,2`) silences only those agents: their voice choice is forced to "none" after
sampling, which is what masking it does to a branch sampled on its own, while the others call as
learned: whose calls carry a result.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from tensordict import TensorDictBase

from inducenav.evaluation.cli import (
    UsageError,
    agent_list,
    directory,
    nonnegative_int,
    parse_args,
    parse_bool,
    positive_int,
)
from inducenav.sim import INDUCE_BRANCH

OPTIONS = {
    "episodes": (positive_int, "number of episodes, default the run's budget.test_episodes"),
    "deterministic": (parse_bool, "true|false, default the run's protocol.deterministic_test (false: sampled)"),
    "seed": (int, "integer, default the run's test seed (its seed + 1000003, as its protocol test)"),
    "out": (directory, "output directory, default <run dir>/test unless it holds a test already"),
    "num_envs": (positive_int, "environments stepped together, default 250"),
    "trajectories": (nonnegative_int, "episodes whose paths are drawn, default 20"),
    "gif": (parse_bool, "true|false, default true"),
    "bootstrap": (positive_int, "bootstrap resamples (>= 1: the 95% interval needs them), default 2000"),
    "threads": (positive_int, "torch CPU threads while the episodes run, default 1"),
    "inducement": (parse_bool, "true|false, default as the run trained; false masks the voice reminder"),
    "mute": (agent_list, "agent indices, e.g. 0 or 1,2, whose voice reminder is silenced; default none"),
}
USAGE = "usage: python -m inducenav.evaluate <run dir or checkpoint> " + " ".join(f"[{k}=...]" for k in OPTIONS)


def silenced(policy: Callable[[TensorDictBase], TensorDictBase], agents: Sequence[int]):
    """`policy` with the voice choice of `agents` forced to "none" (the others act as it samples)."""
    index = list(agents)

    def act(td: TensorDictBase) -> TensorDictBase:
        td = policy(td)
        action = td.get(("agents", "action")).clone()
        action[..., index, INDUCE_BRANCH] = 0
        return td.set(("agents", "action"), action)

    return act


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if any(a in ("-h", "--help") for a in argv):
        print(USAGE)
        for k, (_, desc) in OPTIONS.items():
            print(f"  {k}=<{desc}>")
        return 0
    try:
        positional, opts = parse_args(argv, OPTIONS)
        if len(positional) != 1:
            raise UsageError(f"expected one run directory or checkpoint, got {len(positional)}: {positional}")
        path = Path(positional[0])
        if not path.exists():
            raise UsageError(f"{str(path)!r} does not exist")
    except UsageError as err:
        print(f"error: {err}\n{USAGE}", file=sys.stderr)
        return 2

    try:
        from inducenav.experiment import load_policy, load_run_config, protocol_test_settings, tested_policy
    except ImportError as err:
        print(f"error: cannot load runs: inducenav.experiment.load_policy is not available ({err})", file=sys.stderr)
        return 1
    from inducenav.evaluation import evaluate, format_summary
    from inducenav.evaluation.metrics import write_metrics

    policy, scenario, env_config, run_dir = load_policy(path)
    tested = tested_policy(path, Path(run_dir))
    # By default the protocol's own test: its episodes, sampling and seed, so that an evaluation of the
    # run folder repeats its test/ and an ablation (inducement=false, mute=) plays the same draws.
    opts = protocol_test_settings(load_run_config(Path(run_dir))) | opts
    if "out" not in opts and tested["policy"] != "last":
        print(
            f"error: {str(path)!r} is a checkpoint, not the run folder: give out=<dir> (<run dir>/test is the "
            "run's own test, of its last policy; benchmarks/best_policy.py tests stage2/best into test_best/)",
            file=sys.stderr,
        )
        return 2
    if "inducement" in opts:
        env_config = env_config.replace(inducement={"enabled": opts["inducement"]})
    if opts.get("mute"):
        from inducenav.sim.scenario import load_scenario

        n_agents = load_scenario(scenario, env_config).n_agents
        bad = [a for a in opts["mute"] if a >= n_agents]
        if bad:
            print(f"error: mute={bad[0]} is not an agent of {n_agents} (allowed: 0-{n_agents - 1})", file=sys.stderr)
            return 2
        policy = silenced(policy, opts["mute"])
    out = Path(opts["out"]) if "out" in opts else Path(run_dir) / "test"
    if "out" not in opts and (out / "metrics.json").exists():
        print(
            f"error: {out / 'metrics.json'} exists (the run's test); give out=<dir> to write this evaluation "
            "elsewhere (benchmarks/best_policy.py tests stage2/best into test_best/ with the protocol's own test)",
            file=sys.stderr,
        )
        return 2
    metrics = evaluate(
        policy,
        scenario,
        env_config,
        out,
        episodes=opts["episodes"],
        deterministic=opts["deterministic"],
        seed=opts["seed"],
        gif=opts.get("gif", True),
        num_envs=opts.get("num_envs"),
        trajectories=opts.get("trajectories", 20),
        bootstrap=opts.get("bootstrap", 2000),
        threads=opts.get("threads", 1),
    )
    metrics["tested_policy"] = tested
    write_metrics(metrics, out / "metrics.json")
    print(format_summary(metrics))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
