"""The clutter of the grasp's planning scene: fine voxels where the hand works, no holes."""

from __future__ import annotations

import numpy as np

from planning.obstacles import DepthView, ObstacleBox, cloud_to_boxes
from systems.manipulation import (
    CLUTTER_FINE_RADIUS,
    CLUTTER_FINE_VOXEL,
    UNSEEN_HEIGHT,
    PerceivedTarget,
    pick_clutter,
)

TABLE = ObstacleBox((0.0, 0.0, 0.725), (1.2, 1.2, 0.05), 0.0, "table")
CAMERA = np.array([-0.6, 0.0, 1.3])


def _view(depth: float) -> DepthView:
    """A wide camera at CAMERA looking at the table's middle, seeing ``depth`` everywhere."""
    forward = np.array([0.05, 0.0, 0.75]) - CAMERA
    z = forward / np.linalg.norm(forward)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    X_WC = np.eye(4)
    X_WC[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    X_WC[:3, 3] = CAMERA
    return DepthView(np.full((200, 200), depth), 100.0, 100.0, 99.5, 99.5, X_WC)


def _pen() -> np.ndarray:
    """The top half of a 9.6 mm pen lying along y through the origin, on the table."""
    y, a = np.meshgrid(np.linspace(-0.07, 0.07, 71), np.linspace(0.0, np.pi, 9))
    r = 0.0048
    return np.column_stack([r * np.cos(a.ravel()), y.ravel(), 0.75 + r + r * np.sin(a.ravel())])


def _xy_distance(box: ObstacleBox, xy: np.ndarray) -> float:
    gap = np.maximum(np.abs(xy - np.asarray(box.center[:2])) - box.half[:2], 0.0)
    return float(np.linalg.norm(gap))


def test_clutter_beside_the_target_is_voxelised_finely() -> None:
    """A pencil cup's wall 9.05 cm from a pen: its 2 cm voxels reached 1 cm closer and took
    the palm's clearance (build_workspace seed 8); the ring's 1 cm voxels keep within 1 cm."""
    near_wall = 0.0905
    centre = np.array([near_wall + 0.04, 0.0])
    a, z = np.meshgrid(np.linspace(0.5 * np.pi, 1.5 * np.pi, 60), np.linspace(0.751, 0.85, 40))
    cup = np.column_stack([centre[0] + 0.04 * np.cos(a.ravel()),
                           centre[1] + 0.04 * np.sin(a.ravel()), z.ravel()])
    target = PerceivedTarget(_pen(), cup, CAMERA, _view(np.inf), TABLE)
    assert np.all(np.linalg.norm(cup[:, :2], axis=1) < target.radius + CLUTTER_FINE_RADIUS)

    boxes = pick_clutter(target, [TABLE])
    nearest = min(_xy_distance(b, np.zeros(2)) for b in boxes)
    assert near_wall - CLUTTER_FINE_VOXEL - 1e-6 <= nearest <= near_wall
    coarse = cloud_to_boxes(cup, 0.02, known=[TABLE], viewpoint=CAMERA, shadow_depth=0.1)
    assert min(_xy_distance(b, np.zeros(2)) for b in coarse) < near_wall - CLUTTER_FINE_VOXEL


def test_unseen_space_round_the_target_is_covered_without_holes() -> None:
    """A view that saw nothing (a surface just before the lens): all the table's space is
    unknown and taken as occupied, the ring on a lattice of its own voxels, save the disc
    the grasp planner models itself."""
    target = PerceivedTarget(_pen(), np.zeros((0, 3)), CAMERA, _view(0.01), TABLE)
    boxes = pick_clutter(target, [TABLE])
    keep_out = target.radius + 0.08
    ring = target.radius + CLUTTER_FINE_RADIUS
    rng = np.random.default_rng(3)
    r = rng.uniform(keep_out + CLUTTER_FINE_VOXEL, ring + 0.05, 3000)
    a = rng.uniform(0.0, 2.0 * np.pi, 3000)
    samples = np.column_stack([r * np.cos(a), r * np.sin(a),
                               rng.uniform(TABLE.top + 0.02, TABLE.top + UNSEEN_HEIGHT - 0.02,
                                           3000)])
    covered = np.zeros(len(samples), dtype=bool)
    for box in boxes:
        covered |= box.contains(samples, 1e-9)
    assert covered.all(), f"{np.count_nonzero(~covered)} unknown points left free"
