"""The training loop: learning on a small scenario, checkpoint and resume, divergence stop."""

import math

import pytest
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from inducenav.sim import ConfigError, SimConfig
from inducenav.training.config import algo_config, curiosity_config, model_config
from inducenav.training.trainer import POCATrainer, TrainingDivergedError
from tests.conftest import room

# Two agents 1 m from their goals in an open room: 4 steps forward put them on goal.
TWO_GOALS = room([((-0.5, 0.0, 0.0), (0.5, 0.0)), ((-0.5, 3.0, 0.0), (0.5, 3.0))], name="two_goals")


def tiny_trainer(curiosity="off", seed=0, frames_per_batch=256, **algo):
    """A trainer on TWO_GOALS; `curiosity` is a `conf/curiosity/` name or a `CuriosityConfig`."""
    return POCATrainer(
        TWO_GOALS,
        SimConfig.default(episode_length=4.0, inducement={"enabled": False}),
        algo_config(frames_per_batch=frames_per_batch, minibatch_size=64, **algo),
        model_config(
            actor={"hidden_units": 32, "num_layers": 2, "hyper_units": 8},
            critic={"hidden_units": 32, "num_layers": 1},
        ),
        curiosity_config(curiosity) if isinstance(curiosity, str) else curiosity,
        num_envs=8,
        seed=seed,
    )


def evaluate(trainer, episodes=32):
    """Mean team return per episode and success rate of the current stochastic policy."""
    env = trainer.make_env(num_envs=episodes, seed=123)
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        td = env.rollout(env.world.max_steps, trainer.policy, break_when_any_done=False)
    per_step = td["next", "agents", "reward"].squeeze(-1).sum(-1) + td["next", "group_reward"].squeeze(-1)
    success = td["next", "episode", "success"][..., -1]
    return float(per_step.sum(-1).mean()), float(success.float().mean())


@pytest.mark.parametrize("curiosity", ["off", "on"])
def test_a_seeded_tiny_run_improves_its_return(curiosity):
    trainer = tiny_trainer(curiosity, learning_rate=1e-3, learning_rate_schedule="constant")
    before, success_before = evaluate(trainer)
    metrics = trainer.fit(256 * 24, progress=False)
    after, success_after = evaluate(trainer)
    # A random policy rarely gets both agents on goal; the trained one does (measured: success
    # 0.1 -> 1.0, return -0.05 -> 0.0 without curiosity).
    assert success_after >= 0.6 and success_after > success_before + 0.3, (success_before, success_after)
    assert after > before + 0.02, (before, after)
    for key in (
        "loss/loss_objective",
        "loss/loss_value",
        "loss/loss_baseline",
        "loss/entropy",
        "value/explained_variance",
        "episode/success_rate",
        "schedule/learning_rate",
    ):
        assert key in metrics and math.isfinite(metrics[key]), key
    if curiosity == "on":
        assert metrics["loss/loss_curiosity"] > 0 and "reward/curiosity" in metrics


def test_checkpoint_round_trip_resumes_identically(tmp_path):
    first = tiny_trainer(seed=1)
    first.fit(256 * 2, checkpoint_dir=tmp_path / "ckpt", checkpoint_interval=1, progress=False)
    second = tiny_trainer(seed=99)  # different init: everything must come from the checkpoint
    second.fit(256 * 2, checkpoint_dir=tmp_path / "ckpt", resume=tmp_path / "ckpt", progress=False)
    for name, module in first.modules().items():
        for (k, a), (_, b) in zip(
            module.state_dict().items(), second.modules()[name].state_dict().items(), strict=True
        ):
            assert torch.equal(a, b), f"{name}.{k}"
    assert first.counters == second.counters
    assert first.optimizer.state_dict()["state"].keys() == second.optimizer.state_dict()["state"].keys()
    # The next losses on the same batch are identical.
    env = first.make_env(seed=7)
    with torch.no_grad():
        batch = env.rollout(32, first.policy, break_when_any_done=False)
    losses = []
    for trainer in (first, second):
        data = batch.clone()
        trainer.advantage(data)
        losses.append(trainer.loss(data.reshape(-1)))
    for key in ("loss_objective", "loss_value", "loss_baseline"):
        assert torch.equal(losses[0][key], losses[1][key]), key


class KillAt:
    """A logger that kills the run (as a signal would) once a given number of frames is logged."""

    def __init__(self, frames):
        self.frames = frames

    def log_scalar(self, name, value, step):
        if step >= self.frames:
            raise KeyboardInterrupt


