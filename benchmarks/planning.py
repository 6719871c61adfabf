"""Planning benchmark: random table-top pick-and-place problems seen by the head camera.

    .venv/bin/python benchmarks/planning.py [--problems 200] [--seed 0] [--json OUT]

Each problem is a room (5 x 4 m) with a table at a random pose, a shelf and a side table,
and 3-6 random library objects on the table. One of them is the target. The mobile robot
starts at a random free pose; the base planner chooses a standoff pose that puts the arm's
mount 0.5 m (up to 0.7 m) from the target and plans and times a path there. The station is
built with the robot at that pose and the head tilted at the target, and one head-camera
frame (640 x 480) is rendered. Its depth becomes a world cloud; the label image splits it
into the target's cloud and the scene cloud (the robot's own pixels are dropped, as a
self-filter would). Planning then sees only that: furniture boxes from the map, clutter as
voxel columns from the scene cloud, the target's cloud. It plans grasps, the pick-and-place
arm motion (to a free point on the table within reach), and TOPPRA timing.

Every timed trajectory is then sampled densely (0.01 rad) and checked against the true
geometry: the furniture, and the objects' own convex collision hulls at their true poses,
with no padding; while carrying, the true object's hull rides in the gripper. The base
trajectory is checked against the furniture footprints.

Reported: the grasp-found rate (over reachable, visible targets), IK success, the
collision-free rate, median and 95th-percentile planning time per phase, TOPPRA time per
trajectory and the largest limit violation, with per-category grasp rates.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from perception.pointcloud import depth_to_cloud  # noqa: E402
from planning.arm_motion import (  # noqa: E402
    HeldObject,
    choose_place_point,
    plan_pick_and_place,
    sample_trajectory,
    set_mode,
    time_segments,
)
from planning.failures import PlanningFailure  # noqa: E402
from planning.grasp import UnreachableGrasps, alternative_standoffs, plan_grasps  # noqa: E402
from planning.navigation import (  # noqa: E402
    ARM_MOUNT_XY,
    ROBOT_FOOTPRINT,
    BasePlanner,
    OccupancyGrid,
    time_base_path,
)
from planning.obstacles import (  # noqa: E402
    DepthView,
    ObstacleBox,
    boxes_overlap,
    cloud_to_boxes,
)
from planning.robot_model import RobotPlacement  # noqa: E402
from planning.scene import PlanningScene, SceneConfig  # noqa: E402
from systems import load_scenario  # noqa: E402
from systems.cameras import camera_intrinsics  # noqa: E402
from systems.errors import ScenarioError  # noqa: E402
from systems.layout import Layout, object_spec, resolve_layout  # noqa: E402
from systems.robot import HEAD_HEIGHT, HEAD_X  # noqa: E402
from systems.scenario import STOW_ARM_POSTURE  # noqa: E402
from systems.station import build_station  # noqa: E402

ROOM = (5.0, 4.0)
WALL = 0.1
GRASP_REACH = 0.5  # m from the arm's mount to the target, horizontally
CAMERA = ("{name: head, width: 640, height: 480, fps: 10.0, focal: !FovDegrees {y: 58.0}, "
          "z_far: 8.0, X_PB: {base_frame: 'afx_base::head_camera_link', "
          "rotation: !Rpy {deg: [-90.0, 0.0, -90.0]}}}")
STOW = np.array(STOW_ARM_POSTURE)
TRUTH_STEP = 0.01  # rad between configurations checked against the true geometry
MIN_TARGET_POINTS = 30
MAX_OPENING = 0.11
# Hidden space behind seen clutter taken as occupied, along the camera rays (a lamp's shade
# is seen from the front; its back is not).
CLUTTER_SHADOW = 0.10
# Table-top space the camera did not see to be free (outside its view, hidden behind
# objects or the robot's own arm) counts as occupied up to this height above the top.
UNSEEN_HEIGHT = 0.3
# Standoff poses tried per problem: where no grasp is found from the first, the robot drives
# to another (alternative_standoffs) and looks again, as the executor does.
MAX_VIEWS = 3


@dataclass
class ProblemResult:
    """What happened in one problem (times in seconds)."""

    index: int
    seed: int
    category: str = ""
    variant: int = -1
    # ok, no_room, no_standoff, not_visible, no_grasp, ik, path, timing, error (a crash)
    outcome: str = ""
    reason: str = ""
    target_points: int = 0
    base_path_found: bool = False
    base_collision_free: bool | None = None
    grasp_found: bool = False
    ik_ok: bool = False
    arm_planned: bool = False
    trajectories: int = 0
    trajectories_free: int = 0
    segment_free: dict[str, bool] = field(default_factory=dict)
    times: dict[str, float] = field(default_factory=dict)
    toppra_s: list[float] = field(default_factory=list)
    max_violation: float = 0.0
    grasp_width: float = 0.0
    fits_gripper: bool = False  # ground truth: narrow and tall enough to pinch from a table
    views: int = 0  # standoff poses the target was seen and grasps planned from


# ---------------------------------------------------------------------------- problems
def _furniture_boxes(layout: Layout) -> list[ObstacleBox]:
    """The furniture pieces' boxes in the world: the map planning is given."""
    boxes = []
    for piece in layout.furniture:
        c, s = math.cos(piece.yaw), math.sin(piece.yaw)
        for box in piece.boxes:
            x, y, z = box.center
            boxes.append(ObstacleBox((piece.xy[0] + c * x - s * y, piece.xy[1] + s * x + c * y, z),
                                     box.size, piece.yaw, f"{piece.name}_{box.name}"))
    return boxes


