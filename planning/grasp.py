"""Antipodal grasps for the parallel-jaw gripper on a segmented (single-view) object cloud.

Candidates are sampled on the object's points: a seed point's normal (open3d, local PCA)
gives the closing axis, projected orthogonal to each of a few approach directions (from
above, tilted, and level, from the viewer's side); from above also the local footprint's
narrow direction (cutlery lying flat shows only its top). For each candidate the points
between the pads are projected on the closing axis; the run of points containing the seed
(split at gaps a finger fits into) sets the contact width and centres the gripper on it, so
thin things (a pen, a handle, a laptop lid) work the same way as bodies. Candidates are then

1. kept if the width fits the opening, both contact bands hold points and are antipodal
   (normals along the closing axis within a friction cone; thin rods and sheets and edges
   of faces square to the approach judged by their shape where normals cannot tell),
2. scored by antipodality, approach preference (from above, from the robot's side),
   closeness to the object's vertical axis and contact support,
3. rejected if the gripper (palm, wrist, pads at the pre-grasp opening), swept back along
   the approach by the pre-grasp distance, contains object or scene points, overlaps a
   furniture or obstacle box, or comes near the object's solid (the convex hull of its seen
   points with their hidden back and underside),
4. kept only if the arm reaches the grasp and its pre-grasp pose (IK in a PlanningScene).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from scipy.spatial import ConvexHull, QhullError, cKDTree
from trimesh.bounds import oriented_bounds_2D

from perception.pointcloud import PointCloud, estimate_normals, local_spreads, voxel_downsample
from planning.failures import PlanningFailure
from planning.ik import IkConfig, solve_ik, translated
from planning.navigation import ARM_MOUNT_XY, BasePlanner
from planning.obstacles import ObstacleBox, boxes_overlap
from planning.robot_model import GRIPPER, GripperGeometry
from planning.scene import PlanningScene


@dataclass(frozen=True)
class GraspConfig:
    """Sampling density, clearances and scoring weights of the grasp planner."""

    object_voxel: float = 0.005  # m, object cloud downsampling
    max_object_points: int = 1200  # random subset above this, for speed
    scene_voxel: float = 0.006  # m, scene cloud downsampling for the collision test
    normal_radius: float = 0.012  # m, PCA neighbourhood for normals
    num_seeds: int = 120  # seed points sampled on the object
    # The seed's coordinate along the tool's z axis: 0.018 puts it 2 mm from the fingertips
    # (flat things on a table), -0.03 deep between the pads.
    seed_depths: tuple[float, ...] = (0.018, 0.008, -0.005, -0.02, -0.035)
    elevations_deg: tuple[float, ...] = (90.0, 60.0, 30.0, 0.0)  # approach below horizontal
    azimuths_deg: tuple[float, ...] = (0.0, -45.0, 45.0)  # about the viewer's direction
    max_closing_tilt_deg: float = 30.0  # closing axes within this of the horizontal
    # Thin runs of an upright object (walls, rims, handles) pass on their shape, which does
    # not show how the wall stands to the closing axis. Where the points within
    # ``sheet_radius`` of the contacts' middle form a sheet (their second spread at least
    # ``sheet_ratio`` times the least) whose normal lies further than ``max_sheet_angle_deg``
    # from the closing axis, the score drops by ``off_sheet_penalty``: such pinches are tried
    # after all others. (Seed 7's pencil cup: rim pinches 25-32 degrees off the wall's normal
    # were tried before its body grasps, and none lifted it. Removed outright, they took with
    # them the only grasps of two bowls in the planning benchmark, whose rims end upright.)
    sheet_radius: float = 0.015  # m
    sheet_ratio: float = 2.5
    max_sheet_angle_deg: float = 20.0
    off_sheet_penalty: float = 3.0
    footprint_radius: float = 0.03  # m: neighbourhood whose footprint gives a closing axis
    clearance: float = 0.01  # m per side when opening before the grasp
    min_clearance: float = 0.004  # m per side, the least accepted
    finger_gap: float = 0.02  # m: a gap this wide along the closing axis takes a finger
    thin_width: float = 0.02  # m: runs thinner than this are judged by shape, not normals
    facing_cos: float = 0.9  # contact band normals this close to the approach: a face edge
    along_face_sin: float = 0.25  # ... and this square to the closing axis
    # Flat things lying down (a phone, 8-16 mm with bevelled edges) seen edge-on: the normal
    # neighbourhood spans top, bevel and side, so the band normals tilt 30-45 degrees and the
    # face-edge test above rejects both long edges. Below ``flat_height``, when no candidate
    # is found otherwise, one more seed depth puts the fingertips ``flat_tip_gap`` above the
    # support, the pads over the whole side, and there (only there: shallower pads slip) the
    # test takes such tilted bands. (Offered beside the others, these outscored deeper grasps
    # of a phone and failed to lift it in the simulation; on a slab, see ``slab_height``,
    # nothing reaches deeper, and they are offered beside the others.)
    flat_height: float = 0.025  # m above the support
    flat_tip_gap: float = 0.002  # m
    flat_facing_cos: float = 0.7
    flat_along_face_sin: float = 0.6
    pad_width: float = 0.02  # m, the pads' extent across the closing axis
    contact_band: float = 0.004  # m: points this close to an extreme are contacts
    min_contact_points: int = 2
    friction_cone_deg: float = 40.0  # normals within this of the closing axis
    pregrasp_distance: float = 0.10  # m back along the approach
    # Clearances to furniture: a little more than the planning scene's paddings (0.5 and 5 mm)
    # so that the IK solution, within its tolerance, is collision-free there too.
    finger_margin: float = 0.001  # m, pads vs furniture (table tops: flat objects need it low)
    palm_margin: float = 0.006  # m, palm and wrist vs furniture
    max_checked: int = 300  # candidates collision-checked, best first
    # ... and up to this many while fewer than ``max_grasps`` are free: on a teacup most of
    # the best-scored candidates pinch its wall with a pad inside its (solid) hull, and the
    # first 300 held 0-8 free grasps (build_workspace seed 16: none, 16 in the first 1200).
    max_checked_scarce: int = 1200
    # ... but at most this many in a row from one approach direction: the top-scored
    # approach (from above) must not use up the budget where only a level grasp is free.
    per_approach_block: int = 25
    max_free: int = 60  # stop collision checks once this many are free
    # m: object points this near the grasp form the hull of its solid (a table-top object
    # whole: parts such as a tray's two handles collide as one convex hull in simulation).
    hull_radius: float = 0.45
    hidden_max: float = 0.04  # m: the deepest hidden back assumed behind the seen front
    hull_margin: float = 0.004  # m the pads keep off that hull
    palm_hull_margin: float = 0.002  # m the palm and wrist keep off it
    max_grasps: int = 4  # reachable grasps returned
    max_ik_attempts: int = 24  # candidates sent to IK at most
    weight_antipodal: float = 1.0
    weight_approach: float = 0.6
    weight_centre: float = 4.0  # per metre from the object's centre axis
    weight_support: float = 0.3
    # How far along the approach the pads cover a thin run (under ``thin_width``) of a low
    # object (under ``flat_height``), up to ``full_coverage``: a friction hold on a pen's
    # barrel needs the pads past its widest line. Elsewhere every candidate gets the full
    # term: rewarding depth everywhere put the fingertips over a 16 mm tealight 1 mm above
    # the table (2-4 mm before), and 3 of 4 tealight runs then lost it at the grasp or the
    # place (none of 3 before).
    weight_coverage: float = 0.8
    full_coverage: float = 0.03  # m
    # Slabs, objects lower than this (a phone or a tablet lying down), get the depth with the
    # fingertips ``flat_tip_gap`` above the support for runs of any width, not only thin ones,
    # and the lenient flat-depth candidates beside the others, not only when there are none:
    # from the usual seed depths the fingertips over a 7.6 mm phone end 2 mm below its top
    # face, the pads pinch its upper bevel only, and a quarter of the best grasps offered
    # were such (in the sweeps thin phones were lifted and held in 11 of 38 attempts, those
    # from 14 mm up in 32 of 32).
    slab_height: float = 0.012  # m
    # A slab's candidates from its footprint rectangle (``_slab_candidates``): pad centres
    # this far along its length from the middle, closing axes turned this far from square.
    slab_shifts: tuple[float, ...] = (0.0, -0.01, 0.01, -0.02, 0.02)  # m
    slab_turns_deg: tuple[float, ...] = (0.0, -8.0, 8.0)


@dataclass
class Grasp:
    """A grasp: the tool pose in world, the contact width, the pre-grasp opening, a score.

    ``q_grasp`` / ``q_pregrasp`` (plant positions of the PlanningScene) are set when the
    grasp was checked for reachability.
    """

    pose: RigidTransform
    width: float
    opening: float
    score: float
    contacts: np.ndarray  # (2, 3) world contact points, low and high side of the closing axis
    antipodality: float
    q_grasp: np.ndarray | None = None
    q_pregrasp: np.ndarray | None = None

    @property
    def approach(self) -> np.ndarray:
        return self.pose.rotation().matrix()[:, 2]

    @property
    def closing_axis(self) -> np.ndarray:
        return self.pose.rotation().matrix()[:, 1]

    def pregrasp_pose(self, distance: float) -> RigidTransform:
        return translated(self.pose, -distance * self.approach)


@dataclass
class GraspPlan:
    """Ranked grasps (best first) and how many candidates each stage kept."""

    grasps: list[Grasp]
    counts: dict[str, int] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class UnreachableGrasps(PlanningFailure):
    """``no_grasp`` from this base pose although collision-free grasps exist: they come back
    (best first, without IK solutions) so that the executor can move the base and try
    again; :func:`alternative_standoffs` turns them into base poses."""

    grasps: tuple[Grasp, ...] = ()


def _as_points(cloud: PointCloud | np.ndarray | None) -> np.ndarray:
    if cloud is None:
        return np.zeros((0, 3))
    points = cloud.points if isinstance(cloud, PointCloud) else np.asarray(cloud, dtype=float)
    points = points.reshape(-1, 3)
    return points[np.all(np.isfinite(points), axis=1)]


def approach_directions(towards: np.ndarray, config: GraspConfig) -> np.ndarray:
    """Unit approach vectors (M, 3): from above, tilted and level, on the viewer's side."""
    h = np.array([towards[0], towards[1], 0.0])
    h = h / np.linalg.norm(h) if np.linalg.norm(h) > 1e-6 else np.array([1.0, 0.0, 0.0])
    directions = []
    for elevation in config.elevations_deg:
        e = math.radians(elevation)
        for azimuth in (config.azimuths_deg if elevation < 89.0 else (0.0,)):
            a = math.radians(azimuth)
            c, s = math.cos(a), math.sin(a)
            ha = np.array([c * h[0] - s * h[1], s * h[0] + c * h[1], 0.0])
            directions.append(math.cos(e) * ha + np.array([0.0, 0.0, -math.sin(e)]))
    return np.array(directions)


