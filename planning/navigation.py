"""Base navigation: occupancy grid, A* in (x, y, yaw), standoff and place poses, timing.

The holonomic base moves in (x, y, yaw). Its footprint is the base rectangle plus the arm
stowed over its right side (a rectangle in the base frame, not centred on it), grown by a
safety margin. For each of ``yaw_bins`` headings the grid is turned into a configuration
space by correlating the occupancy with the footprint at that heading. A* then searches
8-connected moves at a fixed heading plus turns on the spot, guided by an obstacle-aware 2D
distance (Dijkstra on cells free at some heading: never more than the true cost). The cell
path is shortened by line-of-sight shortcuts, and every segment kept (turns between bins
included) is checked with the exact footprint before it is returned; then TOPPRA times it.

The viewpoint step (the paper's "move to a standoff distance facing the target") and the
place step choose base poses from the same grid: a free pose from which a reference point
of the robot (the head camera, or the arm's shoulder) is ``distance`` from the target along
the base's heading.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.signal import fftconvolve
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from planning.failures import PlanningFailure
from planning.obstacles import ObstacleBox
from planning.robot_model import base_limits
from planning.timing import TimedTrajectory, TimingConfig, concatenate, time_parametrize

# Reference points in the base frame (afx_base.urdf): the head camera above the mast, and
# the arm's mount (where arm_base_link is welded).
HEAD_CAMERA_XY = (-0.115, 0.0)
ARM_MOUNT_XY = (0.16, -0.14)


@dataclass(frozen=True)
class Footprint:
    """The robot's outline in its base frame (x forward, y left), metres.

    Default: the 0.6 x 0.5 m base plus the arm in systems.scenario.STOW_ARM_POSTURE, which
    folds over the right side and reaches y = -0.83 m (fingertips).
    """

    x_min: float = -0.30
    x_max: float = 0.30
    y_min: float = -0.85
    y_max: float = 0.25

    def corners(self, pose: Sequence[float], margin: float = 0.0) -> np.ndarray:
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        local = np.array([[self.x_min - margin, self.y_min - margin],
                          [self.x_max + margin, self.y_min - margin],
                          [self.x_max + margin, self.y_max + margin],
                          [self.x_min - margin, self.y_max + margin]])
        return local @ np.array([[c, s], [-s, c]]) + [x, y]

    def as_box(self, pose: Sequence[float], height: float = 1.5,
               margin: float = 0.0) -> ObstacleBox:
        """The footprint at ``pose`` as a box (for overlap tests against furniture)."""
        x, y, yaw = pose
        cx, cy = 0.5 * (self.x_min + self.x_max), 0.5 * (self.y_min + self.y_max)
        c, s = math.cos(yaw), math.sin(yaw)
        return ObstacleBox((x + c * cx - s * cy, y + s * cx + c * cy, height / 2),
                           (self.x_max - self.x_min + 2 * margin,
                            self.y_max - self.y_min + 2 * margin, height), yaw, "robot")


ROBOT_FOOTPRINT = Footprint()


@dataclass(frozen=True)
class OccupancyGrid:
    """A 2D grid of occupied cells: ``occupied[row, col]``, row along y, col along x.

    ``origin`` is the world (x, y) of the corner of cell (0, 0).
    """

    origin: tuple[float, float]
    resolution: float
    occupied: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape

    def cell(self, xy: Sequence[float]) -> tuple[int, int]:
        col = int(math.floor((xy[0] - self.origin[0]) / self.resolution))
        row = int(math.floor((xy[1] - self.origin[1]) / self.resolution))
        return row, col

    def center(self, row: int, col: int) -> tuple[float, float]:
        return (self.origin[0] + (col + 0.5) * self.resolution,
                self.origin[1] + (row + 0.5) * self.resolution)

    def inside(self, row: int, col: int) -> bool:
        return 0 <= row < self.shape[0] and 0 <= col < self.shape[1]

    def occupied_at(self, xy: np.ndarray) -> np.ndarray:
        """Whether world points (N, 2) fall on occupied cells (outside the grid counts)."""
        cols = np.floor((xy[:, 0] - self.origin[0]) / self.resolution).astype(int)
        rows = np.floor((xy[:, 1] - self.origin[1]) / self.resolution).astype(int)
        outside = (rows < 0) | (cols < 0) | (rows >= self.shape[0]) | (cols >= self.shape[1])
        result = np.ones(len(xy), dtype=bool)
        ok = ~outside
        result[ok] = self.occupied[rows[ok], cols[ok]]
        return result

    @staticmethod
    def from_boxes(boxes: Sequence[ObstacleBox], bounds: tuple[float, float, float, float],
                   resolution: float = 0.05, max_height: float = 2.0,
                   min_height: float = 0.02) -> "OccupancyGrid":
        """Rasterise boxes between ``min_height`` (above the floor) and ``max_height`` (the
        robot's height)
        into a grid covering ``bounds`` = (x_min, y_min, x_max, y_max); a cell is occupied
        when its centre lies in a box footprint. Outside ``bounds`` counts as occupied."""
        x0, y0, x1, y1 = bounds
        cols = int(math.ceil((x1 - x0) / resolution))
        rows = int(math.ceil((y1 - y0) / resolution))
        xs = x0 + (np.arange(cols) + 0.5) * resolution
        ys = y0 + (np.arange(rows) + 0.5) * resolution
        gx, gy = np.meshgrid(xs, ys)
        centres = np.column_stack([gx.ravel(), gy.ravel()])
        occupied = np.zeros(rows * cols, dtype=bool)
        for box in boxes:
            bottom = box.center[2] - box.size[2] / 2
            if bottom > max_height or box.top <= min_height:  # above the robot, or the floor
                continue
            # Half a cell of growth: a box edge that cuts a cell marks it.
            occupied |= box.contains_xy(centres, margin=0.5 * resolution)
        return OccupancyGrid((x0, y0), resolution, occupied.reshape(rows, cols))


@dataclass(frozen=True)
class NavigationConfig:
    """Search resolution and costs of the base planner."""

    yaw_bins: int = 32
    margin: float = 0.05  # m of safety around the footprint
    rotation_cost: float = 0.25  # m of travel one radian of turning costs
    max_expansions: int = 300_000
    check_step: float = 0.025  # m (and rad x 0.3 m) between footprint checks on a segment


@dataclass
class BasePath:
    """Base waypoints (x, y, yaw with yaw unwrapped), their length, and the search effort."""

    waypoints: np.ndarray
    length: float
    expansions: int
    seconds: float


class BasePlanner:
    """Configuration spaces of one grid and footprint, reused across queries."""

    def __init__(self, grid: OccupancyGrid, footprint: Footprint = ROBOT_FOOTPRINT,
                 config: NavigationConfig = NavigationConfig()):
        self.grid = grid
        self.footprint = footprint
        self.config = config
        self.bin_width = 2 * math.pi / config.yaw_bins
        self.blocked = np.array([self._cspace(h) for h in range(config.yaw_bins)])
        self._any_free = ~np.all(self.blocked, axis=0)
        self._components: np.ndarray | None = None  # made on first use (see ``connected``)

    # ------------------------------------------------------------------ configuration space
    def _kernel(self, yaw: float) -> np.ndarray:
        res = self.grid.resolution
        fp, margin = self.footprint, self.config.margin + 0.5 * res * math.sqrt(2)
        reach = max(abs(fp.x_min), abs(fp.x_max), abs(fp.y_min), abs(fp.y_max)) + margin
        n = int(math.ceil(math.hypot(reach, reach) / res))
        offsets = np.arange(-n, n + 1) * res
        dx, dy = np.meshgrid(offsets, offsets)  # kernel[row=dy, col=dx]
        c, s = math.cos(yaw), math.sin(yaw)
        u = c * dx + s * dy
        v = -s * dx + c * dy
        return ((u >= fp.x_min - margin) & (u <= fp.x_max + margin)
                & (v >= fp.y_min - margin) & (v <= fp.y_max + margin)).astype(np.uint8)

    def _cspace(self, h: int) -> np.ndarray:
        kernel = self._kernel(h * self.bin_width)
        # Correlation by FFT (a flipped kernel); beyond the grid counts as occupied.
        n = kernel.shape[0] // 2
        padded = np.pad(self.grid.occupied.astype(float), n, constant_values=1.0)
        hits = fftconvolve(padded, kernel[::-1, ::-1].astype(float), mode="valid")
        return hits > 0.5

    def connected(self, a: Sequence[float], b: Sequence[float]) -> bool:
        """Whether the grid search gets from pose ``a`` to pose ``b``: their states (or, as
        ``plan`` takes them where blocked, the nearest free heading in the same cell) lie in
        one component of the free states under its moves (to the 8 neighbouring cells at
        one heading, or one heading bin on the spot). A test, no search: a robot whose
        stowed arm fits through a gap only turned one way can be in a pocket that no path
        leaves, and a failed A* costs all its expansions to find that out."""
        states = [self._search_state(a), self._search_state(b)]
        if None in states:
            return False
        labels = self._component_labels()
        (ra, ca, ha), (rb, cb, hb) = states
        return bool(labels[ha, ra, ca] == labels[hb, rb, cb])

    def _search_state(self, pose: Sequence[float]) -> tuple[int, int, int] | None:
        row, col = self.grid.cell(pose[:2])
        if not self.grid.inside(row, col):
            return None
        state = (row, col, self.yaw_bin(pose[2]))
        return self._nearest_free_bin(state) if self.blocked[state[2], row, col] else state

    def _component_labels(self) -> np.ndarray:
        if self._components is None:
            moves = np.zeros((3, 3, 3), dtype=bool)
            moves[1] = True  # the 8 neighbours at one heading
            moves[0, 1, 1] = moves[2, 1, 1] = True  # one heading bin either way
            labels, count = ndimage.label(~self.blocked, structure=moves)
            # Headings wrap round: a cell free in the last bin and the first joins the two.
            both = (labels[0] > 0) & (labels[-1] > 0)
            pairs = np.unique(np.column_stack([labels[0][both], labels[-1][both]]), axis=0)
            joins = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                               shape=(count + 1, count + 1))
            _, merged = connected_components(joins, directed=False)
            self._components = np.where(labels > 0, merged[labels] + 1, 0)
        return self._components

    def state_free(self, pose: Sequence[float]) -> bool:
        """Whether the grid search can stand at the pose's cell and heading bin."""
        row, col = self.grid.cell(pose[:2])
        return self.grid.inside(row, col) and not self.blocked[self.yaw_bin(pose[2]), row, col]

    def yaw_bin(self, yaw: float) -> int:
        return int(round(yaw / self.bin_width)) % self.config.yaw_bins

    def pose_free(self, pose: Sequence[float]) -> bool:
        """Exact footprint test (grown by the margin) against the grid's occupied cells."""
        res = self.grid.resolution
        fp, m = self.footprint, self.config.margin
        us = np.arange(fp.x_min - m, fp.x_max + m + 1e-9, res / 2)
        vs = np.arange(fp.y_min - m, fp.y_max + m + 1e-9, res / 2)
        gu, gv = np.meshgrid(us, vs)
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        pts = np.column_stack([x + c * gu.ravel() - s * gv.ravel(),
                               y + s * gu.ravel() + c * gv.ravel()])
        return not bool(np.any(self.grid.occupied_at(pts)))

    def segment_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        step = self.config.check_step
        travel = max(float(np.linalg.norm(b[:2] - a[:2])), 0.3 * abs(float(b[2] - a[2])))
        count = max(1, int(math.ceil(travel / step)))
        return all(self.pose_free(a + (b - a) * (k / count)) for k in range(count + 1))

    # ------------------------------------------------------------------ search
    def plan(self, start: Sequence[float], goal: Sequence[float]) -> BasePath | PlanningFailure:
        """A collision-free base path from ``start`` to ``goal`` (x, y, yaw)."""
        tic = time.perf_counter()
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        for name, pose in (("start", start), ("goal", goal)):
            if not np.all(np.isfinite(pose)) or len(pose) != 3:
                return PlanningFailure("bad_input", f"the {name} pose must be finite (x, y, yaw)")
            if not self.pose_free(pose):
                return PlanningFailure("unreachable",
                                       f"the {name} pose ({pose[0]:.2f}, {pose[1]:.2f}) "
                                       "puts the robot into an obstacle")
        s_state, g_state = self._search_state(start), self._search_state(goal)
        if s_state is None or g_state is None:
            return PlanningFailure("unreachable", "start or goal has no free heading cell")
        labels = self._component_labels()
        if labels[s_state[2], s_state[0], s_state[1]] != labels[g_state[2], g_state[0],
                                                                g_state[1]]:
            return PlanningFailure("no_path", "the goal is not connected to the start (no "
                                              "way through for the footprint)")
        # one component: the distance field through cells free at some heading is finite
        heuristic = self._distance_field(self.grid.cell(goal[:2]))
        states, expansions = self._astar(s_state, g_state, heuristic)
        if states is None:
            return PlanningFailure("no_path", f"A* found no path ({expansions} expansions)")
        waypoints = [start] + [np.array([*self.grid.center(r, c), h * self.bin_width])
                               for r, c, h in states[1:-1]] + [goal]
        waypoints = self._simplify(_unwrap(np.array(waypoints)))
        if waypoints is None:
            return PlanningFailure("no_path", "the exact start or goal pose does not connect "
                                              "to the grid path")
        length = float(np.sum(np.linalg.norm(np.diff(waypoints[:, :2], axis=0), axis=1)))
        return BasePath(waypoints, length, expansions, time.perf_counter() - tic)

    def _nearest_free_bin(self, state: tuple[int, int, int]) -> tuple[int, int, int] | None:
        r, c, h = state
        for d in range(1, self.config.yaw_bins // 2 + 1):
            for hh in ((h + d) % self.config.yaw_bins, (h - d) % self.config.yaw_bins):
                if not self.blocked[hh, r, c]:
                    return (r, c, hh)
        return None

    def _distance_field(self, goal_cell: tuple[int, int]) -> np.ndarray:
        """Shortest 8-connected distance to the goal through cells free at some heading."""
        rows, cols = self._any_free.shape
        free = self._any_free.copy()
        free[goal_cell] = True
        index = np.arange(rows * cols).reshape(rows, cols)
        src, dst, weight = [], [], []
        res = self.grid.resolution
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r0, r1 = max(0, -dr), rows - max(0, dr)
            c0, c1 = max(0, -dc), cols - max(0, dc)
            a = index[r0:r1, c0:c1]
            b = index[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            ok = free[r0:r1, c0:c1] & free[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
            src.append(a[ok])
            dst.append(b[ok])
            weight.append(np.full(int(ok.sum()), res * math.hypot(dr, dc)))
        graph = coo_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))),
                           shape=(rows * cols, rows * cols)).tocsr()
        distance = dijkstra(graph, directed=False, indices=int(index[goal_cell]))
        return distance.reshape(rows, cols)

    def _astar(self, start: tuple[int, int, int], goal: tuple[int, int, int],
               heuristic: np.ndarray) -> tuple[list | None, int]:
        bins = self.config.yaw_bins
        res = self.grid.resolution
        turn = self.config.rotation_cost * self.bin_width
        moves = [(dr, dc, res * math.hypot(dr, dc)) for dr in (-1, 0, 1) for dc in (-1, 0, 1)
                 if (dr, dc) != (0, 0)]

        def h_cost(state):
            dh = abs(state[2] - goal[2]) % bins
            return heuristic[state[0], state[1]] + min(dh, bins - dh) * turn

        g_score = {start: 0.0}
        parent = {start: None}
        frontier = [(h_cost(start), 0.0, start)]
        expansions = 0
        blocked = self.blocked
        rows, cols = self.grid.shape
        while frontier and expansions < self.config.max_expansions:
            _, g, state = heapq.heappop(frontier)
            if g > g_score.get(state, math.inf):
                continue
            if state == goal:
                path = []
                while state is not None:
                    path.append(state)
                    state = parent[state]
                return path[::-1], expansions
            expansions += 1
            r, c, h = state
            neighbours = [((r, c, (h + 1) % bins), turn), ((r, c, (h - 1) % bins), turn)]
            for dr, dc, cost in moves:
                rr, cc = r + dr, c + dc
                if 0 <= rr < rows and 0 <= cc < cols:
                    neighbours.append(((rr, cc, h), cost))
            for nxt, cost in neighbours:
                if blocked[nxt[2], nxt[0], nxt[1]]:
                    continue
                ng = g + cost
                if ng < g_score.get(nxt, math.inf):
                    g_score[nxt] = ng
                    parent[nxt] = state
                    heapq.heappush(frontier, (ng + h_cost(nxt), ng, nxt))
        return None, expansions

    def _simplify(self, waypoints: np.ndarray) -> np.ndarray | None:
        """Greedy line-of-sight shortcuts, every kept segment checked with the exact
        footprint (the legs to the exact start and goal poses are not grid moves); None
        when a leg that cannot be shortcut collides."""
        result = [waypoints[0]]
        i = 0
        while i < len(waypoints) - 1:
            j = len(waypoints) - 1
            while j > i + 1 and not self.segment_free(waypoints[i], waypoints[j]):
                j -= 1
            if j == i + 1 and not self.segment_free(waypoints[i], waypoints[j]):
                return None
            result.append(waypoints[j])
            i = j
        return np.array(result)

    # ------------------------------------------------------------------ poses
    def standoff_pose(self, target_xy: Sequence[float], distance: float,
                      reference_xy: Sequence[float] = HEAD_CAMERA_XY,
                      prefer_xy: Sequence[float] | None = None,
                      extra: Sequence[float] = (0.0,),
                      ) -> np.ndarray | PlanningFailure:
        """A free base pose whose ``reference_xy`` (base frame) lies ``distance`` behind the
        target along the base heading, i.e. the robot faces the target from there. Poses
        lie on the search lattice (cell centres, heading bins), so the distance holds to
        within half a cell.

        Among free headings the one nearest to ``prefer_xy`` (the robot's position) by
        obstacle-aware distance wins; the viewpoint step uses the head camera as
        reference, grasping the arm's mount. When no heading is free at ``distance``, the
        distances ``distance + extra[k]`` are tried in turn (viewing from a little further
        is fine; reaching is not).
        """
        target = np.asarray(target_xy, dtype=float)[:2]
        ref = np.asarray(reference_xy, dtype=float)
        candidates = []
        for more in extra:
            for h in range(self.config.yaw_bins):
                yaw = h * self.bin_width  # on the search's lattice: no off-grid leg
                c, s = math.cos(yaw), math.sin(yaw)
                # target = base + R(yaw) (ref + (distance, 0))
                offset = ref + [distance + more, 0.0]
                base = target - np.array([c * offset[0] - s * offset[1],
                                          s * offset[0] + c * offset[1]])
                row, col = self.grid.cell(base)
                if not self.grid.inside(row, col):
                    continue
                pose = np.array([*self.grid.center(row, col), yaw])
                if self.state_free(pose) and self.pose_free(pose):
                    candidates.append(pose)
            if candidates:
                break
        if not candidates:
            return PlanningFailure("unreachable", f"no free pose {distance:.2f} m from "
                                                  f"({target[0]:.2f}, {target[1]:.2f})")
        if prefer_xy is None:
            return candidates[0]
        field = self._distance_field(self.grid.cell(prefer_xy))

        def travel(pose):
            r, c = self.grid.cell(pose[:2])
            if not self.grid.inside(r, c):
                return math.inf
            return field[r, c] if np.isfinite(field[r, c]) else 1e6 + np.linalg.norm(
                pose[:2] - np.asarray(prefer_xy)[:2])
        return min(candidates, key=travel)

    def place_pose(self, surface: ObstacleBox, distance: float,
                   reference_xy: Sequence[float] = ARM_MOUNT_XY,
                   prefer_xy: Sequence[float] | None = None, inset: float = 0.12,
                   spacing: float = 0.08,
                   occupied_xy: np.ndarray | None = None,
                   clearance: float = 0.08,
                   accept: Callable[[np.ndarray], bool] | None = None,
                   max_accept_checks: int = 12,
                   ) -> tuple[np.ndarray, np.ndarray] | PlanningFailure:
        """(base pose, place point) for putting an object down on a furniture top.

        Place points lie ``inset`` inside the surface edges, at least ``clearance`` from
        any ``occupied_xy`` (things already on it); each gets a standoff pose with the
        arm's mount ``distance`` from it. The nearest to ``prefer_xy`` wins; with
        ``accept``, the nearest of the first ``max_accept_checks`` (nearest first) that it
        accepts, and the nearest of all where it accepts none.
        """
        hx, hy = surface.half[0] - inset, surface.half[1] - inset
        if hx < 0 or hy < 0:
            return PlanningFailure("unreachable", f"surface {surface.name!r} is too small")
        us = np.arange(-hx, hx + 1e-9, spacing) if hx > 0 else np.array([0.0])
        vs = np.arange(-hy, hy + 1e-9, spacing) if hy > 0 else np.array([0.0])
        gu, gv = np.meshgrid(us, vs)
        c, s = math.cos(surface.yaw), math.sin(surface.yaw)
        points = np.column_stack([surface.center[0] + c * gu.ravel() - s * gv.ravel(),
                                  surface.center[1] + s * gu.ravel() + c * gv.ravel()])
        if occupied_xy is not None and len(occupied_xy):
            from scipy.spatial import cKDTree

            near, _ = cKDTree(np.asarray(occupied_xy)[:, :2]).query(points)
            points = points[near >= clearance]
        options = []
        for point in points:
            pose = self.standoff_pose(point, distance, reference_xy, prefer_xy)
            if isinstance(pose, PlanningFailure):
                continue
            cost = 0.0 if prefer_xy is None else float(
                np.linalg.norm(pose[:2] - np.asarray(prefer_xy)[:2]))
            options.append((cost, len(options), pose, point))
        if not options:
            return PlanningFailure("unreachable", f"no place point on {surface.name!r} has a "
                                                  "free standoff pose")
        options.sort(key=lambda option: option[:2])
        if accept is not None:
            for _, _, pose, point in options[:max_accept_checks]:
                if accept(pose):
                    return pose, point
        return options[0][2], options[0][3]


