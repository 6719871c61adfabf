"""Grasp planning on single-view clouds of library objects, checked against the true mesh."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree

from perception.objects import generate_object
from planning.failures import PlanningFailure
from planning.grasp import GraspConfig, GraspPlan, gripper_boxes_world, plan_grasps
from planning.obstacles import ObstacleBox, boxes_overlap, points_in_box
from planning.robot_model import RobotPlacement
from planning.scene import PlanningScene

TABLE_TOP = 0.75
TABLE = ObstacleBox((0.7, 0.0, TABLE_TOP - 0.015), (0.8, 1.2, 0.03), 0.0, "table_top")
VIEWPOINT = np.array([-0.12, 0.0, 1.39])  # the head camera of a base at the origin
FRICTION_CONE_COS = math.cos(math.radians(40.0))


def posed_mesh(category: str, variant: int, xy=(0.62, -0.14), yaw: float = 0.5,
               seed: int = 1) -> trimesh.Trimesh:
    """A library object standing on the table top at ``xy``, turned by ``yaw``."""
    mesh = generate_object(category, variant, seed).combined_mesh().copy()
    X = np.eye(4)
    X[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    X[:3, 3] = [xy[0], xy[1], TABLE_TOP]
    mesh.apply_transform(X)
    return mesh


def view_cloud(mesh: trimesh.Trimesh, viewpoint: np.ndarray, samples: int = 30000,
               pixel: float = 0.0015, seed: int = 0) -> np.ndarray:
    """Surface points a camera at ``viewpoint`` sees: dense samples kept by a z-buffer of
    ``pixel``-sized cells at the object's distance (nearest surface per cell)."""
    points, _ = trimesh.sample.sample_surface(mesh, samples, seed=seed)
    d = points - viewpoint
    forward = points.mean(axis=0) - viewpoint
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    depth = d @ forward
    scale = pixel / np.median(depth)
    cells = np.floor(np.column_stack([d @ right, d @ up]) / depth[:, None] / scale).astype(int)
    order = np.lexsort((depth, cells[:, 1], cells[:, 0]))
    first = np.ones(len(order), dtype=bool)
    first[1:] = np.any(cells[order][1:] != cells[order][:-1], axis=1)
    nearest = depth[order][first][np.cumsum(first) - 1]
    keep = np.zeros(len(points), dtype=bool)
    keep[order[depth[order] <= nearest + 0.002]] = True
    return points[keep]


def true_normals(mesh: trimesh.Trimesh, points: np.ndarray, samples: int = 60000) -> np.ndarray:
    """Face normals of the true surface nearest to each point."""
    surface, faces = trimesh.sample.sample_surface(mesh, samples, seed=3)
    _, index = cKDTree(surface).query(points)
    return mesh.face_normals[faces[index]]


def _check_grasp(mesh: trimesh.Trimesh, plan: GraspPlan) -> None:
    grasp = plan.grasps[0]
    axis = grasp.closing_axis
    # Antipodal on the true surface: both contact normals lie along the closing axis.
    normals = true_normals(mesh, grasp.contacts)
    assert np.all(np.abs(normals @ axis) >= FRICTION_CONE_COS), np.abs(normals @ axis)
    assert 0.0 < grasp.width < grasp.opening <= 0.11
    # Collision-free: no true surface point inside the gripper (pads open, swept back along
    # the approach to the pre-grasp pose), and the gripper clear of the table top.
    surface, _ = trimesh.sample.sample_surface(mesh, 40000, seed=5)
    for name, centre, R, half in gripper_boxes_world(grasp.pose, grasp.opening, 0.10):
        assert not np.any(points_in_box(surface, centre, R, half)), name
        assert not boxes_overlap(centre, R, half, np.asarray(TABLE.center), TABLE.rotation(),
                                 TABLE.half), name


@pytest.mark.parametrize("category, variant", [("box", 3), ("mug", 0), ("pen", 0)])
def test_grasps_are_antipodal_and_collision_free(category: str, variant: int) -> None:
    mesh = posed_mesh(category, variant)
    cloud = view_cloud(mesh, VIEWPOINT)
    plan = plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE], support_z=TABLE_TOP)
    assert isinstance(plan, GraspPlan), plan
    scores = [g.score for g in plan.grasps]
    assert scores == sorted(scores, reverse=True)
    _check_grasp(mesh, plan)


