"""InduceNavEnv: specs, auto-reset, masks, crashed agents and episode statistics."""

import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from inducenav.envs import InduceNavEnv
from inducenav.sim import available_scenarios
from tests.conftest import room

WALL_AHEAD = room([((0.0, 0.0, 0.0), (5.0, 5.0)), ((-3.0, -3.0, 0.0), (-5.0, -5.0))], walls=[(1.0, -1.0, 1.0, 1.0)])


def fixed_policy(actions: torch.Tensor):
    """A policy that plays `actions[t]` ([T, B, N, 3]) on step t, cycling."""
    state = {"t": 0}

    def policy(td):
        td.set(("agents", "action"), actions[state["t"] % len(actions)].clone())
        state["t"] += 1
        return td

    return policy


def random_actions(T, B, N, seed=0, voice=True):
    g = torch.Generator().manual_seed(seed)
    nvec = torch.tensor([5, 3, 2 if voice else 1])
    return (torch.rand(T, B, N, 3, generator=g) * nvec).long()


@pytest.mark.parametrize("scenario", available_scenarios())
@pytest.mark.parametrize("spawn", ["set", "random"])
@pytest.mark.parametrize("inducement", [True, False])
def test_check_env_specs_for_every_variant(scenario, spawn, inducement):
    env = InduceNavEnv(scenario, num_envs=3, seed=1, spawn=spawn, inducement={"enabled": inducement})
    check_env_specs(env, seed=1)


def test_specs_with_the_goal_angle_as_cosine_and_sine():
    env = InduceNavEnv("s2_1", num_envs=3, seed=1, spawn="random", goal_angle_encoding="cos_sin")
    check_env_specs(env, seed=1)
    spec = env.observation_spec["agents", "observation", "goal"]
    assert spec.shape == (3, 5, 3)
    np.testing.assert_array_equal(spec.space.low[0, 0], [0.0, -1.0, -1.0])
    goal = env.reset()["agents", "observation", "goal"]
    np.testing.assert_allclose(goal[..., 1] ** 2 + goal[..., 2] ** 2, 1.0, atol=1e-5)


def test_keys_and_shapes():
    env = InduceNavEnv("s2_1", num_envs=4)
    td = env.reset()
    assert td.batch_size == torch.Size([4]) and td["agents"].batch_size == torch.Size([4, 5])
    assert td["agents", "observation", "rays"].shape == (4, 5, 15, 5)
    assert td["agents", "observation", "goal"].shape == (4, 5, 2)
    assert td["agents", "observation", "status"].shape == (4, 5, 3)
    assert td["agents", "action_mask"].shape == (4, 5, 10)
    assert env.action_key == ("agents", "action")
    assert set(env.reward_keys) == {("agents", "reward"), "group_reward"}
    assert env.full_action_spec[env.action_key].nvec.tolist()[0][0] == [5, 3, 2]