def _room_boxes() -> list[ObstacleBox]:
    sx, sy = ROOM
    h = 2.4
    return [ObstacleBox((0.0, 0.0, -0.05), (sx + 2 * WALL, sy + 2 * WALL, 0.1), 0.0, "floor"),
            ObstacleBox(((sx + WALL) / 2, 0.0, h / 2), (WALL, sy + 2 * WALL, h), 0.0, "wall"),
            ObstacleBox((-(sx + WALL) / 2, 0.0, h / 2), (WALL, sy + 2 * WALL, h), 0.0, "wall"),
            ObstacleBox((0.0, (sy + WALL) / 2, h / 2), (sx, WALL, h), 0.0, "wall"),
            ObstacleBox((0.0, -(sy + WALL) / 2, h / 2), (sx, WALL, h), 0.0, "wall")]


def _scenario_text(seed: int, rng: np.random.Generator, robot: str = "") -> str:
    table = (rng.uniform(-0.9, 0.9), rng.uniform(-0.5, 0.5), rng.uniform(-180, 180))
    shelf_side = rng.choice([-1, 1])
    shelf = (rng.uniform(-2.0, 2.0), shelf_side * (ROOM[1] / 2 - 0.25),
             0.0 if shelf_side < 0 else 180.0)
    side = (rng.choice([-1, 1]) * 2.1, rng.uniform(-1.4, 1.4), rng.uniform(0, 90))
    count = int(rng.integers(3, 7))
    furniture = (f"[{{name: table, kind: table, xy: [{table[0]:.3f}, {table[1]:.3f}], "
                 f"yaw_deg: {table[2]:.1f}}}, {{name: shelf, kind: shelf, xy: [{shelf[0]:.3f}, "
                 f"{shelf[1]:.3f}], yaw_deg: {shelf[2]:.1f}}}, {{name: side, kind: side_table, "
                 f"xy: [{side[0]:.3f}, {side[1]:.3f}], yaw_deg: {side[2]:.1f}}}]")
    return (f"{{random_seed: {seed}, "
            f"room: {{size: [{ROOM[0]}, {ROOM[1]}], furniture: {furniture}}}, "
            f"sample_objects: [{{count: {count}, surfaces: [table]}}], "
            f"robot: {{model: mobile{robot}}}, cameras: {{head: {CAMERA}}}}}")


