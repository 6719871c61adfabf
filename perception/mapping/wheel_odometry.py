"""Simulated wheel odometry: the base's true motion, measured with noise and slow drift.

Real wheel odometry integrates encoder increments, so its error grows with distance: random
slip (a random walk, variance proportional to the distance travelled and the angle turned)
and systematic errors that do not average out (a wrong wheel radius scales distances, a
wrong track width scales turns, and uneven wear bends the path: heading drift per metre).
The systematic part is what the pose graph has to correct.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.mapping.se2 import between, compose


@dataclass(frozen=True)
class WheelOdometryModel:
    """Noise and drift of :class:`WheelOdometry`; zeros give perfect odometry."""

    translation_sigma: float = 0.004  # metres per sqrt(metre travelled)
    rotation_sigma_deg: float = 0.4  # degrees per sqrt(radian turned)
    scale_error: float = 0.015  # fractional error of distances
    rotation_scale_error: float = -0.01  # fractional error of turns
    heading_drift_deg_per_m: float = 0.3


class WheelOdometry:
    """Integrates noisy increments of a sequence of true base poses [x, y, yaw]."""

    def __init__(self, model: WheelOdometryModel, initial_pose: np.ndarray,
                 rng: np.random.Generator):
        self.model = model
        self._rng = rng
        self._last_true = np.asarray(initial_pose, dtype=float).copy()
        self.pose = self._last_true.copy()
        self.distance = 0.0

    def update(self, true_pose: np.ndarray) -> np.ndarray:
        """Advance to the base's new true pose; returns the odometry's pose estimate."""
        true_pose = np.asarray(true_pose, dtype=float)
        step = between(self._last_true, true_pose)
        self._last_true = true_pose.copy()
        distance = math.hypot(step[0], step[1])
        self.distance += distance
        m = self.model
        noise = self._rng.standard_normal(3)
        measured = np.array([
            (1.0 + m.scale_error) * step[0] + m.translation_sigma * math.sqrt(distance) * noise[0],
            (1.0 + m.scale_error) * step[1] + m.translation_sigma * math.sqrt(distance) * noise[1],
            (1.0 + m.rotation_scale_error) * step[2]
            + math.radians(m.heading_drift_deg_per_m) * distance
            + math.radians(m.rotation_sigma_deg) * math.sqrt(abs(step[2])) * noise[2],
        ])
        self.pose = compose(self.pose, measured)
        return self.pose.copy()
