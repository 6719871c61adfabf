"""Pick, carry and place plans for the executor, composed from the planners in ``planning``.

``planning.arm_motion.plan_pick_and_place`` picks and places from one base pose (the
planning benchmark). The executor drives in between, so its plan is split in two:

- pick (at the grasp pose): approach (RRT) -> descend (straight) -> close -> lift
  (straight, holding); the base then drives with the arm as lifted (the carry posture);
- place (at the goal furniture, after driving): pre-place (straight, else RRT; holding) ->
  lower (straight) -> open -> retreat (straight) -> stow (RRT, free, round the object just
  set down).

Planning sees only what the head camera saw (PerceivedTarget): the target's cloud, the scene
cloud as voxel columns, unseen table-top space as occupied, and the furniture boxes. Every
segment is TOPPRA-timed and re-checked densely (``time_segment``). Failures come back typed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform
from scipy.spatial import cKDTree

from planning.arm_motion import (
    ArmSegment,
    HeldObject,
    MotionConfig,
    cartesian_move,
    place_pose,
    rrt_connect,
    set_mode,
    time_segment,
)
from planning.failures import PlanningFailure
from planning.grasp import Grasp
from planning.ik import IkConfig, solve_ik, translated
from planning.navigation import ARM_MOUNT_XY
from planning.obstacles import DepthView, ObstacleBox, cloud_to_boxes, within_hull
from planning.robot_model import RobotPlacement
from planning.scene import PlanningScene
from planning.timing import TimingConfig

# What the camera did not see near a table top counts as occupied up to this height, and
# seen clutter hides this much behind it (as in benchmarks/planning.py).
UNSEEN_HEIGHT = 0.3
PICK_SCENE_RADIUS = 0.9  # m round the target: what the grasp's planning scene holds
CLUTTER_SHADOW = 0.10
# Seen clutter this far (m, horizontally) beyond the target's radius is voxelised at
# CLUTTER_FINE_VOXEL instead of CLUTTER_VOXEL: the fingers and palm work within it, and a
# 2 cm voxel of a pencil cup 9 cm from a pen took the palm's clearance from every IK solution
# (seed 8).
CLUTTER_VOXEL = 0.02
CLUTTER_FINE_VOXEL = 0.01
CLUTTER_FINE_RADIUS = 0.12
# Joint velocity and acceleration limits are scaled by this while holding an object.
HOLDING_RATE_SCALE = 0.4
# Shallow grasps: a centimetre of lever about the pads counts as much as a millimetre of pad
# on the body (rank_for_holding).
LEVER_WEIGHT = 0.1
# At the goal, seen points this close to the carried object's hull are the object itself:
# the hull comes from the pick's view, and the goal's view sees its other side (a carried
# umbrella's lay up to 5.8 cm outside it).
HELD_CLOUD_MARGIN = 0.08


@dataclass
class PerceivedTarget:
    """What one head-camera view gave of the target: world clouds and the view itself."""

    object_points: np.ndarray  # (N, 3)
    scene_points: np.ndarray  # (M, 3), target and robot pixels removed
    viewpoint: np.ndarray  # camera position
    view: DepthView
    support: ObstacleBox  # the furniture top it stands on

    @property
    def centroid(self) -> np.ndarray:
        return self.object_points.mean(axis=0)

    @property
    def radius(self) -> float:
        c = self.centroid
        return float(np.max(np.linalg.norm(self.object_points[:, :2] - c[:2], axis=1)))

    @property
    def height(self) -> float:
        """How far the seen object rises above the top it stands on."""
        return float(self.object_points[:, 2].max() - self.support.top)


@dataclass
class ArmPlan:
    """Timed segments to execute in order, plus what the pick or place decided."""

    segments: list[ArmSegment]
    grasp: Grasp | None = None
    held: HeldObject | None = None
    q_end: np.ndarray | None = None  # arm angles at the end
    seconds: dict[str, float] = field(default_factory=dict)
    place_xy: np.ndarray | None = None


def pad_overlap(grasp: Grasp, points: np.ndarray, pad_half_width: float = 0.01) -> float:
    """How far (along the approach) the object's points reach between the pads: a friction
    hold needs the pads on the object's body, not on a rim's last centimetre."""
    X = grasp.pose.inverse().GetAsMatrix4()
    local = (X[:3, :3] @ np.asarray(points, float).T).T + X[:3, 3]
    inside = ((np.abs(local[:, 0]) <= pad_half_width)
              & (np.abs(local[:, 1]) <= grasp.width / 2 + 0.01)
              & (local[:, 2] >= -0.05) & (local[:, 2] <= 0.02))
    if int(inside.sum()) < 5:
        return 0.0
    return float(np.ptp(local[inside, 2]))


def lever_arm(grasp: Grasp, points: np.ndarray) -> float:
    """How far, in plan, the object's centroid lies from the line between the pads: gravity
    and the carry's accelerations turn the object about that line with this lever, and two
    small pad contacts resist little torque (a phone pinched near one end swings out)."""
    return _lever_about(grasp, np.asarray(points, float).mean(axis=0)[:2])


def _lever_about(grasp: Grasp, centroid_xy: np.ndarray) -> float:
    axis = np.asarray(grasp.closing_axis[:2], float)
    offset = centroid_xy - grasp.pose.translation()[:2]
    if np.linalg.norm(axis) < 1e-6:  # a vertical closing axis: the whole offset
        return float(np.linalg.norm(offset))
    axis /= np.linalg.norm(axis)
    return float(np.linalg.norm(offset - (offset @ axis) * axis))


def rank_for_holding(grasps: list[Grasp], points: np.ndarray, deep: float = 0.03,
                     lever_weight: float = LEVER_WEIGHT) -> list[Grasp]:
    """Grasps whose pads overlap the object at least ``deep`` first, in the planner's order;
    then the shallower ones, deepest and most central first (physics grasping holds by
    friction alone: on a flat object lying on a table a few millimetres more of pad on its
    body decide, and so does the lever about the pads; ``lever_weight`` trades them)."""
    overlaps = [pad_overlap(g, points) for g in grasps]
    centroid_xy = np.asarray(points, float).mean(axis=0)[:2]

    def key(k: int) -> tuple[bool, float]:
        if overlaps[k] >= deep:
            return False, k
        return True, -overlaps[k] + lever_weight * _lever_about(grasps[k], centroid_xy)

    return [grasps[k] for k in sorted(range(len(grasps)), key=key)]


def pick_scene(placement: RobotPlacement, known: list[ObstacleBox],
               target: PerceivedTarget) -> PlanningScene:
    """The planning scene at the grasp pose from one view (see module docstring)."""
    target_boxes = cloud_to_boxes(target.object_points, 0.02, known=known, known_margin=0.003,
                                  viewpoint=target.viewpoint, shadow_depth=0.02, name="target")
    return PlanningScene(placement, known, pick_clutter(target, known), target_boxes)


def pick_clutter(target: PerceivedTarget, known: list[ObstacleBox]) -> list[ObstacleBox]:
    """Voxel columns of what lies round the target: seen clutter with its shadow, and space
    the view did not see; fine voxels in a ring round the target, where the hand works,
    coarse ones beyond (out to PICK_SCENE_RADIUS)."""
    centre = target.centroid
    distance = np.linalg.norm(target.scene_points[:, :2] - centre[:2], axis=1)
    fine_radius = target.radius + CLUTTER_FINE_RADIUS
    fine = distance < fine_radius
    coarse = ~fine & (distance < PICK_SCENE_RADIUS)
    clutter = []
    for points, (inner, outer), voxel, name in (
            (target.scene_points[coarse], (fine_radius, PICK_SCENE_RADIUS), CLUTTER_VOXEL,
             "clutter"),
            (target.scene_points[fine], (target.radius + 0.08, fine_radius), CLUTTER_FINE_VOXEL,
             "clutter_fine")):
        # unseen space on a lattice of the voxels' own size: coarser points left holes
        hidden = target.view.unknown_above(target.support, UNSEEN_HEIGHT, step=voxel,
                                           keep_out=(centre, inner), within=(centre, outer))
        clutter += cloud_to_boxes(np.vstack([points, hidden]), voxel, known=known,
                                  viewpoint=target.viewpoint, shadow_depth=CLUTTER_SHADOW,
                                  clear_of=target.object_points, name=name)
    return clutter


def place_scene(placement: RobotPlacement, known: list[ObstacleBox],
                seen_points: np.ndarray, viewpoint: np.ndarray) -> PlanningScene:
    """The planning scene at the goal: furniture plus what the camera saw on the goal top."""
    clutter = cloud_to_boxes(seen_points, 0.02, known=known, viewpoint=viewpoint,
                             shadow_depth=CLUTTER_SHADOW, name="clutter") if len(
        seen_points) else []
    return PlanningScene(placement, known, clutter, ())


def _timed(scene: PlanningScene, segment: ArmSegment, held: HeldObject | None,
           limits, config: MotionConfig) -> ArmSegment | PlanningFailure:
    set_mode(scene, segment.mode, held)
    if segment.mode == "holding":  # gentle while the object hangs in the fingers
        limits = limits.scaled(HOLDING_RATE_SCALE, HOLDING_RATE_SCALE)
    timed = time_segment(scene, segment, limits, TimingConfig(), config)
    if isinstance(timed, PlanningFailure):
        return PlanningFailure(timed.kind, f"{segment.name}: {timed.reason}")
    segment.timed = timed
    return segment


def plan_pick(scene: PlanningScene, q_start: np.ndarray, grasps: list[Grasp],
              target: PerceivedTarget, limits, rng: np.random.Generator,
              config: MotionConfig = MotionConfig(), max_grasps: int = 4,
              min_lift: float = 0.0) -> ArmPlan | PlanningFailure:
    """Approach, descend and lift for the first grasp that works end to end; the lift
    raises the object at least ``min_lift`` (to clear a higher goal top while carrying)."""
    reasons = []
    support_z = target.support.top
    for grasp in grasps[:max_grasps]:
        plan = _pick_with(scene, np.asarray(q_start, float), grasp, target, support_z,
                          limits, rng, config, min_lift)
        set_mode(scene, "free")
        if isinstance(plan, ArmPlan):
            return plan
        reasons.append(plan)
    if not reasons:
        return PlanningFailure("no_grasp", "no grasp to plan with")
    kind = "unreachable" if {r.kind for r in reasons} == {"unreachable"} else "no_path"
    return PlanningFailure(kind, f"{len(reasons)} grasps tried; first: {reasons[0].reason}")


def _pick_with(scene: PlanningScene, q_start: np.ndarray, grasp: Grasp,
               target: PerceivedTarget, support_z: float, limits, rng: np.random.Generator,
               config: MotionConfig, min_lift: float = 0.0) -> ArmPlan | PlanningFailure:
    if grasp.q_grasp is None or grasp.q_pregrasp is None:
        return PlanningFailure("unreachable", "the grasp has no IK solution")
    opening, width = grasp.opening, grasp.width
    X_WG = scene.tcp_pose(grasp.q_grasp)
    held = HeldObject(target.object_points, X_WG, support_z)
    set_mode(scene, "free")
    approach = rrt_connect(scene, scene.full_q(q_start, opening), grasp.q_pregrasp, config, rng)
    if isinstance(approach, PlanningFailure):
        return PlanningFailure(approach.kind, f"approach: {approach.reason}")
    set_mode(scene, "touch_target")
    descend = cartesian_move(scene, grasp.q_pregrasp, X_WG, opening, config, rng)
    if isinstance(descend, PlanningFailure):
        return PlanningFailure(descend.kind, f"descend: {descend.reason}")
    set_mode(scene, "holding", held)
    q_closed = descend[-1].copy()
    q_closed[scene.finger_indices] = scene.full_q(np.zeros(7), width)[scene.finger_indices]
    lift = None
    heights = (max(config.lift_height, min_lift), max(0.5 * config.lift_height, min_lift))
    for height in dict.fromkeys(heights):
        lift = cartesian_move(scene, q_closed, translated(X_WG, [0.0, 0.0, height]), width,
                              config, rng)
        if not isinstance(lift, PlanningFailure):
            break
    if isinstance(lift, PlanningFailure):
        return PlanningFailure(lift.kind, f"lift: {lift.reason}")
    # The lift's end is the carry posture: moving the arm on (a joint-space path turns the
    # gripper) lets an object held by two point contacts pivot out of the fingers.
    segments = [ArmSegment("approach", approach, opening, "free"),
                ArmSegment("descend", descend, opening, "touch_target"),
                ArmSegment("lift", lift, width, "holding")]
    for segment in segments:
        timed = _timed(scene, segment, held, limits, config)
        if isinstance(timed, PlanningFailure):
            return timed
    set_mode(scene, "free")
    return ArmPlan(segments, grasp=grasp, held=held, q_end=scene.arm_q(lift[-1]))


def without_held_object(cloud: np.ndarray, held_points: np.ndarray,
                        margin: float = HELD_CLOUD_MARGIN) -> np.ndarray:
    """The cloud less its points within ``margin`` of the carried object's convex hull (the
    shape the planner carries; within ``margin`` of its points where they span no volume).

    At the goal the camera sees the object in the hand. A long one (an umbrella) reaches past
    the radius round the tool that the executor already drops, and those points would
    otherwise become obstacles that the carried hull starts inside of.
    """
    cloud = np.asarray(cloud, float).reshape(-1, 3)
    held_points = np.asarray(held_points, float).reshape(-1, 3)
    if not len(cloud) or not len(held_points):
        return cloud
    inside = within_hull(cloud, held_points, margin)
    if inside is None:  # flat: within ``margin`` of its points
        distance, _ = cKDTree(held_points).query(cloud, distance_upper_bound=margin)
        inside = np.isfinite(distance)
    return cloud[~inside]


def held_in_new_scene(held: HeldObject, X_WG_now: RigidTransform) -> HeldObject:
    """The held object's points and support, moved with the gripper to its pose now."""
    X = X_WG_now @ held.X_WG.inverse()
    points = (X.GetAsMatrix4() @ np.c_[held.points, np.ones(len(held.points))].T)[:3].T
    support = held.support_z
    if support is not None:
        bottom = np.array([*held.points[:, :2].mean(axis=0), support])
        support = float((X @ bottom)[2])
    return HeldObject(points, X_WG_now, support)


