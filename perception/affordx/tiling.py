"""Sliced inference: the frame and overlapping tiles of it, each at the network's resolution.

The network sees 320 x 240, so an object 30 px wide in the robot's 640 x 480 head frame is
one or two stride-16 tokens and its dense proposals miss it (20 % of the room views' objects
are covered at IoU 0.5, most of the rest under 32 x 32 px). A tile of half the frame's side
reaches the network at nearly the frame's own pixels: an object looks as big as in SimAff's
closer tabletop views. The whole frame is seen too, for objects larger than a tile.

Detections of a tile that touch one of its inner edges (a side shared with another tile) are
dropped: the overlap between tiles is wider than the objects that matter, so such an object
appears whole in a neighbour or in the whole frame. The rest are merged by non-maximum
suppression on mask IoU, the higher score kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from perception.affordance import Detection
from perception.affordx.boxes import pairwise_iou

EDGE_PX = 2.0  # a box this close to a tile's inner edge is cut by it


@dataclass(frozen=True)
class Tile:
    """A window of the frame (pixels, x1 / y1 exclusive) and which of its sides are inner."""

    x0: int
    y0: int
    x1: int
    y1: int
    inner: tuple[bool, bool, bool, bool]  # left, top, right, bottom


def tile_windows(height: int, width: int, tiles: int, overlap: float = 0.25) -> list[Tile]:
    """``tiles`` x ``tiles`` windows covering the frame, neighbours sharing ``overlap`` of a
    tile's side."""
    if tiles < 1:
        raise ValueError(f"tiles must be at least 1, got {tiles}")
    if not 0.0 <= overlap < 1.0:
        raise ValueError(f"tile overlap must be within [0, 1), got {overlap}")

    def spans(size: int) -> list[tuple[int, int]]:
        if tiles == 1:
            return [(0, size)]
        side = size / (tiles - (tiles - 1) * overlap)
        step = side * (1.0 - overlap)
        return [(int(round(k * step)), min(size, int(round(k * step + side)))) for k in range(tiles)]

    result = []
    for row, (y0, y1) in enumerate(spans(height)):
        for col, (x0, x1) in enumerate(spans(width)):
            result.append(Tile(x0, y0, x1, y1, (col > 0, row > 0, col < tiles - 1, row < tiles - 1)))
    return result


def cut_by_inner_edge(detection: Detection, tile: Tile) -> bool:
    """Whether a tile's detection (in tile pixels) touches a side shared with another tile."""
    x0, y0, x1, y1 = detection.box
    left, top, right, bottom = tile.inner
    w, h = tile.x1 - tile.x0, tile.y1 - tile.y0
    return ((left and x0 <= EDGE_PX) or (top and y0 <= EDGE_PX)
            or (right and x1 >= w - EDGE_PX) or (bottom and y1 >= h - EDGE_PX))


def to_frame(detection: Detection, tile: Tile, height: int, width: int) -> Detection:
    """A tile's detection in the whole frame's pixels."""
    mask = np.zeros((height, width), bool)
    mask[tile.y0:tile.y1, tile.x0:tile.x1] = detection.mask
    x0, y0, x1, y1 = detection.box
    box = (x0 + tile.x0, y0 + tile.y0, x1 + tile.x0, y1 + tile.y0)
    return Detection(box, mask, detection.score, detection.category, detection.label_id,
                     {**detection.extras, "tile": (tile.x0, tile.y0, tile.x1, tile.y1)})


def merge(detections: list[Detection], iou: float = 0.5) -> list[Detection]:
    """Greedy non-maximum suppression on mask IoU (box IoU where a mask is empty); ranked."""
    ranked = sorted(detections, key=lambda d: -d.score)
    if not ranked:
        return []
    boxes = torch.tensor([d.box for d in ranked], dtype=torch.float64)
    box_ious = pairwise_iou(boxes, boxes)[0].numpy()
    kept: list[int] = []
    areas: list[int] = []
    for index, detection in enumerate(ranked):
        area = int(detection.mask.sum())
        duplicate = False
        for other_index, other_area in zip(kept, areas):
            other = ranked[other_index]
            box_overlap = float(box_ious[index, other_index])
            if box_overlap == 0.0:
                continue  # disjoint boxes: masks cannot overlap
            if area and other_area:
                inter = _mask_intersection(detection, other)
                overlap = inter / (area + other_area - inter)
            else:
                overlap = box_overlap
            if overlap >= iou:
                duplicate = True
                break
        if not duplicate:
            kept.append(index)
            areas.append(area)
    return [ranked[i] for i in kept]


def _mask_intersection(a: Detection, b: Detection) -> int:
    """Pixels both masks cover, counted inside the boxes' overlap only (masks stay within
    their boxes, give or take a pixel of rounding)."""
    height, width = a.mask.shape
    x0 = max(0, int(np.floor(max(a.box[0], b.box[0]))) - 1)
    y0 = max(0, int(np.floor(max(a.box[1], b.box[1]))) - 1)
    x1 = min(width, int(np.ceil(min(a.box[2], b.box[2]))) + 1)
    y1 = min(height, int(np.ceil(min(a.box[3], b.box[3]))) + 1)
    if x1 <= x0 or y1 <= y0:
        return 0
    return int(np.logical_and(a.mask[y0:y1, x0:x1], b.mask[y0:y1, x0:x1]).sum())

