"""The robot as the planners see it: joints, limits, gripper geometry, and its URDF models.

Everything the planners assume about the robot lives here, in one place: the joint names,
the acceleration limits (URDFs carry position, velocity and effort limits but no
acceleration limits, so we choose them), and the gripper's collision boxes, which are read
off ``assets/robot/afx_arm.urdf``. Position and velocity limits are read from a plant, never
copied, so they follow the URDF.
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant

ASSETS = Path(__file__).resolve().parents[1] / "assets"
BASE_URDF = ASSETS / "robot" / "afx_base.urdf"
ARM_URDF = ASSETS / "robot" / "afx_arm.urdf"

ARM_JOINTS = tuple(f"arm_joint_{i}" for i in range(1, 8))
FINGER_JOINTS = ("finger_left_joint", "finger_right_joint")
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
HEAD_JOINT = "head_tilt"
TCP_FRAME = "gripper_tcp"
PALM_BODY = "gripper_palm"
FINGER_BODIES = ("finger_left", "finger_right")

# Acceleration limits (chosen: the URDF has none). Arm joints: about 2 s to reach full speed
# on the big joints, faster on the wrist, which the PD gains in systems/robot.py track
# comfortably; base: gentle, so objects on a tray would not slide.
ARM_ACCELERATION_LIMITS = np.array([2.0, 2.0, 2.5, 2.5, 4.0, 4.0, 4.0])  # rad/s^2
FINGER_ACCELERATION_LIMIT = 0.5  # m/s^2
BASE_ACCELERATION_LIMITS = np.array([0.5, 0.5, 1.0])  # m/s^2, m/s^2, rad/s^2

# Arm posture planners start IK from: elbow up, gripper in front of the shoulder.
ARM_READY_POSTURE = np.array([0.0, 0.6, 0.0, -1.6, 0.0, 1.0, 0.0])


@dataclass(frozen=True)
class GripperGeometry:
    """Collision boxes of the parallel-jaw gripper in the tool frame ``gripper_tcp``.

    Tool frame: +z is the approach axis (pointing from the palm to the fingertips), y the
    closing axis, x the pads' width. Numbers from afx_arm.urdf: palm box 0.06 x 0.16 x 0.04
    at 0.02 above the palm frame; pads 0.02 x 0.015 x 0.07 starting 0.04 above the palm
    frame, their inner faces 1 mm outside the joint's travel; tcp 0.09 above the palm frame,
    2 cm short of the fingertips; wrist (links 6 and 7) cylinders of radius <= 0.05 m.
    """

    max_opening: float = 0.11
    pad_size: tuple[float, float, float] = (0.02, 0.015, 0.07)
    pad_z_range: tuple[float, float] = (-0.05, 0.02)  # along tcp z
    pad_inner_offset: float = 0.001  # inner face sits 1 mm beyond the joint position
    palm_size: tuple[float, float, float] = (0.06, 0.16, 0.04)
    palm_center_z: float = -0.07
    wrist_size: tuple[float, float, float] = (0.10, 0.10, 0.126)
    wrist_center_z: float = -0.153

    @property
    def fingertip_z(self) -> float:
        return self.pad_z_range[1]

    @property
    def palm_face_z(self) -> float:
        return self.palm_center_z + self.palm_size[2] / 2

    def finger_position(self, width: float) -> float:
        """Joint position of each finger for a commanded width (as systems.robot splits it)."""
        return float(np.clip(width / 2.0, 0.0, self.max_opening / 2.0))

    def boxes(self, width: float) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """(name, centre in tcp frame, full size) of every gripper box at a pad ``width``."""
        half = self.finger_position(width) + self.pad_inner_offset
        pad_y = half + self.pad_size[1] / 2
        pad_z = 0.5 * (self.pad_z_range[0] + self.pad_z_range[1])
        return [
            ("palm", np.array([0.0, 0.0, self.palm_center_z]), np.array(self.palm_size)),
            ("wrist", np.array([0.0, 0.0, self.wrist_center_z]), np.array(self.wrist_size)),
            ("finger_left", np.array([0.0, pad_y, pad_z]), np.array(self.pad_size)),
            ("finger_right", np.array([0.0, -pad_y, pad_z]), np.array(self.pad_size)),
        ]


GRIPPER = GripperGeometry()


@dataclass(frozen=True)
class JointLimits:
    """Position, velocity and acceleration limits of a set of joints (symmetric rates)."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def scaled(self, velocity_scale: float = 1.0, acceleration_scale: float = 1.0) -> "JointLimits":
        """The same limits with rates scaled (planning config's velocity_scale)."""
        return JointLimits(self.names, self.lower, self.upper, self.velocity * velocity_scale,
                           self.acceleration * acceleration_scale)


