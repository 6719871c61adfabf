"""The typed scenario schema and its loader.

A scenario is one YAML file, read the way Drake's ``examples/hardware_sim`` reads its own:
dataclasses loaded by ``pydrake.common.yaml.yaml_load_typed``, Drake's own config structs
(``MultibodyPlantConfig``, ``SimulatorConfig``, ``CameraConfig``, ``ModelDirective``) where
Drake has them, ``!Tag`` to choose a backend, and ``--scenario-text`` to override fields from
the command line. Loading checks everything a user can get wrong and raises
:class:`~systems.errors.ScenarioError` naming the file and the field path.
"""

# No `from __future__ import annotations`: Drake reads dataclass field types at run time.

import dataclasses as dc
import math
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.multibody.parsing import ModelDirective
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.sensors import CameraConfig

from systems.errors import ScenarioError
from systems.schema_check import SchemaMismatch, check, load_raw


# --------------------------------------------------------------------------- world
@dc.dataclass
class UserAssetFields:
    """A user's own geometry instead of a library one (docs/user_assets.md).

    ``mesh`` names an OBJ, STL, PLY or glTF/GLB file, ``model_file`` an SDFormat or URDF
    file: a path (relative to the scenario file), or ``package://NAME/...`` for a Drake
    package or an installed Python package such as ``pybullet_data``.
    """

    mesh: str = ""
    model_file: str = ""
    # Meshes only: size factor, the unit the file is written in (m, cm, mm), its up axis
    # (z, or y as glTF and many scans), and collision geometry: coacd (approximate convex
    # decomposition, cached by file hash) or hull (one convex hull).
    scale: float = 1.0
    units: str = "m"
    up_axis: str = "z"
    collision: str = "coacd"


@dc.dataclass
class FurnitureConfig(UserAssetFields):
    """A piece of furniture standing on the floor; its top (and shelf boards) are surfaces.

    With ``mesh`` or ``model_file`` the piece is a user's: a static obstacle, and a surface
    objects can stand on when ``surface_height`` is given.
    """

    name: str = ""
    # One of systems.furniture.FURNITURE_KINDS: table, desk, side_table, coffee_table,
    # counter, shelf.
    kind: str = "table"
    # Centre of the footprint on the floor [x, y] in metres, and heading in degrees.
    xy: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    yaw_deg: float = 0.0
    # [length, depth, height] in metres; empty means the kind's default size.
    size: list[float] = dc.field(default_factory=list)
    # RGBA in [0, 1]; empty means the kind's default colour.
    color: list[float] = dc.field(default_factory=list)
    # User pieces: height of the top surface above the floor in metres (0 = no surface).
    surface_height: float = 0.0


@dc.dataclass
class RoomConfig:
    """A rectangular room centred on the world origin, with walls and furniture."""

    # Inside floor size [x, y] in metres.
    size: list[float] = dc.field(default_factory=lambda: [6.0, 5.0])
    wall_height: float = 2.4
    wall_thickness: float = 0.1
    furniture: list[FurnitureConfig] = dc.field(default_factory=list)


@dc.dataclass
class ObjectPlacement(UserAssetFields):
    """One object of the library placed by hand on a surface (or the floor).

    With ``mesh`` or ``model_file`` it is a user's object and ``category`` names what it is
    (for the knowledge base and the oracle); ``variant`` and ``seed`` do not apply.
    """

    category: str = ""
    variant: int = 0
    # Appearance seed (colour, small size jitter); None derives one from random_seed.
    seed: typing.Optional[int] = None
    # Instance name; empty means "<category>_<n>".
    name: str = ""
    # Furniture name whose surface carries the object, or "floor". (Not "on": YAML 1.1
    # reads a bare `on` key as the boolean true.)
    surface: str = "floor"
    # Shelf board index for shelves (0 = lowest board); -1 means the top.
    level: int = -1
    # Position on the surface in the furniture's frame (world frame for the floor), metres.
    xy: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    yaw_deg: float = 0.0
    # User meshes: mass in kg, or density in kg/m^3 (neither: 1000 kg/m^3 over the closed
    # volume), friction (None: the library category's, else 0.6), RGBA colour (empty: the
    # file's own) and the resting pose: auto (as authored when stable, else the most likely
    # stable pose), stable or authored.
    mass: float = 0.0
    density: float = 0.0
    friction: typing.Optional[float] = None
    color: list[float] = dc.field(default_factory=list)
    rest: str = "auto"


