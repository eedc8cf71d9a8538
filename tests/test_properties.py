"""Invariants under random actions, in every packaged scenario (hypothesis)."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inducenav.sim import ACTION_NVEC, SimConfig, World, available_scenarios, geometry
from inducenav.sim.world import decode_goal_angle, encode_goal_angle


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    scenario=st.sampled_from(sorted(available_scenarios())),
    spawn=st.sampled_from(["set", "random"]),
    collision=st.sampled_from(["remove", "penalize"]),
    encoding=st.sampled_from(["scaled", "cos_sin"]),
    seed=st.integers(0, 2**31 - 1),
)
def test_random_play_keeps_the_world_consistent(scenario, spawn, collision, encoding, seed):
    config = SimConfig.default(spawn=spawn, collision=collision, goal_angle_encoding=encoding)
    world = World(scenario, config, num_envs=8, seed=seed)
    rng = np.random.default_rng(seed)
    he = config.agent.half_extents
    n = world.n_agents
    # Largest possible |reward| in one step: a crash, plus judging every event as inducer and
    # as recipient of every other agent's event, plus the on-goal reward.
    rw = config.rewards
    bound = abs(rw.collision) + 0.12 * n + abs(rw.on_goal_per_second) * config.dt + 1e-9
    for _ in range(60):
        actions = np.stack([rng.integers(0, k, size=(8, n)) for k in ACTION_NVEC], axis=-1)
        alive_before = world.alive.copy()
        result = world.step(actions)
        alive = world.alive
        wall = geometry.boxes_overlap_segments(world.pos, world.heading, he, world.walls).any(-1)
        assert not (wall & alive).any(), "a live agent overlaps a wall"
        pair = geometry.boxes_overlap_boxes(world.pos, world.heading, he) & alive[:, :, None] & alive[:, None, :]
        assert not pair.any(), "two live agents overlap"
        obs = result.observation
        for key, value in obs.items():
            assert np.isfinite(value).all(), key
        rays = obs["rays"]
        assert ((rays >= 0) & (rays <= 1)).all()
        live_rays = rays[alive]
        assert np.allclose(live_rays[..., :4].sum(-1), 1.0)  # exactly one of tag / hit-nothing
        assert ((obs["goal"][..., 0] >= 0) & (obs["goal"][..., 0] <= 1)).all()
        assert ((obs["goal"][..., 1:] >= -1) & (obs["goal"][..., 1:] <= 1)).all()
        # The goal's angle, decoded from the observation, is the one the world's poses give.
        to_goal = world.goal - world.pos
        angle = geometry.wrap_angle(np.arctan2(to_goal[..., 1], to_goal[..., 0]) - world.heading)
        decoded = decode_goal_angle(obs["goal"], encoding)
        gap = geometry.wrap_angle(decoded - angle)[alive]
        assert np.abs(gap).max(initial=0.0) < 1e-5
        assert np.isin(obs["status"], [0.0, 1.0]).all()
        assert (np.abs(result.reward) <= bound).all()
        # Agents removed on an earlier step earn nothing; one removed now gets only its crash penalty.
        assert (result.reward[~alive_before] == 0).all()
        crashed_now = alive_before & ~result.alive
        assert np.allclose(result.reward[crashed_now], rw.collision)  # empty in penalize mode
        assert (result.group_reward <= 0).all() and (
            result.group_reward >= rw.group_penalty_per_second * config.dt - 1e-12
        ).all()
        if collision == "penalize":
            assert alive.all()
        ended = result.terminated | result.truncated
        if ended.any():
            world.reset(ended)


@given(angle=st.floats(-np.pi, np.pi), encoding=st.sampled_from(["scaled", "cos_sin"]))
def test_goal_angle_encodings_round_trip_within_minus_one_to_one(angle, encoding):
    encoded = encode_goal_angle(np.float64(angle), encoding)
    assert encoded.shape == ((1,) if encoding == "scaled" else (2,))
    assert (np.abs(encoded) <= 1).all()
    goal = np.concatenate([[0.5], encoded])
    assert abs(geometry.wrap_angle(decode_goal_angle(goal, encoding) - angle)) < 1e-9
