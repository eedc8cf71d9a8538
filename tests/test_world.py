"""Motion, collisions, rays, rewards and resets against hand-computed expectations."""

import numpy as np
import pytest

from inducenav.sim import SimConfig, World
from tests.conftest import act, make_world, room

FAR = (6.0, 6.0)  # a goal nobody reaches in these tests


def test_forward_motion_and_rotation_match_the_speeds():
    w = make_world([((0.0, 0.0, 0.0), FAR)])
    w.step(act(w, linear=1))
    np.testing.assert_allclose(w.pos[0, 0], [0.14, 0.0])  # 1.4 m/s for 0.1 s
    w.step(act(w, linear=3))  # left at 0.7 m/s
    np.testing.assert_allclose(w.pos[0, 0], [0.14, 0.07])
    w.step(act(w, rotation=2))  # counter-clockwise 120 deg/s for 0.1 s
    assert abs(w.heading[0, 0] - np.deg2rad(12.0)) < 1e-12
    w.step(act(w, rotation=1))
    w.step(act(w, rotation=1))
    assert abs(w.heading[0, 0] - np.deg2rad(-12.0)) < 1e-12
    w.step(act(w, linear=2))  # backward 0.7 m/s along heading -12 deg
    expected = np.array([0.14, 0.07]) - 0.07 * np.array([np.cos(np.deg2rad(-12)), np.sin(np.deg2rad(-12))])
    np.testing.assert_allclose(w.pos[0, 0], expected)


def test_driving_into_a_wall_crashes_at_the_predicted_step():
    # Front face at x + 0.325 meets the wall x = 2 once x > 1.675. Sub-steps of 0.07 m:
    # 0.07 k > 1.675 first for k = 24, the second sub-step of decision step 12.
    w = make_world([((0.0, 0.0, 0.0), FAR)], walls=[(2.0, -1.0, 2.0, 1.0)])
    for step in range(1, 12):
        r = w.step(act(w, linear=1))
        assert r.alive[0, 0], f"crashed too early, at step {step}"
        assert r.reward[0, 0] == 0.0
    r = w.step(act(w, linear=1))
    assert not r.alive[0, 0] and r.agent_terminated[0, 0]
    assert r.reward[0, 0] == pytest.approx(-1.0)
    assert r.terminated[0]  # nobody left
    assert r.episodes["crashes_wall"][0] == 1 and r.episodes["crashes_agent"][0] == 0


def test_two_agents_driving_into_each_other_both_crash():
    # Centres close by 0.14 m per sub-step from 4 m; depth halves sum to 0.65:
    # 4 - 0.14 k < 0.65 first for k = 24 -> decision step 12.
    w = make_world([((-2.0, 0.0, 0.0), FAR), ((2.0, 0.0, 180.0), (-6.0, -6.0)), ((0.0, 5.0, 0.0), (5.0, 5.0))])
    for _ in range(11):
        r = w.step(act(w, linear=[1, 1, 0]))
        assert r.alive.all()
    r = w.step(act(w, linear=[1, 1, 0]))
    assert r.alive[0].tolist() == [False, False, True]
    np.testing.assert_allclose(r.reward[0, :2], [-1.0, -1.0])
    assert not r.terminated[0]
    # Removed agents no longer block rays nor earn rewards; agent 2 drives on.
    r = w.step(act(w, linear=[1, 1, 1]))
    assert r.reward[0, 0] == 0.0 and r.reward[0, 1] == 0.0
    assert (r.observation["rays"][0, :2] == 0).all()
    assert r.episodes is None


def test_agents_brushing_past_do_not_crash():
    # Lateral offset 0.86 > 0.85 (the two half widths): they pass side by side.
    w = make_world([((-3.0, 0.43, 0.0), FAR), ((3.0, -0.43, 180.0), (-6.0, -6.0))])
    for _ in range(45):
        r = w.step(act(w, linear=1))
        assert r.alive.all()
    assert w.pos[0, 0, 0] > 3.0 and w.pos[0, 1, 0] < -3.0