@dc.dataclass
class ObjectSample:
    """Objects drawn at random (category, variant, pose) onto some surfaces, without overlaps."""

    count: int = 1
    # Categories to draw from; empty means the whole library.
    categories: list[str] = dc.field(default_factory=list)
    # Furniture names whose surfaces may carry them.
    surfaces: list[str] = dc.field(default_factory=list)
    # Whether held-out (test-only) variants may be drawn.
    include_held_out: bool = False


# --------------------------------------------------------------------------- robot
@dc.dataclass
class JointKnot:
    """One knot of a joint-space motion; missing entries keep the previous knot's value."""

    time: float = 0.0
    # [x, y, yaw_deg] of the mobile base (ignored by the fixed-base arm).
    base: list[float] = dc.field(default_factory=list)
    # Seven arm joint angles in radians.
    arm: list[float] = dc.field(default_factory=list)
    head_tilt_deg: typing.Optional[float] = None
    # Distance between the finger pads in metres (0 .. 0.11).
    gripper_width: typing.Optional[float] = None


# Arm folded over the right side of the base: clear of the head camera's view, the base
# and the mast, so the robot can drive and perceive with it.
STOW_ARM_POSTURE = [-1.57, 0.6, 0.0, -2.0, 0.0, -1.0, 0.0]


@dc.dataclass
class RobotConfig:
    """The mobile manipulator (or its fixed-base arm variant) and its initial state."""

    # "mobile": holonomic base + mast + head camera + arm; "fixed": the arm alone, welded.
    model: str = "mobile"
    # Mobile: initial base pose. Fixed: where the arm's base is welded.
    base_xy: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    base_yaw_deg: float = 0.0
    # Fixed model only: furniture whose top carries the arm ("" = the floor).
    mount_on: str = ""
    arm: list[float] = dc.field(default_factory=lambda: list(STOW_ARM_POSTURE))
    head_tilt_deg: float = 30.0
    gripper_width: float = 0.1
    # A joint-space motion to follow; empty means hold the initial pose.
    motion: list[JointKnot] = dc.field(default_factory=list)


# --------------------------------------------------------------------------- backends
@dc.dataclass
class OraclePerception:
    """Ground-truth affordances from renderer labels and the knowledge base (upper bound)."""

    score_threshold: float = 0.7
    # Objects with fewer visible pixels than this are not detected (docs/perception.md).
    min_visible_pixels: int = 30


# The heads AffordX can decode (perception.affordx.inference.DECODES, which imports torch).
AFFORDX_DECODES = ("auto", "refined", "dense", "queries")


@dc.dataclass
class AffordXPerception:
    """The learned Afford-X model; ``checkpoint`` empty means the shipped one. ``decode``
    picks the head detections come from: ``auto`` (``refined`` when the checkpoint has the crop
    refiner, else ``dense``), ``refined`` (the refiner's second look at the dense proposals),
    ``dense`` (the encoder's proposals) or ``queries`` (the decoder's, the paper's output)."""

    checkpoint: str = ""
    score_threshold: float = 0.7
    decode: str = "auto"
    # Metres from the head camera within which a detection may be chosen (0: any distance).
    # A farther one is a hint: the robot looks at the furniture under it from the viewing
    # distance first and chooses there. The shipped model was trained on close-ups; on the
    # head camera's recorded frames its top choices beyond 1.5 m were almost never right
    # (docs/executor.md).
    decision_range: float = 1.5
    # Sliced inference (perception/affordx/tiling.py): 1 sees each head frame whole; N adds
    # N x N overlapping tiles, each at the network's resolution, for the small objects of a
    # room-sized view (N*N + 1 network passes per frame). On the head frames of the 20-seed
    # build_workspace sweep, Afford-X's top choices within 1.5 m were right 34 of 72 times
    # with 2, against 16 of 48 seeing each frame whole (same checkpoint; docs/executor.md).
    tiles: int = 2


