"""Behavioural cloning: the scripted S3 and S2 demonstrators, their demonstrations, the loss and training."""

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from inducenav.envs.torchrl_env import InduceNavEnv
from inducenav.evaluation.rollout import run_episodes
from inducenav.evaluation.scripted import (
    BACKWARD,
    COUNTER_CLOCKWISE,
    FORWARD,
    LEFT,
    NO_MOVE,
    NO_TURN,
    S2Demonstrator,
    SteppingAsideBlockers,
    give_way,
    s3_demonstrator,
    walk_to,
)
from inducenav.objectives.behavioral_cloning import BehavioralCloningLoss
from inducenav.sim import ACTION_NVEC, ConfigError, SimConfig
from inducenav.training.config import ImitationConfig, algo_config, curiosity_config, model_config
from inducenav.training.demonstrations import record_demonstrations
from inducenav.training.trainer import POCATrainer
from tests.test_config import composed
from tests.test_training import KillAt

SMALL_MODEL = {
    "actor": {"hidden_units": 32, "num_layers": 2, "hyper_units": 8},
    "critic": {"hidden_units": 32, "num_layers": 1},
}


def test_the_s3_demonstrator_converges_when_the_target_arrives():
    config = SimConfig.default()
    env = InduceNavEnv("s3", config, num_envs=2)
    log = run_episodes(s3_demonstrator(env), "s3", config, 2, env=env)
    for r in log.records:
        # 9.5 m from (-5, 0) to the edge of the goal disc at 1.4 m/s: 68 steps (it calls without
        # stopping); the blockers are back on their goals before that.
        assert r["success"] and r["convergence_time"] == pytest.approx(6.8)
        assert r["arrival_time_0"] == pytest.approx(6.8)
        assert r["voice_reminders_0"] == 1 and r["inducer_successes_0"] == 1
        assert not (r["crashed_0"] or r["crashed_1"] or r["crashed_2"])
        assert r["voice_reminders_1"] == r["voice_reminders_2"] == 0


def test_the_blockers_back_away_only_while_called():
    env = InduceNavEnv("s3", SimConfig.default(), num_envs=1)
    env.reset()
    blockers = SteppingAsideBlockers(env)
    assert (blockers.actions() == 0).all()  # on their goals, nobody calling: stand
    action = np.zeros((1, 3, 3), dtype=np.int64)
    env.world.pos[0, 0] = (-1.3, 0.0)  # the target 1.3 m before the door calls
    action[0, 0, 2] = 1
    env.world.step(action)
    assert env.world.inducee()[0, 1:].all()
    assert (blockers.actions()[0, 1:, 0] == 2).all() and (blockers.actions()[0, 0] == 0).all()
    with pytest.raises(ValueError, match="clearance"):
        SteppingAsideBlockers(env, clearance=0.0)


@pytest.mark.parametrize("scenario", ["s2_2", "s2_1"])
def test_the_s2_corridor_demonstrator_calls_once_and_blue_makes_way(scenario):
    config = SimConfig.default()
    env = InduceNavEnv(scenario, config, num_envs=1)
    log = run_episodes(S2Demonstrator(env, "corridor"), scenario, config, 1, env=env)
    r = log.records[0]
    assert r["success"] and r["convergence_time"] == pytest.approx(9.4)
    assert not any(r[f"crashed_{i}"] for i in range(5))
    assert r["voice_reminders_0"] == 1 and r["inducer_successes_0"] == 1  # 1 m closer in the event, farther goal
    assert r["inducee_events_1"] == 1  # blue heard it; it steps only about 0.4 m, short of the 1 m the rule asks
    assert sum(r[f"voice_reminders_{i}"] for i in range(1, 5)) == 0


@pytest.mark.parametrize("scenario", ["s2_2", "s2_1"])
def test_the_corridor_target_keeps_its_line_until_lane_from_x(scenario):
    # It walks on y = 0 (the spawn's line) through the corridor's mouth at x = -2.5, then at x >= -2.2 steps
    # seven 0.07 m strafes down to -0.49, while blue, called at 2.4 m, steps aside: it loses nothing
    # standing there, and with the sideways steps no longer taken at the spawn it converges 0.4 s sooner.
    config = SimConfig.default()
    env = InduceNavEnv(scenario, config, num_envs=1)
    log = run_episodes(S2Demonstrator(env, "corridor", lane_from_x=-2.2), scenario, config, 1, env=env, trajectories=1)
    r, target = log.records[0], log.trajectories[0].positions[:, 0]
    assert r["success"] and r["convergence_time"] == pytest.approx(9.0) and r["inducer_successes_0"] == 1
    before = target[:, 0] < -2.2
    assert np.abs(target[before, 1]).max() < 1e-6  # its line until then
    stepping = np.flatnonzero(~before)[:8]
    assert target[stepping, 1] == pytest.approx([-0.07 * k for k in range(8)], abs=1e-6)
    assert target[stepping, 0] == pytest.approx(target[stepping[0], 0])  # sideways steps only: it stands in x
    with pytest.raises(ValueError, match="lane_from_x=inf must be a finite x"):
        S2Demonstrator(env, "corridor", lane_from_x=float("inf"))