def plan_grasps(
    object_cloud: PointCloud | np.ndarray,
    scene_cloud: PointCloud | np.ndarray | None = None,
    *,
    viewpoint: np.ndarray | None = None,
    furniture: Sequence[ObstacleBox] = (),
    support_z: float | None = None,
    scene: PlanningScene | None = None,
    q_seed: np.ndarray | None = None,
    config: GraspConfig = GraspConfig(),
    gripper: GripperGeometry = GRIPPER,
    rng: np.random.Generator | None = None,
) -> GraspPlan | PlanningFailure:
    """Ranked, collision-free (and, given a ``scene``, reachable) grasps of an object.

    Clouds are in the world frame. ``viewpoint`` (the camera position) orients normals and
    sets the side approaches come from; ``furniture`` boxes are the known static world;
    ``support_z`` is the height of the surface the object stands on (default: its lowest
    point).
    """
    rng = rng or np.random.default_rng(0)
    started = time.perf_counter()
    raw = _as_points(object_cloud)
    if len(raw) < 10:
        return PlanningFailure("bad_input", f"the object cloud has {len(raw)} points (< 10)")
    # Thin objects (a pen is 1 cm across) need finer voxels and normal neighbourhoods.
    thickness = _smallest_extent(raw)
    voxel = float(np.clip(thickness / 5.0, 0.002, config.object_voxel))
    points = voxel_downsample(PointCloud(raw), voxel).points
    if len(points) < 10:
        points = raw
    if len(points) > config.max_object_points:
        points = points[rng.choice(len(points), config.max_object_points, replace=False)]
    centroid = points.mean(axis=0)
    view = np.asarray(viewpoint, dtype=float) if viewpoint is not None else None
    radius = float(np.clip(3.0 * voxel, 0.006, config.normal_radius))
    normals = estimate_normals(points, radius,
                               viewpoint=view if view is not None else centroid + [0, 0, 1.0])
    towards = centroid - view if view is not None else np.array([1.0, 0.0, 0.0])
    approaches = approach_directions(towards, config)
    reach = float(np.max(np.linalg.norm(points - centroid, axis=1))) + 0.45
    furniture = [box for box in furniture  # only pieces the gripper can get to here
                 if np.linalg.norm(np.asarray(box.center) - centroid) <= reach
                 + float(np.linalg.norm(box.half))]
    support = float(np.min(points[:, 2])) if support_z is None else float(support_z)
    height = float(points[:, 2].max() - support)
    hidden = float(np.clip(0.5 * height, 0.0, config.hidden_max))
    # the seed depth (tool z of the seed) that puts a top-face seed's fingertips just above the support
    flat_depth = (gripper.fingertip_z - (height - config.flat_tip_gap)
                  if height < config.flat_height else None)
    # A pen or a spoon lying down, pinched from above with its top-face seeds, gets the
    # pad tips only about half-way down: the pad edge then rides on the barrel's widest line
    # and a closing finger rolls it out (a gel pen flew off the table). Pads reaching to
    # ``flat_tip_gap`` above the support hold it on their faces.
    is_slab = height < config.slab_height
    candidates = _geometric_candidates(points, normals, centroid, approaches, config, gripper,
                                       rng, towards, furniture, view, hidden,
                                       thin_depth=flat_depth,
                                       is_slab=is_slab)
    if flat_depth is not None and (not candidates or is_slab):
        # only then: where both exist the others hold better, except on a slab, whose pads
        # can reach no lower than these
        candidates = sorted(candidates + _geometric_candidates(
            points, normals, centroid, approaches, replace(config, seed_depths=()), gripper,
            rng, towards, furniture, view, hidden, flat_depth), key=lambda g: -g.score)
    if is_slab:
        candidates = sorted(candidates + _slab_candidates(points, support, towards, config,
                                                          gripper, furniture),
                            key=lambda g: -g.score)
    counts = {"object_points": int(len(points)), "geometric": len(candidates)}
    t_geometry = time.perf_counter()
    scene_points = _as_points(scene_cloud)
    if len(scene_points):
        scene_points = voxel_downsample(PointCloud(scene_points), config.scene_voxel).points
    tree = cKDTree(scene_points) if len(scene_points) else None

    solid = solid_points(points, view, support, config.hidden_max)
    spheres = (np.array([box.center for box in furniture]).reshape(-1, 3),
               np.array([float(np.linalg.norm(box.half)) for box in furniture]))
    hulls: dict = {}  # local hulls by 2 cm cell of the tool position
    free: list[Grasp] = []
    checked = 0
    for grasp in _interleave_approaches(candidates, config.per_approach_block)[
            : max(config.max_checked, config.max_checked_scarce)]:
        if checked >= config.max_checked and len(free) >= config.max_grasps:
            break
        checked += 1
        if _gripper_free(grasp, points, solid, scene_points, tree, furniture, spheres, hulls,
                         config, gripper):
            free.append(grasp)
            if len(free) >= config.max_free:
                break
    free.sort(key=lambda g: -g.score)
    counts["collision_free"] = len(free)
    t_collision = time.perf_counter()
    seconds = {"geometry": t_geometry - started, "collision": t_collision - t_geometry}
    if not free:
        reason = ("no antipodal candidate fits the gripper" if not candidates else
                  f"all {checked} candidates collide")
        return PlanningFailure("no_grasp", f"{reason} ({len(points)} object points)")
    if scene is None:
        counts["reachable"] = len(free)
        seconds["ik"] = 0.0
        return GraspPlan(free[: config.max_grasps], counts, seconds)
    reachable = []
    for grasp in free[: config.max_ik_attempts]:
        checked = reach_grasp(scene, grasp, q_seed, config.pregrasp_distance, rng)
        if checked is not None:
            reachable.append(checked)
            if len(reachable) >= config.max_grasps:
                break
    counts["reachable"] = len(reachable)
    seconds["ik"] = time.perf_counter() - t_collision
    if not reachable:
        tried = min(len(free), config.max_ik_attempts)
        return UnreachableGrasps("no_grasp", f"{len(free)} collision-free grasps, none of the "
                                             f"best {tried} reachable by the arm",
                                 tuple(free[:tried]))
    return GraspPlan(reachable, counts, seconds)


