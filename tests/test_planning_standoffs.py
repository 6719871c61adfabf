"""Moving the base after a grasp failure: out-of-reach grasps come back with the failure,
``alternative_standoffs`` turns them (or other headings) into free base poses, and from the
first of them the same object is grasped."""

from __future__ import annotations

import math

import numpy as np

from pydrake.math import RigidTransform, RotationMatrix

from planning.grasp import (
    Grasp,
    GraspConfig,
    GraspPlan,
    UnreachableGrasps,
    alternative_standoffs,
    gripper_boxes_world,
    plan_grasps,
)
from planning.ik import IkConfig, solve_ik
from planning.navigation import ARM_MOUNT_XY, BasePlanner, OccupancyGrid
from planning.obstacles import ObstacleBox, boxes_overlap
from planning.robot_model import RobotPlacement
from planning.scene import PlanningScene
from systems.scenario import STOW_ARM_POSTURE
from tests.test_planning_grasp import TABLE, TABLE_TOP, posed_mesh, view_cloud

WALLS = [ObstacleBox((2.55, 0.0, 1.2), (0.1, 4.2, 2.4)), ObstacleBox((-2.55, 0.0, 1.2),
                                                                     (0.1, 4.2, 2.4)),
         ObstacleBox((0.0, 2.05, 1.2), (5.0, 0.1, 2.4)), ObstacleBox((0.0, -2.05, 1.2),
                                                                     (5.0, 0.1, 2.4))]
# A small table under the object (posed_mesh's default place): the robot can stand on
# every side of it.
SMALL_TOP = ObstacleBox((0.62, -0.14, TABLE_TOP - 0.015), (0.4, 0.4, 0.03), 0.0, "table_top")
SMALL_TABLE = ObstacleBox((0.62, -0.14, TABLE_TOP / 2), (0.4, 0.4, TABLE_TOP), 0.0, "table")
FAR = np.array([-0.65, 0.0, 0.0])  # facing the table from 1.1 m: beyond the arm's reach
QUICK = GraspConfig(max_ik_attempts=6)


def _planner() -> BasePlanner:
    return BasePlanner(OccupancyGrid.from_boxes(WALLS + [SMALL_TABLE], (-2.5, -2.0, 2.5, 2.0),
                                                0.05))


def _mount(pose: np.ndarray) -> np.ndarray:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return pose[:2] + [c * ARM_MOUNT_XY[0] - s * ARM_MOUNT_XY[1],
                       s * ARM_MOUNT_XY[0] + c * ARM_MOUNT_XY[1]]


