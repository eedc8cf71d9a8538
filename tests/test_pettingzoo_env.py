"""The PettingZoo parallel environment: PettingZoo's API and seed tests, masks, crashes, statistics."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from inducenav.envs.pettingzoo_env import InduceNavParallelEnv, parallel_env
from inducenav.sim import ConfigError, SimConfig, available_scenarios, load_scenario
from inducenav.sim.config import CONF_DIR

SPAWNS = ("set", "random")

#: Agent 0 faces a wall 1 m ahead (heading +x); agent 1 stands well clear of everything.
WALL_AHEAD = {
    "name": "wall_ahead",
    "n_agents": 2,
    "room": [15.0, 15.0],
    "walls": [[1.0, -1.0, 1.0, 1.0]],
    "agents": [{"spawn": [0.0, 0.0, 0.0], "goal": [5.0, 5.0]}, {"spawn": [-3.0, -3.0, 0.0], "goal": [-5.0, -5.0]}],
}

#: Two agents 2 m apart, facing each other.
HEAD_ON = {
    "name": "head_on",
    "n_agents": 2,
    "room": [15.0, 15.0],
    "walls": [],
    "agents": [{"spawn": [-1.0, 0.0, 0.0], "goal": [5.0, 5.0]}, {"spawn": [1.0, 0.0, 180.0], "goal": [-5.0, -5.0]}],
}

FORWARD = (1, 0, 0)
NOOP = (0, 0, 0)


def flat_world_obs(env: InduceNavParallelEnv) -> dict[str, np.ndarray]:
    obs = env.world.observe()
    return {
        agent: np.concatenate([obs["rays"][0, i].ravel(), obs["goal"][0, i], obs["status"][0, i]]).astype(np.float32)
        for i, agent in enumerate(env.possible_agents)
    }


def run_until_done(env, policy):
    """Step with `policy(step, agents) -> actions` until no agent is left; returns the last step's output."""
    k = 0
    while env.agents:
        out = env.step(policy(k, list(env.agents)))
        k += 1
    return k, out


