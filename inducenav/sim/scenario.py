"""Scenarios: walls, set spawns, goals and the random-spawn region of one room, loaded from YAML.

A scenario is data (ENV_SPEC, "Scenarios"): `conf/scenario/<name>.yaml` for the packaged
layouts, or any file in the same format. `load_scenario` accepts a packaged name, a path, an
already parsed mapping or a `Scenario`, and checks everything a simulation relies on before it
starts: types and shapes, walls inside the room, spawn boxes clear of walls and of each other,
goal discs clear of walls, goals where an agent box can stand, and a non-empty random-spawn
region inside the room. Every error names the scenario, the key, the bad value and what is
allowed.

A file may say which of the paper's situations its layout stands for (`situation: s2_2`; by
default its own name), so that a variant of a situation (`s2_2_wide`) is compared with the
paper's numbers and checked against the paper's findings for that situation by the report.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from inducenav.sim.config import CONF_DIR, SimConfig
from inducenav.sim.geometry import boxes_overlap_boxes, boxes_overlap_segments, point_segment_distance, room_walls

SCENARIO_DIR = CONF_DIR / "scenario"

TOP_LEVEL_KEYS = ("name", "situation", "n_agents", "room", "walls", "agents", "random_spawn")
REQUIRED_KEYS = ("name", "n_agents", "room", "agents")
AGENT_KEYS = ("spawn", "goal")
RANDOM_SPAWN_KEYS = ("region",)

#: Slack (metres) for points lying exactly on the room's boundary (wall endpoints, regions).
_EPS = 1e-9


class ScenarioError(ValueError):
    """A scenario is missing, malformed, or describes a layout the simulator cannot start from."""


@dataclass(frozen=True, eq=False)
class Scenario:
    """One room layout. Arrays are float64 and read-only.

    `walls` holds the interior segments only; `all_walls` adds the four outer walls. Spawn
    headings are in radians (the file gives degrees).
    """

    name: str
    n_agents: int
    room: tuple[float, float]
    walls: np.ndarray  # [W, 4] x1, y1, x2, y2
    spawns: np.ndarray  # [N, 3] x, y, heading (rad)
    goals: np.ndarray  # [N, 2]
    random_region: np.ndarray  # [4] xmin, ymin, xmax, ymax
    situation: str = ""  # the paper's situation this layout stands for; "" means its name

    def __post_init__(self) -> None:
        if not self.situation:
            object.__setattr__(self, "situation", self.name)

    @property
    def all_walls(self) -> np.ndarray:
        """Outer room walls followed by the interior ones, `[4 + W, 4]`."""
        return np.concatenate([room_walls(*self.room), self.walls], axis=0)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scenario):
            return NotImplemented
        return (
            self.name == other.name
            and self.situation == other.situation
            and self.n_agents == other.n_agents
            and tuple(self.room) == tuple(other.room)
            and all(
                np.array_equal(getattr(self, key), getattr(other, key))
                for key in ("walls", "spawns", "goals", "random_region")
            )
        )

    def __hash__(self) -> int:
        return hash(
            (
                self.name,
                self.situation,
                self.n_agents,
                tuple(self.room),
                self.walls.tobytes(),
                self.spawns.tobytes(),
                self.goals.tobytes(),
                self.random_region.tobytes(),
            )
        )


def available_scenarios() -> list[str]:
    """Names of the packaged scenarios (`conf/scenario/*.yaml`), sorted."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def load_scenario(
    source: str | os.PathLike | Mapping[str, Any] | Scenario, config: SimConfig | None = None
) -> Scenario:
    """Load and validate a scenario.

    `source` is a packaged name (`"s3"`), a path to a YAML file, a mapping in the file's format,
    or a `Scenario` (returned as is once it passes validation). `config` (default
    `SimConfig.default()`) supplies the agent box and goal radius the checks use.
    """
    config = SimConfig.default() if config is None else config
    if isinstance(source, Scenario):
        _check_arrays(source, f"scenario {source.name!r}")
        _validate(source, config, f"scenario {source.name!r}")
        return source
    if isinstance(source, Mapping):
        where = f"scenario {source.get('name', '<unnamed>')!r} (mapping)"
        data: Any = source
    else:
        path, where = _resolve(source)
        try:
            with open(path) as f:
                data = yaml.safe_load(f)
        except yaml.YAMLError as err:
            raise ScenarioError(f"{where}: not valid YAML: {err}") from err
    scenario = _parse(data, config, where)
    _validate(scenario, config, where)
    return scenario


