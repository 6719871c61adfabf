"""The scene mapper: depth frames and wheel odometry in, base pose and map out.

Per frame: the depth image becomes a cloud in the base frame (through the camera's
extrinsics, which the head-tilt encoder gives) and KISS-ICP registers it, seeded with the
wheel odometry's motion. Every ``keyframe_distance`` / ``keyframe_angle_deg`` of wheel
motion a keyframe becomes a pose-graph node, tied to the previous one by the wheel-odometry
and the KISS-ICP relative poses and by point-to-plane ICP against a submap of the last
keyframes, and to earlier keyframes near it by verified loop closures. The fused pose of a
frame is its keyframe's optimised pose composed with the wheel motion since: over a
keyframe's 20 cm the wheels are accurate to millimetres and never jump, which frame-to-map
ICP on noisy depth can (medians per keyframe step on mapping_tour: wheel 3.3 mm,
KISS-ICP 5.9 mm, submap ICP 1.2 mm). The map (keyframe clouds at the optimised poses) and the
occupancy grid are rebuilt from the graph when asked for.

Floor points (below ``floor_height`` in the base frame) carry no information about the
base's planar motion and are most of a downward-looking camera's pixels, so registration
leaves them out; the map and the occupancy grid keep them (they are the free space).
"""

from __future__ import annotations

import math
import time
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from perception.mapping.depth_filter import smooth_depth
from perception.mapping.loop_closure import LoopClosure, LoopDetector, LoopSettings
from perception.mapping.occupancy import OccupancyGrid
from perception.mapping.odometry import KissOdometry, KissSettings
from perception.mapping.pose_graph import Constraint, PoseGraph, odometry_sigmas
from perception.mapping.se2 import between, compose, from_transform, to_transform
from perception.mapping.voxel_map import VoxelMap
from perception.pointcloud import CameraIntrinsics, PointCloud, depth_to_cloud


@dataclass(frozen=True)
class MapperConfig:
    """Everything the mapper needs to know; see docs/mapping.md for the choices."""

    voxel_size: float = 0.05
    min_range: float = 0.3
    max_range: float = 5.0
    pixel_stride: int = 2  # deproject every n-th row and column
    smoothing_radius: int = 1  # edge-preserving depth smoothing (pixels; 0: off)
    smoothing_tolerance: float = 0.03
    floor_height: float = 0.03
    # The robot's own body in its base frame (min xyz, max xyz): its points are dropped.
    robot_box: tuple[tuple[float, float, float], tuple[float, float, float]] = (
        (-0.36, -0.31, -0.05), (0.36, 0.31, 1.6))
    keyframe_distance: float = 0.2
    keyframe_angle_deg: float = 10.0
    local_submap: int = 5  # keyframes in the submap each new keyframe is matched against
    loop: LoopSettings = field(default_factory=LoopSettings)
    kiss: KissSettings = field(default_factory=KissSettings)
    # Measurement sigmas: (metres, radians) always, and (per metre travelled, per metre
    # and radian turned); see pose_graph.odometry_sigmas.
    wheel_sigmas: tuple[tuple[float, float], tuple[float, float]] = ((0.003, 0.002), (0.03, 0.02))
    kiss_sigmas: tuple[tuple[float, float], tuple[float, float]] = ((0.006, 0.003), (0.04, 0.03))
    match_sigmas: tuple[float, float] = (0.004, 0.0015)
    occupancy_resolution: float = 0.05
    obstacle_heights: tuple[float, float] = (0.06, 1.6)
    occupancy_min_hits: int = 3
    baseline: bool = True  # also run KISS-ICP on its own, to report what fusion adds


@dataclass
class FrameRecord:
    """What the mapper knew about one frame."""

    time: float
    keyframe: int  # the keyframe this frame's pose is expressed from
    offset: np.ndarray  # pose relative to that keyframe (wheel odometry since)
    online: np.ndarray  # the fused pose as estimated at the time
    kiss: np.ndarray  # KISS-ICP alone (when ``baseline``), else NaN
    wheel: np.ndarray


