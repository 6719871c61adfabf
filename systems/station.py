"""The station: plant + scene graph with room, furniture, robot, objects and cameras.

``build_station`` turns a validated scenario and its resolved layout into a Drake diagram.
Every rendered body carries a render label (Drake's default: the body index), and
``Station.labels`` maps each label back to what it is, so label images are ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, SceneGraph
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import ModelDirectives, Parser, ProcessModelDirectives
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex, QuaternionFloatingJoint, SpatialInertia
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.sensors import CameraConfig
from pydrake.trajectories import PiecewisePolynomial

from systems.commands import RobotCommandSource
from systems.grasp_modes import PALM_BODY, Attachment, add_attachment
from systems.cameras import (
    FrameRecorder,
    FrameSink,
    add_camera,
    add_renderers,
    connect_recorder,
    export_camera_ports,
    resolve_frame,
)
from systems.errors import ScenarioError
from systems.furniture import FurniturePiece
from perception.objects import ObjectSpec
from systems.layout import Layout, placed_spec
from systems.object_assets import object_sdf_path
from systems.user_assets import ModelFileSpec, UserObjectSpec, user_model_sdf
from systems.robot import GravityCompensation, RobotHandles, add_robot, command_vector
from systems.scene_geometry import floor_box
from systems.replay import EpisodeRecording, add_recording
from systems.robot import mount_transform, set_default_positions
from systems.scenario import JointKnot, RoomConfig, Scenario

ROOM_LABEL_KIND = "room"
FLOOR_COLOR = (0.55, 0.55, 0.52, 1.0)
# Angular damping of a free object's joint per unit of its largest principal moment (1/s).
SPIN_DAMPING_RATE = 2.0
WALL_COLOR = (0.86, 0.85, 0.80, 1.0)
FURNITURE_FRICTION = CoulombFriction(0.6, 0.5)


@dataclass(frozen=True)
class LabelInfo:
    """What a render label stands for: an object, a furniture piece, the robot or the room."""

    kind: str  # "object", "furniture", "robot" or "room"
    name: str
    category: str = ""
    variant: int = -1


@dataclass
class Station:
    """A built diagram and the handles later systems need."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    robot: RobotHandles
    layout: Layout
    labels: dict[int, LabelInfo]
    object_instances: dict[str, ModelInstanceIndex]
    recorders: dict[str, FrameRecorder] = field(default_factory=dict)
    # The settable joint commands (knot playback by default; the executor replaces them).
    commands: RobotCommandSource | None = None
    # The attach grasp mode's constraint pool (inactive until an object is attached).
    attachment: Attachment | None = None

    camera_configs: dict[str, CameraConfig] = field(default_factory=dict)
    # Joint logs and the optional Meshcat replay (systems/replay.py).
    recording: EpisodeRecording | None = None

    def object_body(self, name: str):
        """The object's (only) body: ``body`` for library and mesh objects, the model's own
        link for a user's model file."""
        return self.plant.get_body(self.plant.GetBodyIndices(self.object_instances[name])[0])

    def camera_pose(self, name: str, plant_context: Context) -> RigidTransform:
        """World pose of a camera's optical frame (x right, y down, z forward) now."""
        config = self.camera_configs[name]
        frame = resolve_frame(self.plant, config.X_PB.base_frame)
        return frame.CalcPoseInWorld(plant_context) @ config.X_PB.GetDeterministicValue()


