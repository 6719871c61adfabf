"""Scene mapping in the simulator: the mapper as a Drake system, and the mapping tour.

``MappingSystem`` wraps :class:`perception.mapping.SceneMapper` with the sensor models the
simulator lacks: rendered depth is perfect, so the scenario's depth-noise model is applied
to it, and the base has no wheels, so wheel odometry is simulated from its joints. Its input
ports take each mapped camera's depth (and colour) image and the base's joint positions
[x, y, yaw, head_tilt]; its output ports give the fused pose estimate [x, y, yaw] and the
occupancy grid.

``run_mapping_tour`` builds the station from a scenario, drives the base along the
scenario's motion knots and feeds every captured frame to a ``MappingSystem``. The station's
diagram is built and closed by ``build_station``, so the tour calls the system's ``step``
from the station's frame sink, reading the plant's state at the same instant, instead of
wiring ports. Ground truth for evaluation comes from the same place: the base pose in the
plant, and the room, furniture and objects of the layout as the true occupancy.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Context, EventStatus, LeafSystem
from pydrake.systems.sensors import CameraConfig, ImageDepth32F, ImageRgba8U

from perception.mapping import (
    DepthNoiseModel,
    Footprint,
    LoopSettings,
    MapperConfig,
    OccupancyGrid,
    SceneMapper,
    WheelOdometry,
    WheelOdometryModel,
    apply_depth_noise,
    grid_from_footprints,
)
from perception.mapping.odometry import KissSettings
from perception.mapping.se2 import from_transform
from perception.pointcloud import PointCloud
from systems.cameras import CameraFrame, camera_intrinsics
from systems.errors import ScenarioError
from systems.layout import Layout, placed_spec, resolve_layout
from systems.scenario import Scenario, SlamMapping
from systems.station import Station, build_station

ROBOT_FRAME_PREFIX = "afx_base::"
ProgressCallback = Callable[[float, float], None]
PROGRESS_CHUNK_S = 0.5


# --------------------------------------------------------------------------- configuration
def _check(condition: bool, source: str, path: str, reason: str) -> None:
    if not condition:
        raise ScenarioError(source, f"mapping.{path}", reason)


def slam_settings(scenario: Scenario, source: str) -> SlamMapping:
    """The scenario's SLAM settings, validated; ScenarioError names the bad field."""
    m = scenario.mapping
    if not isinstance(m, SlamMapping):
        raise ScenarioError(source, "mapping", "mapping a room needs `mapping: !SlamMapping {...}`")
    _check(len(m.cameras) >= 1, source, "cameras", "name at least one camera")
    fps = None
    for i, name in enumerate(m.cameras):
        _check(name in scenario.cameras, source, f"cameras[{i}]",
               f"no camera named {name!r} (cameras: {sorted(scenario.cameras)})")
        camera = scenario.cameras[name]
        _check((camera.X_PB.base_frame or "").startswith(ROBOT_FRAME_PREFIX), source,
               f"cameras[{i}]", f"camera {name!r} is not mounted on the robot's base")
        fps = camera.fps if fps is None else fps
        _check(camera.fps == fps, source, f"cameras[{i}]",
               "every mapped camera needs the same fps as the first")
    _check(scenario.robot.model == "mobile", source, "cameras", "mapping needs robot.model: mobile")
    _check(m.voxel_size > 0, source, "voxel_size", "must be > 0")
    _check(0 <= m.min_range < m.max_range, source, "max_range", "must be > min_range >= 0")
    _check(m.keyframe_distance > 0 and m.keyframe_angle_deg > 0, source, "keyframe_distance",
           "keyframe_distance and keyframe_angle_deg must be > 0")
    _check(m.loop_radius > 0 and 0 < m.loop_max_angle_deg <= 180, source, "loop_radius",
           "loop_radius must be > 0 and loop_max_angle_deg in (0, 180]")
    _check(0 < m.loop_min_fitness <= 1 and m.loop_max_rmse > 0, source, "loop_min_fitness",
           "loop_min_fitness must be in (0, 1] and loop_max_rmse > 0")
    _check(m.occupancy_resolution > 0, source, "occupancy_resolution", "must be > 0")
    _check(len(m.obstacle_heights) == 2 and 0 < m.obstacle_heights[0] < m.obstacle_heights[1],
           source, "obstacle_heights", "must be [low, high] with 0 < low < high")
    n = m.depth_noise
    _check(min(n.sigma_base, n.sigma_quadratic) >= 0, source, "depth_noise",
           "sigma_base and sigma_quadratic must be >= 0")
    _check(0 < n.grazing_angle_deg <= 90, source, "depth_noise.grazing_angle_deg",
           "must be in (0, 90] (90: no grazing dropouts)")
    _check(n.edge_jump >= 0 and 0 <= n.dropout < 1, source, "depth_noise",
           "edge_jump must be >= 0 and dropout in [0, 1)")
    w = m.wheel_odometry
    _check(min(w.translation_sigma, w.rotation_sigma_deg) >= 0, source, "wheel_odometry",
           "translation_sigma and rotation_sigma_deg must be >= 0")
    return m