def plan_place(scene: PlanningScene, q_start: np.ndarray, width: float, opening: float,
               held: HeldObject, place_xy: np.ndarray, surface_z: float, q_stow: np.ndarray,
               limits, rng: np.random.Generator, config: MotionConfig = MotionConfig(),
               max_poses: int = 4) -> ArmPlan | PlanningFailure:
    """Pre-place, lower, (open), retreat and stow from the carry posture at the goal, for
    the first place pose (lift height x yaw about the vertical) that works end to end; the
    stow segment is left out where the stow posture collides from this base pose.

    Place poses the carry posture reaches by a straight move are tried first (those it does
    not cost an IK solution each), then the others with RRT-Connect to the pre-place
    (``max_poses`` failures in each pass at most): a random path swings the held object
    round (a pen pinched 3.8 cm off its middle rose 0.7 m on one, tipped 24 degrees and fell
    out, build_workspace seed 8), a straight one keeps its orientation."""
    q_now = scene.full_q(np.asarray(q_start, float), width)
    poses = [(height, math.radians(yaw_deg))
             for height in (config.lift_height, 0.5 * config.lift_height)
             for yaw_deg in config.place_yaws_deg]
    reached: set[int] = set()  # poses planned on from a straight pre-place move
    blocked: dict[int, np.ndarray] = {}  # pre-place IK solutions no straight move reached
    failures: list[PlanningFailure] = []
    for straight_only in (True, False):
        reasons = []
        for k, (height, yaw) in enumerate(poses):
            if len(reasons) >= max_poses:
                break
            if k in reached:
                continue
            set_mode(scene, "holding", held)
            X_place = place_pose(held.X_WG, held.points, place_xy, surface_z, config.place_drop,
                                 yaw, held.support_z)
            if k in blocked:  # its straight move failed in the first pass
                to_pre = rrt_connect(scene, q_now, blocked[k], config, rng)
            else:
                q_pre = solve_ik(scene, translated(X_place, [0.0, 0.0, height]), width,
                                 np.asarray(q_start, float), IkConfig(), rng)
                if isinstance(q_pre, PlanningFailure):
                    continue
                to_pre = cartesian_move(scene, q_now, scene.tcp_pose(q_pre), width, config, rng)
                if not isinstance(to_pre, PlanningFailure):
                    reached.add(k)
                elif straight_only:
                    blocked[k] = q_pre
                    continue
                else:
                    to_pre = rrt_connect(scene, q_now, q_pre, config, rng)
            if isinstance(to_pre, PlanningFailure):
                plan = PlanningFailure(to_pre.kind, f"to pre-place: {to_pre.reason}")
            else:
                plan = _place_with(scene, to_pre, width, opening, held, X_place, q_stow,
                                   limits, rng, config)
            set_mode(scene, "free")
            if isinstance(plan, ArmPlan):
                plan.place_xy = place_xy
                return plan
            reasons.append(plan)
        failures += reasons
    set_mode(scene, "free")
    if not failures:
        return PlanningFailure("unreachable", "no reachable place pose")
    return PlanningFailure(failures[0].kind, f"{len(failures)} place poses tried; first: "
                                             f"{failures[0].reason}")