def add_room(plant: MultibodyPlant, room: RoomConfig) -> None:
    """Floor and four walls, registered on the world body (render label 0).

    The floor reaches ``FLOOR_APRON`` beyond the walls and is ``FLOOR_DEPTH`` thick: an
    object knocked hard against a wall (a long umbrella swinging out of the fingers) can be
    pushed through a 10 cm slab of point contact; outside the floor it would fall for ever
    until the state is no longer finite. The floor is never seen from inside the room."""
    world = plant.world_body()
    sx, sy = room.size
    t, h = room.wall_thickness, room.wall_height
    boxes = [
        ("floor", *floor_box(room), FLOOR_COLOR),
        ("wall_east", ((sx + t) / 2, 0.0, h / 2), (t, sy + 2 * t, h), WALL_COLOR),
        ("wall_west", (-(sx + t) / 2, 0.0, h / 2), (t, sy + 2 * t, h), WALL_COLOR),
        ("wall_north", (0.0, (sy + t) / 2, h / 2), (sx, t, h), WALL_COLOR),
        ("wall_south", (0.0, -(sy + t) / 2, h / 2), (sx, t, h), WALL_COLOR),
    ]
    for name, center, size, color in boxes:
        X = RigidTransform(list(center))
        plant.RegisterVisualGeometry(world, X, Box(*size), f"room_{name}", np.array(color))
        plant.RegisterCollisionGeometry(world, X, Box(*size), f"room_{name}",
                                        FURNITURE_FRICTION)


def add_furniture(plant: MultibodyPlant, piece: FurniturePiece,
                  parser: Parser | None = None) -> int:
    """A welded body per piece so that each piece has its own render label.

    A user piece (``piece.model_file``) is parsed with ``parser`` and its first body
    welded; its other bodies, if any, keep their own joints.
    """
    X_WF = RigidTransform(RollPitchYaw(0.0, 0.0, piece.yaw), [piece.xy[0], piece.xy[1], 0.0])
    if piece.model_file:
        instance = user_model_instance(plant, parser or Parser(plant), piece.model_file,
                                       f"furniture_{piece.name}")
        body = plant.get_body(plant.GetBodyIndices(instance)[0])
        plant.WeldFrames(plant.world_frame(), body.body_frame(), X_WF)
        return int(body.index())
    instance = plant.AddModelInstance(f"furniture_{piece.name}")
    body = plant.AddRigidBody(piece.name, instance,
                              SpatialInertia.SolidBoxWithMass(10.0, *piece.size))
    plant.WeldFrames(plant.world_frame(), body.body_frame(), X_WF)
    for box in piece.boxes:
        X = RigidTransform(list(box.center))
        plant.RegisterVisualGeometry(body, X, Box(*box.size), box.name, np.array(piece.color))
        plant.RegisterCollisionGeometry(body, X, Box(*box.size), box.name, FURNITURE_FRICTION)
    return int(body.index())


def add_object_model(plant: MultibodyPlant, parser: Parser, spec: ObjectSpec, name: str,
                     cache_dir: Path | None = None):
    """A library object as a free body named ``name``; returns (model instance, body)."""
    if isinstance(spec, ModelFileSpec):
        instance = user_model_instance(plant, parser, spec.model_file, name)
        return instance, plant.get_body(plant.GetBodyIndices(instance)[0])
    if isinstance(spec, UserObjectSpec):
        path = user_model_sdf(spec, cache_dir)
    else:
        path = object_sdf_path(spec, cache_dir)
    (instance,) = parser.AddModels(str(path))
    plant.RenameModelInstance(instance, name)
    return instance, plant.GetBodyByName("body", instance)


def add_free_joint(plant: MultibodyPlant, body, X_WO: RigidTransform):
    """The object's six-dof joint to the world, with angular damping ``SPIN_DAMPING_RATE``
    times its largest principal moment of inertia (N m s).

    The discrete solver integrates a free body's gyroscopic term explicitly and gains energy
    each 10 ms step once the body spins at tens of rad/s: a pen dropped onto a desk bounces
    off at ~60 rad/s and, in free flight, spins up until the state is no longer finite.
    The solver treats joint damping implicitly, so this drag (a 1/s decay of a tumble,
    faster about a long thin object's own axis) takes the energy out again; a held or
    resting object turns too slowly to feel it."""
    M = body.default_spatial_inertia()
    moments = M.Shift(M.get_com()).CalcRotationalInertia().CalcPrincipalMomentsOfInertia()
    joint = plant.AddJoint(QuaternionFloatingJoint(
        f"{body.name()}_free", plant.world_frame(), body.body_frame(),
        angular_damping=SPIN_DAMPING_RATE * float(np.max(moments))))
    joint.SetDefaultPose(X_WO)
    return joint


