"""Geodesic (around the walls) goal distance for the progress reward, against hand-computed paths."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from inducenav.sim import SimConfig, World, geometry
from inducenav.sim.paths import GeodesicDistance
from inducenav.sim.scenario import load_scenario
from tests.conftest import act, make_world

CLEARANCE = 0.5
C = CLEARANCE / np.sqrt(2.0)  # waypoints sit diagonally off each wall end
ROOM = (15.0, 15.0)
LOWER_WALL = np.array([[0.0, -7.5, 0.0, -0.6]])  # S3's wall below the door, alone


def geodesic_to(walls, goal):
    paths = GeodesicDistance(walls, ROOM, CLEARANCE)
    goal = np.asarray(goal, dtype=np.float64)
    table = paths.goal_table(goal)
    return lambda p: float(paths.distance(np.asarray(p, dtype=np.float64), goal, table))


def test_waypoints_skip_ends_on_the_outer_walls():
    paths = GeodesicDistance(LOWER_WALL, ROOM, CLEARANCE)
    expected = [[-C, -0.6 - C], [-C, -0.6 + C], [C, -0.6 - C], [C, -0.6 + C]]
    np.testing.assert_allclose(sorted(paths.waypoints.tolist()), expected)


def test_a_goal_in_sight_or_no_walls_is_the_straight_line():
    d = geodesic_to(LOWER_WALL, (2.0, 3.0))
    assert d((-2.0, 3.0)) == 4.0  # over the wall's free end
    d = geodesic_to(np.zeros((0, 4)), (2.0, -3.0))
    assert d((-2.0, -3.0)) == 4.0


def test_around_a_wall_end_hand_computed():
    # (-2, -3) to (2, -3) with the wall x = 0 below y = -0.6 between: up to the waypoint left of
    # the end, across to the one right of it (the diagonal one would graze the end), down.
    d = geodesic_to(LOWER_WALL, (2.0, -3.0))
    expected = 2 * np.hypot(2.0 - C, 2.4 + C) + 2 * C
    assert d((-2.0, -3.0)) == pytest.approx(expected, abs=1e-12)
    true_geodesic = 2 * np.hypot(2.0, 2.4)  # taut around the end itself
    assert true_geodesic < expected < true_geodesic + 2 * CLEARANCE


def test_a_line_touching_a_wall_end_is_blocked_and_one_just_past_it_is_not():
    # (-1, -1.6) -> (1, 0.4) passes exactly through the wall's end (0, -0.6): touching blocks, so
    # the way goes round the waypoint up-left of the end; 1e-6 higher the line clears the end.
    d = geodesic_to(LOWER_WALL, (1.0, 0.4))
    up_left = np.array([-C, -0.6 + C])
    around = np.hypot(*(up_left - (-1.0, -1.6))) + np.hypot(*((1.0, 0.4) - up_left))
    assert d((-1.0, -1.6)) == pytest.approx(around, abs=1e-12)
    assert d((-1.0, -1.6 + 2e-6)) == pytest.approx(np.hypot(2.0, 2.0 - 2e-6), abs=1e-12)
    assert 2 * np.sqrt(2.0) < around < 2 * np.sqrt(2.0) + 0.2  # the jump where the line of sight opens


def test_a_line_through_the_joint_of_two_walls_is_blocked():
    # An L: S3's lower wall and a wall from its end to (3, -0.6). (-1, 0.4) -> (1, -1.6) passes
    # exactly through the joint (0, -0.6); were touching not blocking, it would slip through the
    # L into the pocket. The way round is over the L's free end (3, -0.6): its two right-hand
    # waypoints (the lines to the others cross a wall).
    walls = np.array([[0.0, -7.5, 0.0, -0.6], [0.0, -0.6, 3.0, -0.6]])
    d = geodesic_to(walls, (1.0, -1.6))
    w1, w2 = np.array([3.0 + C, -0.6 + C]), np.array([3.0 + C, -0.6 - C])
    expected = np.hypot(*(w1 - (-1.0, 0.4))) + 2 * C + np.hypot(*(w2 - (1.0, -1.6)))
    assert d((-1.0, 0.4)) == pytest.approx(expected, abs=1e-12)


def test_s2_1_the_way_round_the_lower_block_is_through_the_corridor():
    # (-4, -3) to (4, -3): the lower block's walls are in the way; over its top-left corner,
    # along the corridor, down past its top-right corner (shorter than around its bottom).
    sc = load_scenario("s2_1", SimConfig.default())
    d = geodesic_to(sc.walls, (4.0, -3.0))
    expected = 2 * np.hypot(1.5 - C, 2.0 + C) + 5.0 + 2 * C
    assert d((-4.0, -3.0)) == pytest.approx(expected, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(st.floats(-7.0, 7.0), st.floats(-7.0, 7.0)),
    st.tuples(st.floats(-7.0, 7.0), st.floats(-7.0, 7.0)),
)
@example(p=(-2.0, 0.0), g=(-1.866786130309445e-09, 1.0))  # touches the wall: see the test below
def test_geodesic_is_finite_never_shorter_than_straight_and_straight_when_in_sight(p, g):
    sc = load_scenario("s3", SimConfig.default())
    paths = GeodesicDistance(sc.walls, sc.room, CLEARANCE)
    p, g = np.array(p), np.array(g)
    d = paths.distance(p, g, paths.goal_table(g))
    straight = np.linalg.norm(g - p)
    assert np.isfinite(d) and d >= straight - 1e-9
    # same side of the wall and neither touching it (agents and goals never stand in a wall): in sight
    off_the_wall = min(abs(p[0]), abs(g[0])) > 1e-6
    if np.sign(p[0]) == np.sign(g[0]) and off_the_wall:
        assert d == pytest.approx(straight, rel=1e-12)


def test_a_goal_touching_the_wall_on_the_same_side_is_not_in_sight():
    # Hypothesis found it: from (-2, 0) the line to a goal 1.87e-9 m off S3's upper wall, on its
    # span, would reach the wall at 1 + 9.3e-10 of its length, inside TOUCH_TOLERANCE (1e-9) on
    # the hit fraction: it touches the wall, so the way goes round.
    sc = load_scenario("s3", SimConfig.default())
    paths = GeodesicDistance(sc.walls, sc.room, CLEARANCE)
    p, g = np.array([-2.0, 0.0]), np.array([-1.866786130309445e-09, 1.0])
    assert paths.distance(p, g, paths.goal_table(g)) > np.linalg.norm(g - p) + 0.01
    g_off = np.array([-1e-6, 1.0])  # a micrometre off: in sight, the straight line
    assert paths.distance(p, g_off, paths.goal_table(g_off)) == pytest.approx(np.linalg.norm(g_off - p), rel=1e-12)


GEODESIC = {"rewards": {"goal_progress_per_metre": 0.1, "progress_distance": "geodesic", "on_goal_per_second": 0.0}}


def test_walking_at_a_wall_pays_what_the_way_round_gains():
    # Facing the wall with the goal behind it: one forward step (0.14 m) gains only what it
    # shortens the way round the wall's end, not the straight-line 0.014.
    w = make_world([((-2.0, -3.0, 0.0), (2.0, -3.0))], walls=LOWER_WALL.tolist(), **GEODESIC)
    d = geodesic_to(LOWER_WALL, (2.0, -3.0))
    reward = w.step(act(w, linear=1)).reward[0, 0]
    assert reward == pytest.approx(0.1 * (d((-2.0, -3.0)) - d((-1.86, -3.0))), abs=1e-12)
    assert 0.0 < reward < 0.6 * 0.014


def test_without_interior_walls_geodesic_rewards_are_the_straight_line_ones_exactly():
    def rewards(distance: str) -> np.ndarray:
        shaping = {"goal_progress_per_metre": 0.1, "progress_distance": distance}
        config = SimConfig.default(spawn="random", rewards=shaping)
        world = World("s1", config, num_envs=8, seed=3)
        rng = np.random.default_rng(0)
        out = []
        for _ in range(40):
            actions = np.stack([rng.integers(0, k, (8, world.n_agents)) for k in (5, 3, 2)], axis=-1)
            result = world.step(actions)
            out.append(result.reward)
            ended = result.terminated | result.truncated
            if ended.any():
                world.reset(ended)
        return np.stack(out)

    np.testing.assert_array_equal(rewards("geodesic"), rewards("euclidean"))


def _blocked_with_tolerance(walls, start, end, eps):
    """`GeodesicDistance._blocked` with another touch tolerance."""
    return np.isfinite(geometry.ray_segment_fraction(start, end - start, walls, tolerance=eps)).any(0)


@pytest.mark.parametrize("name", ["s2_1", "s2_2", "s3"])
@pytest.mark.parametrize("grid", [None, 0.1])
def test_round_off_decides_no_line_of_sight_in_the_packaged_layouts(name, grid, monkeypatch):
    # Waypoints stand symmetrically round wall ends, and positions on a 0.1 m grid see some ends at
    # 45 degrees: such lines touch an end exactly, where a float test could go either way (without
    # TOUCH_TOLERANCE it did, in 4-9 of these distances per layout). The distances must not depend
    # on the tolerance over four orders of magnitude.
    config = SimConfig.default(
        spawn="random", rewards={"goal_progress_per_metre": 0.1, "progress_distance": "geodesic"}
    )
    world = World(name, config, num_envs=1024, seed=0)
    pos, goal = (world.pos, world.goal) if grid is None else (np.round(world.pos, 1), np.round(world.goal, 1))
    exact = world.geodesic
    expected = exact.distance(pos, goal, exact.goal_table(goal))
    for eps in (1e-11, 1e-7):
        monkeypatch.setattr(
            GeodesicDistance, "_blocked", lambda self, a, b, eps=eps: _blocked_with_tolerance(self.walls, a, b, eps)
        )
        other = GeodesicDistance(exact.walls, world.scenario.room, config.rewards.geodesic_clearance)
        np.testing.assert_array_equal(other.waypoint_distance, exact.waypoint_distance)
        np.testing.assert_array_equal(other.distance(pos, goal, other.goal_table(goal)), expected)