@dc.dataclass
class NounPerception:
    """Baseline: a ground-truth detector that picks the object the sub-task *names* by noun
    similarity ("clean the bottle with something" -> the bottle), with no affordance reasoning."""

    score_threshold: float = 0.7
    min_visible_pixels: int = 30


@dc.dataclass
class ScriptedDecomposer:
    """Goals decomposed from a goal library, matched by MiniLM similarity (docs/decomposition.md)."""

    # Cosine similarity below which a goal in other words matches nothing (an error listing
    # the nearest goals). Measured: paraphrases >= 0.60, unrelated sentences <= 0.51.
    min_similarity: float = 0.55
    # Goal library YAML; empty means assets/decomposition/goals.yaml.
    library: str = ""


@dc.dataclass
class LlmDecomposer:
    """An OpenAI-compatible chat endpoint; the key is read from ``api_key_env`` only.

    Answers are validated and retried; when none passes, the scripted decomposer answers and
    the run's events record why.
    """

    base_url: str = "http://127.0.0.1:8080/v1"
    model: str = ""
    api_key_env: str = "AFX_LLM_API_KEY"
    timeout_s: float = 20.0
    max_retries: int = 2
    # How the JSON schema is sent: json_object (llama-cpp-python), json_schema (OpenAI), none.
    response_format: str = "json_object"
    # Only tasks of the knowledge base (assets/knowledge/tasks.yaml), which perception can
    # serve and the evaluation can score; false allows any "<verb phrase> with something".
    known_tasks_only: bool = True
    # The scripted fallback's settings.
    fallback: ScriptedDecomposer = dc.field(default_factory=ScriptedDecomposer)


@dc.dataclass
class GroundTruthMapping:
    """Collision geometry taken from the simulator's own scene (no SLAM)."""


@dc.dataclass
class DepthNoise:
    """What a real depth camera does to rendered (perfect) depth, applied before mapping."""

    enabled: bool = True
    # Axial noise std sigma(z) = sigma_base + sigma_quadratic * (z - sigma_offset)^2 metres:
    # the structured-light model of Nguyen, Izadi & Lovell (2012), 0.0012 + 0.0019 (z - 0.4)^2.
    sigma_base: float = 0.0012
    sigma_quadratic: float = 0.0019
    sigma_offset: float = 0.4
    # No return where the surface is seen more than this far from head-on (its normal).
    grazing_angle_deg: float = 78.0
    # No return next to a depth jump larger than this fraction of the pixel's depth.
    edge_jump: float = 0.05
    # Fraction of the remaining pixels that return nothing, at random.
    dropout: float = 0.02


@dc.dataclass
class WheelOdometryNoise:
    """Wheel odometry from the base joints: random noise and slow systematic drift."""

    enabled: bool = True
    # Random walk: metres per sqrt(metre travelled), degrees per sqrt(radian turned).
    translation_sigma: float = 0.004
    rotation_sigma_deg: float = 0.4
    # Systematic: fractional error of distances and of turns, and heading drift per metre.
    scale_error: float = 0.015
    rotation_scale_error: float = -0.01
    heading_drift_deg_per_m: float = 0.3


