"""The MA-POCA training loop, readable top to bottom.

    collect a batch (TorchRL `Collector` over `InduceNavEnv`)
    -> update the observation normalisers (collected data only)
    -> POCA advantage (values, baselines, lambda-returns; curiosity rewards)
    -> `num_epochs` passes of minibatches from a `ReplayBuffer` (`SamplerWithoutReplacement`)
       through `POCALoss` (+ the ICM loss, + behavioural cloning on demonstrations), one Adam
    -> schedules, weights back to the collector, logs, checkpoint.

Counters are env-steps ("frames"); `agent_steps` counts live agent decisions as ML-Agents does.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.checkpoint import Checkpoint, CheckpointError, GlobalRNGState, RunCheckpointer, resolve_checkpoint_path
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, RandomSampler, SamplerWithoutReplacement, TensorDictReplayBuffer
from tqdm.auto import tqdm

from inducenav.envs import InduceNavEnv
from inducenav.evaluation.metrics import COLLISION_WINDOW, column
from inducenav.models.actor import ActorNetwork, flatten_observation, make_actor
from inducenav.models.critic import POCACritic
from inducenav.models.curiosity import ICM
from inducenav.models.layers import resolve_precision
from inducenav.models.value import POCAValueModel
from inducenav.objectives.advantage import INTRINSIC_KEY, VALUE_TARGET_KEY, POCAAdvantage
from inducenav.objectives.behavioral_cloning import BehavioralCloningLoss
from inducenav.objectives.poca_loss import POCALoss
from inducenav.objectives.schedules import Schedule
from inducenav.sim import ACTION_NVEC, SimConfig
from inducenav.sim.config import ConfigError
from inducenav.training.config import (
    VALIDATION_CRITERIA,
    AlgoConfig,
    CuriosityConfig,
    ImitationConfig,
    ModelConfig,
)
from inducenav.training.demonstrations import record_demonstrations

# ML-Agents' schedule floors (mlagents-poca.md 5).
LR_FLOOR, EPSILON_FLOOR, BETA_FLOOR = 1e-10, 0.1, 1e-5


class EnvironmentState:
    """Checkpoint component for the training environments' running state (`InduceNavEnv.world_state`).

    Why: a checkpoint is taken between iterations, with every environment somewhere mid-episode;
    saving the simulator's state (and its spawn generator) lets a resumed run collect exactly the
    data an uninterrupted one would. On restore the state waits here until `fit` builds its env.
    """

    def __init__(self) -> None:
        self.env: InduceNavEnv | None = None
        self.restored: dict[str, Any] | None = None

    def state_dict(self) -> dict[str, Any]:
        return self.env.world_state() if self.env is not None else {}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.restored = state or None

    def attach(self, env: InduceNavEnv) -> None:
        """Hand a restored state (if any) to `env`, whose next reset then continues those episodes."""
        if self.restored is not None:
            env.load_world_state(self.restored)
            self.restored = None
        self.env = env


@dataclasses.dataclass(frozen=True)
class Validation:
    """How `fit` chooses the policy it keeps besides the last one (`best_dir`).

    Every `interval` iterations, and at the stage's last, the current policy plays `episodes`
    episodes of the stage's environment drawn from `seed`: the same episodes every time, none of
    them training episodes, and the random state of training is left as it was (so training is the
    same with or without it). The weights that score best (`validation_score` by `criterion`) are kept.
    """

    episodes: int
    interval: int
    seed: int
    deterministic: bool = False
    criterion: str = "success"

    def __post_init__(self) -> None:
        if self.episodes < 1 or self.interval < 1:
            raise ValueError(f"validation needs episodes >= 1 and interval >= 1, got {self.episodes}, {self.interval}")
        if self.criterion not in VALIDATION_CRITERIA:
            raise ValueError(f"validation criterion {self.criterion!r} is not allowed: one of {VALIDATION_CRITERIA}")


def validation_rates(records: Sequence[dict[str, Any]]) -> dict[str, float]:
    """What validation logs of its episodes: success (the group converged), safe success (converged and
    nothing crashed in the episode at any time), collisions per 50 episodes, mean convergence time."""
    crashes = column(records, "crashes_wall") + column(records, "crashes_agent")
    success = column(records, "success")
    return {
        "success_rate": float(success.mean()),
        "safe_success_rate": float(((success > 0) & (crashes == 0)).mean()),
        "collisions_per_50_episodes": COLLISION_WINDOW * float(crashes.mean()),
        "convergence_time": float(column(records, "convergence_time").mean()),
    }


def validation_score(rates: dict[str, float], criterion: str = "success") -> tuple[float, float]:
    """The rate `criterion` names (`VALIDATION_CRITERIA`), ties broken by the mean convergence time
    (sooner is better; a failed episode counts its full length), as one comparable tuple."""
    if criterion not in VALIDATION_CRITERIA:
        raise ValueError(f"validation criterion {criterion!r} is not allowed: one of {VALIDATION_CRITERIA}")
    return rates[f"{criterion}_rate"], -rates["convergence_time"]


class TrainingDivergedError(RuntimeError):
    """A loss or a gradient became NaN or infinite; the run stops, its last checkpoint stays."""


KL_STOP_FACTOR = 1.5  # SB3's: a minibatch's KL may pass `algo.target_kl` by half before the actor stops
STAGGER_STREAM = 0x57A6  # keeps the staggering draws apart from every other use of the run's seed


def rewind_logs(loggers: Sequence[Any], step: int) -> None:
    """Forget what `loggers` logged after `step`, so a run resumed from a checkpoint at `step` logs the
    iterations it trains again once, not twice.

    CSV files lose their later rows; TensorBoard hides its later events (`SummaryWriter(purge_step=...)`).
    wandb keeps what it has and ignores steps below its last one, and the replayed iterations repeat the
    ones it holds (a resumed run trains them again to the bit)."""
    from torchrl.record.loggers import CSVLogger, TensorboardLogger

    for logger in loggers:
        if isinstance(logger, CSVLogger):
            for path in Path(logger.experiment.log_dir, "scalars").rglob("*.csv"):
                lines = path.read_text().splitlines(keepends=True)
                kept = [line for line in lines if line.strip() and float(line.split(",", 1)[0]) <= step]
                if len(kept) < len(lines):
                    path.write_text("".join(kept))
        elif isinstance(logger, TensorboardLogger) and step > 0:
            from torch.utils.tensorboard import SummaryWriter

            log_dir = logger.experiment.log_dir
            logger.experiment.close()
            logger.experiment = SummaryWriter(log_dir=log_dir, purge_step=step + 1)


def full_length_episodes(batch: TensorDictBase, config: SimConfig) -> torch.Tensor:
    """`[num_envs, T]` bool: episodes that ended here and ran under the full time limit. A truncation
    before the full length is an episode `World.stagger` cut short; those neither count toward a
    stage's episode budget nor enter the logged episode statistics (they would read as failures)."""
    done = batch.get(("next", "done")).squeeze(-1)
    truncated = batch.get(("next", "truncated")).squeeze(-1)
    episode_time = batch.get(("next", "episode", "episode_time"))
    cut_short = truncated & (episode_time < config.episode_length - config.dt / 2)
    return done & ~cut_short