def _unwrap(waypoints: np.ndarray) -> np.ndarray:
    result = waypoints.copy()
    result[:, 2] = np.unwrap(result[:, 2])
    return result


def plan_base_path(grid: OccupancyGrid, start: Sequence[float], goal: Sequence[float],
                   footprint: Footprint = ROBOT_FOOTPRINT,
                   config: NavigationConfig = NavigationConfig()) -> BasePath | PlanningFailure:
    """One-shot A* base path (builds the configuration spaces; reuse a BasePlanner for many)."""
    return BasePlanner(grid, footprint, config).plan(start, goal)


def time_base_path(planner: BasePlanner, path: BasePath,
                   timing: TimingConfig = TimingConfig(control_spacing=0.05)
                   ) -> TimedTrajectory | PlanningFailure:
    """TOPPRA-timed base trajectory within the base's velocity and acceleration limits; if
    the rounded corners clip an obstacle, the exact polyline is timed instead (stopping at
    each corner)."""
    limits = base_limits()
    timed = time_parametrize(path.waypoints, limits, timing)
    if isinstance(timed, PlanningFailure):
        return timed
    if base_trajectory_free(planner, timed):
        return timed
    pieces = []
    for a, b in zip(path.waypoints[:-1], path.waypoints[1:]):
        piece = time_parametrize(np.array([a, b]), limits, timing)
        if isinstance(piece, PlanningFailure):
            return piece
        pieces.append(piece)
    trajectory = concatenate([p.trajectory for p in pieces])
    return TimedTrajectory(trajectory, trajectory.end_time(),
                           max(p.velocity_ratio for p in pieces),
                           max(p.acceleration_ratio for p in pieces),
                           sum(p.attempts for p in pieces), sum(p.solve_seconds for p in pieces))