def test_a_killed_run_resumes_from_its_last_checkpoint_on_the_same_schedule(tmp_path):
    whole = tiny_trainer(seed=2)
    whole.fit(256 * 4, progress=False)
    killed = tiny_trainer(seed=2)
    killed.loggers = [KillAt(256 * 3)]
    with pytest.raises(KeyboardInterrupt):
        killed.fit(256 * 4, checkpoint_dir=tmp_path / "c", checkpoint_interval=1, progress=False)
    resumed = tiny_trainer(seed=2)
    metrics = resumed.fit(256 * 4, checkpoint_dir=tmp_path / "c", resume=tmp_path / "c", progress=False)
    assert resumed.counters == whole.counters
    assert resumed.counters["frames"] == 256 * 4 and resumed.counters["iterations"] == 4
    lr = resumed.optimizer.param_groups[0]["lr"]
    assert lr == pytest.approx(whole.optimizer.param_groups[0]["lr"])
    assert metrics["schedule/learning_rate"] == pytest.approx(lr)
    # The checkpoint holds the environments mid-episode (episodes are 40 steps, an iteration 32),
    # so the resumed run collects the same data and ends with the same weights, to the bit.
    for name, module in whole.modules().items():
        for (k, a), (_, b) in zip(
            module.state_dict().items(), resumed.modules()[name].state_dict().items(), strict=True
        ):
            assert torch.equal(a, b), f"{name}.{k}"


def test_a_checkpoint_without_environment_state_still_resumes(tmp_path):
    """Checkpoints written before the environments' state was saved resume with fresh episodes."""
    import json

    first = tiny_trainer(seed=4)
    first.fit(256, checkpoint_dir=tmp_path / "c", checkpoint_interval=1, progress=False)
    (latest,) = sorted((tmp_path / "c").iterdir())[-1:]
    manifest_path = next(latest.rglob("manifest.json"))
    manifest = json.loads(manifest_path.read_text())
    del manifest["components"]["env_state"]
    manifest_path.write_text(json.dumps(manifest))
    resumed = tiny_trainer(seed=4)
    resumed.fit(256 * 2, checkpoint_dir=tmp_path / "c", resume=tmp_path / "c", progress=False)
    assert resumed.counters["iterations"] == 2


def test_nan_stops_the_run_naming_the_term_and_keeps_the_last_good_checkpoint(tmp_path):
    trainer = tiny_trainer(seed=3)
    trainer.fit(256, checkpoint_dir=tmp_path / "c", checkpoint_interval=1, progress=False)
    saved = sorted((tmp_path / "c").iterdir())
    with torch.no_grad():
        for p in trainer.value_model.critic.parameters():
            p.fill_(float("nan"))
    with pytest.raises(TrainingDivergedError, match=r"'loss_\w+' is nan at iteration 1"):
        trainer.fit(256 * 3, checkpoint_dir=tmp_path / "c2", checkpoint_interval=1, progress=False)
    assert sorted((tmp_path / "c").iterdir()) == saved
    good = tiny_trainer(seed=4)
    good.fit(256, checkpoint_dir=tmp_path / "c", resume=tmp_path / "c", progress=False)
    assert all(torch.isfinite(p).all() for p in good.value_model.parameters())


@pytest.mark.parametrize("max_grad_norm", [0.0, 0.5])
def test_an_infinite_gradient_stops_the_run_naming_the_parameter(max_grad_norm):
    """The losses stay finite; one parameter's gradient is made infinite by a hook. The run must stop
    before the optimiser steps, naming that parameter (found after the total norm turns non-finite)."""
    trainer = tiny_trainer(seed=3, max_grad_norm=max_grad_norm)
    target = trainer.value_model.critic.value_heads[0].weight
    target.register_hook(lambda grad: torch.full_like(grad, float("inf")))
    before = [p.detach().clone() for p in trainer.value_model.parameters()]
    named = r"gradient of value_model\.critic\.value_heads\.0\.weight is not finite"
    with pytest.raises(TrainingDivergedError, match=named):
        trainer.fit(256, progress=False)
    assert all(torch.equal(a, b) for a, b in zip(before, trainer.value_model.parameters(), strict=True))