def test_penalize_mode_keeps_crashed_agents_in_play():
    w = make_world([((0.0, 0.0, 0.0), FAR)], walls=[(2.0, -1.0, 2.0, 1.0)], collision="penalize")
    rewards = [w.step(act(w, linear=1)).reward[0, 0] for _ in range(15)]
    assert w.alive[0, 0]
    assert rewards[11] == pytest.approx(-1.0)  # the first contact, as in remove mode
    assert w.pos[0, 0, 0] + 0.325 <= 2.0  # pushed back, never through the wall


def test_ray_hits_wall_agent_and_nothing_at_known_distances():
    # Viewer at the origin facing +x; a wall at x = 3; ray 7 points straight ahead.
    w = make_world([((0.0, 0.0, 0.0), FAR)], walls=[(3.0, -1.0, 3.0, 1.0)])
    rays = w.observe()["rays"][0, 0]
    assert rays.shape == (15, 5)
    np.testing.assert_allclose(rays[7], [1, 0, 0, 0, 0.6], atol=1e-5)
    # Ray 0 points 100 deg to the right: (cos -100, sin -100) * 5 reaches y = -4.92, no wall.
    np.testing.assert_allclose(rays[0], [0, 0, 0, 1, 1.0], atol=1e-5)
    # An agent box facing +y at (2.5, 0): its near face is at x = 2.5 - 0.425 = 2.075.
    w = make_world([((0.0, 0.0, 0.0), FAR), ((2.5, 0.0, 90.0), (-6.0, -6.0))])
    rays = w.observe()["rays"][0, 0]
    np.testing.assert_allclose(rays[7], [0, 1, 0, 0, 2.075 / 5.0], atol=1e-5)
    # Ray 8 (+14.29 deg) passes above: at x = 2.075 it is at y = 0.528 > 0.325.
    np.testing.assert_allclose(rays[8], [0, 0, 0, 1, 1.0], atol=1e-5)
    # The same box seen while its agent is inducing carries the inducer tag.
    w.step(act(w, induce=[0, 1]))
    rays = w.observe()["rays"][0, 0]
    np.testing.assert_allclose(rays[7], [0, 0, 1, 0, 2.075 / 5.0], atol=1e-5)


def test_rays_ignore_own_box_and_nearest_object_wins():
    # A wall at x = 1 in front of an agent at x = 2.5: the wall is nearer.
    w = make_world([((0.0, 0.0, 0.0), FAR), ((2.5, 0.0, 90.0), (-6.0, -6.0))], walls=[(1.0, -1.0, 1.0, 1.0)])
    rays = w.observe()["rays"][0, 0]
    np.testing.assert_allclose(rays[7], [1, 0, 0, 0, 0.2], atol=1e-5)


def test_goal_observation():
    w = make_world([((0.0, 0.0, 90.0), (3.0, 0.0))])
    goal = w.observe()["goal"][0, 0]
    # Goal 3 m to the right of an agent facing +y: angle -90 deg -> -0.5; distance / diagonal.
    np.testing.assert_allclose(goal, [3.0 / np.hypot(15.0, 15.0), -0.5])


def test_goal_angle_as_cosine_and_sine_is_continuous_behind_the_agent():
    # Facing +x, goals 3 m away just left and just right of behind (179 and -179 deg): scaled, the
    # paper's angle / pi reads +0.994 and -0.994; as (cos, sin) the two differ only in the sine's sign.
    left, right = np.deg2rad(179.0), np.deg2rad(-179.0)
    goals = [(3 * np.cos(a), 3 * np.sin(a)) for a in (left, right, np.pi / 2)]
    agents = [((0.0, 3.5 * (k - 1), 0.0), (gx, gy + 3.5 * (k - 1))) for k, (gx, gy) in enumerate(goals)]
    d = 3.0 / np.hypot(15.0, 15.0)
    scaled = make_world(agents).observe()["goal"][0]
    np.testing.assert_allclose(scaled, [[d, 179 / 180], [d, -179 / 180], [d, 0.5]], atol=1e-6)
    cos_sin = make_world(agents, goal_angle_encoding="cos_sin").observe()["goal"][0]
    c, s = np.cos(left), np.sin(left)
    np.testing.assert_allclose(cos_sin, [[d, c, s], [d, c, -s], [d, 0.0, 1.0]], atol=1e-6)
    assert np.abs(cos_sin[0] - cos_sin[1]).max() < 0.04 < np.abs(scaled[0] - scaled[1]).max()


