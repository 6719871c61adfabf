"""Our mobile manipulator in the plant: model loading, joint PD gains, gravity compensation.

The robot is two URDF models in ``assets/robot``: ``afx_base`` (planar x, y, yaw joints,
mast, tilting head camera) and ``afx_arm`` (7-DOF arm and a two-finger gripper), welded at
the base's ``arm_mount`` frame, or the arm alone welded to the world or a table top for the
fixed-base variant. Joints are driven by the plant's implicit PD actuators (stable at large
gains with SAP at a 10 ms step), with gravity compensation fed forward on the actuation port;
effort limits from the URDF clamp the total, which is what limits the gripper's force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex, ModelInstanceIndex, PdControllerGains
from pydrake.systems.framework import Context, LeafSystem, ValueProducer

ASSETS = Path(__file__).resolve().parent.parent / "assets"
BASE_URDF = ASSETS / "robot" / "afx_base.urdf"
ARM_URDF = ASSETS / "robot" / "afx_arm.urdf"

BASE_JOINTS = ("base_x", "base_y", "base_yaw", "head_tilt")
ARM_JOINTS = tuple(f"arm_joint_{i}" for i in range(1, 8))
FINGER_JOINTS = ("finger_left_joint", "finger_right_joint")
MAX_GRIPPER_WIDTH = 0.11  # two fingers of 0.055 m travel each
HEAD_HEIGHT = 1.39  # m, the head_tilt joint above the floor (afx_base.urdf)
HEAD_X = -0.17  # m, the head_tilt joint along the base's x
# Head tilts the executor and the room views command (radians; positive looks down), a
# degree inside the joint's -30..75 degree limits.
HEAD_TILT_RANGE = (math.radians(-29.0), math.radians(74.0))
BASE_CLEARANCE = 0.0  # the base link's own geometry already starts 2 cm above its frame

# PD gains (p, d) keyed by actuator name: Drake's drivers key gains by actuator, not joint.
PD_GAINS: dict[str, tuple[float, float]] = {
    "base_x_motor": (8000.0, 1500.0),
    "base_y_motor": (8000.0, 1500.0),
    "base_yaw_motor": (3000.0, 600.0),
    "head_tilt_motor": (60.0, 6.0),
    "arm_joint_1_motor": (1500.0, 120.0),
    "arm_joint_2_motor": (1500.0, 120.0),
    "arm_joint_3_motor": (800.0, 60.0),
    "arm_joint_4_motor": (800.0, 60.0),
    "arm_joint_5_motor": (300.0, 20.0),
    "arm_joint_6_motor": (200.0, 12.0),
    "arm_joint_7_motor": (80.0, 5.0),
    "finger_left_joint_motor": (2500.0, 40.0),
    "finger_right_joint_motor": (2500.0, 40.0),
}


@dataclass(frozen=True)
class RobotHandles:
    """Model instances of the robot in a plant, and the order of their actuated joints."""

    model: str  # "mobile" or "fixed"
    base: ModelInstanceIndex | None
    arm: ModelInstanceIndex

    @property
    def instances(self) -> tuple[ModelInstanceIndex, ...]:
        return (self.arm,) if self.base is None else (self.base, self.arm)

    def joint_names(self, instance: ModelInstanceIndex) -> tuple[str, ...]:
        """Actuated joints of an instance, in the order of its desired-state port."""
        return BASE_JOINTS if instance == self.base else ARM_JOINTS + FINGER_JOINTS


def add_robot(plant: MultibodyPlant, model: str, X_WMount: RigidTransform) -> RobotHandles:
    """Add the robot before ``Finalize()``; ``X_WMount`` places the fixed arm's base."""
    parser = Parser(plant)
    base = None
    if model == "mobile":
        (base,) = parser.AddModels(str(BASE_URDF))
    (arm,) = parser.AddModels(str(ARM_URDF))
    arm_base = plant.GetFrameByName("arm_base_link", arm)
    if base is not None:
        plant.WeldFrames(plant.GetFrameByName("arm_mount", base), arm_base)
    else:
        plant.WeldFrames(plant.world_frame(), arm_base, X_WMount)
    # GetJointActuatorIndices() is empty before Finalize(): walk all actuators instead.
    robot_instances = {i for i in (base, arm) if i is not None}
    for k in range(plant.num_actuators()):
        actuator = plant.get_mutable_joint_actuator(JointActuatorIndex(k))
        if actuator.model_instance() in robot_instances:
            p, d = PD_GAINS[actuator.name()]
            actuator.set_controller_gains(PdControllerGains(p=p, d=d))
    return RobotHandles(model=model, base=base, arm=arm)