def _turn(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def test_reach_failure_suggests_a_standoff_from_which_the_grasp_is_reachable() -> None:
    mesh = posed_mesh("box", 3)
    viewpoint = np.array([FAR[0] - 0.12, 0.0, 1.39])
    cloud = view_cloud(mesh, viewpoint)
    far_scene = PlanningScene(RobotPlacement.mobile(*FAR, 0.5), [SMALL_TOP])
    failure = plan_grasps(cloud, None, viewpoint=viewpoint, furniture=[SMALL_TOP],
                          support_z=TABLE_TOP, scene=far_scene, config=QUICK)
    assert isinstance(failure, UnreachableGrasps), failure
    assert failure.kind == "no_grasp" and "reachable" in failure.reason
    assert 0 < len(failure.grasps) <= QUICK.max_ik_attempts
    assert all(g.q_grasp is None for g in failure.grasps)

    planner = _planner()
    target = cloud.mean(axis=0)[:2]
    poses = alternative_standoffs(planner, target, FAR, grasps=failure.grasps, count=2)
    assert poses, "no alternative standoff"
    for pose in poses:
        assert planner.pose_free(pose) and planner.state_free(pose)
        assert np.linalg.norm(pose[:2] - FAR[:2]) > 0.1 or _turn(pose[2], FAR[2]) > 0.6
    # From the first suggestion the arm's mount is within reach of the object and the same
    # cloud gives reachable grasps.
    assert np.linalg.norm(_mount(poses[0]) - target) < 0.75
    near_scene = PlanningScene(RobotPlacement.mobile(*poses[0], 0.7), [SMALL_TOP])
    plan = plan_grasps(cloud, None, viewpoint=viewpoint, furniture=[SMALL_TOP],
                       support_z=TABLE_TOP, scene=near_scene)
    assert isinstance(plan, GraspPlan), plan
    assert plan.grasps[0].q_grasp is not None and plan.grasps[0].q_pregrasp is not None
    assert near_scene.config_free(plan.grasps[0].q_pregrasp)


def _side_grasp(point: np.ndarray, approach_yaw: float) -> Grasp:
    """A level grasp at ``point`` approaching along heading ``approach_yaw``."""
    z = np.array([math.cos(approach_yaw), math.sin(approach_yaw), 0.0])
    y = np.array([-z[1], z[0], 0.0])
    R = RotationMatrix(np.column_stack([np.cross(y, z), y, z]))
    return Grasp(RigidTransform(R, point), 0.05, 0.07, 1.0, np.vstack([point, point]), 1.0)


def test_grasp_facing_standoff_looks_along_the_approach() -> None:
    planner = _planner()
    target = np.array([0.62, -0.14])
    current = np.array([-0.04, 0.0, 0.0])  # facing +x, the mount 0.5 m from the target
    for yaw in (math.radians(90.0), math.radians(-135.0)):
        grasp = _side_grasp(np.array([0.62, -0.14, 0.85]), yaw)
        poses = alternative_standoffs(planner, target, current, grasps=[grasp], count=1)
        assert len(poses) == 1
        pose = poses[0]
        assert planner.pose_free(pose) and planner.state_free(pose)
        assert _turn(pose[2], yaw) <= 2 * math.pi / 32 + 1e-9  # within a heading bin
        # a level approach: the arm's mount 0.65 m (where blocked 0.6, 0.5 or 0.4 m) behind
        # the grasp point along the approach, on the 5 cm lattice
        behind = grasp.pose.translation()[:2] - _mount(pose)
        assert 0.35 < np.linalg.norm(behind) < 0.69
        assert _turn(math.atan2(behind[1], behind[0]), yaw) < 0.3


def test_other_headings_are_free_distinct_and_skip_visited_poses() -> None:
    planner = _planner()
    target = np.array([0.62, -0.14])
    current = np.array([-0.04, 0.0, 0.0])
    poses = alternative_standoffs(planner, target, current, count=3)
    assert len(poses) == 3
    headings = [current[2]] + [p[2] for p in poses]
    for i, pose in enumerate(poses):
        assert planner.pose_free(pose) and planner.state_free(pose)
        # the arm's mount 0.5 m (up to 0.7 m where blocked) from the target, facing it
        offset = target - _mount(pose)
        assert 0.45 <= np.linalg.norm(offset) <= 0.75
        assert _turn(math.atan2(offset[1], offset[0]), pose[2]) < 0.45
        assert all(_turn(pose[2], h) >= math.radians(40.0) - 1e-9 for h in headings[: i + 1])
    # smallest turn first
    turns = [_turn(p[2], current[2]) for p in poses]
    assert turns[0] <= turns[-1]
    again = alternative_standoffs(planner, target, current, count=3, visited=poses[:1])
    assert again and all(np.linalg.norm(p[:2] - poses[0][:2]) > 1e-6 for p in again)


def test_a_board_above_the_object_leaves_grasps_from_the_side() -> None:
    """From above scores best; with a board 2 cm over the (27 cm tall) box every such grasp
    collides, and the 300 collision checks must still reach the level approaches (checked
    in score order alone, all 300 collide)."""
    mesh = posed_mesh("box", 3)
    top = float(mesh.bounds[1, 2])
    board = ObstacleBox((0.62, -0.14, top + 0.03), (0.5, 0.5, 0.02), 0.0, "board")
    viewpoint = np.array([-0.12, 0.0, 1.39])
    cloud = view_cloud(mesh, viewpoint)
    plan = plan_grasps(cloud, None, viewpoint=viewpoint, furniture=[TABLE, board],
                       support_z=TABLE_TOP)  # scored best first, every check from above fails
    assert isinstance(plan, GraspPlan), plan
    for grasp in plan.grasps:
        assert grasp.approach[2] > -0.9  # not from above
        for name, centre, R, half in gripper_boxes_world(grasp.pose, grasp.opening, 0.10):
            assert not boxes_overlap(centre, R, half, np.asarray(board.center),
                                     board.rotation(), board.half), name


def test_a_grasp_from_the_side_out_of_reach_gets_a_standoff_further_back() -> None:
    """build_workspace seed 7: with the arm's mount 0.49 m from a 10 cm pencil cup on a
    table, grasps approaching 30 degrees down onto its top from left of the arm had no IK
    solution, and the grasp-facing poses at 0.5 m gave none either. From 0.15 m further
    back along the approach the arm reaches it; a steeper approach keeps 0.5 m."""
    planner = BasePlanner(OccupancyGrid.from_boxes(WALLS, (-2.5, -2.0, 2.5, 2.0), 0.05))
    current = np.array([-0.2, -0.6, 1.375])
    point = np.array([-0.065, 0.015, 0.83])  # 0.49 m from the mount, straight ahead

    def grasp(elevation_deg: float) -> Grasp:
        yaw = math.atan2(*(point[:2] - _mount(current))[::-1]) + math.radians(20.0)
        e = math.radians(elevation_deg)
        z = np.array([math.cos(e) * math.cos(yaw), math.cos(e) * math.sin(yaw), -math.sin(e)])
        y = np.cross(z, [0.0, 0.0, 1.0])
        y /= np.linalg.norm(y)
        R = RotationMatrix(np.column_stack([np.cross(y, z), y, z]))
        return Grasp(RigidTransform(R, point), 0.08, 0.1, 1.0, np.vstack([point, point]), 1.0)

    def reachable(pose: np.ndarray, g: Grasp) -> bool:
        scene = PlanningScene(RobotPlacement.mobile(*pose, 0.7), [])
        q = solve_ik(scene, g.pose, g.opening, np.array(STOW_ARM_POSTURE), IkConfig(),
                     np.random.default_rng(0))
        return not hasattr(q, "reason")

    side = grasp(30.0)
    assert not reachable(current, side)
    pose = alternative_standoffs(planner, point[:2], current, grasps=[side], count=1)[0]
    assert 0.6 < np.linalg.norm(point[:2] - _mount(pose)) < 0.69
    assert reachable(pose, side)
    steep = grasp(60.0)
    pose = alternative_standoffs(planner, point[:2], current, grasps=[steep], count=1)[0]
    assert np.linalg.norm(point[:2] - _mount(pose)) < 0.56