def base_trajectory_free(planner: BasePlanner, timed: TimedTrajectory,
                         step: float = 0.02) -> bool:
    """Whether the timed base trajectory keeps the footprint (with margin) off obstacles."""
    trajectory = timed.trajectory
    times = np.linspace(trajectory.start_time(), trajectory.end_time(),
                        max(2, int(np.ceil(timed.duration / 0.05)) + 1))
    values = trajectory.vector_values(times).T
    for a, b in zip(values[:-1], values[1:]):
        travel = max(float(np.linalg.norm(b[:2] - a[:2])), 0.3 * abs(float(b[2] - a[2])))
        count = max(1, int(math.ceil(travel / step)))
        for k in range(count):
            if not planner.pose_free(a + (b - a) * (k / count)):
                return False
    return planner.pose_free(values[-1])


# Directions (forward, left) in the robot's frame, tried at each distance by ``clear_pose``:
# back first, then sideways, forward last.
CLEAR_DIRECTIONS = ((-1.0, 0.0), (0.0, 1.0), (-0.7, 0.7), (0.0, -1.0), (-0.7, -0.7), (1.0, 0.0))
# ... each at the heading it has, then turned (radians): the stowed arm makes the footprint
# lopsided, and turned the same spot can be free and connected.
CLEAR_TURNS = (0.0, math.pi / 4, -math.pi / 4, math.pi / 2, -math.pi / 2, math.pi)


