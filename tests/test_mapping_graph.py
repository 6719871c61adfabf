"""The pose graph: a loop closure removes drift, robust kernels survive a false loop, and the
loop detector verifies matches by ICP."""

from __future__ import annotations

import math

import numpy as np

from perception.mapping import Constraint, LoopDetector, LoopSettings, PoseGraph
from perception.mapping.pose_graph import odometry_sigmas
from perception.mapping.se2 import between, compose
from tests.test_mapping_registration import room_cloud, scan_from

ODOMETRY_SIGMAS = np.array([0.005, 0.005, math.radians(0.2)])
LOOP_SIGMAS = np.array([0.005, 0.005, math.radians(0.2)])


def square_path(side: float = 2.0, steps: int = 10) -> np.ndarray:
    """Poses round a square, ending where it started: 4 * steps + 1 poses."""
    poses = [np.zeros(3)]
    for corner in range(4):
        for _ in range(steps):
            poses.append(compose(poses[-1], [side / steps, 0.0, 0.0]))
        poses[-1] = compose(poses[-1], [0.0, 0.0, math.pi / 2])
    return np.array(poses)


def drifting_graph(truth: np.ndarray, robust: str = "") -> PoseGraph:
    """Odometry that turns 0.1 deg too far at every step (heading drift)."""
    graph = PoseGraph(truth[0])
    estimate = truth[0]
    bias = np.array([0.0, 0.0, math.radians(0.1)])
    for k in range(1, len(truth)):
        delta = compose(between(truth[k - 1], truth[k]), bias)
        estimate = compose(estimate, delta)
        graph.add_node(k, estimate)
        graph.add_constraint(Constraint("wheel", k - 1, k, delta, ODOMETRY_SIGMAS, robust))
    graph.optimize()
    return graph


def position_rmse(graph: PoseGraph, truth: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((graph.poses()[:, :2] - truth[:, :2]) ** 2, axis=1))))


def true_loop(truth: np.ndarray, i: int, j: int, robust: str = "cauchy") -> Constraint:
    return Constraint("loop", i, j, between(truth[i], truth[j]), LOOP_SIGMAS, robust)


def test_loop_closure_reduces_error() -> None:
    truth = square_path()
    graph = drifting_graph(truth)
    before = position_rmse(graph, truth)
    graph.add_constraint(true_loop(truth, 0, len(truth) - 1))
    graph.optimize(extra_iterations=3)
    after = position_rmse(graph, truth)
    assert before > 0.03  # 4 degrees of heading drift round the square
    assert after < before / 5, (before, after)
    assert graph.inlier(graph.constraints[-1])


def test_robust_kernel_rejects_a_false_loop() -> None:
    truth = square_path()
    n = len(truth)
    results = {}
    for robust in ("cauchy", ""):
        graph = drifting_graph(truth)
        for i, j in ((0, n - 1), (5, n - 6), (10, n - 11), (3, 23)):
            graph.add_constraint(true_loop(truth, i, j, robust))
        graph.optimize(extra_iterations=3)
        good = position_rmse(graph, truth)
        # A wrong match: pose 20 (a corner) "seen" 1 m and 30 deg from where it is.
        wrong = compose(between(truth[12], truth[20]), [1.0, 0.0, math.radians(30)])
        graph.add_constraint(Constraint("loop", 12, 20, wrong, LOOP_SIGMAS, robust))
        graph.optimize(extra_iterations=5)
        results[robust] = (good, position_rmse(graph, truth), graph)
    good, with_false, graph = results["cauchy"]
    assert with_false < good + 0.02, results  # the map survives
    assert not graph.inlier(graph.constraints[-1])  # and the false loop is flagged
    assert all(graph.inlier(c) for c in graph.constraints if c.kind == "loop"
               and c is not graph.constraints[-1])
    # The same false loop without the kernel wrecks the trajectory.
    assert results[""][1] > 5 * with_false


def test_loop_detector_verifies_overlapping_views_and_rejects_others() -> None:
    rng = np.random.default_rng(2)
    world = room_cloud(rng)
    truth = np.array([[-1.0, 0.0, 0.0], [-0.9, 0.05, 0.05], [-0.8, 0.1, 0.1],
                      [0.0, 0.0, 0.2], [-0.95, 0.02, 0.03]])
    detector = LoopDetector(LoopSettings(min_separation=3, max_candidates=2,
                                         submap_neighbours=0, voxel_size=0.05))
    def structure(points: np.ndarray) -> np.ndarray:  # the mapper leaves the floor out
        return points[points[:, 2] > 0.03]

    for k, pose in enumerate(truth):
        detector.add(k, structure(scan_from(world, pose, max_range=2.5)))
    # Odometry has drifted: the estimate of keyframe 4 is 8 cm and 2 deg off.
    estimate = truth.copy()
    estimate[4] = compose(truth[4], [0.06, -0.05, math.radians(2.0)])
    assert detector.candidates(4, estimate) == [1, 0]  # nearest first; 2 is too recent
    loops = detector.detect(4, estimate)
    assert [loop.match for loop in loops] == [1, 0]
    for loop in loops:
        error = between(between(truth[loop.match], truth[4]), loop.delta)
        assert math.hypot(error[0], error[1]) < 0.005 and abs(error[2]) < math.radians(0.2)
        assert loop.fitness > 0.5
    # A view of another room (the world shifted by half a metre) does not verify.
    detector.add(5, structure(scan_from(world + [0.5, 0.3, 0.0], truth[0], max_range=2.5)))
    assert detector.verify(5, 0, np.vstack([estimate, truth[0]])) is None


def test_odometry_sigmas_grow_with_motion() -> None:
    still = odometry_sigmas(np.zeros(3), (0.003, 0.002), (0.03, 0.02))
    moved = odometry_sigmas(np.array([0.2, 0.0, 0.3]), (0.003, 0.002), (0.03, 0.02))
    assert np.allclose(still, [0.003, 0.003, 0.002])
    assert np.all(moved > still)
