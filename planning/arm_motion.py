"""Collision-free arm motion: joint-space RRT-Connect with shortcuts, Cartesian straight
moves by chained IK, and the pick-and-place sequence built from them.

Free-space moves (to the pre-grasp pose, carrying to the pre-place pose) use RRT-Connect in
the seven arm joints with the fingers held, then random shortcutting. Short moves along the
tool's approach axis (descend onto the grasp, lift, lower to the place, retreat) follow a
straight Cartesian line through IK solutions chained from one to the next. Every edge is
checked by the planning scene's collision checker, in the mode the segment needs: the
target may be touched while descending onto it; while carrying, the object's hull rides on
the palm and its old voxels are ignored. After TOPPRA timing each trajectory is sampled
densely and checked again; a rounded corner that collides is re-timed as the exact polyline
(stopping at each corner).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.trajectories import PiecewisePolynomial
from scipy.spatial import cKDTree

from planning.failures import PlanningFailure
from planning.obstacles import ObstacleBox
from planning.grasp import Grasp, reach_grasp
from planning.ik import IkConfig, solve_ik, translated
from planning.scene import PlanningScene
from planning.timing import TimedTrajectory, TimingConfig, concatenate, time_parametrize

Mode = Literal["free", "touch_target", "holding"]


@dataclass(frozen=True)
class MotionConfig:
    """Effort limits of the path planner and the geometry of the pick-and-place moves."""

    rrt_step: float = 0.3  # rad, longest RRT extension
    rrt_max_seconds: float = 3.0
    rrt_max_nodes: int = 3000
    shortcut_iterations: int = 60
    cartesian_step: float = 0.03  # m between IK points on straight moves
    pregrasp_distance: float = 0.10  # m back along the approach
    lift_height: float = 0.12  # m straight up after closing (half that if out of reach)
    # m between the object's bottom (where it was at the grasp) and the surface at release.
    # From 1 cm the light pens of build_workspace seeds 14 and 19 (10-20 g) landed on an end
    # and shot 13 cm along their axis off the desk's edge in the simulation; from 4 mm both
    # settled where they were put.
    place_drop: float = 0.004
    place_yaws_deg: tuple[float, ...] = (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0, 180.0)
    max_grasps_tried: int = 4
    verify_step: float = 0.01  # rad between checked configurations of a timed trajectory


@dataclass
class ArmSegment:
    """One move of the arm: joint waypoints (plant positions), gripper width, collision mode."""

    name: str
    path: np.ndarray  # (K, plant positions)
    width: float
    mode: Mode
    timed: TimedTrajectory | None = None


@dataclass
class HeldObject:
    """What the gripper carries: the object's points and the grasp pose they were seen at."""

    points: np.ndarray
    X_WG: RigidTransform
    support_z: float | None


@dataclass
class PickPlacePlan:
    """The chosen grasp, the place pose, the arm segments in order, and where time went."""

    grasp: Grasp
    place_pose: RigidTransform
    segments: list[ArmSegment]
    held: HeldObject
    seconds: dict[str, float] = field(default_factory=dict)

    def segment(self, name: str) -> ArmSegment:
        return next(s for s in self.segments if s.name == name)


# ---------------------------------------------------------------------------- modes
def set_mode(scene: PlanningScene, mode: Mode, held: HeldObject | None = None) -> None:
    """Put the scene's checker in the collision mode of a segment."""
    if mode == "holding":
        if held is None:
            raise ValueError("holding mode needs the held object")
        scene.attach(held.points, held.X_WG, held.support_z)
    else:
        scene.release()
        scene.ignore_target(mode == "touch_target")


