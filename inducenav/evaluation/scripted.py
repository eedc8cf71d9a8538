"""Scripted agents: a diagnostic target and the demonstrators of S3 and S2.

In S3 the group converges only if the blockers step aside when the target calls *and* the
target walks through the opening they leave. When a trained run gets 0% success, pairing its
learned blockers with `InducingTarget` (the target's half of the paper's solution, scripted)
tells the two apart: if this target gets through, the blockers have learned their part and the
learned target has not. `benchmarks/s3_scripted_target.py` runs it on trained runs.

With `SteppingAsideBlockers` for the others it is the whole paper solution of S3, scripted: the
demonstrator that `imitation=s3_scripted` records demonstrations from (`DEMONSTRATORS`).

`S2Demonstrator` scripts S2's ways through: the corridor, where the target calls and blue steps
aside (the paper's inducement solution), and, without a call, the upper route among the upper
group (S2-1's way without inducement) or the long lower route (the only one in S2-2), so that
cloning can be given to both variants of a comparison alike.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase

from inducenav.envs.torchrl_env import InduceNavEnv
from inducenav.evaluation.rollout import Policy
from inducenav.sim import INDUCE_BRANCH
from inducenav.sim.geometry import wrap_angle

FORWARD, NO_MOVE, BACKWARD, LEFT, RIGHT = 1, 0, 2, 3, 4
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
        action[:, INDUCE_BRANCH] = np.where(call_now | in_zone, VOICE, 0)  # presses after the first do nothing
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


def s3_demonstrator(env: InduceNavEnv, *, call_distance: float = 6.3, call_zone: float = 1.0) -> InducingTarget:
    """S3's paper solution, scripted: the target calls `call_distance` from its goal, 1.3 m before the
    door, without stopping (and keeps pressing, which does nothing more, for the next `call_zone`
    metres, so that the call is not a single state among hundreds); the blockers step aside for the
    event and return once it is past (6.8 s on the set spawn)."""
    if not call_distance > 0 or not call_zone >= 0:
        raise ValueError(f"call_distance={call_distance!r} must be > 0 and call_zone={call_zone!r} >= 0 (metres)")
    return InducingTarget(
        env, SteppingAsideBlockers(env), call_distance=call_distance, call_zone=call_zone, stop_to_call=False
    )


def walk_to(
    world,
    points: np.ndarray,
    go: np.ndarray,
    *,
    arrive: float = 0.1,
    step_within: float = 0.3,
    turn_in_place: float = 0.4,
    back_within: float = 1.5,
) -> tuple[np.ndarray, np.ndarray]:
    """Linear and rotation choices `[B, N]` that take every agent with `go` to its point `[B, N, 2]`:
    turn towards it (in place when more than `turn_in_place` radians off), walk forward, stop within
    `arrive` metres. Closer than `step_within` metres it steps there without turning (forward,
    backward or sideways, whichever points nearest the way), and a point less than `back_within`
    metres behind (more than 150 degrees off) is reached walking backward: an agent squeezed
    against a wall or a neighbour never sweeps its box round to correct a small slip."""
    to = points - world.pos
    distance = np.linalg.norm(to, axis=-1)
    off = wrap_angle(np.arctan2(to[..., 1], to[..., 0]) - world.heading)
    tolerance = 0.5 * np.deg2rad(world.config.agent.rotation_speed_deg) * world.config.dt  # half a turn step
    behind = (np.abs(off) > np.deg2rad(150.0)) & (distance < back_within)
    rotation = np.where((np.abs(off) <= tolerance) | behind, NO_TURN, np.where(off > 0, COUNTER_CLOCKWISE, CLOCKWISE))
    linear = np.where(behind, BACKWARD, np.where(np.abs(off) > turn_in_place, NO_MOVE, FORWARD))
    near = distance < step_within
    step = np.array([FORWARD, LEFT, BACKWARD, RIGHT])[np.round(off / (np.pi / 2)).astype(np.int64) % 4]
    linear, rotation = np.where(near, step, linear), np.where(near, NO_TURN, rotation)
    stop = ~go | (distance <= arrive)
    return np.where(stop, NO_MOVE, linear), np.where(stop, NO_TURN, rotation)


def give_way(world, priority: tuple[int, ...], distance: float) -> np.ndarray:
    """`[B, N]` False for an agent of `priority` that has an agent ranked before it (a live one)
    within `distance` metres and within 60 degrees of its heading, not yet on its goal: it stands
    until that one is past. Ranked agents never wait for later ones, so the order cannot deadlock;
    one on its goal stays there and is not waited for (in S2 no goal lies on another's path)."""
    rank = np.full(world.n_agents, len(priority))  # unranked agents neither wait nor are waited for
    rank[list(priority)] = np.arange(len(priority))
    earlier = (rank[None, :] < rank[:, None]) & (rank[:, None] < len(priority))  # [i, j]: j ranks before i
    forward = np.stack([np.cos(world.heading), np.sin(world.heading)], axis=-1)
    rel = world.pos[:, None, :, :] - world.pos[:, :, None, :]  # [B, i, j, 2]: from i to j
    d = np.linalg.norm(rel, axis=-1)
    ahead = (rel * forward[:, :, None, :]).sum(-1) > 0.5 * d
    moving = world.alive & ~world.on_goal()
    blocked = earlier[None] & moving[:, None, :] & (d < distance) & ahead
    go = ~blocked.any(-1)
    return go


ROUTES = ("corridor", "lower", "upper")


class S2Demonstrator:
    """S2's set spawn solved by script, along `route`:

    - `"corridor"` (the paper's inducement solution): the target steps right into a lane at
      `lane_y` (strafing, so its heading stays exactly along the corridor; at its spawn, or with
      `lane_from_x` once it has walked its spawn's line to that x), walks it, calls when blue
      is 1.4-2.4 m ahead and still in the way, and waits 1.6 m behind it; blue, once called, turns
      and walks to `aside` (up against the corridor's upper wall, its narrow side across; it stops
      within 0.1 m of it, at y = 0.41 m, leaving the target in its lane 0.2 m to spare: 0.085 m above
      the lower wall, 0.11 m below blue) and walks
      back to its goal once the target is 1.5 m past it;
    - `"lower"` (without inducement): the target walks under the U of walls through `lower_waypoints`
      and never calls; blue stays on its goal;
    - `"upper"` (without inducement, S2-1 only: S2-2 closes it): the target walks over the corridor
      through `upper_waypoints`, above agent 4's goal and below 2's and 3's, giving way to the upper
      group (last in the order); blue stays on its goal.

    In each the upper group (agents 2-4, whose straight paths cross) walks straight to its goals,
    giving way in the order `priority` (`give_way`). Memoryless: every choice is read off the
    world's state (the target has called when `reminders_used[:, 0] > 0`). Reads `env.world`.
    """

    def __init__(
        self,
        env: InduceNavEnv,
        route: str,
        *,
        lane_y: float = -0.47,
        lane_from_x: float | None = None,
        aside: tuple[float, float] = (0.0, 0.5),
        lower_waypoints: tuple[tuple[float, float], tuple[float, float]] = ((-3.3, -6.5), (3.3, -6.5)),
        upper_waypoints: tuple[tuple[float, float], tuple[float, float]] = ((-2.0, 3.4), (3.0, 3.4)),
        priority: tuple[int, ...] = (4, 2, 3),
        give_way_distance: float = 3.0,
    ) -> None:
        if route not in ROUTES:
            raise ValueError(f"route={route!r} is not allowed: one of {ROUTES}")
        if env.world.n_agents != 5:
            raise ValueError(f"S2's demonstrator scripts 5 agents, the scenario has {env.world.n_agents}")
        self.env, self.route = env, route
        self.lane_y, self.aside = float(lane_y), _points("aside", aside, (2,))
        try:
            from_x = -math.inf if lane_from_x is None else float(lane_from_x)
        except (TypeError, ValueError):
            from_x = math.nan
        if lane_from_x is not None and not math.isfinite(from_x):
            raise ValueError(f"lane_from_x={lane_from_x!r} must be a finite x (metres) or None (from the spawn)")
        self.lane_from_x = from_x
        waypoints = ("lower_waypoints", lower_waypoints) if route == "lower" else ("upper_waypoints", upper_waypoints)
        self.waypoints = _points(*waypoints, (2, 2))
        if not all(a in (1, 2, 3, 4) for a in priority) or len(set(priority)) != len(priority):
            raise ValueError(f"priority={list(priority)!r} must list distinct agents among 1-4 (the target goes last)")
        if not give_way_distance > 0:
            raise ValueError(f"give_way_distance={give_way_distance!r} must be > 0 (metres)")
        self.priority, self.give_way_distance = tuple(int(a) for a in priority), float(give_way_distance)

    def actions(self) -> np.ndarray:
        """`[num_envs, 5, 3]` branch choices for the world's current state."""
        w = self.env.world
        order = self.priority + ((0,) if self.route == "upper" else ())  # the target gives way last
        points, go = w.goal.copy(), w.alive & give_way(w, order, self.give_way_distance)
        target, blue = w.pos[:, 0], w.pos[:, 1]
        strafe = np.zeros(w.num_envs, dtype=np.int64)  # the target's sideways step, NO_MOVE for none
        voice = np.zeros(w.num_envs, dtype=np.int64)
        if self.route == "corridor":
            gap = np.linalg.norm(blue - target, axis=-1)
            in_the_way = (blue[:, 1] < self.aside[1] - 0.15) & (blue[:, 0] > target[:, 0])
            voice[:] = in_the_way & (gap >= 1.4) & (gap <= 2.4)
            called = w.reminders_used[:, 0] > 0
            past = target[:, 0] > blue[:, 0] + 1.5
            points[:, 1] = np.where((called & ~past)[:, None], self.aside, w.goal[:, 1])
            corridor_end = self.aside[0] + 3.0
            in_lane = target[:, 0] < corridor_end
            steps = in_lane & (target[:, 0] >= self.lane_from_x)  # before `lane_from_x` it keeps its line
            drift = target[:, 1] - self.lane_y  # back into the lane whenever it is off by more than 4 cm
            strafe = np.where(steps & (drift > 0.04), RIGHT, np.where(steps & (drift < -0.04), LEFT, NO_MOVE))
            ahead = np.stack([target[:, 0] + 2.0, target[:, 1]], axis=-1)  # straight on along the lane
            points[:, 0] = np.where(in_lane[:, None], ahead, w.goal[:, 0])
            go[:, 0] &= ~(in_the_way & (gap < 1.6))
        else:
            first, second = self.waypoints
            if self.route == "lower":
                before_first = (target[:, 0] < first[0] + 0.3) & (target[:, 1] > first[1] + 0.5)
            else:
                before_first = target[:, 0] < first[0] - 0.3
            points[:, 0] = np.where(
                before_first[:, None], first, np.where((target[:, 0] < second[0] - 0.3)[:, None], second, w.goal[:, 0])
            )
        linear, rotation = walk_to(w, points, go)
        sideways = strafe != NO_MOVE
        linear[:, 0] = np.where(sideways & go[:, 0], strafe, linear[:, 0])
        rotation[:, 0] = np.where(sideways, NO_TURN, rotation[:, 0])
        action = np.zeros((w.num_envs, w.n_agents, 3), dtype=np.int64)
        action[..., 0], action[..., 1], action[:, 0, INDUCE_BRANCH] = linear, rotation, voice
        return action

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        return td.set(("agents", "action"), torch.from_numpy(self.actions()))


def _points(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    try:
        points = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        points = None
    if points is None or points.shape != shape or not np.isfinite(points).all():
        what = "[x, y]" if shape == (2,) else "[[x, y], [x, y]]"
        raise ValueError(f"{name}={value!r} must be {what} (metres)")
    return points


@dataclasses.dataclass(frozen=True)
class Demonstrator:
    """A named demonstrator: how to build it on an environment (`build(env, **options)`), whether it
    calls (one that does cannot demonstrate where the voice reminder is masked), and the keyword
    `options` of its geometry that `imitation.options` may set (`conf/imitation/<name>.yaml` lists them
    with their values)."""

    build: Callable[..., Policy]
    calls: bool
    options: tuple[str, ...] = ()

    def check_options(self, options: Mapping[str, Any]) -> None:
        unknown = sorted(set(options) - set(self.options))
        if unknown:
            raise ValueError(f"{unknown} not allowed: this demonstrator's options are {sorted(self.options)}")


_GIVE_WAY = ("priority", "give_way_distance")

#: Demonstrators by name (`imitation.demonstrator`).
DEMONSTRATORS = {
    "s3_scripted": Demonstrator(s3_demonstrator, calls=True, options=("call_distance", "call_zone")),
    "s2_corridor": Demonstrator(
        functools.partial(S2Demonstrator, route="corridor"),
        calls=True,
        options=("lane_y", "lane_from_x", "aside", *_GIVE_WAY),
    ),
    "s2_lower_route": Demonstrator(
        functools.partial(S2Demonstrator, route="lower"), calls=False, options=("lower_waypoints", *_GIVE_WAY)
    ),
    "s2_upper_route": Demonstrator(
        functools.partial(S2Demonstrator, route="upper"), calls=False, options=("upper_waypoints", *_GIVE_WAY)
    ),
}
