"""The task executor: a composite goal, sub-task by sub-task, in the physics simulation.

An agent loop around Drake's ``Simulator``: between ``AdvanceTo`` calls it renders the head
camera on demand, asks the affordance backend, plans, and hands the station's
``RobotCommandSource`` new base / head / arm / gripper trajectories. Per sub-task (the
paper's four phases):

1. *reasoning*: detections on the head-camera frame, those at or above the backend's score
   threshold kept, objects already brought to the goal left out; with none, the base turns
   on the spot (bounded views) and looks again;
2. *viewpoint*: the chosen mask's depth gives the target's position; the base drives (A* on
   the occupancy grid, TOPPRA-timed) to a standoff pose ``d_view`` from it, the head tilts at
   it, and the camera looks again; the mask (a learned one first mended with depth:
   ``_object_pixels``) splits the RGB-D cloud into object and scene;
3. *grasp planning* on the object cloud against the scene cloud and the furniture;
4. *motion*: approach, descend, close, lift, carry posture, drive to the goal furniture, a
   free place point on its top (clear of what was placed before and of what the camera sees
   there), lower, open, retreat, stow.

Failures are bounded retries: the next grasp (after a failed lift, re-perceived), then the
next object. A sub-task with a ``count`` brings that many distinct objects, each with its own
chain of retries, and succeeds when all of them are placed. Every attempt is an event in
``events.jsonl``; the sub-task outcomes (``systems.outcomes``) are checked against the
simulator's ground truth: the chosen category serves the task (knowledge base), the object
was lifted ``lift_check`` and held ``hold_seconds``, and it rests on the goal top. At each
perception decision the backend's own masks and scores are saved as an overlay image.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from perception.affordance import AffordanceBackend, Detection, above_threshold, off_the_robot
from perception.knowledge import Task, UnknownTaskError, load_knowledge_base
from perception.mask_completion import complete_mask, growth_window
from perception.pointcloud import depth_to_cloud
from planning.arm_motion import ArmSegment
from planning.decomposition import SubTask
from planning.failures import PlanningFailure
from planning.grasp import (Grasp, GraspConfig, UnreachableGrasps, alternative_standoffs,
                            plan_grasps)
from planning.navigation import (
    ARM_MOUNT_XY,
    HEAD_CAMERA_XY,
    ROBOT_FOOTPRINT,
    BasePlanner,
    base_trajectory_free,
    clear_pose,
    Footprint,
    NavigationConfig,
    moved_pose,
    time_base_path,
    way_out,
)
from planning.obstacles import DepthView, drop_known, inside_known
from planning.robot_model import RobotPlacement, base_limits
from planning.scene import PlanningScene
from planning.timing import TimingConfig, time_parametrize
from systems.cameras import CameraFrame, camera_intrinsics
from systems.commands import hold, ramp, shifted
from systems.grasp_modes import attach, deactivate_all, release
from systems.manipulation import (
    ArmPlan,
    PerceivedTarget,
    held_in_new_scene,
    mount_xy,
    pick_scene,
    place_scene,
    without_held_object,
    plan_pick,
    plan_place,
    plan_stow,
    pad_overlap,
    rank_for_holding,
)
from systems.outcomes import PHASES, GoalOutcome, ObjectOutcome, SubTaskOutcome, combine
from systems.perception_system import reads_labels
from systems.run_directory import RunDirectory
from systems.scenario import STOW_ARM_POSTURE, Scenario
from systems.scene_geometry import (
    CarryPlanner,
    furniture_boxes,
    inside_region,
    occupancy_from_geometry,
    room_boxes,
    seen_above,
    surface_box,
    surface_under,
    top_box,
)
from systems.robot import HEAD_HEIGHT, HEAD_TILT_RANGE, HEAD_X
from systems.station import Station

STOW = np.array(STOW_ARM_POSTURE)
LOOK_TILT_DEG = 28.0  # head tilt while searching: tables 1-4 m away in view
MIN_OBJECT_POINTS = 30
# A learned mask bleeds onto the top an object lies on: 110 of the 305 pixels of a pen's mask
# were table (build_workspace seed 10), which widened its cloud past the pen (a 29 mm grasp
# width) and the gripper closed beside it. A learned mask's points within this of a known
# furniture top, wall or floor are the furniture's, not the object's (the pick scene's
# target voxels drop the same margin).
ON_FURNITURE_MARGIN = 0.003
MAX_REACH = 0.62  # m, arm mount to target beyond which the base moves closer to grasp
MATCH_RADIUS = 0.2  # m: a detection this near the target's last position is the target
SETTLE_S = 0.2
GRIPPER_CLOSE_S = 0.8
# (back, left) base moves in metres tried after a place whose stow collides, nearest first
STOW_CLEAR_MOVES = tuple(sorted(((b, l) for b in (0.3, 0.45, 0.6)
                                 for l in (0.0, 0.15, -0.15, 0.3, -0.3)),
                                key=lambda move: (math.hypot(*move), abs(move[1]))))
RELEASE_EASE_S = 0.5  # s to bring the finger command up to their opening before letting go
CARRY_RATE_SCALE = 0.4  # base velocity and acceleration limits while carrying
LINK_RADIUS = 0.07  # m around each arm body's origin, for the carrying footprint
WRIST_BESIDE = 0.06  # m: arm bodies reaching this far below the carried object's bottom ride with it
HIGH_GRID_MARGIN = 0.02  # m below the lowest raised part: furniture above it blocks the raised footprint
# ... and so do the points the pick's view saw this near the target (m) rising that high; not
# further: that view may take in the goal top, whose objects the place pose keeps clear of.
CARRY_SEEN_RADIUS = 1.0
CARRY_SEEN_CLEAR = (0.05, 0.15, 0.25)  # m round the raised footprint where it stands: free
# The carried object's bottom above the goal top at least. The wrist beside it may hang
# WRIST_BESIDE lower, and the raised footprint must pass over the goal top to place, so the
# lift clears both margins and 2 cm more: with 6 cm (the bottom alone), a phone lifted from a
# side table had the desk in its raised footprint's grid and no place pose on the empty desk.
GOAL_CLEARANCE = WRIST_BESIDE + HIGH_GRID_MARGIN + 0.02
SQUEEZE = 0.012  # m each finger is commanded past the contact: ~30 N at Kp 2500
# ... and for objects lower than GraspConfig.flat_height (a phone, a pen, a tealight), ~17 N.
# A phone pinched on a 5 mm strip of its edges creeps round the pads in a carry (SAP's
# regularised friction slips a little under any tangential load) until it drops out: 30 N
# let it turn 19 degrees in 11 s of a smooth swing and drop it at 12 s; 17 N, 3 degrees (5 N:
# 8.5 degrees, then it dropped). They weigh under 3 N.
GENTLE_SQUEEZE = 0.007
# ... and for thin runs (under GraspConfig.thin_width) of such low objects, a pen's barrel or
# a spoon's handle, ~7.5 N: in build_workspace seed 17 17 N spat a 9.6 mm ballpoint (8 g) out
# sideways from between the closing pads at both grasps; with 7.5 N the same run lifted and
# placed it. (Pinched alone by a fixed arm, the same pen held with either.)
THIN_SQUEEZE = 0.003
ATTACH_DISTANCE = 0.15  # m, object origin (bottom centre) to tool frame, attach mode
VIEWPOINT_EXTRA = (0.0, 0.05, 0.1, 0.15, 0.25, 0.35)  # m beyond standoff_distance, where blocked
VIEWPOINT_ALTERNATIVES = 3  # other viewpoints tried when no base path reaches the first
BEST_SEEN_CHECKED = 3  # below-threshold places asked about for the later sub-tasks, at most
SEARCH_VIEW_WIDTH = 1.0  # m of a surface the head camera takes in from the viewing distance
TRIED_GRASP_DISTANCE = 0.02  # m: a grasp this near one that slipped counts as the same
# m: fingers this near their closed command hold nothing; at most half the squeeze: a 10 mm
# pen squeezed by 3 mm a finger (THIN_SQUEEZE), on a contact width planned 1 mm too wide, kept
# the fingers 2.9 mm off their command and counted as dropped while held (seed 13).
EMPTY_GRIP_MARGIN = 0.003
HELD_DRIFT = 0.1  # m the object's origin may move off the tool (it may pivot) and be held


@dataclass
class Candidate:
    """A detection above threshold, located in the world, and (for metrics) what it is."""

    detection: Detection
    centroid: np.ndarray
    points: np.ndarray  # world points under the mask
    name: str  # the object under most of the mask (ground truth, for checks and events)
    category: str
    # later sub-tasks the backend also finds this object for, on the same frame
    needed_later: tuple[str, ...] = ()
    # the head frame it was seen in and that camera's world pose (4 x 4)
    frame: CameraFrame | None = None
    X_WC: np.ndarray | None = None
    # below the threshold, kept because a farther view found it above (a hint)
    confirms_hint: bool = False
    # below the threshold, taken because the whole search found nothing above it
    best_seen: bool = False


class SubTaskFailure(Exception):
    """Ends one attempt; ``kind`` prefixes the sub-task's failure text."""

    def __init__(self, kind: str, reason: str):
        super().__init__(f"{kind}: {reason}")
        self.kind = kind
        self.reason = reason


