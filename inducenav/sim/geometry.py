"""Exact 2-D geometry on batched NumPy arrays: oriented boxes, segments and rays.

Everything broadcasts over leading dimensions, so callers pass `[num_envs, n_agents, ...]`
arrays and never loop. Boxes are agents: a centre, a heading (radians, from +x, CCW) and
half extents `(half_depth, half_width)` along their forward and left axes.
"""

from __future__ import annotations

import numpy as np

#: Overlap deeper than this (metres) counts as a collision; touching does not.
OVERLAP_EPS = 1e-9


def box_axes(heading: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit forward and left axes `[..., 2]` of boxes with the given headings."""
    c, s = np.cos(heading), np.sin(heading)
    forward = np.stack([c, s], axis=-1)
    left = np.stack([-s, c], axis=-1)
    return forward, left


def box_corners(center: np.ndarray, heading: np.ndarray, half_extents: tuple[float, float]) -> np.ndarray:
    """Corners `[..., 4, 2]` in counter-clockwise order (front-left first)."""
    forward, left = box_axes(heading)
    hd, hw = half_extents
    f = forward[..., None, :] * np.array([hd, -hd, -hd, hd])[:, None]
    lft = left[..., None, :] * np.array([hw, hw, -hw, -hw])[:, None]
    return center[..., None, :] + f + lft


def boxes_overlap_segments(
    center: np.ndarray, heading: np.ndarray, half_extents: tuple[float, float], segments: np.ndarray
) -> np.ndarray:
    """Separating-axis test of boxes `[..., 2]` against segments `[S, 4]`.

    Returns `[..., S]` booleans, true where the box and the segment overlap by more than
    `OVERLAP_EPS` on every candidate axis (the box's two axes and the segment's normal).
    Written component by component: reductions over a length-2 axis are slow in NumPy.
    """
    hd, hw = half_extents
    cx, cy = center[..., 0, None], center[..., 1, None]
    fx, fy = np.cos(heading)[..., None], np.sin(heading)[..., None]
    # Segment endpoints relative to the box centre, in the box frame (forward, left).
    ax, ay = segments[:, 0] - cx, segments[:, 1] - cy
    bx, by = segments[:, 2] - cx, segments[:, 3] - cy
    af, bf = ax * fx + ay * fy, bx * fx + by * fy
    al, bl = ay * fx - ax * fy, by * fx - bx * fy
    eps = OVERLAP_EPS
    overlap = (np.maximum(af, bf) > -hd + eps) & (np.minimum(af, bf) < hd - eps)
    overlap &= (np.maximum(al, bl) > -hw + eps) & (np.minimum(al, bl) < hw - eps)
    # Segment normal n: the segment projects to one point a.n; the box to +-(hd|f.n| + hw|l.n|).
    dx, dy = segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1]
    length = np.maximum(np.hypot(dx, dy), 1e-12)
    nx, ny = -dy / length, dx / length
    offset = ax * nx + ay * ny
    f_n = fx * nx + fy * ny
    l_n = fx * ny - fy * nx
    radius = hd * np.abs(f_n) + hw * np.abs(l_n)
    overlap &= np.abs(offset) < radius - eps
    return overlap


def boxes_overlap_boxes(center: np.ndarray, heading: np.ndarray, half_extents: tuple[float, float]) -> np.ndarray:
    """Pairwise separating-axis test among equal boxes `[..., N, 2]`.

    Returns `[..., N, N]` booleans (symmetric, false on the diagonal).
    """
    hd, hw = half_extents
    c, s = np.cos(heading), np.sin(heading)
    dx = center[..., None, :, 0] - center[..., :, None, 0]
    dy = center[..., None, :, 1] - center[..., :, None, 1]
    # Relative orientation of box j in box i's frame: |cos| and |sin| of the heading difference.
    cos_ij = np.abs(c[..., :, None] * c[..., None, :] + s[..., :, None] * s[..., None, :])
    sin_ij = np.abs(s[..., None, :] * c[..., :, None] - c[..., None, :] * s[..., :, None])
    # Axes of box i (forward, left), then of box j; projection radii of the pair on each.
    d_fi = np.abs(dx * c[..., :, None] + dy * s[..., :, None])
    d_li = np.abs(dy * c[..., :, None] - dx * s[..., :, None])
    d_fj = np.abs(dx * c[..., None, :] + dy * s[..., None, :])
    d_lj = np.abs(dy * c[..., None, :] - dx * s[..., None, :])
    eps = OVERLAP_EPS
    overlap = d_fi < hd + hd * cos_ij + hw * sin_ij - eps
    overlap &= d_li < hw + hd * sin_ij + hw * cos_ij - eps
    overlap &= d_fj < hd + hd * cos_ij + hw * sin_ij - eps
    overlap &= d_lj < hw + hd * sin_ij + hw * cos_ij - eps
    n = center.shape[-2]
    overlap &= ~np.eye(n, dtype=bool)
    return overlap


def ray_segment_fraction(
    origin: np.ndarray, ray: np.ndarray, segments: np.ndarray, tolerance: float = 0.0
) -> np.ndarray:
    """Hit fraction along rays `origin + t * ray` (t in [0, 1]) against segments `[S, 4]`.

    `origin` and `ray` broadcast to `[..., 2]`; returns `[S, ...]` (segments first, so a min
    over them is a fast outer reduction) with `inf` where a ray misses. Parallel (collinear)
    segments count as misses: a segment seen edge-on has no width. Give `origin` a singleton
    ray axis (`[B, N, 1, 2]`) so the per-origin terms are computed once. With `tolerance` > 0,
    near-hits within that fraction of either end of the ray or the segment count too (so an exact
    touch is a hit whatever the round-off; t may then be slightly outside [0, 1]).
    """
    extra = (1,) * (np.broadcast(origin[..., 0], ray[..., 0]).ndim)
    seg = segments.reshape(segments.shape[:1] + extra + (4,))
    ex, ey = seg[..., 2] - seg[..., 0], seg[..., 3] - seg[..., 1]
    dx, dy = ray[..., 0], ray[..., 1]
    wx, wy = seg[..., 0] - origin[..., 0], seg[..., 1] - origin[..., 1]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv = 1.0 / (dx * ey - dy * ex)  # +-inf for parallel rays: t, u become inf/nan -> miss
        t = (wx * ey - wy * ex) * inv
        u = (wx * dy - wy * dx) * inv
        lo, hi = -tolerance, 1.0 + tolerance
        hit = (t >= lo) & (t <= hi) & (u >= lo) & (u <= hi)
    return np.where(hit, t, np.inf)


def ray_box_fraction(
    origin: np.ndarray,
    ray: np.ndarray,
    box_center: np.ndarray,
    box_heading: np.ndarray,
    half_extents: tuple[float, float],
) -> np.ndarray:
    """Hit fraction of rays against oriented boxes by the slab method in each box's frame.

    All arguments broadcast (`origin`, `ray`, `box_center` to `[..., 2]`, `box_heading` to
    `[...]`); returns `[...]` with `inf` on a miss. A ray starting inside a box hits at 0.
    """
    fx, fy = np.cos(box_heading), np.sin(box_heading)
    rx, ry = origin[..., 0] - box_center[..., 0], origin[..., 1] - box_center[..., 1]
    o_f, o_l = rx * fx + ry * fy, ry * fx - rx * fy
    d_f = ray[..., 0] * fx + ray[..., 1] * fy
    d_l = ray[..., 1] * fx - ray[..., 0] * fy
    hd, hw = half_extents
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # A ray parallel to a slab gets +-inf bounds from IEEE division: (-inf, inf) when it
        # runs inside the slab, an empty interval when outside.
        inv_f, inv_l = 1.0 / d_f, 1.0 / d_l
        t1, t2 = (-hd - o_f) * inv_f, (hd - o_f) * inv_f
        s1, s2 = (-hw - o_l) * inv_l, (hw - o_l) * inv_l
        t_enter = np.maximum(np.maximum(np.minimum(t1, t2), np.minimum(s1, s2)), 0.0)
        t_exit = np.minimum(np.minimum(np.maximum(t1, t2), np.maximum(s1, s2)), 1.0)
        hit = t_enter <= t_exit
    return np.where(hit, t_enter, np.inf)


def point_segment_distance(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance `[..., S]` from points `[..., 2]` to segments `[S, 4]`."""
    p0 = segments[:, :2]
    e = segments[:, 2:] - p0
    w = points[..., None, :] - p0
    length2 = np.maximum(np.sum(e * e, axis=-1), 1e-12)
    t = np.clip(np.sum(w * e, axis=-1) / length2, 0.0, 1.0)
    closest = p0 + t[..., None] * e
    return np.linalg.norm(points[..., None, :] - closest, axis=-1)


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Wrap radians to [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def room_walls(width: float, height: float) -> np.ndarray:
    """The four outer walls `[4, 4]` of a room centred on the origin."""
    hx, hy = width / 2.0, height / 2.0
    return np.array([[-hx, -hy, hx, -hy], [hx, -hy, hx, hy], [hx, hy, -hx, hy], [-hx, hy, -hx, -hy]], dtype=np.float64)
