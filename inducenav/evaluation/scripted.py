"""Scripted agents: a diagnostic target and S3's demonstrator.

In S3 the group converges only if the blockers step aside when the target calls *and* the
target walks through the opening they leave. When a trained run gets 0% success, pairing its
learned blockers with `InducingTarget` (the target's half of the paper's solution, scripted)
tells the two apart: if this target gets through, the blockers have learned their part and the
learned target has not. `benchmarks/s3_scripted_target.py` runs it on trained runs.

With `SteppingAsideBlockers` for the others it is the whole paper solution of S3, scripted: the
demonstrator that `imitation=s3_scripted` records demonstrations from (`DEMONSTRATORS`).
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase

from inducenav.envs.torchrl_env import InduceNavEnv
from inducenav.evaluation.rollout import Policy
from inducenav.sim.geometry import wrap_angle

FORWARD, NO_MOVE, BACKWARD = 1, 0, 2
CLOCKWISE, COUNTER_CLOCKWISE, NO_TURN = 1, 2, 0
VOICE = 1


class InducingTarget:
    """Agent 0 walks straight at its goal, calls at `call_distance` from it, waits `wait` seconds
    and walks on; the other agents act as `others` decides (standing still if None).

    With `stop_to_call=False` it walks on through the step it calls in; with `call_zone > 0` it
    keeps pressing while it walks the next `call_zone` metres (a press during the event or the
    cooldown does nothing), so that a demonstration shows the call as a stretch of states.
    It steers by the world's true heading and goal (turning whenever it is more than
    `heading_tolerance` radians off the straight line), so it suits layouts whose straight line
    from spawn to goal is the way through (S3's set spawn: the door is on the line). It reads
    `env.world`, so it must run on that environment (`run_episodes(..., env=env)`).
    """

    def __init__(
        self,
        env: InduceNavEnv,
        others: Policy | None = None,
        *,
        call_distance: float = 6.3,
        wait: float = 0.0,
        heading_tolerance: float = 0.05,
        call_zone: float = 0.0,
        stop_to_call: bool = True,
    ) -> None:
        if call_distance <= 0:
            raise ValueError(f"call_distance={call_distance!r} must be > 0 (metres from the goal)")
        if wait < 0:
            raise ValueError(f"wait={wait!r} must be >= 0 (seconds)")
        if call_zone < 0:
            raise ValueError(f"call_zone={call_zone!r} must be >= 0 (metres)")
        self.env = env
        self.others = others
        self.call_distance = float(call_distance)
        self.wait_steps = int(round(wait / env.world.config.dt))
        self.heading_tolerance = float(heading_tolerance)
        self.call_zone = float(call_zone)
        self.stop_to_call = bool(stop_to_call)

    def target_action(self) -> np.ndarray:
        """`[num_envs, 3]` branch choices of agent 0 for the world's current state."""
        w = self.env.world
        to_goal = w.goal[:, 0] - w.pos[:, 0]
        distance = np.linalg.norm(to_goal, axis=-1)
        off = wrap_angle(np.arctan2(to_goal[:, 1], to_goal[:, 0]) - w.heading[:, 0])
        turn = np.where(np.abs(off) <= self.heading_tolerance, NO_TURN, np.where(off > 0, COUNTER_CLOCKWISE, CLOCKWISE))
        called = w.reminders_used[:, 0] > 0
        call_now = ~called & (distance <= self.call_distance)
        in_zone = (distance <= self.call_distance) & (distance >= self.call_distance - self.call_zone)
        waiting = called & (w.steps_since_reminder[:, 0] < self.wait_steps)
        home = distance <= 0.1  # well inside the goal disc: stop there
        stop = (call_now & self.stop_to_call) | waiting | home
        action = np.zeros((w.num_envs, 3), dtype=np.int64)
        action[:, 0] = np.where(stop, NO_MOVE, FORWARD)
        action[:, 1] = np.where(call_now & self.stop_to_call, NO_TURN, turn)
        action[:, 2] = np.where(call_now | in_zone, VOICE, 0)  # presses after the first do nothing
        return action

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        if self.others is not None:
            td = self.others(td)
            action = td.get(("agents", "action")).clone()
        else:
            w = self.env.world
            action = torch.zeros(w.num_envs, w.n_agents, 3, dtype=torch.long)
        action[:, 0] = torch.from_numpy(self.target_action()).to(action)
        td.set(("agents", "action"), action)
        return td


class SteppingAsideBlockers:
    """Every agent but the target, as S3's blockers answer a call: stand on the goal, back away
    along their heading while they are inducees, and once the event is over walk back to the
    goal when no other agent is within `clearance` metres of it. Never calls.

    Backing away along the heading is the way out of the door in S3's set spawn, where blue and
    purple face each other across it; it is not a general avoidance rule.
    """

    def __init__(self, env: InduceNavEnv, *, clearance: float = 1.2, home: float = 0.1) -> None:
        if clearance <= 0 or home <= 0:
            raise ValueError(f"clearance={clearance!r} and home={home!r} must be > 0 (metres)")
        self.env, self.clearance, self.home = env, float(clearance), float(home)

    def actions(self) -> np.ndarray:
        """`[num_envs, n_agents, 3]` branch choices (the target's row is left at no-op)."""
        w = self.env.world
        to_goal = w.goal - w.pos  # [B, N, 2]
        off_goal = np.linalg.norm(to_goal, axis=-1) > self.home
        # distance of every active agent j to the goal of agent i: [B, i, j]
        near = np.linalg.norm(w.pos[:, None, :, :] - w.goal[:, :, None, :], axis=-1) < self.clearance
        near &= w.alive[:, None, :] & ~np.eye(w.n_agents, dtype=bool)[None]
        ahead = (to_goal * np.stack([np.cos(w.heading), np.sin(w.heading)], axis=-1)).sum(-1) >= 0
        called = w.inducee()
        walk_back = ~called & off_goal & ~near.any(-1)
        action = np.zeros((w.num_envs, w.n_agents, 3), dtype=np.int64)
        homeward = np.where(ahead, FORWARD, BACKWARD)
        action[..., 0] = np.where(called, BACKWARD, np.where(walk_back, homeward, NO_MOVE))
        action[:, 0] = 0
        return action

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        return td.set(("agents", "action"), torch.from_numpy(self.actions()))


def s3_demonstrator(env: InduceNavEnv) -> InducingTarget:
    """S3's paper solution, scripted: the target calls 1.3 m before the door without stopping (and
    keeps pressing, which does nothing more, for the next metre, so that the call is not a single
    state among hundreds); the blockers step aside for the event and return once it is past (6.8 s
    on the set spawn)."""
    return InducingTarget(env, SteppingAsideBlockers(env), call_distance=6.3, call_zone=1.0, stop_to_call=False)


#: Demonstrators by name (`imitation.demonstrator`): env -> policy reading that env's world.
DEMONSTRATORS = {"s3_scripted": s3_demonstrator}