@dc.dataclass
class SlamMapping:
    """KISS-ICP odometry fused with wheel odometry in a GTSAM pose graph (docs/mapping.md)."""

    # Robot-mounted cameras whose depth is mapped (the same fps); the first drives odometry.
    cameras: list[str] = dc.field(default_factory=lambda: ["head"])
    # The map's voxel size and KISS-ICP's (its source points are 1.5x coarser), metres.
    voxel_size: float = 0.05
    odometry_voxel_size: float = 0.08
    # Depth used, metres along the optical axis.
    min_range: float = 0.3
    max_range: float = 5.0
    # A new keyframe (pose-graph node) after this much base motion.
    keyframe_distance: float = 0.2
    keyframe_angle_deg: float = 10.0
    # Loop closures: earlier keyframes within this distance and heading difference are
    # candidates, accepted when ICP overlaps at least loop_min_fitness within loop_max_rmse.
    loop_radius: float = 1.0
    loop_max_angle_deg: float = 45.0
    loop_min_fitness: float = 0.5
    loop_max_rmse: float = 0.02
    # 2D occupancy grid for base navigation: cell size and the obstacle height band [lo, hi].
    occupancy_resolution: float = 0.05
    obstacle_heights: list[float] = dc.field(default_factory=lambda: [0.06, 1.6])
    depth_noise: DepthNoise = dc.field(default_factory=DepthNoise)
    wheel_odometry: WheelOdometryNoise = dc.field(default_factory=WheelOdometryNoise)


@dc.dataclass
class PlanningConfig:
    """Limits shared by the grasp, arm and base planners."""

    # d_view: the head camera's horizontal distance to the target at the viewpoint pose
    # (0.75 m puts the arm's mount about 0.5 m from it, within reach).
    standoff_distance: float = 0.75
    # Fraction of the URDF's joint velocity limits the timed arm and base motions use.
    velocity_scale: float = 0.5


GRASP_MODES = ("physics", "attach")


@dc.dataclass
class ExecutorConfig:
    """How the task executor (docs/executor.md) works through a goal's sub-tasks."""

    # Run the executor: it decomposes task.goal and drives the robot until every sub-task
    # is done or abandoned (simulation_duration is then unused). False: robot.motion plays.
    enabled: bool = False
    # physics: the object is held by friction alone; attach: the paper's protocol, the
    # object is fixed to the gripper once the closed gripper is near it.
    grasp_mode: str = "physics"
    # Bounded retries: objects tried per sub-task (next best after a failure) and grasp
    # executions per object (next best grasp after a failed lift).
    max_objects: int = 3
    max_grasps: int = 2
    # Other base poses tried per object when no grasp is collision-free and reachable (or
    # no arm path exists) from the current one: the base moves round the target, facing
    # along the out-of-reach grasps first (planning.grasp.alternative_standoffs).
    max_standoffs: int = 2
    # Other place points tried on the goal top when no collision-free arm motion sets the
    # held object down at the first (the base drives to each); the object is let go and the
    # next one tried only after these.
    place_retries: int = 1
    # Look around when nothing scores above the threshold: base turns of this step, at
    # most this many extra views.
    look_around_views: int = 7
    look_around_step_deg: float = 45.0
    # When that finds nothing here nor at the start: visit at most this many furniture
    # surfaces from the map, nearest first, and look at each from the viewing distance
    # (an object far across the room spans too few pixels to be seen); 0: off.
    search_surfaces: int = 4
    # Score a chosen object needs when it is seen again from the viewpoint and before each
    # grasp (tracking, not choosing: the choice was made at the perception threshold). A
    # learned model scores one object differently from another view; at most the threshold.
    # Also what a hint (above the threshold beyond the decision range) needs when seen again
    # from near (docs/executor.md).
    refind_threshold: float = 0.5
    # When the whole search (turns, the start, the surfaces) finds nothing at the threshold,
    # the robot takes the best detection it saw on the way that scores at least this (within
    # the decision range, not yet taken; ``best_seen`` event): a learned model's rank-2
    # object (a cup for "drink coffee" where no mug stands) scores 0.45-0.7. Tracked from
    # then on at this score. 0 turns it off (the paper's rule: nothing under 0.7); at most
    # the threshold.
    fallback_threshold: float = 0.45
    # Grasp success: the object lifted at least this much above where it stood, held so long.
    lift_check: float = 0.10
    hold_seconds: float = 2.0
    # The arm's mount to the target when grasping from a second base pose, metres.
    grasp_reach: float = 0.5
    # A camera (besides the head) whose frame is saved at each sub-task's end; "" = none.
    snapshot_camera: str = ""
    # Simulated seconds one sub-task may take per object it brings before it is abandoned.
    max_subtask_sim_s: float = 150.0
    # Run the goal's sub-tasks this many times: each round takes the best object left (the
    # paper's preference-elimination experiment: the chosen one is removed, ask again).
    repeat: int = 1
    # Objects a goal that is itself one knowledge-base task asks for ("drink water with
    # something", two of them); a decomposed goal's sub-tasks carry their own count.
    task_count: int = 1
    # Save the backend's own masks, boxes and scores over the head frame at each perception
    # decision (images/head_NNNN_overlay.png, named in the event's ``overlay`` field).
    decision_overlays: bool = True