def _place_with(scene: PlanningScene, to_pre: np.ndarray, width: float, opening: float,
                held: HeldObject, X_place: RigidTransform, q_stow: np.ndarray, limits,
                rng: np.random.Generator, config: MotionConfig) -> ArmPlan | PlanningFailure:
    """The place from the path to the pre-place pose on: lower, open, retreat, stow."""
    set_mode(scene, "holding", held)
    q_pre = to_pre[-1]
    lower = cartesian_move(scene, q_pre, X_place, width, config, rng)
    if isinstance(lower, PlanningFailure):
        return PlanningFailure(lower.kind, f"lower: {lower.reason}")
    set_mode(scene, "touch_target")
    q_open = lower[-1].copy()
    q_open[scene.finger_indices] = scene.full_q(np.zeros(7), opening)[scene.finger_indices]
    retreat = None
    for back in (config.pregrasp_distance, 0.5 * config.pregrasp_distance):
        retreat_to = translated(X_place, -back * X_place.rotation().matrix()[:, 2])
        retreat = cartesian_move(scene, q_open, retreat_to, opening, config, rng)
        if not isinstance(retreat, PlanningFailure):
            break
    if isinstance(retreat, PlanningFailure):
        return PlanningFailure(retreat.kind, f"retreat: {retreat.reason}")
    stow_mode = "free"
    set_mode(scene, stow_mode)
    scene.set_down(held_in_new_scene(held, X_place).points)
    stow = rrt_connect(scene, retreat[-1], scene.full_q(q_stow, opening), config, rng)
    if isinstance(stow, PlanningFailure):  # the pads may still touch the placed object
        stow_mode = "touch_target"
        set_mode(scene, stow_mode)
        stow = rrt_connect(scene, retreat[-1], scene.full_q(q_stow, opening), config, rng)
    segments = [ArmSegment("preplace", to_pre, width, "holding"),
                ArmSegment("lower", lower, width, "holding"),
                ArmSegment("retreat", retreat, opening, "touch_target")]
    stowed = not isinstance(stow, PlanningFailure)
    if stowed:
        segments.append(ArmSegment("stow", stow, opening, stow_mode))
    for segment in segments:
        timed = _timed(scene, segment, held, limits, config)
        if isinstance(timed, PlanningFailure):
            return timed
    # No stow from here (the stowed arm would stand in the goal furniture or what is on
    # it, with the base this close): the plan ends raised after the retreat; the caller
    # backs the base off and stows there.
    q_end = q_stow if stowed else scene.arm_q(retreat[-1])
    return ArmPlan(segments, held=held, q_end=np.asarray(q_end, float))