SIDE_APPROACH_SIN = math.sin(math.radians(45.0))  # approaches less steep than this: from the side


def alternative_standoffs(planner: BasePlanner, target_xy: Sequence[float],
                          current: Sequence[float], *, grasps: Sequence[Grasp] = (),
                          distance: float = 0.5,
                          reference_xy: Sequence[float] = ARM_MOUNT_XY,
                          extra: Sequence[float] = (0.0, 0.05, 0.1, 0.15, 0.2),
                          min_turn_deg: float = 40.0, min_shift: float = 0.1,
                          count: int = 3, visited: Sequence[Sequence[float]] = (),
                          side_back: float = 0.15,
                          ) -> list[np.ndarray]:
    """Other free base poses to grasp the target from, best first, after a grasp failed.

    A real executor moves the base rather than give up. First, for each grasp that was
    collision-free but out of reach (best first; see :class:`UnreachableGrasps`) and comes
    from the side, poses facing along its approach with ``reference_xy`` (the arm's mount)
    ``distance`` (then 0.1 m more, 0.1 m less) behind the grasp point: the arm then reaches
    straight out along it. For an approach less than 45 degrees below level, ``side_back``
    more first: the wrist then stands back along the approach, and from 0.5 m an approach
    30 degrees down onto the top of a 10 cm pencil cup on a table was out of the arm's
    reach for every heading left of the arm (build_workspace seed 7; from 0.57 m all were
    in reach). Then poses facing the target from other headings (a view round
    occluders, onto another side of the object, with other unseen space), the smallest turn
    first, ``distance`` (or, where blocked, ``distance + extra[k]``) from it; last, the
    current heading from ``distance``, 0.1 m further and nearer. Every pose is on
    ``planner``'s lattice, free, and turned ``min_turn_deg`` from ``current``, the
    ``visited`` poses and the others (the grasp-facing and nearer/further poses: or moved
    ``min_shift`` metres).
    """
    target = np.asarray(target_xy, dtype=float)[:2]
    ref = np.asarray(reference_xy, dtype=float)
    bins = planner.config.yaw_bins
    min_turn = math.radians(min_turn_deg)

    def turn(a: float, b: float) -> float:
        return abs((a - b + math.pi) % (2 * math.pi) - math.pi)

    def free_pose(point: np.ndarray, h: int, more: float) -> np.ndarray | None:
        yaw = (h % bins) * planner.bin_width
        c, s = math.cos(yaw), math.sin(yaw)
        offset = ref + [distance + more, 0.0]
        base = point - np.array([c * offset[0] - s * offset[1], s * offset[0] + c * offset[1]])
        row, col = planner.grid.cell(base)
        if not planner.grid.inside(row, col):
            return None
        pose = np.array([*planner.grid.center(row, col), yaw])
        return pose if planner.state_free(pose) and planner.pose_free(pose) else None

    taken = [np.asarray(current, dtype=float)] + [np.asarray(p, dtype=float) for p in visited]
    chosen: list[np.ndarray] = []

    def take(pose: np.ndarray | None, shift: float = min_shift) -> bool:
        if pose is None or len(chosen) >= count:
            return False
        if any(turn(pose[2], t[2]) < min_turn and np.linalg.norm(pose[:2] - t[:2]) < shift
               for t in taken):
            return False
        taken.append(pose)
        chosen.append(pose)
        return True

    for grasp in grasps:
        side = np.array([grasp.approach[0], grasp.approach[1]])
        if np.linalg.norm(side) < 0.3:  # from above: any heading, tried below
            continue
        h0 = int(round(math.atan2(side[1], side[0]) / planner.bin_width))
        point = grasp.pose.translation()[:2]
        mores = (0.0, 0.1, -0.1) if grasp.approach[2] < -SIDE_APPROACH_SIN else (
            side_back, 0.1, 0.0, -0.1)
        any(take(free_pose(point, h, more)) for more in mores for h in (h0, h0 - 1, h0 + 1))
    h_now = int(round(float(current[2]) / planner.bin_width))
    order = sorted(range(bins), key=lambda h: turn(h * planner.bin_width, float(current[2])))
    for h in order:
        if turn(h * planner.bin_width, float(current[2])) >= min_turn:
            any(take(free_pose(target, h, more), math.inf) for more in extra)
    for more in (0.0, 0.1, -0.1, 0.2):
        take(free_pose(target, h_now, more))
    return chosen


