"""Arm motion: IK, RRT-Connect around obstacles, pick and place, typed failures."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from planning.arm_motion import (
    HeldObject,
    MotionConfig,
    plan_arm_motion,
    plan_pick_and_place,
    sample_trajectory,
    time_segments,
)
from planning.failures import PlanningFailure
from planning.grasp import GraspPlan, plan_grasps
from planning.ik import solve_ik, translated
from planning.obstacles import ObstacleBox, cloud_to_boxes
from planning.robot_model import ARM_READY_POSTURE, RobotPlacement
from planning.scene import PlanningScene
from planning.timing import TimingConfig
from tests.test_planning_grasp import TABLE, TABLE_TOP, VIEWPOINT, posed_mesh, view_cloud

STOW = np.array([-1.57, 0.6, 0.0, -2.0, 0.0, -1.0, 0.0])  # systems.scenario.STOW_ARM_POSTURE
PLACEMENT = RobotPlacement.mobile(0.0, 0.0, 0.0, 0.7)
DOWN = RotationMatrix.MakeXRotation(np.pi)  # tool z pointing down


def _min_distance(scene: PlanningScene, q: np.ndarray, ignore_target: bool = False) -> float:
    """Smallest signed distance between robot and world geometry, straight from the
    SceneGraph query (no checker, no padding): an independent collision test. While the
    target is carried, its voxels (where it stood) are left out."""
    context = scene.diagram.CreateDefaultContext()
    scene.plant.SetPositions(scene.plant.GetMyMutableContextFromRoot(context), q)
    graph = scene.diagram.scene_graph()
    query = graph.get_query_output_port().Eval(graph.GetMyContextFromRoot(context))
    inspector = query.inspector()
    robot = {scene.plant.GetBodyFrameIdOrThrow(b.index()) for b in scene.robot_bodies}
    skip = set()
    if ignore_target and scene.target_body is not None:
        skip.add(scene.plant.GetBodyFrameIdOrThrow(scene.target_body.index()))
    best = np.inf
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.2):
        a, b = inspector.GetFrameId(pair.id_A), inspector.GetFrameId(pair.id_B)
        if (a in robot) != (b in robot) and not {a, b} & skip:
            best = min(best, pair.distance)
    return best


def test_path_around_an_obstacle_is_collision_free() -> None:
    wall = ObstacleBox((0.55, -0.14, 1.0), (0.25, 0.04, 0.5), 0.0, "wall")
    scene = PlanningScene(PLACEMENT, [TABLE, wall])
    start = solve_ik(scene, RigidTransform(DOWN, [0.55, -0.40, 0.95]), 0.05, ARM_READY_POSTURE)
    goal = solve_ik(scene, RigidTransform(DOWN, [0.55, 0.12, 0.95]), 0.05, ARM_READY_POSTURE)
    assert not isinstance(start, PlanningFailure) and not isinstance(goal, PlanningFailure)
    assert not scene.edge_free(start, goal), "the straight joint move should hit the wall"
    path = plan_arm_motion(scene, scene.arm_q(start), scene.arm_q(goal), width=0.05,
                           rng=np.random.default_rng(1))
    assert not isinstance(path, PlanningFailure), path
    np.testing.assert_allclose(path[0], start)
    np.testing.assert_allclose(path[-1], goal)
    for a, b in zip(path[:-1], path[1:]):  # every 5 mrad along each edge
        for t in np.linspace(0.0, 1.0, int(np.ceil(np.max(np.abs(b - a)) / 0.005)) + 1):
            assert _min_distance(scene, a + (b - a) * t) > 0.0


def test_goals_that_cannot_be_served_fail_typed() -> None:
    box = ObstacleBox((0.6, -0.14, 0.95), (0.2, 0.2, 0.2), 0.0, "block")
    scene = PlanningScene(PLACEMENT, [TABLE, box])
    far = plan_arm_motion(scene, STOW, RigidTransform(DOWN, [2.0, 0.0, 0.9]), width=0.05)
    assert isinstance(far, PlanningFailure) and far.kind == "unreachable"
    inside = plan_arm_motion(scene, STOW, RigidTransform(DOWN, [0.6, -0.14, 0.95]), width=0.05)
    assert isinstance(inside, PlanningFailure) and inside.kind == "unreachable"
    # A free goal behind a wall, and no budget to go around it.
    wall = ObstacleBox((0.55, -0.14, 1.0), (0.25, 0.04, 0.5), 0.0, "wall")
    walled = PlanningScene(PLACEMENT, [TABLE, wall])
    start = solve_ik(walled, RigidTransform(DOWN, [0.55, -0.40, 0.95]), 0.05, ARM_READY_POSTURE)
    goal = solve_ik(walled, RigidTransform(DOWN, [0.55, 0.12, 0.95]), 0.05, ARM_READY_POSTURE)
    result = plan_arm_motion(walled, walled.arm_q(start), walled.arm_q(goal), width=0.05,
                             config=MotionConfig(rrt_max_nodes=3))
    assert isinstance(result, PlanningFailure) and result.kind == "no_path"
    assert "RRT-Connect" in result.reason


def test_pick_and_place_plan_is_timed_and_collision_free() -> None:
    mesh = posed_mesh("box", 3)
    cloud = view_cloud(mesh, VIEWPOINT)
    target = cloud_to_boxes(cloud, 0.02, known=[TABLE], known_margin=0.003, name="target")
    scene = PlanningScene(PLACEMENT, [TABLE], (), target)
    grasps = plan_grasps(cloud, None, viewpoint=VIEWPOINT, furniture=[TABLE],
                         support_z=TABLE_TOP, scene=scene, q_seed=STOW)
    assert isinstance(grasps, GraspPlan), grasps
    plan = plan_pick_and_place(scene, STOW, grasps.grasps, cloud, np.array([0.55, 0.08]),
                               TABLE_TOP, support_z=TABLE_TOP, rng=np.random.default_rng(2))
    assert not isinstance(plan, PlanningFailure), plan
    assert [s.name for s in plan.segments] == ["approach", "descend", "lift", "carry", "place",
                                               "retreat"]
    timed = time_segments(scene, plan, TimingConfig())
    assert not isinstance(timed, PlanningFailure), timed
    # Segments join up, and the object ends up where it was asked to go.
    for a, b in zip(plan.segments[:-1], plan.segments[1:]):
        np.testing.assert_allclose(scene.arm_q(a.path[-1]), scene.arm_q(b.path[0]), atol=1e-9)
    place_q = plan.segment("place").path[-1]
    moved = scene.tcp_pose(place_q).translation() - plan.held.X_WG.translation()
    bottom = np.array([*cloud[:, :2].mean(axis=0), TABLE_TOP])
    np.testing.assert_allclose((bottom + moved)[:2], [0.55, 0.08], atol=0.003)
    assert abs((bottom + moved)[2] - (TABLE_TOP + MotionConfig().place_drop)) < 0.003
    # The free-space moves keep clear of the table (and, approaching, of the target) by the
    # signed-distance query.
    for name in ("approach", "carry"):
        segment = plan.segment(name)
        for arm_q in sample_trajectory(segment.timed.trajectory, 0.05):
            q = scene.full_q(arm_q, segment.width)
            assert _min_distance(scene, q, ignore_target=name == "carry") > 0.0, name


def test_an_object_set_down_is_an_obstacle_of_the_free_mode_only() -> None:
    """After a release the arm stows in the free mode: there the object just put down must
    count (the goal's scene was seen before it came), but not for the retreat from between
    the pads (touching mode); a later object set down replaces it."""
    scene = PlanningScene(PLACEMENT, [TABLE])
    q = solve_ik(scene, RigidTransform(DOWN, [0.55, -0.14, 0.95]), 0.08, ARM_READY_POSTURE)
    assert not isinstance(q, PlanningFailure), q
    tips = scene.tcp_pose(q).translation() + [0.0, 0.0, -0.02]
    cube = tips + np.random.default_rng(0).uniform(-0.05, 0.05, (60, 3))  # round the pads
    scene.set_down(cube)
    scene.ignore_target(False)
    assert not scene.config_free(q)
    scene.ignore_target(True)
    assert scene.config_free(q)
    scene.set_down(cube + [0.0, 0.4, 0.0])
    scene.ignore_target(False)
    assert scene.config_free(q)


def test_the_stow_after_a_place_goes_round_the_object_set_down() -> None:
    """An 18 cm box carried by its top and put down to the right, where the arm swings to
    its stow posture: every configuration of the stow keeps its padding (5 mm at the palm,
    the least, less 1 mm of edge steps) from the box where it now stands, by an independent
    signed-distance check on a scene holding its hull. Planned without it, the stow here
    grazed the box (1 mm)."""
    from systems.manipulation import held_in_new_scene, place_scene, plan_place

    size = np.array([0.06, 0.06, 0.18])
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (0.0, 1.0)])
    grid = np.linspace(-0.5, 0.5, 6)
    faces = np.array([[x, y, z] for x in grid for y in grid for z in (0.0, 1.0)])
    points = np.vstack([corners, faces]) * size + [0.5, 0.0, TABLE_TOP]
    X_WG = RigidTransform(DOWN, [0.5, 0.0, TABLE_TOP + size[2] - 0.02])
    held = HeldObject(points, X_WG, TABLE_TOP)
    scene = place_scene(PLACEMENT, [TABLE], np.zeros((0, 3)), VIEWPOINT)
    lifted = solve_ik(scene, translated(X_WG, [0.0, 0.0, 0.12]), 0.06, ARM_READY_POSTURE)
    assert not isinstance(lifted, PlanningFailure), lifted
    place_xy = np.array([0.4, -0.35])
    plan = plan_place(scene, scene.arm_q(lifted), 0.06, 0.08, held, place_xy, TABLE_TOP, STOW,
                      scene.limits, np.random.default_rng(0))
    assert not isinstance(plan, PlanningFailure), plan
    names = [s.name for s in plan.segments]
    assert names[-1] == "stow", names
    lower = plan.segments[names.index("lower")]
    X_place = scene.tcp_pose(lower.path[-1])
    placed = held_in_new_scene(held, X_place).points
    np.testing.assert_allclose(placed[:, :2].mean(axis=0), place_xy, atol=0.005)
    check = PlanningScene(PLACEMENT, [TABLE], hulls=[placed])
    stow = plan.segments[-1]
    for arm_q in sample_trajectory(stow.timed.trajectory, 0.02):
        assert _min_distance(check, check.full_q(arm_q, stow.width)) > 0.004


def test_a_place_pose_reached_straight_wins_over_an_rrt_to_the_first(monkeypatch) -> None:
    """Where the straight move to the first place pose's pre-place is blocked (here: made
    to fail), the place takes another pose that the carry posture reaches straight, not an
    RRT-Connect path to the first: on such a path a pen swung round and fell out."""
    import systems.manipulation as manipulation

    size = np.array([0.06, 0.06, 0.18])
    grid = np.linspace(-0.5, 0.5, 6)
    points = np.array([[x, y, z] for x in grid for y in grid for z in (0.0, 1.0)]) * size \
        + [0.5, 0.0, TABLE_TOP]
    X_WG = RigidTransform(DOWN, [0.5, 0.0, TABLE_TOP + size[2] - 0.02])
    held = HeldObject(points, X_WG, TABLE_TOP)
    scene = manipulation.place_scene(PLACEMENT, [TABLE], np.zeros((0, 3)), VIEWPOINT)
    lifted = solve_ik(scene, translated(X_WG, [0.0, 0.0, 0.12]), 0.06, ARM_READY_POSTURE)
    assert not isinstance(lifted, PlanningFailure), lifted
    q_carry = scene.full_q(scene.arm_q(lifted), 0.06)
    straight, rrt_from_carry = [], []
    real_cartesian, real_rrt = manipulation.cartesian_move, manipulation.rrt_connect

    def cartesian(scene_, q, X, width, config, rng):
        if np.allclose(q, q_carry):
            straight.append(X)
            if len(straight) == 1:
                return PlanningFailure("no_path", "blocked by the test")
        return real_cartesian(scene_, q, X, width, config, rng)

    def rrt(scene_, q_a, q_b, config, rng):
        if np.allclose(q_a, q_carry):
            rrt_from_carry.append(q_b)
        return real_rrt(scene_, q_a, q_b, config, rng)

    monkeypatch.setattr(manipulation, "cartesian_move", cartesian)
    monkeypatch.setattr(manipulation, "rrt_connect", rrt)
    plan = manipulation.plan_place(scene, scene.arm_q(lifted), 0.06, 0.08, held,
                                   np.array([0.45, -0.3]), TABLE_TOP, STOW, scene.limits,
                                   np.random.default_rng(0))
    assert not isinstance(plan, PlanningFailure), plan
    assert len(straight) >= 2 and not rrt_from_carry
    pre = plan.segments[0]
    assert pre.name == "preplace"
    np.testing.assert_allclose(scene.tcp_pose(pre.path[-1]).translation(),
                               straight[-1].translation(), atol=0.01)