def mapper_config(m: SlamMapping) -> MapperConfig:
    loop = LoopSettings(radius=m.loop_radius, max_angle_deg=m.loop_max_angle_deg,
                        min_fitness=m.loop_min_fitness, max_rmse=m.loop_max_rmse)
    return MapperConfig(voxel_size=m.voxel_size, min_range=m.min_range, max_range=m.max_range,
                        keyframe_distance=m.keyframe_distance,
                        keyframe_angle_deg=m.keyframe_angle_deg, loop=loop,
                        kiss=KissSettings(voxel_size=m.odometry_voxel_size),
                        occupancy_resolution=m.occupancy_resolution,
                        obstacle_heights=(m.obstacle_heights[0], m.obstacle_heights[1]))


def depth_noise_model(m: SlamMapping) -> DepthNoiseModel | None:
    return _shared_fields(DepthNoiseModel, m.depth_noise) if m.depth_noise.enabled else None


def wheel_model(m: SlamMapping) -> WheelOdometryModel:
    if not m.wheel_odometry.enabled:
        return WheelOdometryModel(0.0, 0.0, 0.0, 0.0, 0.0)
    return _shared_fields(WheelOdometryModel, m.wheel_odometry)


def _shared_fields(model_class, config):
    """A perception model built from the scenario config fields it shares (same names)."""
    names = {f.name for f in dataclasses.fields(model_class)}
    return model_class(**{k: v for k, v in dataclasses.asdict(config).items() if k in names})


# --------------------------------------------------------------------------- the system
class CameraMount:
    """Pose of a camera's optical frame in the base frame, from the head tilt (kinematics)."""

    def __init__(self, station: Station, camera: str):
        self._station = station
        self._camera = camera
        self._context = station.plant.CreateDefaultContext()
        self._cache: dict[float, np.ndarray] = {}

    def __call__(self, base_positions: np.ndarray) -> np.ndarray:
        tilt = round(float(base_positions[3]), 6)
        if tilt not in self._cache:
            if len(self._cache) > 256:
                self._cache.clear()
            plant = self._station.plant
            plant.SetPositions(self._context, self._station.robot.base,
                               np.array([0.0, 0.0, 0.0, tilt]))
            self._cache[tilt] = self._station.camera_pose(self._camera,
                                                          self._context).GetAsMatrix4()
        return self._cache[tilt]


@dataclass
class SensorTimings:
    """Wall-clock seconds spent simulating sensors (not part of the mapper)."""

    depth_noise_s: float = 0.0
    frames: int = 0


