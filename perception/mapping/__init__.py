"""Scene mapping: KISS-ICP odometry, wheel odometry and loop closures fused in a GTSAM pose
graph, a voxel map and the 2D occupancy grid base navigation plans on (docs/mapping.md)."""

from perception.mapping.depth_noise import DepthNoiseModel, apply_depth_noise
from perception.mapping.loop_closure import LoopClosure, LoopDetector, LoopSettings
from perception.mapping.mapper import MapperConfig, SceneMapper
from perception.mapping.occupancy import (
    Footprint,
    OccupancyGrid,
    grid_from_footprints,
    grid_from_points,
    occupancy_iou,
)
from perception.mapping.odometry import KissOdometry, KissSettings
from perception.mapping.pose_graph import Constraint, PoseGraph
from perception.mapping.registration import Alignment, RegistrationCloud, align
from perception.mapping.trajectory import ate_rmse, rpe, trajectory_metrics
from perception.mapping.voxel_map import VoxelMap, write_ply
from perception.mapping.wheel_odometry import WheelOdometry, WheelOdometryModel

__all__ = [
    "Alignment", "Constraint", "DepthNoiseModel", "Footprint", "KissOdometry", "KissSettings",
    "LoopClosure", "LoopDetector", "LoopSettings", "MapperConfig", "OccupancyGrid", "PoseGraph",
    "RegistrationCloud", "SceneMapper", "VoxelMap", "WheelOdometry", "WheelOdometryModel",
    "align", "apply_depth_noise", "ate_rmse", "grid_from_footprints", "grid_from_points",
    "occupancy_iou", "rpe", "trajectory_metrics", "write_ply",
]