def _furniture_apart(boxes: list[ObstacleBox]) -> bool:
    """No two pieces' footprints (grown by 0.3 m, room for the robot's arm) overlap."""
    pieces: dict[str, list[ObstacleBox]] = {}
    for box in boxes:
        pieces.setdefault(box.name.split("_")[0], []).append(box)
    outlines = []
    for parts in pieces.values():
        top = max(parts, key=lambda b: b.size[0] * b.size[1])
        outlines.append(top)
    for i in range(len(outlines)):
        for j in range(i + 1, len(outlines)):
            a, b = outlines[i], outlines[j]
            if boxes_overlap(np.array(a.center), a.rotation(), a.half,
                             np.array(b.center), b.rotation(), b.half + [0.3, 0.3, 10.0]):
                return False
    return True


def _random_start(planner: BasePlanner, rng: np.random.Generator) -> np.ndarray | None:
    for _ in range(500):
        pose = np.array([rng.uniform(-ROOM[0] / 2, ROOM[0] / 2),
                         rng.uniform(-ROOM[1] / 2, ROOM[1] / 2), rng.uniform(-math.pi, math.pi)])
        if planner.pose_free(pose) and planner.state_free(pose):
            return pose
    return None


# ---------------------------------------------------------------------------- one problem
def run_problem(index: int, seed: int) -> ProblemResult:
    result = ProblemResult(index, seed)
    rng = np.random.default_rng(seed)
    for _ in range(20):  # a random room whose furniture does not overlap and whose
        text = _scenario_text(seed, rng)  # objects fit on the table
        try:
            scenario = load_scenario(None, scenario_text=text)
            layout = resolve_layout(scenario, "benchmark")
        except ScenarioError:
            continue
        furniture = _furniture_boxes(layout)
        if _furniture_apart(furniture):
            break
    else:
        result.outcome = "no_room"
        result.reason = "20 random rooms had overlapping furniture or a full table"
        return result
    target = layout.objects[int(rng.integers(len(layout.objects)))]
    result.category, result.variant = target.category, target.variant
    result.fits_gripper = _fits_gripper(target)
    known = furniture + _room_boxes()

    # -- base: standoff pose and a timed path there
    tic = time.perf_counter()
    grid = OccupancyGrid.from_boxes(known, (-ROOM[0] / 2 - WALL, -ROOM[1] / 2 - WALL,
                                            ROOM[0] / 2 + WALL, ROOM[1] / 2 + WALL), 0.05)
    planner = BasePlanner(grid)
    result.times["base_grid"] = time.perf_counter() - tic
    start = _random_start(planner, rng)
    tic = time.perf_counter()
    standoff = planner.standoff_pose(target.xyz[:2], GRASP_REACH, ARM_MOUNT_XY,
                                     prefer_xy=None if start is None else start[:2],
                                     extra=(0.0, 0.05, 0.1, 0.15, 0.2))
    result.times["standoff"] = time.perf_counter() - tic
    if isinstance(standoff, PlanningFailure):
        result.outcome, result.reason = "no_standoff", standoff.reason
        return result
    if start is not None:
        tic = time.perf_counter()
        path = planner.plan(start, standoff)
        result.times["base_astar"] = time.perf_counter() - tic
        if isinstance(path, PlanningFailure):
            result.reason = f"base: {path}"
        else:
            result.base_path_found = True
            timed = time_base_path(planner, path)
            if not isinstance(timed, PlanningFailure):
                result.times["base_toppra"] = timed.solve_seconds
                result.max_violation = max(result.max_violation, timed.limit_violation)
                result.base_collision_free = _base_free_truth(timed.trajectory, furniture)

    # -- perception and grasp planning from the standoff pose; where no grasp is found
    # the robot moves on to another standoff (as the executor would) and looks again.
    pose: np.ndarray | None = standoff
    position = standoff
    visited: list[np.ndarray] = []
    attempt: _View | None = None
    while pose is not None and len(visited) < MAX_VIEWS:
        if visited and not _drive(result, planner, position, pose, furniture):
            visited.append(pose)  # cannot get there: the next one
        else:
            position = pose
            view = _perceive(result, scenario, layout, target, pose, furniture, known, seed)
            if attempt is None:
                result.target_points = len(view.object_points)
                if len(view.object_points) < MIN_TARGET_POINTS:
                    result.outcome = "not_visible"
                    result.reason = f"{len(view.object_points)} target pixels"
                    return result
            visited.append(pose)
            result.views += 1
            if len(view.object_points) >= MIN_TARGET_POINTS or attempt is None:
                attempt = view
            if not isinstance(attempt.grasps, PlanningFailure):
                break
        # the next standoff, from what the latest failure says (out-of-reach grasps)
        latest = attempt.grasps
        candidates = latest.grasps if isinstance(latest, UnreachableGrasps) else ()
        options = alternative_standoffs(planner, target.xyz[:2], position, grasps=candidates,
                                        distance=GRASP_REACH, count=1, visited=visited)
        pose = options[0] if options else None
    view = attempt
    grasps = view.grasps
    if isinstance(grasps, PlanningFailure):
        result.outcome, result.reason = "no_grasp", grasps.reason
        return result
    result.grasp_found = True
    result.times["grasp_ik"] = grasps.seconds.get("ik", 0.0)
    x, y, yaw = view.pose
    scene, table = view.scene, view.table
    object_points, centre = view.object_points, view.object_points.mean(axis=0)
    mount = np.array([x + math.cos(yaw) * ARM_MOUNT_XY[0] - math.sin(yaw) * ARM_MOUNT_XY[1],
                      y + math.sin(yaw) * ARM_MOUNT_XY[0] + math.cos(yaw) * ARM_MOUNT_XY[1]])
    on_table = np.vstack([view.scene_points, object_points, view.hidden])  # place where free
    on_table = on_table[on_table[:, 2] > table.top + 0.01]
    place = choose_place_point(table, mount, occupied_xy=on_table, clearance=view.radius + 0.04,
                               avoid_xy=centre[:2])
    if isinstance(place, PlanningFailure):  # the table is full: put it back where it was
        place = centre[:2]
    prng = np.random.default_rng(seed + 2)
    tic, cpu = time.perf_counter(), time.process_time()
    plan = plan_pick_and_place(scene, STOW, grasps.grasps, object_points, place, table.top,
                               support_z=table.top, rng=prng)
    result.times["arm"] = time.perf_counter() - tic
    result.times["arm_cpu"] = time.process_time() - cpu  # what it costs on a loaded machine
    if isinstance(plan, PlanningFailure):
        result.outcome = "ik" if plan.kind == "unreachable" else "path"
        result.ik_ok = plan.kind != "unreachable"
        result.reason = plan.reason
        return result
    result.ik_ok = result.arm_planned = True
    result.times.update({f"arm_{k}": v for k, v in plan.seconds.items()})
    result.grasp_width = plan.grasp.width
    tic = time.perf_counter()
    timed = time_segments(scene, plan)
    result.times["timing"] = time.perf_counter() - tic
    if isinstance(timed, PlanningFailure):
        result.outcome, result.reason = "timing", timed.reason
        return result
    result.toppra_s += [t.solve_seconds for t in timed]
    result.max_violation = max([result.max_violation] + [t.limit_violation for t in timed])

    # -- the truth: dense check of every trajectory against the true geometry
    tic = time.perf_counter()
    _truth_check(result, plan, layout, target, known, view.placement, table.top)
    result.times["truth_check"] = time.perf_counter() - tic
    result.outcome = "ok"
    return result


