"""Geometry primitives against hand-computed cases."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from inducenav.sim import geometry

HALF = (0.325, 0.425)  # half depth (forward), half width (left)


def test_box_corners_axis_aligned_and_rotated():
    c = geometry.box_corners(np.zeros(2), np.array(0.0), HALF)
    np.testing.assert_allclose(c, [[0.325, 0.425], [-0.325, 0.425], [-0.325, -0.425], [0.325, -0.425]])
    c90 = geometry.box_corners(np.array([1.0, 2.0]), np.array(np.pi / 2), HALF)
    # Heading +y: forward extent along y, width along x.
    np.testing.assert_allclose(c90[0], [1.0 - 0.425, 2.0 + 0.325], atol=1e-12)


def test_box_segment_overlap_cases():
    wall = np.array([[1.0, -1.0, 1.0, 1.0]])
    centers = np.array([[0.67, 0.0], [0.68, 0.0], [0.0, 0.0]])
    out = geometry.boxes_overlap_segments(centers, np.zeros(3), HALF, wall)[:, 0]
    # Front face at x + 0.325: 0.995 (clear), 1.005 (overlap), 0.325 (clear).
    assert out.tolist() == [False, True, False]
    # Rotated 45 deg: corner reaches x + (0.325 + 0.425) / sqrt(2) = x + 0.5303.
    rot = np.full(2, np.pi / 4)
    out = geometry.boxes_overlap_segments(np.array([[0.46, 0.0], [0.48, 0.0]]), rot, HALF, wall)[:, 0]
    assert out.tolist() == [False, True]
    # A segment that ends before reaching the box does not overlap.
    short = np.array([[1.0, 2.0, 1.0, 3.0]])
    assert not geometry.boxes_overlap_segments(np.array([[0.9, 0.0]]), np.zeros(1), HALF, short).any()


def test_box_box_overlap_cases():
    # Head-on along x: centres 0.65 apart touch (no overlap), 0.64 overlap.
    for gap, expected in ((0.66, False), (0.64, True)):
        centers = np.array([[0.0, 0.0], [gap, 0.0]])
        out = geometry.boxes_overlap_boxes(centers, np.zeros(2), HALF)
        assert out[0, 1] == expected and out[1, 0] == expected and not out[0, 0]
    # Side by side along y: 0.85 apart do not overlap, 0.84 do.
    for gap, expected in ((0.86, False), (0.84, True)):
        out = geometry.boxes_overlap_boxes(np.array([[0.0, 0.0], [0.0, gap]]), np.zeros(2), HALF)
        assert out[0, 1] == expected
    # A 45-deg box whose corner is 0.5303 ahead of its centre: corner into the other's face.
    centers = np.array([[0.0, 0.0], [0.325 + 0.5303 - 0.01, 0.0]])
    assert geometry.boxes_overlap_boxes(centers, np.array([0.0, np.pi / 4]), HALF)[0, 1]
    centers = np.array([[0.0, 0.0], [0.325 + 0.5303 + 0.01, 0.0]])
    assert not geometry.boxes_overlap_boxes(centers, np.array([0.0, np.pi / 4]), HALF)[0, 1]


def test_ray_segment_fraction():
    seg = np.array([[3.0, -1.0, 3.0, 1.0], [0.0, 2.0, 1.0, 2.0]])
    t = geometry.ray_segment_fraction(np.zeros(2), np.array([5.0, 0.0]), seg)
    assert abs(t[0] - 0.6) < 1e-12 and np.isinf(t[1])
    # 45-deg ray of length 5 meets the horizontal segment y=2 at x=2: outside [0, 1] -> miss;
    # from origin (-1.5, 0) it meets at x=0.5 after 2*sqrt(2) m.
    ray = np.array([5.0, 5.0]) / np.sqrt(2.0)
    t = geometry.ray_segment_fraction(np.array([-1.5, 0.0]), ray, seg)
    assert abs(t[1] - 2.0 * np.sqrt(2.0) / 5.0) < 1e-12


def test_ray_box_fraction():
    # Box at (2.5, 0) facing +y: its x-extent is the half width 0.425, so the face is at x=2.075.
    t = geometry.ray_box_fraction(np.zeros(2), np.array([5.0, 0.0]), np.array([2.5, 0.0]), np.array(np.pi / 2), HALF)
    assert abs(t - 2.075 / 5.0) < 1e-12
    # A ray passing above the box misses.
    t = geometry.ray_box_fraction(np.zeros(2), np.array([5.0, 1.0]), np.array([2.5, 0.0]), np.array(np.pi / 2), HALF)
    assert np.isinf(t)
    # Too short to reach.
    t = geometry.ray_box_fraction(np.zeros(2), np.array([2.0, 0.0]), np.array([2.5, 0.0]), np.array(np.pi / 2), HALF)
    assert np.isinf(t)


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(-3, 3),
    y=st.floats(-3, 3),
    h=st.floats(-np.pi, np.pi),
    ang=st.floats(-np.pi, np.pi),
)
def test_ray_box_agrees_with_box_edges_as_segments(x, y, h, ang):
    """The slab method and casting against the box's four edges give the same fraction."""
    center = np.array([x, y])
    if np.all(np.abs(center) < 0.6):  # ray origin inside or touching the box: edge casting differs
        return
    corners = geometry.box_corners(center, np.array(h), HALF)
    edges = np.concatenate([corners, np.roll(corners, -1, axis=0)], axis=1)
    ray = 5.0 * np.array([np.cos(ang), np.sin(ang)])
    slab = geometry.ray_box_fraction(np.zeros(2), ray, center, np.array(h), HALF)
    seg = geometry.ray_segment_fraction(np.zeros(2), ray, edges).min()
    if np.isfinite(slab) or np.isfinite(seg):
        assert abs(slab - seg) < 1e-9


def test_point_segment_distance_and_wrap():
    seg = np.array([[0.0, 0.0, 2.0, 0.0]])
    d = geometry.point_segment_distance(np.array([[1.0, 1.0], [3.0, 0.0], [-1.0, -1.0]]), seg)[:, 0]
    np.testing.assert_allclose(d, [1.0, 1.0, np.sqrt(2.0)])
    np.testing.assert_allclose(geometry.wrap_angle(np.array([3 * np.pi / 2, -3 * np.pi / 2])), [-np.pi / 2, np.pi / 2])