def test_grasp_is_reachable_by_the_arm() -> None:
    mesh = posed_mesh("box", 3)
    cloud = view_cloud(mesh, VIEWPOINT)
    scene = PlanningScene(RobotPlacement.mobile(0.0, 0.0, 0.0, 0.7), [TABLE])
    plan = plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE], support_z=TABLE_TOP,
                       scene=scene)
    assert isinstance(plan, GraspPlan), plan
    grasp = plan.grasps[0]
    assert grasp.q_grasp is not None and grasp.q_pregrasp is not None
    reached = scene.tcp_pose(grasp.q_grasp)
    assert np.linalg.norm(reached.translation() - grasp.pose.translation()) < 0.002
    assert scene.config_free(grasp.q_pregrasp)


def test_too_wide_and_empty_objects_fail_typed() -> None:
    wide = view_cloud(posed_mesh("box", 0), VIEWPOINT)  # 0.15 x 0.20 m: wider than 0.11 m
    result = plan_grasps(wide, None, viewpoint=VIEWPOINT, furniture=[TABLE], support_z=TABLE_TOP)
    assert isinstance(result, PlanningFailure) and result.kind == "no_grasp"
    empty = plan_grasps(np.zeros((3, 3)), None)
    assert isinstance(empty, PlanningFailure) and empty.kind == "bad_input"
    far = view_cloud(posed_mesh("box", 3, xy=(2.5, 0.0)), VIEWPOINT)
    scene = PlanningScene(RobotPlacement.mobile(0.0, 0.0, 0.0, 0.7))
    unreachable = plan_grasps(far, None, viewpoint=VIEWPOINT, support_z=TABLE_TOP, scene=scene)
    assert isinstance(unreachable, PlanningFailure) and unreachable.kind == "no_grasp"
    assert "reachable" in unreachable.reason



@pytest.mark.parametrize("variant, seed", [(0, 1), (5, 1)])
def test_a_phone_seen_edge_on_is_grasped_across_its_width_with_the_pads_down_its_sides(
        variant: int, seed: int) -> None:
    """Its long sides run along the line of sight and its bevelled edges tilt the normals,
    so the ordinary face-edge test finds nothing; the flat-object fallback grasps across the
    width from above with the fingertips just above the table."""
    mesh = posed_mesh("phone", variant, yaw=0.0, seed=seed)
    cloud = view_cloud(mesh, VIEWPOINT)
    plain = GraspConfig(flat_height=0.0, slab_height=0.0)  # neither flat-object treatment
    assert isinstance(plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE],
                                  support_z=TABLE_TOP, config=plain), PlanningFailure)
    plan = plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE], support_z=TABLE_TOP)
    assert isinstance(plan, GraspPlan), plan
    for grasp in plan.grasps:
        assert grasp.approach[2] < -0.95  # from above
        assert abs(grasp.closing_axis[1]) > 0.95  # yaw 0: across the width, along y
        assert abs(grasp.width - mesh.extents[1]) < 0.01
        fingertips = grasp.pose.translation()[2] - 0.02  # GRIPPER.fingertip_z along the approach
        assert TABLE_TOP + 0.001 <= fingertips <= TABLE_TOP + 0.004


@pytest.mark.parametrize("variant,yaw,seed", [(0, 0.0, 1), (0, 0.0, 2), (1, -2.55, 2), (2, 2.0, 1)])
def test_a_thin_phone_gets_grasps_with_the_pads_down_its_sides(variant: int, yaw: float,
                                                               seed: int) -> None:
    """Phones 7.4-8 mm thick in the poses where the top-face seeds alone gave the fingertips
    no lower than 2 mm under the top face (the pads on the upper bevel): one of the grasps
    returned now has them within 4 mm of the table."""
    mesh = posed_mesh("phone", variant, yaw=yaw, seed=seed)
    cloud = view_cloud(mesh, VIEWPOINT)
    plan = plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE], support_z=TABLE_TOP,
                       config=GraspConfig(max_grasps=8), rng=np.random.default_rng(seed))
    assert isinstance(plan, GraspPlan), plan
    fingertips = [g.pose.translation()[2] - 0.02 for g in plan.grasps if g.approach[2] < -0.95]
    assert fingertips and TABLE_TOP + 0.001 <= min(fingertips) <= TABLE_TOP + 0.004, \
        [round(1000 * (f - TABLE_TOP), 1) for f in fingertips]


