"""Base navigation: grid from furniture boxes, A* around furniture, standoff poses."""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from planning.failures import PlanningFailure
from planning.navigation import (
    ARM_MOUNT_XY,
    HEAD_CAMERA_XY,
    ROBOT_FOOTPRINT,
    BasePlanner,
    Footprint,
    OccupancyGrid,
    clear_pose,
    plan_base_path,
    time_base_path,
    way_out,
)
from planning.obstacles import ObstacleBox, boxes_overlap
from planning.robot_model import RobotPlacement
from planning.scene import PlanningScene
from planning.timing import TimedTrajectory

ROOM = [ObstacleBox((2.05, 0.0, 1.2), (0.1, 4.2, 2.4)),
        ObstacleBox((-2.05, 0.0, 1.2), (0.1, 4.2, 2.4)),
        ObstacleBox((0.0, 2.05, 1.2), (4.0, 0.1, 2.4)),
        ObstacleBox((0.0, -2.05, 1.2), (4.0, 0.1, 2.4))]
TABLE = ObstacleBox((0.0, 0.0, 0.375), (1.2, 0.8, 0.75), 0.4, "table")
SHELF = ObstacleBox((-1.2, 1.5, 0.6), (0.9, 0.35, 1.2), 0.0, "shelf")
FURNITURE = [TABLE, SHELF]


def _grid() -> OccupancyGrid:
    return OccupancyGrid.from_boxes(ROOM + FURNITURE, (-2.0, -2.0, 2.0, 2.0), 0.05)


def _overlaps_furniture(pose: np.ndarray) -> bool:
    robot = ROBOT_FOOTPRINT.as_box(pose)
    return any(boxes_overlap(np.asarray(robot.center), robot.rotation(), robot.half,
                             np.asarray(b.center), b.rotation(), b.half) for b in FURNITURE)


def test_base_path_avoids_the_furniture() -> None:
    planner = BasePlanner(_grid())
    start, goal = np.array([-1.4, -0.9, 0.0]), np.array([1.0, 1.0, math.pi / 2])
    # The straight line would drive through the table.
    line = [start + (goal - start) * t for t in np.linspace(0.0, 1.0, 50)]
    assert any(_overlaps_furniture(p) for p in line)
    path = planner.plan(start, goal)
    assert not isinstance(path, PlanningFailure), path
    np.testing.assert_allclose(path.waypoints[0], start)
    np.testing.assert_allclose(path.waypoints[-1][:2], goal[:2])
    assert abs(math.remainder(path.waypoints[-1][2] - goal[2], 2 * math.pi)) < 1e-9
    timed = time_base_path(planner, path)
    assert isinstance(timed, TimedTrajectory), timed
    trajectory = timed.trajectory
    times = np.linspace(trajectory.start_time(), trajectory.end_time(), 600)
    for pose in trajectory.vector_values(times).T:  # the footprint itself, exact boxes
        assert not _overlaps_furniture(pose)
        assert abs(pose[0]) < 2.0 and abs(pose[1]) < 2.0


def test_standoff_pose_faces_the_target() -> None:
    planner = BasePlanner(_grid())
    target = np.array([0.35, -0.1])
    for reference, distance in ((HEAD_CAMERA_XY, 0.9), (ARM_MOUNT_XY, 0.5)):
        pose = planner.standoff_pose(target, distance, reference, prefer_xy=(-1.5, -1.5),
                                     extra=(0.0, 0.1, 0.2))
        assert not isinstance(pose, PlanningFailure), pose
        assert planner.pose_free(pose) and not _overlaps_furniture(pose)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        local = np.array([[c, s], [-s, c]]) @ (target - pose[:2])  # target in the base frame
        assert abs(local[1] - reference[1]) < 0.04  # straight ahead of the reference point
        assert distance - 0.04 <= local[0] - reference[0] <= distance + 0.24