def _interleave_approaches(candidates: list[Grasp], block: int) -> list[Grasp]:
    """Candidates (best first) reordered in rounds: each round takes the next ``block``
    best of every approach direction, rounds in score order, so that every direction gets
    checked."""
    rank: dict[tuple, int] = {}
    keyed = []
    for k, grasp in enumerate(candidates):
        direction = tuple(np.round(grasp.approach * 4.0).astype(int))
        n = rank.get(direction, 0)
        rank[direction] = n + 1
        keyed.append((n // block, k))
    return [candidates[k] for _, k in sorted(keyed)]


def _smallest_extent(points: np.ndarray) -> float:
    """The cloud's extent along its least principal axis (a pen's diameter)."""
    centred = points - points.mean(axis=0)
    _, vectors = np.linalg.eigh(centred.T @ centred)
    along = centred @ vectors[:, 0]
    return float(along.max() - along.min())


def reach_grasp(scene: PlanningScene, grasp: Grasp, q_seed: np.ndarray | None,
                pregrasp_distance: float, rng: np.random.Generator) -> Grasp | None:
    """The grasp (or its 180-degree twin about the approach) with IK solutions, or None."""
    flip = RigidTransform(RotationMatrix.MakeZRotation(math.pi), [0.0, 0.0, 0.0])
    options = []
    for pose in (grasp.pose, grasp.pose @ flip):
        scene.ignore_target(True)
        q_grasp = solve_ik(scene, pose, grasp.opening, q_seed, IkConfig(), rng)
        if isinstance(q_grasp, PlanningFailure):
            scene.ignore_target(False)
            continue
        scene.ignore_target(False)
        q_pre = None
        # Near the edge of the workspace a shorter pre-grasp still works (the collision
        # tests swept the full distance, so a shorter one is covered).
        for distance in (pregrasp_distance, 0.6 * pregrasp_distance):
            pre = translated(pose, -distance * pose.rotation().matrix()[:, 2])
            q_pre = solve_ik(scene, pre, grasp.opening, scene.arm_q(q_grasp), IkConfig(), rng)
            if not isinstance(q_pre, PlanningFailure):
                break
        if isinstance(q_pre, PlanningFailure):
            continue
        cost = float(np.linalg.norm(scene.arm_q(q_pre) - scene.arm_q(q_grasp)))
        options.append((cost, pose, q_grasp, q_pre))
        if cost < 0.5:  # close IK solutions: the descent is nearly straight, take it
            break
    if not options:
        return None
    _, pose, q_grasp, q_pre = min(options, key=lambda o: o[0])
    return Grasp(pose, grasp.width, grasp.opening, grasp.score,
                 _flip_contacts(grasp, pose), grasp.antipodality, q_grasp, q_pre)


def _flip_contacts(grasp: Grasp, pose: RigidTransform) -> np.ndarray:
    if np.dot(pose.rotation().matrix()[:, 1], grasp.closing_axis) < 0:
        return grasp.contacts[::-1].copy()
    return grasp.contacts


def _geometric_candidates(points: np.ndarray, normals: np.ndarray, centroid: np.ndarray,
                          approaches: np.ndarray, config: GraspConfig,
                          gripper: GripperGeometry, rng: np.random.Generator,
                          towards: np.ndarray, furniture: Sequence[ObstacleBox],
                          viewpoint: np.ndarray | None = None,
                          hidden: float = 0.0, flat_depth: float | None = None,
                          thin_depth: float | None = None, is_slab: bool = False) -> list[Grasp]:
    """Antipodal candidates clear of furniture, best score first, near-duplicates dropped.
    ``flat_depth``: the extra seed depth of a flat object (``GraspConfig.flat_height``), with
    the lenient edge test; ``thin_depth``: the same depth for runs thinner than
    ``thin_width`` only (of any width when ``is_slab``), with the usual tests."""
    seeds = rng.choice(len(points), size=min(config.num_seeds, len(points)), replace=False)
    n = normals[seeds]  # (S, 3)
    y = n[:, None, :] - np.einsum("sk,ak->sa", n, approaches)[:, :, None] * approaches[None]
    norm = np.linalg.norm(y, axis=2)
    keep = norm >= 0.5  # otherwise the normal runs along the approach: no closing axis
    # Pinching across the vertical needs a pad under the object (on a table: never); what
    # looks antipodal that way is an edge squeezed diagonally.
    with np.errstate(invalid="ignore", divide="ignore"):
        keep &= np.abs(y[:, :, 2]) <= math.sin(math.radians(config.max_closing_tilt_deg)) * norm
    seed_of, approach_of = np.nonzero(keep)
    y = y[seed_of, approach_of] / np.maximum(norm[seed_of, approach_of], 1e-12)[:, None]
    # Flat things lying down (cutlery, tools) show their top faces, whose normals give no
    # closing axis from above: take the local footprint's narrow direction instead.
    across = _footprint_minor_axes(points, points[seeds], config.footprint_radius)
    vertical = int(np.argmin(approaches[:, 2]))  # the approach from straight above
    seed_of = np.concatenate([seed_of, np.arange(len(seeds))])
    approach_of = np.concatenate([approach_of, np.full(len(seeds), vertical)])
    y = np.vstack([y, across])
    if len(seed_of) == 0:
        return []
    z = approaches[approach_of]
    R = np.stack([np.cross(y, z), y, z], axis=2)  # (B, 3, 3), columns x, y, z
    origin = points[seeds[seed_of]]
    local = (points[None, :, :] @ R - np.einsum("bk,bkj->bj", origin, R)[:, None, :])
    local = np.ascontiguousarray(local.transpose(2, 0, 1))  # (3, B, N): x, y, z planes
    across = np.abs(local[0]) <= gripper.pad_size[0] / 2 + 0.002
    normal_y = np.abs(np.einsum("nk,bk->bn", normals, y))
    normal_a = np.abs(np.einsum("nk,bk->bn", normals, z))
    h = np.array([towards[0], towards[1], 0.0])
    h = h / np.linalg.norm(h) if np.linalg.norm(h) > 1e-6 else np.array([1.0, 0.0, 0.0])
    approach_pref = 0.6 * np.maximum(0.0, -z[:, 2]) + 0.4 * (z @ h)
    max_width = gripper.max_opening - 2 * config.min_clearance
    cos_cone = math.cos(math.radians(config.friction_cone_deg))
    rows: list[tuple] = []
    # (seed depth, edge-test config, widest run kept)
    depths = [(s, config, max_width) for s in config.seed_depths]
    if thin_depth is not None:
        depths.append((thin_depth, config, max_width if is_slab else config.thin_width))
    if flat_depth is not None:
        depths.append((flat_depth, replace(config, facing_cos=config.flat_facing_cos,
                                           along_face_sin=config.flat_along_face_sin),
                       max_width))
    for s, edges, widest in depths:
        z0, z1 = gripper.pad_z_range[0] - s, gripper.pad_z_range[1] - s
        slab = across & (local[2] >= z0) & (local[2] <= z1)
        c = _contact_runs(slab, local, normal_y, normal_a, edges)
        # Only thin runs the normals reject need the shape test (it is the costly part).
        doubtful = np.flatnonzero((c["width"] < config.thin_width) & (c["measured"] < cos_cone))
        if len(doubtful):
            sub = {k: v[doubtful] for k, v in c.items()}
            thin = _thin_part(local[:, doubtful], across[doubtful], z0, z1, sub, config)
            c["antipodal"][doubtful] = np.where(thin, sub["antipodal"], sub["measured"])
        c["antipodal"] = np.where(c["width"] < config.thin_width, c["antipodal"], c["measured"])
        ok = (c["width"] <= widest) & (c["width"] >= 0.002)
        ok &= (c["n_low"] >= config.min_contact_points) & (c["n_high"] >= config.min_contact_points)
        ok &= c["antipodal"] >= cos_cone
        for b in np.flatnonzero(ok):
            rows.append((b, s, c["lo"][b], c["hi"][b], c["antipodal"][b],
                         c["n_low"][b] + c["n_high"][b], c["lo_xz"][b], c["hi_xz"][b],
                         c["depth"][b]))
    if not rows:
        return []
    b = np.array([r[0] for r in rows])
    s = np.array([r[1] for r in rows])
    lo = np.array([r[2] for r in rows])
    hi = np.array([r[3] for r in rows])
    antipodal = np.array([r[4] for r in rows])
    support = np.minimum(1.0, np.array([r[5] for r in rows]) / 20.0)
    coverage = np.ones(len(rows))  # counted only for thin runs of a low object (see config)
    if thin_depth is not None:
        reach = np.minimum(1.0, np.array([r[8] for r in rows]) / config.full_coverage)
        coverage = np.where(hi - lo < config.thin_width, reach, 1.0)
    Rb = R[b]
    tcp = origin[b] + 0.5 * (lo + hi)[:, None] * Rb[:, :, 1] - s[:, None] * Rb[:, :, 2]
    off_axis = np.linalg.norm((tcp - centroid)[:, :2], axis=1)
    score = (config.weight_antipodal * antipodal + config.weight_approach * approach_pref[b]
             - config.weight_centre * off_axis + config.weight_support * support
             + config.weight_coverage * coverage)
    if thin_depth is None and flat_depth is None:  # upright
        score -= config.off_sheet_penalty * ~_square_to_sheet(points, origin[b], Rb, lo, hi,
                                                             rows, config)
    openings = np.minimum(hi - lo + 2 * config.clearance, gripper.max_opening)
    if viewpoint is not None and hidden > 0:
        # The far contact may lie up to ``hidden`` behind what was seen: open wider on that
        # side (as far as the opening allows) and centre the pads accordingly.
        rays = tcp - viewpoint
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        along = np.einsum("bk,bk->b", Rb[:, :, 1], rays)
        extra = np.clip(np.minimum(hidden * np.abs(along), gripper.max_opening - openings),
                        0.0, None)
        tcp = tcp + (0.5 * extra * np.sign(along))[:, None] * Rb[:, :, 1]
        openings = openings + extra
    clear = ~_inside_furniture(Rb, tcp, openings, furniture, config, gripper)
    order = np.argsort(-score)
    order = order[clear[order]]
    order = order[_first_per_cell(tcp[order], Rb[order])]
    grasps = []
    for k in order[: 4 * config.max_checked]:
        width = float(hi[k] - lo[k])
        (x_lo, z_lo), (x_hi, z_hi) = rows[k][6], rows[k][7]
        contacts = np.array([origin[b[k]] + Rb[k] @ [x_lo, lo[k], z_lo],
                             origin[b[k]] + Rb[k] @ [x_hi, hi[k], z_hi]])
        grasps.append(Grasp(RigidTransform(RotationMatrix(Rb[k]), tcp[k]), width,
                            float(openings[k]), float(score[k]), contacts,
                            float(antipodal[k])))
    return grasps


def _slab_candidates(points: np.ndarray, support: float, towards: np.ndarray,
                     config: GraspConfig, gripper: GripperGeometry,
                     furniture: Sequence[ObstacleBox]) -> list[Grasp]:
    """From above, across the narrow side of a slab's footprint rectangle, centred.

    A phone lying down shows its top face: the normals there give no closing axis, the
    3 cm footprint neighbourhoods of seeds in its middle are disks (no narrow direction),
    and its bevelled edges seen from one side pass the edge tests only now and then, so the
    sampled candidates were 0-2 per plan and pinched it near one end (build_workspace seed
    16: the pads 2.8 cm from the end of a 7.4 mm phone tipped it over on the lift). The
    minimum-area rectangle of the footprint gives the grasp directly: pads on the two long
    sides, fingertips ``flat_tip_gap`` above the support, at the middle and a little either
    side of it along the length (``slab_shifts``), square to the sides and turned a few
    degrees (``slab_turns_deg``).
    """
    try:
        to_rect, extents = oriented_bounds_2D(points[:, :2])
    except (QhullError, ValueError):
        return []
    long_k = int(np.argmax(extents))
    length, width = float(extents[long_k]), float(extents[1 - long_k])
    along = to_rect[long_k, :2]  # the rectangle's long side, in world xy
    across = to_rect[1 - long_k, :2]
    centre = np.linalg.solve(to_rect[:2, :2], -to_rect[:2, 2])
    max_width = gripper.max_opening - 2 * config.min_clearance
    if width < 0.002 or width > max_width:
        return []
    z = np.array([0.0, 0.0, -1.0])
    tcp_z = support + config.flat_tip_gap + gripper.fingertip_z
    h = np.array([towards[0], towards[1], 0.0])
    h = h / np.linalg.norm(h) if np.linalg.norm(h) > 1e-6 else np.array([1.0, 0.0, 0.0])
    approach_pref = 0.6 + 0.4 * float(z @ h)
    room = max(0.0, 0.5 * length - 0.5 * gripper.pad_size[0] - 0.01)
    shifts = [s for s in config.slab_shifts if abs(s) <= room]
    mid_z = support + 0.5 * float(points[:, 2].max() - support)  # contacts half-way up
    tcps, rotations, widths, scores, contacts, squares = [], [], [], [], [], []
    for turn_deg in config.slab_turns_deg:
        c, s = math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))
        y2 = np.array([c * across[0] - s * across[1], s * across[0] + c * across[1]])
        y = np.array([y2[0], y2[1], 0.0])
        square = abs(float(y2 @ across))  # the pads' faces against the long sides
        chord = width / max(square, 1e-6)
        if chord > max_width:
            continue
        R = np.column_stack([np.cross(y, z), y, z])
        for shift in shifts:
            mid = centre + shift * along
            ends = np.array([mid - 0.5 * chord * y2, mid + 0.5 * chord * y2])
            # full contact support and coverage: the rectangle's sides are the outline of
            # every seen point, and the pads reach as low as anything can on a slab
            score = (config.weight_antipodal * square
                     + config.weight_approach * approach_pref
                     - config.weight_centre * abs(shift) + config.weight_support
                     + config.weight_coverage)
            tcps.append([mid[0], mid[1], tcp_z])
            rotations.append(R)
            widths.append(chord)
            scores.append(score)
            squares.append(square)
            contacts.append([[*ends[0], mid_z], [*ends[1], mid_z]])
    if not tcps:
        return []
    tcp, Rb, widths = np.array(tcps), np.array(rotations), np.array(widths)
    openings = np.minimum(widths + 2 * config.clearance, gripper.max_opening)
    clear = ~_inside_furniture(Rb, tcp, openings, furniture, config, gripper)
    return [Grasp(RigidTransform(RotationMatrix(Rb[k]), tcp[k]), float(widths[k]),
                  float(openings[k]), float(scores[k]), np.array(contacts[k]), squares[k])
            for k in np.flatnonzero(clear)]