def test_a_phone_seen_from_above_gets_grasps_with_the_pads_down_its_sides() -> None:
    """A rendered head-camera view of build_workspace seed 14's phone (7.6 mm, on the side
    table, seen 48 degrees from above: nearly all top face). The usual tests passed 10
    candidates there, all but one with the fingertips 6 mm up, over its upper bevel only, and
    the robot failed four grasps in a row. Offered beside them on a slab, the lenient
    flat-depth candidates give most grasps returned the fingertips 2 mm above the table."""
    view = np.load(Path(__file__).parent / "fixtures" / "views" / "phone_side_table_seed14.npz")
    points = view["object_points"].astype(float)
    top = float(view["support_top"])
    centre = points.mean(axis=0)
    side_table = ObstacleBox((centre[0], centre[1], top - 0.015), (0.6, 0.6, 0.03), 0.0, "top")
    plan = plan_grasps(points, None, viewpoint=view["viewpoint"].astype(float),
                       furniture=[side_table], support_z=top, config=GraspConfig(max_grasps=8),
                       rng=np.random.default_rng(0))
    assert isinstance(plan, GraspPlan), plan
    fingertips = [g.pose.translation()[2] - 0.02 - top for g in plan.grasps
                  if g.approach[2] < -0.95]
    low = [f for f in fingertips if 0.001 <= f <= 0.003]
    assert len(low) > len(fingertips) / 2, [round(1000 * f, 1) for f in fingertips]


def test_a_thin_phone_is_grasped_across_its_middle_from_its_footprint_rectangle() -> None:
    """build_workspace seed 16's 7.4 mm phone as the head camera saw it (fixture README):
    the sampled candidates were 0-2 and pinched it near one end. The footprint-rectangle
    candidates put the pads on its long sides at its middle, square to them, the fingertips
    2 mm above the side table; without the slab treatment (``slab_height`` 0) none is that
    central."""
    view = np.load(Path(__file__).parent / "fixtures" / "views" / "phone_side_table_seed16.npz")
    points = view["object_points"].astype(float)
    top = float(view["support_top"])
    centre = points.mean(axis=0)
    side_table = ObstacleBox((centre[0], centre[1], top - 0.015), (0.6, 0.6, 0.03), 0.0, "top")
    short_axis = np.array([-math.sin(-2.55), math.cos(-2.55), 0.0])  # the phone's yaw

    def central(config: GraspConfig) -> list:
        plan = plan_grasps(points, None, viewpoint=view["viewpoint"].astype(float),
                           furniture=[side_table], support_z=top, config=config,
                           rng=np.random.default_rng(0))
        grasps = plan.grasps if isinstance(plan, GraspPlan) else []
        return [g for g in grasps
                if np.linalg.norm(g.pose.translation()[:2] - centre[:2]) < 0.01
                and abs(g.closing_axis @ short_axis) > math.cos(math.radians(10.0))]

    assert not central(GraspConfig(max_grasps=8, slab_height=0.0))
    best = central(GraspConfig(max_grasps=8))
    assert best
    for grasp in best:
        assert grasp.approach[2] < -0.99
        assert 0.055 <= grasp.width <= 0.07  # the phone is 6.4 cm across
        assert top + 0.001 <= grasp.pose.translation()[2] - 0.02 <= top + 0.003


def _tilted_thin(grasps: list) -> list:
    return [g for g in grasps if g.width < 0.02 and abs(g.closing_axis[2]) > math.sin(
        math.radians(15.5))]


