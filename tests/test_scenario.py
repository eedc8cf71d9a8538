"""Scenario loading, validation, and the layout property of each packaged scenario (ENV_SPEC table).

Layout properties are measured by a shortest-path search on a raster of the free space (see
`free_space` and `route_length` below). Routes are forced by temporary *blocking rectangles*
defined here, never in the package: each rectangle is an axis-aligned cut across exactly one
route, so "block the corridor and the lower route" leaves only the upper route to measure.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from inducenav.sim.config import SimConfig
from inducenav.sim.geometry import box_axes, boxes_overlap_boxes, boxes_overlap_segments, point_segment_distance
from inducenav.sim.scenario import SCENARIO_DIR, Scenario, ScenarioError, available_scenarios, load_scenario
from tests.conftest import room

PACKAGED = ("s1", "s2_1", "s2_2", "s2_2_wide", "s3")
CONFIG = SimConfig.default()
HALF_EXTENTS = CONFIG.agent.half_extents  # (half depth 0.325, half width 0.425)

# --- shortest paths on a raster of the free space ---------------------------------------------

RES = 0.1  # m per cell
#: Disc approximation of the agent box: half its width. A box can only pass a gap of at least its
#: width when moving forwards; `HALF_DEPTH` is the most permissive disc (a box sliding sideways).
CLEARANCE = CONFIG.agent.width / 2.0
HALF_DEPTH = CONFIG.agent.depth / 2.0
#: An 8-connected grid path is longer than the straight line it follows by at most
#: cos(22.5 deg) + (sqrt(2) - 1) sin(22.5 deg) = 1.0824 (lines at 22.5 deg to the grid).
GRID_STRETCH = math.cos(math.pi / 8) + (math.sqrt(2.0) - 1.0) * math.sin(math.pi / 8)
_STEPS = [(di, dj, RES * math.hypot(di, dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0)]


def free_space(scenario, clearance=CLEARANCE, obstacles=(), blocks=()):
    """Boolean raster `[nx, ny]` of cell centres where a disc of radius `clearance` fits.

    `obstacles`: agent poses `(x, y, heading)` whose boxes are inflated by `clearance`;
    `blocks`: axis-aligned rectangles `(xmin, ymin, xmax, ymax)` marked blocked as they are.
    """
    hx, hy = scenario.room[0] / 2.0, scenario.room[1] / 2.0
    xs = np.arange(-hx + RES / 2, hx, RES)
    ys = np.arange(-hy + RES / 2, hy, RES)
    grid_x, grid_y = np.meshgrid(xs, ys, indexing="ij")
    points = np.stack([grid_x, grid_y], axis=-1)
    free = point_segment_distance(points, scenario.all_walls).min(axis=-1) >= clearance
    for x, y, heading in obstacles:
        forward, left = box_axes(np.asarray(heading, dtype=float))
        rel = points - np.array([x, y])
        out_f = np.maximum(np.abs(rel @ forward) - HALF_EXTENTS[0], 0.0)
        out_l = np.maximum(np.abs(rel @ left) - HALF_EXTENTS[1], 0.0)
        free &= np.hypot(out_f, out_l) >= clearance
    for xmin, ymin, xmax, ymax in blocks:
        free &= ~((grid_x >= xmin) & (grid_x <= xmax) & (grid_y >= ymin) & (grid_y <= ymax))
    return free, xs, ys


def route_length(scenario, start, goal, clearance=CLEARANCE, obstacles=(), blocks=()):
    """Shortest 8-connected path length (m) from `start` to `goal` in the free space; inf if none.

    A vectorised wavefront (Bellman-Ford relaxation over the whole grid until nothing changes).
    """
    free, xs, ys = free_space(scenario, clearance, obstacles, blocks)

    def cell(p):
        ij = (int(np.argmin(np.abs(xs - p[0]))), int(np.argmin(np.abs(ys - p[1]))))
        assert free[ij], f"{p} is not in the free space (clearance {clearance}): the test setup is wrong"
        return ij

    (si, sj), (gi, gj) = cell(start), cell(goal)
    nx, ny = free.shape
    dist = np.full((nx + 2, ny + 2), np.inf)  # padded by one blocked cell on every side
    dist[si + 1, sj + 1] = 0.0
    blocked = np.pad(~free, 1, constant_values=True)
    for _ in range(nx * ny):
        new = dist.copy()
        inner = new[1:-1, 1:-1]
        for di, dj, cost in _STEPS:
            np.minimum(inner, dist[1 + di : nx + 1 + di, 1 + dj : ny + 1 + dj] + cost, out=inner)
        new[blocked] = np.inf
        if np.array_equal(new, dist):
            break
        dist = new
    return float(dist[gi + 1, gj + 1])


def target_route(scenario, **kwargs):
    """Route length of agent 0 (the target) from its spawn to its goal."""
    return route_length(scenario, scenario.spawns[0, :2], scenario.goals[0], **kwargs)


def agent_poses(scenario, *agents):
    """Spawn poses of the given agents, as obstacles for `route_length`."""
    return [tuple(scenario.spawns[k]) for k in agents]


def segments_cross(a, b) -> bool:
    """Whether segments a = [x1, y1, x2, y2] and b properly cross."""

    def orient(p, q, r):
        return np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    p1, p2, q1, q2 = a[:2], a[2:], b[:2], b[2:]
    return orient(p1, p2, q1) * orient(p1, p2, q2) < 0 and orient(q1, q2, p1) * orient(q1, q2, p2) < 0


def test_route_length_helper_is_exact_on_an_axis_line_and_blocks_thin_walls():
    open_room = load_scenario(_data(agents=[([-5.0, 0.0, 0.0], [5.0, 0.0])]))
    assert target_route(open_room) == pytest.approx(10.0, abs=1e-9)
    diag = route_length(open_room, (-3.0, -3.0), (3.0, 3.0))
    assert diag == pytest.approx(6.0 * math.sqrt(2.0), abs=0.2)
    # A wall across the room with no gap cuts it in two, even though walls are thinner than a cell.
    wall = load_scenario(_data(agents=[([-5.0, 0.0, 0.0], [5.0, 0.0])], walls=[[0.0, -7.5, 0.0, 7.5]]))
    assert target_route(wall) == math.inf
    # An inflated box obstacle is avoided: a box in the way costs a detour, not a block.
    blocked = target_route(open_room, obstacles=[(0.0, 0.0, 0.0)])
    assert 10.0 < blocked < 11.0


# --- loading ------------------------------------------------------------------------------------


def _data(agents=None, walls=(), region=None, **extra):
    """A scenario mapping for a 15 x 15 m room; `agents` is a list of (spawn, goal)."""
    agents = agents if agents is not None else [([-5.0, 0.0, 0.0], [5.0, 0.0]), ([-5.0, 3.0, 90.0], [5.0, 3.0])]
    data = room(agents, walls, name="custom", region=region)
    data.update(extra)
    return data


def _raises(source, *fragments, config=None):
    with pytest.raises(ScenarioError) as info:
        load_scenario(source, config)
    message = str(info.value)
    for fragment in fragments:
        assert fragment in message, f"{fragment!r} not in {message!r}"
    return message


def test_packaged_scenarios_are_listed():
    assert set(PACKAGED) <= set(available_scenarios())


@pytest.mark.parametrize("name", PACKAGED)
def test_name_path_and_dict_sources_agree(name):
    by_name = load_scenario(name)
    path = SCENARIO_DIR / f"{name}.yaml"
    by_path = load_scenario(path)
    by_str_path = load_scenario(str(path))
    with open(path) as f:
        by_dict = load_scenario(yaml.safe_load(f))
    assert by_name.name == name
    for other in (by_path, by_str_path, by_dict):
        assert other == by_name
        for key in ("walls", "spawns", "goals", "random_region"):
            np.testing.assert_array_equal(getattr(other, key), getattr(by_name, key))
    assert by_name.walls.dtype == np.float64 and by_name.walls.shape[1] == 4
    assert by_name.spawns.shape == (by_name.n_agents, 3) and by_name.goals.shape == (by_name.n_agents, 2)
    assert by_name.all_walls.shape == (4 + len(by_name.walls), 4)
    assert len(by_name.walls) <= 10
    assert load_scenario(by_name) is by_name


def test_headings_are_converted_to_radians_and_arrays_are_read_only():
    s = load_scenario(_data(agents=[([-5.0, 0.0, 90.0], [5.0, 0.0]), ([-5.0, 3.0, -45.0], [5.0, 3.0])]))
    np.testing.assert_allclose(s.spawns[:, 2], [math.pi / 2, -math.pi / 4])
    with pytest.raises(ValueError):
        s.spawns[0, 0] = 1.0


def test_walls_and_random_spawn_default():
    s = load_scenario(_data())
    assert s.walls.shape == (0, 4)
    r = CONFIG.agent.circumradius
    np.testing.assert_allclose(s.random_region, [-7.5 + r, -7.5 + r, 7.5 - r, 7.5 - r])
    np.testing.assert_allclose(s.all_walls[:, [0, 2]].min(), -7.5)


def test_config_is_used_for_the_checks():
    s3 = load_scenario("s3")
    # Blue's goal is 1.005 m from the door jamb: fine for the default 0.5 m goal disc, not for 1.1 m.
    _raises("s3", "agents[1].goal", "goal disc (radius 1.1 m)", config=SimConfig.default(goal_radius=1.1))
    assert load_scenario(s3, SimConfig.default()) is s3


# --- validation errors --------------------------------------------------------------------------


def test_unknown_name_lists_the_available_ones():
    _raises("s9", "'s9'", "available", "s1", "s2_1", "s3")


def test_missing_file(tmp_path):
    _raises(tmp_path / "nope.yaml", "nope.yaml", "does not exist")
    _raises(str(tmp_path / "nope.yaml"), "nope.yaml", "does not exist")


def test_file_errors_name_the_file(tmp_path):
    path = tmp_path / "room.yaml"
    data = _data()
    data["agents"][1]["spawn"] = [-5.0, 0.2, 0.0]  # overlaps agent 0
    path.write_text(yaml.safe_dump(data))
    _raises(path, str(path), "agents[0].spawn", "agents[1].spawn", "overlap")
    path.write_text("name: [unclosed\n")
    _raises(path, str(path), "not valid YAML")
    path.write_text("- just\n- a list\n")
    _raises(path, str(path), "must be a mapping")


def test_unknown_keys():
    _raises(_data(colour="red"), "unknown key scenario.colour", "'red'", "allowed keys", "'walls'")
    data = _data()
    data["agents"][1]["speed"] = 2.0
    _raises(data, "unknown key agents[1].speed", "allowed keys", "'spawn'", "'goal'")
    data = _data(region=[-7, -7, 7, 7])
    data["random_spawn"]["regoin"] = [0, 0, 1, 1]
    _raises(data, "unknown key random_spawn.regoin", "allowed keys", "'region'")


def test_missing_keys():
    data = _data()
    del data["room"]
    _raises(data, "missing key scenario.room")
    data = _data()
    del data["agents"][0]["goal"]
    _raises(data, "missing key agents[0].goal")
    data = _data()
    data["random_spawn"] = {}
    _raises(data, "missing key random_spawn.region")


@pytest.mark.parametrize(
    ("edit", "fragments"),
    [
        (lambda d: d.update(name=3), ("name=3", "non-empty string")),
        (lambda d: d.update(n_agents="2"), ("n_agents='2'", "integer")),
        (lambda d: d.update(n_agents=True), ("n_agents=True", "integer")),
        (lambda d: d.update(room=[15.0]), ("room=[15.0]", "list of 2 finite numbers")),
        (lambda d: d.update(room=[15.0, -1.0]), ("room=[15.0, -1.0]", "> 0")),
        (lambda d: d.update(walls={"a": 1}), ("walls={'a': 1}", "list")),
        (lambda d: d.update(walls=[[0.0, 1.0, 2.0]]), ("walls[0]=[0.0, 1.0, 2.0]", "list of 4 finite numbers")),
        (lambda d: d.update(agents={"spawn": 1}), ("agents={'spawn': 1}", "list")),
        (lambda d: d["agents"][0].update(spawn=[1.0, 2.0]), ("agents[0].spawn=[1.0, 2.0]", "list of 3")),
        (lambda d: d["agents"][1].update(goal="here"), ("agents[1].goal='here'", "list of 2")),
        (lambda d: d["agents"][1].update(goal=[1.0, float("nan")]), ("agents[1].goal=[1.0, nan]", "finite")),
        (lambda d: d["agents"][0].update(spawn=[0.0, 0.0, True]), ("agents[0].spawn", "True", "list of 3")),
        (lambda d: d["agents"].__setitem__(0, [1, 2]), ("agents[0] must be a mapping", "[1, 2]")),
        (lambda d: d.update(random_spawn={"region": [0, 0, 1]}), ("random_spawn.region=[0, 0, 1]", "list of 4")),
    ],
)
def test_wrong_types_and_shapes(edit, fragments):
    data = _data()
    edit(data)
    where = ("'custom'",) if data["name"] == "custom" else ("scenario 3",)
    _raises(data, *where, *fragments)


def test_n_agents_must_match_the_agents():
    _raises(_data(n_agents=3), "n_agents=3", "2 entries under agents")


def test_wall_endpoint_outside_the_room():
    _raises(_data(walls=[[0.0, 0.0, 0.0, 7.6]]), "walls[0]=[0.0, 0.0, 0.0, 7.6]", "outside the room", "7.5")
    load_scenario(_data(walls=[[0.0, 0.0, 0.0, 7.5]]))  # ending on the outer wall is fine


def test_zero_length_wall():
    _raises(_data(walls=[[1.0, 1.0, 1.0, 1.0]]), "walls[0]=[1.0, 1.0, 1.0, 1.0]", "zero length")


def test_spawn_box_overlapping_an_interior_wall():
    # Heading 0: the box's front face is at x + 0.325 and crosses the wall at x = 0.
    agents = [([-0.3, 0.0, 0.0], [5.0, 0.0])]
    _raises(
        _data(agents=agents, walls=[[0.0, -2.0, 0.0, 2.0]]),
        "agents[0].spawn=[-0.3, 0.0, 0.0]",
        "overlaps walls[0] [0.0, -2.0, 0.0, 2.0]",
    )
    # Turned 90 deg the same centre is clear (depth now along y, half width 0.425 along x is not).
    load_scenario(_data(agents=[([-0.5, 0.0, 90.0], [5.0, 0.0])], walls=[[0.0, -2.0, 0.0, 2.0]]))


def test_spawn_box_overlapping_the_room_boundary():
    _raises(_data(agents=[([7.2, 0.0, 0.0], [0.0, 0.0])]), "agents[0].spawn=[7.2, 0.0, 0.0]", "right room wall")
    _raises(_data(agents=[([0.0, -7.2, 0.0], [0.0, 0.0])]), "agents[0].spawn=[0.0, -7.2, 0.0]", "bottom room wall")
    _raises(_data(agents=[([9.0, 0.0, 0.0], [0.0, 0.0])]), "agents[0].spawn=[9.0, 0.0, 0.0]", "outside the room")
    load_scenario(_data(agents=[([7.1, 0.0, 0.0], [0.0, 0.0])]))  # front face at 7.425 < 7.5


def test_spawn_boxes_overlapping_each_other():
    agents = [([0.0, 0.0, 0.0], [5.0, 0.0]), ([0.6, 0.0, 0.0], [-5.0, 0.0])]  # 0.6 < 0.65 depth apart
    _raises(_data(agents=agents), "agents[0].spawn=[0.0, 0.0, 0.0]", "agents[1].spawn=[0.6, 0.0, 0.0]", "overlap")
    agents[1] = ([0.7, 0.0, 0.0], [-5.0, 0.0])
    load_scenario(_data(agents=agents))


def test_goal_disc_intersecting_a_wall():
    agents = [([-5.0, 0.0, 0.0], [0.4, 1.0])]
    _raises(
        _data(agents=agents, walls=[[0.0, -2.0, 0.0, 2.0]]),
        "agents[0].goal=[0.4, 1.0]",
        "goal disc",
        "walls[0]",
        "distance 0.400",
    )
    _raises(_data(agents=[([-5.0, 0.0, 0.0], [7.2, 0.0])]), "agents[0].goal=[7.2, 0.0]", "outside the room")
    _raises(_data(agents=[([-5.0, 0.0, 0.0], [0.0, 8.0])]), "agents[0].goal=[0.0, 8.0]", "outside the room")


def test_goal_where_no_box_can_stand():
    # 0.52 m from the wall: the goal disc (0.5 m) is clear, but the box's circumradius is 0.535 m.
    walls = [[0.0, -2.0, 0.0, 2.0]]
    _raises(
        _data(agents=[([-5.0, 0.0, 0.0], [0.52, 0.0])], walls=walls),
        "agents[0].goal=[0.52, 0.0]",
        "circumradius (0.535 m)",
        "walls[0]",
    )
    # An agent that already stands on that goal (its spawn box passed) is accepted.
    s = load_scenario(_data(agents=[([0.52, 0.0, 0.0], [0.52, 0.0])], walls=walls))
    assert s.goals[0, 0] == 0.52


def test_random_region_outside_the_room_or_empty():
    _raises(_data(region=[-8.0, -7.0, 7.0, 7.0]), "random_spawn.region=[-8.0, -7.0, 7.0, 7.0]", "outside the room")
    _raises(_data(region=[2.0, -7.0, 1.0, 7.0]), "random_spawn.region=[2.0, -7.0, 1.0, 7.0]", "empty")
    _raises(_data(region=[-7.0, 3.0, 7.0, 3.0]), "random_spawn.region=[-7.0, 3.0, 7.0, 3.0]", "empty")
    load_scenario(_data(region=[-7.5, -7.5, 7.5, 7.5]))


def test_scenario_source_is_validated():
    good = load_scenario(_data())
    bad_shape = Scenario(
        good.name, good.n_agents, good.room, good.walls, good.spawns[:1], good.goals, good.random_region
    )
    _raises(bad_shape, "'custom'", "spawns", "shape [2, 3]")
    bad_goal = Scenario(
        good.name,
        good.n_agents,
        good.room,
        good.walls,
        good.spawns,
        np.array([[5.0, 0.0], [9.0, 0.0]]),
        good.random_region,
    )
    _raises(bad_goal, "agents[1].goal=[9.0, 0.0]", "outside the room")
    _raises(12, "type int", "packaged name")


# --- every packaged layout ----------------------------------------------------------------------


@pytest.mark.parametrize("name", PACKAGED)
def test_all_agents_can_stand_on_their_goals_together(name):
    s = load_scenario(name)
    headings = s.spawns[:, 2]
    assert not boxes_overlap_segments(s.goals, headings, HALF_EXTENTS, s.all_walls).any()
    assert not boxes_overlap_boxes(s.goals, headings, HALF_EXTENTS).any()


@pytest.mark.parametrize("name", PACKAGED)
def test_every_goal_is_reachable_from_its_spawn(name):
    s = load_scenario(name)
    for k in range(s.n_agents):
        length = route_length(s, s.spawns[k, :2], s.goals[k])
        assert length < math.inf, f"{name}: agent {k} cannot reach its goal"
        assert length >= np.linalg.norm(s.goals[k] - s.spawns[k, :2]) - RES


@pytest.mark.parametrize("name", PACKAGED)
def test_random_region_inside_the_room(name):
    s = load_scenario(name)
    hx, hy = s.room[0] / 2, s.room[1] / 2
    xmin, ymin, xmax, ymax = s.random_region
    assert -hx <= xmin < xmax <= hx and -hy <= ymin < ymax <= hy
    assert s.room == (15.0, 15.0)


# --- s1: open room, all straight paths cross near the centre -------------------------------------


def test_s1_agents_on_a_circle_heading_through_the_centre():
    s = load_scenario("s1")
    assert s.n_agents == 5 and s.walls.shape == (0, 4)
    np.testing.assert_allclose(np.linalg.norm(s.spawns[:, :2], axis=1), 4.0, atol=1e-3)
    np.testing.assert_allclose(s.goals, -s.spawns[:, :2], atol=1e-3)  # antipodal goals
    to_goal = s.goals - s.spawns[:, :2]
    np.testing.assert_allclose(np.cos(s.spawns[:, 2] - np.arctan2(to_goal[:, 1], to_goal[:, 0])), 1.0, atol=1e-6)
    paths = np.concatenate([s.spawns[:, :2], s.goals], axis=1)
    assert (point_segment_distance(np.zeros(2), paths) < 0.5).all()
    assert all(segments_cross(paths[i], paths[j]) for i in range(5) for j in range(i + 1, 5))


# --- s2_1 / s2_2: three routes (central corridor blocked by blue, upper, lower) -------------------

#: Cuts across the three routes, all at x in [-0.5, 0.5] (the room's middle), one per route.
CORRIDOR = (-0.5, -1.0, 0.5, 1.0)  # across the 2 m corridor (y in [-1, 1])
UPPER = (-0.5, 1.0, 0.5, 7.5)  # from the corridor's upper wall to the top wall
LOWER = (-0.5, -7.5, 0.5, -1.0)  # from the bottom wall to the corridor's lower wall


@pytest.fixture(scope="module")
def s2_routes():
    """Route lengths of the target in s2_1, each route forced by cutting the other two."""
    s = load_scenario("s2_1")
    blue = agent_poses(s, 1)
    return {
        "central": target_route(s, blocks=[UPPER, LOWER]),
        "upper": target_route(s, obstacles=blue, blocks=[CORRIDOR, LOWER]),
        "lower": target_route(s, obstacles=blue, blocks=[CORRIDOR, UPPER]),
        "best_with_blue": target_route(s, obstacles=blue),
    }


def test_s2_1_layout():
    s = load_scenario("s2_1")
    assert s.n_agents == 5
    assert s.spawns[0, 0] < -5.0 and s.goals[0, 0] > 5.0  # target: left to right
    blue = s.spawns[1]
    np.testing.assert_allclose(blue[:2], s.goals[1])  # blue stands on its own goal ...
    assert abs(blue[0]) < 2.5 and abs(blue[1]) < 1.0  # ... inside the corridor
    # The corridor is about 2 m wide: walls at y = +-1 over its length.
    ys = sorted(w[1] for w in s.walls if w[1] == w[3] and w[0] < blue[0] < w[2])
    assert ys == [-1.0, 1.0]
    # Agents 2-4 spawn and have their goals above the corridor, and their straight paths cross.
    assert (s.spawns[2:, 1] > 1.5).all() and (s.goals[2:, 1] > 1.5).all()
    paths = np.concatenate([s.spawns[2:, :2], s.goals[2:]], axis=1)
    assert segments_cross(paths[0], paths[1]) and segments_cross(paths[0], paths[2])
    assert segments_cross(paths[1], paths[2])


def test_s2_1_route_lengths(s2_routes):
    central, upper, lower = s2_routes["central"], s2_routes["upper"], s2_routes["lower"]
    assert central == pytest.approx(12.0, abs=0.2)  # straight along y = 0, exact on the grid
    assert central < upper <= 1.15 * central  # the grid only overestimates the upper route's length
    # The grid may stretch the lower route by up to GRID_STRETCH; divide it out to be sure.
    assert lower / GRID_STRETCH >= 1.4 * central
    # With blue in the corridor the best route is the upper one.
    assert s2_routes["best_with_blue"] == pytest.approx(upper, abs=1e-9)


def test_s2_1_corridor_impassable_while_blue_stands_there():
    s = load_scenario("s2_1")
    for clearance in (CLEARANCE, HALF_DEPTH):  # not even sideways (0.65 m deep box)
        assert target_route(s, clearance=clearance, obstacles=agent_poses(s, 1), blocks=[UPPER, LOWER]) == math.inf
    # Without blue the corridor is open (see s2_routes["central"]); blue alone makes the difference.
    assert target_route(s, clearance=HALF_DEPTH, blocks=[UPPER, LOWER]) < math.inf


def test_s2_1_upper_route_open_with_agents_2_to_4_at_their_spawns():
    s = load_scenario("s2_1")
    assert target_route(s, obstacles=agent_poses(s, 1, 2, 3, 4), blocks=[CORRIDOR, LOWER]) < math.inf


def test_s2_2_is_s2_1_with_the_upper_route_closed(s2_routes):
    s21, s22 = load_scenario("s2_1"), load_scenario("s2_2")
    np.testing.assert_array_equal(s22.walls[: len(s21.walls)], s21.walls)
    assert len(s22.walls) == len(s21.walls) + 1
    np.testing.assert_array_equal(s22.spawns, s21.spawns)
    np.testing.assert_array_equal(s22.goals, s21.goals)
    blue = agent_poses(s22, 1)
    # Upper route closed: cutting the lower route with blue in the corridor leaves no way ...
    assert target_route(s22, obstacles=blue, blocks=[LOWER]) == math.inf
    assert target_route(s22, blocks=[CORRIDOR, LOWER]) == math.inf
    # ... while in s2_1 the same cuts leave the upper route.
    assert target_route(s21, obstacles=blue, blocks=[LOWER]) < math.inf
    # The two remaining routes: the central one (open without blue) and the long lower one.
    assert target_route(s22, blocks=[LOWER]) == pytest.approx(s2_routes["central"], abs=1e-9)
    lower = target_route(s22, obstacles=blue)
    assert lower == pytest.approx(s2_routes["lower"], abs=1e-9)
    assert lower / GRID_STRETCH >= 1.4 * s2_routes["central"]


def test_s2_2_wide_is_s2_2_with_a_wider_corridor_that_blue_on_its_goal_still_closes():
    s22, wide = load_scenario("s2_2"), load_scenario("s2_2_wide")
    np.testing.assert_array_equal(wide.spawns, s22.spawns)
    np.testing.assert_array_equal(wide.goals, s22.goals)
    # every wall end at y = +-1 (the corridor's sides) moves out to +-1.07; nothing else changes
    np.testing.assert_allclose(wide.walls, np.where(np.abs(s22.walls) == 1.0, 1.07 * s22.walls, s22.walls))
    assert wide.walls[0, 1] - wide.walls[1, 1] == pytest.approx(2.14)
    # Beside blue on its goal each side leaves (2.14 - 0.85) / 2 = 0.645 m, less than a box's 0.65 m
    # depth: a box there overlaps blue or a wall at every height, facing along the corridor or across it.
    blue_pose, blue_heading = wide.goals[1], wide.spawns[1, 2]
    for heading in (0.0, math.pi / 2):
        for y in np.arange(-1.07, 1.07 + 1e-9, 0.005):
            pos = np.array([[0.0, y], blue_pose])
            headings = np.array([heading, blue_heading])
            on_wall = boxes_overlap_segments(pos[:1], headings[:1], HALF_EXTENTS, wide.all_walls).any()
            assert on_wall or boxes_overlap_boxes(pos, headings, HALF_EXTENTS).any(), (heading, y)
    # 1 cm more either side (2.16 m) and a box sliding sideways would fit: 2.14 m is about the widest
    roomier = load_scenario(
        {
            **yaml.safe_load((SCENARIO_DIR / "s2_2_wide.yaml").read_text()),
            "walls": np.where(np.abs(wide.walls) == 1.07, 1.08 * np.sign(wide.walls), wide.walls).tolist(),
        }
    )
    pos = np.array([[0.0, -0.7525], blue_pose])  # the lower gap's middle: 2.5 mm to spare either side
    headings = np.array([math.pi / 2, blue_heading])
    assert not boxes_overlap_segments(pos[:1], headings[:1], HALF_EXTENTS, roomier.all_walls).any()
    assert not boxes_overlap_boxes(pos, headings, HALF_EXTENTS).any()


def test_a_layout_stands_for_its_own_situation_unless_its_file_names_one():
    assert load_scenario(_data()).situation == "custom"
    assert {name: load_scenario(name).situation for name in PACKAGED} == {
        "s1": "s1", "s2_1": "s2_1", "s2_2": "s2_2", "s2_2_wide": "s2_2", "s3": "s3"
    }  # fmt: skip
    variant = load_scenario(_data(situation="s3"))
    assert variant.name == "custom" and variant.situation == "s3"
    assert variant != load_scenario(_data())  # same layout, another situation: not the same scenario
    for bad in ("", 3, ["s3"]):
        _raises(_data(situation=bad), f"situation={bad!r}", "non-empty string")


# --- s3: one door, blocked by blue and purple ----------------------------------------------------

DOOR = (-0.2, -0.6, 0.2, 0.6)  # the door opening, x = 0, y in [-0.6, 0.6]


def test_s3_layout():
    s = load_scenario("s3")
    assert s.n_agents == 3
    # The wall across the room (x = 0) with one gap of about 1.2 m.
    assert (s.walls[:, 0] == 0.0).all() and (s.walls[:, 2] == 0.0).all()
    spans = sorted((min(w[1], w[3]), max(w[1], w[3])) for w in s.walls)
    assert spans[0][0] == -7.5 and spans[-1][1] == 7.5 and len(spans) == 2
    assert spans[1][0] - spans[0][1] == pytest.approx(1.2, abs=0.2)
    # The target starts and ends on opposite sides.
    assert s.spawns[0, 0] < 0.0 < s.goals[0, 0]
    # Blue and purple stand on their goals just in front of the door, facing each other.
    np.testing.assert_allclose(s.spawns[1:, :2], s.goals[1:])
    assert (np.linalg.norm(s.goals[1:], axis=1) < 1.5).all()
    forward, _ = box_axes(s.spawns[1:, 2])
    between = s.spawns[2, :2] - s.spawns[1, :2]
    between /= np.linalg.norm(between)
    np.testing.assert_allclose([forward[0] @ between, forward[1] @ -between], 1.0, atol=1e-9)


def test_s3_door_is_the_only_path():
    s = load_scenario("s3")
    free_length = target_route(s)
    assert free_length < math.inf
    assert target_route(s, blocks=[DOOR]) == math.inf


def test_s3_door_blocked_only_by_both_agents():
    s = load_scenario("s3")
    for clearance in (CLEARANCE, HALF_DEPTH):  # not even sideways (0.65 m deep box)
        assert target_route(s, clearance=clearance, obstacles=agent_poses(s, 1, 2)) == math.inf
    assert target_route(s, obstacles=agent_poses(s, 1)) < math.inf
    assert target_route(s, obstacles=agent_poses(s, 2)) < math.inf


def test_packaged_files_round_trip_through_a_copy(tmp_path):
    """A copied packaged file loads from anywhere and equals the packaged scenario."""
    for name in PACKAGED:
        with open(SCENARIO_DIR / f"{name}.yaml") as f:
            data = yaml.safe_load(f)
        path = tmp_path / f"copy_{name}.yaml"
        path.write_text(yaml.safe_dump(copy.deepcopy(data)))
        assert load_scenario(path) == load_scenario(name)


def test_s3_set_spawn_is_solved_by_the_papers_inducing_policy():
    """A scripted version of what the paper's S3 agents learn: the target walks to the door
    (x = -1.3, within 2.5 m of both blockers), calls, waits 0.5 s and walks on; the blockers back
    away from each other for the event's 2 s (0.7 m/s), then walk back once the target is past.
    The group converges in 7.3 s with nobody crashing, and the target's event succeeds; the
    blockers' do not (the target walks towards them during the event, so their distance to it
    does not grow by 0.5 m)."""
    from inducenav.sim import World

    world = World("s3", SimConfig.default(), num_envs=1)
    called_at = None
    for step in range(world.max_steps):
        action = np.zeros((1, 3, 3), dtype=np.int64)
        target_x = world.pos[0, 0, 0]
        if called_at is None:
            action[0, 0, 0] = 1  # forward
            if target_x >= -1.3:
                action[0, 0] = (0, 0, 1)  # stop and call
                called_at = step
        else:
            since = step - called_at
            target_home = np.linalg.norm(world.goal[0, 0] - world.pos[0, 0]) <= 0.1
            action[0, 0, 0] = 0 if since < 5 or target_home else 1
            for k in (1, 2):
                if since < 20:
                    action[0, k, 0] = 2  # backward: blue to +y, purple to -y
                elif target_x > 2.0 and np.linalg.norm(world.goal[0, k] - world.pos[0, k]) > 0.1:
                    action[0, k, 0] = 1  # forward, back to the goal
        result = world.step(action)
        if result.episodes is not None:
            break
    episodes = result.episodes
    assert episodes["success"][0]
    assert episodes["convergence_time"][0] == pytest.approx(7.3)
    assert not world.crashed.any()
    assert world.inducer_successes[0].tolist() == [1, 0, 0]
    assert world.inducee_events[0].tolist() == [0, 1, 1] and world.inducee_successes[0].sum() == 0