def _square_to_sheet(points: np.ndarray, origin: np.ndarray, R: np.ndarray, lo: np.ndarray,
                     hi: np.ndarray, rows: list[tuple], config: GraspConfig) -> np.ndarray:
    """Per candidate, False for a thin run in a sheet whose normal lies further than
    ``max_sheet_angle_deg`` from the closing axis (see ``GraspConfig.sheet_radius``)."""
    keep = np.ones(len(rows), dtype=bool)
    thin = np.flatnonzero(hi - lo < config.thin_width)
    if len(thin) == 0:
        return keep
    x = np.array([0.5 * (rows[k][6][0] + rows[k][7][0]) for k in thin])
    z = np.array([0.5 * (rows[k][6][1] + rows[k][7][1]) for k in thin])
    local = np.column_stack([x, 0.5 * (lo[thin] + hi[thin]), z])
    middle = origin[thin] + np.einsum("bij,bj->bi", R[thin], local)
    spreads, axes = local_spreads(points, config.sheet_radius)
    nearest = cKDTree(points).query(middle)[1]
    sheet = spreads[nearest, 1] >= config.sheet_ratio * spreads[nearest, 0]
    along = np.abs(np.einsum("bk,bk->b", axes[nearest, :, 0], R[thin, :, 1]))
    square = along >= math.cos(math.radians(config.max_sheet_angle_deg))
    keep[thin] = ~sheet | square
    return keep