# ---------------------------------------------------------------------------- RRT-Connect
class _Tree:
    def __init__(self, root: np.ndarray, capacity: int):
        self.nodes = np.zeros((capacity + 1, len(root)))
        self.parents = np.full(capacity + 1, -1, dtype=int)
        self.nodes[0] = root
        self.size = 1

    def nearest(self, q: np.ndarray) -> int:
        d = np.sum((self.nodes[: self.size] - q) ** 2, axis=1)
        return int(np.argmin(d))

    def add(self, q: np.ndarray, parent: int) -> int:
        self.nodes[self.size] = q
        self.parents[self.size] = parent
        self.size += 1
        return self.size - 1

    def branch(self, index: int) -> list[np.ndarray]:
        result = []
        while index >= 0:
            result.append(self.nodes[index].copy())
            index = self.parents[index]
        return result


def rrt_connect(scene: PlanningScene, q_start: np.ndarray, q_goal: np.ndarray,
                config: MotionConfig, rng: np.random.Generator) -> np.ndarray | PlanningFailure:
    """A collision-free polyline of plant positions from start to goal (arm joints vary).

    Both ends must be free in the scene's current mode.
    """
    if not scene.config_free(q_start):
        return PlanningFailure("no_path", "the start configuration is in collision")
    if not scene.config_free(q_goal):
        return PlanningFailure("no_path", "the goal configuration is in collision")
    if scene.edge_free(q_start, q_goal):
        return np.array([q_start, q_goal])
    arm = scene.arm_indices
    lo, hi = scene.limits.lower, scene.limits.upper
    trees = [_Tree(q_start, config.rrt_max_nodes), _Tree(q_goal, config.rrt_max_nodes)]
    start_tree = trees[0]
    deadline = time.perf_counter() + config.rrt_max_seconds
    while time.perf_counter() < deadline:
        if trees[0].size >= config.rrt_max_nodes or trees[1].size >= config.rrt_max_nodes:
            break
        sample = q_start.copy()
        sample[arm] = rng.uniform(lo, hi)
        new = _extend(scene, trees[0], sample, config.rrt_step)
        if new is not None:
            reached = _connect(scene, trees[1], trees[0].nodes[new], config.rrt_step)
            if reached is not None:
                # root of trees[0] -> new == reached -> root of trees[1]
                path = trees[0].branch(new)[::-1] + trees[1].branch(reached)[1:]
                if trees[0] is not start_tree:
                    path = path[::-1]
                return shortcut(scene, np.array(path), config.shortcut_iterations, rng)
        trees.reverse()
    return PlanningFailure("no_path", f"RRT-Connect found no path in "
                                      f"{config.rrt_max_seconds:.1f} s "
                                      f"({trees[0].size + trees[1].size} nodes)")


def _steer(q_from: np.ndarray, q_to: np.ndarray, step: float) -> np.ndarray:
    delta = q_to - q_from
    distance = float(np.linalg.norm(delta))
    return q_to.copy() if distance <= step else q_from + delta * (step / distance)


def _extend(scene: PlanningScene, tree: _Tree, target: np.ndarray, step: float) -> int | None:
    near = tree.nearest(target)
    q_new = _steer(tree.nodes[near], target, step)
    if scene.edge_free(tree.nodes[near], q_new):
        return tree.add(q_new, near)
    return None


def _connect(scene: PlanningScene, tree: _Tree, target: np.ndarray,
             step: float) -> int | None:
    near = tree.nearest(target)
    while tree.size < len(tree.nodes):
        q_new = _steer(tree.nodes[near], target, step)
        if not scene.edge_free(tree.nodes[near], q_new):
            return None
        near = tree.add(q_new, near)
        if np.allclose(q_new, target):
            return near
    return None


def shortcut(scene: PlanningScene, path: np.ndarray, iterations: int,
             rng: np.random.Generator) -> np.ndarray:
    """Random shortcutting: join two waypoints directly when the edge is free."""
    path = [p for p in path]
    for _ in range(iterations):
        if len(path) <= 2:
            break
        i, j = sorted(rng.choice(len(path), size=2, replace=False))
        if j - i < 2:
            continue
        if scene.edge_free(path[i], path[j]):
            path = path[: i + 1] + path[j:]
    return np.array(path)