# --- sources -----------------------------------------------------------------------------


def _resolve(source: str | os.PathLike) -> tuple[Path, str]:
    """The file behind a name or path, and how errors should call it."""
    if not isinstance(source, (str, os.PathLike)):
        raise ScenarioError(
            f"scenario source {source!r} has type {type(source).__name__}; allowed: a packaged name "
            f"{available_scenarios()}, a path to a YAML file, a mapping or a Scenario"
        )
    text = os.fspath(source)
    looks_like_path = not isinstance(source, str) or os.sep in text or "/" in text or text.endswith((".yaml", ".yml"))
    if not looks_like_path:
        path = SCENARIO_DIR / f"{text}.yaml"
        if not path.is_file():
            raise ScenarioError(
                f"unknown scenario name {text!r}; available: {available_scenarios()} (or give a path to a YAML file)"
            )
        return path, f"scenario {text!r} ({path})"
    path = Path(text)
    if not path.is_file():
        raise ScenarioError(f"scenario file {str(path)!r} does not exist (packaged names: {available_scenarios()})")
    return path, f"scenario file {str(path)!r}"


# --- parsing: types and shapes -----------------------------------------------------------


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _numbers(value: Any, length: int, key: str, where: str, meaning: str) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != length or not all(_is_number(v) for v in value):
        raise ScenarioError(
            f"{where}: {key}={value!r} is not allowed: must be a list of {length} finite numbers {meaning}"
        )
    return [float(v) for v in value]


def _check_keys(data: Any, key: str, where: str, allowed: tuple[str, ...], required: tuple[str, ...]) -> None:
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{where}: {key} must be a mapping with keys {list(allowed)}, got {data!r}")
    unknown = sorted(str(k) for k in data if k not in allowed)
    if unknown:
        raise ScenarioError(
            f"{where}: unknown key {key}.{unknown[0]} (value {data[unknown[0]]!r}); allowed keys: {list(allowed)}"
        )
    missing = [k for k in required if k not in data]
    if missing:
        raise ScenarioError(f"{where}: missing key {key}.{missing[0]}; required keys: {list(required)}")


def _parse(data: Any, config: SimConfig, where: str) -> Scenario:
    _check_keys(data, "scenario", where, TOP_LEVEL_KEYS, REQUIRED_KEYS)
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where}: name={name!r} is not allowed: must be a non-empty string")
    situation = data.get("situation", name)
    if not isinstance(situation, str) or not situation:
        raise ScenarioError(
            f"{where}: situation={situation!r} is not allowed: must be a non-empty string, the paper's "
            f"situation the layout stands for (s1, s2_1, s2_2, s3) or a name of your own"
        )
    n_agents = data["n_agents"]
    if isinstance(n_agents, bool) or not isinstance(n_agents, int) or n_agents < 1:
        raise ScenarioError(f"{where}: n_agents={n_agents!r} is not allowed: must be an integer >= 1")
    room = _numbers(data["room"], 2, "room", where, "[width, height] (m)")
    if room[0] <= 0 or room[1] <= 0:
        raise ScenarioError(f"{where}: room={data['room']!r} is not allowed: width and height must be > 0")

    walls_data = data.get("walls", [])
    walls_data = [] if walls_data is None else walls_data
    if not isinstance(walls_data, list):
        raise ScenarioError(f"{where}: walls={walls_data!r} is not allowed: must be a list of [x1, y1, x2, y2]")
    walls = [_numbers(w, 4, f"walls[{i}]", where, "[x1, y1, x2, y2] (m)") for i, w in enumerate(walls_data)]

    agents = data["agents"]
    if not isinstance(agents, list):
        raise ScenarioError(
            f"{where}: agents={agents!r} is not allowed: must be a list of {{spawn: [x, y, heading_deg], goal: [x, y]}}"
        )
    if len(agents) != n_agents:
        raise ScenarioError(
            f"{where}: n_agents={n_agents} does not match the {len(agents)} entries under agents; they must be equal"
        )
    spawns, goals = [], []
    for i, agent in enumerate(agents):
        _check_keys(agent, f"agents[{i}]", where, AGENT_KEYS, AGENT_KEYS)
        x, y, heading_deg = _numbers(agent["spawn"], 3, f"agents[{i}].spawn", where, "[x, y, heading_deg]")
        spawns.append([x, y, math.radians(heading_deg)])
        goals.append(_numbers(agent["goal"], 2, f"agents[{i}].goal", where, "[x, y] (m)"))

    random_spawn = data.get("random_spawn")
    if random_spawn is None:
        region = _default_region(room, config)
    else:
        _check_keys(random_spawn, "random_spawn", where, RANDOM_SPAWN_KEYS, RANDOM_SPAWN_KEYS)
        region = _numbers(random_spawn["region"], 4, "random_spawn.region", where, "[xmin, ymin, xmax, ymax] (m)")

    return Scenario(
        name=name,
        n_agents=n_agents,
        room=(room[0], room[1]),
        walls=_frozen(np.array(walls, dtype=np.float64).reshape(-1, 4)),
        spawns=_frozen(np.array(spawns, dtype=np.float64).reshape(-1, 3)),
        goals=_frozen(np.array(goals, dtype=np.float64).reshape(-1, 2)),
        random_region=_frozen(np.array(region, dtype=np.float64)),
        situation=situation,
    )