def observation_dim(config: SimConfig) -> int:
    from inducenav.sim.world import RAY_FEATURES, STATUS_FEATURES, goal_features

    return config.sensor.n_rays * RAY_FEATURES + goal_features(config) + STATUS_FEATURES


def goal_slice(config: SimConfig) -> slice:
    from inducenav.sim.world import RAY_FEATURES, goal_features

    start = config.sensor.n_rays * RAY_FEATURES
    return slice(start, start + goal_features(config))


class POCATrainer:
    """Networks, optimiser and counters of one learner; `fit` trains it on one env variant.

    The same trainer can `fit` several stages in a row (the paper's random-spawn training, then
    set-spawn fine-tuning): networks, normalisers and optimiser carry over.
    """

    def __init__(
        self,
        scenario: Any,
        env_config: SimConfig,
        algo: AlgoConfig,
        model: ModelConfig,
        curiosity: CuriosityConfig,
        *,
        imitation: ImitationConfig | None = None,
        num_envs: int,
        seed: int = 0,
        device: str = "cpu",
        loggers: Sequence[Any] = (),
    ) -> None:
        algo.validate(num_envs)
        model.validate()
        curiosity.validate()
        if imitation is not None:
            imitation.validate()
        self.scenario, self.env_config = scenario, env_config
        self.algo, self.model_config, self.curiosity_config = algo, model, curiosity
        self.num_envs, self.seed = num_envs, seed
        self.device = torch.device(device)
        if self.device.type == "cuda" and not torch.cuda.is_available():
            raise ValueError(f"device={device!r} but CUDA is not available; use device=cpu")
        self.loggers = list(loggers)
        torch.manual_seed(seed)
        self.precision = resolve_precision(model.precision, self.device)

        obs_dim = observation_dim(env_config)
        n_streams = 2 if curiosity.enabled else 1
        self.actor_network = ActorNetwork(
            obs_dim,
            goal_slice(env_config),
            ACTION_NVEC,
            hidden_units=model.actor.hidden_units,
            num_layers=model.actor.num_layers,
            conditioning=model.actor.conditioning,
            hyper_units=model.actor.hyper_units,
            hyper_rank=model.actor.hyper_rank,
            voice_prior=model.actor.voice_prior,
            normalize=model.normalize,
            precision=self.precision,
        ).to(self.device)
        self.policy = make_actor(self.actor_network)
        critic = POCACritic(
            obs_dim,
            ACTION_NVEC,
            n_streams,
            hidden_units=model.critic.hidden_units,
            num_layers=model.critic.num_layers,
            num_heads=model.critic.num_heads,
            count_feature=model.critic.count_feature,
        )
        self.value_model = POCAValueModel(critic, obs_dim, normalize=model.normalize, precision=self.precision)
        self.value_model.to(self.device)
        self.icm = (
            ICM(
                obs_dim,
                ACTION_NVEC,
                hidden_units=curiosity.hidden_units,
                num_layers=curiosity.num_layers,
                model_units=curiosity.model_units,
                forward_weight=curiosity.forward_weight,
                loss_multiplier=curiosity.loss_multiplier,
                precision=self.precision,
                conditioning=curiosity.conditioning,
                goal_slice=goal_slice(env_config),
                hyper_units=model.actor.hyper_units,
                hyper_rank=model.actor.hyper_rank,
            ).to(self.device)
            if curiosity.enabled
            else None
        )
        self.loss = POCALoss(
            self.policy,
            self.value_model,
            clip_epsilon=algo.clip_epsilon,
            entropy_coeff=algo.entropy_coeff,
            value_coeff=algo.value_coeff,
            baseline_coeff=algo.baseline_coeff,
        )
        gammas = [algo.gamma] + ([curiosity.gamma] if curiosity.enabled else [])
        self.advantage = POCAAdvantage(
            self.value_model,
            gammas,
            algo.lmbda,
            ignore_done=[False, True][: len(gammas)],  # curiosity always bootstraps (ML-Agents)
            intrinsic=self._intrinsic_reward if curiosity.enabled else None,
            normalization=algo.advantage_normalization,
            horizon=algo.time_horizon or None,  # 0: the batch's whole length
        )
        self.imitation = imitation if imitation is not None and imitation.enabled else None
        self.demonstrations, self.bc_loss, self.demo_buffer = None, None, None
        if self.imitation is not None:
            self._prepare_imitation(self.imitation)
        # One Adam. The ICM's parameters join the policy's group and its schedule (`follow`), or, as
        # ML-Agents' curiosity provider with its own Adam, keep a group of their own at a constant rate.
        groups = [{"params": list(self.actor_network.parameters()) + list(self.value_model.parameters())}]
        if self.icm is not None and curiosity.learning_rate_schedule == "constant":
            groups.append({"params": list(self.icm.parameters()), "constant_lr": True})
        elif self.icm is not None:
            groups[0]["params"] += list(self.icm.parameters())
        self.optimizer = torch.optim.Adam(groups, lr=algo.learning_rate)
        self.counters = {"frames": 0, "agent_steps": 0, "iterations": 0, "updates": 0, "episodes": 0}

    # ------------------------------------------------------------------ pieces
    def _intrinsic_reward(self, obs, next_obs, actions, mask) -> torch.Tensor:
        return self.icm.intrinsic_reward(obs, next_obs, actions, self.curiosity_config.strength, mask=mask)

    def _prepare_imitation(self, imitation: ImitationConfig) -> None:
        """Record the demonstrations (a second or so; the same every time for a seed, so a resumed
        run needs nothing saved) and refuse a demonstrator that does not solve the scenario."""
        demos = record_demonstrations(
            self.scenario,
            self.env_config,
            imitation.demonstrator,
            episodes=imitation.episodes,
            noise=imitation.noise,
            seed=self.seed,
            options=imitation.options,
        )
        if demos.success_rate < imitation.min_success:
            raise ConfigError(
                f"imitation.demonstrator={imitation.demonstrator!r} converges in {demos.success_rate:.0%} of its "
                f"{demos.episodes} episodes on this scenario's set spawn, below imitation.min_success="
                f"{imitation.min_success}; it does not demonstrate a solution here"
            )
        self.demonstrations = demos
        self.bc_loss = BehavioralCloningLoss(self.policy, strength=imitation.strength)
        self.demo_buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(demos.samples.numel(), device=self.device),
            sampler=RandomSampler(),
            batch_size=imitation.batch_size,
        )
        self.demo_buffer.extend(demos.samples.to(self.device))

    def bc_strength(self, frames: int) -> float:
        """The imitation weight after `frames` env-steps of this learner (all stages together)."""
        im = self.imitation
        return Schedule(im.strength, 0.0, max(im.steps, 1), "linear" if im.steps > 0 else "constant")(frames)

    def make_env(self, env_config: SimConfig | None = None, num_envs: int | None = None, seed=None) -> InduceNavEnv:
        return InduceNavEnv(
            self.scenario,
            env_config or self.env_config,
            num_envs=num_envs or self.num_envs,
            seed=self.seed if seed is None else seed,
            device=self.device,
        )

    def modules(self) -> dict[str, torch.nn.Module]:
        out = {"actor": self.actor_network, "value_model": self.value_model}
        if self.icm is not None:
            out["icm"] = self.icm
        return out

    def checkpoint(self, extra: dict | None = None) -> Checkpoint:
        """Everything a resumed run needs: networks with their normalisers, optimiser, counters, RNG."""
        return Checkpoint(
            **self.modules(), optimizer=self.optimizer, counters=self.counters, rng=GlobalRNGState(), **(extra or {})
        )

    def load(self, path: str | Path, *, rng: bool = False) -> Path:
        """Restore networks, normalisers, optimiser and counters from a checkpoint (or the newest
        in a checkpoint directory), e.g. to start stage 2 from the end of stage 1.

        `rng=True` restores the global random state saved with them too: the next stage of the same
        run then draws the same numbers whether or not the process was restarted between the stages.
        Left as it is (the default) where the weights start something else (`init_from`, a test)."""
        resolved = resolve_checkpoint_path(path)
        checkpoint = self.checkpoint()
        components = set(self.modules()) | {"optimizer", "counters"} | ({"rng"} if rng else set())
        try:
            checkpoint.load(resolved, components=components)
        except (ValueError, CheckpointError) as err:  # torchrl wraps torch's ValueError
            if "different number of parameter groups" not in str(err):
                raise
            raise ConfigError(
                f"{resolved}: its optimiser has another number of parameter groups than this run's "
                f"({len(self.optimizer.param_groups)}): it was saved with curiosity off or with another "
                f"curiosity.learning_rate_schedule (this run: {self.curiosity_config.learning_rate_schedule!r})"
            ) from err
        return resolved

    def schedules(self, total_frames: int) -> dict[str, Schedule]:
        a = self.algo
        return {
            "learning_rate": Schedule(a.learning_rate, LR_FLOOR, total_frames, a.learning_rate_schedule),
            "clip_epsilon": Schedule(a.clip_epsilon, EPSILON_FLOOR, total_frames, a.epsilon_schedule),
            "entropy_coeff": Schedule(a.entropy_coeff, BETA_FLOOR, total_frames, a.beta_schedule),
        }

    def apply_schedules(self, schedules: dict[str, Schedule], frames: int) -> dict[str, float]:
        values = {name: s(frames) for name, s in schedules.items()}
        for group in self.optimizer.param_groups:
            if not group.get("constant_lr", False):
                group["lr"] = values["learning_rate"]
        self.loss.set_schedules(values["clip_epsilon"], values["entropy_coeff"])
        if self.bc_loss is not None:
            values["bc_strength"] = self.bc_strength(self.counters["frames"])
            self.bc_loss.set_strength(values["bc_strength"])
        return values

    # ------------------------------------------------------------------ the loop
    def fit(
        self,
        total_frames: int,
        *,
        env_config: SimConfig | None = None,
        stage: str = "train",
        checkpoint_dir: str | Path | None = None,
        checkpoint_interval: int = 10,
        resume: str | Path | None = None,
        progress: bool = True,
        max_episodes: int | None = None,
        best_dir: str | Path | None = None,
        validation: Validation | None = None,
    ) -> dict[str, float]:
        """Train for `total_frames` env-steps (or until `max_episodes` episodes have ended).

        Checkpoints go to `checkpoint_dir` every `checkpoint_interval` iterations and at the end;
        `resume` (a checkpoint or that directory) continues a killed run where it stopped.
        With `best_dir` and `validation`, one more checkpoint is kept there: the weights that scored
        best on the validation episodes (`Validation`), logged as `validation/*`.
        """
        algo = self.algo
        began = time.perf_counter()
        stage_state = {"frames": 0, "episodes": 0, "iterations": 0}
        env_state = EnvironmentState()
        runner = RunCheckpointer(
            self.checkpoint({"stage_state": stage_state, "env_state": env_state}),
            directory=checkpoint_dir,
            interval=checkpoint_interval,
            resume_path=resume,
            optional=("env_state",),  # checkpoints written before it existed resume with reseeded envs
        )
        runner.restore()
        # Whatever the loggers hold past this point was logged by iterations after the checkpoint: a
        # killed run trains them again, and logs them again.
        rewind_logs(self.loggers, self.counters["frames"])
        # Seconds this stage took up to its checkpoint in the processes before this one (a resumed run).
        earlier_s = float(stage_state.get("wall_time_s", 0.0))
        best = None
        if best_dir is not None and validation is not None:
            best = RunCheckpointer(
                self.checkpoint({"stage_state": stage_state}), directory=best_dir, interval=1, keep_last=1
            )
        episodes_done = max_episodes is not None and stage_state["episodes"] >= max_episodes
        if stage_state["frames"] >= total_frames or episodes_done:  # killed after its last checkpoint
            return self._stage_metrics(dict(stage_state.get("metrics", {})), stage_state, validation, best)
        # A resumed run continues its saved episodes; an old checkpoint without them gets fresh ones
        # from a seed that differs per iteration (so no spawn sequence repeats).
        env = self.make_env(env_config, seed=self.seed + stage_state["iterations"])
        resumed_episodes = env_state.restored is not None
        env_state.attach(env)
        collector = Collector(  # resets the environments (a restored state continues instead)
            env,
            self.policy,
            frames_per_batch=algo.frames_per_batch,
            total_frames=-1,
            device=self.device,
            auto_register_policy_transforms=False,  # the policy is stateless (no recurrent state)
        )
        if algo.stagger_episodes and not resumed_episodes:
            # Restored episodes keep the limits they were saved with.
            env.world.stagger(np.random.default_rng([self.seed, stage_state["iterations"], STAGGER_STREAM]))
        buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(algo.frames_per_batch, device=self.device),
            sampler=SamplerWithoutReplacement(drop_last=True),
            batch_size=algo.minibatch_size,
        )
        schedules = self.schedules(total_frames)
        self.apply_schedules(schedules, stage_state["frames"])
        bar = tqdm(total=total_frames, initial=stage_state["frames"], disable=not progress, desc=stage, unit="step")
        metrics: dict[str, float] = {}
        ready = time.perf_counter()
        try:
            for batch in collector:
                start = time.perf_counter()
                ended = full_length_episodes(batch, env.world.config)
                metrics = self._update(batch, buffer, self.counters["iterations"], ended)
                end = time.perf_counter()
                metrics["time/collect_s"], metrics["time/update_s"] = start - ready, end - start
                metrics["time/env_steps_per_s"] = batch.numel() / max(end - ready, 1e-9)
                frames = batch.numel()
                episodes = int(ended.sum())
                for counters in (self.counters, stage_state):
                    counters["frames"] += frames
                    counters["episodes"] += episodes
                    counters["iterations"] += 1
                self.counters["agent_steps"] += int(batch.get(("agents", "alive")).sum())
                last = stage_state["frames"] >= total_frames or (
                    max_episodes is not None and stage_state["episodes"] >= max_episodes
                )
                if best is not None and (last or stage_state["iterations"] % validation.interval == 0):
                    metrics.update(self._validate(best, validation, stage_state, env_config))
                metrics.update(
                    {f"schedule/{k}": v for k, v in self.apply_schedules(schedules, stage_state["frames"]).items()}
                )
                collector.update_policy_weights_()
                self._log(metrics, stage)
                bar.update(frames)
                shown = ("episode/success_rate", "return/extrinsic", "time/env_steps_per_s")
                bar.set_postfix({k.split("/")[-1]: f"{metrics[k]:.3g}" for k in shown if k in metrics})
                stage_state["metrics"] = metrics  # saved with the weights, for a stage killed after its last save
                stage_state["wall_time_s"] = earlier_s + time.perf_counter() - began
                runner.save(stage_state["iterations"])
                ready = time.perf_counter()
                if last:
                    break
        finally:
            bar.close()
            collector.shutdown()
        stage_state["wall_time_s"] = earlier_s + time.perf_counter() - began
        runner.save(stage_state["iterations"], force=True)
        return self._stage_metrics(metrics, stage_state, validation, best)

    @staticmethod
    def _stage_metrics(
        metrics: dict[str, float],
        stage_state: dict,
        validation: Validation | None,
        best: RunCheckpointer | None,
    ) -> dict[str, float]:
        """The stage's result: its last iteration's metrics, which policy validation kept, and the stage's
        seconds up to its last checkpoint in every process that trained it (`time/stage_s`; what a killed
        process did after its last checkpoint, and then did again, is counted once)."""
        metrics["time/stage_s"] = float(stage_state.get("wall_time_s", 0.0))
        if best is not None and stage_state.get("best_score") is not None:
            metrics["best/iteration"] = float(stage_state["best_iteration"])
            metrics[f"best/{validation.criterion}_rate"] = stage_state["best_score"][0]
            metrics["best/convergence_time"] = -stage_state["best_score"][1]
        return metrics

    def _validate(
        self, best: RunCheckpointer, validation: Validation, stage_state: dict, env_config: SimConfig | None
    ) -> dict[str, float]:
        """Play the validation episodes with the current policy; keep its checkpoint if it is the best."""
        from inducenav.evaluation.rollout import run_episodes

        start = time.perf_counter()
        log = run_episodes(
            self.policy,
            self.scenario,
            env_config or self.env_config,
            validation.episodes,
            deterministic=validation.deterministic,
            seed=validation.seed,
            trajectories=0,
            threads=None,
            device=self.device,
        )
        rates = validation_rates(log.records)
        score = validation_score(rates, validation.criterion)
        if score > tuple(stage_state.get("best_score") or ()):
            stage_state["best_score"], stage_state["best_iteration"] = list(score), stage_state["iterations"]
            best.save(stage_state["iterations"], force=True)
        return {
            **{f"validation/{k}": v for k, v in rates.items()},
            "time/validation_s": time.perf_counter() - start,
        }

    def prepare_batch(self, batch: TensorDictBase) -> None:
        """What an iteration does to a collected batch before its minibatches: the normalisers follow
        its observations (ML-Agents: collected data only), then its advantages and returns are set."""
        alive = batch.get(("agents", "alive")).squeeze(-1)
        obs = batch.get(("agents", "observation"))
        flat = flatten_observation(obs["rays"], obs["goal"], obs["status"])
        self.actor_network.normalizer.update(flat, alive)
        self.value_model.normalizer.update(flat, alive)
        self.advantage(batch)

    def _update(
        self, batch: TensorDictBase, buffer: TensorDictReplayBuffer, iteration: int, ended: torch.Tensor | None = None
    ) -> dict[str, float]:
        """One iteration's learning from a collected batch `[num_envs, T]`; the logged episode statistics
        are those of the episodes `ended` marks (`full_length_episodes`; default: every one that ended)."""
        algo = self.algo
        self.prepare_batch(batch)
        metrics = self._batch_metrics(batch, ended)

        # A warm-up trains the critic on the current policy's data before the policy moves: from a
        # cloned actor, advantages from an untrained critic would push it off what it was taught.
        warming_up = self.counters["frames"] < algo.critic_warmup_frames
        metrics["schedule/critic_warmup"] = float(warming_up)
        buffer.empty()
        buffer.extend(batch.reshape(-1))
        sums: dict[str, float] = {}
        steps = 0
        # A KL limit (SB3's `target_kl`, checked before each step) bounds how far one iteration moves
        # the policy: Adam takes steps of about the learning rate whatever the gradient's size, which
        # can carry a near-deterministic policy far from the one that collected the batch.
        actor_frozen = warming_up
        actor_steps = 0
        for _epoch in range(algo.num_epochs):
            for minibatch in buffer:
                losses = self.loss(minibatch)
                limit = KL_STOP_FACTOR * algo.target_kl
                if algo.target_kl > 0 and not actor_frozen and float(losses["kl_approx"]) > limit:
                    actor_frozen = True
                terms = {k: v for k, v in losses.items() if k.startswith("loss_")}
                if actor_frozen:
                    terms = {k: v for k, v in terms.items() if k in ("loss_value", "loss_baseline")}
                else:
                    actor_steps += 1
                if self.bc_loss is not None and not actor_frozen:
                    bc = self.bc_loss(self.demo_buffer.sample())
                    terms["loss_bc"] = bc["loss_bc"]
                    for key in ("bc_nll", "bc_accuracy"):
                        losses.set(key, bc[key])
                if self.icm is not None:
                    icm_losses = self._icm_loss(minibatch)
                    terms["loss_curiosity"] = icm_losses["loss"]
                    losses.set("curiosity_forward", icm_losses["forward_loss"].detach())
                    losses.set("curiosity_inverse", icm_losses["inverse_loss"].detach())
                self._check_finite(terms, iteration, "loss")
                total = sum(terms.values())
                self.optimizer.zero_grad(set_to_none=True)
                total.backward()
                self._check_gradients(iteration, algo.max_grad_norm)
                self.optimizer.step()
                if self.icm is not None:
                    self.icm.mark_updated()
                for key, value in losses.items():
                    sums[key] = sums.get(key, 0.0) + float(value.detach())
                for key in ("loss_curiosity", "loss_bc"):
                    if key in terms:
                        sums[key] = sums.get(key, 0.0) + float(terms[key].detach())
                steps += 1
        self.counters["updates"] += steps
        metrics.update({f"loss/{k}": v / max(steps, 1) for k, v in sums.items()})
        metrics["loss/actor_steps"] = float(actor_steps)
        return metrics

    def _icm_loss(self, minibatch: TensorDictBase) -> dict[str, torch.Tensor]:
        obs, nxt = minibatch.get(("agents", "observation")), minibatch.get(("next", "agents", "observation"))
        mask = minibatch.get(("agents", "alive")).squeeze(-1) & minibatch.get(("next", "agents", "alive")).squeeze(-1)
        return self.icm.loss(
            flatten_observation(obs["rays"], obs["goal"], obs["status"]),
            flatten_observation(nxt["rays"], nxt["goal"], nxt["status"]),
            minibatch.get(("agents", "action")),
            mask,
        )

    def _check_finite(self, terms: dict[str, torch.Tensor], iteration: int, what: str) -> None:
        for name, value in terms.items():
            if not torch.isfinite(value).all():
                raise TrainingDivergedError(
                    f"{what} term {name!r} is {value.item()} at iteration {iteration}; "
                    "the run stops and its last checkpoint is kept"
                )

    def clipping_groups(self) -> list[list[torch.nn.Parameter]]:
        """The parameters `algo.max_grad_norm` clips together: the policy's (actor and critic), and the
        curiosity model's on their own. Its loss (x `curiosity.loss_multiplier`) has far larger gradients
        (norm 29.5 against the policy's 0.11 on one S1 minibatch of a fresh trainer), so one norm over both
        would have scaled the policy's step at `max_grad_norm=0.5` by 0.017 instead of leaving it whole."""
        groups = [[*self.actor_network.parameters(), *self.value_model.parameters()]]
        if self.icm is not None:
            groups.append(list(self.icm.parameters()))
        return groups

    def _check_gradients(self, iteration: int, max_grad_norm: float = 0.0) -> None:
        """Stop on a non-finite gradient, then clip each of `clipping_groups` to `max_grad_norm` (0: none).

        One norm over every gradient finds it (a non-finite gradient makes the norm non-finite); only
        then are the parameters searched one by one, to name it (a norm that overflows from finite
        gradients passes)."""
        params = [p for g in self.optimizer.param_groups for p in g["params"] if p.grad is not None]
        norm = torch.nn.utils.get_total_norm([p.grad for p in params])
        if not torch.isfinite(norm):
            self._name_nonfinite_gradient(iteration)
        if max_grad_norm > 0:
            for group in self.clipping_groups():
                torch.nn.utils.clip_grad_norm_([p for p in group if p.grad is not None], max_grad_norm)

    def _name_nonfinite_gradient(self, iteration: int) -> None:
        for owner, module in self.modules().items():
            for name, p in module.named_parameters():
                if p.grad is not None and not torch.isfinite(p.grad).all():
                    raise TrainingDivergedError(
                        f"gradient of {owner}.{name} is not finite at iteration {iteration}; "
                        "the run stops and its last checkpoint is kept"
                    )

    @torch.no_grad()
    def _batch_metrics(self, batch: TensorDictBase, ended: torch.Tensor | None = None) -> dict[str, float]:
        alive = batch.get(("agents", "alive")).squeeze(-1)
        done = batch.get(("next", "done")).squeeze(-1) if ended is None else ended
        target = batch.get(VALUE_TARGET_KEY)[..., 0]
        value = batch.get("state_value")[..., 0].unsqueeze(-1).expand_as(target)
        baseline = batch.get(("agents", "baseline"))[..., 0]
        live_target, live_value = target[alive], value[alive]
        var = live_target.var(unbiased=False)
        out = {
            "reward/individual": float(batch.get(("next", "agents", "reward")).squeeze(-1)[alive].mean()),
            "reward/group": float(batch.get(("next", "group_reward")).mean()),
            "value/extrinsic": float(live_value.mean()),
            "baseline/extrinsic": float(baseline[alive].mean()),
            "value/explained_variance": float(1 - (live_target - live_value).var(unbiased=False) / var)
            if var > 0
            else float("nan"),
            "return/extrinsic": float(live_target.mean()),
        }
        if self.demonstrations is not None:
            out["imitation/demo_success_rate"] = self.demonstrations.success_rate
            out["imitation/demo_samples"] = float(self.demonstrations.samples.numel())
        if self.icm is not None:
            out["reward/curiosity"] = float(batch.get(INTRINSIC_KEY).squeeze(-1)[alive].mean())
            out["value/curiosity"] = float(batch.get("state_value")[..., 1].mean())
            out["return/curiosity"] = float(batch.get(VALUE_TARGET_KEY)[..., 1][alive].mean())
        if done.any():
            ep = batch.get(("next", "episode"))[done]
            agent_ep = batch.get(("next", "agents", "episode"))[done]
            out.update(
                {
                    "episode/count": float(done.sum()),
                    "episode/success_rate": float(ep["success"].float().mean()),
                    "episode/convergence_time": float(ep["convergence_time"].mean()),
                    "episode/collisions": float((ep["crashes_wall"] + ep["crashes_agent"]).float().mean()),
                    "episode/voice_reminders": float(agent_ep["voice_reminders"].sum(-1).float().mean()),
                    "episode/voice_reminders_target": float(agent_ep["voice_reminders"][:, 0].float().mean()),
                    "episode/group_return": float(ep["group_return"].mean()),
                    "episode/return": float(agent_ep["return"].mean()),
                }
            )
        return out

    def _log(self, metrics: dict[str, float], stage: str) -> None:
        step = self.counters["frames"]
        metrics["counters/frames"] = step
        metrics["counters/agent_steps"] = self.counters["agent_steps"]
        for logger in self.loggers:
            for key, value in metrics.items():
                if isinstance(value, float) and math.isnan(value):
                    continue
                logger.log_scalar(f"{stage}/{key}", value, step=step)
