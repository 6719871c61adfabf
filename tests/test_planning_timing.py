"""TOPPRA timing: the sampled PiecewisePolynomial keeps the robot model's limits."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from planning.failures import PlanningFailure
from planning.robot_model import ARM_URDF, arm_limits, base_limits
from planning.timing import TimedTrajectory, bspline_path, time_parametrize

TOLERANCE = 0.01  # 1 % over a limit, the benchmark's target


def _arm_limits():
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(ARM_URDF))
    plant.Finalize()
    return arm_limits(plant)


def _dense_rates(timed: TimedTrajectory, samples: int = 4000):
    trajectory = timed.trajectory
    times = np.linspace(trajectory.start_time(), trajectory.end_time(), samples)
    return (trajectory.vector_values(times), trajectory.derivative(1).vector_values(times),
            trajectory.derivative(2).vector_values(times))


def test_limits_come_from_the_urdf() -> None:
    limits = _arm_limits()
    assert limits.names[0] == "arm_joint_1"
    np.testing.assert_allclose(limits.velocity, [1.48, 1.48, 1.74, 1.3, 2.27, 2.36, 2.36])
    np.testing.assert_allclose(limits.upper[:2], [2.96706, 2.09440])
    assert np.all(limits.acceleration > 0)
    np.testing.assert_allclose(base_limits().velocity, [0.6, 0.6, 1.0])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_toppra_output_respects_limits(seed: int) -> None:
    limits = _arm_limits()
    rng = np.random.default_rng(seed)
    waypoints = rng.uniform(0.6 * limits.lower, 0.6 * limits.upper, (5, 7))
    timed = time_parametrize(waypoints, limits)
    assert isinstance(timed, TimedTrajectory), timed
    q, qd, qdd = _dense_rates(timed)
    assert np.max(np.abs(qd) / limits.velocity[:, None]) <= 1.0 + TOLERANCE
    assert np.max(np.abs(qdd) / limits.acceleration[:, None]) <= 1.0 + TOLERANCE
    assert timed.limit_violation <= TOLERANCE
    # Rest to rest, from the first waypoint to the last.
    np.testing.assert_allclose(q[:, 0], waypoints[0], atol=1e-9)
    np.testing.assert_allclose(q[:, -1], waypoints[-1], atol=1e-9)
    np.testing.assert_allclose(qd[:, [0, -1]], 0.0, atol=1e-9)
    # Near-time-optimal: some joint runs at its velocity or acceleration limit.
    assert max(timed.velocity_ratio, timed.acceleration_ratio) > 0.95


def test_path_stays_near_the_polyline() -> None:
    """The B-spline rounds corners within about a control spacing of the waypoints."""
    waypoints = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    spline = bspline_path(waypoints, 0.05)
    s = np.linspace(spline.t[0], spline.t[-1], 2000)
    curve = spline(s)
    distance_to_corner = np.min(np.linalg.norm(curve - [1.0, 0.0], axis=1))
    assert distance_to_corner < 0.05
    on_polyline = np.minimum(np.abs(curve[:, 1]) + np.maximum(curve[:, 0] - 1, 0),
                             np.abs(curve[:, 0] - 1.0) + np.maximum(-curve[:, 1], 0))
    assert np.max(on_polyline) < 0.05


def test_base_path_timing_and_bad_input() -> None:
    limits = base_limits()
    timed = time_parametrize(np.array([[0.0, 0.0, 0.0], [1.5, 0.5, 1.0], [2.0, -0.5, 0.0]]),
                             limits)
    assert isinstance(timed, TimedTrajectory)
    _, qd, qdd = _dense_rates(timed)
    assert np.max(np.abs(qd) / limits.velocity[:, None]) <= 1.0 + TOLERANCE
    assert np.max(np.abs(qdd) / limits.acceleration[:, None]) <= 1.0 + TOLERANCE
    bad = time_parametrize(np.array([[0.0, np.nan, 0.0]]), limits)
    assert isinstance(bad, PlanningFailure) and bad.kind == "bad_input"
    wrong = time_parametrize(np.zeros((3, 7)), limits)
    assert isinstance(wrong, PlanningFailure) and wrong.kind == "bad_input"
    still = time_parametrize(np.zeros((2, 3)), limits)
    assert isinstance(still, TimedTrajectory) and still.duration == 0.0