def margins_beside_blue(scenario, wall_y, **options):
    """(target's lane y, blue's heading in degrees, the target's room below, its room up to blue) when
    the scripted target comes beside a stepped-aside blue."""
    env = InduceNavEnv(scenario, SimConfig.default(), num_envs=1)
    demonstrator = S2Demonstrator(env, "corridor", **options)
    env.reset()
    w = env.world
    for _ in range(60):
        w.step(demonstrator.actions())
        if abs(w.pos[0, 0, 0] - w.pos[0, 1, 0]) < 0.1:  # the target beside blue
            break
    else:
        pytest.fail("the target never came beside blue")
    assert w.heading[0, 0] == pytest.approx(0.0)  # along the corridor: its 0.85 m width across
    depth, width = w.half_extents
    heading = w.heading[0, 1]
    blue_lowest = w.pos[0, 1, 1] - (depth * abs(math.sin(heading)) + width * abs(math.cos(heading)))
    target_y = w.pos[0, 0, 1]
    return target_y, math.degrees(heading), target_y - width + wall_y, blue_lowest - (target_y + width)


def test_the_corridor_leaves_the_target_a_fifth_of_a_metre_beside_a_stepped_aside_blue():
    # The documented margin (README): the target rests in its lane at y = -0.49 (seven 0.07 m strafes from
    # 0, within 4 cm of lane_y = -0.47), y in [-0.915, -0.065], 0.085 m above the wall at y = -1. Blue stops
    # at y = 0.414 heading 84 deg: its lowest corner 0.414 - (0.325 sin 84 + 0.425 cos 84) = 0.046.
    lane, heading, below, between = margins_beside_blue("s2_2", 1.0)
    assert lane == pytest.approx(-0.49) and heading == pytest.approx(84.0, abs=0.5)
    assert below == pytest.approx(0.085) and between == pytest.approx(0.111, abs=0.002)
    # In the 2.14 m corridor of s2_2_wide, blue's aside point 0.05 m higher: about 0.4 m to spare in all
    lane, heading, below, between = margins_beside_blue("s2_2_wide", 1.07, aside=(0.0, 0.55))
    assert lane == pytest.approx(-0.49) and below == pytest.approx(0.155)
    assert between == pytest.approx(0.25, abs=0.005)


def test_the_s2_demonstrators_solve_the_wide_corridor_as_the_narrow_one():
    config, silent = SimConfig.default(), SimConfig.default(inducement={"enabled": False})
    env = InduceNavEnv("s2_2_wide", config, num_envs=1)
    r = run_episodes(S2Demonstrator(env, "corridor", aside=(0.0, 0.55)), "s2_2_wide", config, 1, env=env).records[0]
    assert r["success"] and r["convergence_time"] == pytest.approx(9.4) and r["inducer_successes_0"] == 1
    env = InduceNavEnv("s2_2_wide", silent, num_envs=1)
    r = run_episodes(S2Demonstrator(env, "lower"), "s2_2_wide", silent, 1, env=env).records[0]
    assert r["success"] and r["convergence_time"] == pytest.approx(15.4)
    assert not any(r[f"crashed_{i}"] for i in range(5))


def test_the_s2_lower_route_demonstrator_never_calls_and_blue_stays():
    config = SimConfig.default(inducement={"enabled": False})
    env = InduceNavEnv("s2_2", config, num_envs=1)
    demonstrator = S2Demonstrator(env, "lower")
    env.reset()
    assert (demonstrator.actions()[0, 1] == 0).all()  # blue, on its goal, stands
    log = run_episodes(demonstrator, "s2_2", config, 1, env=env)
    r = log.records[0]
    # about 20.7 m round the U of walls (the corridor's straight line is 12 m) at 1.4 m/s, and turns
    assert r["success"] and r["convergence_time"] == pytest.approx(15.4)
    assert r["path_length_1"] == 0.0 and r["voice_reminders_0"] == 0
    assert not any(r[f"crashed_{i}"] for i in range(5))


