"""KISS-ICP point-cloud odometry, configured for indoor RGB-D ranges.

KISS-ICP (Vizzo et al. 2023) registers each scan against a local voxel-hash map with a
constant-velocity prior and an adaptive correspondence threshold. Its defaults are tuned for
outdoor LiDAR, so for a depth camera in a room (kiss-icp 1.3):

- ``mapping.voxel_size`` must be set (a bare ``KISSConfig()`` leaves it None): ~5 cm.
- ``data.max_range`` also sets how far from the robot the local map keeps points and scales
  the adaptive threshold's rotation term: use the room's size, not LiDAR's 100 m.
- The adaptive threshold starts at ``initial_threshold`` (2 m by default: a 6 m
  correspondence distance indoors) and only adapts after ``min_motion_th`` of motion; both
  are set for slow indoor motion.
- A depth camera is a global shutter: no deskewing.

Scans are given in the robot's base frame, so the odometry's pose is the base's pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.mapping.se2 import from_transform, to_transform


@dataclass(frozen=True)
class KissSettings:
    """The KISS-ICP settings that matter indoors (see the module docstring)."""

    voxel_size: float = 0.08
    map_radius: float = 8.0  # points farther from the robot leave the local map
    max_points_per_voxel: int = 5
    initial_threshold: float = 0.1
    min_motion: float = 0.02
    fixed_threshold: float | None = None
    max_iterations: int = 15
    threads: int = 1
    # Hold the estimate on the floor (z, roll, pitch = 0) when registering with a motion
    # prior: the base cannot leave the floor, and scans without floor points (see
    # SceneMapper) would otherwise leave those directions to drift.
    planar: bool = True


class KissOdometry:
    """Frame-to-map odometry; ``register`` returns the base pose (4x4) in the start frame."""

    def __init__(self, settings: KissSettings = KissSettings()):
        from kiss_icp.config import KISSConfig
        from kiss_icp.kiss_icp import KissICP

        config = KISSConfig()
        config.mapping.voxel_size = settings.voxel_size
        config.mapping.max_points_per_voxel = settings.max_points_per_voxel
        config.data.max_range = settings.map_radius
        config.data.min_range = 0.0
        config.data.deskew = False
        config.adaptive_threshold.initial_threshold = settings.initial_threshold
        config.adaptive_threshold.min_motion_th = settings.min_motion
        config.adaptive_threshold.fixed_threshold = settings.fixed_threshold
        config.registration.max_num_iterations = settings.max_iterations
        config.registration.max_num_threads = settings.threads
        self.settings = settings
        self._icp = KissICP(config)
        self.frames = 0

    def register(self, points: np.ndarray, motion_prior: np.ndarray | None = None) -> np.ndarray:
        """Register one scan (N x 3, base frame); returns the new 4x4 base pose.

        ``motion_prior`` is the motion since the last scan (4x4, in the last scan's frame)
        from another sensor, such as wheel odometry; without it KISS-ICP extrapolates its
        last motion (constant velocity), which is what it does on its own.
        """
        points = np.ascontiguousarray(points, dtype=np.float64)
        if len(points) == 0:
            raise ValueError("cannot register an empty scan")
        icp = self._icp
        if motion_prior is None:
            icp.register_frame(points, np.zeros(len(points)))
        else:  # KissICP.register_frame with our prediction in place of constant velocity
            source, frame = icp.voxelize(points)
            sigma = icp.adaptive_threshold.get_threshold()
            guess = icp.last_pose @ np.asarray(motion_prior, dtype=np.float64)
            pose = icp.registration.align_points_to_map(
                points=source, voxel_map=icp.local_map, initial_guess=guess,
                max_correspondance_distance=3.0 * sigma, kernel=sigma)
            if self.settings.planar:
                pose = to_transform(from_transform(pose))
            icp.adaptive_threshold.update_model_deviation(np.linalg.inv(guess) @ pose)
            icp.local_map.update(frame, pose)
            icp.last_delta = np.linalg.inv(icp.last_pose) @ pose
            icp.last_pose = pose
        self.frames += 1
        return self.pose

    @property
    def pose(self) -> np.ndarray:
        return np.array(self._icp.last_pose, copy=True)

    def local_map(self) -> np.ndarray:
        """The points of KISS-ICP's local map (odometry frame)."""
        return self._icp.local_map.point_cloud()