# ---------------------------------------------------------------------------- straight moves
def cartesian_move(scene: PlanningScene, q_from: np.ndarray, X_to: RigidTransform,
                   width: float, config: MotionConfig,
                   rng: np.random.Generator) -> np.ndarray | PlanningFailure:
    """Joint waypoints moving the tool on a straight line (fixed orientation) to ``X_to``."""
    X_from = scene.tcp_pose(q_from)
    distance = float(np.linalg.norm(X_to.translation() - X_from.translation()))
    steps = max(1, int(math.ceil(distance / config.cartesian_step)))
    path = [q_from]
    ik = IkConfig(plain_seeds=1, collision_seeds=0)
    for k in range(1, steps + 1):
        p = X_from.translation() + (X_to.translation() - X_from.translation()) * (k / steps)
        q = solve_ik(scene, RigidTransform(X_to.rotation(), p), width,
                     scene.arm_q(path[-1]), ik, rng)
        if isinstance(q, PlanningFailure):
            return PlanningFailure(q.kind, f"straight move, step {k}/{steps}: {q.reason}")
        if np.max(np.abs(scene.arm_q(q) - scene.arm_q(path[-1]))) > 0.5:
            return PlanningFailure("no_path", "straight move jumps between IK branches")
        if not scene.edge_free(path[-1], q):
            return PlanningFailure("no_path", f"straight move collides at step {k}/{steps}")
        path.append(q)
    return np.array(path)


# ---------------------------------------------------------------------------- single moves
def plan_arm_motion(scene: PlanningScene, q_start: np.ndarray,
                    goal: RigidTransform | np.ndarray, *, width: float,
                    config: MotionConfig = MotionConfig(),
                    rng: np.random.Generator | None = None) -> np.ndarray | PlanningFailure:
    """A collision-free joint path from ``q_start`` (7 arm angles) to a tool pose or to
    7 arm angles, with the fingers at ``width``, in the scene's current mode."""
    rng = rng or np.random.default_rng(0)
    start = scene.full_q(np.asarray(q_start, dtype=float), width)
    if isinstance(goal, RigidTransform):
        target = solve_ik(scene, goal, width, np.asarray(q_start, dtype=float), IkConfig(), rng)
        if isinstance(target, PlanningFailure):
            return target
    else:
        target = scene.full_q(np.asarray(goal, dtype=float), width)
    return rrt_connect(scene, start, target, config, rng)


# ---------------------------------------------------------------------------- pick and place
def place_pose(grasp_pose: RigidTransform, object_points: np.ndarray,
               place_xy: np.ndarray, surface_z: float, drop: float, yaw: float,
               bottom_z: float | None = None) -> RigidTransform:
    """Tool pose that sets the object (its bottom centre) at ``place_xy`` on the surface,
    turned by ``yaw`` about the vertical through that point. ``bottom_z`` is where the
    object's bottom was when grasped (its support; the camera rarely sees the bottom
    itself), default its lowest seen point."""
    if bottom_z is None:
        bottom_z = float(np.min(object_points[:, 2]))
    bottom = np.array([*np.mean(object_points[:, :2], axis=0), bottom_z])
    target = np.array([place_xy[0], place_xy[1], surface_z + drop])
    X_move = (RigidTransform(target) @ RigidTransform(RotationMatrix.MakeZRotation(yaw))
              @ RigidTransform(-bottom))
    return X_move @ grasp_pose


