"""The planning plant: our robot at its planning pose among obstacle boxes, with a checker.

Planning keeps its own plant, separate from the simulated one, so that obstacles can be what
was perceived rather than the truth: furniture boxes, clutter voxel columns, and the target
object's voxels on a body of its own (so the gripper may touch it while grasping). The
mobile base and the head are welded at the planning pose, which leaves the arm and fingers
as the plant's only joints; Drake's ``SceneGraphCollisionChecker`` answers configuration and
edge queries with a padding per robot body, and accepts the grasped object as a shape
attached to the palm while carrying.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Box, Convex
from pydrake.common import Parallelism
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import SpatialInertia
from pydrake.planning import RobotDiagramBuilder, SceneGraphCollisionChecker
from scipy.spatial import ConvexHull, QhullError

from planning.obstacles import ObstacleBox
from planning.robot_model import (
    ARM_JOINTS,
    ARM_URDF,
    BASE_JOINTS,
    BASE_URDF,
    FINGER_BODIES,
    FINGER_JOINTS,
    GRIPPER,
    HEAD_JOINT,
    PALM_BODY,
    TCP_FRAME,
    JointLimits,
    RobotPlacement,
    arm_limits,
    urdf_with_fixed_joints,
)

HELD_GROUP = "held_object"
PLACED_GROUP = "placed_object"


@dataclass(frozen=True)
class SceneConfig:
    """Collision paddings per robot part and the edge resolution of the checker."""

    edge_step_size: float = 0.02  # rad between checked configurations along an edge
    arm_padding: float = 0.015  # arm links vs the world
    palm_padding: float = 0.005  # palm, wrist flange and a held object vs the world
    finger_padding: float = 0.0005  # pads vs the world near a grasp or a place (table tops)
    free_finger_padding: float = 0.01  # pads vs the world in free-space moves


class PlanningScene:
    """A planning plant and collision checker for one robot placement and obstacle set."""

    def __init__(self, placement: RobotPlacement, furniture: Sequence[ObstacleBox] = (),
                 clutter: Sequence[ObstacleBox] = (), target: Sequence[ObstacleBox] = (),
                 config: SceneConfig = SceneConfig(), *,
                 hulls: Sequence[np.ndarray] = (), target_hulls: Sequence[np.ndarray] = ()):
        """``furniture`` and ``clutter`` are static boxes, ``target`` the voxels of the
        object to grasp; ``hulls`` / ``target_hulls`` are point sets (N, 3, world) whose
        convex hulls are further obstacles / target parts (known object geometry)."""
        self.placement = placement
        self.config = config
        self.furniture = tuple(furniture)
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        parser = builder.parser()
        if placement.is_mobile:
            x, y, yaw = placement.base_pose
            text = urdf_with_fixed_joints(BASE_URDF, {BASE_JOINTS[0]: x, BASE_JOINTS[1]: y,
                                                      BASE_JOINTS[2]: yaw,
                                                      HEAD_JOINT: placement.head_tilt})
            (base,) = parser.AddModelsFromString(text, "urdf")
            (arm,) = parser.AddModels(str(ARM_URDF))
            plant.WeldFrames(plant.GetFrameByName("arm_mount", base),
                             plant.GetFrameByName("arm_base_link", arm))
        else:
            (arm,) = parser.AddModels(str(ARM_URDF))
            plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("arm_base_link", arm),
                             RigidTransform(placement.mount))
        world = plant.world_body()
        friction = CoulombFriction(0.5, 0.5)
        for k, box in enumerate(list(self.furniture) + list(clutter)):
            plant.RegisterCollisionGeometry(world, _pose(box), Box(*box.size),
                                            f"obstacle_{k}_{box.name}", friction)
        for k, points in enumerate(hulls):
            plant.RegisterCollisionGeometry(world, RigidTransform(), _hull(points, f"hull_{k}"),
                                            f"hull_{k}", friction)
        self.target_body = None
        if len(target) or len(target_hulls):
            instance = plant.AddModelInstance("target_obstacle")
            self.target_body = plant.AddRigidBody(
                "target_obstacle", instance, SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1))
            plant.WeldFrames(plant.world_frame(), self.target_body.body_frame())
            for k, box in enumerate(target):
                plant.RegisterCollisionGeometry(self.target_body, _pose(box), Box(*box.size),
                                                f"target_{k}", friction)
            for k, points in enumerate(target_hulls):
                plant.RegisterCollisionGeometry(self.target_body, RigidTransform(),
                                                _hull(points, f"target_hull_{k}"),
                                                f"target_hull_{k}", friction)
        plant.Finalize()
        self.diagram = builder.Build()
        self.plant = plant
        self.arm = arm
        self.tcp_frame = plant.GetFrameByName(TCP_FRAME, arm)
        self.palm_body = plant.GetBodyByName(PALM_BODY, arm)
        self.limits: JointLimits = arm_limits(plant)
        self.arm_indices = np.array([plant.GetJointByName(n, arm).position_start()
                                     for n in ARM_JOINTS])
        self.finger_indices = np.array([plant.GetJointByName(n, arm).position_start()
                                        for n in FINGER_JOINTS])
        self.num_positions = plant.num_positions()
        self.robot_bodies = [plant.get_body(i) for i in plant.GetBodyIndices(arm)]
        base = SceneGraphCollisionChecker(
            model=self.diagram, robot_model_instances=[arm],
            edge_step_size=config.edge_step_size, env_collision_padding=config.arm_padding,
            self_collision_padding=0.0, implicit_context_parallelism=Parallelism(1),
        )
        self._finger_bodies = [plant.GetBodyByName(name, arm) for name in FINGER_BODIES]
        for body in self._finger_bodies:
            base.SetPaddingOneRobotBodyAllEnvironmentPairs(body.index(),
                                                           config.free_finger_padding)
        for name in (PALM_BODY, "arm_link_7"):
            base.SetPaddingOneRobotBodyAllEnvironmentPairs(
                plant.GetBodyByName(name, arm).index(), config.palm_padding)
        # One checker per collision mode (clones differ in filters and the held shape):
        # switching modes is then free, while changing a checker's filters or shapes costs
        # time in proportion to the scene's geometry.
        self._checkers = {"free": base}
        self._base = base
        self._mode = "free"
        self._held_key: tuple | None = None
        self._ik_context = None
        self._checker_contexts: dict[str, object] = {}
        self._context = self.diagram.CreateDefaultContext()
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        # gripper_tcp is a URDF link of its own, welded to the palm: ask the plant.
        self.X_PalmTcp = self.tcp_frame.CalcPose(self._plant_context,
                                                 self.palm_body.body_frame())

    def _checker_for(self, mode: str) -> SceneGraphCollisionChecker:
        """Touching and holding modes: the target filtered out, pads allowed near tables."""
        if mode not in self._checkers:
            checker = self._base.Clone()
            for body in self._finger_bodies:
                checker.SetPaddingOneRobotBodyAllEnvironmentPairs(body.index(),
                                                                  self.config.finger_padding)
            if self.target_body is not None:
                matrix = checker.GetFilteredCollisionMatrix().copy()
                t = int(self.target_body.index())
                for body in self.robot_bodies:
                    matrix[int(body.index()), t] = matrix[t, int(body.index())] = 1
                checker.SetCollisionFilterMatrix(matrix)
            self._checkers[mode] = checker
        return self._checkers[mode]

    @property
    def checker(self) -> SceneGraphCollisionChecker:
        """The collision checker of the current mode (free, touch_target or holding)."""
        return self._checkers[self._mode]

    @property
    def holding(self) -> bool:
        return self._mode == "holding"

    # ------------------------------------------------------------------ configurations
    def full_q(self, arm_q: np.ndarray, width: float) -> np.ndarray:
        """Plant positions from seven arm angles and a gripper width."""
        q = np.zeros(self.num_positions)
        q[self.arm_indices] = arm_q
        q[self.finger_indices] = GRIPPER.finger_position(width)
        return q

    def arm_q(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(q)[self.arm_indices]

    def tcp_pose(self, q: np.ndarray) -> RigidTransform:
        """World pose of the tool frame at plant positions ``q``."""
        self.plant.SetPositions(self._plant_context, q)
        return self.tcp_frame.CalcPoseInWorld(self._plant_context)

    # ------------------------------------------------------------------ collision modes
    def ignore_target(self, ignore: bool) -> None:
        """Let the robot touch (or not) the target object's voxels (ends holding)."""
        mode = "touch_target" if ignore else "free"
        self._checker_for(mode)
        self._mode = mode

    def attach(self, points_W: np.ndarray, X_WTcp: RigidTransform, support_z: float | None,
               clearance: float = 0.008) -> None:
        """Carry an object: its cloud's hull (cut ``clearance`` above its support) on the palm.

        The target's voxels stop counting as obstacles while it is held.
        """
        pts = np.asarray(points_W, dtype=float)
        key = (pts.shape, float(pts.sum()), tuple(np.round(X_WTcp.GetAsMatrix4().ravel(), 9)),
               support_z, clearance)
        checker = self._checker_for("holding")
        self._mode = "holding"
        if key == self._held_key:
            return
        if support_z is not None:
            pts = pts[pts[:, 2] >= support_z + clearance]
        checker.RemoveAllAddedCollisionShapes(HELD_GROUP)
        self._checker_contexts.pop("holding", None)
        if len(pts) >= 4:
            X_PalmW = (X_WTcp @ self.X_PalmTcp.inverse()).inverse()
            local = (X_PalmW.GetAsMatrix4() @ np.c_[pts, np.ones(len(pts))].T)[:3]
            try:  # hand Drake the hull's vertices only
                checker.AddCollisionShapeToBody(HELD_GROUP, self.palm_body,
                                                _hull(local.T, "held_object"), RigidTransform())
            except (RuntimeError, QhullError):  # flat hull: carry without its geometry
                pass
        self._held_key = key

    def release(self) -> None:
        """Stop carrying (the held shape stays on the holding checker for next time)."""
        self._mode = "free"

    def set_down(self, points_W: np.ndarray) -> None:
        """The object just let go of, where it now stands: an obstacle of the free mode.

        The scene at the goal was seen before the object got there, so without it the way
        back to the stow posture went through it (build_workspace seed 6: the stow swept a
        mug 28 cm in from the desk's edge onto the floor). The touching mode, which the
        retreat from between the pads uses, stays without it; a later call replaces it.
        """
        for mode in ("touch_target", "holding"):  # clones of the free checker: made first
            self._checker_for(mode)
        checker = self._checkers["free"]
        checker.RemoveAllAddedCollisionShapes(PLACED_GROUP)
        self._checker_contexts.pop("free", None)
        points = np.asarray(points_W, dtype=float)
        if len(points) < 4:
            return
        try:
            checker.AddCollisionShapeToBody(PLACED_GROUP, self.plant.world_body(),
                                            _hull(points, "placed_object"), RigidTransform())
        except (RuntimeError, QhullError):  # a flat hull: nothing the arm could sweep off
            pass

    # ------------------------------------------------------------------ queries
    def config_free(self, q: np.ndarray) -> bool:
        return bool(self.checker.CheckConfigCollisionFree(q))

    def edge_free(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        return bool(self.checker.CheckEdgeCollisionFree(q1, q2))

    def plant_context_for_ik(self):
        """The root context IK solves in and its plant context (created once: a context of
        a scene with hundreds of obstacle boxes is not cheap)."""
        if self._ik_context is None:
            self._ik_context = self.diagram.CreateDefaultContext()
        return self._ik_context, self.plant.GetMyMutableContextFromRoot(self._ik_context)

    def checker_context(self):
        """A standalone context of the current checker, for collision constraints."""
        if self._mode not in self._checker_contexts:
            self._checker_contexts[self._mode] = self.checker.MakeStandaloneModelContext()
        return self._checker_contexts[self._mode]


def _hull(points: np.ndarray, label: str) -> Convex:
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    vertices = pts[ConvexHull(pts).vertices]
    return Convex(np.ascontiguousarray(vertices.T), label)


def _pose(box: ObstacleBox) -> RigidTransform:
    return RigidTransform(RotationMatrix.MakeZRotation(box.yaw), list(box.center))