# --------------------------------------------------------------------------- task, output
@dc.dataclass
class TaskConfig:
    """The composite goal in words and the furniture where served objects go."""

    goal: str = ""
    goal_place: str = ""


@dc.dataclass
class OutputConfig:
    """What a run writes besides metrics: camera frames as PNG, a 3D replay."""

    # Save every n-th captured frame; 0 saves only the first and the last.
    frame_stride: int = 0
    # Record the episode in Drake Meshcat and save it as replay.html (systems/replay.py),
    # sampled replay_fps times per simulated second; the report embeds it.
    replay: bool = False
    replay_fps: float = 20.0


def _default_plant_config() -> MultibodyPlantConfig:
    # Point contact with SAP: implicit PD actuators and real time at a 10 ms step. SAP's
    # near-rigid regularisation lets a squeezed object creep out of the fingers at this
    # step (the lift test drops the box), so it is off.
    return MultibodyPlantConfig(
        time_step=0.01, contact_model="hydroelastic_with_fallback", discrete_contact_approximation="sap",
        sap_near_rigid_threshold=0.0,
    )


def _default_simulator_config() -> SimulatorConfig:
    return SimulatorConfig(target_realtime_rate=0.0, publish_every_time_step=False)


@dc.dataclass
class Scenario:
    """Everything one episode needs; see scenarios/*.yaml for annotated examples."""

    random_seed: int = 0
    simulation_duration: float = 2.0
    simulator_config: SimulatorConfig = dc.field(default_factory=_default_simulator_config)
    plant_config: MultibodyPlantConfig = dc.field(default_factory=_default_plant_config)
    # Extra static world in Drake's model-directive form (package://drake/... works offline).
    directives: list[ModelDirective] = dc.field(default_factory=list)
    room: RoomConfig = dc.field(default_factory=RoomConfig)
    objects: list[ObjectPlacement] = dc.field(default_factory=list)
    sample_objects: list[ObjectSample] = dc.field(default_factory=list)
    robot: RobotConfig = dc.field(default_factory=RobotConfig)
    # Cameras by name; a camera's X_PB.base_frame names the plant frame it is mounted on,
    # e.g. "afx_base::head_camera_link" for the head camera.
    cameras: dict[str, CameraConfig] = dc.field(default_factory=dict)
    task: TaskConfig = dc.field(default_factory=TaskConfig)
    perception: typing.Union[OraclePerception, AffordXPerception, NounPerception] = dc.field(
        default_factory=OraclePerception
    )
    decomposer: typing.Union[ScriptedDecomposer, LlmDecomposer] = dc.field(
        default_factory=ScriptedDecomposer
    )
    mapping: typing.Union[GroundTruthMapping, SlamMapping] = dc.field(
        default_factory=GroundTruthMapping
    )
    planning: PlanningConfig = dc.field(default_factory=PlanningConfig)
    # The task executor's settings (executor.enabled runs it).
    executor: ExecutorConfig = dc.field(default_factory=ExecutorConfig)
    output: OutputConfig = dc.field(default_factory=OutputConfig)


