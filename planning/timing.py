"""Time-optimal parametrisation of joint-space paths with TOPPRA, checked and re-solved.

A path (waypoints of a polyline in joint space, arm or base) becomes a clamped cubic
B-spline whose control points are the polyline densified every ``control_spacing``: the
curve stays inside the convex hull of neighbouring control points, so it follows the
collision-checked polyline closely and rounds its corners a little. TOPPRA (the `toppra`
package) finds the fastest velocity profile along it under joint velocity and acceleration
limits, from rest to rest. The result is sampled into a Drake ``PiecewisePolynomial``
(cubic Hermite through positions and velocities), the form the controllers track. That
sampled trajectory is checked densely against the limits; TOPPRA only enforces them at its
grid points, so when a rate exceeds its limit by more than ``tolerance`` the limits are
tightened by the excess and the problem solved again.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass

import numpy as np
import toppra
import toppra.algorithm as toppra_algorithm
import toppra.constraint as toppra_constraint
from pydrake.trajectories import PiecewisePolynomial
from scipy.interpolate import BSpline

from planning.failures import PlanningFailure
from planning.robot_model import JointLimits

logging.getLogger("toppra").setLevel(logging.WARNING)


@dataclass(frozen=True)
class TimingConfig:
    """Path shaping, TOPPRA grid and the accepted excess over the limits."""

    control_spacing: float = 0.05  # rad (m for the base) between B-spline control points
    max_control_points: int = 80  # wider spacing on long paths, to bound TOPPRA's grid
    grid_per_knot: int = 4  # TOPPRA grid points per B-spline knot interval
    sample_dt: float = 0.01  # s between knots of the output PiecewisePolynomial
    tolerance: float = 0.01  # accepted relative excess over a limit (1 %)
    max_attempts: int = 5
    refinements: int = 2  # attempts that refine the grid before limits are tightened
    safety: float = 0.99  # tightened limits = limit / excess * safety


@dataclass
class TimedTrajectory:
    """A timed path: the trajectory and how well it keeps the limits."""

    trajectory: PiecewisePolynomial
    duration: float
    velocity_ratio: float  # max over joints and time of |qd| / limit
    acceleration_ratio: float  # max of |qdd| / limit
    attempts: int
    solve_seconds: float

    @property
    def limit_violation(self) -> float:
        """Largest relative excess over a velocity or acceleration limit (0 when within)."""
        return max(0.0, self.velocity_ratio - 1.0, self.acceleration_ratio - 1.0)


class _SplinePath(toppra.interpolator.AbstractGeometricPath):
    """A scipy B-spline as a toppra geometric path (position and two derivatives)."""

    def __init__(self, spline: BSpline):
        self._orders = [spline, spline.derivative(1), spline.derivative(2)]
        self._interval = np.array([spline.t[0], spline.t[-1]])
        self._dof = spline.c.shape[1]

    def __call__(self, path_positions, order: int = 0):
        return self._orders[order](path_positions)

    @property
    def dof(self) -> int:
        return self._dof

    @property
    def path_interval(self):
        return self._interval


def densify(waypoints: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline through ``waypoints`` with points at most ``spacing`` apart (max-norm)."""
    points = [waypoints[0]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        steps = max(1, int(np.ceil(np.max(np.abs(b - a)) / spacing)))
        for k in range(1, steps + 1):
            points.append(a + (b - a) * (k / steps))
    return np.array(points)


def bspline_path(waypoints: np.ndarray, spacing: float) -> BSpline:
    """A clamped cubic B-spline on the densified polyline, parametrised by its length."""
    control = densify(waypoints, spacing)
    while len(control) < 5:  # a cubic needs a few control points: subdivide once more
        control = densify(control, max(np.max(np.abs(np.diff(control, axis=0))) / 2, 1e-9))
    length = float(np.sum(np.linalg.norm(np.diff(control, axis=0), axis=1)))
    m = len(control)
    knots = np.concatenate([np.zeros(4), np.linspace(0.0, length, m - 2)[1:-1],
                            np.full(4, length)])
    return BSpline(knots, control, 3)


def _drop_repeats(waypoints: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    keep = [0]
    for k in range(1, len(waypoints)):
        if np.max(np.abs(waypoints[k] - waypoints[keep[-1]])) > eps:
            keep.append(k)
    return waypoints[keep]


def time_parametrize(waypoints: np.ndarray, limits: JointLimits,
                     config: TimingConfig = TimingConfig()) -> TimedTrajectory | PlanningFailure:
    """The fastest rest-to-rest trajectory along the path that keeps the limits.

    ``waypoints`` is (K, n) in the order of ``limits.names``. Returns a PlanningFailure
    ("timing") when TOPPRA finds no parametrisation or the limits cannot be met.
    """
    started = time.perf_counter()
    path = np.asarray(waypoints, dtype=float)
    if path.ndim != 2 or path.shape[1] != len(limits.names) or not np.all(np.isfinite(path)):
        return PlanningFailure("bad_input", f"waypoints of shape {path.shape} do not match "
                                            f"{len(limits.names)} joints, or are not finite")
    path = _drop_repeats(path)
    if len(path) == 1:  # nothing to move: hold the pose
        trajectory = PiecewisePolynomial.ZeroOrderHold([0.0, 1e-3], np.column_stack([path[0]] * 2))
        return TimedTrajectory(trajectory, 0.0, 0.0, 0.0, 0, time.perf_counter() - started)
    length = float(np.sum(np.max(np.abs(np.diff(path, axis=0)), axis=1)))
    spacing = max(config.control_spacing, length / config.max_control_points)
    spline = bspline_path(path, spacing)
    geometric = _SplinePath(spline)
    # TOPPRA keeps the limits at grid points only; the curvature of a rounded corner lives
    # between two knots, so the grid splits every knot interval (4 parts: about 3 % excess
    # between grid points, which the check below then removes).
    knots = np.unique(spline.t)
    fractions = np.arange(config.grid_per_knot) / config.grid_per_knot
    gridpoints = np.append((knots[:-1, None] + np.diff(knots)[:, None] * fractions).ravel(),
                           knots[-1])
    velocity, acceleration = limits.velocity.copy(), limits.acceleration.copy()
    best = None
    for attempt in range(1, config.max_attempts + 1):
        solution = _solve(geometric, gridpoints, velocity, acceleration, config.sample_dt)
        if solution is None:
            return PlanningFailure("timing", "TOPPRA found no feasible parametrisation "
                                             f"(attempt {attempt})")
        times, q, qd, stage_times = solution
        v_seg, a_seg = hermite_segment_ratios(times, q, qd, limits)
        v_ratio, a_ratio = float(v_seg.max()), float(a_seg.max())
        violation = max(0.0, v_ratio - 1.0, a_ratio - 1.0)
        if best is None or violation < best[0]:
            best = (violation, times, q, qd, v_ratio, a_ratio)
        if violation <= config.tolerance:
            break
        # First refine the grid where the limits were exceeded (TOPPRA only sees grid
        # points); when that no longer helps, tighten the limits by the excess.
        bad = np.maximum(v_seg, a_seg) > 1.0 + 0.5 * config.tolerance
        mid = 0.5 * (times[1:] + times[:-1])[bad]
        stages = np.unique(np.clip(np.searchsorted(stage_times, mid) - 1, 0,
                                   len(gridpoints) - 2))
        if attempt <= config.refinements and len(stages):
            gridpoints = _refine(gridpoints, stages)
            continue
        if v_ratio > 1.0:
            velocity = velocity / v_ratio * config.safety
        if a_ratio > 1.0:
            acceleration = acceleration / a_ratio * config.safety
    _, times, q, qd, v_ratio, a_ratio = best
    trajectory = PiecewisePolynomial.CubicHermite(times, q.T, qd.T)
    return TimedTrajectory(trajectory, float(times[-1]), v_ratio, a_ratio, attempt,
                           time.perf_counter() - started)


def _refine(gridpoints: np.ndarray, stages: np.ndarray, parts: int = 4) -> np.ndarray:
    """The grid with each listed stage (and its neighbours) split into ``parts``."""
    stages = np.unique(np.clip(np.concatenate([stages - 1, stages, stages + 1]), 0,
                               len(gridpoints) - 2))
    fractions = np.arange(1, parts) / parts
    extra = (gridpoints[stages, None] + np.diff(gridpoints)[stages, None] * fractions).ravel()
    return np.unique(np.concatenate([gridpoints, extra]))


def _solve(path: _SplinePath, gridpoints: np.ndarray, velocity: np.ndarray,
           acceleration: np.ndarray, dt: float) -> tuple[np.ndarray, ...] | None:
    """TOPPRA's solution sampled about every ``dt`` and at every grid stage boundary
    (where the path acceleration jumps): (times, q, qd, stage_times), or None."""
    constraints = [
        toppra_constraint.JointVelocityConstraint(np.column_stack([-velocity, velocity])),
        toppra_constraint.JointAccelerationConstraint(
            np.column_stack([-acceleration, acceleration]),
            discretization_scheme=toppra_constraint.DiscretizationType.Interpolation),
    ]
    algorithm = toppra_algorithm.TOPPRA(constraints, path, gridpoints=gridpoints,
                                        solver_wrapper="seidel",
                                        parametrizer="ParametrizeConstAccel")
    result = algorithm.compute_trajectory(0.0, 0.0)
    if result is None:
        return None
    sd = np.asarray(algorithm.problem_data.sd_vec, dtype=float)
    stage_times = np.concatenate([[0.0], np.cumsum(2.0 * np.diff(gridpoints)
                                                   / np.maximum(sd[1:] + sd[:-1], 1e-12))])
    duration = float(result.path_interval[1])
    uniform = np.linspace(0.0, duration, max(2, int(np.ceil(duration / dt))) + 1)
    times = np.unique(np.concatenate([uniform, np.clip(stage_times, 0.0, duration)]))
    times = times[np.concatenate([[True], np.diff(times) > 1e-6])]
    times[-1] = duration
    q = np.asarray(result(times))
    qd = np.asarray(result(times, 1))
    qd[0] = 0.0
    qd[-1] = 0.0
    return times, q, qd, stage_times


def hermite_segment_ratios(times: np.ndarray, q: np.ndarray, qd: np.ndarray,
                           limits: JointLimits) -> tuple[np.ndarray, np.ndarray]:
    """Per segment, the exact largest |qd| / v_max and |qdd| / a_max of the cubic Hermite
    through the samples (over all joints).

    On each segment the acceleration is linear (extremes at the ends) and the velocity
    quadratic (extreme at the ends or where the acceleration crosses zero).
    """
    h = np.diff(times)[:, None]
    dq = np.diff(q, axis=0)
    v0, v1 = qd[:-1], qd[1:]
    a0 = 6.0 * dq / h**2 - (4.0 * v0 + 2.0 * v1) / h
    a1 = -6.0 * dq / h**2 + (2.0 * v0 + 4.0 * v1) / h
    jerk = (a1 - a0) / h
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(np.abs(jerk) > 1e-12, -a0 / jerk, -1.0)
    inside = (tau > 0.0) & (tau < h)
    v_mid = np.where(inside, v0 + a0 * tau + 0.5 * jerk * tau**2, 0.0)
    v_max = np.maximum(np.maximum(np.abs(v0), np.abs(v1)), np.abs(v_mid))
    a_max = np.maximum(np.abs(a0), np.abs(a1))
    return (np.max(v_max / limits.velocity, axis=1), np.max(a_max / limits.acceleration, axis=1))


def concatenate(trajectories: list[PiecewisePolynomial]) -> PiecewisePolynomial:
    """Trajectories played one after the other (each starts where the last one ended)."""
    result = None
    offset = 0.0
    for trajectory in trajectories:
        shifted = trajectory.Clone()
        shifted.shiftRight(offset - trajectory.start_time())
        if result is None:
            result = shifted
        else:
            result.ConcatenateInTime(shifted)
        offset = result.end_time()
    return result