class MappingSystem(LeafSystem):
    """Depth images and base joints in; fused pose and occupancy grid out (see module doc)."""

    def __init__(self, settings: SlamMapping, cameras: dict[str, CameraConfig],
                 mounts: dict[str, Callable[[np.ndarray], np.ndarray]],
                 initial_pose: np.ndarray, seed: int = 0,
                 occupancy_bounds: tuple[float, float, float, float] | None = None):
        super().__init__()
        self.settings = settings
        self.names = list(settings.cameras)
        self.intrinsics = {n: camera_intrinsics(cameras[n]) for n in self.names}
        self._mounts = mounts
        self.mapper = SceneMapper(mapper_config(settings), initial_pose)
        self._noise = depth_noise_model(settings)
        rng = np.random.default_rng(seed)
        self._noise_rng = np.random.default_rng(rng.integers(2**32))
        self.wheel = WheelOdometry(wheel_model(settings), initial_pose,
                                   np.random.default_rng(rng.integers(2**32)))
        self.occupancy_bounds = occupancy_bounds
        self.sensor_timings = SensorTimings()
        self._depth_ports = {n: self.DeclareAbstractInputPort(
            f"{n}_depth", AbstractValue.Make(ImageDepth32F())) for n in self.names}
        self._color_ports = {n: self.DeclareAbstractInputPort(
            f"{n}_color", AbstractValue.Make(ImageRgba8U())) for n in self.names}
        self._base = self.DeclareVectorInputPort("base_positions", 4)
        self.DeclareVectorOutputPort("pose_estimate", 3, self._output_pose)
        self.DeclareAbstractOutputPort(
            "occupancy", lambda: AbstractValue.Make(OccupancyGrid((0.0, 0.0), 1.0, np.zeros((1, 1), bool))),
            self._output_occupancy)
        fps = cameras[self.names[0]].fps
        self.DeclarePeriodicPublishEvent(1.0 / fps, cameras[self.names[0]].capture_offset,
                                         self._publish)

    def _publish(self, context: Context) -> EventStatus:
        depth = {n: np.array(p.Eval(context).data, copy=True)[..., 0]
                 for n, p in self._depth_ports.items()}
        color = {n: np.array(p.Eval(context).data, copy=True)[..., :3]
                 for n, p in self._color_ports.items() if p.HasValue(context)}
        self.step(depth, color, self._base.Eval(context), context.get_time())
        return EventStatus.Succeeded()

    def step(self, depth: dict[str, np.ndarray], color: dict[str, np.ndarray],
             base_positions: np.ndarray, time_s: float) -> np.ndarray:
        """One frame of every mapped camera and the base joints now; returns the fused pose."""
        base_positions = np.asarray(base_positions, dtype=float)
        wheel_pose = self.wheel.update(base_positions[:3])
        clouds = []
        for name in self.names:
            image = depth[name]
            if self._noise is not None:
                started = time.perf_counter()
                image = apply_depth_noise(image, self.intrinsics[name], self._noise,
                                          self._noise_rng)
                self.sensor_timings.depth_noise_s += time.perf_counter() - started
            clouds.append(self.mapper.scan_cloud(image, self.intrinsics[name],
                                                 self._mounts[name](base_positions),
                                                 color.get(name)))
        self.sensor_timings.frames += 1
        cloud = clouds[0] if len(clouds) == 1 else _merge(clouds)
        return self.mapper.process(cloud, wheel_pose, time_s)

    def _output_pose(self, context: Context, output) -> None:
        output.SetFromVector(self.mapper.pose)

    def _output_occupancy(self, context: Context, output: AbstractValue) -> None:
        if self.mapper.frames:
            output.set_value(self.mapper.occupancy(self.occupancy_bounds))


def _merge(clouds: list[PointCloud]) -> PointCloud:
    colors = [c.colors for c in clouds]
    return PointCloud(np.concatenate([c.points for c in clouds]),
                      np.concatenate(colors) if all(c is not None for c in colors) else None)


# --------------------------------------------------------------------------- ground truth
def room_bounds(scenario: Scenario, margin: float) -> tuple[float, float, float, float]:
    """The room's inside floor grown by ``margin`` (the first cells of the walls)."""
    sx, sy = scenario.room.size
    return (-sx / 2 - margin, -sy / 2 - margin, sx / 2 + margin, sy / 2 + margin)


def true_footprints(scenario: Scenario, layout: Layout,
                    heights: tuple[float, float]) -> list[Footprint]:
    """Floor rectangles of everything between ``heights`` above the floor: walls, furniture
    boxes and objects (their bounding boxes)."""
    low, high = heights
    sx, sy = scenario.room.size
    t = scenario.room.wall_thickness
    result = [
        Footprint(((sx + t) / 2, 0.0), (t / 2, sy / 2 + t)),
        Footprint((-(sx + t) / 2, 0.0), (t / 2, sy / 2 + t)),
        Footprint((0.0, (sy + t) / 2), (sx / 2 + t, t / 2)),
        Footprint((0.0, -(sy + t) / 2), (sx / 2 + t, t / 2)),
    ]
    for piece in layout.furniture:
        c, s = math.cos(piece.yaw), math.sin(piece.yaw)
        for box in piece.boxes:
            bottom, top = box.center[2] - box.size[2] / 2, box.center[2] + box.size[2] / 2
            if top < low or bottom > high:
                continue
            x = piece.xy[0] + c * box.center[0] - s * box.center[1]
            y = piece.xy[1] + s * box.center[0] + c * box.center[1]
            result.append(Footprint((x, y), (box.size[0] / 2, box.size[1] / 2), piece.yaw))
    for placed in layout.objects:
        spec = placed_spec(placed)
        if placed.xyz[2] > high or placed.xyz[2] + spec.extents[2] < low:
            continue
        result.append(Footprint((placed.xyz[0], placed.xyz[1]),
                                (spec.extents[0] / 2, spec.extents[1] / 2), placed.yaw))
    return result


def true_occupancy(scenario: Scenario, layout: Layout, settings: SlamMapping,
                   rule: str = "touch") -> OccupancyGrid:
    """The room's true grid over the inside floor plus one cell of wall (see
    grid_from_footprints for the rules)."""
    bounds = room_bounds(scenario, settings.occupancy_resolution)
    heights = (settings.obstacle_heights[0], settings.obstacle_heights[1])
    return grid_from_footprints(true_footprints(scenario, layout, heights), bounds,
                                settings.occupancy_resolution, rule)