# --------------------------------------------------------------------------- loading
def _parse_checked(text: str, source: str, scenario_name: str | None) -> None:
    """Check raw YAML text against the schema, raising ScenarioError with the field path."""
    try:
        raw = load_raw(text)
    except Exception as error:  # yaml.YAMLError and friends
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None) or str(error)
        raise ScenarioError(source, where, f"not valid YAML: {problem}") from None
    if raw is None:
        return
    if scenario_name is not None:
        if not isinstance(raw, dict) or scenario_name not in raw:
            raise ScenarioError(source, scenario_name, "no scenario of this name in the file")
        raw = raw[scenario_name]
    try:
        check(Scenario, raw)
    except SchemaMismatch as mismatch:
        path = f"{scenario_name}.{mismatch.path}" if scenario_name else mismatch.path
        raise ScenarioError(source, path, mismatch.reason) from None


def _drake_load(source: str, **kwargs) -> Scenario:
    try:
        return yaml_load_typed(schema=Scenario, **kwargs)
    except (RuntimeError, ValueError, TypeError) as error:
        raise ScenarioError(source, "", f"cannot load: {error}") from None


def load_scenario(
    filename: str | Path | None = None,
    *,
    scenario_text: str = "{}",
    scenario_name: str | None = None,
    extra_texts: typing.Sequence[tuple[str, str]] = (),
) -> Scenario:
    """Load, check and validate a scenario file, then apply ``scenario_text`` overrides.

    ``extra_texts`` are (source, YAML) overrides merged in order before ``scenario_text``,
    each checked like it (a sweep's axis values); errors name their source.

    Semantic checks that need the object library and furniture (categories, surfaces,
    placements) run in :func:`systems.layout.resolve_layout`, which the station calls; the
    CLI calls both before building anything so that bad input fails in milliseconds.
    """
    result = Scenario()
    if filename is not None:
        path = Path(filename)
        source = str(filename)
        if not path.is_file():
            raise ScenarioError(source, "", "no such scenario file")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            raise ScenarioError(source, "", f"cannot read: {error}") from None
        _parse_checked(text, source, scenario_name)
        if text.strip():
            result = _drake_load(
                source, data=text, child_name=scenario_name, defaults=result
            )
    overrides = [(s, t) for s, t in extra_texts if t.strip() not in ("", "{}")]
    if scenario_text.strip() not in ("", "{}"):
        overrides.append(("--scenario-text", scenario_text))
    for text_source, text in overrides:
        _parse_checked(text, text_source, None)
        result = _drake_load(text_source, data=text, defaults=result)
    _absolute_asset_paths(result, Path(filename).parent if filename is not None else Path.cwd())
    source = str(filename) if filename is not None else "--scenario-text"
    if filename is not None and overrides:
        source += " (with " + ", ".join(s for s, _ in overrides) + ")"
    validate_scenario(result, source)
    return result


def _absolute_asset_paths(scenario: Scenario, base: Path) -> None:
    """User mesh / model paths relative to the scenario file become absolute, so the
    resolved scenario a run writes still finds them; ``package://`` URIs stay as written."""
    for entry in [*scenario.objects, *scenario.room.furniture]:
        for name in ("mesh", "model_file"):
            value = getattr(entry, name)
            if value and "://" not in value:
                setattr(entry, name, str((base / Path(value).expanduser()).resolve()))


def dump_scenario(scenario: Scenario) -> str:
    """The resolved scenario as YAML text that :func:`load_scenario` reads back."""
    return yaml_dump_typed(scenario)


def _require(condition: bool, source: str, path: str, reason: str) -> None:
    if not condition:
        raise ScenarioError(source, path, reason)