def user_model_instance(plant: MultibodyPlant, parser: Parser, path: str, name: str):
    """The one model instance a user's SDFormat / URDF file (or cached model) adds, as ``name``."""
    instances = parser.AddModels(path)
    if len(instances) != 1:
        raise ValueError(f"{path}: holds {len(instances)} models; a scenario entry takes one")
    plant.RenameModelInstance(instances[0], name)
    return instances[0]


def _robot_mount(scenario: Scenario, layout: Layout) -> RigidTransform:
    robot = scenario.robot
    height = layout.piece(robot.mount_on).size[2] if robot.mount_on else 0.0
    return mount_transform(robot.base_xy, robot.base_yaw_deg, height)


def _knot_rows(scenario: Scenario) -> tuple[list[float], list[dict]]:
    """Times and full joint targets of the commanded motion, t = 0 first."""
    robot = scenario.robot
    state = {
        "base": (robot.base_xy[0], robot.base_xy[1], math.radians(robot.base_yaw_deg)),
        "head": math.radians(robot.head_tilt_deg),
        "arm": list(robot.arm),
        "gripper": robot.gripper_width,
    }
    times, rows = [0.0], [dict(state)]
    for knot in robot.motion:
        state = dict(state)
        _apply_knot(state, knot)
        times.append(knot.time)
        rows.append(state)
    return times, rows


def _apply_knot(state: dict, knot: JointKnot) -> None:
    if knot.base:
        state["base"] = (knot.base[0], knot.base[1], math.radians(knot.base[2]))
    if knot.arm:
        state["arm"] = list(knot.arm)
    if knot.head_tilt_deg is not None:
        state["head"] = math.radians(knot.head_tilt_deg)
    if knot.gripper_width is not None:
        state["gripper"] = knot.gripper_width


def knot_trajectories(scenario: Scenario, handles: RobotHandles) -> dict[str, PiecewisePolynomial]:
    """Trajectories per command group (systems.commands.GROUPS) from the scenario's knots."""
    times, rows = _knot_rows(scenario)
    values = {
        "base": [list(row["base"]) for row in rows],
        "head": [[row["head"]] for row in rows],
        "arm": [list(row["arm"]) for row in rows],
        "gripper": [[row["gripper"]] for row in rows],
    }
    if handles.base is None:
        values = {k: values[k] for k in ("arm", "gripper")}
    result = {}
    for group, samples in values.items():
        samples = np.array(samples, dtype=float).T
        if len(times) == 1:
            result[group] = PiecewisePolynomial(samples[:, :1])
        elif len(times) == 2:
            result[group] = PiecewisePolynomial.FirstOrderHold(times, samples)
        else:
            result[group] = PiecewisePolynomial.CubicShapePreserving(
                times, samples, zero_end_point_derivatives=True
            )
    return result


def _initial_positions(handles: RobotHandles, groups: dict[str, PiecewisePolynomial]
                       ) -> dict[ModelInstanceIndex, np.ndarray]:
    at = {name: trajectory.value(trajectory.start_time()).ravel()
          for name, trajectory in groups.items()}
    result = {}
    for instance in handles.instances:
        base = tuple(at["base"]) if instance == handles.base else None
        head = float(at["head"][0]) if instance == handles.base else 0.0
        result[instance] = command_vector(handles, instance, base, head, list(at["arm"]),
                                          float(at["gripper"][0]))
    return result