def test_the_s2_upper_route_demonstrator_gives_way_to_the_upper_group_in_s2_1_only():
    config = SimConfig.default(inducement={"enabled": False})
    env = InduceNavEnv("s2_1", config, num_envs=1)
    r = run_episodes(S2Demonstrator(env, "upper"), "s2_1", config, 1, env=env).records[0]
    assert r["success"] and r["convergence_time"] == pytest.approx(12.9)
    assert r["path_length_1"] == 0.0 and r["voice_reminders_0"] == 0
    # S2-2 closes the upper route: a run cloning it there is refused before training
    with pytest.raises(ConfigError, match="'s2_upper_route' converges in 0% .* imitation.min_success"):
        trainer_on("s2_2", ImitationConfig(enabled=True, demonstrator="s2_upper_route", episodes=2), inducement=False)


def test_the_s2_demonstrator_refuses_a_route_it_does_not_know_and_other_layouts():
    env = InduceNavEnv("s2_2", SimConfig.default(), num_envs=1)
    with pytest.raises(ValueError, match="route='middle' is not allowed"):
        S2Demonstrator(env, "middle")
    with pytest.raises(ValueError, match="5 agents, the scenario has 3"):
        S2Demonstrator(InduceNavEnv("s3", SimConfig.default(), num_envs=1), "corridor")


def test_each_demonstrators_conf_file_lists_its_options_with_the_scripts_defaults():
    # conf/imitation/<name>.yaml is where a run reads the geometry from: it must name every option the
    # demonstrator takes, with the value the script uses when built without it (no drift between the two).
    import inspect

    from inducenav.evaluation.scripted import DEMONSTRATORS
    from inducenav.training.config import load_group

    conf = Path(__file__).resolve().parents[1] / "conf" / "imitation"
    groups = [load_group("imitation", f.stem) for f in sorted(conf.glob("*.yaml")) if f.stem != "off"]
    files = {group["demonstrator"]: group for group in groups}
    assert set(files) == set(DEMONSTRATORS) and len(groups) == len(files)
    for name, demonstrator in DEMONSTRATORS.items():
        options = files[name]["options"]
        assert sorted(options) == sorted(demonstrator.options), name
        build = demonstrator.build
        signature = inspect.signature(build.func if hasattr(build, "func") else build)
        for key, value in options.items():
            default = signature.parameters[key].default
            if default is None or value is None:  # an option off by default (lane_from_x)
                assert value is default is None, (name, key)
                continue
            assert np.allclose(np.asarray(value, dtype=float), np.asarray(default, dtype=float)), (name, key)


def test_the_demonstrators_geometry_comes_from_its_options():
    from inducenav.evaluation.scripted import DEMONSTRATORS

    def blues_highest_y(**options):
        env = InduceNavEnv("s2_2", SimConfig.default(), num_envs=1)
        demonstrator = DEMONSTRATORS["s2_corridor"].build(env, **options)
        env.reset()
        highest = -np.inf
        for _ in range(100):
            env.world.step(demonstrator.actions())
            highest = max(highest, env.world.pos[0, 1, 1])
        return highest

    # blue stops within 0.1 m of the aside point, short of it in y (it arrives at a slant)
    assert 0.4 < blues_highest_y() < 0.5 < blues_highest_y(aside=[0.0, 0.6]) < 0.6
    # the option reaches the recording too: S3's target presses as long, but later
    first = record_demonstrations("s3", SimConfig.default(), "s3_scripted", episodes=1)
    later = record_demonstrations("s3", SimConfig.default(), "s3_scripted", episodes=1, options={"call_distance": 5.9})
    presses = [torch.nonzero(d.samples.get(("agents", "action"))[:, 0, 2] == 1).flatten() for d in (first, later)]
    assert len(presses[0]) == len(presses[1]) == 7 and (presses[1] > presses[0]).all()


