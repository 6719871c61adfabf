"""Furniture built from boxes, and the surfaces objects can stand on.

Pieces are plain boxes so that they render, collide and convert to an occupancy grid
exactly; sizes are those of ordinary household furniture. Geometry is described in the
piece's own frame (origin on the floor at the footprint centre, x along its length) and
posed in the world by the station.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from systems.scenario import FurnitureConfig

BOARD = 0.03  # thickness of table tops and shelf boards, metres
LEG = 0.05  # side of a square table leg, metres


@dataclass(frozen=True)
class FurnitureKind:
    """Default size and colour of a kind, and how it is built."""

    size: tuple[float, float, float]
    color: tuple[float, float, float, float]
    style: str  # "legs", "block" or "shelf"
    shelf_boards: int = 0


FURNITURE_KINDS: dict[str, FurnitureKind] = {
    "table": FurnitureKind((1.2, 0.8, 0.75), (0.62, 0.45, 0.30, 1.0), "legs"),
    "desk": FurnitureKind((1.4, 0.7, 0.75), (0.80, 0.78, 0.74, 1.0), "legs"),
    "side_table": FurnitureKind((0.5, 0.5, 0.55), (0.45, 0.33, 0.24, 1.0), "legs"),
    "coffee_table": FurnitureKind((1.0, 0.6, 0.45), (0.35, 0.25, 0.18, 1.0), "legs"),
    "counter": FurnitureKind((1.8, 0.6, 0.9), (0.90, 0.90, 0.88, 1.0), "block"),
    "shelf": FurnitureKind((0.9, 0.35, 1.2), (0.70, 0.55, 0.38, 1.0), "shelf", shelf_boards=3),
}


@dataclass(frozen=True)
class BoxPiece:
    """One box of a piece of furniture, centred at ``center`` in the piece's frame."""

    name: str
    center: tuple[float, float, float]
    size: tuple[float, float, float]


@dataclass(frozen=True)
class Surface:
    """A horizontal rectangle objects can stand on, in world coordinates."""

    furniture: str
    level: int  # board index for shelves (0 = lowest); the top is the last level
    center: tuple[float, float, float]  # world xyz of the rectangle's centre (top face)
    yaw: float  # radians, the piece's heading
    half_size: tuple[float, float]  # half length and half depth, metres
    clearance: float  # free height above the surface (inf when open)

    def to_world(self, local_xy: tuple[float, float]) -> tuple[float, float]:
        """World xy of a point given in the surface frame (x along the piece's length)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x, y = local_xy
        return (self.center[0] + c * x - s * y, self.center[1] + s * x + c * y)


@dataclass(frozen=True)
class FurniturePiece:
    """A furniture config resolved to boxes and surfaces."""

    name: str
    kind: str
    xy: tuple[float, float]
    yaw: float
    size: tuple[float, float, float]
    color: tuple[float, float, float, float]
    boxes: tuple[BoxPiece, ...]
    surfaces: tuple[Surface, ...]
    # A user piece's SDFormat / URDF model, welded in place of the boxes (which then only
    # approximate it for planning and mapping: one box per convex piece).
    model_file: str = ""

    def surface(self, level: int) -> Surface:
        """The surface at a shelf level; -1 (or any level of a table) is the top."""
        if level < 0:
            return self.surfaces[-1]
        if level >= len(self.surfaces):
            raise IndexError(level)
        return self.surfaces[level]


def _leg_boxes(length: float, depth: float, height: float) -> list[BoxPiece]:
    top_z = height - BOARD / 2
    boxes = [BoxPiece("top", (0.0, 0.0, top_z), (length, depth, BOARD))]
    leg_height = height - BOARD
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        x = sx * (length / 2 - LEG)
        y = sy * (depth / 2 - LEG)
        boxes.append(BoxPiece(f"leg{i}", (x, y, leg_height / 2), (LEG, LEG, leg_height)))
    return boxes


def _shelf_boxes(length: float, depth: float, height: float, boards: int) -> tuple[
    list[BoxPiece], list[float]
]:
    side = 0.02
    boxes = [
        BoxPiece("side_left", (-(length - side) / 2, 0.0, height / 2), (side, depth, height)),
        BoxPiece("side_right", ((length - side) / 2, 0.0, height / 2), (side, depth, height)),
        BoxPiece("back", (0.0, -(depth - 0.01) / 2, height / 2), (length, 0.01, height)),
    ]
    spacing = height / boards
    tops: list[float] = []
    for i in range(boards + 1):
        z = min(i * spacing + BOARD / 2, height - BOARD / 2)
        boxes.append(BoxPiece(f"board{i}", (0.0, 0.0, z), (length - 2 * side, depth, BOARD)))
        tops.append(z + BOARD / 2)
    return boxes, tops


def build_piece(config: FurnitureConfig) -> FurniturePiece:
    """Resolve a furniture config; the caller has checked that ``config.kind`` exists."""
    kind = FURNITURE_KINDS[config.kind]
    length, depth, height = tuple(config.size) if config.size else kind.size
    color = tuple(config.color) if config.color else kind.color
    yaw = math.radians(config.yaw_deg)
    x, y = config.xy
    surfaces: list[Surface]
    if kind.style == "shelf":
        boxes, tops = _shelf_boxes(length, depth, height, kind.shelf_boards)
        inner = (length / 2 - 0.02, depth / 2 - 0.01)
        surfaces = [
            Surface(config.name, i, (x, y, top), yaw, inner,
                    (tops[i + 1] - BOARD - top) if i + 1 < len(tops) else math.inf)
            for i, top in enumerate(tops)
        ]
    else:
        if kind.style == "block":
            boxes = [BoxPiece("body", (0.0, 0.0, height / 2), (length, depth, height))]
        else:
            boxes = _leg_boxes(length, depth, height)
        surfaces = [Surface(config.name, 0, (x, y, height), yaw, (length / 2, depth / 2),
                            math.inf)]
    return FurniturePiece(
        name=config.name, kind=config.kind, xy=(x, y), yaw=yaw,
        size=(length, depth, height), color=color, boxes=tuple(boxes),
        surfaces=tuple(surfaces),
    )


def floor_surface(room_size: list[float], margin: float = 0.3) -> Surface:
    """The floor as a surface, kept ``margin`` away from the walls."""
    half = (room_size[0] / 2 - margin, room_size[1] / 2 - margin)
    return Surface("floor", 0, (0.0, 0.0, 0.0), 0.0, half, math.inf)


def rotated_half_extents(extents: np.ndarray, yaw: float) -> tuple[float, float]:
    """Half sizes of the axis-aligned box around an object's footprint turned by ``yaw``."""
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    hx, hy = extents[0] / 2, extents[1] / 2
    return (c * hx + s * hy, s * hx + c * hy)


def build_user_piece(config: FurnitureConfig, geometry) -> FurniturePiece:
    """A user piece (``systems.user_assets.UserPieceGeometry``) as a FurniturePiece."""
    yaw = math.radians(config.yaw_deg)
    x, y = config.xy
    surfaces: tuple[Surface, ...] = ()
    if geometry.surface_half_size is not None:
        surfaces = (Surface(config.name, 0, (x, y, config.surface_height), yaw,
                            geometry.surface_half_size, math.inf),)
    boxes = tuple(BoxPiece(name, center, size) for name, center, size in geometry.boxes)
    return FurniturePiece(
        name=config.name, kind=config.kind, xy=(x, y), yaw=yaw, size=geometry.size,
        color=tuple(config.color) if config.color else (0.7, 0.7, 0.7, 1.0), boxes=boxes,
        surfaces=surfaces, model_file=geometry.model_sdf,
    )
