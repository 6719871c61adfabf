"""The pose graph: keyframe poses of the base in SE(2), fused incrementally with GTSAM ISAM2.

Nodes are keyframes; factors are a prior on the first pose, wheel-odometry and KISS-ICP
relative poses between consecutive keyframes, and loop closures between a keyframe and an
earlier one. Loop closures carry a Cauchy M-estimator: a wrong loop that passed ICP
verification is a residual of many sigmas, which the kernel weights down to almost nothing
instead of bending the whole trajectory to fit it. ISAM2 relinearises as estimates move, so
the weights follow the current solution. The kernel's scale (``cauchy_scale`` sigmas) must
leave room for the drift a correct loop corrects: at scale 1 a true loop 5 sigmas off keeps
4 % of its weight, at scale 4 it keeps 40 %, while a false one 100 sigmas off keeps 0.2 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.mapping.se2 import between


@dataclass(frozen=True)
class Constraint:
    """One relative-pose factor: pose of node ``j`` in the frame of node ``i``."""

    kind: str  # "wheel", "icp" or "loop"
    i: int
    j: int
    delta: np.ndarray
    sigmas: np.ndarray  # x, y (metres), yaw (radians)
    robust: str  # "", "huber" or "cauchy"


def _pose2(pose: np.ndarray):
    import gtsam

    return gtsam.Pose2(float(pose[0]), float(pose[1]), float(pose[2]))


def whitened_error(constraint: Constraint, pose_i: np.ndarray, pose_j: np.ndarray) -> float:
    """How many sigmas the constraint is off at the given poses (Mahalanobis norm)."""
    residual = between(constraint.delta, between(pose_i, pose_j))
    return float(np.linalg.norm(residual / constraint.sigmas))


class PoseGraph:
    """Incremental SE(2) pose graph; keys are consecutive integers from 0."""

    def __init__(self, initial_pose: np.ndarray, prior_sigmas=(1e-4, 1e-4, 1e-4),
                 cauchy_scale: float = 4.0, huber_threshold: float = 3.0):
        import gtsam

        self._gtsam = gtsam
        params = gtsam.ISAM2Params()
        params.setRelinearizeThreshold(0.001)
        params.relinearizeSkip = 1
        self._isam = gtsam.ISAM2(params)
        self._new_factors = gtsam.NonlinearFactorGraph()
        self._new_values = gtsam.Values()
        self.cauchy_scale = cauchy_scale
        self.huber_threshold = huber_threshold
        self.constraints: list[Constraint] = []
        self._estimate: dict[int, np.ndarray] = {}
        self._new_factors.add(gtsam.PriorFactorPose2(
            0, _pose2(initial_pose), gtsam.noiseModel.Diagonal.Sigmas(np.asarray(prior_sigmas))))
        self._new_values.insert(0, _pose2(initial_pose))
        self._estimate[0] = np.asarray(initial_pose, dtype=float).copy()

    def __len__(self) -> int:
        return len(self._estimate)

    def add_node(self, key: int, guess: np.ndarray) -> None:
        if key in self._estimate:
            raise ValueError(f"node {key} exists")
        self._new_values.insert(key, _pose2(guess))
        self._estimate[key] = np.asarray(guess, dtype=float).copy()

    def add_constraint(self, constraint: Constraint) -> None:
        gtsam = self._gtsam
        for key in (constraint.i, constraint.j):
            if key not in self._estimate:
                raise KeyError(f"no node {key} in the pose graph")
        noise = gtsam.noiseModel.Diagonal.Sigmas(np.asarray(constraint.sigmas, dtype=float))
        if constraint.robust == "cauchy":
            noise = gtsam.noiseModel.Robust.Create(
                gtsam.noiseModel.mEstimator.Cauchy.Create(self.cauchy_scale), noise)
        elif constraint.robust == "huber":
            noise = gtsam.noiseModel.Robust.Create(
                gtsam.noiseModel.mEstimator.Huber.Create(self.huber_threshold), noise)
        self._new_factors.add(gtsam.BetweenFactorPose2(constraint.i, constraint.j,
                                                       _pose2(constraint.delta), noise))
        self.constraints.append(constraint)

    def optimize(self, extra_iterations: int = 0) -> None:
        """Fold in new nodes and factors (one ISAM2 step, plus extra relinearising steps)."""
        self._isam.update(self._new_factors, self._new_values)
        self._new_factors = self._gtsam.NonlinearFactorGraph()
        self._new_values = self._gtsam.Values()
        for _ in range(extra_iterations):
            self._isam.update()
        values = self._isam.calculateEstimate()
        for key in self._estimate:
            pose = values.atPose2(key)
            self._estimate[key] = np.array([pose.x(), pose.y(), pose.theta()])

    def pose(self, key: int) -> np.ndarray:
        return self._estimate[key].copy()

    def poses(self) -> np.ndarray:
        """All node poses (K x 3) in key order (the last optimised values)."""
        return np.array([self._estimate[k] for k in range(len(self._estimate))])

    def inlier(self, constraint: Constraint, sigmas: float = 3.0) -> bool:
        """Whether a constraint agrees with the current estimate within ``sigmas``."""
        return whitened_error(constraint, self._estimate[constraint.i],
                              self._estimate[constraint.j]) <= sigmas


def odometry_sigmas(delta: np.ndarray, base: tuple[float, float],
                    per_metre: tuple[float, float]) -> np.ndarray:
    """Sigmas of a relative-pose measurement that grow with its length and turn.

    ``base`` = (metres, radians) always present; ``per_metre`` = (fraction of the distance,
    radians per metre plus per radian turned).
    """
    distance = math.hypot(delta[0], delta[1])
    turn = abs(delta[2])
    xy = base[0] + per_metre[0] * (distance + 0.1 * turn)
    yaw = base[1] + per_metre[1] * (distance + turn)
    return np.array([xy, xy, yaw])