def test_place_pose_on_a_surface() -> None:
    planner = BasePlanner(_grid())
    top = ObstacleBox((0.0, 0.0, 0.735), (1.2, 0.8, 0.03), 0.4, "table_top")
    result = planner.place_pose(top, 0.5, prefer_xy=(1.5, -1.5))
    assert not isinstance(result, PlanningFailure), result
    pose, point = result
    assert top.contains_xy(point[None])[0] and planner.pose_free(pose)


def test_unreachable_base_goals_fail_typed() -> None:
    grid = _grid()
    into_table = plan_base_path(grid, (-1.4, -0.9, 0.0), (0.0, 0.0, 0.0))
    assert isinstance(into_table, PlanningFailure) and into_table.kind == "unreachable"
    walled = OccupancyGrid.from_boxes(
        ROOM + FURNITURE + [ObstacleBox((0.0, -0.9, 0.5), (4.0, 0.1, 1.0))],
        (-2.0, -2.0, 2.0, 2.0), 0.05)  # a wall across the room
    cut_off = plan_base_path(walled, (1.3, -1.5, -math.pi / 2), (1.0, 1.0, math.pi / 2))
    assert isinstance(cut_off, PlanningFailure) and cut_off.kind == "no_path"
    planner = BasePlanner(grid)
    nowhere = planner.standoff_pose((0.0, 0.0), 0.3, ARM_MOUNT_XY)  # inside the table
    assert isinstance(nowhere, PlanningFailure) and nowhere.kind == "unreachable"
    bad = planner.plan((0.0, float("nan"), 0.0), (1.0, 1.0, 0.0))
    assert isinstance(bad, PlanningFailure) and bad.kind == "bad_input"


