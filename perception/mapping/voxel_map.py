"""The global map: every keyframe's cloud placed at its optimised pose.

Keyframe clouds are kept in the base frame, so that after a loop closure moves the poses the
map is rebuilt from them rather than patched: one point (mean position and colour) per
voxel for display and export, and all points (one per half voxel per keyframe) for the
occupancy grid, where the number of observations above a cell is the evidence.
"""

from __future__ import annotations

import numpy as np

from perception.mapping.occupancy import OccupancyGrid, grid_from_points
from perception.mapping.se2 import to_transform
from perception.pointcloud import PointCloud, transform_points, voxel_downsample


class VoxelMap:
    """Keyframe clouds and the world map they make at given poses."""

    def __init__(self, voxel_size: float):
        self.voxel_size = voxel_size
        self._clouds: dict[int, PointCloud] = {}

    def __len__(self) -> int:
        return len(self._clouds)

    def add(self, key: int, cloud_B: PointCloud) -> None:
        """Keep a keyframe's cloud (base frame), thinned to half the map's voxel size."""
        self._clouds[key] = voxel_downsample(cloud_B, self.voxel_size / 2)

    def points(self, poses: np.ndarray) -> PointCloud:
        """All kept points in the world frame, keyframe ``k`` placed at ``poses[k]``."""
        parts, colors = [], []
        for key, cloud in self._clouds.items():
            parts.append(transform_points(to_transform(poses[key]), cloud.points))
            if cloud.colors is not None:
                colors.append(cloud.colors)
        if not parts:
            return PointCloud(np.zeros((0, 3)))
        return PointCloud(np.concatenate(parts),
                          np.concatenate(colors) if len(colors) == len(parts) else None)

    def cloud(self, poses: np.ndarray) -> PointCloud:
        """The map: one point per voxel, with mean colour."""
        return voxel_downsample(self.points(poses), self.voxel_size)

    def occupancy(self, poses: np.ndarray, bounds: tuple[float, float, float, float],
                  resolution: float, obstacle_heights: tuple[float, float],
                  min_hits: int = 3) -> OccupancyGrid:
        return grid_from_points(self.points(poses).points, bounds, resolution,
                                obstacle_heights, min_hits=min_hits)


def write_ply(path, cloud: PointCloud) -> None:
    """Binary PLY with colours when the cloud has them."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points))
    if cloud.colors is not None:
        pcd.colors = o3d.utility.Vector3dVector(cloud.colors.astype(np.float64) / 255.0)
    if not o3d.io.write_point_cloud(str(path), pcd, write_ascii=False):
        raise OSError(f"could not write {path}")
