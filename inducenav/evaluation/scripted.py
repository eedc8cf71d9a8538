"""A scripted target for asking which half of a learned behaviour is missing.

In S3 the group converges only if the blockers step aside when the target calls *and* the
target walks through the opening they leave. When a trained run gets 0% success, pairing its
learned blockers with `InducingTarget` (the target's half of the paper's solution, scripted)
tells the two apart: if this target gets through, the blockers have learned their part and the
learned target has not. `benchmarks/s3_scripted_target.py` runs it on trained runs.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase

from inducenav.envs.torchrl_env import InduceNavEnv
from inducenav.evaluation.rollout import Policy
from inducenav.sim.geometry import wrap_angle

FORWARD, NO_MOVE = 1, 0
CLOCKWISE, COUNTER_CLOCKWISE, NO_TURN = 1, 2, 0
VOICE = 1


class InducingTarget:
    """Agent 0 walks straight at its goal, calls at `call_distance` from it, waits `wait` seconds
    and walks on; the other agents act as `others` decides (standing still if None).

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
    ) -> None:
        if call_distance <= 0:
            raise ValueError(f"call_distance={call_distance!r} must be > 0 (metres from the goal)")
        if wait < 0:
            raise ValueError(f"wait={wait!r} must be >= 0 (seconds)")
        self.env = env
        self.others = others
        self.call_distance = float(call_distance)
        self.wait_steps = int(round(wait / env.world.config.dt))
        self.heading_tolerance = float(heading_tolerance)

    def target_action(self) -> np.ndarray:
        """`[num_envs, 3]` branch choices of agent 0 for the world's current state."""
        w = self.env.world
        to_goal = w.goal[:, 0] - w.pos[:, 0]
        distance = np.linalg.norm(to_goal, axis=-1)
        off = wrap_angle(np.arctan2(to_goal[:, 1], to_goal[:, 0]) - w.heading[:, 0])
        turn = np.where(np.abs(off) <= self.heading_tolerance, NO_TURN, np.where(off > 0, COUNTER_CLOCKWISE, CLOCKWISE))
        called = w.reminders_used[:, 0] > 0
        call_now = ~called & (distance <= self.call_distance)
        waiting = called & (w.steps_since_reminder[:, 0] < self.wait_steps)
        home = distance <= 0.1  # well inside the goal disc: stop there
        action = np.zeros((w.num_envs, 3), dtype=np.int64)
        action[:, 0] = np.where(call_now | waiting | home, NO_MOVE, FORWARD)
        action[:, 1] = np.where(call_now, NO_TURN, turn)
        action[:, 2] = np.where(call_now, VOICE, 0)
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