def test_rollout_300_steps_with_auto_reset():
    env = InduceNavEnv("s1", num_envs=4, seed=0, spawn="random", episode_length=5.0)
    td = env.rollout(300, fixed_policy(random_actions(64, 4, 5)), break_when_any_done=False)
    assert td.batch_size == torch.Size([4, 300])
    done = td["next", "done"].squeeze(-1)
    assert done.sum() >= 4 * (300 // 50)  # every env ended at least at each 5 s limit
    # The step after a done starts a fresh episode: step counters restart, everyone alive.
    b, t = torch.nonzero(done[:, :-1], as_tuple=True)
    assert td["agents", "alive"][b, t + 1].all()
    assert np.isfinite(td["next", "agents", "reward"].numpy()).all()


def test_no_inducement_masks_the_voice_choice():
    env = InduceNavEnv("s3", num_envs=8, seed=0, inducement={"enabled": False})
    td = env.reset()
    mask = td["agents", "action_mask"]
    assert not mask[..., 9].any() and mask[..., :9].all()
    # The spec's mask blocks it in rand_action as well.
    for _ in range(20):
        assert (env.rand_action(td)["agents", "action"][..., 2] == 0).all()
    # And pressing it anyway does nothing: the simulator ignores the voice branch.
    actions = torch.zeros(1, 8, 3, 3, dtype=torch.long)
    actions[..., 2] = 1
    out = env.rollout(5, fixed_policy(actions), break_when_any_done=False)
    assert (out["next", "agents", "observation", "status"][..., 1] == 0).all()
    assert env.world.reminders_used.sum() == 0
    # With inducement the mask lets it through.
    env = InduceNavEnv("s3", num_envs=2)
    assert env.reset()["agents", "action_mask"].all()


def test_crashed_agent_is_masked_and_earns_nothing_after_its_crash():
    env = InduceNavEnv(WALL_AHEAD, num_envs=1)
    actions = torch.zeros(1, 1, 2, 3, dtype=torch.long)
    actions[..., 0, 0] = 1  # agent 0 drives at the wall 1 m ahead: x + 0.325 > 1 after 10 sub-steps
    td = env.rollout(20, fixed_policy(actions), break_when_any_done=False)
    nxt = td["next", "agents"]
    crash = 4  # step 5 (index 4)
    assert nxt["alive"][0, :crash, 0].all() and not nxt["alive"][0, crash:, 0].any()
    assert nxt["terminated"][0, crash:, 0].all() and not nxt["terminated"][0, :crash, 0].any()
    assert nxt["done"][0, crash:, 0].all()
    assert nxt["reward"][0, crash, 0].item() == pytest.approx(-1.0)
    assert (nxt["reward"][0, crash + 1 :, 0] == 0).all()
    assert (nxt["observation", "rays"][0, crash:, 0] == 0).all()
    assert (nxt["observation", "goal"][0, crash:, 0] == 0).all()
    # The other agent plays on, and the episode (root done) is not over.
    assert nxt["alive"][0, :, 1].all() and not td["next", "done"].any()


def test_episode_statistics_match_the_simulator():
    env = InduceNavEnv("s3", num_envs=6, seed=2, spawn="random", episode_length=3.0)
    sim_records = []
    original_step = env.world.step

    def spy(actions):
        result = original_step(actions)
        if result.episodes is not None:
            sim_records.append(result.episodes)
        return result

    env.world.step = spy
    td = env.rollout(90, fixed_policy(random_actions(32, 6, 3, seed=3)), break_when_any_done=False)
    done = td["next", "done"].squeeze(-1)
    # Time-major order, as the simulator reported them: (step, env) pairs.
    step, env_index = torch.nonzero(done.T, as_tuple=True)
    ep = td["next", "episode"][env_index, step]
    agent_ep = td["next", "agents", "episode"][env_index, step]
    sim = {k: np.concatenate([r[k] for r in sim_records]) for k in sim_records[0]}
    assert len(sim["env_index"]) == int(done.sum())
    np.testing.assert_array_equal(sim["env_index"], env_index.numpy())
    np.testing.assert_array_equal(ep["success"].numpy(), sim["success"])
    np.testing.assert_allclose(ep["convergence_time"].numpy(), sim["convergence_time"], rtol=1e-6)
    np.testing.assert_array_equal(ep["crashes_wall"].numpy(), sim["crashes_wall"])
    np.testing.assert_array_equal(agent_ep["voice_reminders"].numpy(), sim["voice_reminders"])
    np.testing.assert_allclose(agent_ep["path_length"].numpy(), sim["path_length"], rtol=1e-6)
    np.testing.assert_allclose(agent_ep["return"].numpy(), sim["return"], rtol=1e-5, atol=1e-6)
    # Each episode's summed rewards equal its reported return (the env drops nothing).
    rewards = td["next", "agents", "reward"].squeeze(-1)
    for e in range(6):
        ends = done[e].nonzero().squeeze(-1).tolist()
        for start, end in zip([-1] + ends[:-1], ends, strict=True):
            np.testing.assert_allclose(
                rewards[e, start + 1 : end + 1].sum(0).numpy(),
                td["next", "agents", "episode", "return"][e, end].numpy(),
                atol=1e-5,
            )


def test_seeding_is_deterministic():
    def run(seed):
        env = InduceNavEnv("s2_2", num_envs=3, spawn="random")
        env.set_seed(seed)
        return env.rollout(40, fixed_policy(random_actions(40, 3, 5)), break_when_any_done=False)

    a, b, c = run(5), run(5), run(6)
    assert torch.equal(a["next", "agents", "observation", "rays"], b["next", "agents", "observation", "rays"])
    assert not torch.equal(a["agents", "observation", "goal"], c["agents", "observation", "goal"])


def test_partial_reset_through_reset_key():
    env = InduceNavEnv("s1", num_envs=3, spawn="random", seed=0)
    env.reset()
    td = env.rollout(5, fixed_policy(random_actions(5, 3, 5)), break_when_any_done=False)
    last = td[:, -1]["next"].clone()
    before = env.world.pos.copy()
    last.set("_reset", torch.tensor([[True], [False], [False]]))
    out = env.reset(last)
    np.testing.assert_array_equal(env.world.pos[1:], before[1:])
    assert env.world.t[0] == 0 and (env.world.t[1:] == 5).all()
    assert torch.equal(out["agents", "observation", "rays"][1:], last["agents", "observation", "rays"][1:])


def test_a_group_level_reset_resets_the_environments_whose_agents_are_all_flagged():
    """Only `("agents", "_reset")`, no root key: environment 0 has every agent flagged and resets, environment
    1 one agent only (a crash) and goes on, environment 2 none (it used to reset all three)."""
    env = InduceNavEnv("s1", num_envs=3, spawn="random", seed=0)
    env.reset()
    td = env.rollout(5, fixed_policy(random_actions(5, 3, 5)), break_when_any_done=False)
    last = td[:, -1]["next"].clone()
    flags = torch.zeros(3, 5, 1, dtype=torch.bool)
    flags[0] = True
    flags[1, 2] = True
    last.set(("agents", "_reset"), flags)
    env.reset(last)
    assert env.world.t[0] == 0 and (env.world.t[1:] == 5).all()


def test_a_loaded_world_state_is_continued_by_the_next_reset():
    # Crashes and reminders happen in 60 random steps of S3: the restored episodes keep them.
    env = InduceNavEnv("s3", num_envs=4, spawn="random", seed=1)
    td = env.rollout(60, fixed_policy(random_actions(60, 4, 3)), break_when_any_done=False)
    assert (~env.world.alive).any() and env.world.reminders_used.sum() > 0  # the restore has both to keep
    state = env.world_state()
    assert isinstance(state["arrays"]["pos"], torch.Tensor)
    fresh = InduceNavEnv("s3", num_envs=4, spawn="random", seed=2)
    fresh.load_world_state(state)
    out = fresh.reset()
    current = td[:, -1]["next"]
    for key in (("agents", "observation", "rays"), ("agents", "observation", "goal"), ("agents", "alive")):
        assert torch.equal(out[key], current[key]), key
    assert torch.equal(out["agents", "action_mask"], current["agents", "action_mask"])
    np.testing.assert_array_equal(fresh.world.t, env.world.t)
    # Only the first reset continues; the next starts new episodes.
    fresh.reset()
    assert (fresh.world.t == 0).all()


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError, match="render_mode"):
        InduceNavEnv("s3", render_mode="human")
    with pytest.raises(ValueError, match="inducement.radus"):
        InduceNavEnv("s3", inducement={"radus": 1.0})


def test_mask_unavailable_masks_the_voice_choice_while_a_press_would_do_nothing():
    env = InduceNavEnv("s1", num_envs=4, seed=0, spawn="random", inducement={"mask_unavailable": True})
    actions = torch.zeros(1, 4, 5, 3, dtype=torch.long)
    actions[..., 2] = 1  # everyone presses on every step
    out = env.rollout(30, fixed_policy(actions), break_when_any_done=False)
    voice = out["agents", "action_mask"][..., 9]  # [B, T, N]: the mask each action was taken under
    assert voice[:, 0].all()  # a fresh episode: everyone may press
    assert not voice[:, 1:].any()  # then cooldown (or being an inducee) for the next 3 s
    # The last mask is the simulator's own availability.
    np.testing.assert_array_equal(
        out["next", "agents", "action_mask"][:, -1, :, 9].numpy(), env.world.voice_available()
    )