@dataclass
class MapperTimings:
    """Wall-clock seconds per stage (scan, odometry, baseline, map, matching, graph), the
    total of ``process`` calls, and frames processed."""

    frames: int = 0
    keyframes: int = 0
    process_s: float = 0.0
    seconds: dict[str, float] = field(default_factory=lambda: defaultdict(float))

    def add(self, stage: str, seconds: float) -> None:
        self.seconds[stage] += seconds

    def mapping_seconds(self) -> float:
        """Time of the mapping pipeline: scans to clouds and processing them, without the
        KISS-ICP-alone baseline that only evaluation needs."""
        return self.seconds["scan"] + self.process_s - self.seconds["baseline"]

    def summary(self) -> dict[str, float]:
        n = max(1, self.frames)
        result = {f"{k}_ms_per_frame": 1e3 * v / n for k, v in sorted(self.seconds.items())}
        total = self.mapping_seconds()
        result["mapping_frames_per_s"] = self.frames / total if total > 0 else math.nan
        return result


class SceneMapper:
    """Incremental mapping of a room by a planar mobile base with depth cameras."""

    def __init__(self, config: MapperConfig, initial_pose: np.ndarray):
        self.config = config
        self.initial_pose = np.asarray(initial_pose, dtype=float).copy()
        self._odometry = KissOdometry(config.kiss)
        self._baseline = KissOdometry(config.kiss) if config.baseline else None
        self.graph = PoseGraph(self.initial_pose)
        self.loops = LoopDetector(config.loop)
        self.map = VoxelMap(config.voxel_size)
        self.frames: list[FrameRecord] = []
        self.loop_closures: list[LoopClosure] = []
        self.timings = MapperTimings()
        self._kiss_at_keyframe: list[np.ndarray] = []
        self._wheel_at_keyframe: list[np.ndarray] = []
        self._last_wheel: np.ndarray | None = None
        self.map_version = 0
        self._occupancy_cache: dict = {}

    # ----------------------------------------------------------------- input
    def scan_cloud(self, depth: np.ndarray, intrinsics: CameraIntrinsics, X_BC: np.ndarray,
                   rgb: np.ndarray | None = None) -> PointCloud:
        """One camera's depth as a cloud in the base frame, the robot's own body removed."""
        c = self.config
        started = time.perf_counter()
        if c.smoothing_radius > 0:
            depth = smooth_depth(depth, c.smoothing_radius, c.smoothing_tolerance)
        cloud = depth_to_cloud(depth, intrinsics, rgb=rgb, min_range=c.min_range,
                               max_range=c.max_range, stride=c.pixel_stride)
        cloud = cloud.transformed(X_BC)
        lo, hi = np.asarray(c.robot_box[0]), np.asarray(c.robot_box[1])
        own = np.all((cloud.points >= lo) & (cloud.points <= hi), axis=1)
        self.timings.add("scan", time.perf_counter() - started)
        return cloud.select(~own)

    def process(self, cloud_B: PointCloud, wheel_pose: np.ndarray, time_s: float) -> np.ndarray:
        """Fold in one scan (base frame) and the wheel odometry's pose; returns the fused pose."""
        c = self.config
        wheel_pose = np.asarray(wheel_pose, dtype=float)
        structure = cloud_B.points[cloud_B.points[:, 2] > c.floor_height]
        if len(structure) < 50:
            raise ValueError(f"scan at t={time_s:.2f} s has {len(structure)} points above the "
                             "floor: nothing to register")
        started = entered = time.perf_counter()
        prior = None if self._last_wheel is None else to_transform(
            between(self._last_wheel, wheel_pose))
        self._last_wheel = wheel_pose.copy()
        kiss_pose = from_transform(self._odometry.register(structure, prior))
        after_odometry = time.perf_counter()
        self.timings.add("odometry", after_odometry - started)
        if self._baseline is not None:
            baseline = compose(self.initial_pose, from_transform(self._baseline.register(structure)))
            self.timings.add("baseline", time.perf_counter() - after_odometry)
        else:
            baseline = np.full(3, np.nan)

        if not self._kiss_at_keyframe:
            self._new_keyframe(0, cloud_B, structure, kiss_pose, wheel_pose)
        else:
            last = len(self._kiss_at_keyframe) - 1
            motion = between(self._wheel_at_keyframe[last], wheel_pose)
            if (math.hypot(motion[0], motion[1]) >= c.keyframe_distance
                    or abs(motion[2]) >= math.radians(c.keyframe_angle_deg)):
                self._new_keyframe(last + 1, cloud_B, structure, kiss_pose, wheel_pose)
        key = len(self._kiss_at_keyframe) - 1
        offset = between(self._wheel_at_keyframe[key], wheel_pose)
        online = compose(self.graph.pose(key), offset)
        self.frames.append(FrameRecord(time_s, key, offset, online, baseline, wheel_pose.copy()))
        self.timings.process_s += time.perf_counter() - entered
        self.timings.frames += 1
        return online

    # ----------------------------------------------------------------- graph
    def _new_keyframe(self, key: int, cloud_B: PointCloud, structure: np.ndarray,
                      kiss_pose: np.ndarray, wheel_pose: np.ndarray) -> None:
        c = self.config
        started = time.perf_counter()
        self.map.add(key, cloud_B)
        self.loops.add(key, structure)
        self.timings.add("map", time.perf_counter() - started)
        self._kiss_at_keyframe.append(kiss_pose.copy())
        self._wheel_at_keyframe.append(wheel_pose.copy())
        self.timings.keyframes += 1
        if key == 0:
            self.graph.optimize()
            return
        started = time.perf_counter()
        kiss_delta = between(self._kiss_at_keyframe[key - 1], kiss_pose)
        wheel_delta = between(self._wheel_at_keyframe[key - 1], wheel_pose)
        self.graph.add_node(key, compose(self.graph.pose(key - 1), wheel_delta))
        self.graph.add_constraint(Constraint(
            "wheel", key - 1, key, wheel_delta,
            odometry_sigmas(wheel_delta, *c.wheel_sigmas), ""))
        self.graph.add_constraint(Constraint(
            "kiss", key - 1, key, kiss_delta,
            odometry_sigmas(kiss_delta, *c.kiss_sigmas), "cauchy"))
        self.graph.optimize()
        self.timings.add("graph", time.perf_counter() - started)

        started = time.perf_counter()
        poses = self.graph.poses()
        matches: list[tuple[str, LoopClosure]] = []
        local = self.loops.match_submap(key, key - 1, range(max(0, key - c.local_submap), key),
                                        poses)
        if local is not None:
            matches.append(("match", local))
        for loop in self.loops.detect(key, poses):
            matches.append(("loop", loop))
        self.timings.add("matching", time.perf_counter() - started)

        started = time.perf_counter()
        sigmas = np.array([c.match_sigmas[0], c.match_sigmas[0], c.match_sigmas[1]])
        for kind, match in matches:
            self.graph.add_constraint(Constraint(kind, match.match, match.query, match.delta,
                                                 sigmas, "cauchy"))
            if kind == "loop":
                self.loop_closures.append(match)
        if matches:
            self.graph.optimize(extra_iterations=2 if any(k == "loop" for k, _ in matches) else 0)
        self.map_version += 1
        self.timings.add("graph", time.perf_counter() - started)

    def finish(self, iterations: int = 5) -> None:
        """Relinearise the whole graph a few more times (after the last frame)."""
        self.graph.optimize(extra_iterations=iterations)
        self.map_version += 1

    # ----------------------------------------------------------------- output
    @property
    def pose(self) -> np.ndarray:
        """The latest fused pose estimate [x, y, yaw]."""
        return self.frames[-1].online.copy() if self.frames else self.initial_pose.copy()

    def keyframe_poses(self) -> np.ndarray:
        return self.graph.poses()

    def trajectories(self) -> dict[str, np.ndarray]:
        """Per frame: fused (final graph), fused online, KISS-ICP alone, wheel odometry."""
        poses = self.graph.poses()
        fused = np.array([compose(poses[f.keyframe], f.offset) for f in self.frames])
        return {
            "time": np.array([f.time for f in self.frames]),
            "fused": fused,
            "fused_online": np.array([f.online for f in self.frames]),
            "kiss": np.array([f.kiss for f in self.frames]),
            "wheel": np.array([f.wheel for f in self.frames]),
        }

    def map_cloud(self) -> PointCloud:
        """The global map in the world frame, one point per voxel."""
        return self.map.cloud(self.graph.poses())

    def map_bounds(self, margin: float = 0.0) -> tuple[float, float, float, float]:
        """Floor rectangle spanned by the map, snapped outwards to whole cells."""
        points = self.map.points(self.graph.poses()).points
        r = self.config.occupancy_resolution
        lo = np.floor((points[:, :2].min(axis=0) - margin) / r) * r
        hi = np.ceil((points[:, :2].max(axis=0) + margin) / r) * r
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def occupancy(self, bounds: tuple[float, float, float, float] | None = None) -> OccupancyGrid:
        """The occupancy grid at the current poses (cached until the graph changes)."""
        bounds = bounds if bounds is not None else self.map_bounds()
        key = (self.map_version, tuple(bounds))
        if key not in self._occupancy_cache:
            c = self.config
            self._occupancy_cache = {key: self.map.occupancy(
                self.graph.poses(), bounds, c.occupancy_resolution, c.obstacle_heights,
                c.occupancy_min_hits)}
        return self._occupancy_cache[key]