def choose_place_point(surface: ObstacleBox, reach_center_xy: np.ndarray,
                       reach: tuple[float, float] = (0.35, 0.62),
                       occupied_xy: np.ndarray | None = None, clearance: float = 0.1,
                       avoid_xy: np.ndarray | None = None, min_shift: float = 0.15,
                       inset: float = 0.08, spacing: float = 0.03) -> np.ndarray | PlanningFailure:
    """A free point on a furniture top within the arm's reach from where the base stands.

    Candidates lie ``inset`` inside the top's edges, between ``reach`` radii of the arm's
    mount, ``clearance`` from anything already there (``occupied_xy``: cloud points above
    the top) and ``min_shift`` from ``avoid_xy`` (where the object stands now). The one
    nearest the middle of the reach band wins.
    """
    hx, hy = surface.half[0] - inset, surface.half[1] - inset
    if hx <= 0 or hy <= 0:
        return PlanningFailure("unreachable", f"{surface.name!r} is too small to place on")
    us = np.arange(-hx, hx + 1e-9, spacing)
    vs = np.arange(-hy, hy + 1e-9, spacing)
    gu, gv = np.meshgrid(us, vs)
    c, s = math.cos(surface.yaw), math.sin(surface.yaw)
    points = np.column_stack([surface.center[0] + c * gu.ravel() - s * gv.ravel(),
                              surface.center[1] + s * gu.ravel() + c * gv.ravel()])
    radius = np.linalg.norm(points - np.asarray(reach_center_xy)[:2], axis=1)
    keep = (radius >= reach[0]) & (radius <= reach[1])
    if occupied_xy is not None and len(occupied_xy):
        near, _ = cKDTree(np.asarray(occupied_xy)[:, :2]).query(points)
        keep &= near >= clearance
    if avoid_xy is not None:
        keep &= np.linalg.norm(points - np.asarray(avoid_xy)[:2], axis=1) >= min_shift
    if not np.any(keep):
        return PlanningFailure("unreachable", f"no free place point on {surface.name!r} "
                                              "within reach")
    points, radius = points[keep], radius[keep]
    return points[int(np.argmin(np.abs(radius - 0.5 * sum(reach))))]


def plan_pick_and_place(scene: PlanningScene, q_start: np.ndarray, grasps: list[Grasp],
                        object_points: np.ndarray, place_xy: np.ndarray, surface_z: float,
                        *, support_z: float | None = None,
                        config: MotionConfig = MotionConfig(),
                        rng: np.random.Generator | None = None) -> PickPlacePlan | PlanningFailure:
    """Segments approach, descend, lift, carry, place and retreat for the first grasp
    (best first) that works end to end. ``q_start`` is 7 arm angles."""
    rng = rng or np.random.default_rng(0)
    points = np.asarray(object_points, dtype=float)
    if support_z is None:
        support_z = float(np.min(points[:, 2]))
    seconds = {"ik": 0.0, "free_space": 0.0, "straight": 0.0}
    reasons = []
    for grasp in grasps[: config.max_grasps_tried]:
        result = _pick_and_place_with(scene, np.asarray(q_start, dtype=float), grasp, points,
                                      place_xy, surface_z, support_z, config, rng, seconds)
        set_mode(scene, "free")
        if isinstance(result, PickPlacePlan):
            result.seconds = seconds
            return result
        reasons.append(result)
    if not reasons:
        return PlanningFailure("no_grasp", "no grasp to plan with")
    kinds = {r.kind for r in reasons}
    kind = "unreachable" if kinds == {"unreachable"} else "no_path"
    return PlanningFailure(kind, f"{len(reasons)} grasps tried; first: {reasons[0].reason}")


