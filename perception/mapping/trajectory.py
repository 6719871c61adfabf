"""Trajectory errors against ground truth: ATE, RPE and drift (Sturm et al. 2012, TUM RGB-D).

Estimates here start from the robot's known initial pose, so errors are measured in the
world frame as they are, without the best-fit alignment the TUM benchmark applies to
trajectories that start in an arbitrary frame (alignment would only lower the numbers).
Trajectories are (N x 3) arrays of planar poses [x, y, yaw] sampled at the same instants.
"""

from __future__ import annotations

import math

import numpy as np

from perception.mapping.se2 import between, wrap_angle


def _check(estimate: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    estimate, truth = np.asarray(estimate, float), np.asarray(truth, float)
    if estimate.shape != truth.shape or estimate.ndim != 2 or estimate.shape[1] != 3:
        raise ValueError(f"trajectories must both be N x 3, got {estimate.shape} and {truth.shape}")
    return estimate, truth


def position_errors(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    estimate, truth = _check(estimate, truth)
    return np.hypot(*(estimate[:, :2] - truth[:, :2]).T)


def ate_rmse(estimate: np.ndarray, truth: np.ndarray) -> float:
    """Absolute trajectory error: RMS of the position errors, metres."""
    return float(np.sqrt(np.mean(position_errors(estimate, truth) ** 2)))


def path_length(truth: np.ndarray) -> float:
    truth = np.asarray(truth)
    return float(np.sum(np.hypot(*np.diff(truth[:, :2], axis=0).T)))


def rpe(estimate: np.ndarray, truth: np.ndarray, delta: float = 1.0) -> dict[str, float]:
    """Relative pose error over every pair of poses ``delta`` metres of travel apart.

    The error of the estimated motion between the pair against the true motion: RMS of its
    translation (metres) and rotation (degrees), the local drift that ATE hides.
    """
    estimate, truth = _check(estimate, truth)
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(truth[:, :2], axis=0).T))])
    ends = np.searchsorted(travelled, travelled + delta)
    pairs = [(i, j) for i, j in enumerate(ends) if j < len(truth)]
    if not pairs:
        return {"delta_m": delta, "pairs": 0, "translation_rmse_m": math.nan,
                "rotation_rmse_deg": math.nan}
    trans, rot = [], []
    for i, j in pairs:
        error = between(between(truth[i], truth[j]), between(estimate[i], estimate[j]))
        trans.append(math.hypot(error[0], error[1]))
        rot.append(abs(float(wrap_angle(error[2]))))
    return {
        "delta_m": delta, "pairs": len(pairs),
        "translation_rmse_m": float(np.sqrt(np.mean(np.square(trans)))),
        "rotation_rmse_deg": math.degrees(float(np.sqrt(np.mean(np.square(rot))))),
    }


def trajectory_metrics(estimate: np.ndarray, truth: np.ndarray,
                       rpe_delta: float = 1.0) -> dict[str, float | dict]:
    """ATE, RPE, final error and drift (final error as a percentage of the path length)."""
    errors = position_errors(estimate, truth)
    length = path_length(truth)
    yaw = np.abs(wrap_angle(np.asarray(estimate)[:, 2] - np.asarray(truth)[:, 2]))
    return {
        "ate_rmse_m": ate_rmse(estimate, truth),
        "ate_max_m": float(errors.max()),
        "yaw_rmse_deg": math.degrees(float(np.sqrt(np.mean(yaw ** 2)))),
        "final_error_m": float(errors[-1]),
        "drift_percent": float(100.0 * errors[-1] / length) if length > 0 else math.nan,
        "rpe": rpe(estimate, truth, rpe_delta),
    }