@pytest.mark.parametrize(
    ("demonstrator", "options", "message"),
    [
        ("s2_corridor", {"aside": [0.0, 0.5, 1.0]}, r"aside=\[0.0, 0.5, 1.0\] must be \[x, y\]"),
        ("s2_lower_route", {"lower_waypoints": [[-3.3, -6.5]]}, r"lower_waypoints=.* must be \[\[x, y\], \[x, y\]\]"),
        ("s2_corridor", {"priority": [4, 4, 3]}, "must list distinct agents among 1-4"),
        ("s2_corridor", {"lane_from_x": "mouth"}, "lane_from_x='mouth' must be a finite x"),
        ("s2_upper_route", {"give_way_distance": 0.0}, "give_way_distance=0.0 must be > 0"),
        ("s3_scripted", {"call_distance": -1.0}, "call_distance=-1.0 must be > 0"),
        ("s2_corridor", {"lower_waypoints": [[0, 0], [1, 1]]}, r"\['lower_waypoints'\] not allowed: .* \['aside', "),
    ],
)
def test_bad_demonstrator_options_are_refused_naming_the_option(demonstrator, options, message):
    scenario = "s3" if demonstrator == "s3_scripted" else "s2_2"
    refused = rf"imitation.demonstrator='{demonstrator}' with imitation.options=.*{message}"
    with pytest.raises(ConfigError, match=refused):
        record_demonstrations(scenario, SimConfig.default(), demonstrator, episodes=1, options=options)


def test_options_of_another_demonstrator_are_refused_when_the_config_is_read():
    from inducenav.config import to_objects

    corridor = ("+experiment=s2_2_inducement", "imitation=s2_corridor")
    options = to_objects(composed(*corridor))["imitation"].options
    assert options["aside"] == [0.0, 0.5] and options["lane_y"] == -0.47
    refused = (
        r"imitation.options for imitation.demonstrator='s2_lower_route': "
        r"\['aside', 'lane_from_x', 'lane_y'\] not allowed"
    )
    with pytest.raises(ConfigError, match=refused):
        to_objects(composed(*corridor, "imitation.demonstrator=s2_lower_route"))
    moved = to_objects(composed(*corridor, "imitation.options.aside=[0.0,0.6]"))
    assert moved["imitation"].options["aside"] == [0.0, 0.6]


def one_agent_world(heading_deg):
    env = InduceNavEnv("s1", SimConfig.default(), num_envs=1)
    env.reset()
    w = env.world
    w.pos[0, 0], w.heading[0, 0] = (0.0, 0.0), math.radians(heading_deg)
    return w


@pytest.mark.parametrize(
    ("point", "linear", "rotation"),
    [
        ((3.0, 0.0), FORWARD, NO_TURN),  # straight ahead
        ((3.0, 0.5), FORWARD, COUNTER_CLOCKWISE),  # 9.5 deg left: more than half a 12-degree turn step
        ((3.0, 0.1), FORWARD, NO_TURN),  # 1.9 deg: within half a step, no turn
        ((0.0, 3.0), NO_MOVE, COUNTER_CLOCKWISE),  # 90 deg left, far: turn in place
        ((0.0, 0.2), LEFT, NO_TURN),  # close: step sideways, no turn
        ((-1.0, 0.0), BACKWARD, NO_TURN),  # a metre behind: walk backward
        ((-3.0, 0.2), NO_MOVE, COUNTER_CLOCKWISE),  # far behind (176 deg left): turn round in place
        ((0.05, 0.05), NO_MOVE, NO_TURN),  # within the 0.1 m of arriving
    ],
)
def test_walk_to_chooses_by_hand_computed_cases(point, linear, rotation):
    w = one_agent_world(0.0)
    points = w.pos.copy()
    points[0, 0] = point
    go = np.zeros((1, w.n_agents), dtype=bool)
    go[0, 0] = True
    lin, rot = walk_to(w, points, go)
    assert (lin[0, 0], rot[0, 0]) == (linear, rotation)
    assert (lin[0, 1:] == NO_MOVE).all() and (rot[0, 1:] == NO_TURN).all()  # no go: stand


def test_give_way_holds_the_later_rank_while_an_earlier_one_is_ahead():
    w = one_agent_world(0.0)
    w.pos[0, 1], w.heading[0, 1] = (2.0, 0.0), math.pi  # agent 1 faces agent 0, 2 m away
    w.goal[0, 0], w.goal[0, 1] = (5.0, 0.0), (-5.0, 0.0)
    assert give_way(w, (0, 1), 3.0)[0, :2].tolist() == [True, False]
    assert give_way(w, (1, 0), 3.0)[0, :2].tolist() == [False, True]
    assert give_way(w, (0, 1), 1.5)[0, :2].tolist() == [True, True]  # farther than the distance
    w.goal[0, 0] = w.pos[0, 0]  # agent 0 stands on its goal: not waited for
    assert give_way(w, (0, 1), 3.0)[0, :2].tolist() == [True, True]