def _pick_and_place_with(scene: PlanningScene, q_start: np.ndarray, grasp: Grasp,
                         points: np.ndarray, place_xy: np.ndarray, surface_z: float,
                         support_z: float, config: MotionConfig, rng: np.random.Generator,
                         seconds: dict[str, float]) -> PickPlacePlan | PlanningFailure:
    tic = time.perf_counter()
    set_mode(scene, "free")
    if grasp.q_grasp is None or grasp.q_pregrasp is None:
        checked = reach_grasp(scene, grasp, q_start, config.pregrasp_distance, rng)
        if checked is None:
            seconds["ik"] += time.perf_counter() - tic
            return PlanningFailure("unreachable", "the grasp is out of reach")
        grasp = checked
    opening, width = grasp.opening, grasp.width
    X_WG = scene.tcp_pose(grasp.q_grasp)
    held = HeldObject(points, X_WG, support_z)
    set_mode(scene, "holding", held)
    place = None
    # A tall object grasped high may only be liftable a little within reach.
    for lift_height in (config.lift_height, 0.5 * config.lift_height):
        for yaw_deg in config.place_yaws_deg:
            X_place = place_pose(X_WG, points, place_xy, surface_z, config.place_drop,
                                 math.radians(yaw_deg), support_z)
            X_preplace = translated(X_place, [0.0, 0.0, lift_height])
            q_pre = solve_ik(scene, X_preplace, width, scene.arm_q(grasp.q_grasp), IkConfig(),
                             rng)
            if isinstance(q_pre, PlanningFailure):
                continue
            q_place = solve_ik(scene, X_place, width, scene.arm_q(q_pre), IkConfig(), rng)
            if not isinstance(q_place, PlanningFailure):  # the straight move down follows
                place = (X_place, q_pre, lift_height)
                break
        if place is not None:
            break
    seconds["ik"] += time.perf_counter() - tic
    if place is None:
        return PlanningFailure("unreachable", "no reachable place pose")
    X_place, q_preplace, lift_height = place
    X_lift = translated(X_WG, [0.0, 0.0, lift_height])

    segments: list[ArmSegment] = []
    tic = time.perf_counter()
    set_mode(scene, "free")
    start = scene.full_q(q_start, opening)
    approach = rrt_connect(scene, start, grasp.q_pregrasp, config, rng)
    seconds["free_space"] += time.perf_counter() - tic
    if isinstance(approach, PlanningFailure):
        return PlanningFailure(approach.kind, f"approach: {approach.reason}")
    segments.append(ArmSegment("approach", approach, opening, "free"))

    tic = time.perf_counter()
    set_mode(scene, "touch_target")
    descend = cartesian_move(scene, grasp.q_pregrasp, X_WG, opening, config, rng)
    if isinstance(descend, PlanningFailure):
        seconds["straight"] += time.perf_counter() - tic
        return PlanningFailure(descend.kind, f"descend: {descend.reason}")
    segments.append(ArmSegment("descend", descend, opening, "touch_target"))
    set_mode(scene, "holding", held)
    q_closed = descend[-1].copy()
    q_closed[scene.finger_indices] = scene.full_q(np.zeros(7), width)[scene.finger_indices]
    lift = cartesian_move(scene, q_closed, X_lift, width, config, rng)
    seconds["straight"] += time.perf_counter() - tic
    if isinstance(lift, PlanningFailure):
        return PlanningFailure(lift.kind, f"lift: {lift.reason}")
    segments.append(ArmSegment("lift", lift, width, "holding"))

    tic = time.perf_counter()
    carry = rrt_connect(scene, lift[-1], q_preplace, config, rng)
    seconds["free_space"] += time.perf_counter() - tic
    if isinstance(carry, PlanningFailure):
        return PlanningFailure(carry.kind, f"carry: {carry.reason}")
    segments.append(ArmSegment("carry", carry, width, "holding"))

    tic = time.perf_counter()
    lower = cartesian_move(scene, q_preplace, X_place, width, config, rng)
    if isinstance(lower, PlanningFailure):
        seconds["straight"] += time.perf_counter() - tic
        return PlanningFailure(lower.kind, f"place: {lower.reason}")
    segments.append(ArmSegment("place", lower, width, "holding"))
    set_mode(scene, "touch_target")  # the object stays behind; its old voxels are stale
    q_open = lower[-1].copy()
    q_open[scene.finger_indices] = scene.full_q(np.zeros(7), opening)[scene.finger_indices]
    back = config.pregrasp_distance * lift_height / config.lift_height  # shorter near reach
    retreat_to = translated(X_place, -back * X_place.rotation().matrix()[:, 2])
    retreat = cartesian_move(scene, q_open, retreat_to, opening, config, rng)
    seconds["straight"] += time.perf_counter() - tic
    if isinstance(retreat, PlanningFailure):
        return PlanningFailure(retreat.kind, f"retreat: {retreat.reason}")
    segments.append(ArmSegment("retreat", retreat, opening, "touch_target"))
    return PickPlacePlan(grasp, X_place, segments, held)