@dataclass
class _View:
    """What the robot saw from one base pose and the grasps it planned on that."""

    pose: np.ndarray
    placement: RobotPlacement
    object_points: np.ndarray
    scene_points: np.ndarray
    hidden: np.ndarray
    radius: float
    table: ObstacleBox
    scene: PlanningScene | None = None
    grasps: object = None  # GraspPlan | PlanningFailure


def _add_time(result: ProblemResult, key: str, seconds: float) -> None:
    result.times[key] = result.times.get(key, 0.0) + seconds


def _drive(result: ProblemResult, planner: BasePlanner, start: np.ndarray, goal: np.ndarray,
           furniture: list[ObstacleBox]) -> bool:
    """Plan, time and truth-check a base move between standoff poses; whether it worked."""
    tic = time.perf_counter()
    path = planner.plan(start, goal)
    _add_time(result, "base_astar", time.perf_counter() - tic)
    if isinstance(path, PlanningFailure):
        return False
    timed = time_base_path(planner, path)
    if isinstance(timed, PlanningFailure):
        return False
    result.toppra_s.append(timed.solve_seconds)
    result.max_violation = max(result.max_violation, timed.limit_violation)
    free = _base_free_truth(timed.trajectory, furniture)
    result.base_collision_free = free and result.base_collision_free is not False
    return True