def test_clipping_scales_the_policys_and_the_curiositys_gradients_each_to_max_grad_norm():
    """With `max_grad_norm`, the policy (actor and critic) is clipped as `clip_grad_norm_` clips it alone,
    and the curiosity model on its own: its gradients, here 100 times larger, leave the policy's step as
    it would be without them (one norm over both scaled it by about 1/60 on a real minibatch)."""
    trainer = tiny_trainer("on", seed=3)
    policy, icm = trainer.clipping_groups()
    assert {id(p) for p in policy + icm} == {id(p) for g in trainer.optimizer.param_groups for p in g["params"]}
    assert {id(p) for p in icm} == {id(p) for p in trainer.icm.parameters()}
    for group, scale in ((policy, 1.0), (icm, 100.0)):
        for i, p in enumerate(group):
            p.grad = torch.full_like(p, scale * (i + 1))
    reference = [torch.nn.Parameter(p.detach().clone()) for p in policy]
    for p, q in zip(policy, reference, strict=True):
        q.grad = p.grad.clone()
    torch.nn.utils.clip_grad_norm_(reference, 1e-3)  # the policy alone
    expected = [q.grad for q in reference]
    trainer._check_gradients(0, 1e-3)
    assert all(torch.allclose(p.grad, e, rtol=1e-6, atol=0) for p, e in zip(policy, expected, strict=True))
    for group in (policy, icm):
        assert float(torch.nn.utils.get_total_norm([p.grad for p in group])) == pytest.approx(1e-3, rel=1e-4)


def test_the_time_horizon_reaches_the_returns():
    """`algo.time_horizon` equal to each environment's steps per batch (256 / 8 = 32) is the default's
    cut, to the bit; a shorter one cuts the returns, and training goes elsewhere."""

    def weights_after(**algo):
        trainer = tiny_trainer(seed=5, **algo)
        trainer.fit(256 * 2, progress=False)
        return torch.cat([p.detach().flatten() for p in trainer.value_model.parameters()])

    default = weights_after()
    assert torch.equal(weights_after(time_horizon=32), default)
    assert not torch.equal(weights_after(time_horizon=8), default)


def test_a_goal_conditioned_curiosity_trains_and_a_bad_name_is_refused():
    from inducenav.models.curiosity import GoalConditionedEncoder

    trainer = tiny_trainer(curiosity_config("on", conditioning="hyper"), seed=5, learning_rate=1e-3)
    assert isinstance(trainer.icm.state_encoder, GoalConditionedEncoder)
    assert trainer.icm.state_encoder.goal_slice == trainer.actor_network.goal_slice
    before = [p.detach().clone() for p in trainer.icm.state_encoder.hyper.parameters()]
    metrics = trainer.fit(256 * 2, progress=False)
    assert math.isfinite(metrics["loss/loss_curiosity"])
    moved = [not torch.equal(a, b) for a, b in zip(before, trainer.icm.state_encoder.hyper.parameters(), strict=True)]
    assert all(moved)  # the ICM's loss reaches the generated layer
    with pytest.raises(ConfigError, match=r"curiosity.conditioning='film' is not allowed"):
        curiosity_config("on", conditioning="film")


def test_the_goal_angle_as_cosine_and_sine_reaches_the_actors_hypernetwork_and_trains():
    trainer = POCATrainer(
        TWO_GOALS,
        SimConfig.default(episode_length=4.0, inducement={"enabled": False}, goal_angle_encoding="cos_sin"),
        algo_config(frames_per_batch=256, minibatch_size=64),
        model_config(actor={"hidden_units": 32, "num_layers": 2, "hyper_units": 8}, critic={"hidden_units": 32}),
        curiosity_config("on"),
        num_envs=8,
        seed=0,
    )
    actor = trainer.actor_network
    assert actor.goal_slice == slice(75, 78)  # distance, cosine, sine after 15 rays of 5
    assert actor.hyper.cond[0].in_features == 3
    metrics = trainer.fit(256 * 2, progress=False)
    assert math.isfinite(metrics["loss/loss_objective"]) and math.isfinite(metrics["loss/loss_curiosity"])


def test_bad_algo_values_are_rejected_before_training():
    with pytest.raises(ValueError, match="minibatch_size"):
        tiny_trainer(frames_per_batch=32)
    with pytest.raises(ValueError, match="frames_per_batch"):
        POCATrainer(
            TWO_GOALS,
            SimConfig.default(),
            algo_config(frames_per_batch=250),
            model_config(),
            curiosity_config("off"),
            num_envs=8,
        )