def moved_pose(pose: Sequence[float], forward: float, left: float,
               turn: float = 0.0) -> np.ndarray:
    """``pose`` (x, y, yaw) moved ``forward`` and ``left`` in its own frame, then turned."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.asarray(pose, dtype=float) + np.array([c * forward - s * left,
                                                     s * forward + c * left, turn])


def clear_pose(planner: BasePlanner, mover: BasePlanner, pose: Sequence[float],
               reference: Sequence[float] | None = None, step: float = 0.05,
               steps: int = 16, fallback: bool = True) -> np.ndarray | None:
    """The nearest pose (in ``step`` rings up to ``steps`` of them, ``CLEAR_DIRECTIONS`` and
    ``CLEAR_TURNS`` at each) that is free for ``planner`` and reached from ``pose`` in a
    straight line free for ``mover`` (the base alone), for a robot whose footprint overlaps
    furniture where it stands (after a place the stowed arm's part can). With ``reference``
    (where the robot started) the pose must also have a path there: the nearest free pose
    can be a pocket between a desk, a shelf and a wall that no path leaves. Falls back to
    the nearest free pose when none is connected (unless not ``fallback``); None when none
    is free."""
    pose = np.asarray(pose, dtype=float)
    first = None
    for k in range(1, steps + 1):
        for (u, v), turn in itertools.product(CLEAR_DIRECTIONS, CLEAR_TURNS):
            candidate = moved_pose(pose, step * k * u, step * k * v, turn)
            if not (planner.pose_free(candidate) and planner.state_free(candidate)
                    and mover.segment_free(pose, candidate)):
                continue
            if reference is None:
                return candidate
            first = candidate if first is None else first
            # (plan answers at once where the components differ)
            if not isinstance(planner.plan(candidate, reference), PlanningFailure):
                return candidate
    return first if fallback else None


def way_out(planner: BasePlanner, mover: BasePlanner, pose: Sequence[float],
            reference: Sequence[float]) -> np.ndarray | None:
    """A pose with a path to ``reference`` for ``planner``: ``pose`` itself, or the nearest
    that ``clear_pose`` steps to from it; None where there is none."""
    pose = np.asarray(pose, dtype=float)
    if planner.pose_free(pose) and planner.connected(pose, reference):
        return pose
    return clear_pose(planner, mover, pose, reference=reference, fallback=False)
