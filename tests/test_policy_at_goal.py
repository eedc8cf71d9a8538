"""benchmarks/policy_at_goal.py: its table against steps worked out by hand, and a short real rollout."""

from __future__ import annotations

import numpy as np
import pytest

from inducenav.sim import SimConfig


@pytest.fixture(scope="module")
def policy_at_goal(load_benchmark):
    return load_benchmark("policy_at_goal")


def test_table_bands_and_turns_by_hand(policy_at_goal):
    """Three steps inside half a radius, one at 1.5 radii with the goal behind on its right."""
    steps = policy_at_goal.AfterArrival(
        distance=np.array([0.0, 0.1, 0.2, 0.75]),  # goal radius 0.5: bands 0-0.5, 0-0.5, 0-0.5, 1-2
        angle=np.array([0.5, -0.5, 0.0, -0.9 * np.pi]),
        linear=np.array([[1.0, 0, 0, 0, 0], [0.5, 0.5, 0, 0, 0], [0, 0, 1.0, 0, 0], [0.2, 0.8, 0, 0, 0]]),
        rotation=np.array([[0, 0.25, 0.75], [0, 0.25, 0.75], [1.0, 0, 0], [0, 0.1, 0.9]]),
    )
    rows = policy_at_goal.table(steps, goal_radius=0.5).splitlines()
    assert len(rows) == 4  # header, rule, two bands with steps
    inner = [c.strip() for c in rows[2].strip("|").split("|")]
    # linear means (1.5/3, 0.5/3, 1/3, 0, 0); rotation means (1/3, 0.5/3, 1.5/3); never behind;
    # towards: ccw 0.75 at +0.5, cw 0.25 at -0.5, ccw 0 at angle 0 -> 1/3; away: 0.25, 0.75, 0 -> 1/3
    assert inner == ["0-0.5", "3", "0.50", "0.17", "0.33", "0.00", "0.00", "0.33", "0.17", "0.50",
                     "0.0", "0.33", "0.33"]  # fmt: skip
    outer = [c.strip() for c in rows[3].strip("|").split("|")]
    # the goal at -0.9 pi is behind, on the right: clockwise (0.1) turns towards it
    assert outer == ["1-2", "1", "0.20", "0.80", "0.00", "0.00", "0.00", "0.00", "0.10", "0.90",
                     "100.0", "0.10", "0.90"]  # fmt: skip


def test_play_keeps_steps_from_arrival_on(policy_at_goal):
    """In S3 blue (agent 1) spawns on its goal, so it has arrived at the first step of every episode:
    an untrained actor's steps are all kept until blue crashes or the 3-second episode ends."""
    from inducenav.models.actor import ActorNetwork, make_actor

    config = SimConfig.default(episode_length=3.0)
    policy = make_actor(ActorNetwork(80, slice(75, 77), (5, 3, 2), hidden_units=16, num_layers=2))
    steps, counts = policy_at_goal.play(policy, "s3", config, episodes=4, agent=1, seed=0)
    assert counts["arrived"] == 4
    assert counts["crashed after leaving"] <= counts["left"] <= counts["arrived"]
    per_episode = round(3.0 / config.dt)
    assert 4 <= len(steps.distance) <= 4 * per_episode
    assert steps.distance[:4].max() < config.goal_radius  # each episode's first step is on the goal
    np.testing.assert_allclose(steps.linear.sum(-1), 1.0, rtol=1e-5)
    np.testing.assert_allclose(steps.rotation.sum(-1), 1.0, rtol=1e-5)
    assert (np.abs(steps.angle) <= np.pi + 1e-6).all()


def test_angle_sweep_asks_every_angle(policy_at_goal):
    """One row per swept angle, each row's turn and linear probabilities summing to 1; an out-of-range
    time is refused, naming it."""
    from inducenav.models.actor import ActorNetwork, make_actor

    config = SimConfig.default(episode_length=3.0)
    policy = make_actor(ActorNetwork(80, slice(75, 77), (5, 3, 2), hidden_units=16, num_layers=2))
    text = policy_at_goal.angle_sweep(policy, "s3", config, agent=1, at_s=0.5, seed=0, envs=2)
    rows = [line for line in text.splitlines() if line.startswith("| ") and line[2] in "+-"]
    assert [float(r.split("|")[1]) for r in rows] == pytest.approx([a / np.pi for a in policy_at_goal.SWEEP], abs=0.005)
    for row in rows:
        cells = [float(c) for c in row.strip("|").split("|")[1:]]
        assert sum(cells[:3]) == pytest.approx(1.0, abs=0.02) and sum(cells[3:]) == pytest.approx(1.0, abs=0.03)
    with pytest.raises(ValueError, match="sweep-at 3.0"):
        policy_at_goal.angle_sweep(policy, "s3", config, agent=1, at_s=3.0, seed=0)


@pytest.mark.parametrize("encoding,width", [("scaled", 2), ("cos_sin", 3)])
def test_the_sweep_writes_each_angle_in_the_runs_encoding(policy_at_goal, encoding, width):
    """What the policy is asked with: the agent's goal angle decodes to each swept angle (both ends of
    the scaled seam, +1 and -1, kept apart); its distance and the other agents' goals are the same
    in every ask (one state, only that angle changed)."""
    from inducenav.models.actor import ActorNetwork, make_actor
    from inducenav.sim.world import decode_goal_angle

    config = SimConfig.default(episode_length=3.0, goal_angle_encoding=encoding)
    actor = make_actor(ActorNetwork(78 + width, slice(75, 75 + width), (5, 3, 2), hidden_units=16, num_layers=2))
    asked = []

    def policy(td):
        asked.append(td.get(("agents", "observation", "goal")).clone())
        return actor(td)

    policy_at_goal.angle_sweep(policy, "s3", config, agent=1, at_s=0.5, seed=0, envs=2)
    sweeps = asked[5:]  # 5 steps to 0.5 s, then one ask per swept angle
    assert len(sweeps) == len(policy_at_goal.SWEEP)
    for goal, angle in zip(sweeps, policy_at_goal.SWEEP, strict=True):
        assert goal.shape[-1] == width
        np.testing.assert_allclose(decode_goal_angle(goal[:, 1].numpy(), encoding), angle, atol=1e-6)
        np.testing.assert_array_equal(goal[:, 1, 0], sweeps[0][:, 1, 0])
        np.testing.assert_array_equal(goal[:, [0, 2]], sweeps[0][:, [0, 2]])
    if encoding == "scaled":  # the seam: behind reads +1 from the left and -1 from the right
        assert sweeps[0][0, 1, 1] == -1.0 and sweeps[-1][0, 1, 1] == 1.0