# ---------------------------------------------------------------------- PettingZoo's own tests
@pytest.mark.parametrize("spawn", SPAWNS)
@pytest.mark.parametrize("scenario", available_scenarios())
def test_parallel_api(scenario, spawn):
    env = parallel_env(scenario, spawn=spawn, seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # PettingZoo reports API slips as warnings
        parallel_api_test(env, num_cycles=env.config.max_steps + 10)


@pytest.mark.parametrize("spawn", SPAWNS)
@pytest.mark.parametrize("scenario", available_scenarios())
def test_parallel_seed(scenario, spawn):
    parallel_seed_test(lambda: parallel_env(scenario, spawn=spawn))


def test_whole_episodes_are_deterministic_under_a_seed():
    # PettingZoo's seed test stops after one step (it tests `any(terminations)` on the dict's keys).
    def rollout(env, seed):
        observations, _ = env.reset(seed=seed)
        for i, agent in enumerate(env.possible_agents):
            env.action_space(agent).seed(seed + i)
        trace = [observations]
        while env.agents:
            out = env.step({agent: env.action_space(agent).sample() for agent in env.agents})
            trace.append(out)
        return trace

    def same(a, b):
        if isinstance(a, dict):
            return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
        if isinstance(a, (tuple, list)):
            return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
        return np.array_equal(a, b)

    first = rollout(parallel_env("s1", spawn="random"), 7)
    assert same(first, rollout(parallel_env("s1", spawn="random"), 7))
    assert not same(first[0], rollout(parallel_env("s1", spawn="random"), 8)[0])


def test_constructor_seed_matches_reset_seed():
    a, _ = parallel_env("s2_1", spawn="random", seed=3).reset()
    b, _ = parallel_env("s2_1", spawn="random").reset(seed=3)
    assert all(np.array_equal(a[k], b[k]) for k in a)


# ---------------------------------------------------------------------- spaces and construction
def test_spaces_and_agents():
    env = parallel_env("s1")
    assert env.possible_agents == [f"agent_{i}" for i in range(5)]
    assert env.agents == []  # until reset
    observations, infos = env.reset()
    assert env.agents == env.possible_agents and env.agents is not env.possible_agents
    space = env.observation_space("agent_0")
    assert space is env.observation_space("agent_0")
    assert env.action_space("agent_0") is env.action_space("agent_0")
    assert env.action_space("agent_0") is not env.action_space("agent_1")
    assert space.shape == (15 * 5 + 2 + 3,) and space.dtype == np.float32
    assert np.all(space.low[:75] == 0) and np.all(space.high[:75] == 1)
    np.testing.assert_array_equal(space.low[75:], [0, -1, 0, 0, 0])
    np.testing.assert_array_equal(space.high[75:], [1, 1, 1, 1, 1])
    np.testing.assert_array_equal(env.action_space("agent_0").nvec, [5, 3, 2])
    assert all(space.contains(observations[a]) for a in env.agents)
    assert env.metadata["name"] == "inducenav_v0" and env.metadata["render_fps"] == pytest.approx(10.0)
    assert parallel_env("s1", dt=0.05).metadata["render_fps"] == pytest.approx(20.0)


def test_the_goal_angle_as_cosine_and_sine_adds_one_float_in_minus_one_to_one():
    env = parallel_env("s1", goal_angle_encoding="cos_sin", spawn="random", seed=3)
    space = env.observation_space("agent_0")
    assert space.shape == (15 * 5 + 3 + 3,)
    np.testing.assert_array_equal(space.low[75:], [0, -1, -1, 0, 0, 0])
    np.testing.assert_array_equal(space.high[75:], [1, 1, 1, 1, 1, 1])
    observations, _ = env.reset()
    assert all(space.contains(observations[a]) for a in env.agents)


def test_config_forms():
    base = SimConfig.default(spawn="random")
    assert parallel_env("s3", base).config == base
    assert parallel_env("s3", {"spawn": "random"}).config == base
    assert parallel_env("s3", spawn="random").config == base
    both = parallel_env("s3", base, inducement={"enabled": False}).config
    assert both.spawn == "random" and not both.inducement.enabled
    both = parallel_env("s3", {"inducement": {"radius": 1.0}}, inducement={"enabled": False}).config
    assert both.inducement.radius == 1.0 and not both.inducement.enabled
    with pytest.raises(ConfigError, match="spwan"):
        parallel_env("s3", spwan="random")
    with pytest.raises(TypeError):
        parallel_env("s3", config=3)
    with pytest.raises(ValueError, match="render_mode"):
        parallel_env("s3", render_mode="human")


def test_scenario_forms():
    path = CONF_DIR / "scenario" / "s2_2.yaml"
    by_name, by_path = parallel_env("s2_2"), parallel_env(str(path))
    by_object = parallel_env(load_scenario("s2_2", SimConfig.default()))
    assert by_name.scenario == by_path.scenario == by_object.scenario
    assert parallel_env(WALL_AHEAD).possible_agents == ["agent_0", "agent_1"]


# ---------------------------------------------------------------------- observations, actions, rewards
def test_observations_match_the_world():
    env = parallel_env("s3", spawn="random", seed=1)
    observations, _ = env.reset()
    expected = flat_world_obs(env)
    for agent in env.agents:
        np.testing.assert_array_equal(observations[agent], expected[agent])
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(i)
    while env.agents:
        observations, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
        expected = flat_world_obs(env)
        for agent, obs in observations.items():
            assert obs.dtype == np.float32
            assert env.observation_space(agent).contains(obs)
            np.testing.assert_array_equal(obs, expected[agent])


def test_missing_agents_take_noop():
    env = parallel_env("s1")
    env.reset()
    pos, heading = env.world.pos.copy(), env.world.heading.copy()
    env.step({"agent_0": FORWARD})
    moved = np.linalg.norm(env.world.pos - pos, axis=-1)[0]
    assert moved[0] > 0 and np.all(moved[1:] == 0)
    np.testing.assert_array_equal(env.world.heading[0, 1:], heading[0, 1:])
    env.step({})
    with pytest.raises(KeyError, match="agent_9"):
        env.step({"agent_9": NOOP})
    with pytest.raises(ValueError, match="agent_0"):
        env.step({"agent_0": (1, 0)})
    with pytest.raises(ValueError, match="agent_0"):
        env.step({"agent_0": (1.0, 0.0, 0.0)})


def test_reward_is_individual_plus_group():
    env = parallel_env("s1", spawn="random", seed=2)
    env.reset()
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(i)
    while env.agents:
        _, rewards, _, _, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
        for agent, reward in rewards.items():
            info = infos[agent]
            assert reward == pytest.approx(info["individual_reward"] + info["group_reward"])
            assert info["group_reward"] == pytest.approx(env.config.rewards.group_penalty_per_second * env.config.dt)


# ---------------------------------------------------------------------- action mask
@pytest.mark.parametrize("enabled", [True, False])
def test_action_mask_blocks_voice_without_inducement(enabled):
    env = parallel_env("s3", inducement={"enabled": enabled})
    expected = np.ones(10, dtype=bool)
    expected[-1] = enabled
    _, infos = env.reset()
    for info in infos.values():
        mask = info["action_mask"]  # gymnasium's MultiDiscrete format: one int8 array per branch
        assert isinstance(mask, tuple) and [m.shape for m in mask] == [(5,), (3,), (2,)]
        assert all(m.dtype == np.int8 for m in mask)
        np.testing.assert_array_equal(np.concatenate(mask), expected)
    _, _, _, _, infos = env.step({})
    for info in infos.values():
        np.testing.assert_array_equal(np.concatenate(info["action_mask"]), expected)
    # The info's mask goes straight into the space's sampler, which never picks the masked choice.
    space = env.action_space("agent_0")
    space.seed(0)
    picks = np.array([space.sample(mask=infos["agent_0"]["action_mask"]) for _ in range(50)])
    assert picks[:, 2].any() == enabled


@pytest.mark.parametrize("enabled", [True, False])
def test_a_flat_action_mask_lets_torchrls_pettingzoo_wrapper_run_the_env(enabled):
    """TorchRL's `PettingZooWrapper` builds its specs with `torch.as_tensor` on the infos: gymnasium's ragged
    per-branch masks fail there ("expected sequence of length 5 at dim 1 (got 3)"), the flat one does not."""
    from torchrl.envs import PettingZooWrapper
    from torchrl.envs.utils import check_env_specs

    flat = parallel_env("s3", seed=0, spawn="random", action_mask_format="flat", inducement={"enabled": enabled})
    _, infos = flat.reset()
    mask = infos["agent_0"]["action_mask"]
    assert mask.dtype == bool and mask.shape == (10,) and mask[-1] == enabled
    wrapped = PettingZooWrapper(flat, use_mask=True, done_on_any=False)
    check_env_specs(wrapped)
    td = wrapped.rollout(40, break_when_any_done=False)
    assert td["agent", "action_mask"].shape == (40, 3, 10)
    live = td["agent", "mask"]  # the wrapper's agents still in the episode (it unmasks everything of the others)
    assert bool(td["agent", "action_mask"][..., -1][live].any()) == enabled  # the ablation's voice: masked
    with pytest.raises(ValueError, match="action_mask_format='ragged' is not allowed"):
        parallel_env("s3", action_mask_format="ragged")


# ---------------------------------------------------------------------- crashes and episode ends
def test_crashed_agent_leaves_and_pays_the_collision_penalty():
    env = parallel_env(WALL_AHEAD)
    env.reset()
    cfg = env.config
    # Front face at depth/2, 1 m from the wall: the crash is on the sub-step the front passes x = 1.
    sub_steps = math.floor((1.0 - cfg.agent.depth / 2) / (cfg.agent.forward_speed * cfg.dt / cfg.substeps)) + 1
    crash_step = math.ceil(sub_steps / cfg.substeps)
    group = cfg.rewards.group_penalty_per_second * cfg.dt
    for k in range(1, crash_step + 1):
        _, rewards, terminations, truncations, infos = env.step({"agent_0": FORWARD})
        assert set(rewards) == {"agent_0", "agent_1"}
        assert terminations["agent_0"] == (k == crash_step)
        assert not any(truncations.values())
    assert rewards["agent_0"] == pytest.approx(cfg.rewards.collision + group)
    assert infos["agent_0"]["individual_reward"] == pytest.approx(cfg.rewards.collision)
    assert infos["agent_0"]["group_reward"] == pytest.approx(group)
    assert not terminations["agent_1"] and rewards["agent_1"] == pytest.approx(group)
    assert env.agents == ["agent_1"]
    # The step after: agent_0 is gone from every dict, and an action for it is ignored.
    observations, rewards, terminations, truncations, infos = env.step({"agent_0": FORWARD})
    for out in (observations, rewards, terminations, truncations, infos):
        assert set(out) == {"agent_1"}
    assert rewards["agent_1"] == pytest.approx(group)
    # The episode runs on for agent_1 and ends by truncation; its statistics count the crash.
    _, (_, _, terminations, truncations, infos) = run_until_done(env, lambda k, agents: {})
    assert truncations == {"agent_1": True} and terminations == {"agent_1": False}
    stats = infos["agent_1"]["episode"]
    assert stats["crashes_wall"] == 1 and stats["crashes_agent"] == 0
    assert stats["crashed"] is False and not stats["success"]
    np.testing.assert_array_equal(env.last_episode["crashed"], [True, False])


def test_all_crashed_ends_the_episode():
    env = parallel_env(HEAD_ON)
    env.reset()
    steps, (_, rewards, terminations, truncations, infos) = run_until_done(
        env, lambda k, agents: dict.fromkeys(agents, FORWARD)
    )
    assert steps < env.config.max_steps
    assert terminations == {"agent_0": True, "agent_1": True}
    assert truncations == {"agent_0": False, "agent_1": False}
    assert env.agents == []
    expected = env.world.episode_stats(np.array([True]))
    for i, agent in enumerate(env.possible_agents):
        stats = infos[agent]["episode"]
        assert set(stats) == set(expected) - {"env_index"}
        assert stats["crashes_agent"] == expected["crashes_agent"][0] == 2
        assert stats["crashed"] is True
        assert stats["episode_time"] == pytest.approx(steps * env.config.dt)
        assert stats["return"] == pytest.approx(expected["return"][0, i])
        assert rewards[agent] == pytest.approx(env.config.rewards.collision + infos[agent]["group_reward"])
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_penalize_mode_keeps_crashed_agents():
    env = parallel_env(WALL_AHEAD, collision="penalize", episode_length=2.0)
    env.reset()
    penalties = 0
    while env.agents:
        _, rewards, terminations, _, infos = env.step({"agent_0": FORWARD})
        assert not any(terminations.values())
        penalties += infos["agent_0"]["individual_reward"] == env.config.rewards.collision
    assert penalties > 0


@pytest.mark.parametrize("episode_length", [None, 2.5])
def test_truncation_at_the_time_limit(episode_length):
    overrides = {} if episode_length is None else {"episode_length": episode_length}
    env = parallel_env("s3", **overrides)
    cfg = env.config
    limit = round(cfg.episode_length / cfg.dt)
    env.reset()
    for k in range(1, limit + 1):
        _, _, terminations, truncations, infos = env.step({})
        assert not any(terminations.values())
        assert all(t == (k == limit) for t in truncations.values())
        assert all(("episode" in info) == (k == limit) for info in infos.values())
    assert set(truncations) == set(env.possible_agents)
    assert env.agents == []
    stats = infos["agent_0"]["episode"]
    assert stats["episode_time"] == pytest.approx(cfg.episode_length)
    assert stats["convergence_time"] == pytest.approx(cfg.episode_length) and not stats["success"]
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    observations, _ = env.reset()
    assert env.agents == env.possible_agents and set(observations) == set(env.possible_agents)


# ---------------------------------------------------------------------- episode statistics
@pytest.mark.parametrize("enabled", [True, False])
def test_voice_reminders_in_episode_stats(enabled):
    env = parallel_env("s3", inducement={"enabled": enabled})
    cooldown = round(env.config.inducement.cooldown / env.config.dt)
    presses = {0, 10, cooldown + 5}  # the press at step 10 falls in the cooldown and does nothing
    env.reset()

    def policy(k, agents):
        return {"agent_0": (0, 0, 1)} if k in presses else {}

    _, (observations, _, _, _, infos) = run_until_done(env, policy)
    used = 2 if enabled else 0
    assert infos["agent_0"]["episode"]["voice_reminders"] == used
    assert infos["agent_0"]["episode"]["inducer_events"] == used
    # Nobody stands within reach of agent 0 at its spawn in s3: every event is a failure.
    assert infos["agent_0"]["episode"]["inducer_successes"] == 0
    for agent in ("agent_1", "agent_2"):
        assert infos[agent]["episode"]["voice_reminders"] == 0
    expected = env.world.episode_stats(np.array([True]))
    for i, agent in enumerate(env.possible_agents):
        for key in ("voice_reminders", "inducer_events", "inducee_events", "path_length", "arrival_time", "return"):
            assert infos[agent]["episode"][key] == pytest.approx(expected[key][0, i])
        for key in ("success", "convergence_time", "crashes_wall", "crashes_agent", "group_return"):
            assert infos[agent]["episode"][key] == pytest.approx(expected[key][0])


def test_inducer_flag_is_observed():
    env = parallel_env("s3")
    env.reset()
    observations, *_ = env.step({"agent_0": (0, 0, 1)})
    assert observations["agent_0"][-2] == 1.0  # status: on goal, inducer, inducee
    assert observations["agent_1"][-2] == 0.0


# ---------------------------------------------------------------------- rendering
def test_render_rgb_array():
    pytest.importorskip("inducenav.envs.render")
    env = parallel_env("s3", render_mode="rgb_array")
    env.reset()
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.ndim == 3 and frame.shape[-1] == 3


def test_render_without_mode_returns_none():
    env = parallel_env("s3")
    env.reset()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert env.render() is None


def test_action_mask_tracks_voice_availability_when_asked():
    # S3: the target presses on the first step; blue and purple stand 1 m apart, within 2.5 m of
    # each other but 6 m from the target, so only the target's own choice becomes unavailable.
    env = parallel_env("s3", inducement={"mask_unavailable": True})
    _, infos = env.reset()
    assert all(info["action_mask"][2][1] for info in infos.values())
    _, _, _, _, infos = env.step({"agent_0": [0, 0, 1]})
    assert [bool(infos[a]["action_mask"][2][1]) for a in env.possible_agents] == [False, True, True]
    assert env.world.voice_available()[0].tolist() == [False, True, True]