def _perceive(result: ProblemResult, scenario, layout: Layout, target, pose: np.ndarray,
              furniture: list[ObstacleBox], known: list[ObstacleBox], seed: int) -> _View:
    """Render one head-camera frame at ``pose``, build the planning scene from it and plan
    grasps (times add up over the views of a problem)."""
    x, y, yaw = pose
    head = np.array([x + math.cos(yaw) * HEAD_X, y + math.sin(yaw) * HEAD_X])
    tilt = math.degrees(math.atan2(HEAD_HEIGHT - (target.xyz[2] + 0.5 * target.height),
                                   float(np.linalg.norm(np.asarray(target.xyz[:2]) - head))))
    tilt = float(np.clip(tilt, -29.0, 74.0))
    scenario.robot.base_xy = [float(x), float(y)]
    scenario.robot.base_yaw_deg = math.degrees(yaw)
    scenario.robot.head_tilt_deg = tilt
    tic = time.perf_counter()
    station = build_station(scenario, layout)
    context = station.diagram.CreateDefaultContext()
    sensor = station.diagram.GetSubsystemByName("camera_head")
    sensor_context = sensor.GetMyContextFromRoot(context)
    depth = np.array(sensor.depth_image_32F_output_port().Eval(sensor_context).data)[..., 0]
    label = np.array(sensor.label_image_output_port().Eval(sensor_context).data)[..., 0]
    X_WC = station.camera_pose("head", station.plant.GetMyContextFromRoot(context))
    intrinsics = camera_intrinsics(station.camera_configs["head"])
    _add_time(result, "render", time.perf_counter() - tic)
    target_label = int(station.object_body(target.name).index())
    robot_labels = [k for k, info in station.labels.items() if info.kind == "robot"]
    viewpoint = X_WC.translation()
    object_depth = np.where(label == target_label, depth, np.inf)
    object_cloud = depth_to_cloud(object_depth, intrinsics).transformed(X_WC.GetAsMatrix4())
    scene_depth = np.where((label == target_label) | np.isin(label, robot_labels), np.inf, depth)
    scene_cloud = depth_to_cloud(scene_depth, intrinsics, stride=2).transformed(X_WC.GetAsMatrix4())
    object_points = object_cloud.points
    table = max((b for b in furniture if b.name.startswith("table")), key=lambda b: b.top)
    placement = RobotPlacement.mobile(x, y, yaw, math.radians(tilt))
    view = _View(np.asarray(pose, dtype=float), placement, object_points, np.zeros((0, 3)),
                 np.zeros((0, 3)), 0.0, table)
    if len(object_points) < MIN_TARGET_POINTS:
        return view
    centre = object_points.mean(axis=0)
    near = np.linalg.norm(scene_cloud.points[:, :2] - centre[:2], axis=1) < 0.9
    view.scene_points = scene_points = scene_cloud.points[near]

    # -- planning on what was seen
    tic = time.perf_counter()
    depth_view = DepthView(depth, intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy,
                           X_WC.GetAsMatrix4())
    view.radius = float(np.max(np.linalg.norm(object_points[:, :2] - centre[:2], axis=1)))
    view.hidden = depth_view.unknown_above(table, UNSEEN_HEIGHT,
                                           keep_out=(centre, view.radius + 0.08))
    clutter = cloud_to_boxes(np.vstack([scene_points, view.hidden]), 0.02, known=known,
                             viewpoint=viewpoint, shadow_depth=CLUTTER_SHADOW, name="clutter")
    target_boxes = cloud_to_boxes(object_points, 0.02, known=known, known_margin=0.003,
                                  viewpoint=viewpoint, shadow_depth=0.02, name="target")
    view.scene = PlanningScene(placement, known, clutter, target_boxes)
    _add_time(result, "scene", time.perf_counter() - tic)
    prng = np.random.default_rng(seed + 1 + 7919 * result.views)
    tic = time.perf_counter()
    # The grasp planner sees the same obstacles as the arm: furniture, clutter, unseen space.
    view.grasps = plan_grasps(object_points, scene_points, viewpoint=viewpoint,
                              furniture=known + clutter, support_z=table.top, scene=view.scene,
                              q_seed=STOW, rng=prng)
    _add_time(result, "grasp", time.perf_counter() - tic)
    return view


