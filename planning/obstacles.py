"""Obstacles as planners take them: boxes for furniture, voxel columns for perceived clutter.

Furniture comes from the map (or the scene's layout) as boxes; whatever else the camera saw
is a point cloud. Points on known furniture are dropped, the rest is binned into voxels and
each occupied column is extended down to the surface under it (the camera sees tops and
fronts, not the volume beneath) and optionally away from the camera (the hidden back), then
merged into one box per column so that collision queries stay cheap.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError


@dataclass(frozen=True)
class ObstacleBox:
    """An oriented box: ``center`` (world, m), full ``size`` (m), heading ``yaw`` about z."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    yaw: float = 0.0
    name: str = ""

    def rotation(self) -> np.ndarray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    @property
    def half(self) -> np.ndarray:
        return 0.5 * np.asarray(self.size, dtype=float)

    @property
    def top(self) -> float:
        return float(self.center[2] + self.size[2] / 2)

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Mask of the points (N, 3) inside the box grown by ``margin`` on every side."""
        local = (np.asarray(points, dtype=float) - np.asarray(self.center)) @ self.rotation()
        return np.all(np.abs(local) <= self.half + margin, axis=1)

    def contains_xy(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Mask of points (N, 2) inside the box's footprint grown by ``margin``."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        d = np.asarray(xy, dtype=float) - np.asarray(self.center[:2])
        u = d[:, 0] * c + d[:, 1] * s
        v = -d[:, 0] * s + d[:, 1] * c
        return (np.abs(u) <= self.half[0] + margin) & (np.abs(v) <= self.half[1] + margin)


def points_in_box(points: np.ndarray, center: np.ndarray, rotation: np.ndarray,
                  half: np.ndarray) -> np.ndarray:
    """Mask of points inside an oriented box (rotation's columns are the box axes)."""
    local = (points - center) @ rotation
    return np.all(np.abs(local) <= half, axis=1)


def boxes_overlap(c1: np.ndarray, R1: np.ndarray, h1: np.ndarray,
                  c2: np.ndarray, R2: np.ndarray, h2: np.ndarray, margin: float = 0.0) -> bool:
    """Whether two oriented boxes intersect (separating-axis test, 15 axes).

    ``margin`` grows the second box on every side, which is what a clearance check needs.
    """
    h2 = h2 + margin
    R = R1.T @ R2
    t = R1.T @ (c2 - c1)
    absR = np.abs(R) + 1e-9
    for i in range(3):
        if abs(t[i]) > h1[i] + absR[i] @ h2:
            return False
    for j in range(3):
        if abs(t @ R[:, j]) > h1 @ absR[:, j] + h2[j]:
            return False
    for i in range(3):
        for j in range(3):
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            ra = h1[i1] * absR[i2, j] + h1[i2] * absR[i1, j]
            rb = h2[j1] * absR[i, j2] + h2[j2] * absR[i, j1]
            if abs(t[i2] * R[i1, j] - t[i1] * R[i2, j]) > ra + rb:
                return False
    return True


def inside_known(points: np.ndarray, known: Sequence[ObstacleBox], margin: float) -> np.ndarray:
    """Mask of the points inside some known box grown by ``margin``."""
    inside = np.zeros(len(points), dtype=bool)
    for box in known:
        inside |= box.contains(points, margin)
    return inside


def drop_known(points: np.ndarray, known: Sequence[ObstacleBox], margin: float) -> np.ndarray:
    """The points not inside any known box grown by ``margin``."""
    return points[~inside_known(points, known, margin)]


def support_height(xy: np.ndarray, z: np.ndarray, known: Sequence[ObstacleBox],
                   floor: float = 0.0) -> np.ndarray:
    """For each (x, y) at height z, the highest known top below it (or the floor)."""
    result = np.full(len(xy), floor, dtype=float)
    for box in known:
        inside = box.contains_xy(xy) & (box.top <= z + 1e-6)
        result[inside] = np.maximum(result[inside], box.top)
    return result


def cloud_to_boxes(
    points: np.ndarray,
    voxel_size: float = 0.02,
    *,
    known: Sequence[ObstacleBox] = (),
    known_margin: float = 0.015,
    fill_down: bool = True,
    viewpoint: np.ndarray | None = None,
    shadow_depth: float = 0.0,
    floor: float = 0.0,
    merge_tolerance: float | None = None,
    clear_of: np.ndarray | None = None,
    name: str = "voxels",
) -> list[ObstacleBox]:
    """Occupied voxel columns of a world-frame cloud, as axis-aligned boxes.

    Points within ``known_margin`` of a known box are the box itself and are dropped.
    ``shadow_depth`` > 0 (with ``viewpoint``) also fills that far behind every voxel along
    the camera ray; ``fill_down`` extends each column to the known surface (or ``floor``)
    beneath it. Neighbouring columns whose ends differ by at most ``merge_tolerance``
    (default: one voxel) merge into one box. Voxels whose centres lie within half a voxel
    of the convex hull of ``clear_of`` (another object's points, seen in the same view)
    are left out: that space is the object's, and a neighbour's shadow or its coarse voxels
    there made the object's own hull collide where it stood.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if known:
        pts = drop_known(pts, known, known_margin)
    if len(pts) == 0:
        return []
    v = float(voxel_size)
    if merge_tolerance is None:
        merge_tolerance = v
    keys = np.unique(np.floor(pts / v).astype(np.int64), axis=0)
    if shadow_depth > 0 and viewpoint is not None:
        centers = (keys + 0.5) * v
        rays = centers - np.asarray(viewpoint, dtype=float)
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        steps = np.arange(1, int(np.ceil(shadow_depth / (0.5 * v))) + 1) * 0.5 * v
        extra = centers[None, :, :] + steps[:, None, None] * rays[None, :, :]
        extra = extra.reshape(-1, 3)
        if known:
            extra = drop_known(extra, known, 0.0)
        keys = np.unique(np.vstack([keys, np.floor(extra / v).astype(np.int64)]), axis=0)
    if clear_of is not None and len(keys):
        inside = within_hull((keys + 0.5) * v, clear_of, 0.5 * v)
        if inside is not None:
            keys = keys[~inside]
        if len(keys) == 0:
            return []
    columns: dict[tuple[int, int], list[int]] = {}
    for i, j, k in keys:
        entry = columns.setdefault((int(i), int(j)), [int(k), int(k)])
        entry[0] = min(entry[0], int(k))
        entry[1] = max(entry[1], int(k))
    ij = np.array(list(columns.keys()), dtype=np.int64)
    bounds = np.array(list(columns.values()), dtype=float)
    xy = (ij + 0.5) * v
    z_low = bounds[:, 0] * v
    z_high = (bounds[:, 1] + 1) * v
    if fill_down:
        z_low = np.minimum(z_low, support_height(xy, z_low, known, floor))
    boxes = []
    for n, (i0, i1, j0, j1, lo, hi) in enumerate(_merge_columns(ij, z_low, z_high,
                                                                merge_tolerance)):
        boxes.append(ObstacleBox((0.5 * (i0 + i1 + 1) * v, 0.5 * (j0 + j1 + 1) * v,
                                  0.5 * (lo + hi)),
                                 ((i1 - i0 + 1) * v, (j1 - j0 + 1) * v, max(hi - lo, 1e-3)),
                                 0.0, f"{name}_{n}"))
    return boxes


def within_hull(points: np.ndarray, hull_points: np.ndarray, margin: float
                ) -> np.ndarray | None:
    """Per point, whether it lies inside the convex hull of ``hull_points`` grown by
    ``margin`` (by its facet planes); None where those points span no volume."""
    try:
        hull = ConvexHull(np.asarray(hull_points, dtype=float).reshape(-1, 3))
    except (QhullError, ValueError):
        return None
    signed = points @ hull.equations[:, :3].T + hull.equations[:, 3]  # |n| = 1, <= 0 inside
    return np.max(signed, axis=1) <= margin


def _merge_columns(ij: np.ndarray, z_low: np.ndarray, z_high: np.ndarray,
                   tolerance: float) -> list[tuple[int, int, int, int, float, float]]:
    """Greedy merge of neighbouring columns whose bottoms and tops differ by at most
    ``tolerance`` into rectangles (i0, i1, j0, j1, z_low, z_high), keeping the union's
    extremes: fewer, slightly larger boxes, never smaller ones."""
    rows: dict[int, list[tuple[int, float, float]]] = {}
    for (i, j), lo, hi in zip(ij, z_low, z_high):
        rows.setdefault(int(j), []).append((int(i), float(lo), float(hi)))
    runs: dict[int, list[list]] = {}  # per row: [i0, i1, lo, hi] along x
    for j, cells in rows.items():
        cells.sort()
        current = None
        for i, lo, hi in cells:
            if (current is not None and i == current[1] + 1
                    and abs(lo - current[2]) <= tolerance and abs(hi - current[3]) <= tolerance):
                current[1] = i
                current[2], current[3] = min(current[2], lo), max(current[3], hi)
            else:
                current = [i, i, lo, hi]
                runs.setdefault(j, []).append(current)
    merged: list[list] = []
    open_runs: dict[tuple[int, int], list] = {}  # (i0, i1) -> rectangle growing along y
    for j in sorted(runs):
        still_open = {}
        for i0, i1, lo, hi in runs[j]:
            rect = open_runs.get((i0, i1))
            if (rect is not None and rect[3] == j - 1 and abs(lo - rect[4]) <= tolerance
                    and abs(hi - rect[5]) <= tolerance):
                rect[3] = j
                rect[4], rect[5] = min(rect[4], lo), max(rect[5], hi)
            else:
                rect = [i0, i1, j, j, lo, hi]
                merged.append(rect)
            still_open[(i0, i1)] = rect
        open_runs = still_open
    return [tuple(r) for r in merged]


@dataclass(frozen=True)
class DepthView:
    """One depth image and where it was taken: which space the camera saw to be empty.

    A point is *seen free* when it lies in front of the surface its pixel saw (nearer the
    camera by more than ``tolerance``); a point behind a seen surface, or outside the image,
    is unknown. Planners treat unknown space near objects as occupied: the camera sees the
    front of a bowl's rim, not the inside just behind it.
    """

    depth: np.ndarray  # (H, W) metres along the optical axis, inf = no return
    fx: float
    fy: float
    cx: float
    cy: float
    X_WC: np.ndarray  # 4x4 world pose of the optical frame (x right, y down, z forward)
    tolerance: float = 0.004

    def unknown_above(self, surface: ObstacleBox, height: float, step: float = 0.02,
                      keep_out: tuple[np.ndarray, float] | None = None,
                      within: tuple[np.ndarray, float] | None = None) -> np.ndarray:
        """Grid points (N, 3) over ``surface`` (up to ``height`` above its top) that this
        view did not see to be free: outside the image, behind a seen surface (hidden by
        an object or by the robot's own arm) or inside one. Planners take such space as
        occupied. ``keep_out`` = (xy, radius) leaves out a disc (the target, whose hidden
        parts the grasp planner models itself); ``within`` = (xy, radius) keeps only a disc
        (over the floor, the whole surface is millions of points, nearly all out of view)."""
        hx, hy = surface.half[0], surface.half[1]
        c, s = np.cos(surface.yaw), np.sin(surface.yaw)
        us = np.arange(-hx + step / 2, hx, step)
        vs = np.arange(-hy + step / 2, hy, step)
        if within is not None:  # the same lattice, only its part round the disc
            d = np.asarray(within[0], dtype=float)[:2] - np.asarray(surface.center[:2], float)
            cu, cv, r = c * d[0] + s * d[1], -s * d[0] + c * d[1], float(within[1])
            us = us[np.abs(us - cu) <= r + step]
            vs = vs[np.abs(vs - cv) <= r + step]
        zs = surface.top + np.arange(step / 2, height, step)
        gu, gv, gz = np.meshgrid(us, vs, zs, indexing="ij")
        points = np.column_stack([surface.center[0] + c * gu.ravel() - s * gv.ravel(),
                                  surface.center[1] + s * gu.ravel() + c * gv.ravel(),
                                  gz.ravel()])
        if within is not None:
            points = points[np.linalg.norm(points[:, :2] - np.asarray(within[0])[:2], axis=1)
                            <= within[1]]
        if keep_out is not None:
            centre, radius = keep_out
            points = points[np.linalg.norm(points[:, :2] - np.asarray(centre)[:2], axis=1)
                            > radius]
        return points[self.unknown(points)]

    def unknown(self, points_W: np.ndarray) -> np.ndarray:
        """Mask of points (N, 3) the camera did not see to be free."""
        X = np.asarray(self.X_WC, dtype=float)
        p = (np.asarray(points_W, dtype=float) - X[:3, 3]) @ X[:3, :3]
        z = p[:, 2]
        h, w = self.depth.shape
        with np.errstate(divide="ignore", invalid="ignore"):
            col = np.round(p[:, 0] * self.fx / z + self.cx).astype(np.int64)
            row = np.round(p[:, 1] * self.fy / z + self.cy).astype(np.int64)
        inside = (z > 0) & (col >= 0) & (col < w) & (row >= 0) & (row < h)
        result = np.ones(len(p), dtype=bool)
        seen = self.depth[row[inside], col[inside]]
        seen = np.where(np.isfinite(seen), seen, np.inf)
        result[inside] = z[inside] > seen - self.tolerance
        return result