@pytest.mark.parametrize("dt,substeps", [(0.1, 2), (0.05, 1)])
def test_reward_totals_per_second_do_not_depend_on_dt(dt, substeps):
    # Agent 0 sits on its goal; agent 1 is off its goal: 3 s give +0.1 and a group -0.1.
    w = make_world([((0.0, 0.0, 0.0), (0.0, 0.0)), ((3.0, 3.0, 0.0), FAR)], dt=dt, substeps=substeps)
    steps = int(round(3.0 / dt))
    on_goal = group = 0.0
    for _ in range(steps):
        r = w.step(act(w))
        on_goal += r.reward[0, 0]
        group += r.group_reward[0]
    assert on_goal == pytest.approx(0.1, abs=1e-9)
    assert group == pytest.approx(-0.1, abs=1e-9)


def test_no_group_penalty_once_everyone_is_on_goal_and_success_is_recorded():
    w = make_world([((0.0, 0.0, 0.0), (0.0, 0.0)), ((3.0, 3.0, 0.0), (3.0, 3.0))], episode_length=1.0)
    total = 0.0
    for _ in range(10):
        r = w.step(act(w))
        assert r.group_reward[0] == 0.0
        total += r.reward[0].sum()
    assert total == pytest.approx(2 * 1.0 / 30.0)
    assert r.truncated[0] and not r.terminated[0]
    ep = r.episodes
    assert ep["success"][0] and ep["convergence_time"][0] == 0.0
    np.testing.assert_allclose(ep["arrival_time"][0], [0.0, 0.0])


def test_convergence_and_arrival_times():
    # Agent 0 drives 1.4 m/s toward a goal 2 m ahead: centre within 0.5 m once x > 1.5,
    # i.e. after 11 steps (1.54 m) -> 1.1 s; agent 1 already on goal.
    w = make_world([((0.0, 0.0, 0.0), (2.0, 0.0)), ((3.0, 3.0, 0.0), (3.0, 3.0))], episode_length=2.0)
    for i in range(20):
        r = w.step(act(w, linear=[1 if i < 11 else 0, 0]))
    ep = r.episodes
    assert ep["success"][0]
    assert ep["convergence_time"][0] == pytest.approx(1.1)
    np.testing.assert_allclose(ep["arrival_time"][0], [1.1, 0.0])
    np.testing.assert_allclose(ep["path_length"][0], [1.54, 0.0], atol=1e-9)


@pytest.mark.parametrize("episode_length,success", [(1.2, True), (1.1, False)])
def test_a_group_that_first_converges_at_the_limit_has_not_succeeded(episode_length, success):
    # As above, agent 0 reaches its goal on step 11 (1.1 s): one step before a 1.2 s limit it is a
    # success; on the 1.1 s limit's own last step it is not ("before the limit"), and the time is the cap.
    w = make_world([((0.0, 0.0, 0.0), (2.0, 0.0)), ((3.0, 3.0, 0.0), (3.0, 3.0))], episode_length=episode_length)
    r = None
    while r is None or not r.truncated[0]:
        r = w.step(act(w, linear=[1, 0]))
    ep = r.episodes
    assert ep["success"][0] == success
    assert ep["convergence_time"][0] == pytest.approx(1.1 if success else episode_length)


def test_episode_truncates_at_the_time_limit_and_failed_convergence_is_30s():
    w = make_world([((0.0, 0.0, 0.0), FAR)])
    for _ in range(299):
        r = w.step(act(w))
        assert not r.truncated[0]
    r = w.step(act(w))
    assert r.truncated[0] and not r.terminated[0]
    assert not r.episodes["success"][0] and r.episodes["convergence_time"][0] == 30.0
    assert r.episodes["group_return"][0] == pytest.approx(-1.0)
    with pytest.raises(RuntimeError, match="reset"):
        w.step(act(w))


