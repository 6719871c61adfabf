"""Map to occupancy: points to a grid, true grids from footprints, IoU, grid helpers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from perception.mapping import (
    Footprint,
    OccupancyGrid,
    grid_from_footprints,
    grid_from_points,
    occupancy_iou,
)

BOUNDS = (-1.0, -1.0, 1.0, 1.0)


def floor_and_box_points(rng: np.random.Generator) -> np.ndarray:
    """A floor seen everywhere but under a 0.4 x 0.3 box at (0.3, -0.2), 0.5 m tall."""
    xy = rng.uniform(-1.0, 1.0, (40000, 2))
    under = (np.abs(xy[:, 0] - 0.3) < 0.2) & (np.abs(xy[:, 1] + 0.2) < 0.15)
    floor = np.column_stack([xy[~under], rng.normal(0.0, 0.005, (~under).sum())])
    top = np.column_stack([rng.uniform(0.1, 0.5, 3000), rng.uniform(-0.35, -0.05, 3000),
                           np.full(3000, 0.5)])
    return np.concatenate([floor, top])


def test_points_become_occupied_free_and_unknown_cells() -> None:
    rng = np.random.default_rng(0)
    points = floor_and_box_points(rng)
    grid = grid_from_points(points, BOUNDS, 0.05, (0.06, 1.6))
    assert grid.shape == (40, 40)
    truth = grid_from_footprints([Footprint((0.3, -0.2), (0.2, 0.15))], BOUNDS, 0.05, "majority")
    assert np.array_equal(grid.occupied, truth.occupied)
    assert grid.free.sum() == grid.occupied.size - grid.occupied.sum()
    # Without the floor in one corner, that corner is unknown, not free.
    corner = (points[:, 0] < -0.5) & (points[:, 1] < -0.5)
    partial = grid_from_points(points[~corner], BOUNDS, 0.05, (0.06, 1.6))
    assert not partial.known[:10, :10].any() and partial.known[20:, 20:].all()
    iou = occupancy_iou(partial, truth)
    assert iou["iou_occupied"] == 1.0 and iou["iou_free"] < 1.0
    assert math.isclose(iou["unknown_fraction"], 100 / 1600)


def test_single_stray_points_do_not_make_obstacles() -> None:
    rng = np.random.default_rng(1)
    points = floor_and_box_points(rng)
    stray = np.array([[-0.6, 0.6, 0.3], [-0.6, 0.6, 0.4]])  # two hits: below min_hits = 3
    grid = grid_from_points(np.concatenate([points, stray]), BOUNDS, 0.05, (0.06, 1.6), min_hits=3)
    assert not grid.is_occupied(np.array([[-0.6, 0.6]]))[0]
    above = np.array([[-0.6, 0.6, 1.9]] * 10)  # above the robot: not an obstacle
    grid = grid_from_points(np.concatenate([points, above]), BOUNDS, 0.05, (0.06, 1.6))
    assert not grid.is_occupied(np.array([[-0.6, 0.6]]))[0]


def test_footprint_rules_on_cell_edges() -> None:
    # A box whose edges lie on cell boundaries, and one covering a third of one cell.
    boxes = [Footprint((0.0, 0.0), (0.3, 0.3)), Footprint((0.65, 0.05), (0.0167, 0.02))]
    touch = grid_from_footprints(boxes, BOUNDS, 0.1, "touch")
    majority = grid_from_footprints(boxes, BOUNDS, 0.1, "majority")
    row = touch.world_to_cell(np.array([[0.0, 0.05]]))[0, 0]
    # The 0.6 m box is 6 cells across by majority; 8 when touching an edge counts, and the
    # sliver adds a cell only when touching counts.
    assert majority.occupied[row].sum() == 6 and touch.occupied[row].sum() == 8 + 1
    rotated = grid_from_footprints([Footprint((0.05, 0.0), (0.5, 0.05), math.pi / 2)],
                                   BOUNDS, 0.1, "majority")
    assert rotated.occupied[:, 10].sum() == 10 and rotated.occupied[10, :].sum() == 1
    with pytest.raises(ValueError):
        grid_from_footprints(boxes, BOUNDS, 0.1, "any")


def test_grid_helpers() -> None:
    occupied = np.zeros((20, 30), bool)
    occupied[5, 7] = True
    grid = OccupancyGrid((-1.5, -1.0), 0.1, occupied)
    centre = grid.cell_to_world(np.array([[5, 7]]))[0]
    assert np.allclose(centre, [-1.5 + 0.75, -1.0 + 0.55])
    assert grid.world_to_cell(centre[None])[0].tolist() == [5, 7]
    assert grid.is_occupied(np.array([centre, [0.0, 0.0], [9.0, 9.0]])).tolist() == [True, False, True]
    assert grid.is_occupied(np.array([[9.0, 9.0]]), unknown_is_occupied=False).tolist() == [False]
    grown = grid.inflated(0.2)
    assert grown.occupied.sum() == 13  # a disc of radius 2 cells
    image = grid.to_image()
    assert image.shape == (20, 30, 3) and (image[20 - 1 - 5, 7] == 0).all()  # north up
    perfect = occupancy_iou(grid, grid)
    assert perfect["iou_occupied"] == perfect["iou_free"] == perfect["iou_mean"] == 1.0
    with pytest.raises(ValueError):
        occupancy_iou(grid, OccupancyGrid((0.0, 0.0), 0.1, occupied))