def joint_limits(plant: MultibodyPlant, names: tuple[str, ...],
                 acceleration: np.ndarray) -> JointLimits:
    """Limits of single-DOF joints read from a plant (which read them from the URDF)."""
    joints = [plant.GetJointByName(name) for name in names]
    return JointLimits(
        names=tuple(names),
        lower=np.array([j.position_lower_limits()[0] for j in joints]),
        upper=np.array([j.position_upper_limits()[0] for j in joints]),
        velocity=np.array([j.velocity_upper_limits()[0] for j in joints]),
        acceleration=np.asarray(acceleration, dtype=float).copy(),
    )


def arm_limits(plant: MultibodyPlant) -> JointLimits:
    """The seven arm joints' limits."""
    return joint_limits(plant, ARM_JOINTS, ARM_ACCELERATION_LIMITS)


def base_limits() -> JointLimits:
    """The holonomic base's x, y, yaw limits, read from afx_base.urdf."""
    plant = MultibodyPlant(0.0)
    from pydrake.multibody.parsing import Parser

    Parser(plant).AddModels(str(BASE_URDF))
    plant.Finalize()
    return joint_limits(plant, BASE_JOINTS, BASE_ACCELERATION_LIMITS)


def _origin(joint: ElementTree.Element) -> RigidTransform:
    origin = joint.find("origin")
    xyz = [0.0, 0.0, 0.0]
    rpy = [0.0, 0.0, 0.0]
    if origin is not None:
        xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
        rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
    return RigidTransform(RollPitchYaw(rpy), xyz)


def urdf_with_fixed_joints(path: Path, positions: dict[str, float]) -> str:
    """URDF text in which the named joints are welded at the given positions.

    Planning models weld the mobile base at the planning pose and the head at its tilt, so
    that the plant's configuration is the arm's alone; the geometry stays that of the URDF.
    """
    root = ElementTree.parse(path).getroot()
    found = set()
    for joint in root.findall("joint"):
        name = joint.get("name")
        if name not in positions:
            continue
        found.add(name)
        axis_el = joint.find("axis")
        axis = np.array([float(v) for v in (axis_el.get("xyz") if axis_el is not None
                                             else "1 0 0").split()])
        value = float(positions[name])
        if joint.get("type") == "prismatic":
            motion = RigidTransform(axis * value)
        else:
            motion = RigidTransform(_axis_rotation(axis, value), [0.0, 0.0, 0.0])
        X = _origin(joint) @ motion
        for child in list(joint):
            if child.tag in ("origin", "axis", "limit", "dynamics"):
                joint.remove(child)
        joint.set("type", "fixed")
        origin = ElementTree.SubElement(joint, "origin")
        origin.set("xyz", " ".join(f"{v:.9g}" for v in X.translation()))
        origin.set("rpy", " ".join(f"{v:.9g}" for v in RollPitchYaw(X.rotation()).vector()))
    missing = set(positions) - found
    if missing:
        raise ValueError(f"{path.name}: no joints named {sorted(missing)}")
    for transmission in root.findall("transmission"):
        joint = transmission.find("joint")
        if joint is not None and joint.get("name") in positions:
            root.remove(transmission)
    return ElementTree.tostring(root, encoding="unicode")


def _axis_rotation(axis: np.ndarray, angle: float) -> RotationMatrix:
    from pydrake.common.eigen_geometry import AngleAxis

    unit = axis / np.linalg.norm(axis)
    return RotationMatrix(AngleAxis(angle, unit))


@dataclass(frozen=True)
class RobotPlacement:
    """Where the arm stands while planning: on the mobile base at a pose, or welded.

    ``base_pose`` (x, y, yaw) and ``head_tilt`` for the mobile robot; ``mount`` (a 4x4
    world pose of ``arm_base_link``) for the fixed-base arm.
    """

    base_pose: tuple[float, float, float] | None = None
    head_tilt: float = 0.5
    mount: np.ndarray | None = None

    @staticmethod
    def mobile(x: float, y: float, yaw: float, head_tilt: float = 0.5) -> "RobotPlacement":
        return RobotPlacement(base_pose=(float(x), float(y), float(yaw)), head_tilt=head_tilt)

    @staticmethod
    def fixed(X_WMount: np.ndarray | RigidTransform) -> "RobotPlacement":
        matrix = X_WMount.GetAsMatrix4() if isinstance(X_WMount, RigidTransform) else X_WMount
        return RobotPlacement(mount=np.asarray(matrix, dtype=float))

    @property
    def is_mobile(self) -> bool:
        return self.mount is None