def build_station(scenario: Scenario, layout: Layout, *, frame_sink: FrameSink | None = None,
                  cache_dir: Path | None = None, source: str = "<scenario>") -> Station:
    """Assemble the diagram; ``frame_sink`` receives captured camera frames when given.

    Raises ScenarioError (naming ``source``) for references only the plant can check,
    such as a camera mounted on a frame that does not exist.
    """
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    parser = Parser(plant)
    parser.SetAutoRenaming(True)
    labels: dict[int, LabelInfo] = {0: LabelInfo(ROOM_LABEL_KIND, "room")}

    add_room(plant, scenario.room)
    if scenario.directives:
        ProcessModelDirectives(ModelDirectives(directives=scenario.directives), plant, parser)
    for piece in layout.furniture:
        labels[add_furniture(plant, piece, parser)] = LabelInfo("furniture", piece.name, piece.kind)

    handles = add_robot(plant, scenario.robot.model, _robot_mount(scenario, layout))
    for instance in handles.instances:
        for body_index in plant.GetBodyIndices(instance):
            labels[int(body_index)] = LabelInfo("robot", plant.get_body(body_index).name())

    object_instances: dict[str, ModelInstanceIndex] = {}
    for placed in layout.objects:
        spec = placed_spec(placed)
        instance, body = add_object_model(plant, parser, spec, placed.name, cache_dir)
        X_WO = RigidTransform(RollPitchYaw(0.0, 0.0, placed.yaw),
                              [placed.xyz[0], placed.xyz[1], placed.xyz[2] + 1e-3])
        if isinstance(spec, ModelFileSpec):  # the file's body frame is not at its bottom
            X_WO = X_WO @ RigidTransform(list(spec.body_offset))
        add_free_joint(plant, body, X_WO)
        object_instances[placed.name] = instance
        labels[int(body.index())] = LabelInfo("object", placed.name, placed.category,
                                              placed.variant)
    attachment = None
    if scenario.executor.grasp_mode == "attach" and object_instances:
        first = next(iter(object_instances.values()))
        attachment = add_attachment(plant, plant.GetBodyByName(PALM_BODY, handles.arm),
                                    plant.get_body(plant.GetBodyIndices(first)[0]))
    plant.Finalize()

    groups = knot_trajectories(scenario, handles)
    set_default_positions(plant, handles, _initial_positions(handles, groups))
    gravity = builder.AddNamedSystem("gravity_compensation", GravityCompensation(plant, handles))
    builder.Connect(plant.get_state_output_port(), gravity.get_input_port())
    commands = builder.AddNamedSystem("robot_commands", RobotCommandSource(handles, groups))
    for k, instance in enumerate(handles.instances):
        builder.Connect(commands.ports[instance], plant.get_desired_state_input_port(instance))
        builder.Connect(gravity.get_output_port(k), plant.get_actuation_input_port(instance))

    recorders: dict[str, FrameRecorder] = {}
    add_renderers(scene_graph, scenario.cameras)
    for name, config in scenario.cameras.items():
        try:
            sensor = add_camera(builder, plant, scene_graph, name, config)
        except RuntimeError as error:
            raise ScenarioError(source, f"cameras.{name}.X_PB.base_frame", str(error)) from None
        export_camera_ports(builder, name, sensor)
        if frame_sink is not None:
            recorder = builder.AddNamedSystem(f"recorder_{name}",
                                              FrameRecorder(name, config, frame_sink))
            connect_recorder(builder, sensor, recorder)
            recorders[name] = recorder
    recording = add_recording(builder, plant, scene_graph, list(handles.instances),
                              scenario.output, scenario.room)
    diagram = builder.Build()
    return Station(diagram=diagram, plant=plant, scene_graph=scene_graph, robot=handles,
                   layout=layout, labels=labels, object_instances=object_instances,
                   recorders=recorders, camera_configs=dict(scenario.cameras),
                   commands=commands, attachment=attachment, recording=recording)