def test_rim_pinches_of_a_pencil_cup_off_its_walls_normal_are_tried_last() -> None:
    """build_workspace seed 7's pencil cup (fixture README): its rim was pinched with the
    closing axis 30 degrees off the horizontal, so that far off the normal of its upright
    wall, ahead of its body grasps, and neither such grasp lifted it."""
    view = np.load(Path(__file__).parent / "fixtures" / "views" / "pencil_cup_table_seed7.npz")
    points = view["object_points"].astype(float)
    top = float(view["support_top"])
    centre = points.mean(axis=0)
    table = ObstacleBox((centre[0], centre[1], top - 0.015), (0.8, 0.8, 0.03), 0.0, "top")

    def grasps(config: GraspConfig) -> list:
        plan = plan_grasps(points, None, viewpoint=view["viewpoint"].astype(float),
                           furniture=[table], support_z=top, config=config,
                           rng=np.random.default_rng(0))
        assert isinstance(plan, GraspPlan), plan
        return plan.grasps

    assert _tilted_thin(grasps(GraspConfig(max_grasps=60, off_sheet_penalty=0.0))[:10])
    ranked = grasps(GraspConfig(max_grasps=60))
    assert not _tilted_thin(ranked[:30])
    assert sum(g.width > 0.06 for g in ranked[:30]) >= 25  # across the body


def test_pinches_off_a_walls_normal_are_kept_where_a_bowl_has_no_others() -> None:
    """Pinches off a wall's normal are tried last, not dropped: some bowls' rims end
    upright, and such pinches are their only grasps (dropping them, or limiting thin runs'
    closing axes to 15 degrees off level as e84ab16 did, lost both bowls of the planning
    benchmark). A rim that flares out stands square to a tilted closing axis."""
    def rim_pinches(variant: int) -> list:
        mesh = posed_mesh("bowl", variant)
        plan = plan_grasps(view_cloud(mesh, VIEWPOINT), None, viewpoint=VIEWPOINT,
                           furniture=[TABLE], support_z=TABLE_TOP,
                           config=GraspConfig(max_grasps=60))
        assert isinstance(plan, GraspPlan), plan
        return _tilted_thin(plan.grasps)

    upright = rim_pinches(2)
    assert upright and all(g.score < 0 for g in upright)  # all penalised, all kept
    flared = rim_pinches(1)
    assert flared and all(g.score > 1 for g in flared)


def test_a_teacup_whose_best_candidates_pinch_its_wall_still_gets_enough_grasps() -> None:
    """Most of a teacup's best-scored candidates pinch its wall with one pad inside the cup,
    where its convex hull (the solid it collides as) stands: the first 300 checked held 2
    and 3 free grasps here. Checking goes on until as many as asked for are free, and they
    include grasps across its body."""
    for yaw in (0.0, -2.55):
        cloud = view_cloud(posed_mesh("cup", 3, yaw=yaw), VIEWPOINT)
        plan = plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE],
                           support_z=TABLE_TOP, config=GraspConfig(max_grasps=8))
        assert isinstance(plan, GraspPlan), plan
        assert len(plan.grasps) == 8
        assert max(g.width for g in plan.grasps) > 0.05


@pytest.mark.parametrize("variant", [0, 1, 4])  # ballpoint, pencil, gel pen
def test_a_pen_lying_down_is_pinched_with_the_pads_past_its_barrels_widest_line(
        variant: int) -> None:
    """From the top-face seeds alone the fingertips stop about half-way down the barrel,
    where a closing pad's edge rolls a pen out; the best grasp reaches lower."""
    mesh = posed_mesh("pen", variant)
    cloud = view_cloud(mesh, VIEWPOINT)
    plan = plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE], support_z=TABLE_TOP)
    assert isinstance(plan, GraspPlan), plan
    best = plan.grasps[0]
    height = mesh.bounds[1, 2] - TABLE_TOP
    fingertips = best.pose.translation()[2] - 0.02  # GRIPPER.fingertip_z along the approach
    assert best.approach[2] < -0.95
    assert TABLE_TOP + 0.001 <= fingertips <= TABLE_TOP + 0.35 * height, (fingertips - TABLE_TOP,
                                                                         height)


def test_pad_coverage_changes_nothing_but_thin_runs_of_low_objects() -> None:
    """A tealight (16 mm high, 38 mm across) and a mug get the same grasps with the
    coverage term as without it."""
    for category, variant in (("candle", 2), ("mug", 0)):
        cloud = view_cloud(posed_mesh(category, variant), VIEWPOINT)
        plans = [plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE],
                             support_z=TABLE_TOP, config=GraspConfig(weight_coverage=w))
                 for w in (0.0, 0.8)]
        poses = [[g.pose.GetAsMatrix4() for g in plan.grasps] for plan in plans]
        np.testing.assert_allclose(poses[0], poses[1])
