"""The static world as planners take it: furniture and room boxes, surfaces, goal regions.

With ``GroundTruthMapping`` (the default) the executor plans on the scene's own geometry:
each furniture box and the room's walls as :class:`~planning.obstacles.ObstacleBox`, and the
occupancy grid rasterised from them. The goal region of a sub-task is the top of the goal
furniture, so "placed" means resting on that top, inside its edges.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from planning.navigation import BasePlanner, Footprint, OccupancyGrid
from planning.obstacles import ObstacleBox, cloud_to_boxes
from systems.furniture import FurniturePiece
from systems.layout import Layout
from systems.scenario import RoomConfig


def piece_boxes(piece: FurniturePiece) -> list[ObstacleBox]:
    """A furniture piece's boxes in the world, named ``<piece>_<box>``."""
    c, s = math.cos(piece.yaw), math.sin(piece.yaw)
    boxes = []
    for box in piece.boxes:
        x, y, z = box.center
        boxes.append(ObstacleBox((piece.xy[0] + c * x - s * y, piece.xy[1] + s * x + c * y, z),
                                 box.size, piece.yaw, f"{piece.name}_{box.name}"))
    return boxes


def furniture_boxes(layout: Layout) -> list[ObstacleBox]:
    return [box for piece in layout.furniture for box in piece_boxes(piece)]


FLOOR_APRON = 1.0  # m the floor reaches beyond the walls' outer faces
FLOOR_DEPTH = 0.5  # m, the floor's thickness (its top is z = 0)


def floor_box(room: RoomConfig) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Centre and size of the floor slab: wider than the room and deep, so that nothing
    pushed through a wall or the floor's edge leaves the world (see ``station.add_room``)."""
    sx, sy = room.size
    t = room.wall_thickness
    return ((0.0, 0.0, -FLOOR_DEPTH / 2),
            (sx + 2 * (t + FLOOR_APRON), sy + 2 * (t + FLOOR_APRON), FLOOR_DEPTH))


def room_boxes(room: RoomConfig) -> list[ObstacleBox]:
    """Floor and walls, as the station builds them."""
    sx, sy = room.size
    t, h = room.wall_thickness, room.wall_height
    return [ObstacleBox(*floor_box(room), 0.0, "floor"),
            ObstacleBox(((sx + t) / 2, 0.0, h / 2), (t, sy + 2 * t, h), 0.0, "wall_east"),
            ObstacleBox((-(sx + t) / 2, 0.0, h / 2), (t, sy + 2 * t, h), 0.0, "wall_west"),
            ObstacleBox((0.0, (sy + t) / 2, h / 2), (sx, t, h), 0.0, "wall_north"),
            ObstacleBox((0.0, -(sy + t) / 2, h / 2), (sx, t, h), 0.0, "wall_south")]


def occupancy_from_geometry(boxes: list[ObstacleBox], room: RoomConfig,
                            resolution: float = 0.05, min_height: float = 0.02
                            ) -> OccupancyGrid:
    """The room's occupancy grid; ``min_height`` > 0 leaves out what is lower (a grid for a
    part of the robot that passes over table tops)."""
    sx, sy = room.size
    t = room.wall_thickness
    return OccupancyGrid.from_boxes(boxes, (-sx / 2 - t, -sy / 2 - t, sx / 2 + t, sy / 2 + t),
                                    resolution, min_height=min_height)


def seen_above(points: np.ndarray, min_height: float, clear: ObstacleBox,
               known: Sequence[ObstacleBox] = (), resolution: float = 0.05) -> list[ObstacleBox]:
    """Columns of seen points higher than ``min_height``, outside ``clear``: what the
    raised arm and carried object must go round (furniture boxes know nothing of a 28 cm
    candle on the table the object was lifted from; a carried phone's wrist swept it off,
    build_workspace seed 17). ``clear`` is where the raised parts stand already (the
    lift that got them there was planned against the same view). Points on ``known`` boxes
    (furniture, walls) are those boxes, already on the grid, and are left out: their voxels
    reached a cell past a wall's face."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[pts[:, 2] > min_height]
    pts = pts[~clear.contains(pts)]
    return cloud_to_boxes(pts, resolution, known=known, fill_down=False, name="seen_above")


class CarryPlanner(BasePlanner):
    """Base planning while an object is carried out in front, above the furniture tops.

    The base (and any arm part below the carried object's bottom) must clear everything on
    the full grid; the raised part (arm and object) only what stands higher than that
    bottom, so the robot can drive up to a desk with the object held over its top."""

    def __init__(self, grid: OccupancyGrid, base: Footprint, high_grid: OccupancyGrid,
                 raised: Footprint):
        super().__init__(grid, base)
        self.raised = BasePlanner(high_grid, raised)
        self.blocked = self.blocked | self.raised.blocked
        self._any_free = ~np.all(self.blocked, axis=0)

    def pose_free(self, pose) -> bool:
        return super().pose_free(pose) and self.raised.pose_free(pose)


def surface_box(surface, name: str = "") -> ObstacleBox:
    """A surface as a thin box whose top is the surface: its full rectangle, 3 cm deep."""
    return ObstacleBox(tuple(np.asarray(surface.center) - [0.0, 0.0, 0.015]),
                       (2 * surface.half_size[0], 2 * surface.half_size[1], 0.03), surface.yaw,
                       name or f"{surface.furniture}_{surface.level}")


def top_box(piece: FurniturePiece) -> ObstacleBox:
    """The piece's top surface as a thin box: the highest surface, its full rectangle."""
    return surface_box(piece.surfaces[-1], f"{piece.name}_top")


def surface_under(boxes: list[ObstacleBox], xyz: np.ndarray, below: float = 0.25,
                  floor: bool = False) -> ObstacleBox | None:
    """The highest box top within ``below`` under a point whose footprint holds it; the
    floor counts only with ``floor`` (an object that fell off a table is picked up there)."""
    best = None
    for box in boxes:
        if box.name == "floor" and not floor:
            continue
        if not box.contains_xy(np.asarray(xyz)[None, :2])[0]:
            continue
        if xyz[2] - below <= box.top <= xyz[2] + 0.02 and (best is None or box.top > best.top):
            best = box
    return best


def inside_region(region: ObstacleBox, xyz: np.ndarray, height: float = 0.06,
                  margin: float = 0.0) -> bool:
    """Whether a point (an object's bottom) lies over ``region``'s top, within ``height``."""
    over = bool(region.contains_xy(np.asarray(xyz)[None, :2], margin=-margin)[0])
    return over and abs(float(xyz[2]) - region.top) <= height