def _footprint_minor_axes(points: np.ndarray, seeds: np.ndarray, radius: float) -> np.ndarray:
    """Per seed, the horizontal unit vector across the object's local footprint (the minor
    axis of the xy spread of the points within ``radius``)."""
    tree = cKDTree(points[:, :2])
    axes = np.zeros((len(seeds), 3))
    for k, neighbours in enumerate(tree.query_ball_point(seeds[:, :2], radius)):
        xy = points[neighbours, :2] - points[neighbours, :2].mean(axis=0)
        _, vectors = np.linalg.eigh(xy.T @ xy) if len(xy) >= 3 else (None, np.eye(2))
        axes[k, :2] = vectors[:, 0]
    return axes


def _contact_runs(slab: np.ndarray, local: np.ndarray, normal_y: np.ndarray,
                  normal_a: np.ndarray, config: GraspConfig) -> dict[str, np.ndarray]:
    """Per candidate: the run of pad-zone points along the closing axis that holds the seed.

    Points are split into runs wherever a gap wider than a finger opens; the seed (y = 0)
    lies in one run, whose ends are the contacts. Antipodality is the mean |normal . closing
    axis| in each contact band (the smaller of the two). A run thinner than ``thin_width``
    is below what the normals resolve; there the part's own shape decides: a sheet or rod
    much longer across the pads (x, z) than it is thick along y is squeezed flat-on, with
    antipodality cos(atan(thickness / length)).
    """
    B = slab.shape[0]
    flat = np.flatnonzero(slab)
    bi = flat // slab.shape[1]
    yv = local[1].ravel()[flat]
    key = bi * 10.0 + yv  # |y| < 1 m, so rows do not mix
    order = np.argsort(key)
    flat, bi, yv, key = flat[order], bi[order], yv[order], key[order]
    ni = flat % slab.shape[1]
    xv, zv = local[0].ravel()[flat], local[2].ravel()[flat]
    new_run = np.ones(len(yv), dtype=bool)
    new_run[1:] = (bi[1:] != bi[:-1]) | (yv[1:] - yv[:-1] > config.finger_gap)
    run = np.cumsum(new_run) - 1
    starts = np.flatnonzero(new_run)
    ends = np.append(starts[1:], len(yv)) - 1
    seed_at = np.searchsorted(key, np.arange(B) * 10.0 - 1e-9)
    seed_at = np.minimum(seed_at, len(yv) - 1)
    seed_run = run[seed_at]
    lo, hi = yv[starts[seed_run]], yv[ends[seed_run]]
    in_run = run == seed_run[bi]
    band = config.contact_band
    low = in_run & (yv <= lo[bi] + band)
    high = in_run & (yv >= hi[bi] - band)
    weights = normal_y.ravel()[flat]
    n_low = np.bincount(bi[low], minlength=B)
    n_high = np.bincount(bi[high], minlength=B)
    a_low = np.bincount(bi[low], weights=weights[low], minlength=B) / np.maximum(n_low, 1)
    a_high = np.bincount(bi[high], weights=weights[high], minlength=B) / np.maximum(n_high, 1)
    # Where a contact band lies on a face turned to the palm (a phone's top face ending at
    # its edge), the normals say nothing about the side below the edge; there the outline
    # seen along the approach decides: an edge straight across the pads is squeezed flat-on.
    facing = normal_a.ravel()[flat]
    f_low = np.bincount(bi[low], weights=facing[low], minlength=B) / np.maximum(n_low, 1)
    f_high = np.bincount(bi[high], weights=facing[high], minlength=B) / np.maximum(n_high, 1)
    pad_half = 0.5 * config.pad_width
    s_low = _outline_straightness(bi[in_run], xv[in_run], -yv[in_run], B, pad_half)
    s_high = _outline_straightness(bi[in_run], xv[in_run], yv[in_run], B, pad_half)
    # The face must be square to the approach, so the closing axis runs along it.
    y_low, y_high = a_low <= config.along_face_sin, a_high <= config.along_face_sin
    a_low = np.where((f_low >= config.facing_cos) & y_low, np.maximum(a_low, s_low), a_low)
    a_high = np.where((f_high >= config.facing_cos) & y_high, np.maximum(a_high, s_high), a_high)
    antipodal = np.minimum(a_low, a_high)
    width = hi - lo
    depth = _spread(zv, starts)[seed_run]
    length = np.maximum(_spread(xv, starts)[seed_run], depth)
    thin = width < config.thin_width
    shape_term = np.cos(np.arctan2(width, np.maximum(length, 1e-6)))
    antipodal = np.where(thin, np.maximum(antipodal, shape_term), antipodal)
    first, last = starts[seed_run], ends[seed_run]  # the extreme points themselves
    return {"lo": lo, "hi": hi, "width": width, "n_low": n_low, "n_high": n_high,
            "antipodal": antipodal, "measured": np.minimum(a_low, a_high), "depth": depth,
            "lo_xz": np.column_stack([xv[first], zv[first]]),
            "hi_xz": np.column_stack([xv[last], zv[last]])}