def test_partial_reset_leaves_other_envs_untouched():
    w = World("s2_1", SimConfig.default(spawn="random"), num_envs=6, seed=3)
    rng = np.random.default_rng(0)
    for _ in range(5):
        w.step(np.stack([rng.integers(0, n, size=(6, w.n_agents)) for n in (5, 3, 2)], -1))
    keep = np.array([True, False, True, False, False, True])
    before = {k: getattr(w, k).copy() for k in ("pos", "heading", "goal", "t", "alive", "path_length")}
    obs_before = w.observe()
    obs = w.reset(~keep)
    for k, v in before.items():
        np.testing.assert_array_equal(getattr(w, k)[keep], v[keep], err_msg=k)
    for k in obs:
        np.testing.assert_array_equal(obs[k][keep], obs_before[k][keep])
    assert (w.t[~keep] == 0).all() and (w.path_length[~keep] == 0).all()


def _trajectory(seed):
    w = World("s1", SimConfig.default(spawn="random"), num_envs=4, seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(40):
        a = np.stack([rng.integers(0, n, size=(4, 5)) for n in (5, 3, 2)], -1)
        r = w.step(a)
        out.append(np.concatenate([w.pos.ravel(), r.reward.ravel()]))
        if (r.terminated | r.truncated).any():
            w.reset(r.terminated | r.truncated)
    return np.stack(out)


def test_same_seed_gives_identical_trajectories():
    np.testing.assert_array_equal(_trajectory(11), _trajectory(11))
    assert not np.array_equal(_trajectory(11), _trajectory(12))


def _run(world, actions):
    """Step `world` through `actions`, resetting ended episodes; everything observable, per step."""
    out = []
    for a in actions:
        r = world.step(a)
        ended = r.terminated | r.truncated
        obs = np.concatenate([v.reshape(len(a), -1) for v in r.observation.values()], axis=-1)
        out.append(np.concatenate([world.pos.ravel(), r.reward.ravel(), r.group_reward.ravel(), obs.ravel()]))
        if ended.any():
            world.reset(ended)
    return np.stack(out)


def test_a_restored_state_continues_the_episodes_exactly():
    # Random spawns, 4 s episodes (resets draw from the saved generator), inducement events and the
    # geodesic progress reward running across the save.
    config = SimConfig.default(
        spawn="random", episode_length=4.0, rewards={"goal_progress_per_metre": 0.1, "progress_distance": "geodesic"}
    )
    rng = np.random.default_rng(0)
    actions = np.stack([rng.integers(0, n, size=(70, 6, 5)) for n in (5, 3, 2)], -1)
    world = World("s2_1", config, num_envs=6, seed=3)
    _run(world, actions[:25])
    state = world.state_dict()
    expected = _run(world, actions[25:])
    assert world.inducer_events.sum() + world.reminders_used.sum() > 0
    other = World("s2_1", config, num_envs=6, seed=999)
    other.load_state_dict(state)
    np.testing.assert_array_equal(_run(other, actions[25:]), expected)
    # The state is a copy: stepping the world it came from does not change it.
    again = World("s2_1", config, num_envs=6, seed=5)
    again.load_state_dict(state)
    np.testing.assert_array_equal(_run(again, actions[25:]), expected)


def test_a_state_from_another_setup_is_refused_naming_the_array():
    state = World("s1", num_envs=4).state_dict()
    with pytest.raises(ValueError, match=r"'alive' has shape \(4, 5\), this world's is \(3, 5\) \(num_envs=3"):
        World("s1", num_envs=3).load_state_dict(state)


@pytest.mark.parametrize("name", ["s1", "s2_1", "s2_2", "s3"])
def test_random_spawns_never_overlap_and_respect_goal_distance(name):
    config = SimConfig.default(spawn="random")
    w = World(name, config, num_envs=300, seed=5)
    from inducenav.sim import geometry

    assert not geometry.boxes_overlap_boxes(w.pos, w.heading, config.agent.half_extents).any()
    assert not geometry.boxes_overlap_segments(w.pos, w.heading, config.agent.half_extents, w.walls).any()
    assert (np.linalg.norm(w.goal - w.pos, axis=-1) >= config.min_goal_distance).all()
    region = w.scenario.random_region
    assert (w.pos >= region[:2]).all() and (w.pos <= region[2:]).all()
    assert (w.goal >= region[:2]).all() and (w.goal <= region[2:]).all()
    # Spawns vary between environments.
    assert np.unique(w.pos[:, 0, 0]).size == 300


def test_set_spawn_uses_the_scenario_poses():
    w = World("s3", num_envs=3)
    np.testing.assert_allclose(w.pos, np.broadcast_to(w.scenario.spawns[:, :2], w.pos.shape))
    np.testing.assert_allclose(w.goal, np.broadcast_to(w.scenario.goals, w.goal.shape))


def test_bad_actions_are_rejected():
    w = make_world([((0.0, 0.0, 0.0), FAR)])
    with pytest.raises(ValueError, match="shape"):
        w.step(np.zeros((1, 2, 3), dtype=int))
    with pytest.raises(ValueError, match="out of range"):
        w.step(np.array([[[5, 0, 0]]]))


def test_scenario_dict_round_trip():
    w = World(room([((0.0, 0.0, 0.0), FAR)]), num_envs=2)
    assert w.n_agents == 1 and w.pos.shape == (2, 1, 2)


def test_the_simulator_never_imports_torch():
    import subprocess
    import sys

    code = "import sys, inducenav.sim; w = inducenav.sim.World('s3'); assert 'torch' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


SHAPED = {"rewards": {"goal_progress_per_metre": 0.1, "on_goal_per_second": 0.0}}


def test_goal_progress_shaping_pays_for_distance_gained_and_cannot_be_farmed():
    # Goal 6 m ahead: each forward step gains 0.14 m -> +0.014; a step back loses 0.07 m.
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0))], **SHAPED)
    assert w.step(act(w, linear=1)).reward[0, 0] == pytest.approx(0.014)
    assert w.step(act(w, linear=2)).reward[0, 0] == pytest.approx(-0.007)
    # A closed loop (forward, turn, ... back to the start) sums to zero.
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0))], **SHAPED)
    total = 0.0
    for linear in (1, 3, 2, 4):  # forward 0.14, left, backward 0.07 twice, right
        for _ in range(2 if linear == 2 else 1):
            total += w.step(act(w, linear=linear)).reward[0, 0]
    np.testing.assert_allclose(w.pos[0, 0], [0.0, 0.0], atol=1e-12)
    assert total == pytest.approx(0.0, abs=1e-12)