# ---------------------------------------------------------------------------- timing
def time_segments(scene: PlanningScene, plan: PickPlacePlan,
                  timing: TimingConfig = TimingConfig(),
                  config: MotionConfig = MotionConfig()) -> list[TimedTrajectory] | PlanningFailure:
    """TOPPRA-time every segment (arm joints only) and re-check the timed curve.

    A segment whose timed (corner-rounded) curve collides is re-timed along its exact
    polyline, stopping at each corner, which is what the planner checked.
    """
    limits = scene.limits
    results = []
    for segment in plan.segments:
        set_mode(scene, segment.mode, plan.held)
        timed = time_segment(scene, segment, limits, timing, config)
        if isinstance(timed, PlanningFailure):
            set_mode(scene, "free")
            return PlanningFailure(timed.kind, f"{segment.name}: {timed.reason}")
        segment.timed = timed
        results.append(timed)
    set_mode(scene, "free")
    return results


def time_segment(scene: PlanningScene, segment: ArmSegment, limits, timing: TimingConfig,
                 config: MotionConfig) -> TimedTrajectory | PlanningFailure:
    """Timed trajectory of one segment, collision-checked in the scene's current mode."""
    waypoints = segment.path[:, scene.arm_indices]
    timed = time_parametrize(waypoints, limits, timing)
    if isinstance(timed, PlanningFailure):
        return timed
    if trajectory_free(scene, timed.trajectory, segment.width, config.verify_step):
        return timed
    pieces = []
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        piece = time_parametrize(np.array([a, b]), limits, timing)
        if isinstance(piece, PlanningFailure):
            return piece
        pieces.append(piece)
    trajectory = concatenate([p.trajectory for p in pieces])
    if not trajectory_free(scene, trajectory, segment.width, config.verify_step):
        return PlanningFailure("no_path", "the timed trajectory collides")
    return TimedTrajectory(trajectory, trajectory.end_time(),
                           max(p.velocity_ratio for p in pieces),
                           max(p.acceleration_ratio for p in pieces),
                           sum(p.attempts for p in pieces), sum(p.solve_seconds for p in pieces))


def sample_trajectory(trajectory: PiecewisePolynomial, max_step: float) -> np.ndarray:
    """Configurations along a trajectory no more than ``max_step`` apart (max-norm)."""
    t0, t1 = trajectory.start_time(), trajectory.end_time()
    coarse = np.linspace(t0, t1, max(2, int(np.ceil((t1 - t0) / 0.01)) + 1))
    values = trajectory.vector_values(coarse)
    travel = np.concatenate([[0.0], np.cumsum(np.max(np.abs(np.diff(values, axis=1)), axis=0))])
    count = max(2, int(np.ceil(travel[-1] / max_step)) + 1)
    times = np.interp(np.linspace(0.0, travel[-1], count), travel, coarse)
    return trajectory.vector_values(times).T


def trajectory_free(scene: PlanningScene, trajectory: PiecewisePolynomial, width: float,
                    max_step: float) -> bool:
    """Whether every densely sampled configuration is collision-free."""
    for arm_q in sample_trajectory(trajectory, max_step):
        if not scene.config_free(scene.full_q(arm_q, width)):
            return False
    return True