def _outline_straightness(rows: np.ndarray, x: np.ndarray, y: np.ndarray, count: int,
                          half_width: float, bins: int = 4) -> np.ndarray:
    """Per candidate, cos of the angle of the run's outline (its largest ``y`` in each of
    ``bins`` strips across the pads) to the pads: 1 for an edge straight across them, 0
    where too few strips hold points to tell."""
    strip = np.clip(((x + half_width) / (2 * half_width) * bins).astype(int), 0, bins - 1)
    extreme = np.full(count * bins, -np.inf)
    np.maximum.at(extreme, rows * bins + strip, y)
    extreme = extreme.reshape(count, bins)
    valid = np.isfinite(extreme)
    centres = (np.arange(bins) + 0.5) / bins * 2 * half_width - half_width
    n = valid.sum(axis=1)
    xs = np.where(valid, centres[None, :], 0.0)
    ys = np.where(valid, extreme, 0.0)
    mx = xs.sum(axis=1) / np.maximum(n, 1)
    my = ys.sum(axis=1) / np.maximum(n, 1)
    dx = np.where(valid, xs - mx[:, None], 0.0)
    dy = np.where(valid, ys - my[:, None], 0.0)
    slope = (dx * dy).sum(axis=1) / np.maximum((dx * dx).sum(axis=1), 1e-12)
    return np.where(n >= 3, 1.0 / np.sqrt(1.0 + slope**2), 0.0)


def _thin_part(local: np.ndarray, across: np.ndarray, z0: float, z1: float,
               c: dict[str, np.ndarray], config: GraspConfig) -> np.ndarray:
    """Whether each thin run is a part the pads can squeeze flat-on: a rod or sheet.

    It must end near the fingertips (a pen on a table, not the edge of a box that goes on
    past them) and keep its thickness beside the pads (a rim, a lid, not a corner that
    widens away from the pads).
    """
    lo, hi = c["lo"][:, None], c["hi"][:, None]
    x, y, z = local
    beyond = across & (z > z1 + 0.006) & (z <= z1 + 0.03) & (y >= lo) & (y <= hi)
    beside = (~across) & (np.abs(x) <= 0.035) & (z >= z0) & (z <= z1) & \
        (y >= lo - config.finger_gap) & (y <= hi + config.finger_gap)
    widening = beside & ((y < lo - 0.003) | (y > hi + 0.003))
    return ~(beyond.any(axis=1) | widening.any(axis=1))