def test_the_voice_prior_changes_nothing_where_the_voice_is_masked():
    """The no-inducement experiments mask the voice choice, so a study that sets
    `model.actor.voice_prior` need not rerun them: training is the same, bit for bit."""
    params = {}
    for prior in (0.5, 0.02):
        trainer = POCATrainer(
            TWO_GOALS,
            SimConfig.default(episode_length=4.0, inducement={"enabled": False}),
            algo_config(frames_per_batch=256, minibatch_size=64),
            model_config(
                actor={"hidden_units": 32, "num_layers": 2, "hyper_units": 8, "voice_prior": prior},
                critic={"hidden_units": 32, "num_layers": 1},
            ),
            curiosity_config("off"),
            num_envs=8,
            seed=0,
        )
        trainer.fit(256 * 2, progress=False)
        params[prior] = {k: v.clone() for k, v in trainer.actor_network.state_dict().items()}
    for key, value in params[0.5].items():
        if key == "heads.bias":  # differs in the voice entry only, which the mask never lets act
            torch.testing.assert_close(value[:-1], params[0.02][key][:-1], rtol=0, atol=0)
            assert value[-1] != params[0.02][key][-1]
        else:
            torch.testing.assert_close(value, params[0.02][key], rtol=0, atol=0)


def test_a_critic_warm_up_leaves_the_actor_as_it_was_then_lets_it_learn():
    trainer = tiny_trainer(seed=3, critic_warmup_frames=512)
    actor0 = {k: v.clone() for k, v in trainer.actor_network.state_dict().items() if "normalizer" not in k}
    critic0 = {k: v.clone() for k, v in trainer.value_model.state_dict().items() if "normalizer" not in k}
    metrics = trainer.fit(512, progress=False)
    assert metrics["schedule/critic_warmup"] == 1.0
    actor = trainer.actor_network.state_dict()
    assert all(torch.equal(actor[k], v) for k, v in actor0.items())
    assert any(not torch.equal(trainer.value_model.state_dict()[k], v) for k, v in critic0.items())
    metrics = trainer.fit(768, progress=False)  # the next iteration starts at 512 frames: the actor learns
    assert metrics["schedule/critic_warmup"] == 0.0
    assert any(not torch.equal(trainer.actor_network.state_dict()[k], v) for k, v in actor0.items())
    with pytest.raises(ConfigError, match="algo.critic_warmup_frames=-1 must be >= 0"):
        algo_config(critic_warmup_frames=-1).validate(8)