class Executor:
    """Runs a goal's sub-tasks on a built station whose simulator is initialised."""

    def __init__(self, scenario: Scenario, station: Station, simulator: Simulator,
                 run: RunDirectory, backend: AffordanceBackend, *,
                 save_frame: Callable[[CameraFrame], None] | None = None,
                 progress: Callable[[float, float], None] | None = None):
        self.scenario = scenario
        self.config = scenario.executor
        self.station = station
        self.plant = station.plant
        self.simulator = simulator
        self.run_dir = run
        self.backend = backend
        self.save_frame = save_frame
        self.progress = progress
        self.threshold = float(getattr(backend, "score_threshold",
                                       getattr(scenario.perception, "score_threshold", 0.7)))
        self.decision_range = float(getattr(backend, "decision_range", 0.0) or 0.0)
        self._hints: list[np.ndarray] = []  # beyond the decision range since the last choice
        # ``fallback_threshold`` <= score < the threshold, on objects within the decision
        # range, since the last choice: what the robot takes when the search finds nothing
        self.fallback_threshold = min(self.threshold, self.config.fallback_threshold)
        self._below: list[Candidate] = []
        self._tracking_floor = self.config.refind_threshold  # the chosen one's, re-perceived
        self.kb = load_knowledge_base()
        self.known = furniture_boxes(station.layout) + room_boxes(scenario.room)
        self.grid = occupancy_from_geometry(self.known, scenario.room)
        self._planners: dict[float, BasePlanner] = {}
        self.planner = self._planner(ROBOT_FOOTPRINT.x_max)
        self.goal_top = top_box(station.layout.piece(scenario.task.goal_place))
        self.rng = np.random.default_rng(scenario.random_seed)
        self.placed: list[tuple[str, np.ndarray]] = []  # (object name, world xy)
        self._later: list[str] = []  # the tasks of the sub-tasks still to come
        self._closed_opening = 0.0  # finger opening once closed on the object held
        self._squeeze = SQUEEZE  # how far past the contact the fingers were commanded
        self.frames = 0
        self.outcome = GoalOutcome(scenario.task.goal, getattr(backend, "name", "backend"),
                                   self.config.grasp_mode)
        self.stage = "start"
        self._phase_times: dict[str, float] = {}
        self.velocity_scale = scenario.planning.velocity_scale
        self._base_limits = base_limits().scaled(self.velocity_scale)
        self.object_names = list(station.object_instances)
        self._label_names = {k: v.name for k, v in station.labels.items() if v.kind == "object"}
        self._robot_labels = [k for k, v in station.labels.items() if v.kind == "robot"]
        if station.attachment is not None:
            deactivate_all(self.plant, self._plant_context(), station.attachment)
        self.home = self.base_pose()  # where the robot started: a second place to look from

    # ------------------------------------------------------------------ state and time
    def _root(self):
        return self.simulator.get_mutable_context()

    def _plant_context(self):
        return self.plant.GetMyMutableContextFromRoot(self._root())

    def _command_context(self):
        return self.station.commands.GetMyMutableContextFromRoot(self._root())

    @property
    def now(self) -> float:
        return self.simulator.get_context().get_time()

    def base_pose(self) -> np.ndarray:
        q = self.plant.GetPositions(self._plant_context(), self.station.robot.base)
        return np.array(q[:3])

    def arm_q(self) -> np.ndarray:
        return np.array(self.plant.GetPositions(self._plant_context(), self.station.robot.arm)[:7])

    def _finger_opening(self) -> float:
        return float(np.sum(self.plant.GetPositions(self._plant_context(),
                                                    self.station.robot.arm)[7:9]))

    def _check_still_held(self, where: str) -> None:
        """SubTaskFailure ``dropped`` when the fingers tell that the object is gone."""
        if not self._fingers_hold():
            raise SubTaskFailure("dropped", f"the object slipped out of the fingers {where} "
                                            f"(the fingers closed from "
                                            f"{self._closed_opening:.4f} to "
                                            f"{self._finger_opening():.4f} m, their command "
                                            f"{self._commanded_width():.4f} m)")

    def _commanded_width(self) -> float:
        return float(self.station.commands.commanded(self._command_context(), "gripper")[0])

    def _fingers_hold(self) -> bool:
        """Proprioception, as a real gripper's encoders tell it: with nothing between them
        the fingers close on to their command (the contact width less twice the squeeze, or
        zero); an object held, even one that slipped to a narrower part, keeps them apart."""
        margin = min(EMPTY_GRIP_MARGIN, 0.5 * self._squeeze)
        return self._finger_opening() >= self._commanded_width() + margin

    def object_pose(self, name: str) -> RigidTransform:
        return self.station.object_body(name).EvalPoseInWorld(self._plant_context())

    def _advance(self, duration: float) -> None:
        end = self.now + max(0.0, duration)
        while self.now < end - 1e-9:
            self.simulator.AdvanceTo(min(end, self.now + 0.5))
            if self.progress is not None:
                self.progress(self.now, 0.0)

    @contextmanager
    def _phase(self, name: str):
        tic = time.perf_counter()
        try:
            yield
        finally:
            self._phase_times[name] = self._phase_times.get(name, 0.0) + time.perf_counter() - tic

    def _event(self, kind: str, **fields) -> None:
        self.run_dir.event(kind, sim_time=round(self.now, 3), **fields)

    # ------------------------------------------------------------------ commands
    def _command(self, **trajectories) -> None:
        self.station.commands.set(self._command_context(), **trajectories)

    def _set_head(self, tilt: float, duration: float = 0.6) -> None:
        now = self.now
        current = self.station.commands.commanded(self._command_context(), "head")
        self._command(head=ramp(current, [tilt], now, duration))
        self._advance(duration + 0.1)

    def _gripper(self, width: float, duration: float) -> None:
        now = self.now
        current = self.station.commands.commanded(self._command_context(), "gripper")
        self._command(gripper=ramp(current, [width], now, duration))
        self._advance(duration)

    def _run_segment(self, segment: ArmSegment) -> None:
        start = self.now + 0.02
        trajectory = shifted(segment.timed.trajectory, start)
        if segment.mode == "holding":  # keep squeezing: the closed command stays
            self._command(arm=trajectory)
        else:
            self._command(arm=trajectory, gripper=hold([segment.width]))
        self._advance(trajectory.end_time() - self.now + SETTLE_S)

    def _run_base(self, trajectory) -> None:
        start = self.now + 0.02
        shifted_trajectory = shifted(trajectory, start)
        self._command(base=shifted_trajectory)
        self._advance(shifted_trajectory.end_time() - self.now + 0.4)

    def _base_alone(self) -> BasePlanner:
        """The base's own outline, without the stowed arm: for short straight moves away
        from furniture the arm stands over."""
        return self._planner(ROBOT_FOOTPRINT.x_max, -0.25)

    def _planner(self, x_max: float, y_min: float = ROBOT_FOOTPRINT.y_min) -> BasePlanner:
        """A base planner whose footprint reaches ``x_max`` forward and ``y_min`` right."""
        key = (round(max(ROBOT_FOOTPRINT.x_max, x_max), 2), round(y_min, 2))
        if key not in self._planners:
            footprint = Footprint(ROBOT_FOOTPRINT.x_min, key[0], key[1], ROBOT_FOOTPRINT.y_max)
            self._planners[key] = BasePlanner(self.grid, footprint)
        return self._planners[key]

    def _drive(self, goal: np.ndarray, planner: BasePlanner | None = None,
               why: str = "", rate_scale: float = 1.0) -> None:
        """Plan, time and execute a base path to ``goal``; SubTaskFailure if unplannable."""
        planner = planner or self.planner
        start = self.base_pose()
        if np.linalg.norm(goal[:2] - start[:2]) < 0.01 and abs(_wrap(goal[2] - start[2])) < 0.01:
            return
        if not (planner.pose_free(start) and planner.state_free(start)):
            start = self._get_clear(planner)
        goal = np.array([goal[0], goal[1], start[2] + _wrap(goal[2] - start[2])])
        tic = time.perf_counter()
        path = planner.plan(start, goal)
        if isinstance(path, PlanningFailure):
            raise SubTaskFailure("no_base_path", f"{why}: {path.reason}")
        timed = None
        if rate_scale < 1.0:  # gentler while carrying; the planner's own timing otherwise
            timed = time_parametrize(path.waypoints,
                                     base_limits().scaled(rate_scale, rate_scale),
                                     TimingConfig(control_spacing=0.05))
            if isinstance(timed, PlanningFailure) or not base_trajectory_free(planner, timed):
                timed = None
        if timed is None:
            timed = time_base_path(planner, path)
        if isinstance(timed, PlanningFailure):
            raise SubTaskFailure("timing", f"{why}: {timed.reason}")
        self._event("drive", why=why, goal=[round(float(v), 3) for v in goal],
                    length=round(path.length, 3), duration=round(timed.duration, 2),
                    planning_s=round(time.perf_counter() - tic, 3))
        self._run_base(timed.trajectory)

    def _get_clear(self, planner: BasePlanner) -> np.ndarray:
        """Step straight away from furniture until ``planner``'s footprint is free here (after
        a place, the stowed arm's part of the footprint can overlap the furniture), to a pose
        with a path back to the start where there is one; the free pose stepped to, to plan
        from."""
        candidate = clear_pose(planner, self._base_alone(), self.base_pose(),
                               reference=self.home)
        if candidate is None:
            raise SubTaskFailure("no_base_path", "boxed in: no free pose within 0.8 m")
        self._event("get_clear", to=[round(float(x), 3) for x in candidate])
        self._straight_base(candidate)
        # the free pose it was sent to: where the base stopped, a few mm off, may still
        # touch the obstacle on the planner's grid
        return candidate

    def _can_leave(self, pose: np.ndarray) -> bool:
        """Whether the robot, its arm stowed after a place from ``pose``, has a path back to
        the start (``planning.navigation.way_out``). The carry's footprint, with the arm
        raised over the tops, gets into gaps that the stowed arm, folded out over the right
        side, does not get out of: seed 10's robot placed a candle from between a side
        table, the desk and the wall, and no path left there."""
        return way_out(self.planner, self._base_alone(), pose, self.home) is not None

    def _back_off(self, distance: float) -> float:
        """Straight back along the heading, as far as ``distance`` where the base stays
        free (in 5 cm steps); the distance moved."""
        pose = self.base_pose()
        base_only = self._base_alone()
        for k in range(int(round(distance / 0.05)), 0, -1):
            back = moved_pose(pose, -0.05 * k, 0.0)
            if base_only.segment_free(pose, back):
                self._straight_base(back)
                return 0.05 * k
        return 0.0

    def _back_off_to_stow(self) -> tuple[float, float]:
        """Move the base straight off (back, and sideways where that is not enough) to the
        nearest of ``STOW_CLEAR_MOVES`` that the base reaches free and where the stow posture
        clears the furniture; the (back, left) metres moved. Backing 0.3 m straight off the
        desk, the stowed arm still met a wall at its side, and the blind joint-space stow
        that ``_recover`` then falls back to swept a placed pencil cup off the desk."""
        pose = self.base_pose()
        base_only = self._base_alone()
        for back, left in STOW_CLEAR_MOVES:
            goal = moved_pose(pose, -back, left)
            if base_only.segment_free(pose, goal) and self._stow_free(goal):
                self._straight_base(goal)
                return back, left
        return self._back_off(STOW_CLEAR_MOVES[0][0]), 0.0  # as far back as is free

    def _straight_base(self, goal: np.ndarray) -> None:
        """A short straight base move (backing off), timed by TOPPRA."""
        start = self.base_pose()
        timed = time_parametrize(np.array([start, goal]), self._base_limits,
                                 TimingConfig(control_spacing=0.05))
        if isinstance(timed, PlanningFailure):
            raise SubTaskFailure("timing", f"back off: {timed.reason}")
        self._run_base(timed.trajectory)

    # ------------------------------------------------------------------ perception
    def _render(self, camera: str = "head") -> CameraFrame:
        diagram, root = self.station.diagram, self._root()
        color = np.array(diagram.GetOutputPort(f"{camera}.rgb_image").Eval(root).data, copy=True)
        depth = np.array(diagram.GetOutputPort(f"{camera}.depth_image").Eval(root).data,
                         copy=True)[..., 0]
        label = np.array(diagram.GetOutputPort(f"{camera}.label_image").Eval(root).data,
                         copy=True)[..., 0]
        frame = CameraFrame(camera, self.frames, self.now, color, depth, label)
        self.frames += 1
        if self.save_frame is not None:
            self.save_frame(frame)
        return frame

    def _robot_mask(self, frame: CameraFrame) -> np.ndarray:
        """The frame's pixels on the robot's own bodies (its self-filter)."""
        return np.isin(frame.label, self._robot_labels)

    def _perceive(self, task: str, exclude: set[str], choosing: bool = True
                  ) -> tuple[CameraFrame, list[Candidate]]:
        """The head frame's candidates for ``task``, off the robot's own body; when
        ``choosing`` an object, above the threshold and each marked with the later sub-tasks
        it serves too, and those under it down to ``fallback_threshold`` kept aside for
        ``_best_seen``; when re-perceiving a chosen one, above ``refind_threshold`` (or the
        fallback's score, for an object chosen so)."""
        frame = self._render("head")
        rgb = frame.color[..., :3]
        if reads_labels(self.backend):
            self.backend.set_labels(frame.label)
        robot = self._robot_mask(frame)
        seen = self.backend.predict(rgb, task)
        detections = off_the_robot(seen, robot)
        # A hint (a detection above the threshold beyond the decision range) seen again from
        # near needs only the re-find score: seed 0's pencil cup scored 0.75 for "hold pens"
        # from 2.4 m and 0.65-0.67 from the table, and the sub-task found nothing.
        hints = list(self._hints) if choosing else []
        if choosing:
            floor = min(self.threshold, self.config.refind_threshold) if hints else self.threshold
        else:
            floor = min(self.threshold, self.config.refind_threshold, self._tracking_floor)
        # when choosing, the detections under the floor down to the fallback's are kept aside
        keep_aside = choosing and self.fallback_threshold > 0
        low = min(floor, self.fallback_threshold) if keep_aside else floor
        X_WC = self.station.camera_pose("head", self._plant_context()).GetAsMatrix4()
        candidates, below = [], []
        learned_masks = not reads_labels(self.backend)  # the renderer's stop at the object
        for detection in above_threshold(detections, low):
            points = self._world_points(frame, detection, X_WC, learned_masks)
            if len(points) < MIN_OBJECT_POINTS:
                continue
            name, category = self._identify(frame.label, detection.mask)
            centroid = np.median(points, axis=0)
            if name in exclude or self._already_placed(centroid):
                continue
            confirms = choosing and detection.score < self.threshold
            candidate = Candidate(detection, centroid, points, name, category,
                                  frame=frame, X_WC=X_WC, confirms_hint=confirms)
            if detection.score < floor or (confirms and not any(
                    np.linalg.norm(centroid - h) < MATCH_RADIUS for h in hints)):
                if keep_aside and detection.score >= self.fallback_threshold:
                    below.append(replace(candidate, confirms_hint=False))
                continue
            candidates.append(candidate)
        beyond = []
        if choosing and self.decision_range > 0:
            distance = [float(np.linalg.norm(c.centroid - X_WC[:3, 3])) for c in candidates]
            beyond = [c for c, d in zip(candidates, distance) if d > self.decision_range]
            candidates = [c for c, d in zip(candidates, distance) if d <= self.decision_range]
            self._hints += [c.centroid for c in beyond]
            below = [c for c in below
                     if float(np.linalg.norm(c.centroid - X_WC[:3, 3])) <= self.decision_range]
        if choosing:
            self._below += below
            self._mark_needed_later(frame, candidates)
        overlay = self._save_overlay(frame, task, detections)
        self._event("perception", task=task, frame=frame.index,
                    detections=[{"score": round(d.score, 3), "category": d.category,
                                 "pixels": d.area} for d in detections[:8]],
                    candidates=[{"object": c.name, "category": c.category,
                                 "score": round(c.detection.score, 3),
                                 "xyz": [round(float(v), 3) for v in c.centroid],
                                 **({"needed_later": list(c.needed_later)}
                                    if c.needed_later else {}),
                                 **({"confirms_hint": True} if c.confirms_hint else {})}
                                for c in candidates],
                    **({"on_the_robot": len(seen) - len(detections)}
                       if len(seen) > len(detections) else {}),
                    **({"beyond_range": [[round(float(v), 3) for v in c.centroid] for c in beyond]}
                       if beyond else {}),
                    **({"below_threshold": [{"object": c.name, "category": c.category,
                                             "score": round(c.detection.score, 3)}
                                            for c in below]} if below else {}),
                    **({"overlay": overlay} if overlay else {}))
        return frame, candidates

    def _mark_needed_later(self, frame: CameraFrame, candidates: list[Candidate]) -> None:
        """Mark each candidate with the later sub-tasks the backend finds it for (above the
        threshold) on the same frame."""
        if not candidates or not self._later:
            return
        if reads_labels(self.backend):  # an earlier frame's (_best_seen): its own labels
            self.backend.set_labels(frame.label)
        robot = self._robot_mask(frame)
        rgb = frame.color[..., :3]
        for later in self._later:
            for found in above_threshold(off_the_robot(self.backend.predict(rgb, later), robot),
                                         self.threshold):
                name, _ = self._identify(frame.label, found.mask)
                for candidate in candidates:
                    if name and candidate.name == name and later not in candidate.needed_later:
                        candidate.needed_later += (later,)

    def _world_points(self, frame: CameraFrame, detection: Detection, X_WC: np.ndarray,
                      learned_mask: bool) -> np.ndarray:
        """The world points under a detection's mask; a learned mask's points on known
        furniture dropped (it bleeds onto the top an object lies on)."""
        intrinsics = camera_intrinsics(self.station.camera_configs["head"])
        depth = np.where(detection.mask, frame.depth, np.inf)
        points = depth_to_cloud(depth, intrinsics).transformed(X_WC).points
        return drop_known(points, self.known, ON_FURNITURE_MARGIN) if learned_mask else points

    def _save_overlay(self, frame: CameraFrame, task: str,
                      detections: list[Detection]) -> str:
        """The backend's own masks, boxes and scores (at or above the threshold) over the
        frame as a PNG in the run's images; its path relative to the run, "" when off or
        when the backend returned nothing to draw."""
        if not self.config.decision_overlays or not detections:
            return ""
        # Imported here: the Afford-X package loads torch, which oracle runs never need.
        from perception.affordx.prediction_overlay import draw_prediction

        rgb = np.ascontiguousarray(frame.color[..., :3])
        return self.run_dir.save_frame_image(
            frame, "overlay", draw_prediction(rgb, task, detections, self.threshold))

    def _identify(self, label: np.ndarray, mask: np.ndarray) -> tuple[str, str]:
        """The object under most of a mask (the renderer's truth, used to score outcomes)."""
        ids, counts = np.unique(label[mask], return_counts=True)
        for k in np.argsort(-counts):
            name = self._label_names.get(int(ids[k]))
            if name is not None:
                return name, self.station.labels[int(ids[k])].category
        return "", ""

    def _already_placed(self, centroid: np.ndarray) -> bool:
        if inside_region(self.goal_top, centroid, height=0.35):
            return True
        return any(np.linalg.norm(centroid[:2] - xy) < 0.08 for _, xy in self.placed)

    def _look_tilt(self, target: np.ndarray) -> float:
        x, y, yaw = self.base_pose()
        head = np.array([x + math.cos(yaw) * HEAD_X, y + math.sin(yaw) * HEAD_X])
        tilt = math.atan2(HEAD_HEIGHT - float(target[2]),
                          float(np.linalg.norm(np.asarray(target[:2]) - head)))
        return float(np.clip(tilt, *HEAD_TILT_RANGE))

    def _find(self, task: str, exclude: set[str]) -> list[Candidate]:
        """Perceive; when nothing serves the task here, turn on the spot and look again, then
        from where the robot started, then at the map's furniture surfaces. Detections beyond
        the backend's decision range are hints: the surfaces under them are searched first,
        and with hints the robot does not go back to its start to look round again.

        Objects the backend also finds for a later sub-task are kept for it while another
        serves this one: with only those in view the robot looks on for another first, and
        takes the best of them when there is none (a mug serves "hold pens" too, and taken
        for it, leaves "drink coffee" nothing)."""
        found, fallback = self._look_around(task, exclude)
        if found:
            return found
        if not self._hints and np.linalg.norm(self.base_pose()[:2] - self.home[:2]) > 0.5:
            try:  # nothing near here: look around again from where the robot started
                self._drive(self.home, why="back to the start to look around")
                found, more = self._look_around(task, exclude)
                if found:
                    return found
                fallback = fallback or more
            except SubTaskFailure as failure:
                self._event("look_around", view=0, turned=False, reason=failure.reason)
        found, more = self._search_surfaces(task, exclude)
        if found:
            return found
        fallback = fallback or more
        if fallback:
            self._event("needed_later_taken", task=task, object=fallback[0].name,
                        needed_by=list(fallback[0].needed_later))
            return fallback
        return self._best_seen(task)

    def _best_seen(self, task: str) -> list[Candidate]:
        """After a search that found nothing at the threshold: the places seen on the way
        with a detection at ``fallback_threshold`` or more, each once at its best score, best
        first, the first of them no later sub-task needs ahead (of the best few). A learned
        model ranks a cup under a mug for "drink coffee" (the knowledge base's rank 2): where
        no mug stood, the cup's best score over the whole search was 0.47-0.66 in five
        build_workspace seeds, and each of those sub-tasks ended with nothing."""
        found: list[Candidate] = []  # one per place, at its best score
        for c in sorted(self._below, key=lambda c: -c.detection.score):
            if all(np.linalg.norm(c.centroid - k.centroid) >= MATCH_RADIUS for k in found):
                found.append(c)
        if not found:
            return []
        for c in found:
            c.best_seen = True
        for k, c in enumerate(found[:BEST_SEEN_CHECKED]):
            if c.frame is not None:
                self._mark_needed_later(c.frame, [c])
            if not c.needed_later:
                found.insert(0, found.pop(k))
                break
        self._event("best_seen", task=task, object=found[0].name, category=found[0].category,
                    score=round(found[0].detection.score, 3),
                    threshold=round(self.fallback_threshold, 3), objects=len(found),
                    **({"needed_later": list(found[0].needed_later)}
                       if found[0].needed_later else {}))
        return found

    def _look_around(self, task: str, exclude: set[str]
                     ) -> tuple[list[Candidate], list[Candidate]]:
        """Perceive here, then after each turn on the spot (``look_around_views``) until a
        view holds candidates no later sub-task needs: those (best first, the others after
        them) and, when no view had any, the candidates later sub-tasks need."""
        _, candidates = self._perceive(task, exclude)
        found = _spare_first(candidates)
        if found:
            return found, []
        fallback = candidates
        self._set_head(math.radians(LOOK_TILT_DEG))
        step = math.radians(self.config.look_around_step_deg)
        for view in range(1, self.config.look_around_views + 1):
            pose = self.base_pose()
            goal = np.array([pose[0], pose[1], pose[2] + step])
            try:
                self._drive(goal, why="look around")
            except SubTaskFailure as failure:
                self._event("look_around", view=view, turned=False, reason=failure.reason)
                continue
            _, candidates = self._perceive(task, exclude)
            self._event("look_around", view=view, turned=True, found=len(candidates))
            found = _spare_first(candidates)
            if found:
                return found, []
            fallback = fallback or candidates
        return [], fallback

    def _search_surfaces(self, task: str, exclude: set[str]
                         ) -> tuple[list[Candidate], list[Candidate]]:
        """Look at the map's furniture surfaces from the viewing distance, nearest first (at
        most ``search_surfaces``): a thin object on a counter 3 m away spans a few pixels
        from where the robot turned. The candidates no later sub-task needs (best first)
        and, when there are none, those it does."""
        here = self.base_pose()[:2]
        hints = list(self._hints)
        surfaces = sorted((surface for piece in self.station.layout.furniture
                           for surface in piece.surfaces),
                          key=lambda s: (not any(over_surface(s, h) for h in hints),
                                         float(np.linalg.norm(np.asarray(s.center[:2]) - here))))
        fallback: list[Candidate] = []
        for surface in surfaces[:self.config.search_surfaces]:
            length = 2.0 * surface.half_size[0]
            views = max(1, math.ceil(length / SEARCH_VIEW_WIDTH))  # a long counter: two
            for k in range(views):
                along = (k + 0.5) * length / views - length / 2.0
                spot = np.array([*surface.to_world((along, 0.0)), surface.center[2]])
                try:
                    self._drive_to_viewpoint(spot, why="search a surface")
                except SubTaskFailure as failure:
                    self._event("search_surface", surface=surface.furniture, reached=False,
                                reason=str(failure))
                    continue
                _, candidates = self._perceive(task, exclude)
                self._event("search_surface", surface=surface.furniture, reached=True,
                            found=len(candidates), at=[round(float(v), 2) for v in spot])
                found = _spare_first(candidates)
                if found:
                    return found, []
                fallback = fallback or candidates
        return [], fallback

    def _refind(self, task: str, choice: Candidate, target_xyz: np.ndarray, first_look: bool,
                where: str) -> tuple[CameraFrame, Candidate, np.ndarray | None]:
        """The chosen target seen again from here: (frame, its detection, None). A learned
        model may miss in one view what it found in the last: on the first look after the
        choice (nothing touched it yet) the choosing view stands in, with that camera's pose,
        since the object has not moved. Else ``lost``."""
        frame, candidates = self._perceive(task, set(), choosing=False)
        match = _nearest(candidates, target_xyz, choice.name)
        if match is not None:
            return frame, match, None
        if first_look and choice.frame is not None:
            self._event("refind_from_choice", object=choice.name, where=where,
                        frame=choice.frame.index)
            return choice.frame, choice, choice.X_WC
        raise SubTaskFailure("lost", f"the target is not seen from the {where}")

    def _target_view(self, frame: CameraFrame, candidate: Candidate,
                     X_WC: np.ndarray | None = None) -> PerceivedTarget:
        """Split the view's cloud by the detection's mask into object and scene clouds;
        ``X_WC`` is the camera's pose when ``frame`` was taken (default: now)."""
        if X_WC is None:
            X_WC = self.station.camera_pose("head", self._plant_context()).GetAsMatrix4()
        intrinsics = camera_intrinsics(self.station.camera_configs["head"])
        robot = self._robot_mask(frame)
        mask, object_points = self._object_pixels(frame, candidate, X_WC, robot)
        scene_depth = np.where(mask | robot, np.inf, frame.depth)
        scene = depth_to_cloud(scene_depth, intrinsics, stride=2).transformed(X_WC).points
        support = surface_under(self.known, candidate.centroid, below=0.4, floor=True)
        if support is None:
            raise SubTaskFailure("no_support", "the target stands on no known furniture top")
        view = DepthView(frame.depth, intrinsics.fx, intrinsics.fy, intrinsics.cx,
                         intrinsics.cy, X_WC)
        return PerceivedTarget(object_points, scene, X_WC[:3, 3].copy(), view, support)

    def _object_pixels(self, frame: CameraFrame, candidate: Candidate, X_WC: np.ndarray,
                       robot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The target's pixels in ``frame`` and their world points off the furniture.

        A backend that reads the renderer's labels has exact masks; a learned one's mask is
        grown over the pixels that continue its object's surface (mask_completion.py), so
        that the object's unmasked rim does not become an obstacle round it.
        """
        mask = candidate.detection.mask
        if reads_labels(self.backend):
            return mask, candidate.points
        intrinsics = camera_intrinsics(self.station.camera_configs["head"])
        (r0, r1), (c0, c1) = growth_window(mask)  # only these pixels can join
        window = np.full(frame.depth.shape, np.inf)
        window[r0:r1, c0:c1] = frame.depth[r0:r1, c0:c1]
        cloud = depth_to_cloud(window, intrinsics).transformed(X_WC)
        grid = cloud.as_image(*frame.depth.shape)
        furniture = np.zeros(frame.depth.shape, dtype=bool)
        furniture[cloud.pixels[:, 0], cloud.pixels[:, 1]] = inside_known(
            cloud.points, self.known, ON_FURNITURE_MARGIN)
        mask = complete_mask(mask, grid, ~robot & ~furniture)
        points = grid[mask & ~robot & ~furniture]
        return mask, points[np.all(np.isfinite(points), axis=1)]

    # ------------------------------------------------------------------ the goal
    def run(self, subtasks: list[str | SubTask]) -> GoalOutcome:
        """Each sub-task in order: a text (one object) or a SubTask whose count says how many."""
        tasks = [s if isinstance(s, str) else s.task for s in subtasks]
        for index, subtask in enumerate(subtasks):
            task = tasks[index]
            self._later = list(dict.fromkeys(t for t in tasks[index + 1:] if t != task))
            count = 1 if isinstance(subtask, str) else max(1, subtask.count or 1)
            self.stage = f"subtask {index + 1}/{len(subtasks)}: {task}"
            outcome = SubTaskOutcome(task, count=count)
            self.outcome.subtasks.append(outcome)
            self._subtask(task, outcome, count)
        self.stage = "done"
        return self.outcome

    def _subtask(self, task: str, outcome: SubTaskOutcome, count: int = 1) -> None:
        """Bring ``count`` distinct serving objects, one attempt chain each, best first."""
        self._phase_times = {}
        started = self.now
        self._event("subtask_start", task=task, count=count)
        try:
            serving = self.kb.task(task)
        except UnknownTaskError as error:
            serving = None
            self._event("warning", task=task, reason=str(error))
        taken: set[str] = set()  # chosen by this sub-task: placed, or failed and not retried
        items: list[ObjectOutcome] = []
        for item_index in range(1, count + 1):
            item = ObjectOutcome()
            items.append(item)
            self._fetch_one(task, serving, item, taken, item_index, count)
            self._event("object_end", task=task, item=item_index, count=count,
                        **item.to_json())
            if not item.place:
                break
        combine(outcome, items, count)
        outcome.phase_times_s = {k: round(self._phase_times.get(k, 0.0), 3) for k in PHASES}
        if self.config.snapshot_camera:
            self._render(self.config.snapshot_camera)
        self._event("subtask_end", **outcome.to_json(), sim_seconds=round(self.now - started, 2))

    def _fetch_one(self, task: str, serving: Task | None, item: ObjectOutcome,
                   taken: set[str], item_index: int, count: int) -> None:
        """One object's chain: the best candidate not yet taken or placed; after a failure,
        the next best (``max_objects``), within ``max_subtask_sim_s`` simulated seconds."""
        started = self.now
        while item.attempts < self.config.max_objects:
            if self.now - started > self.config.max_subtask_sim_s:
                item.failure = item.failure or "time: the sub-task's time budget ran out"
                break
            self._hints, self._below = [], []
            with self._phase("perceive"):
                candidates = self._find(task, taken)
            if not candidates:
                item.failure = (item.failure + "; " if item.failure else "") + (
                    "no_detection: nothing above the threshold "
                    f"{self.threshold:.2f} after looking around")
                break
            choice = candidates[0]
            # a fallback choice is tracked at its own score, not at the re-find one
            self._tracking_floor = (min(self.config.refind_threshold, self.fallback_threshold)
                                    if choice.best_seen else self.config.refind_threshold)
            taken.add(choice.name)
            item.attempts += 1
            item.chosen_object, item.chosen_category = choice.name, choice.category
            item.chosen_score = choice.detection.score
            item.reasoning = bool(serving and serving.rank(choice.category) is not None)
            item.grasp = item.place = False
            self._event("choice", task=task, attempt=item.attempts, item=item_index,
                        count=count, object=choice.name, category=choice.category,
                        score=round(choice.detection.score, 3), serves=item.reasoning,
                        **({"best_seen": True} if choice.best_seen else {}))
            try:
                self._fetch(task, choice, item)
                item.failure = ""
                break
            except SubTaskFailure as failure:
                item.failure = str(failure)
                # Dropped in the carry, or knocked off the table by the fingers (then not
                # seen where it stood: "lost"): where it fell it may serve still, look again.
                if failure.kind in ("dropped", "lost"):
                    taken.discard(choice.name)
                self._event("attempt_failed", task=task, object=choice.name, item=item_index,
                            count=count, failure=failure.kind, reason=failure.reason)
                self._recover()

    def _recover(self) -> None:
        """After a failed attempt: let go of anything, put the arm back in its stow posture."""
        if self.station.attachment is not None and self.station.attachment.attached:
            release(self.plant, self._plant_context(), self.station.attachment)
        self._gripper(0.1, 0.4)
        if np.max(np.abs(self.arm_q() - STOW)) < 0.05:
            return
        plan = self._plan_stow()
        if isinstance(plan, PlanningFailure) and not self._stow_free(self.base_pose()):
            # The stow posture itself collides here (a wall beside a goal top): move off
            # first, as after a place; the blind ramp below turned the base 31 degrees.
            back, left = self._back_off_to_stow()
            self._event("stow_after_backing_off", back=round(back, 2), left=round(left, 2))
            plan = self._plan_stow()
        if isinstance(plan, PlanningFailure):  # straight back in joint space, slowly
            self._command(arm=ramp(self.arm_q(), STOW, self.now, 4.0))
            self._advance(4.2)
            self._event("recover", stow="joint-space ramp", reason=plan.reason)
            return
        for segment in plan.segments:
            self._run_segment(segment)
        self._event("recover", stow="planned")

    def _stow_scene(self, pose: np.ndarray) -> PlanningScene:
        return place_scene(RobotPlacement.mobile(*pose[:3], 0.5), self.known, np.zeros((0, 3)),
                           np.zeros(3))

    def _stow_free(self, pose: np.ndarray) -> bool:
        """Whether the stow posture clears the furniture with the base at ``pose``."""
        scene = self._stow_scene(pose)
        return scene.config_free(scene.full_q(STOW, 0.1))

    def _plan_stow(self) -> ArmPlan | PlanningFailure:
        scene = self._stow_scene(self.base_pose())
        return plan_stow(scene, self.arm_q(), 0.1, STOW, self._arm_limits(scene), self.rng)

    def _arm_limits(self, scene):
        return scene.limits.scaled(self.velocity_scale)

    # ------------------------------------------------------------------ one object
    def _fetch(self, task: str, choice: Candidate, outcome: ObjectOutcome) -> None:
        if not choice.name:
            # A learned backend's mask on furniture, a wall or the floor: nothing there to
            # lift (the renderer's truth, which scores every outcome; a robot would learn it
            # when its fingers closed on nothing). The attempt fails; the next best goes on.
            raise SubTaskFailure("not_an_object", "the chosen detection lies on no object "
                                 "(furniture or background)")
        target_xyz = choice.centroid
        # (ii) viewpoint
        with self._phase("viewpoint"):
            self._drive_to_viewpoint(target_xyz)
        visited = [self.base_pose()]  # base poses grasps were planned from
        failed: list[tuple[np.ndarray, np.ndarray]] = []  # grasps that did not hold
        moves = grasp_try = 0

        def moved_elsewhere(failure: PlanningFailure) -> bool:
            """Whether the base went to another grasp pose (within ``max_standoffs``)."""
            nonlocal moves
            if moves < self.config.max_standoffs and self._move_for_grasp(
                    target_xyz, failure, visited):
                moves += 1
                return True
            return False

        while True:
            with self._phase("perceive"):
                first_look = grasp_try == 0 and moves == 0
                frame, match, X_WC = self._refind(task, choice, target_xyz, first_look, "viewpoint")
                target_xyz = match.centroid
                reach = float(np.linalg.norm(mount_xy(self.base_pose()) - target_xyz[:2]))
                # seen from afar: closer, with the arm's mount in reach (not after a
                # deliberate move to another grasp pose, which may stand a little further)
                if reach > MAX_REACH and not moves and self._approach_for_grasp(target_xyz):
                    frame, match, X_WC = self._refind(task, choice, target_xyz, first_look,
                                                      "grasp pose")
                    target_xyz = match.centroid
                    visited.append(self.base_pose())
                target = self._target_view(frame, match, X_WC)
            placement = RobotPlacement.mobile(*self.base_pose(), float(self._head_tilt()))
            with self._phase("grasp_planning"):
                scene = pick_scene(placement, self.known, target)
                grasps = plan_grasps(target.object_points, target.scene_points,
                                     viewpoint=target.viewpoint,
                                     furniture=list(self.known) + [],
                                     support_z=target.support.top, scene=scene,
                                     q_seed=STOW, config=GraspConfig(max_grasps=8),
                                     rng=self.rng)
            self._event("grasp_plan", object=choice.name, attempt=grasp_try + 1,
                        found=not isinstance(grasps, PlanningFailure),
                        reason=grasps.reason if isinstance(grasps, PlanningFailure) else "",
                        grasps=0 if isinstance(grasps, PlanningFailure) else len(grasps.grasps))
            if isinstance(grasps, PlanningFailure):
                if moved_elsewhere(grasps):
                    continue
                raise SubTaskFailure("no_grasp", grasps.reason)
            ranked = [g for g in rank_for_holding(grasps.grasps, target.object_points)
                      if not _tried_before(g, target_xyz, failed)]
            if not ranked:  # only grasps that already slipped: another base pose, or stop
                self._event("grasp_plan_exhausted", object=choice.name, failed=len(failed))
                if moved_elsewhere(PlanningFailure("no_grasp", "every grasp was tried")):
                    continue
                raise SubTaskFailure("grasp", "the object was not lifted and held "
                                              f"({len(failed)} grasps tried)")
            with self._phase("motion_planning"):
                clear = self.goal_top.top + GOAL_CLEARANCE - target.support.top
                pick = plan_pick(scene, self.arm_q(), ranked, target,
                                 self._arm_limits(scene), self.rng, min_lift=clear)
            if isinstance(pick, PlanningFailure):
                self._event("pick_plan", object=choice.name, ok=False, reason=pick.reason)
                if moved_elsewhere(pick):
                    continue
                raise SubTaskFailure(pick.kind, f"pick: {pick.reason}")
            self._event("pick_plan", object=choice.name, ok=True,
                        width=round(pick.grasp.width, 4), score=round(pick.grasp.score, 3),
                        pad_overlap=round(pad_overlap(pick.grasp, target.object_points), 3),
                        approach=[round(float(v), 2) for v in pick.grasp.approach],
                        durations=[round(s.timed.duration, 2) for s in pick.segments])
            with self._phase("execution"):
                lifted = self._execute_pick(pick, choice.name,
                                            grip_squeeze(target.height, pick.grasp.width))
            if lifted:
                break
            grasp_try += 1
            failed.append((pick.grasp.pose.translation() - target_xyz, pick.grasp.approach))
            self._event("grasp_failed", object=choice.name, attempt=grasp_try)
            self._recover()
            if grasp_try == self.config.max_grasps:
                raise SubTaskFailure("grasp", "the object was not lifted and held")
        outcome.grasp = True
        with self._phase("place"):
            near = (np.linalg.norm(target.scene_points[:, :2] - target.centroid[:2], axis=1)
                    < CARRY_SEEN_RADIUS)
            self._carry_and_place(pick, choice.name, target.radius, target.scene_points[near])
        outcome.place = self._check_place(choice.name)
        if not outcome.place:
            raise SubTaskFailure("place", "the object does not rest on the goal top")
        self.placed.append((choice.name, self.object_pose(choice.name).translation()[:2].copy()))

    def _drive_to_viewpoint(self, target_xyz: np.ndarray, why: str = "viewpoint") -> None:
        """Drive to where the head camera sees the target from ``standoff_distance`` and look
        at it. The nearest such pose can be free yet cut off (a gap the base fits through
        only at headings the search cannot turn to): then up to ``VIEWPOINT_ALTERNATIVES``
        other free poses round the target, at other headings, before ``no_base_path``."""
        distance = self.scenario.planning.standoff_distance
        pose = self.planner.standoff_pose(target_xyz[:2], distance, HEAD_CAMERA_XY,
                                          prefer_xy=self.base_pose()[:2], extra=VIEWPOINT_EXTRA)
        if isinstance(pose, PlanningFailure):
            raise SubTaskFailure("no_viewpoint", pose.reason)
        try:
            self._drive(pose, why=why)
        except SubTaskFailure as failure:
            if failure.kind != "no_base_path":
                raise
            others = alternative_standoffs(self.planner, target_xyz[:2], pose,
                                           distance=distance, reference_xy=HEAD_CAMERA_XY,
                                           extra=VIEWPOINT_EXTRA, count=VIEWPOINT_ALTERNATIVES)
            self._event("viewpoint_unreachable", reason=failure.reason, others=len(others))
            for other in others:
                try:
                    self._drive(other, why=f"{why}: another pose")
                    break
                except SubTaskFailure as again:
                    if again.kind != "no_base_path":
                        raise
            else:
                raise failure from None
        self._set_head(self._look_tilt(target_xyz))

    def _approach_for_grasp(self, target_xyz: np.ndarray) -> bool:
        """Drive to a pose with the arm's mount ``grasp_reach`` from the target; False (and
        an event) when none is free: the grasp is then planned from here, the arm's reach
        decides, and other base poses follow (``_move_for_grasp``)."""
        pose = self.planner.standoff_pose(target_xyz[:2], self.config.grasp_reach, ARM_MOUNT_XY,
                                          prefer_xy=self.base_pose()[:2],
                                          extra=(0.0, 0.05, 0.1))
        if isinstance(pose, PlanningFailure):
            self._event("grasp_pose", ok=False, reason=pose.reason)
            return False
        self._drive(pose, why="grasp pose")
        self._set_head(self._look_tilt(target_xyz))
        return True

    def _move_for_grasp(self, target_xyz: np.ndarray, failure: PlanningFailure,
                        visited: list[np.ndarray]) -> bool:
        """After no grasp (or no arm path) from here: drive to another free base pose round
        the target, facing along the collision-free but out-of-reach grasps first, and look
        at it again; False when there is none left to try."""
        grasps = failure.grasps if isinstance(failure, UnreachableGrasps) else ()
        options = alternative_standoffs(self.planner, target_xyz[:2], self.base_pose(),
                                        grasps=grasps, distance=self.config.grasp_reach,
                                        count=3, visited=visited)
        for pose in options:
            visited.append(pose)
            try:
                self._drive(pose, why="another grasp pose")
            except SubTaskFailure as error:
                self._event("grasp_pose", ok=False, reason=str(error))
                continue
            self._set_head(self._look_tilt(target_xyz))
            return True
        return False

    def _head_tilt(self) -> float:
        return float(self.plant.GetPositions(self._plant_context(), self.station.robot.base)[3])

    def _execute_pick(self, pick: ArmPlan, name: str, squeeze: float = SQUEEZE) -> bool:
        """Approach, descend, close, lift, carry posture; True when lifted and held.
        ``squeeze``: how far past the contact each finger is commanded."""
        z0 = self.object_pose(name).translation()[2]
        approach, descend, lift = pick.segments
        self._gripper(approach.width, 0.3)
        self._run_segment(approach)
        self._run_segment(descend)
        # Close to a little inside the contact width, not to zero: each finger's PD then
        # squeezes with ~Kp x squeeze (below its effort limit), and a shifted object meets
        # unequal forces that re-centre it; two saturated fingers would let it drift.
        self._gripper(max(0.0, pick.grasp.width - 2 * squeeze), GRIPPER_CLOSE_S)
        self._advance(0.2)
        self._closed_opening = self._finger_opening()
        self._squeeze = squeeze
        closed_at = float(np.linalg.norm(self.object_pose(name).translation()
                                         - self._tcp_position()))
        attachment = self.station.attachment
        if attachment is not None:
            if closed_at <= ATTACH_DISTANCE:
                attach(self.plant, self._plant_context(), attachment,
                       self.station.object_body(name), name)
            self._event("attach", object=name, distance=round(closed_at, 3),
                        attached=attachment.attached == name)
        self._run_segment(lift)
        rise = self.object_pose(name).translation()[2] - z0
        self._advance(self.config.hold_seconds)
        rise_after = self.object_pose(name).translation()[2] - z0
        near = float(np.linalg.norm(self.object_pose(name).translation() - self._tcp_position()))
        ok = lifted_and_held(rise, rise_after, closed_at, near, self.config.lift_check)
        self._event("grasp_check", object=name, lifted=round(float(rise), 3),
                    after_hold=round(float(rise_after), 3), distance_to_gripper=round(near, 3),
                    ok=ok)
        return ok

    def _tcp_pose(self) -> RigidTransform:
        frame = self.plant.GetFrameByName("gripper_tcp", self.station.robot.arm)
        return frame.CalcPoseInWorld(self._plant_context())

    def _tcp_position(self) -> np.ndarray:
        return self._tcp_pose().translation()

    def _carry_and_place(self, pick: ArmPlan, name: str, radius: float,
                         seen: np.ndarray) -> None:
        width, opening = pick.grasp.width, pick.grasp.opening
        planner = self._carry_planner(pick, self.base_pose(), radius, seen)
        # Place points whose plan failed: the next try goes elsewhere on the goal top. Seed
        # 8's pencil cup found every IK solution at its first point in collision on the
        # way down, was let go, and the mug that "drink coffee" needed was taken instead.
        failed_xy: list[np.ndarray] = []
        for place_try in range(self.config.place_retries + 1):
            occupied = np.array([xy for _, xy in self.placed] + failed_xy).reshape(-1, 2)
            base_goal, place_xy = self._place_spot(planner, radius, occupied)
            self._carry_to(planner, base_goal)
            self._check_still_held("while carrying")
            plan = self._plan_place(pick, name, width, opening, place_xy)
            if not isinstance(plan, PlanningFailure):
                break
            if place_try == self.config.place_retries:
                raise SubTaskFailure(plan.kind, f"place: {plan.reason}")
            failed_xy.append(np.asarray(place_xy, dtype=float))
            self._event("place_retry", object=name, tries=place_try + 1, reason=plan.reason)
        preplace, lower, retreat, *stow = plan.segments
        self._run_segment(preplace)
        # The move over the place point swings a thin object most (seed 9's 5 mm pencil
        # fell out there, and the place went on with empty fingers): once more, so that the
        # object is looked for where it fell instead.
        self._check_still_held("on the way to the place pose")
        self._run_segment(lower)
        if self.station.attachment is not None and self.station.attachment.attached:
            release(self.plant, self._plant_context(), self.station.attachment)
        # Ease the squeeze off before opening: the compliant pads hold elastic energy, and
        # let go at once on an object held off its centre (a pen 14 mm from its middle) they
        # flicked it off the desk.
        self._gripper(self._finger_opening(), RELEASE_EASE_S)
        self._gripper(opening, 0.5)
        self._run_segment(retreat)
        if stow:
            self._run_segment(stow[0])
        else:  # the stow posture collides here: back the base off, then stow
            back, left = self._back_off_to_stow()
            self._event("stow_after_backing_off", object=name, back=round(back, 2),
                        left=round(left, 2))
            self._recover()
        self._advance(0.5)

    def _place_spot(self, planner: CarryPlanner, radius: float,
                    occupied: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(base pose, place point) on the goal top, clear of ``occupied`` points, from which
        the stowed robot can still leave."""
        for more in (0.0, 0.05, 0.1, 0.15):  # a little further when the front sticks out
            chosen = planner.place_pose(self.goal_top, self.config.grasp_reach + more,
                                        ARM_MOUNT_XY, prefer_xy=self.base_pose()[:2],
                                        occupied_xy=occupied, clearance=radius + 0.08,
                                        accept=self._can_leave)
            if not isinstance(chosen, PlanningFailure):
                return chosen
        raise SubTaskFailure("no_place_pose", chosen.reason)

    def _carry_to(self, planner: CarryPlanner, base_goal: np.ndarray) -> None:
        """Drive the carrying robot to ``base_goal``. Over a table the longer footprint may
        not fit where the robot stands: back off straight until a path with it exists."""
        pose = self.base_pose()
        for k in range(0, 13):
            back = moved_pose(pose, -0.05 * k, 0.0)
            if not (planner.pose_free(back) and planner.state_free(back)):
                continue
            if k and not self.planner.segment_free(pose, back):
                break  # backing off further would hit something
            path = planner.plan(back, base_goal)
            if isinstance(path, PlanningFailure):
                continue
            if k:
                self._straight_base(back)
            self._drive(base_goal, planner, why="carry", rate_scale=CARRY_RATE_SCALE)
            return
        raise SubTaskFailure("no_base_path", "no carry path from here to the goal")

    def _plan_place(self, pick: ArmPlan, name: str, width: float, opening: float,
                    place_xy: np.ndarray) -> ArmPlan | PlanningFailure:
        """Look at the place point and plan setting the held object down there, against
        what the head camera sees on the top now (the held object and the robot cut out)."""
        self._set_head(self._look_tilt(np.array([*place_xy, self.goal_top.top])))
        frame = self._render("head")
        X_WC = self.station.camera_pose("head", self._plant_context()).GetAsMatrix4()
        intrinsics = camera_intrinsics(self.station.camera_configs["head"])
        robot = self._robot_mask(frame)
        cloud = depth_to_cloud(np.where(robot, np.inf, frame.depth), intrinsics,
                               stride=2).transformed(X_WC).points
        X_WT = self._tcp_pose()
        keep = ((np.linalg.norm(cloud - X_WT.translation(), axis=1) > 0.25)
                & (cloud[:, 2] > self.goal_top.top + 0.01))
        keep &= np.linalg.norm(cloud[:, :2] - place_xy, axis=1) < 1.2
        seen = without_held_object(cloud[keep], held_in_new_scene(pick.held, X_WT).points)
        placement = RobotPlacement.mobile(*self.base_pose(), self._head_tilt())
        with self._phase("motion_planning"):
            scene = place_scene(placement, self.known, seen, X_WC[:3, 3])
            q_now = self.arm_q()
            X_WG_now = scene.tcp_pose(scene.full_q(q_now, width))
            held = held_in_new_scene(pick.held, X_WG_now)
            plan = plan_place(scene, q_now, width, opening, held, place_xy, self.goal_top.top,
                              STOW, self._arm_limits(scene), self.rng)
        self._event("place_plan", object=name, ok=not isinstance(plan, PlanningFailure),
                    place_xy=[round(float(v), 3) for v in place_xy],
                    reason=plan.reason if isinstance(plan, PlanningFailure) else "")
        return plan

    def _carry_planner(self, pick: ArmPlan, pose: np.ndarray, radius: float,
                       seen: np.ndarray) -> CarryPlanner:
        """Footprints while carrying, measured at the lift's end: the base plus any arm body
        lower than the object's bottom on the full grid; the arm bodies above it and the
        object on a grid of what stands higher than that bottom, furniture and what the
        pick's view ``seen`` (world points, target and robot left out) rising that high."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        held = pick.held
        bottom = float(held.support_z + self._tcp_position()[2] - held.X_WG.translation()[2])
        low, high, lowest = [], [], bottom
        for index in self.plant.GetBodyIndices(self.station.robot.arm):
            p = self.plant.get_body(index).EvalPoseInWorld(self._plant_context()).translation()
            d = p[:2] - pose[:2]
            local = (c * d[0] + s * d[1], -s * d[0] + c * d[1])
            if p[2] - LINK_RADIUS > bottom - WRIST_BESIDE:  # the wrist beside the object: raised
                high.append(local)
                lowest = min(lowest, p[2] - LINK_RADIUS)
            else:
                low.append(local)
        d = self._tcp_position()[:2] - pose[:2]
        tool = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        high += [tool + [radius, radius], tool - [radius, radius]]
        high = np.array(high)
        low = np.array(low).reshape(-1, 2)
        base = Footprint(min(-0.30, float(low[:, 0].min(initial=0.0)) - LINK_RADIUS),
                         max(0.30, float(low[:, 0].max(initial=0.0)) + LINK_RADIUS),
                         min(-0.25, float(low[:, 1].min(initial=0.0)) - LINK_RADIUS),
                         max(0.25, float(low[:, 1].max(initial=0.0)) + LINK_RADIUS))
        raised = Footprint(float(high[:, 0].min()) - LINK_RADIUS,
                           float(high[:, 0].max()) + 0.02,
                           float(high[:, 1].min()) - LINK_RADIUS,
                           float(high[:, 1].max()) + LINK_RADIUS)
        floor = lowest - HIGH_GRID_MARGIN

        def planner_with(obstacles: list) -> CarryPlanner:
            return CarryPlanner(self.grid, base, occupancy_from_geometry(
                self.known + obstacles, self.scenario.room, min_height=floor), raised)

        # Where the raised footprint stands now stays free of what was seen (the lift got it
        # there): first with the planner's margin and a cell round it, wider where the search's
        # heading bins, turning its 0.7 m a little off, still find the start blocked; at
        # last without seen obstacles rather than without a state to start from.
        for clear in CARRY_SEEN_CLEAR:
            here = raised.as_box(pose, height=10.0, margin=NavigationConfig().margin + clear)
            tall = seen_above(seen, floor, here, known=self.known)
            planner = planner_with(tall)
            if not tall or (planner.pose_free(pose) and planner.state_free(pose)):
                break
        else:
            tall = []
            planner = planner_with(tall)
        self._event("carry_footprint", base=[round(v, 2) for v in (base.x_min, base.x_max,
                                                                   base.y_min, base.y_max)],
                    raised=[round(v, 2) for v in (raised.x_min, raised.x_max, raised.y_min,
                                                  raised.y_max)], object_bottom=round(bottom, 3),
                    seen_boxes=len(tall))
        return planner

    def _check_place(self, name: str) -> bool:
        X = self.object_pose(name)
        velocity = self.station.object_body(name).EvalSpatialVelocityInWorld(
            self._plant_context()).translational()
        body_xyz = X.translation()
        inside = bool(inside_region(self.goal_top, body_xyz, height=0.04))
        resting = bool(np.linalg.norm(velocity) < 0.05)
        self._event("place_check", object=name, xyz=[round(float(v), 3) for v in body_xyz],
                    inside=inside, resting=resting)
        return inside and resting


def lifted_and_held(rise: float, rise_after_hold: float, closed_at: float, after_hold: float,
                    lift_check: float) -> bool:
    """Lifted ``lift_check`` and still so after the hold, and the object's origin (its
    bottom centre) still within ``HELD_DRIFT`` of where it was from the tool when the
    fingers closed (``closed_at``, ``after_hold``: distances). A fixed bound on that
    distance (0.25 m once) failed a taper candle lifted by its top, 0.27 m above its
    holder's foot."""
    return bool(rise >= lift_check and rise_after_hold >= lift_check
                and after_hold < closed_at + HELD_DRIFT)