def command_vector(
    handles: RobotHandles,
    instance: ModelInstanceIndex,
    base_pose: tuple[float, float, float] | None,
    head_tilt: float,
    arm: list[float],
    gripper_width: float,
) -> np.ndarray:
    """Joint positions for one instance's actuators from task-level quantities.

    ``base_pose`` is (x, y, yaw radians); ``gripper_width`` is split evenly between fingers.
    """
    if instance == handles.base:
        assert base_pose is not None
        return np.array([base_pose[0], base_pose[1], base_pose[2], head_tilt])
    half = float(np.clip(gripper_width, 0.0, MAX_GRIPPER_WIDTH)) / 2
    return np.concatenate([np.asarray(arm, dtype=float), [half, half]])


def set_default_positions(plant: MultibodyPlant, handles: RobotHandles,
                          commands: dict[ModelInstanceIndex, np.ndarray]) -> None:
    """Start the robot where it is commanded to be, so the first second is not a transient."""
    for instance, q in commands.items():
        for name, value in zip(handles.joint_names(instance), q):
            plant.GetJointByName(name, instance).set_default_positions([float(value)])


class SimulationDiverged(RuntimeError):
    """The integrated state became NaN or infinite."""


class GravityCompensation(LeafSystem):
    """Feed-forward torques that cancel gravity on the robot's actuated joints.

    One output port per robot instance, sized and ordered like that instance's actuation
    input port. It evaluates the plant's model on its own scratch context, once per state:
    the ports slice one cached vector.
    """

    def __init__(self, plant: MultibodyPlant, handles: RobotHandles):
        super().__init__()
        self._plant = plant
        self._scratch = plant.CreateDefaultContext()
        self._selection = plant.MakeActuationMatrix().T  # nu x nv, 0/1 entries
        self._state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        state_ticket = {self.input_port_ticket(self._state.get_index())}
        self._torques = self.DeclareCacheEntry(
            "gravity_compensation",
            ValueProducer(allocate=AbstractValue.Make(np.zeros(plant.num_actuators())).Clone,
                          calc=self._calc_all),
            prerequisites_of_calc=state_ticket,
        )
        for instance in handles.instances:
            indices = [int(i) for i in plant.GetJointActuatorIndices(instance)]
            self.DeclareVectorOutputPort(
                f"{plant.GetModelInstanceName(instance)}_actuation", len(indices),
                lambda context, output, indices=indices: output.SetFromVector(
                    self._torques.Eval(context)[indices]),
                prerequisites_of_calc={self._torques.ticket()},
            )

    def _calc_all(self, context: Context, value: AbstractValue) -> None:
        state = self._state.Eval(context)
        if not np.all(np.isfinite(state)):
            # Drake would abort the whole process here; an exception lets the episode record
            # where it stopped and keep what it produced.
            raise SimulationDiverged(f"the simulation diverged at t = {context.get_time():.3f} s: "
                                     "the plant state is no longer finite (an unstable contact)")
        self._plant.SetPositionsAndVelocities(self._scratch, state)
        tau_g = self._plant.CalcGravityGeneralizedForces(self._scratch)
        value.set_value(-(self._selection @ tau_g))


def mount_transform(xy: list[float], yaw_deg: float, height: float) -> RigidTransform:
    """World pose of the fixed arm's base: on the floor or on a table top."""
    return RigidTransform(RollPitchYaw(0.0, 0.0, math.radians(yaw_deg)),
                          [float(xy[0]), float(xy[1]), height])
