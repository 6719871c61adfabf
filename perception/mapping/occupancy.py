"""The 2D occupancy grid base navigation plans on, and its construction and scoring.

Plain numpy so that planning can use it without open3d or gtsam. Cell (row, col) covers
x in [origin_x + col * res, + res) and y in [origin_y + row * res, + res): rows grow with y.
A cell is occupied (an obstacle in the robot's height band), free (floor seen, nothing
above it) or unknown (never seen).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class OccupancyGrid:
    """Occupied and observed cells of a rectangle of the floor."""

    origin: tuple[float, float]  # world xy of the corner of cell (0, 0)
    resolution: float  # metres per cell
    occupied: np.ndarray  # (rows, cols) bool
    known: np.ndarray | None = None  # (rows, cols) bool; None: every cell is known

    def __post_init__(self) -> None:
        self.occupied = np.asarray(self.occupied, dtype=bool)
        if self.known is None:
            self.known = np.ones_like(self.occupied)
        self.known = np.asarray(self.known, dtype=bool) | self.occupied

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    @property
    def free(self) -> np.ndarray:
        return self.known & ~self.occupied

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """(row, col) integer indices of world points (N x 2); may lie outside the grid."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        col = np.floor((xy[:, 0] - self.origin[0]) / self.resolution).astype(int)
        row = np.floor((xy[:, 1] - self.origin[1]) / self.resolution).astype(int)
        return np.column_stack([row, col])

    def cell_to_world(self, cells: np.ndarray) -> np.ndarray:
        """World xy of cell centres given (row, col) indices (N x 2)."""
        cells = np.atleast_2d(np.asarray(cells))
        x = self.origin[0] + (cells[:, 1] + 0.5) * self.resolution
        y = self.origin[1] + (cells[:, 0] + 0.5) * self.resolution
        return np.column_stack([x, y])

    def inside(self, cells: np.ndarray) -> np.ndarray:
        rows, cols = self.shape
        cells = np.atleast_2d(cells)
        return (cells[:, 0] >= 0) & (cells[:, 0] < rows) & (cells[:, 1] >= 0) & (cells[:, 1] < cols)

    def is_occupied(self, xy: np.ndarray, unknown_is_occupied: bool = True) -> np.ndarray:
        """Per world point: an obstacle there (outside the grid and unknown count as
        ``unknown_is_occupied``)."""
        cells = self.world_to_cell(xy)
        inside = self.inside(cells)
        result = np.full(len(cells), unknown_is_occupied)
        r, c = cells[inside, 0], cells[inside, 1]
        result[inside] = self.occupied[r, c] | (unknown_is_occupied & ~self.known[r, c])
        return result

    def inflated(self, radius: float) -> "OccupancyGrid":
        """Obstacles grown by ``radius`` (a disc), for planning a robot's centre."""
        steps = int(math.ceil(radius / self.resolution))
        grown = self.occupied.copy()
        rows, cols = self.shape
        for dr in range(-steps, steps + 1):
            for dc in range(-steps, steps + 1):
                if (dr * dr + dc * dc) * self.resolution ** 2 > radius ** 2:
                    continue
                src = self.occupied[max(0, -dr): rows - max(0, dr), max(0, -dc): cols - max(0, dc)]
                grown[max(0, dr): rows - max(0, -dr), max(0, dc): cols - max(0, -dc)] |= src
        return OccupancyGrid(self.origin, self.resolution, grown, self.known.copy())

    def to_image(self) -> np.ndarray:
        """RGB uint8 picture, north up: black occupied, white free, grey unknown."""
        image = np.full(self.shape + (3,), 150, dtype=np.uint8)
        image[self.free] = 255
        image[self.occupied] = 0
        return image[::-1].copy()


def empty_grid(bounds: tuple[float, float, float, float], resolution: float) -> OccupancyGrid:
    """A grid covering [x0, x1) x [y0, y1) with nothing known."""
    x0, y0, x1, y1 = bounds
    cols = int(math.ceil((x1 - x0) / resolution - 1e-9))
    rows = int(math.ceil((y1 - y0) / resolution - 1e-9))
    shape = (rows, cols)
    return OccupancyGrid((x0, y0), resolution, np.zeros(shape, bool), np.zeros(shape, bool))