def grip_squeeze(height: float, width: float = math.inf) -> float:
    """How far past the contact each finger is commanded on an object ``height`` tall
    pinched across ``width``: gently on low ones, more gently on their thin runs (see
    GENTLE_SQUEEZE and THIN_SQUEEZE)."""
    config = GraspConfig()
    if height >= config.flat_height:
        return SQUEEZE
    return THIN_SQUEEZE if width < config.thin_width else GENTLE_SQUEEZE


def _tried_before(grasp: Grasp, target_xyz: np.ndarray,
                  failed: list[tuple[np.ndarray, np.ndarray]]) -> bool:
    """Whether ``grasp`` is one that already failed to hold the object: its tool point
    (relative to the object's centroid) within TRIED_GRASP_DISTANCE of a failed one's, and
    its approach within about 25 degrees. Planning again from the same view returns the
    same best grasp, so without this the retry repeats the slip."""
    offset = grasp.pose.translation() - target_xyz
    return any(np.linalg.norm(offset - where) < TRIED_GRASP_DISTANCE
               and float(grasp.approach @ approach) > 0.9 for where, approach in failed)


def _spare_first(candidates: list[Candidate]) -> list[Candidate]:
    """The candidates, best first, those no later sub-task needs ahead of the others; empty
    when every one is needed later (or there are none)."""
    spare = [c for c in candidates if not c.needed_later]
    return spare + [c for c in candidates if c.needed_later] if spare else []