def _spread(values: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """max - min of ``values`` over each contiguous run beginning at ``starts``."""
    return np.maximum.reduceat(values, starts) - np.minimum.reduceat(values, starts)


def _first_per_cell(tcp: np.ndarray, R: np.ndarray, distance: float = 0.008,
                    angle_deg: float = 15.0) -> np.ndarray:
    """Indices of the first (best) candidate per cell of position, approach, closing axis."""
    y = R[:, :, 1] * np.where(R[:, 2:3, 1] >= 0, 1.0, -1.0)  # the closing axis is unsigned
    cells = np.column_stack([np.floor(tcp / distance), np.round(R[:, :, 2] * 90.0 / angle_deg),
                             np.round(y * 90.0 / angle_deg)]).astype(np.int64)
    _, first = np.unique(cells, axis=0, return_index=True)
    return np.sort(first)


def gripper_boxes_world(pose: RigidTransform, opening: float, sweep: float,
                        gripper: GripperGeometry = GRIPPER) -> list[tuple[str, np.ndarray,
                                                                          np.ndarray, np.ndarray]]:
    """(name, centre, rotation, half size) of the gripper boxes, swept back by ``sweep``."""
    R = pose.rotation().matrix()
    p = pose.translation()
    result = []
    for name, centre, size in gripper.boxes(opening):
        centre = centre.copy()
        size = size.copy()
        size[2] += sweep
        centre[2] -= sweep / 2
        result.append((name, p + R @ centre, R, size / 2))
    return result


def _inside_furniture(R: np.ndarray, tcp: np.ndarray, openings: np.ndarray,
                      furniture: Sequence[ObstacleBox], config: GraspConfig,
                      gripper: GripperGeometry) -> np.ndarray:
    """Per candidate, whether a gripper box corner lies inside furniture: a cheap,
    vectorised first pass (most rejected candidates put the pads or palm into the table)."""
    inside = np.zeros(len(tcp), dtype=bool)
    if not furniture or not len(tcp):
        return inside
    # Corners, and points along the long (z) edges: a 7 cm pad can pierce a 3 cm table top
    # with all its corners outside.
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1)
                      for k in (-1.0, -0.5, 0.0, 0.5, 1.0)], float)
    closed = gripper.boxes(0.0)
    shift = np.array([gripper.finger_position(w) for w in openings])  # (K,)
    local = []
    for name, centre, size in closed:
        margin = config.finger_margin if name.startswith("finger") else config.palm_margin
        centres = np.repeat(centre[None], len(tcp), axis=0)
        if name.startswith("finger"):
            centres[:, 1] += np.sign(centre[1]) * shift
        local.append(centres[:, None, :] + signs[None] * (size / 2 + margin))
    local = np.concatenate(local, axis=1)  # (K, 4 boxes x 20 points, 3)
    world = np.einsum("kij,knj->kni", R, local) + tcp[:, None, :]
    for box in furniture:
        inside |= box.contains(world.reshape(-1, 3)).reshape(len(tcp), -1).any(axis=1)
    return inside


def _gripper_free(grasp: Grasp, object_points: np.ndarray, solid: np.ndarray,
                  scene_points: np.ndarray, tree: cKDTree | None,
                  furniture: Sequence[ObstacleBox], spheres: tuple[np.ndarray, np.ndarray],
                  hulls: dict, config: GraspConfig, gripper: GripperGeometry) -> bool:
    boxes = gripper_boxes_world(grasp.pose, grasp.opening, config.pregrasp_distance, gripper)
    R = grasp.pose.rotation().matrix()
    p = grasp.pose.translation()
    local_object = (object_points - p) @ R
    nearby = np.zeros((0, 3))
    if tree is not None:
        reach = config.pregrasp_distance + 0.3
        nearby = scene_points[tree.query_ball_point(p - 0.12 * R[:, 2], reach)]
    local_scene = (nearby - p) @ R
    for name, _centre, _rot, half in boxes:
        centre_local = R.T @ (_centre - p)
        for pts in (local_object, local_scene):
            if len(pts) and np.any(np.all(np.abs(pts - centre_local) <= half, axis=1)):
                return False
        margin = config.finger_margin if name.startswith("finger") else config.palm_margin
        if furniture:  # bounding spheres first: only near boxes get the full test
            centres, radii = spheres
            near = np.linalg.norm(centres - _centre, axis=1) <= radii + np.linalg.norm(half) \
                + margin
            for k in np.flatnonzero(near):
                box = furniture[k]
                if boxes_overlap(_centre, R, half, centres[k], box.rotation(), box.half, margin):
                    return False
    return _outside_local_hull(grasp, solid, boxes, config, hulls)


def solid_points(points: np.ndarray, viewpoint: np.ndarray | None, support_z: float,
                 hidden_max: float) -> np.ndarray:
    """Points whose convex hull (taken locally) stands for the object's solid.

    The camera sees the front surface only. The seen points, the same points pushed away
    from the camera by half the object's seen height (a lying cylinder's hidden back half;
    at most ``hidden_max``), and both dropped onto the support (the unseen underside).
    """
    parts = [points]
    if viewpoint is not None:
        rays = points - viewpoint
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        hidden = float(np.clip(0.5 * (points[:, 2].max() - support_z), 0.0, hidden_max))
        with np.errstate(divide="ignore", invalid="ignore"):
            to_support = np.where(rays[:, 2] < -1e-6, (support_z - points[:, 2]) / rays[:, 2],
                                  np.inf)
        t = np.minimum(hidden, np.maximum(to_support, 0.0))
        parts.append(points + rays * t[:, None])
    above = np.vstack(parts)
    return np.vstack([above, np.column_stack([above[:, :2], np.full(len(above), support_z)])])


def _outside_local_hull(grasp: Grasp, solid: np.ndarray, boxes: list,
                        config: GraspConfig, hulls: dict) -> bool:
    """Whether the gripper's swept boxes stay ``hull_margin`` out of the object's local hull.

    The hull of the solid points (see :func:`solid_points`) near the grasp stands for the
    object there: a bowl's inside behind its rim, the hidden back and underside. Simulated
    objects collide as convex hulls of their parts, so this is also what contact will be.
    """
    p = grasp.pose.translation()
    key = tuple(np.floor(p / 0.02).astype(int))  # candidates 2 cm apart share a hull
    if key not in hulls:
        centre = (np.asarray(key) + 0.5) * 0.02
        near = solid[np.linalg.norm(solid - centre, axis=1) <= config.hull_radius]
        try:
            hull = ConvexHull(near) if len(near) >= 4 else None
        except QhullError:  # flat: nothing for a pad to get into
            hull = None
        hulls[key] = None if hull is None else (near[hull.vertices], hull.equations)
    if hulls[key] is None:
        return True
    vertices, equations = hulls[key]
    R = grasp.pose.rotation().matrix()
    for name, centre, _rot, half in boxes:
        margin = config.hull_margin if name.startswith("finger") else config.palm_hull_margin
        if _box_meets_hull(centre, R, half, vertices, equations, margin):
            return False
    return True


def _box_meets_hull(centre: np.ndarray, R: np.ndarray, half: np.ndarray,
                    vertices: np.ndarray, equations: np.ndarray, margin: float) -> bool:
    """Whether an oriented box comes within ``margin`` of a convex hull: separating-axis
    test on the hull's facet normals and the box's axes (edge-edge axes are left out,
    which can only call a near miss a hit)."""
    normals, offsets = equations[:, :3], equations[:, 3]
    nearest = normals @ centre + offsets - np.abs(normals @ R) @ half
    if np.any(nearest > margin):
        return False
    local = (vertices - centre) @ R
    return not (np.any(local.min(axis=0) > half + margin)
                or np.any(local.max(axis=0) < -half - margin))
