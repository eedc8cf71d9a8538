"""Shortest-path (geodesic) distance to goals around a scenario's walls.

The progress reward measures how much closer an agent came to its goal. Measured in a straight
line, a goal behind a wall pays an agent for walking into the wall, the local optimum that kept
our agents from the doors and corridors of S2 and S3; measured along the shortest way around the
walls it has none. The way around is found on a visibility graph: a few waypoints placed
`clearance` metres out from every wall end, with all waypoint-to-waypoint distances solved once
per scenario (Floyd-Warshall over the few waypoints). The distance from `p` to goal `g` is the
straight line when nothing blocks it, else the shortest `p -> waypoint -> ... -> waypoint -> g`.
Waypoints stand off the wall ends, so the distance is a little longer than the true geodesic and
jumps slightly where a line of sight opens; the reward is a difference of potentials, so neither
can be farmed.
"""

from __future__ import annotations

import numpy as np

from inducenav.sim import geometry

# Near-touches within this fraction of a line's or a wall's length count as touches (so block): lines
# from round-numbered positions through a wall end at 45 degrees touch it exactly, and round-off
# alone would otherwise decide whether they see past it.
TOUCH_TOLERANCE = 1e-9


class GeodesicDistance:
    """Distances to goals around the interior `walls` `[W, 4]` of a `room` (width, height).

    `goal_table(goal)` is computed once per episode (goals do not move); `distance(pos, goal,
    table)` once per step. With no interior walls both reduce to the straight-line distance.
    """

    def __init__(self, walls: np.ndarray, room: tuple[float, float], clearance: float) -> None:
        self.walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
        self.waypoints = _waypoints(self.walls, room, clearance)
        wp = self.waypoints
        seen = ~self._blocked(wp[:, None], wp[None, :])
        dist = np.where(seen, np.linalg.norm(wp[:, None] - wp[None, :], axis=-1), np.inf)
        np.fill_diagonal(dist, 0.0)
        for k in range(len(wp)):  # Floyd-Warshall: a few dozen waypoints, once per scenario
            dist = np.minimum(dist, dist[:, k, None] + dist[None, k, :])
        self.waypoint_distance = dist  # [M, M]

    def _blocked(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Whether a wall cuts the straight line `start -> end` (both broadcast to `[..., 2]`).

        The ray sensors' test, with exact touches made certain (`TOUCH_TOLERANCE`): touching a
        wall's end blocks, a wall seen edge-on does not. Touching must block: where two walls meet
        (S2's corridors, an L), a line through the joint would otherwise slip between them
        (`tests/test_paths.py`); with touching allowed, about 63% of the entries of S2's waypoint
        table change, by up to 15.6 m. Without the tolerance, round-off decided 4-9 of 3,072-5,120
        distances from positions on a 0.1 m grid (up to 0.37 m each). Edge-on lines do not arise:
        waypoints stand diagonally off the ends, and agents and goals cannot stand inside a wall.
        """
        hits = geometry.ray_segment_fraction(start, end - start, self.walls, tolerance=TOUCH_TOLERANCE)
        return np.isfinite(hits).any(0)

    def goal_table(self, goal: np.ndarray) -> np.ndarray:
        """Shortest distance `[..., M]` from every waypoint to `goal` `[..., 2]` (inf if walled off)."""
        wp = self.waypoints
        seen = ~self._blocked(wp, goal[..., None, :])  # [..., M]
        last_leg = np.where(seen, np.linalg.norm(wp - goal[..., None, :], axis=-1), np.inf)
        return (self.waypoint_distance + last_leg[..., None, :]).min(-1, initial=np.inf)

    def distance(self, pos: np.ndarray, goal: np.ndarray, table: np.ndarray) -> np.ndarray:
        """Distance `[...]` from `pos` to `goal` (both `[..., 2]`) with the goal's `table` `[..., M]`.

        Falls back to the straight line where no waypoint is in sight (a pocket the graph does
        not reach), so the value is always finite.
        """
        direct = np.linalg.norm(goal - pos, axis=-1)
        if not len(self.walls):
            return direct
        blocked = self._blocked(pos, goal)
        seen = ~self._blocked(pos[..., None, :], self.waypoints)
        first_leg = np.linalg.norm(self.waypoints - pos[..., None, :], axis=-1)
        around = np.where(seen, first_leg + table, np.inf).min(-1, initial=np.inf)
        return np.where(blocked & np.isfinite(around), around, direct)


def _waypoints(walls: np.ndarray, room: tuple[float, float], clearance: float) -> np.ndarray:
    """Points `clearance` out from every wall end, diagonally (four per end), inside the room.

    Ends on the outer walls are skipped: nothing can walk around them.
    """
    if not len(walls):
        return np.zeros((0, 2))
    half = np.array(room, dtype=np.float64) / 2.0
    ends = np.unique(walls.reshape(-1, 2), axis=0)
    ends = ends[(np.abs(ends) < half - 1e-9).all(-1)]
    offsets = clearance / np.sqrt(2.0) * np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])
    points = (ends[:, None, :] + offsets).reshape(-1, 2)
    return points[(np.abs(points) < half).all(-1)]