def _nearest(candidates: list[Candidate], xyz: np.ndarray, name: str) -> Candidate | None:
    """The candidate nearest the target's last position, within MATCH_RADIUS."""
    best = None
    for c in candidates:
        d = float(np.linalg.norm(c.centroid[:2] - xyz[:2]))
        if d <= MATCH_RADIUS and (best is None or d < best[0]):
            best = (d, c)
    return None if best is None else best[1]


def over_surface(surface, xyz: np.ndarray, margin: float = 0.1, height: float = 0.4) -> bool:
    """Whether a point lies over a furniture surface's rectangle (within ``margin`` of its
    edges, at most ``height`` above it): where a far detection stands."""
    box = surface_box(surface)
    return (bool(box.contains_xy(np.asarray(xyz)[None, :2], margin=margin)[0])
            and -0.05 <= float(xyz[2]) - box.top <= height)


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def build_executor(scenario: Scenario, station: Station, simulator: Simulator,
                   run: RunDirectory, *, source: str = "<scenario>",
                   save_frame: Callable[[CameraFrame], None] | None = None,
                   progress: Callable[[float, float], None] | None = None) -> Executor:
    """The executor with the backend the scenario's ``perception`` selects."""
    from systems.perception_system import label_categories, make_backend

    backend = make_backend(scenario.perception, label_categories(station.labels), source=source)
    return Executor(scenario, station, simulator, run, backend, save_frame=save_frame,
                    progress=progress)


def decomposed_subtasks(scenario: Scenario, run: RunDirectory, layout,
                        source: str) -> list[SubTask]:
    """The goal's sub-tasks from the scenario's decomposer (recorded as an event), each with
    how many objects it asks for.

    A goal that is itself a task of the knowledge base ("drink water with something") is its
    one sub-task, as in the paper's single-task trials, asking for ``executor.task_count``.
    """
    from systems.decomposition import decompose_task

    rounds = scenario.executor.repeat
    if scenario.task.goal.strip() in load_knowledge_base():
        single = SubTask(scenario.task.goal.strip(), scenario.task.goal_place,
                         scenario.executor.task_count)
        run.event("decomposition", requested="single_task", backend_used="single_task",
                  goal=scenario.task.goal, subtasks=[single.to_json()], rounds=rounds)
        return [single] * rounds
    result = decompose_task(scenario, source=source, layout=layout, run=run)
    if not result.subtasks:
        raise SubTaskFailure("decomposition", result.error or "the goal gave no sub-tasks")
    return list(result.subtasks) * rounds