def test_a_kl_limit_stops_the_actor_for_the_rest_of_the_iteration_but_not_the_critic():
    steps_per_iteration = 3 * (256 // 64)  # epochs x minibatches
    free = tiny_trainer(seed=4).fit(256, progress=False)
    assert free["loss/actor_steps"] == steps_per_iteration

    trainer = tiny_trainer(seed=4, target_kl=1e-6)  # passed after the first step at the latest
    critic0 = {k: v.clone() for k, v in trainer.value_model.state_dict().items() if "normalizer" not in k}
    metrics = trainer.fit(256, progress=False)
    assert 0 <= metrics["loss/actor_steps"] <= 1
    assert trainer.counters["updates"] == steps_per_iteration  # the critic took every step
    assert any(not torch.equal(trainer.value_model.state_dict()[k], v) for k, v in critic0.items())
    # A limit never reached changes nothing.
    loose = tiny_trainer(seed=4, target_kl=10.0).fit(256, progress=False)
    assert loose["loss/actor_steps"] == steps_per_iteration
    assert loose["loss/kl_approx"] == pytest.approx(free["loss/kl_approx"])
    with pytest.raises(ConfigError, match="algo.target_kl=-0.1 must be >= 0"):
        algo_config(target_kl=-0.1).validate(8)


def test_only_full_length_episodes_count_when_staggering_cut_some_short():
    from tensordict import TensorDict

    from inducenav.training.trainer import full_length_episodes

    config = SimConfig.default(episode_length=4.0)  # 40 steps of 0.1 s
    # env 0: cut short at 1.7 s; env 1: ran the full 4 s; env 2: everyone crashed at 2.2 s; env 3: running
    batch = TensorDict(
        {
            "next": {
                "done": torch.tensor([[True], [True], [True], [False]]),
                "truncated": torch.tensor([[True], [True], [False], [False]]),
                "episode": {"episode_time": torch.tensor([1.7, 4.0, 2.2, 0.0])},
            }
        },
        batch_size=[4],
    )
    assert full_length_episodes(batch, config).tolist() == [False, True, True, False]


def test_a_staggered_run_resumes_to_the_bit_without_staggering_again(tmp_path):
    whole = tiny_trainer(seed=6, stagger_episodes=True)
    whole.fit(256 * 4, progress=False)
    killed = tiny_trainer(seed=6, stagger_episodes=True)
    killed.loggers = [KillAt(256 * 2)]
    with pytest.raises(KeyboardInterrupt):
        killed.fit(256 * 4, checkpoint_dir=tmp_path / "c", checkpoint_interval=1, progress=False)
    resumed = tiny_trainer(seed=6, stagger_episodes=True)
    resumed.fit(256 * 4, checkpoint_dir=tmp_path / "c", resume=tmp_path / "c", progress=False)
    assert resumed.counters == whole.counters
    # 128 steps per environment of 40-step episodes: 3 full ones each without staggering; with it the
    # first is cut short, so 2 or 3 full ones end (3 only where the cut came within the first 8 steps).
    assert 2 * 8 <= whole.counters["episodes"] < 3 * 8
    for name, module in whole.modules().items():
        for (k, a), (_, b) in zip(
            module.state_dict().items(), resumed.modules()[name].state_dict().items(), strict=True
        ):
            assert torch.equal(a, b), f"{name}.{k}"
    unstaggered = tiny_trainer(seed=6)
    unstaggered.fit(256 * 4, progress=False)
    assert unstaggered.counters["episodes"] == 3 * 8


def test_curiosity_keeps_its_learning_rate_when_asked_and_follows_the_schedule_by_default(tmp_path):
    """ML-Agents' curiosity provider has its own Adam at a constant rate; by default (`follow`, every run
    in results/) the ICM shares the policy's decaying rate."""

    def trainer_with(schedule):
        return tiny_trainer(curiosity_config("on", learning_rate_schedule=schedule), seed=5, learning_rate=1e-3)

    follow, constant = trainer_with("follow"), trainer_with("constant")
    assert len(follow.optimizer.param_groups) == 1 and len(constant.optimizer.param_groups) == 2
    follow.fit(512, checkpoint_dir=tmp_path / "follow", checkpoint_interval=1, progress=False)
    constant.fit(512, progress=False)
    for trainer in (follow, constant):
        trainer.apply_schedules(trainer.schedules(512), 384)  # three quarters of the way: 2.5e-4
    assert follow.optimizer.param_groups[0]["lr"] == pytest.approx(2.5e-4)
    policy_group, icm_group = constant.optimizer.param_groups
    assert policy_group["lr"] == pytest.approx(2.5e-4) and icm_group["lr"] == 1e-3
    assert {id(p) for p in icm_group["params"]} == {id(p) for p in constant.icm.parameters()}
    # The two layouts' checkpoints do not mix, and the error says why.
    with pytest.raises(ConfigError, match="curiosity.learning_rate_schedule"):
        constant.load(tmp_path / "follow")
    with pytest.raises(ConfigError, match=r"curiosity.learning_rate_schedule='sometimes' is not allowed"):
        curiosity_config("on", learning_rate_schedule="sometimes")


def test_rewound_logs_hold_each_step_once_and_the_replayed_values(tmp_path):
    """What a resumed run does to its loggers: forget what came after its checkpoint, then log it again."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    from torchrl.record.loggers import CSVLogger, TensorboardLogger

    from inducenav.training.trainer import rewind_logs

    csv = CSVLogger(exp_name="x", log_dir=str(tmp_path / "csv"))
    board = TensorboardLogger(exp_name="x", log_dir=str(tmp_path / "tb"))
    for step in (1, 2, 3, 4, 5):
        for logger in (csv, board):
            logger.log_scalar("stage1/loss", float(step), step=step)
            logger.log_scalar("stage1/episode/success", 0.0, step=step)
    resumed = CSVLogger(exp_name="x", log_dir=str(tmp_path / "csv"))  # a new process, the same folder
    rewind_logs([resumed, board], 3)
    for step in (4, 5):
        for logger in (resumed, board):
            logger.log_scalar("stage1/loss", 10.0 * step, step=step)
    board.experiment.flush()
    scalars = tmp_path / "csv" / "x" / "scalars" / "stage1"
    assert (scalars / "loss.csv").read_text().splitlines() == ["1,1.0", "2,2.0", "3,3.0", "4,40.0", "5,50.0"]
    assert (scalars / "episode" / "success.csv").read_text().splitlines() == ["1,0.0", "2,0.0", "3,0.0"]
    events = EventAccumulator(str(tmp_path / "tb" / "x"))
    events.Reload()
    assert [(e.step, e.value) for e in events.Scalars("stage1/loss")] == [
        (1, 1.0), (2, 2.0), (3, 3.0), (4, 40.0), (5, 50.0)
    ]  # fmt: skip