# --------------------------------------------------------------------------- the tour
@dataclass
class MappingTour:
    """Everything a mapping tour produced, for the report."""

    scenario: Scenario
    layout: Layout
    system: MappingSystem
    truth: list[np.ndarray] = field(default_factory=list)  # true base pose per frame
    true_grid: OccupancyGrid | None = None  # cells any obstacle touches
    true_grid_majority: OccupancyGrid | None = None  # cells at least half covered
    status: str = "failed"
    error: str = ""
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    build_time_s: float = 0.0
    collision_frames: int = 0  # frames where the robot touched the room or furniture
    render_ms: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def mapper(self) -> SceneMapper:
        return self.system.mapper


class _TourSink:
    """Collects each capture's frames and steps the mapper once all mapped cameras are in,
    with the plant's state at that instant (joint positions in, true base pose kept)."""

    def __init__(self) -> None:
        self.station: Station | None = None
        self.simulator: Simulator | None = None
        self.system: MappingSystem | None = None
        self.truth: list[np.ndarray] = []
        self.collision_frames = 0
        self._pending: dict[str, CameraFrame] = {}

    def __call__(self, frame: CameraFrame) -> None:
        station, system = self.station, self.system
        if system is None or station is None or frame.camera not in system.names:
            return
        self._pending[frame.camera] = frame
        if len(self._pending) < len(system.names):
            return
        frames, self._pending = self._pending, {}
        root = self.simulator.get_context()
        context = station.plant.GetMyContextFromRoot(root)
        q = station.plant.GetPositions(context, station.robot.base)
        X_WB = station.plant.EvalBodyPoseInWorld(
            context, station.plant.GetBodyByName("base_link", station.robot.base))
        self.truth.append(from_transform(X_WB.GetAsMatrix4()))
        if _robot_touches_world(station, root):
            self.collision_frames += 1
        system.step({n: f.depth for n, f in frames.items()},
                    {n: f.color[..., :3] for n, f in frames.items()}, q, frame.time)


def _robot_touches_world(station: Station, root: Context) -> bool:
    """Whether any robot geometry penetrates the room, furniture or objects."""
    scene_context = station.scene_graph.GetMyContextFromRoot(root)
    query = station.scene_graph.get_query_output_port().Eval(scene_context)
    inspector = query.inspector()
    robot = set(station.robot.instances)
    for pair in query.ComputePointPairPenetration():
        a = station.plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_A)).model_instance()
        b = station.plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_B)).model_instance()
        if (a in robot) != (b in robot):
            return True
    return False


def run_mapping_tour(scenario: Scenario, *, source: str = "<scenario>",
                     layout: Layout | None = None, cache_dir=None,
                     progress: ProgressCallback | None = None) -> MappingTour:
    """Drive the scenario's tour and map it; ScenarioError for bad input, sim errors recorded."""
    settings = slam_settings(scenario, source)
    layout = layout if layout is not None else resolve_layout(scenario, source)
    robot = scenario.robot
    initial = np.array([robot.base_xy[0], robot.base_xy[1], math.radians(robot.base_yaw_deg)])
    started = time.perf_counter()
    sink = _TourSink()
    station = build_station(scenario, layout, frame_sink=sink, cache_dir=cache_dir, source=source)
    system = MappingSystem(settings, scenario.cameras,
                           {n: CameraMount(station, n) for n in settings.cameras}, initial,
                           seed=scenario.random_seed,
                           occupancy_bounds=room_bounds(scenario, settings.occupancy_resolution))
    tour = MappingTour(scenario=scenario, layout=layout, system=system, truth=sink.truth,
                       true_grid=true_occupancy(scenario, layout, settings, "touch"),
                       true_grid_majority=true_occupancy(scenario, layout, settings, "majority"))
    simulator = Simulator(station.diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    sink.station, sink.simulator, sink.system = station, simulator, system
    simulator.Initialize()
    tour.build_time_s = time.perf_counter() - started
    wall = time.perf_counter()
    try:
        t, end = simulator.get_context().get_time(), scenario.simulation_duration
        while t < end - 1e-9:
            t = min(end, t + PROGRESS_CHUNK_S)
            simulator.AdvanceTo(t)
            if progress is not None:
                progress(t, end)
        tour.mapper.finish()
        tour.status = "ok"
    except Exception as error:  # recorded: the report keeps what was mapped so far
        tour.error = f"{type(error).__name__}: {error}"
    finally:
        tour.wall_time_s = time.perf_counter() - wall
        tour.sim_time_s = simulator.get_context().get_time()
        tour.collision_frames = sink.collision_frames
        for name, recorder in station.recorders.items():
            tour.render_ms[name] = recorder.times.summary()
    return tour