def _default_region(room: list[float] | tuple[float, float], config: SimConfig) -> list[float]:
    """The room inset by the agent's circumradius."""
    inset = config.agent.circumradius
    hx, hy = room[0] / 2.0, room[1] / 2.0
    return [-hx + inset, -hy + inset, hx - inset, hy - inset]


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _check_arrays(s: Scenario, where: str) -> None:
    """Types and shapes of a `Scenario` built in code rather than parsed."""
    if not isinstance(s.n_agents, int) or isinstance(s.n_agents, bool) or s.n_agents < 1:
        raise ScenarioError(f"{where}: n_agents={s.n_agents!r} is not allowed: must be an integer >= 1")
    room = tuple(s.room) if isinstance(s.room, (tuple, list)) else s.room
    if not (isinstance(room, tuple) and len(room) == 2 and all(_is_number(v) and v > 0 for v in room)):
        raise ScenarioError(f"{where}: room={s.room!r} is not allowed: must be (width, height) > 0")
    shapes = {"walls": (None, 4), "spawns": (s.n_agents, 3), "goals": (s.n_agents, 2), "random_region": (4,)}
    for key, shape in shapes.items():
        value = getattr(s, key)
        ok = (
            isinstance(value, np.ndarray)
            and value.ndim == len(shape)
            and all(want is None or have == want for have, want in zip(value.shape, shape, strict=True))
            and np.issubdtype(value.dtype, np.floating)
            and bool(np.all(np.isfinite(value)))
        )
        if not ok:
            got = f"array of shape {value.shape} and dtype {value.dtype}" if isinstance(value, np.ndarray) else value
            want = "[" + ", ".join("W" if d is None else str(d) for d in shape) + "]"
            raise ScenarioError(f"{where}: {key}={got!r} is not allowed: must be a finite float array of shape {want}")


# --- validation: geometry ----------------------------------------------------------------