def _fits_gripper(placed) -> bool:
    """Ground truth, from the object's mesh: its narrowest horizontal width (over all
    directions) fits the opening with 4 mm to spare each side, and it stands at least 5 mm
    tall (the pads stop 2 mm above the table). Objects failing this can only be pinched by
    a part (a handle) or not at all (a notebook lying flat)."""
    spec = object_spec(placed.category, placed.variant, placed.seed)
    vertices = np.vstack([part.mesh.vertices for part in spec.parts])
    angles = np.radians(np.arange(0.0, 180.0, 2.0))
    directions = np.column_stack([np.cos(angles), np.sin(angles)])
    widths = np.ptp(vertices[:, :2] @ directions.T, axis=0)
    return bool(widths.min() <= MAX_OPENING - 2 * 0.004 and np.ptp(vertices[:, 2]) >= 0.005)


def _posed_parts(placed) -> list[np.ndarray]:
    """World vertices of each colliding part of a placed object (its SDF's convex hulls)."""
    spec = object_spec(placed.category, placed.variant, placed.seed)
    c, s = math.cos(placed.yaw), math.sin(placed.yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    offset = np.array([placed.xyz[0], placed.xyz[1], placed.xyz[2] + 1e-3])
    return [part.mesh.vertices @ R.T + offset for part in spec.parts if part.collision]


def _truth_check(result: ProblemResult, plan, layout: Layout, target, known,
                 placement: RobotPlacement, table_top: float) -> None:
    others = [part for placed in layout.objects if placed.name != target.name
              for part in _posed_parts(placed)]
    target_parts = _posed_parts(target)
    exact = SceneConfig(arm_padding=0.0, palm_padding=0.0, finger_padding=0.0,
                        free_finger_padding=0.0)
    truth = PlanningScene(placement, known, (), (), exact, hulls=others,
                          target_hulls=target_parts)
    true_held = HeldObject(np.vstack(target_parts), plan.held.X_WG, table_top)
    # The open gripper must not touch the true object on its way down (the target is an
    # obstacle then); while carrying, the true object's hull rides in the gripper.
    modes = {"approach": "free", "descend": "free", "lift": "holding", "carry": "holding",
             "place": "holding", "retreat": "touch_target"}
    for segment in plan.segments:
        if modes[segment.name] == "holding":  # the true hull, down to its resting face
            truth.attach(true_held.points, true_held.X_WG, table_top, clearance=0.0)
        else:
            set_mode(truth, modes[segment.name])
        free = all(truth.config_free(truth.full_q(q, segment.width))
                   for q in sample_trajectory(segment.timed.trajectory, TRUTH_STEP))
        result.segment_free[segment.name] = free
        result.trajectories += 1
        result.trajectories_free += int(free)
    set_mode(truth, "free")


def _base_free_truth(trajectory, furniture: list[ObstacleBox]) -> bool:
    """The base footprint (no margin) never overlaps a furniture box, sampled every 2 cm."""
    times = np.linspace(trajectory.start_time(), trajectory.end_time(),
                        max(2, int(np.ceil((trajectory.end_time() - trajectory.start_time())
                                           / 0.02)) + 1))
    for pose in trajectory.vector_values(times).T:
        robot = ROBOT_FOOTPRINT.as_box(pose)
        for box in furniture:
            if boxes_overlap(np.array(robot.center), robot.rotation(), robot.half,
                             np.array(box.center), box.rotation(), box.half):
                return False
    return True


# ---------------------------------------------------------------------------- summary
def _stats(values: list[float]) -> dict[str, float]:
    if not values:
        return {"n": 0}
    a = np.asarray(values)
    return {"n": int(len(a)), "median": float(np.median(a)), "p95": float(np.percentile(a, 95)),
            "max": float(a.max())}


def summarize(results: list[ProblemResult]) -> dict:
    reachable = [r for r in results
                 if r.outcome not in ("no_room", "no_standoff", "error", "not_visible")]
    grasped = [r for r in reachable if r.grasp_found]
    fitting = [r for r in reachable if r.fits_gripper]
    planned = [r for r in grasped if r.arm_planned]
    timed = [r for r in planned if r.outcome == "ok"]
    trajectories = sum(r.trajectories for r in timed)
    free = sum(r.trajectories_free for r in timed)
    base = [r for r in results if r.base_collision_free is not None]
    phases = {}
    for key in ("grasp", "grasp_ik", "arm", "arm_cpu", "arm_ik", "arm_free_space", "arm_straight",
                "timing", "base_astar", "base_toppra", "render", "scene", "truth_check"):
        phases[key] = _stats([r.times[key] for r in results if key in r.times])
    categories: dict[str, list[int]] = {}
    for r in reachable:
        categories.setdefault(r.category, [0, 0])
        categories[r.category][0] += int(r.grasp_found)
        categories[r.category][1] += 1
    outcomes: dict[str, int] = {}
    for r in results:
        outcomes[r.outcome] = outcomes.get(r.outcome, 0) + 1
    return {
        "problems": len(results),
        "outcomes": outcomes,
        "reachable_visible": len(reachable),
        "grasp_found_rate": len(grasped) / max(1, len(reachable)),
        "reachable_fitting": len(fitting),
        "grasp_found_rate_fitting": sum(r.grasp_found for r in fitting) / max(1, len(fitting)),
        "grasp_found_first_view_fitting": (sum(r.grasp_found and r.views == 1 for r in fitting)
                                           / max(1, len(fitting))),
        "views_per_reachable": {str(k): sum(r.views == k for r in reachable)
                                for k in range(1, MAX_VIEWS + 1)},
        "missed_fitting": [f"seed {r.seed} {r.category}/{r.variant}: {r.reason}"
                           for r in fitting if not r.grasp_found],
        "ik_success_rate": sum(r.ik_ok for r in grasped) / max(1, len(grasped)),
        "arm_planned_rate": len(planned) / max(1, len(grasped)),
        "trajectories": trajectories,
        "trajectories_collision_free": free,
        "collision_free_rate": free / max(1, trajectories),
        "problems_all_free": sum(r.trajectories == r.trajectories_free for r in timed),
        "base_paths": len(base),
        "base_collision_free_rate": (sum(bool(r.base_collision_free) for r in base)
                                     / max(1, len(base))),
        "toppra_per_trajectory_s": _stats([t for r in results for t in r.toppra_s]
                                          + [r.times["base_toppra"] for r in results
                                             if "base_toppra" in r.times]),
        "max_limit_violation": max([r.max_violation for r in results] + [0.0]),
        "phases_s": phases,
        "grasp_found_by_category": {k: f"{v[0]}/{v[1]}" for k, v in sorted(categories.items())},
    }


def _print(summary: dict) -> None:
    print(f"problems {summary['problems']}  outcomes {summary['outcomes']}")
    print(f"reachable and visible targets: {summary['reachable_visible']}")
    print(f"grasp found for targets that fit the gripper: "
          f"{summary['grasp_found_rate_fitting']:.1%} of {summary['reachable_fitting']} "
          f"(from the first standoff {summary['grasp_found_first_view_fitting']:.1%}; "
          f"standoffs used {summary['views_per_reachable']})")
    print(f"grasp found: {summary['grasp_found_rate']:.1%}   IK success: "
          f"{summary['ik_success_rate']:.1%}   arm planned: {summary['arm_planned_rate']:.1%}")
    print(f"trajectories collision-free (true geometry): {summary['trajectories_collision_free']}"
          f"/{summary['trajectories']} = {summary['collision_free_rate']:.1%}; "
          f"base paths free: {summary['base_collision_free_rate']:.1%} of {summary['base_paths']}")
    t = summary["toppra_per_trajectory_s"]
    if t["n"]:
        print(f"TOPPRA per trajectory: median {1e3 * t['median']:.0f} ms, p95 "
              f"{1e3 * t['p95']:.0f} ms; largest limit violation "
              f"{100 * summary['max_limit_violation']:.2f} %")
    print("phase               n   median     p95  (s)")
    for name, s in summary["phases_s"].items():
        if s["n"]:
            print(f"{name:16s} {s['n']:4d} {s['median']:8.3f} {s['p95']:7.3f}")
    print("grasp found by category:", summary["grasp_found_by_category"])
    for line in summary["missed_fitting"]:
        print("  missed (fits the gripper):", line)


def _merge(paths: list[Path], out: Path | None) -> None:
    """One summary over the problems of several runs (each a --json output)."""
    results, wall = [], 0.0
    for path in paths:
        try:
            data = json.loads(path.read_text())
            results += [ProblemResult(**problem) for problem in data["problems"]]
            wall += float(data["summary"]["wall_time_s"])
        except (OSError, ValueError, KeyError, TypeError) as error:
            sys.exit(f"{path}: not a planning benchmark --json output ({error})")
    seeds = [r.seed for r in results]
    if len(set(seeds)) != len(seeds):
        sys.exit("--merge: the runs share seeds")
    results.sort(key=lambda r: r.seed)
    summary = summarize(results)
    summary["wall_time_s"] = wall  # summed over the runs
    _print(summary)
    print(f"wall time, summed over {len(paths)} runs: {wall:.0f} s")
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({"summary": summary,
                                   "problems": [asdict(r) for r in results]}, indent=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0, help="seed of the first problem")
    parser.add_argument("--seeds", type=str, default=None,
                        help="comma-separated problem seeds to run instead (e.g. failures)")
    parser.add_argument("--json", type=Path, default=None, help="write results here")
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--merge", type=Path, nargs="+", default=None, metavar="JSON",
                        help="summarise the problems of earlier --json outputs (runs split "
                             "over seed ranges) instead of running")
    args = parser.parse_args()
    if args.merge is not None:
        _merge(args.merge, args.json)
        return
    logging.getLogger("drake").setLevel(logging.WARNING)  # one context line per scene
    if args.problems < 1:
        parser.error("--problems must be >= 1")
    seeds = list(range(args.seed, args.seed + args.problems))
    if args.seeds is not None:
        try:
            seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
        except ValueError:
            parser.error(f"--seeds: not a comma-separated list of integers: {args.seeds!r}")
        if not seeds:
            parser.error("--seeds: no seed given")
    results: list[ProblemResult] = []
    started = time.perf_counter()
    for index, seed in enumerate(seeds):
        try:
            result = run_problem(index, seed)
        except Exception as error:  # a crash is a result too: record it and go on
            result = ProblemResult(index, seed, outcome="error",
                                   reason=f"{type(error).__name__}: {error}")
            if not args.quiet:
                traceback.print_exc()
        results.append(result)
        if not args.quiet:
            total = sum(v for k, v in result.times.items() if not k.endswith("_cpu"))
            print(f"[{index + 1}/{len(seeds)}] seed {seed} {result.category}: {result.outcome}"
                  f" {result.reason[:90]} views {result.views} ({total:.1f} s)", flush=True)
    summary = summarize(results)
    summary["wall_time_s"] = time.perf_counter() - started
    _print(summary)
    print(f"wall time {summary['wall_time_s']:.0f} s")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"summary": summary,
                                         "problems": [asdict(r) for r in results]}, indent=1))


if __name__ == "__main__":
    main()