def test_demonstrations_hold_one_sample_per_live_agent_step_with_the_demonstrators_choice():
    demos = record_demonstrations("s3", SimConfig.default(), "s3_scripted", episodes=2)
    assert demos.success_rate == 1.0 and demos.convergence_time == pytest.approx(6.8)
    assert demos.samples.batch_size == torch.Size([2 * 300 * 3]) and demos.dropped_masked == 0
    action = demos.samples.get(("agents", "action"))
    assert action.shape == (1800, 1, 3)
    # the target presses while 6.3 to 5.3 m from its goal: after steps 27 to 33 of 0.14 m from 10 m
    assert int((action[..., 2] == 1).sum()) == 2 * 7
    assert demos.samples.get(("agents", "observation", "rays")).shape[:2] == (1800, 1)


def test_noisy_demonstrations_keep_the_demonstrators_choice_not_the_executed_one():
    demos = record_demonstrations("s3", SimConfig.default(), "s3_scripted", episodes=8, noise=0.3, seed=1)
    motion = demos.samples.get(("agents", "action"))[..., 0]
    assert not ((motion == 3) | (motion == 4)).any()  # it never strafes; the random slips did
    assert demos.success_rate < 1.0  # the slips were executed: some episodes went wrong
    assert demos.samples.numel() < 8 * 300 * 3  # crashed agents leave no samples


def test_an_unknown_demonstrator_is_refused():
    with pytest.raises(ConfigError, match="imitation.demonstrator='nobody'.*s3_scripted"):
        record_demonstrations("s3", SimConfig.default(), "nobody", episodes=1)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("episodes", 0, "imitation.episodes=0 must be > 0"),
        ("strength", -1.0, "imitation.strength=-1.0 must be >= 0"),
        ("steps", -5, "imitation.steps=-5 must be >= 0"),
        ("noise", 1.0, r"imitation.noise=1.0 must be in \[0, 1\)"),
        ("min_success", 2.0, r"imitation.min_success=2.0 must be in \[0, 1\]"),
        ("demonstrator", "x", "imitation.demonstrator='x' is not allowed"),
    ],
)
def test_bad_imitation_values_are_refused_naming_the_key(key, value, message):
    with pytest.raises(ConfigError, match=message):
        ImitationConfig(enabled=True, **{key: value}).validate()


def test_a_fresh_policy_is_near_uniform_and_the_loss_scales_with_its_strength():
    trainer = trainer_on("s3", imitation=None)
    demos = record_demonstrations("s3", SimConfig.default(), "s3_scripted", episodes=1)
    loss = BehavioralCloningLoss(trainer.policy, strength=0.25)
    out = loss(demos.samples[:512])
    # uniform over 5 x 3 x 2 choices: -log(1/30) per agent-step
    assert float(out["bc_nll"]) == pytest.approx(math.log(np.prod(ACTION_NVEC)), abs=0.05)
    assert float(out["loss_bc"].detach()) == pytest.approx(0.25 * float(out["bc_nll"]))


def test_cloning_learns_the_demonstrations_on_a_fixed_batch():
    trainer = trainer_on("s3", imitation=None)
    batch = record_demonstrations("s3", SimConfig.default(), "s3_scripted", episodes=1).samples
    loss = BehavioralCloningLoss(trainer.policy, strength=1.0)
    optimizer = torch.optim.Adam(trainer.actor_network.parameters(), lr=1e-3)
    first = loss(batch)
    for _ in range(300):
        optimizer.zero_grad()
        loss(batch)["loss_bc"].backward()
        optimizer.step()
    last = loss(batch)
    assert float(last["bc_nll"]) < 0.2 * float(first["bc_nll"])
    assert float(last["bc_accuracy"]) > 0.95


def trainer_on(scenario, imitation, inducement=True, **algo):
    return POCATrainer(
        scenario,
        SimConfig.default(inducement={"enabled": inducement}),
        algo_config(frames_per_batch=256, minibatch_size=64, **algo),
        model_config(**SMALL_MODEL),
        curiosity_config("off"),
        imitation=imitation,
        num_envs=8,
    )


class Recorder:
    def __init__(self):
        self.scalars = {}

    def log_scalar(self, name, value, step):
        self.scalars.setdefault(name, []).append(value)