def test_footprint_covers_the_stowed_arm() -> None:
    """Every robot collision geometry at the stow posture lies inside the footprint."""
    from systems.scenario import STOW_ARM_POSTURE

    scene = PlanningScene(RobotPlacement.mobile(0.0, 0.0, 0.0, 0.5))
    context = scene.diagram.CreateDefaultContext()
    scene.plant.SetPositions(scene.plant.GetMyMutableContextFromRoot(context),
                             scene.full_q(np.array(STOW_ARM_POSTURE), 0.1))
    graph = scene.diagram.scene_graph()
    query = graph.get_query_output_port().Eval(graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    footprint = ROBOT_FOOTPRINT
    for geometry in inspector.GetAllGeometryIds():
        if inspector.GetProximityProperties(geometry) is None:  # visual only
            continue
        X = query.GetPoseInWorld(geometry)
        R = X.rotation().matrix()
        shape = inspector.GetShape(geometry)
        if hasattr(shape, "width"):  # box: half extents along world x and y
            half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
            reach = np.abs(R[:2, :]) @ half
        else:  # cylinder about its local z
            axial = np.abs(R[:2, 2]) * shape.length() / 2
            reach = axial + shape.radius() * np.sqrt(np.maximum(0.0, 1.0 - R[:2, 2] ** 2))
        x, y = X.translation()[:2]
        assert footprint.x_min <= x - reach[0] and x + reach[0] <= footprint.x_max, geometry
        assert footprint.y_min <= y - reach[1] and y + reach[1] <= footprint.y_max, geometry


def test_getting_clear_prefers_a_free_pose_with_a_way_out_to_the_nearer_dead_end() -> None:
    """The robot stands in a gap the base alone fits through but its whole footprint does
    not; behind the gap lies a closed pocket. Stepping back reaches the pocket first, but no
    path leaves it; with the start as reference the pose in the open room is chosen."""
    walls = [ObstacleBox((0.0, 0.325, 0.5), (0.1, 0.25, 1.0)),  # the gap's two sides
             ObstacleBox((0.0, -0.325, 0.5), (0.1, 0.25, 1.0)),
             ObstacleBox((-0.85, 0.0, 0.5), (0.1, 0.9, 1.0)),   # the pocket behind it
             ObstacleBox((-0.4, 0.4, 0.5), (0.9, 0.1, 1.0)),
             ObstacleBox((-0.4, -0.4, 0.5), (0.9, 0.1, 1.0))]
    grid = OccupancyGrid.from_boxes(ROOM + walls, (-2.0, -2.0, 2.0, 2.0), 0.05)
    planner = BasePlanner(grid, Footprint(-0.2, 0.2, -0.2, 0.2))
    mover = BasePlanner(grid, Footprint(-0.05, 0.05, -0.05, 0.05))
    here, home = np.array([0.0, 0.0, 0.0]), np.array([1.5, 0.0, 0.0])
    assert not planner.pose_free(here) and mover.pose_free(here)
    nearest = clear_pose(planner, mover, here)
    assert nearest is not None and nearest[0] < -0.3  # into the pocket
    assert isinstance(planner.plan(nearest, home), PlanningFailure)
    connected = clear_pose(planner, mover, here, reference=home)
    assert connected is not None and connected[0] > 0.3  # out into the room
    assert not isinstance(planner.plan(connected, home), PlanningFailure)
    sealed = np.array([-0.4, 0.0, 0.0])  # in the pocket, which no path leaves
    assert clear_pose(planner, mover, here, reference=sealed, fallback=False) is not None
    walled_in = OccupancyGrid.from_boxes(ROOM + walls + [ObstacleBox((0.3, 0.0, 0.5),
                                                                     (0.1, 0.9, 1.0))],
                                         (-2.0, -2.0, 2.0, 2.0), 0.05)  # the gap closed
    planner = BasePlanner(walled_in, Footprint(-0.2, 0.2, -0.2, 0.2))
    mover = BasePlanner(walled_in, Footprint(-0.05, 0.05, -0.05, 0.05))
    assert clear_pose(planner, mover, here, reference=home) is not None  # the nearest
    assert clear_pose(planner, mover, here, reference=home, fallback=False) is None


def _reachable_states(planner: BasePlanner, pose: np.ndarray) -> set:
    """Breadth-first over the free states with A*'s moves (8 neighbours at one heading, one
    heading bin on the spot, headings wrapping round): an independent reference."""
    bins, rows, cols = planner.blocked.shape
    start = (*planner.grid.cell(pose[:2]), planner.yaw_bin(pose[2]))
    seen, queue = {start}, deque([start])
    while queue:
        r, c, h = queue.popleft()
        steps = [(r, c, (h + 1) % bins), (r, c, (h - 1) % bins)]
        steps += [(r + dr, c + dc, h) for dr in (-1, 0, 1) for dc in (-1, 0, 1)]
        for rr, cc, hh in steps:
            if (0 <= rr < rows and 0 <= cc < cols and (rr, cc, hh) not in seen
                    and not planner.blocked[hh, rr, cc]):
                seen.add((rr, cc, hh))
                queue.append((rr, cc, hh))
    return seen


def test_connected_agrees_with_a_search_of_the_free_states_and_with_the_planner() -> None:
    walls = [ObstacleBox((-0.85, 0.0, 0.5), (0.1, 0.9, 1.0)),  # a closed box in the room
             ObstacleBox((0.0, 0.0, 0.5), (0.1, 0.9, 1.0)),
             ObstacleBox((-0.4, 0.4, 0.5), (0.9, 0.1, 1.0)),
             ObstacleBox((-0.4, -0.4, 0.5), (0.9, 0.1, 1.0))]
    grid = OccupancyGrid.from_boxes(ROOM + walls + [SHELF], (-2.0, -2.0, 2.0, 2.0), 0.05)
    planner = BasePlanner(grid, Footprint(-0.15, 0.15, -0.15, 0.15))
    inside, room = np.array([-0.42, 0.0, 0.3]), np.array([1.2, -1.2, 0.0])
    assert planner.state_free(inside) and planner.state_free(room)
    reachable = [_reachable_states(planner, inside), _reachable_states(planner, room)]
    rng = np.random.default_rng(3)
    poses = [inside, room]
    while len(poses) < 40:
        pose = np.array([*rng.uniform(-1.8, 1.8, 2), rng.uniform(-math.pi, math.pi)])
        if planner.state_free(pose):
            poses.append(pose)
    for pose in poses:
        state = (*planner.grid.cell(pose[:2]), planner.yaw_bin(pose[2]))
        for origin, states in zip((inside, room), reachable):
            assert planner.connected(origin, pose) == (state in states), pose
    for a, b in zip(poses[:-1], poses[1:]):
        if planner.pose_free(a) and planner.pose_free(b):
            path = planner.plan(a, b)
            assert planner.connected(a, b) == (not isinstance(path, PlanningFailure)), path
    assert not planner.connected(inside, room)


def test_place_pose_takes_the_nearest_pose_accept_takes() -> None:
    planner = BasePlanner(_grid())
    top = ObstacleBox((0.0, 0.0, 0.735), (1.2, 0.8, 0.03), 0.4, "table_top")
    nearest, _ = planner.place_pose(top, 0.5, prefer_xy=(1.5, -1.5))
    seen = []

    def away_from_nearest(pose: np.ndarray) -> bool:
        seen.append(pose)
        return float(np.linalg.norm(pose[:2] - nearest[:2])) > 0.3

    pose, point = planner.place_pose(top, 0.5, prefer_xy=(1.5, -1.5), accept=away_from_nearest)
    assert np.linalg.norm(pose[:2] - nearest[:2]) > 0.3 and top.contains_xy(point[None])[0]
    distances = [np.linalg.norm(p[:2] - [1.5, -1.5]) for p in seen]
    assert distances == sorted(distances)  # checked nearest first
    fallback, _ = planner.place_pose(top, 0.5, prefer_xy=(1.5, -1.5), accept=lambda pose: False)
    assert np.allclose(fallback, nearest)


def test_a_place_pose_in_a_pocket_the_stowed_arm_cannot_leave_has_no_way_out() -> None:
    """build_workspace seed 10: the candle was placed from between the side table, the desk
    and the north wall, where the carry's footprint (the arm raised over the tops) got in;
    with the arm stowed, folded out over the right side, no path left, and the last two
    sub-tasks failed. From 10 cm further south there is a way out."""
    t = 0.1  # the walls of the 6 x 5 m room
    room = [ObstacleBox((3.0 + t / 2, 0.0, 1.2), (t, 5.0 + 2 * t, 2.4)),
            ObstacleBox((-3.0 - t / 2, 0.0, 1.2), (t, 5.0 + 2 * t, 2.4)),
            ObstacleBox((0.0, 2.5 + t / 2, 1.2), (6.0, t, 2.4)),
            ObstacleBox((0.0, -2.5 - t / 2, 1.2), (6.0, t, 2.4))]
    furniture = [ObstacleBox((2.45, 1.2, 0.375), (1.4, 0.7, 0.75), math.pi / 2, "desk"),
                 ObstacleBox((0.9, -0.6, 0.375), (1.2, 0.8, 0.75), math.pi / 2, "table"),
                 ObstacleBox((-0.6, 2.25, 0.6), (0.9, 0.35, 1.2), 0.0, "shelf"),
                 ObstacleBox((0.9, 1.2, 0.275), (0.5, 0.5, 0.55), 0.0, "side_table"),
                 ObstacleBox((-1.8, -2.15, 0.45), (1.8, 0.6, 0.9), 0.0, "counter")]
    grid = OccupancyGrid.from_boxes(room + furniture, (-3.0 - t, -2.5 - t, 3.0 + t, 2.5 + t),
                                    0.05)
    planner = BasePlanner(grid)
    mover = BasePlanner(grid, Footprint(-0.3, 0.3, -0.25, 0.25))  # the base alone
    home = np.array([-0.6, -0.4, 0.0])
    assert way_out(planner, mover, (1.625, 1.125, 0.197), home) is None
    out = way_out(planner, mover, (1.625, 1.025, 0.197), home)
    assert out is not None and not isinstance(planner.plan(out, home), PlanningFailure)