def _validate(s: Scenario, config: SimConfig, where: str) -> None:
    hx, hy = s.room[0] / 2.0, s.room[1] / 2.0
    half_extents = config.agent.half_extents
    goal_radius = config.goal_radius
    circumradius = config.agent.circumradius

    def in_room(x: float, y: float, margin: float = 0.0) -> bool:
        return abs(x) <= hx - margin + _EPS and abs(y) <= hy - margin + _EPS

    def fmt(values: np.ndarray) -> list[float]:
        return [round(float(v), 6) for v in values]

    for i, wall in enumerate(s.walls):
        if not (in_room(wall[0], wall[1]) and in_room(wall[2], wall[3])):
            raise ScenarioError(
                f"{where}: walls[{i}]={fmt(wall)} has an endpoint outside the room; endpoints must "
                f"lie in [{-hx}, {hx}] x [{-hy}, {hy}]"
            )
        if np.hypot(wall[2] - wall[0], wall[3] - wall[1]) <= _EPS:
            raise ScenarioError(f"{where}: walls[{i}]={fmt(wall)} has zero length; its endpoints must differ")

    all_walls = s.all_walls
    spawn_deg = [[*fmt(sp[:2]), round(math.degrees(sp[2]), 4)] for sp in s.spawns]

    centres, headings = s.spawns[:, :2], s.spawns[:, 2]
    for i, (x, y) in enumerate(centres):
        if not in_room(x, y):
            raise ScenarioError(
                f"{where}: agents[{i}].spawn={spawn_deg[i]} is outside the room; the agent's "
                f"centre must lie in [{-hx}, {hx}] x [{-hy}, {hy}]"
            )
    hits = boxes_overlap_segments(centres, headings, half_extents, all_walls)  # [N, 4 + W]
    for i in range(s.n_agents):
        if hits[i].any():
            k = int(np.argmax(hits[i]))
            raise ScenarioError(
                f"{where}: agents[{i}].spawn={spawn_deg[i]} (x, y, heading deg): the agent box "
                f"({2 * half_extents[1]} m wide x {2 * half_extents[0]} m deep) overlaps {_describe_wall(k)} "
                f"{fmt(all_walls[k])}; spawn boxes must be clear of every wall"
            )
    pairs = boxes_overlap_boxes(centres, headings, half_extents)
    if pairs.any():
        i, j = (int(v) for v in np.argwhere(pairs)[0])
        raise ScenarioError(
            f"{where}: agents[{i}].spawn={spawn_deg[i]} and agents[{j}].spawn={spawn_deg[j]}: the "
            "agent boxes overlap each other; spawn boxes must not overlap"
        )

    dist = point_segment_distance(s.goals, all_walls)  # [N, 4 + W]
    for i, (gx, gy) in enumerate(s.goals):
        goal = fmt(s.goals[i])
        if not in_room(gx, gy, goal_radius):
            raise ScenarioError(
                f"{where}: agents[{i}].goal={goal} is outside the room: the goal disc (radius "
                f"{goal_radius} m) must lie in [{-hx}, {hx}] x [{-hy}, {hy}]"
            )
        k = int(np.argmin(dist[i]))
        if dist[i, k] < goal_radius:
            raise ScenarioError(
                f"{where}: agents[{i}].goal={goal}: the goal disc (radius {goal_radius} m) "
                f"intersects {_describe_wall(k)} {fmt(all_walls[k])} (distance {dist[i, k]:.3f} m); "
                "goal discs must be clear of every wall"
            )
        # An agent must be able to stand on its goal at some heading: its centre must be at least the
        # box's circumradius from every wall. An agent whose spawn is its goal already passed the box
        # test at its spawn heading above.
        stands_on_goal = bool(np.allclose(s.spawns[i, :2], s.goals[i], atol=_EPS))
        if dist[i, k] < circumradius and not stands_on_goal:
            raise ScenarioError(
                f"{where}: agents[{i}].goal={goal} is {dist[i, k]:.3f} m from {_describe_wall(k)} "
                f"{fmt(all_walls[k])}; an agent box could not stand there: goals must be at least "
                f"the box's circumradius ({circumradius:.3f} m) from every wall"
            )

    xmin, ymin, xmax, ymax = (float(v) for v in s.random_region)
    region = fmt(s.random_region)
    if not (xmin < xmax and ymin < ymax):
        raise ScenarioError(
            f"{where}: random_spawn.region={region} is empty; it must be [xmin, ymin, xmax, ymax] "
            "with xmin < xmax and ymin < ymax"
        )
    if not (in_room(xmin, ymin) and in_room(xmax, ymax)):
        raise ScenarioError(
            f"{where}: random_spawn.region={region} is outside the room; it must lie in [{-hx}, {-hy}, {hx}, {hy}]"
        )


_OUTER_WALLS = ("the bottom room wall", "the right room wall", "the top room wall", "the left room wall")


def _describe_wall(k: int) -> str:
    """Name of row `k` of `Scenario.all_walls` (outer walls first, then interior `walls[i]`)."""
    return _OUTER_WALLS[k] if k < 4 else f"walls[{k - 4}]"
