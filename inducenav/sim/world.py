"""The batched world: `num_envs` copies of one scenario stepped together in NumPy.

Arrays are `[num_envs, n_agents, ...]`. `step` has no Python loop over environments, agents
or rays; the only loops are over the (few) physics sub-steps and, in `collision: penalize`
mode, over the rounds that push colliding agents back.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from inducenav.sim import geometry
from inducenav.sim.config import RAY_TAGS, SimConfig
from inducenav.sim.paths import GeodesicDistance
from inducenav.sim.scenario import Scenario, load_scenario

# Action indices (ENV_SPEC conventions).
LINEAR_CHOICES = 5  # none, forward, backward, left, right
ROTATION_CHOICES = 3  # none, clockwise, counter-clockwise
INDUCE_CHOICES = 2  # none, voice reminder
ACTION_NVEC = (LINEAR_CHOICES, ROTATION_CHOICES, INDUCE_CHOICES)
INDUCE_BRANCH = len(ACTION_NVEC) - 1  # the voice reminder's action branch (after linear and rotation)
VOICE_INDEX = sum(ACTION_NVEC[:INDUCE_BRANCH]) + 1  # "voice reminder" in the flat, concatenated mask

N_TAGS = len(RAY_TAGS)
RAY_FEATURES = N_TAGS + 2  # tag one-hot, hit-nothing flag, hit fraction
STATUS_FEATURES = 3  # on goal, inducer, inducee
GOAL_ANGLE_FEATURES = {"scaled": 1, "cos_sin": 2}  # floats of the goal's angle, by `env.goal_angle_encoding`


def goal_features(config: SimConfig) -> int:
    """Floats of the goal observation: distance / room diagonal, then the angle as encoded."""
    return 1 + GOAL_ANGLE_FEATURES[config.goal_angle_encoding]


def encode_goal_angle(angle: np.ndarray, encoding: str) -> np.ndarray:
    """`[..., k]` observation floats (each in [-1, 1]) of goal angles in radians in [-pi, pi] (positive:
    to the left): `scaled` (the paper's) angle / pi, so a goal just left of behind reads +1 and just
    right of it -1; `cos_sin` the cosine and sine, which are the same on both sides of behind."""
    angle = np.asarray(angle)
    if encoding == "scaled":
        return (angle / np.pi)[..., None]
    if encoding == "cos_sin":
        return np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    raise ValueError(f"goal angle encoding {encoding!r} is not allowed: one of {tuple(GOAL_ANGLE_FEATURES)}")


def decode_goal_angle(goal: np.ndarray, encoding: str) -> np.ndarray:
    """The goal angle in radians, in [-pi, pi], from goal observations `[..., goal_features]`."""
    goal = np.asarray(goal)
    if encoding == "scaled":
        return goal[..., 1] * np.pi
    if encoding == "cos_sin":
        return np.arctan2(goal[..., 2], goal[..., 1])
    raise ValueError(f"goal angle encoding {encoding!r} is not allowed: one of {tuple(GOAL_ANGLE_FEATURES)}")


@dataclasses.dataclass
class StepResult:
    """What one `World.step` returns; every array is batched over environments."""

    observation: dict[str, np.ndarray]  # rays [B,N,R,5], goal [B,N,2 or 3], status [B,N,3]
    reward: np.ndarray  # [B, N] individual rewards (zero for agents removed before this step)
    group_reward: np.ndarray  # [B]
    alive: np.ndarray  # [B, N] still in the world after this step
    agent_terminated: np.ndarray  # [B, N] crashed and removed (stays true to the episode's end)
    terminated: np.ndarray  # [B] no agent left active
    truncated: np.ndarray  # [B] time limit reached (and not terminated)
    episodes: dict[str, np.ndarray] | None  # statistics of the episodes that ended, or None


class World:
    """Batched simulator of one scenario.

    `reset(mask)` starts new episodes in the environments selected by the boolean mask
    (all when None); `step(actions)` advances all environments by `config.dt` seconds.
    Environments whose episode ended must be reset before they are stepped again.
    """

    def __init__(
        self,
        scenario: Scenario | str | Any,
        config: SimConfig | None = None,
        num_envs: int = 1,
        seed: int | None = None,
    ) -> None:
        self.config = config if config is not None else SimConfig.default()
        self.scenario = load_scenario(scenario, self.config)
        if num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r} must be >= 1")
        self.num_envs = num_envs
        self.n_agents = self.scenario.n_agents
        self.walls = self.scenario.all_walls
        self.half_extents = self.config.agent.half_extents
        self.room_diagonal = float(np.hypot(*self.scenario.room))
        self._set_rates()
        rw = self.config.rewards
        self.geodesic = (
            GeodesicDistance(self.scenario.walls, self.scenario.room, rw.geodesic_clearance)
            if rw.goal_progress_per_metre and rw.progress_distance == "geodesic"
            else None
        )
        sensor = self.config.sensor
        half_fov = np.deg2rad(sensor.fov_deg) / 2.0
        self.ray_offsets = np.linspace(-half_fov, half_fov, sensor.n_rays) if sensor.n_rays > 1 else np.zeros(1)
        self._allocate()
        self.rng = np.random.default_rng(seed)
        self.reset()

    # ------------------------------------------------------------------ setup
    def _set_rates(self) -> None:
        c = self.config
        a = c.agent
        self.sub_dt = c.dt / c.substeps
        # Linear velocity per choice in the agent's frame (forward, left).
        self.linear_velocity = np.array(
            [[0.0, 0.0], [a.forward_speed, 0.0], [-a.backward_speed, 0.0], [0.0, a.side_speed], [0.0, -a.side_speed]]
        )
        omega = np.deg2rad(a.rotation_speed_deg)
        self.angular_velocity = np.array([0.0, -omega, omega])  # none, clockwise, counter-clockwise
        self.max_steps = c.max_steps
        ind = c.inducement
        self.event_steps = c.steps(ind.duration)
        self.cooldown_steps = int(round(ind.cooldown / c.dt))

    def _allocate(self) -> None:
        before = set(vars(self))
        B, N = self.num_envs, self.n_agents
        self.pos = np.zeros((B, N, 2))
        self.heading = np.zeros((B, N))
        self.goal = np.zeros((B, N, 2))
        self.alive = np.ones((B, N), dtype=bool)
        self.crashed = np.zeros((B, N), dtype=bool)
        self.t = np.zeros(B, dtype=np.int64)
        self.episode_limit = np.full(B, self.max_steps, dtype=np.int64)  # steps; shorter only when staggered
        # Inducement: one event slot per inducer (the cooldown outlasts an event: SimConfig.validate).
        self.event_steps_left = np.zeros((B, N), dtype=np.int64)
        self.event_recipients = np.zeros((B, N, N), dtype=bool)
        self.event_start_goal_dist = np.zeros((B, N))
        self.event_goal_farther = np.zeros((B, N), dtype=bool)
        self.event_start_pair_dist = np.zeros((B, N, N))
        self.event_start_recipient_pos = np.zeros((B, N, N, 2))
        self.steps_since_reminder = np.zeros((B, N), dtype=np.int64)
        self.reminders_used = np.zeros((B, N), dtype=np.int64)
        # Episode statistics.
        self.arrival_step = np.full((B, N), -1, dtype=np.int64)
        self.converge_step = np.full(B, -1, dtype=np.int64)
        self.crashes_wall = np.zeros((B, N), dtype=np.int64)
        self.crashes_agent = np.zeros((B, N), dtype=np.int64)
        self.inducer_events = np.zeros((B, N), dtype=np.int64)
        self.inducer_successes = np.zeros((B, N), dtype=np.int64)
        self.inducee_events = np.zeros((B, N), dtype=np.int64)
        self.inducee_successes = np.zeros((B, N), dtype=np.int64)
        self.path_length = np.zeros((B, N))
        # Progress reward: each agent's distance to its goal as the reward measures it.
        self.progress_distance = np.zeros((B, N))
        n_waypoints = len(self.geodesic.waypoints) if self.geodesic is not None else 0
        self.goal_waypoint_distance = np.zeros((B, N, n_waypoints))
        self.episode_return = np.zeros((B, N))
        self.group_return = np.zeros(B)
        # Everything allocated here changes as episodes run: `state_dict` saves exactly these arrays.
        self._state_names = tuple(sorted(set(vars(self)) - before))

    def seed(self, seed: int | None) -> None:
        """Reseed the spawn generator (the only randomness in the world)."""
        self.rng = np.random.default_rng(seed)

    def state_dict(self) -> dict[str, Any]:
        """Copies of every array that changes as episodes run (poses, events, statistics) and the spawn
        generator's state: restoring them continues the running episodes exactly, which is how a resumed
        training run collects the same data as one that was never stopped."""
        arrays = {name: getattr(self, name).copy() for name in self._state_names}
        return {"arrays": arrays, "rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore what `state_dict` saved; the world must have the same scenario shape and `num_envs`."""
        arrays = dict(state["arrays"])
        # Saved before staggering existed: every episode ran to the full length.
        arrays.setdefault("episode_limit", np.full(self.num_envs, self.max_steps, dtype=np.int64))
        if set(arrays) != set(self._state_names):
            raise ValueError(f"world state has arrays {sorted(arrays)}, this world needs {sorted(self._state_names)}")
        for name in self._state_names:
            current, saved = getattr(self, name), np.asarray(arrays[name])
            if saved.shape != current.shape:
                raise ValueError(
                    f"world state array {name!r} has shape {saved.shape}, this world's is {current.shape} "
                    f"(num_envs={self.num_envs}, n_agents={self.n_agents}): saved from another setup"
                )
            setattr(self, name, saved.astype(current.dtype, copy=True))
        self.rng.bit_generator.state = state["rng"]

    # ------------------------------------------------------------------ reset
    def reset(self, mask: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Start new episodes where `mask` [num_envs] is true (everywhere when None)."""
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        mask = np.asarray(mask, dtype=bool).reshape(self.num_envs)
        idx = np.flatnonzero(mask)
        if idx.size:
            if self.config.spawn == "random":
                pos, heading, goal = self._random_spawns(idx.size)
            else:
                pos = np.broadcast_to(self.scenario.spawns[:, :2], (idx.size, self.n_agents, 2))
                heading = np.broadcast_to(self.scenario.spawns[:, 2], (idx.size, self.n_agents))
                goal = np.broadcast_to(self.scenario.goals, (idx.size, self.n_agents, 2))
            self.pos[idx] = pos
            self.heading[idx] = heading
            self.goal[idx] = goal
            self.alive[idx] = True
            self.crashed[idx] = False
            self.t[idx] = 0
            self.episode_limit[idx] = self.max_steps
            self.event_steps_left[idx] = 0
            self.event_recipients[idx] = False
            self.steps_since_reminder[idx] = self.cooldown_steps  # a reminder is available at once
            self.reminders_used[idx] = 0
            self.arrival_step[idx] = -1
            for counter in (
                self.crashes_wall,
                self.crashes_agent,
                self.inducer_events,
                self.inducer_successes,
                self.inducee_events,
                self.inducee_successes,
                self.path_length,
                self.episode_return,
                self.group_return,
            ):
                counter[idx] = 0
            if self.geodesic is not None:
                self.goal_waypoint_distance[idx] = self.geodesic.goal_table(self.goal[idx])
            if self.config.rewards.goal_progress_per_metre:
                self.progress_distance[idx] = self._measure_progress_distance(idx)
            on_goal = self.on_goal()
            self._record_arrivals(on_goal, idx_mask=mask)
            self.converge_step[idx] = np.where(on_goal[idx].all(-1), 0, -1)
        return self.observe()

    def _random_spawns(self, n_envs: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Uniform poses, headings and goals in the scenario's region, by vectorised rejection.

        Agents are placed one after another (a loop over the few agents at reset, never in
        `step`); each round draws a batch of candidates for every environment at once.
        """
        N = self.n_agents
        region = self.scenario.random_region
        candidates = 32
        pos = np.zeros((n_envs, N, 2))
        heading = np.zeros((n_envs, N))
        goal = np.zeros((n_envs, N, 2))
        goal_clearance = self.config.agent.circumradius
        for k in range(N):
            pos[:, k], heading[:, k] = self._draw(
                n_envs, candidates, region, lambda p, h, k=k: self._spawn_ok(p, h, pos[:, :k], heading[:, :k]), k
            )
        for k in range(N):

            def goal_ok(g, _h, k=k):
                ok = (geometry.point_segment_distance(g, self.walls) >= goal_clearance).all(-1)
                ok &= np.linalg.norm(g - pos[:, None, k], axis=-1) >= self.config.min_goal_distance
                if k:
                    gap = np.linalg.norm(g[:, :, None, :] - goal[:, None, :k], axis=-1)
                    ok &= (gap >= 2.0 * goal_clearance).all(-1)
                return ok

            goal[:, k], _ = self._draw(n_envs, candidates, region, goal_ok, k)
        return pos, heading, goal

    def _draw(self, n_envs, candidates, region, accept, k, max_rounds: int = 200):
        """Per environment, the first accepted of repeated batches of uniform candidates."""
        out_p = np.zeros((n_envs, 2))
        out_h = np.zeros(n_envs)
        todo = np.ones(n_envs, dtype=bool)
        for _ in range(max_rounds):
            p = self.rng.uniform(region[:2], region[2:], size=(n_envs, candidates, 2))
            h = self.rng.uniform(-np.pi, np.pi, size=(n_envs, candidates))
            ok = accept(p, h) & todo[:, None]
            found = ok.any(-1)
            first = ok.argmax(-1)
            rows = np.flatnonzero(found)
            out_p[rows] = p[rows, first[rows]]
            out_h[rows] = h[rows, first[rows]]
            todo &= ~found
            if not todo.any():
                return out_p, out_h
        raise RuntimeError(
            f"scenario {self.scenario.name!r}: could not place agent {k} (spawn or goal) in random_spawn.region "
            f"{region.tolist()} after {max_rounds * candidates} tries; enlarge the region or use fewer agents"
        )

    def _spawn_ok(self, p, h, placed_pos, placed_heading) -> np.ndarray:
        """Candidates `[E, C]` that overlap no wall and no already placed agent."""
        ok = ~geometry.boxes_overlap_segments(p, h, self.half_extents, self.walls).any(-1)
        k = placed_pos.shape[1]
        if k:
            E, C = h.shape
            centers = np.concatenate([np.broadcast_to(placed_pos[:, None], (E, C, k, 2)), p[:, :, None]], axis=2)
            heads = np.concatenate([np.broadcast_to(placed_heading[:, None], (E, C, k)), h[:, :, None]], axis=2)
            ok &= ~geometry.boxes_overlap_boxes(centers, heads, self.half_extents)[..., -1, :].any(-1)
        return ok

    def stagger(self, rng: np.random.Generator) -> None:
        """Cut every running episode short at a random step, uniform between its next step and the
        full length; episodes after it run the full length. Why: environments reset together run in
        lockstep, so every batch of a few steps per environment would hold one moment of the episode
        (the same 3.2 s of every episode); staggered once, they spread over the whole episode."""
        self.episode_limit = rng.integers(self.t + 1, self.max_steps + 1).astype(np.int64)

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray) -> StepResult:
        """Advance every environment by `dt` with integer actions `[num_envs, n_agents, 3]`."""
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs, self.n_agents, 3):
            raise ValueError(f"actions must have shape {(self.num_envs, self.n_agents, 3)}, got {actions.shape}")
        if (actions < 0).any() or (actions >= np.array(ACTION_NVEC)).any():
            raise ValueError(f"actions out of range: each branch must lie in [0, {ACTION_NVEC})")
        if (self.t >= self.episode_limit).any() or (~self.alive.any(-1)).any():
            raise RuntimeError("step() on an environment whose episode ended: reset it first")
        c = self.config
        rewards = c.rewards
        alive_before = self.alive.copy()
        reward = np.zeros((self.num_envs, self.n_agents))

        self._start_reminders(actions[..., INDUCE_BRANCH] == 1)
        shaping = rewards.goal_progress_per_metre
        step_aside = rewards.inducee_separation_per_metre
        if step_aside:
            # Only events whose inducer had the farther goal (the paper's condition for a fair request).
            pos_before = self.pos.copy()
            pairs = self.event_recipients & (self.inducer() & self.event_goal_farther)[..., None]
        crashed_now = self._move(actions[..., 0], actions[..., 1])
        reward += np.where(crashed_now, rewards.collision, 0.0)
        if step_aside:
            reward += np.where(crashed_now, 0.0, step_aside * self._separation_gain(pos_before, pairs, crashed_now))
        if shaping:
            # Potential-based shaping (Phi = -k * distance to goal): over an episode it sums to
            # k * (first - last distance), so it cannot be farmed by circling.
            distance = self._measure_progress_distance()
            progress = self.progress_distance - distance
            self.progress_distance = distance
            reward += np.where(crashed_now, 0.0, shaping * progress)
        reward += self._advance_events()

        on_goal = self.on_goal()
        reward += np.where(on_goal, rewards.on_goal_per_second * c.dt, 0.0)
        # Agents removed before this step get nothing; one that crashed now gets its penalty only.
        reward = np.where(alive_before, reward, 0.0)

        all_on_goal = on_goal.all(-1)
        group_reward = np.where(all_on_goal, 0.0, rewards.group_penalty_per_second * c.dt)
        self.t += 1
        self._record_arrivals(on_goal)
        # ENV_SPEC: success is every agent on its goal at one moment *before* the limit; the state after
        # the last decision is at the limit itself (a time of 30 s reads as "never" too).
        converged_now = (self.converge_step < 0) & all_on_goal & (self.t < self.max_steps)
        self.converge_step = np.where(converged_now, self.t, self.converge_step)
        self.steps_since_reminder += 1
        self.episode_return += reward
        self.group_return += group_reward

        terminated = ~self.alive.any(-1)
        truncated = (self.t >= self.episode_limit) & ~terminated
        ended = terminated | truncated
        return StepResult(
            observation=self.observe(),
            reward=reward,
            group_reward=group_reward,
            alive=self.alive.copy(),
            agent_terminated=self.crashed & ~self.alive,
            terminated=terminated,
            truncated=truncated,
            episodes=self.episode_stats(ended) if ended.any() else None,
        )

    def _move(self, linear: np.ndarray, rotation: np.ndarray) -> np.ndarray:
        """Integrate motion over the sub-steps, with exact collision checks after each one.

        Returns the agents that crashed during this step.
        """
        v_local = self.linear_velocity[linear]  # [B, N, 2] (forward, left)
        omega = self.angular_velocity[rotation]
        crashed_now = np.zeros_like(self.alive)
        penalize = self.config.collision == "penalize"
        for _ in range(self.config.substeps):
            moving = self.alive
            prev_pos, prev_heading = self.pos.copy(), self.heading.copy()
            forward, left = geometry.box_axes(self.heading)
            delta = (v_local[..., :1] * forward + v_local[..., 1:] * left) * self.sub_dt
            self.pos = np.where(moving[..., None], self.pos + delta, self.pos)
            self.heading = np.where(moving, geometry.wrap_angle(self.heading + omega * self.sub_dt), self.heading)
            wall_hit, agent_hit = self._collisions()
            hit = wall_hit | agent_hit
            if penalize:
                # Colliding agents go back to where they were; repeat until no overlap remains.
                for _round in range(self.n_agents + 1):
                    if not hit.any():
                        break
                    self._count_crashes(hit & ~crashed_now, wall_hit, agent_hit)
                    crashed_now |= hit
                    self.pos = np.where(hit[..., None], prev_pos, self.pos)
                    self.heading = np.where(hit, prev_heading, self.heading)
                    wall_hit, agent_hit = self._collisions()
                    hit = wall_hit | agent_hit
                self.crashed |= crashed_now
            else:
                self._count_crashes(hit, wall_hit, agent_hit)
                crashed_now |= hit
                self.crashed |= hit
                self.alive &= ~hit
            self.path_length += np.linalg.norm(self.pos - prev_pos, axis=-1)
        if not penalize:
            self._drop_events_of(crashed_now)
        return crashed_now

    def _collisions(self) -> tuple[np.ndarray, np.ndarray]:
        """Live agents overlapping a wall, and live agents overlapping another live agent."""
        alive = self.alive
        wall_hit = geometry.boxes_overlap_segments(self.pos, self.heading, self.half_extents, self.walls).any(-1)
        pair = geometry.boxes_overlap_boxes(self.pos, self.heading, self.half_extents)
        pair &= alive[:, :, None] & alive[:, None, :]
        return wall_hit & alive, pair.any(-1)

    def _count_crashes(self, new: np.ndarray, wall_hit: np.ndarray, agent_hit: np.ndarray) -> None:
        self.crashes_agent += new & agent_hit
        self.crashes_wall += new & wall_hit & ~agent_hit

    # ------------------------------------------------------------------ inducement
    def _start_reminders(self, pressed: np.ndarray) -> None:
        """Start the 2 s events of agents that pressed the voice reminder and may use it."""
        ind = self.config.inducement
        if not ind.enabled:
            return
        starts = pressed & self.voice_available()
        if not starts.any():
            return
        pair = self.pos[:, :, None, :] - self.pos[:, None, :, :]  # [B, i, j, 2]: i - j
        pair_dist = np.linalg.norm(pair, axis=-1)
        goal_dist = np.linalg.norm(self.goal - self.pos, axis=-1)
        others = ~np.eye(self.n_agents, dtype=bool)
        recipients = starts[:, :, None] & self.alive[:, None, :] & others & (pair_dist <= ind.radius)
        farther = np.where(recipients, goal_dist[:, None, :], -np.inf).max(-1) < goal_dist
        s = starts
        self.event_steps_left = np.where(s, self.event_steps, self.event_steps_left)
        self.event_recipients = np.where(s[..., None], recipients, self.event_recipients)
        self.event_start_goal_dist = np.where(s, goal_dist, self.event_start_goal_dist)
        self.event_goal_farther = np.where(s, farther, self.event_goal_farther)
        self.event_start_pair_dist = np.where(s[..., None], pair_dist, self.event_start_pair_dist)
        self.event_start_recipient_pos = np.where(
            s[..., None, None], np.broadcast_to(self.pos[:, None], pair.shape), self.event_start_recipient_pos
        )
        self.steps_since_reminder = np.where(s, 0, self.steps_since_reminder)
        self.reminders_used += s
        self.inducer_events += s
        self.inducee_events += recipients.sum(1)

    def _drop_events_of(self, crashed: np.ndarray) -> None:
        """An event whose inducer crashed ends at once, with no rewards (ENV_SPEC [A])."""
        self.event_steps_left = np.where(crashed, 0, self.event_steps_left)
        self.event_recipients &= ~crashed[..., None]

    def _advance_events(self) -> np.ndarray:
        """Count events down and judge those that end this step; returns their rewards [B, N]."""
        active = self.event_steps_left > 0
        if not active.any():
            return np.zeros((self.num_envs, self.n_agents))
        self.event_steps_left = np.where(active, self.event_steps_left - 1, 0)
        ending = active & (self.event_steps_left == 0)
        if not ending.any():
            return np.zeros((self.num_envs, self.n_agents))
        ind, rw = self.config.inducement, self.config.rewards
        recipients = self.event_recipients & ending[..., None]
        goal_dist = np.linalg.norm(self.goal - self.pos, axis=-1)
        progress = self.event_start_goal_dist - goal_dist
        inducer_ok = recipients.any(-1) & self.event_goal_farther & (progress >= ind.inducer_min_progress)
        pair_dist = np.linalg.norm(self.pos[:, :, None, :] - self.pos[:, None, :, :], axis=-1)
        separation_gain = pair_dist - self.event_start_pair_dist
        displacement = np.linalg.norm(self.pos[:, None, :, :] - self.event_start_recipient_pos, axis=-1)
        recipient_ok = (separation_gain >= ind.inducee_min_separation_gain) & (
            displacement >= ind.inducee_min_displacement
        )
        judged = recipients & self.alive[:, None, :]  # a crashed recipient gets nothing
        reward = np.where(ending, np.where(inducer_ok, rw.inducer_success, rw.inducer_failure), 0.0)
        reward += np.where(judged, np.where(recipient_ok, rw.inducee_success, rw.inducee_failure), 0.0).sum(1)
        self.inducer_successes += ending & inducer_ok
        self.inducee_successes += (judged & recipient_ok).sum(1)
        self.event_recipients &= ~ending[..., None]
        return reward

    def _separation_gain(self, pos_before: np.ndarray, pairs: np.ndarray, crashed_now: np.ndarray) -> np.ndarray:
        """`[B, N]`: how much farther each inducee moved from the inducers of its running events
        this step, by its own motion (measured from where each inducer stood before the step, so an
        inducer walking up to it costs it nothing). Events whose inducer crashed now count for none."""
        pairs = pairs & ~crashed_now[..., None]  # [B, inducer, recipient]
        inducer_pos = pos_before[:, :, None, :]
        gain = np.linalg.norm(self.pos[:, None] - inducer_pos, axis=-1) - np.linalg.norm(
            pos_before[:, None] - inducer_pos, axis=-1
        )
        return np.where(pairs, gain, 0.0).sum(1)

    def inducer(self) -> np.ndarray:
        """Agents running a voice-reminder event right now [B, N]."""
        return self.event_steps_left > 0

    def voice_available(self) -> np.ndarray:
        """Live agents whose voice-reminder press would start an event now `[B, N]`: inducement on,
        not an inducee, cooldown run out, fewer than `max_uses` this episode (ENV_SPEC)."""
        ind = self.config.inducement
        if not ind.enabled:
            return np.zeros_like(self.alive)
        return (
            self.alive
            & ~self.inducee()
            & (self.steps_since_reminder >= self.cooldown_steps)
            & (self.reminders_used < ind.max_uses)
        )

    def inducee(self) -> np.ndarray:
        """Live agents that are recipients of at least one running event [B, N]."""
        return (self.event_recipients & (self.event_steps_left > 0)[..., None]).any(1) & self.alive

    # ------------------------------------------------------------------ observation
    def _measure_progress_distance(self, idx: np.ndarray | slice = slice(None)) -> np.ndarray:
        """Distance `[B, N]` of each agent (in environments `idx`) to its goal, as the progress
        reward measures it: straight, or around the walls (geodesic)."""
        if self.geodesic is None:
            return np.linalg.norm(self.goal[idx] - self.pos[idx], axis=-1)
        return self.geodesic.distance(self.pos[idx], self.goal[idx], self.goal_waypoint_distance[idx])

    def on_goal(self) -> np.ndarray:
        """`[B, N]` bool: each live agent's centre inside its goal disc (what success and the on-goal reward count)."""
        return (np.linalg.norm(self.goal - self.pos, axis=-1) < self.config.goal_radius) & self.alive

    def observe(self) -> dict[str, np.ndarray]:
        """Observations of every agent (float32); removed agents see all zeros."""
        alive = self.alive
        inducer = self.inducer()
        rays = self.cast_rays(inducer)
        to_goal = self.goal - self.pos
        dist = np.clip(np.linalg.norm(to_goal, axis=-1) / self.room_diagonal, 0.0, 1.0)
        angle = geometry.wrap_angle(np.arctan2(to_goal[..., 1], to_goal[..., 0]) - self.heading)
        angle = encode_goal_angle(angle, self.config.goal_angle_encoding)
        goal = np.concatenate([dist[..., None], angle], axis=-1).astype(np.float32)
        status = np.stack([self.on_goal(), inducer & alive, self.inducee()], axis=-1).astype(np.float32)
        mask = alive[..., None]
        return {
            "rays": np.where(mask[..., None], rays, np.float32(0.0)),
            "goal": np.where(mask, goal, np.float32(0.0)),
            "status": np.where(mask, status, np.float32(0.0)),
        }

    def cast_rays(self, inducer: np.ndarray | None = None, envs: slice | np.ndarray | None = None) -> np.ndarray:
        """Ray sensor `[B, N, R, 5]`: tag one-hot (wall, agent, inducer), hit-nothing, fraction.

        Computed in float32 (the observation's precision) over `[B, N, R, walls]` and
        `[B, N, R, agents]` at once; `envs` selects a subset of environments (e.g. to render one).
        """
        envs = slice(None) if envs is None else envs
        inducer = (self.inducer() if inducer is None else inducer)[envs]
        alive = self.alive[envs]
        f32 = np.float32
        L = self.config.sensor.ray_length
        pos, heading = self.pos[envs].astype(f32), self.heading[envs].astype(f32)
        angles = heading[..., None] + self.ray_offsets.astype(f32)  # [B, N, R]
        rays = np.stack([np.cos(angles), np.sin(angles)], axis=-1) * f32(L)  # [B, N, R, 2]
        origin = pos[:, :, None, :]
        wall_t = geometry.ray_segment_fraction(origin, rays, self.walls.astype(f32)).min(0)  # [B, N, R]
        # Targets on the leading axis, so the nearest-target min is a fast outer reduction.
        agent_t = geometry.ray_box_fraction(
            origin[None],
            rays[None],
            pos.transpose(1, 0, 2)[:, :, None, None, :],
            heading.T[:, :, None, None],
            self.half_extents,
        )  # [M(target), B, N(viewer), R]
        # Own box and removed agents are invisible: add +inf to their hit fractions.
        visible = alive[:, None, :] & ~np.eye(self.n_agents, dtype=bool)  # [B, N, M]
        agent_t = agent_t + np.where(visible, 0.0, np.inf).astype(f32).transpose(2, 0, 1)[..., None]
        nearest_agent_t = agent_t.min(0)
        nearest_inducer_t = np.where(inducer.T[:, :, None, None], agent_t, np.inf).min(0)
        t = np.minimum(wall_t, nearest_agent_t)
        hit = t <= 1.0
        agent_first = hit & (nearest_agent_t < wall_t)
        by_inducer = agent_first & (nearest_inducer_t <= nearest_agent_t)
        out = np.empty(t.shape + (RAY_FEATURES,), dtype=f32)
        out[..., 0] = hit & ~agent_first
        out[..., 1] = agent_first & ~by_inducer
        out[..., 2] = by_inducer
        out[..., 3] = ~hit
        out[..., 4] = np.where(hit, t, 1.0)
        return out

    # ------------------------------------------------------------------ statistics
    def _record_arrivals(self, on_goal: np.ndarray, idx_mask: np.ndarray | None = None) -> None:
        new = on_goal & (self.arrival_step < 0)
        if idx_mask is not None:
            new &= idx_mask[:, None]
        self.arrival_step = np.where(new, self.t[:, None], self.arrival_step)

    def episode_stats(self, ended: np.ndarray) -> dict[str, np.ndarray]:
        """ENV_SPEC "What an episode reports", for the environments where `ended` is true."""
        idx = np.flatnonzero(ended)
        dt, limit = self.config.dt, self.config.episode_length
        converged = self.converge_step[idx] >= 0
        arrived = self.arrival_step[idx] >= 0
        return {
            "env_index": idx,
            "success": converged,
            "convergence_time": np.where(converged, self.converge_step[idx] * dt, limit),
            "episode_time": self.t[idx] * dt,
            "arrived": arrived,
            "arrival_time": np.where(arrived, self.arrival_step[idx] * dt, limit),
            "crashed": self.crashed[idx].copy(),
            "crashes_wall": self.crashes_wall[idx].sum(-1),
            "crashes_agent": self.crashes_agent[idx].sum(-1),
            "voice_reminders": self.reminders_used[idx].copy(),
            "inducer_events": self.inducer_events[idx].copy(),
            "inducer_successes": self.inducer_successes[idx].copy(),
            "inducee_events": self.inducee_events[idx].copy(),
            "inducee_successes": self.inducee_successes[idx].copy(),
            "path_length": self.path_length[idx].copy(),
            "return": self.episode_return[idx].copy(),
            "group_return": self.group_return[idx].copy(),
        }