def plan_stow(scene: PlanningScene, q_start: np.ndarray, width: float, q_stow: np.ndarray,
              limits, rng: np.random.Generator,
              config: MotionConfig = MotionConfig()) -> ArmPlan | PlanningFailure:
    """Back to the stow posture in free space (after a failed grasp, say)."""
    set_mode(scene, "free")
    start = scene.full_q(np.asarray(q_start, float), width)
    mode = "free" if scene.config_free(start) else "touch_target"
    set_mode(scene, mode)
    path = rrt_connect(scene, start, scene.full_q(q_stow, width), config, rng)
    if isinstance(path, PlanningFailure):
        set_mode(scene, "free")
        return path
    segment = ArmSegment("stow", path, width, mode)
    timed = _timed(scene, segment, None, limits, config)
    set_mode(scene, "free")
    if isinstance(timed, PlanningFailure):
        return timed
    return ArmPlan([segment], q_end=np.asarray(q_stow, float))


def mount_xy(base_pose: np.ndarray) -> np.ndarray:
    """World xy of the arm's mount for a base pose."""
    x, y, yaw = base_pose
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([x + c * ARM_MOUNT_XY[0] - s * ARM_MOUNT_XY[1],
                     y + s * ARM_MOUNT_XY[0] + c * ARM_MOUNT_XY[1]])
