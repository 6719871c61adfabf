"""Rigid registration of two clouds (open3d point-to-plane ICP), with overlap and residual.

Loop closures need more than a transform: ``fitness`` (the fraction of source points that
found a target point within the correspondence distance) says how much the clouds overlap,
and ``rmse`` how well the overlapping parts agree; together they verify a loop candidate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Alignment:
    """The pose of the source cloud's frame in the target cloud's frame (4x4), and its quality."""

    transform: np.ndarray
    fitness: float
    rmse: float


@dataclass(frozen=True)
class RegistrationCloud:
    """A cloud prepared for point-to-plane ICP: voxel-downsampled points and their normals.

    Normals are estimated once per keyframe; a submap of several keyframes is built by
    moving their points and normals (:meth:`transformed`, :func:`merge`), not re-estimated.
    """

    points: np.ndarray
    normals: np.ndarray

    @staticmethod
    def from_points(points: np.ndarray, voxel_size: float) -> "RegistrationCloud":
        import open3d as o3d

        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(
            np.asarray(points, dtype=np.float64)))
        if voxel_size > 0:
            cloud = cloud.voxel_down_sample(voxel_size)
        cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=3.0 * voxel_size,
                                                                    max_nn=30))
        return RegistrationCloud(np.asarray(cloud.points), np.asarray(cloud.normals))

    def __len__(self) -> int:
        return len(self.points)

    def transformed(self, X: np.ndarray) -> "RegistrationCloud":
        R, t = X[:3, :3], X[:3, 3]
        return RegistrationCloud(self.points @ R.T + t, self.normals @ R.T)

    def _open3d(self):
        import open3d as o3d

        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(self.points))
        cloud.normals = o3d.utility.Vector3dVector(self.normals)
        return cloud


def merge(clouds: list[RegistrationCloud]) -> RegistrationCloud:
    return RegistrationCloud(np.concatenate([c.points for c in clouds]),
                             np.concatenate([c.normals for c in clouds]))


def align(source: RegistrationCloud, target: RegistrationCloud, initial: np.ndarray,
          distances: tuple[float, ...] = (0.15, 0.05), iterations: int = 15) -> Alignment:
    """Point-to-plane ICP from ``initial``, coarse to fine over the correspondence ``distances``.

    Fitness and RMSE are those of the last (finest) stage.
    """
    import open3d as o3d

    registration = o3d.pipelines.registration
    src, dst = source._open3d(), target._open3d()
    transform = np.asarray(initial, dtype=np.float64)
    result = None
    for distance in distances:
        result = registration.registration_icp(
            src, dst, distance, transform,
            registration.TransformationEstimationPointToPlane(),
            registration.ICPConvergenceCriteria(max_iteration=iterations),
        )
        transform = np.asarray(result.transformation)
    assert result is not None, "at least one correspondence distance is needed"
    return Alignment(transform.copy(), float(result.fitness), float(result.inlier_rmse))