def validate_scenario(scenario: Scenario, source: str) -> None:
    """Checks that need no library or geometry: shapes of lists, ranges, names."""
    _require(
        math.isfinite(scenario.simulation_duration) and scenario.simulation_duration > 0,
        source, "simulation_duration", "must be a positive, finite number of seconds",
    )
    _require(scenario.plant_config.time_step > 0, source, "plant_config.time_step",
             "must be > 0 (the station uses a discrete plant)")
    room = scenario.room
    _require(len(room.size) == 2 and min(room.size) >= 1.0, source, "room.size",
             "must be [x, y] with both sides at least 1 m")
    _require(room.wall_height > 0 and room.wall_thickness > 0, source, "room",
             "wall_height and wall_thickness must be > 0")
    names: set[str] = set()
    for i, furniture in enumerate(room.furniture):
        path = f"room.furniture[{i}]"
        _require(bool(furniture.name), source, f"{path}.name", "every piece needs a name")
        _require(furniture.name not in names and furniture.name != "floor", source,
                 f"{path}.name", f"duplicate or reserved name {furniture.name!r}")
        names.add(furniture.name)
        _require(len(furniture.xy) == 2, source, f"{path}.xy", "must be [x, y]")
        _require(len(furniture.size) in (0, 3) and all(s > 0 for s in furniture.size),
                 source, f"{path}.size", "must be empty or [length, depth, height] > 0")
        _require(len(furniture.color) in (0, 4), source, f"{path}.color", "must be RGBA")

    robot = scenario.robot
    _require(robot.model in ("mobile", "fixed"), source, "robot.model",
             f"unknown robot model {robot.model!r} (expected mobile or fixed)")
    _require(len(robot.base_xy) == 2, source, "robot.base_xy", "must be [x, y]")
    _require(len(robot.arm) == 7, source, "robot.arm", "must list 7 joint angles (radians)")
    _require(0.0 <= robot.gripper_width <= 0.11, source, "robot.gripper_width",
             "must be within 0 .. 0.11 m")
    _require(robot.mount_on == "" or robot.mount_on in names, source, "robot.mount_on",
             f"no furniture named {robot.mount_on!r}")
    last_time = 0.0
    for i, knot in enumerate(robot.motion):
        path = f"robot.motion[{i}]"
        _require(knot.time > last_time, source, f"{path}.time",
                 "knot times must increase and be > 0")
        last_time = knot.time
        _require(len(knot.base) in (0, 3), source, f"{path}.base", "must be [x, y, yaw_deg]")
        _require(len(knot.arm) in (0, 7), source, f"{path}.arm", "must list 7 joint angles")
        _require(knot.gripper_width is None or 0.0 <= knot.gripper_width <= 0.11, source,
                 f"{path}.gripper_width", "must be within 0 .. 0.11 m")

    for name, camera in scenario.cameras.items():
        _require(camera.width > 0 and camera.height > 0 and camera.fps > 0, source,
                 f"cameras.{name}", "width, height and fps must be > 0")
        frame = camera.X_PB.base_frame or ""
        _require(not (frame.startswith("afx_base::") and robot.model == "fixed"), source,
                 f"cameras.{name}.X_PB.base_frame",
                 f"{frame!r} is on the mobile base, but robot.model is fixed")
    _require(scenario.task.goal_place == "" or scenario.task.goal_place in names, source,
             "task.goal_place", f"no furniture named {scenario.task.goal_place!r}")
    _require(scenario.output.frame_stride >= 0, source, "output.frame_stride", "must be >= 0")
    _require(math.isfinite(scenario.output.replay_fps) and 0 < scenario.output.replay_fps <= 100,
             source, "output.replay_fps", "must be in (0, 100] frames per second")
    _validate_executor(scenario, source)
    threshold = scenario.perception.score_threshold
    _require(math.isfinite(threshold) and 0.0 <= threshold <= 1.0, source,
             "perception.score_threshold", "must be within 0 .. 1")
    _require(getattr(scenario.perception, "min_visible_pixels", 1) >= 1, source,
             "perception.min_visible_pixels", "must be >= 1")
    reach = getattr(scenario.perception, "decision_range", 0.0)
    _require(math.isfinite(reach) and reach >= 0.0, source, "perception.decision_range",
             "must be >= 0 metres (0: any distance)")
    tiles = getattr(scenario.perception, "tiles", 1)
    _require(isinstance(tiles, int) and 1 <= tiles <= 4, source, "perception.tiles",
             f"expected a whole number from 1 to 4, got {tiles!r}")
    decode = getattr(scenario.perception, "decode", "auto")
    _require(decode in AFFORDX_DECODES, source, "perception.decode",
             f"unknown head {decode!r} (known: {', '.join(AFFORDX_DECODES)})")
    for i, directive in enumerate(scenario.directives):
        add = directive.add_model
        if add is not None and "://" not in add.file:
            _require(Path(add.file).is_file(), source, f"directives[{i}].add_model.file",
                     f"no such model file {add.file!r}")