def test_goal_progress_shaping_is_off_by_default_and_a_crash_earns_only_its_penalty():
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0))], rewards={"on_goal_per_second": 0.0})
    assert w.step(act(w, linear=1)).reward[0, 0] == 0.0
    w = make_world([((0.0, 0.0, 0.0), (6.0, 0.0))], walls=[(2.0, -1.0, 2.0, 1.0)], **SHAPED)
    rewards = [w.step(act(w, linear=1)).reward[0, 0] for _ in range(12)]
    np.testing.assert_allclose(rewards[:11], 0.014)
    assert rewards[11] == pytest.approx(-1.0)  # the crash step: the penalty, no progress


def test_stagger_cuts_each_running_episode_at_its_drawn_step_then_the_next_runs_full_length():
    world = World("s1", SimConfig.default(episode_length=2.0), num_envs=64, seed=0)  # 20 steps
    world.stagger(np.random.default_rng(1))
    limits = world.episode_limit.copy()
    assert limits.min() >= 1 and limits.max() <= world.max_steps and len(np.unique(limits)) > 10
    standing = np.zeros((64, world.n_agents, 3), dtype=np.int64)  # on the circle, nobody moves: no crash
    first_end = np.full(64, -1)
    for step in range(1, 2 * world.max_steps + 1):
        result = world.step(standing)
        assert not result.terminated.any()
        first_end = np.where(result.truncated & (first_end < 0), step, first_end)
        if step == world.max_steps:
            np.testing.assert_array_equal(first_end, limits)  # each cut where it was drawn, none later
            assert (world.episode_limit[limits < world.max_steps] == world.max_steps).all()
        world.reset(result.truncated)
    # the episodes after the first run the full 20 steps: the second ends 20 steps after the first
    assert (world.t == (2 * world.max_steps - limits) % world.max_steps).all()


def test_a_state_saved_before_staggering_existed_loads_with_full_length_episodes():
    world = World("s1", num_envs=4)
    world.stagger(np.random.default_rng(0))
    state = world.state_dict()
    del state["arrays"]["episode_limit"]
    world.load_state_dict(state)
    assert (world.episode_limit == world.max_steps).all()
