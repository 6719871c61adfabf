"""Depth images to point clouds, and the few cloud operations every consumer needs.

Plain numpy in and out (open3d only for voxel downsampling and normals), so that mapping,
grasp planning and datasets share one deprojection and one convention: the camera's optical
frame C has x right, y down, z forward, and a depth pixel holds the z coordinate in metres
(inf or 0 = no return), as Drake's depth images do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of an image of ``width`` x ``height`` pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, factor: float) -> "CameraIntrinsics":
        """Intrinsics of the same camera rendering at ``factor`` times the resolution."""
        return CameraIntrinsics(
            int(round(self.width * factor)), int(round(self.height * factor)),
            self.fx * factor, self.fy * factor,
            (self.cx + 0.5) * factor - 0.5, (self.cy + 0.5) * factor - 0.5,
        )


@dataclass
class PointCloud:
    """Points (N, 3) in some frame, with optional colours (N, 3) uint8 and source pixels.

    ``pixels`` (N, 2) holds the (row, column) each point came from, so that an image mask
    (a detection) can select points after deprojection.
    """

    points: np.ndarray
    colors: np.ndarray | None = None
    pixels: np.ndarray | None = None

    def __len__(self) -> int:
        return int(self.points.shape[0])

    def select(self, keep: np.ndarray) -> "PointCloud":
        return PointCloud(
            self.points[keep],
            None if self.colors is None else self.colors[keep],
            None if self.pixels is None else self.pixels[keep],
        )

    def as_image(self, height: int, width: int) -> np.ndarray:
        """H x W x 3: each point at the pixel it came from, NaN at pixels without one (the
        organised form that per-pixel neighbourhood work, such as mask growing, needs)."""
        if self.pixels is None:
            raise ValueError("the cloud has no source pixels; deproject it with depth_to_cloud")
        image = np.full((height, width, 3), np.nan)
        image[self.pixels[:, 0], self.pixels[:, 1]] = self.points
        return image

    def transformed(self, X_AB: np.ndarray) -> "PointCloud":
        """The cloud expressed in frame A, given the 4x4 pose of its frame B in A."""
        return PointCloud(transform_points(X_AB, self.points), self.colors, self.pixels)


def depth_to_cloud(
    depth: np.ndarray,
    intrinsics: CameraIntrinsics,
    *,
    rgb: np.ndarray | None = None,
    min_range: float = 0.1,
    max_range: float = 5.0,
    stride: int = 1,
) -> PointCloud:
    """Deproject a depth image into the camera's optical frame.

    Pixels without a return, nearer than ``min_range`` or farther than ``max_range`` (along
    z) are dropped; ``stride`` > 1 takes every n-th row and column for speed.
    """
    if depth.shape != (intrinsics.height, intrinsics.width):
        raise ValueError(f"depth image is {depth.shape[1]}x{depth.shape[0]}, intrinsics say "
                         f"{intrinsics.width}x{intrinsics.height}")
    rows = np.arange(0, intrinsics.height, stride)
    cols = np.arange(0, intrinsics.width, stride)
    z = depth[np.ix_(rows, cols)].astype(np.float64)
    valid = np.isfinite(z) & (z >= min_range) & (z <= max_range)
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    rr, cc, z = rr[valid], cc[valid], z[valid]
    x = (cc - intrinsics.cx) * z / intrinsics.fx
    y = (rr - intrinsics.cy) * z / intrinsics.fy
    points = np.column_stack([x, y, z])
    pixels = np.column_stack([rr, cc]).astype(np.int32)
    colors = None if rgb is None else np.ascontiguousarray(rgb[rr, cc, :3]).astype(np.uint8)
    return PointCloud(points, colors, pixels)


def transform_points(X_AB: np.ndarray, points_B: np.ndarray) -> np.ndarray:
    """Points given in frame B, expressed in frame A (X_AB a 4x4 homogeneous transform)."""
    X = np.asarray(X_AB, dtype=np.float64)
    return points_B @ X[:3, :3].T + X[:3, 3]


def split_by_mask(cloud: PointCloud, mask: np.ndarray) -> tuple[PointCloud, PointCloud]:
    """(object, scene): points whose source pixel is inside / outside an image mask."""
    if cloud.pixels is None:
        raise ValueError("the cloud has no source pixels; deproject it with depth_to_cloud")
    inside = mask[cloud.pixels[:, 0], cloud.pixels[:, 1]].astype(bool)
    return cloud.select(inside), cloud.select(~inside)


def voxel_downsample(cloud: PointCloud, voxel_size: float) -> PointCloud:
    """One point (the centroid, with the mean colour) per occupied voxel; pixels are dropped."""
    import open3d as o3d

    if voxel_size <= 0 or len(cloud) == 0:
        return cloud
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points))
    if cloud.colors is not None:
        pcd.colors = o3d.utility.Vector3dVector(cloud.colors.astype(np.float64) / 255.0)
    down = pcd.voxel_down_sample(voxel_size)
    colors = None
    if cloud.colors is not None:
        colors = np.clip(np.asarray(down.colors) * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return PointCloud(np.asarray(down.points), colors, None)


def local_spreads(points: np.ndarray, radius: float, max_nn: int = 60
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Per point, the standard deviations (N, 3), ascending, of its neighbourhood along the
    principal axes, and those axes (N, 3, 3), one per column: the first is the normal of a
    sheet, the last the direction of a rod."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=np.float64)))
    pcd.estimate_covariances(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    variances, axes = np.linalg.eigh(np.asarray(pcd.covariances))
    return np.sqrt(np.clip(variances, 0.0, None)), axes


def estimate_normals(points: np.ndarray, radius: float, max_nn: int = 30,
                     viewpoint: np.ndarray | None = None) -> np.ndarray:
    """Unit normals (N, 3) by local PCA; oriented towards ``viewpoint`` when given."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=np.float64)))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    if viewpoint is not None:
        pcd.orient_normals_towards_camera_location(np.asarray(viewpoint, dtype=np.float64))
    return np.asarray(pcd.normals)