def runs_executor(scenario: Scenario) -> bool:
    """Whether the executor drives the robot (else the scenario's knots play back)."""
    return scenario.executor.enabled


def _validate_executor(scenario: Scenario, source: str) -> None:
    ex = scenario.executor
    _require(ex.grasp_mode in GRASP_MODES, source, "executor.grasp_mode",
             f"unknown grasp mode {ex.grasp_mode!r} (expected {' or '.join(GRASP_MODES)})")
    for name in ("max_objects", "max_grasps", "repeat", "task_count"):
        _require(1 <= getattr(ex, name) <= 10, source, f"executor.{name}", "must be 1 to 10")
    _require(0 <= ex.look_around_views <= 16, source, "executor.look_around_views",
             "must be 0 to 16")
    _require(0 <= ex.max_standoffs <= 6, source, "executor.max_standoffs", "must be 0 to 6")
    _require(0 <= ex.place_retries <= 4, source, "executor.place_retries", "must be 0 to 4")
    _require(0 <= ex.search_surfaces <= 16, source, "executor.search_surfaces", "must be 0 to 16")
    for name in ("look_around_step_deg", "lift_check", "hold_seconds", "grasp_reach",
                 "max_subtask_sim_s"):
        value = getattr(ex, name)
        _require(math.isfinite(value) and value > 0, source, f"executor.{name}",
                 "must be a positive number")
    _require(0.0 < ex.refind_threshold <= 1.0, source, "executor.refind_threshold",
             "must be within 0 .. 1")
    _require(0.0 <= ex.fallback_threshold <= 1.0, source, "executor.fallback_threshold",
             "must be within 0 .. 1 (0: off)")
    planning = scenario.planning
    _require(0.3 <= planning.standoff_distance <= 3.0, source, "planning.standoff_distance",
             "must be 0.3 to 3 m")
    _require(0.05 <= planning.velocity_scale <= 1.0, source, "planning.velocity_scale",
             "must be within 0.05 .. 1")
    if not runs_executor(scenario):
        return
    _require(scenario.robot.model == "mobile", source, "robot.model",
             "executor.enabled needs the mobile robot")
    _require(not scenario.robot.motion, source, "robot.motion",
             "must be empty when executor.enabled (the executor commands the robot)")
    _require(bool(scenario.task.goal.strip()), source, "task.goal",
             "executor.enabled needs a goal to decompose")
    _require("head" in scenario.cameras, source, "cameras",
             "the executor perceives through a camera named 'head'")
    _require(bool(scenario.task.goal_place), source, "task.goal_place",
             "the executor needs the furniture where served objects go")
    _require(ex.snapshot_camera == "" or ex.snapshot_camera in scenario.cameras, source,
             "executor.snapshot_camera", f"no camera named {ex.snapshot_camera!r}")