def test_training_with_imitation_logs_and_lowers_the_cloning_loss():
    trainer = trainer_on("s3", ImitationConfig(enabled=True, episodes=2, strength=5.0, steps=0))
    trainer.loggers = [log := Recorder()]
    trainer.fit(256 * 6, progress=False)
    nll = log.scalars["train/loss/bc_nll"]
    assert len(nll) == 6 and nll[-1] < 0.5 * nll[0]
    assert log.scalars["train/schedule/bc_strength"] == [5.0] * 6
    assert log.scalars["train/imitation/demo_success_rate"][0] == 1.0


def test_the_cloning_weight_falls_linearly_over_its_steps_across_stages():
    trainer = trainer_on("s3", ImitationConfig(enabled=True, episodes=1, strength=0.5, steps=1000))
    assert [trainer.bc_strength(f) for f in (0, 500, 1000, 5000)] == pytest.approx([0.5, 0.25, 0.0, 0.0])
    trainer.fit(512, progress=False)
    assert trainer.bc_loss.strength.item() == pytest.approx(0.5 * (1 - 512 / 1000))


def test_a_demonstrator_that_does_not_solve_the_scenario_is_refused_before_training():
    # The S3 demonstrator walks straight at its goal; in S2-1 blue stands on its goal in the corridor.
    with pytest.raises(ConfigError, match="converges in 0% .* imitation.min_success=0.9"):
        trainer_on("s2_1", ImitationConfig(enabled=True, episodes=2))


def test_the_imitation_group_composes_and_needs_the_voice_reminder():
    from inducenav.config import to_objects

    cfg = composed("+experiment=s3_inducement", "imitation=s3_scripted")
    objs = to_objects(cfg)
    assert objs["imitation"].enabled and objs["imitation"].steps == 0 and objs["imitation"].strength == 0.5
    decaying = to_objects(composed("+experiment=s3_inducement", "imitation=s3_scripted", "imitation.steps=1000"))
    assert decaying["imitation"].steps == 1000
    assert to_objects(composed("+experiment=s3_inducement"))["imitation"].enabled is False
    with pytest.raises(ConfigError, match="env.inducement.enabled=false"):
        to_objects(composed("+experiment=s3_no_inducement", "imitation=s3_scripted"))
    # the lower route never calls: it may demonstrate the experiment without inducement
    silent = to_objects(composed("+experiment=s2_2_no_inducement", "imitation=s2_lower_route"))
    assert silent["imitation"].demonstrator == "s2_lower_route" and not silent["env"].inducement.enabled
    silent_ones = r"does not call \(\['s2_lower_route', 's2_upper_route'\]\)"
    with pytest.raises(ConfigError, match=r"'s2_corridor' calls .* " + silent_ones):
        to_objects(composed("+experiment=s2_2_no_inducement", "imitation=s2_corridor"))


def test_a_killed_run_with_imitation_resumes_to_the_same_weights(tmp_path):
    # The demonstrations are recorded again (the same for a seed) and the demonstration batches
    # are drawn from the torch RNG the checkpoint holds, so a resumed run ends where a whole one does.
    imitation = ImitationConfig(enabled=True, episodes=1, strength=0.5, steps=1000)
    whole = trainer_on("s3", imitation)
    whole.fit(256 * 3, progress=False)
    killed = trainer_on("s3", imitation)
    killed.loggers = [KillAt(256 * 2)]
    with pytest.raises(KeyboardInterrupt):
        killed.fit(256 * 3, checkpoint_dir=tmp_path / "c", checkpoint_interval=1, progress=False)
    resumed = trainer_on("s3", imitation)
    resumed.fit(256 * 3, checkpoint_dir=tmp_path / "c", resume=tmp_path / "c", progress=False)
    assert resumed.bc_loss.strength.item() == pytest.approx(whole.bc_loss.strength.item())
    for (k, a), (_, b) in zip(
        whole.actor_network.state_dict().items(), resumed.actor_network.state_dict().items(), strict=True
    ):
        assert torch.equal(a, b), k


def test_demonstrated_choices_the_mask_forbids_are_left_out():
    # With the voice masked while a press would do nothing, the target's presses after its call
    # (6 of its 7 in the calling metre) are forbidden choices: those agent-steps are dropped.
    config = SimConfig.default(inducement={"mask_unavailable": True})
    demos = record_demonstrations("s3", config, "s3_scripted", episodes=2)
    assert demos.dropped_masked == 2 * 6 and demos.samples.numel() == 2 * (300 * 3 - 6)
    assert int((demos.samples.get(("agents", "action"))[..., 2] == 1).sum()) == 2
    assert demos.success_rate == 1.0
