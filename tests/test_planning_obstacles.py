"""Obstacles from clouds: voxel columns, box overlap, what a depth view saw to be free."""

from __future__ import annotations

import numpy as np

from planning.obstacles import DepthView, ObstacleBox, boxes_overlap, cloud_to_boxes, points_in_box

TABLE = ObstacleBox((0.0, 0.0, 0.735), (1.0, 1.0, 0.03), 0.0, "table_top")


def test_voxel_columns_cover_the_cloud_and_reach_the_table() -> None:
    rng = np.random.default_rng(0)
    top = np.column_stack([rng.uniform(-0.1, 0.1, 2000), rng.uniform(-0.05, 0.05, 2000),
                           np.full(2000, 0.85)])  # the lid of a 10 cm tall box
    table = np.column_stack([rng.uniform(-0.5, 0.5, 3000), rng.uniform(-0.5, 0.5, 3000),
                             np.full(3000, 0.75)])  # the table top itself: known, dropped
    boxes = cloud_to_boxes(np.vstack([top, table]), 0.02, known=[TABLE])
    assert boxes
    covered = np.zeros(len(top), dtype=bool)
    for box in boxes:
        covered |= box.contains(top, 1e-9)
        assert abs((box.center[2] - box.size[2] / 2) - 0.75) < 1e-9  # filled down to the top
    assert covered.all()
    assert len(boxes) < 60  # 11 x 6 columns merged into a few boxes


def test_no_voxel_of_a_neighbour_or_its_shadow_reaches_into_the_targets_hull() -> None:
    """A bowl's front seen from the camera, 1 cm before a cup: its shadow, and its 2 cm
    voxels, reached 13 mm into the cup's hull (build_workspace seed 7), so the cup held in
    the fingers collided where it stood and no lift was planned. With the cup's points as
    ``clear_of`` none does; the bowl's own surface stays covered."""
    rng = np.random.default_rng(1)
    viewpoint = np.array([-0.8, 0.0, 1.4])
    angle = rng.uniform(0.0, 2 * np.pi, 6000)
    height = rng.uniform(0.0, 0.1, 6000)
    cup = np.column_stack([0.3 + 0.04 * np.cos(angle), 0.04 * np.sin(angle), 0.75 + height])
    cup = cup[(cup - [0.3, 0.0, 0.0])[:, 0] < 0.0]  # its front half, seen from the camera
    bowl = np.column_stack([np.full(1500, 0.25), rng.uniform(-0.05, 0.05, 1500),
                            rng.uniform(0.75, 0.81, 1500)])  # the bowl's wall facing the camera

    def overlap(boxes: list[ObstacleBox]) -> float:
        inside = (cup - [0.3, 0.0, 0.0]) * 0.8 + [0.3, 0.0, 0.0]  # well inside the hull
        return max((float(box.contains(inside, 0.0).mean()) for box in boxes), default=0.0)

    plain = cloud_to_boxes(bowl, 0.02, known=[TABLE], viewpoint=viewpoint, shadow_depth=0.1)
    assert overlap(plain) > 0
    cleared = cloud_to_boxes(bowl, 0.02, known=[TABLE], viewpoint=viewpoint,
                             shadow_depth=0.1, clear_of=cup)
    assert overlap(cleared) == 0
    covered = np.zeros(len(bowl), dtype=bool)
    for box in cleared:
        covered |= box.contains(bowl, 1e-9)
    assert covered.mean() > 0.95


def test_box_overlap_agrees_with_sampling() -> None:
    rng = np.random.default_rng(1)
    for _ in range(200):
        c1, c2 = rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.3, 0.3, 3)
        h1, h2 = rng.uniform(0.02, 0.2, 3), rng.uniform(0.02, 0.2, 3)
        R1 = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        R2 = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        samples = c2 + (rng.uniform(-1, 1, (4000, 3)) * h2) @ R2.T
        if np.any(points_in_box(samples, c1, R1, h1)):
            assert boxes_overlap(c1, R1, h1, c2, R2, h2)  # never misses an overlap


def test_depth_view_tells_seen_free_from_unknown() -> None:
    depth = np.full((48, 64), 1.0)  # a wall 1 m in front of the camera
    view = DepthView(depth, 50.0, 50.0, 31.5, 23.5, np.eye(4))
    points = np.array([[0.0, 0.0, 0.5],   # in front of the wall: seen free
                       [0.0, 0.0, 1.5],   # behind it: unknown
                       [5.0, 0.0, 1.0],   # outside the image: unknown
                       [0.0, 0.0, -0.5]])  # behind the camera: unknown
    np.testing.assert_array_equal(view.unknown(points), [False, True, True, True])
    surface = ObstacleBox((0.0, 0.0, 1.2), (0.4, 0.4, 0.1), 0.0, "behind the wall")
    hidden = view.unknown_above(surface, 0.1)
    assert len(hidden) > 0 and np.all(hidden[:, 2] > 1.25)


def test_unknown_space_within_a_disc_is_the_whole_surfaces_cut_to_it() -> None:
    """Over a floor the whole surface's grid is millions of points: ``within`` builds only
    the part round the target, and it is exactly the whole grid cut to that disc."""
    view = DepthView(np.full((48, 64), 1.0), 50.0, 50.0, 31.5, 23.5, np.eye(4))
    surface = ObstacleBox((0.1, -0.2, 1.2), (1.6, 1.2, 0.1), 0.4, "turned slab")
    centre, radius = np.array([0.5, 0.1]), 0.35
    whole = view.unknown_above(surface, 0.1)
    cut = whole[np.linalg.norm(whole[:, :2] - centre, axis=1) <= radius]
    near = view.unknown_above(surface, 0.1, within=(centre, radius))
    assert 0 < len(near) < len(whole)
    np.testing.assert_allclose(np.unique(np.round(near, 6), axis=0),
                               np.unique(np.round(cut, 6), axis=0), atol=1e-9)