def _counts(grid: OccupancyGrid, xy: np.ndarray) -> np.ndarray:
    cells = grid.world_to_cell(xy)
    cells = cells[grid.inside(cells)]
    rows, cols = grid.shape
    return np.bincount(cells[:, 0] * cols + cells[:, 1], minlength=rows * cols).reshape(rows, cols)


def grid_from_points(points: np.ndarray, bounds: tuple[float, float, float, float],
                     resolution: float, obstacle_heights: tuple[float, float],
                     floor_height: float = 0.03, min_hits: int = 2) -> OccupancyGrid:
    """Occupancy from world points (N x 3, z up, floor at z = 0).

    A cell is occupied when at least ``min_hits`` points lie above it within the obstacle
    height band, free when the floor (|z| <= floor_height) was seen there and it is not
    occupied, and unknown otherwise.
    """
    grid = empty_grid(bounds, resolution)
    points = np.asarray(points)
    z = points[:, 2]
    low, high = obstacle_heights
    obstacle = _counts(grid, points[(z >= low) & (z <= high), :2])
    floor = _counts(grid, points[np.abs(z) <= floor_height, :2])
    occupied = obstacle >= min_hits
    return OccupancyGrid(grid.origin, resolution, occupied, occupied | (floor > 0))


@dataclass(frozen=True)
class Footprint:
    """An obstacle's rectangle on the floor: centre, half sizes and heading (radians)."""

    center: tuple[float, float]
    half_size: tuple[float, float]
    yaw: float = 0.0


def grid_from_footprints(footprints: list[Footprint], bounds: tuple[float, float, float, float],
                         resolution: float, rule: str = "touch", samples: int = 4) -> OccupancyGrid:
    """The true grid of obstacle footprints.

    ``rule="touch"``: a cell is occupied when any part of a footprint lies in it (its centre
    is within half a cell of the footprint, edges included), the conservative rule a base
    planner needs and the one planning.navigation rasterises furniture with.
    ``rule="majority"``: when at least half of the cell is covered (``samples``^2 points).
    """
    if rule not in ("touch", "majority"):
        raise ValueError(f"unknown rule {rule!r} (touch or majority)")
    grid = empty_grid(bounds, resolution)
    rows, cols = grid.shape
    if rule == "touch":
        offsets, grow = np.array([0.5]), 0.5 * resolution + 1e-9
    else:
        offsets, grow = (np.arange(samples) + 0.5) / samples, 0.0
    n = len(offsets)
    sub_x = grid.origin[0] + (np.arange(cols)[:, None] + offsets[None, :]).ravel() * resolution
    sub_y = grid.origin[1] + (np.arange(rows)[:, None] + offsets[None, :]).ravel() * resolution
    X, Y = np.meshgrid(sub_x, sub_y)
    covered = np.zeros(X.shape, dtype=bool)
    for fp in footprints:
        c, s = math.cos(fp.yaw), math.sin(fp.yaw)
        dx, dy = X - fp.center[0], Y - fp.center[1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        covered |= (np.abs(u) <= fp.half_size[0] + grow) & (np.abs(v) <= fp.half_size[1] + grow)
    fraction = covered.reshape(rows, n, cols, n).mean(axis=(1, 3))
    occupied = fraction > 0 if rule == "touch" else fraction >= 0.5
    return OccupancyGrid(grid.origin, resolution, occupied, np.ones((rows, cols), bool))


def occupancy_iou(estimate: OccupancyGrid, truth: OccupancyGrid) -> dict[str, float]:
    """IoU of the occupied and of the free cells, and their mean, over the truth's cells.

    Unknown cells of the estimate count against both classes (they are in the union, never
    in the intersection). The grids must share origin, resolution and shape.
    """
    if (estimate.shape != truth.shape or estimate.resolution != truth.resolution
            or not np.allclose(estimate.origin, truth.origin)):
        raise ValueError("occupancy grids differ in origin, resolution or shape")
    result = {}
    for name, est, ref in (("occupied", estimate.occupied, truth.occupied),
                           ("free", estimate.free, truth.free)):
        relevant = truth.known
        union = ((est | ref) & relevant).sum()
        result[f"iou_{name}"] = float((est & ref & relevant).sum() / union) if union else 1.0
    result["iou_mean"] = (result["iou_occupied"] + result["iou_free"]) / 2.0
    unknown = ~estimate.known & truth.known
    result["unknown_fraction"] = float(unknown.sum() / max(1, truth.known.sum()))
    return result
