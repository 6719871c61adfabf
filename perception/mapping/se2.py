"""Planar poses (x, y, yaw) of the mobile base, and their link to 4x4 transforms.

The base drives on a flat floor, so its pose graph, wheel odometry and trajectory metrics
live in SE(2); clouds and cameras stay in 3D. A pose is a numpy array [x, y, yaw] (radians).
"""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """The same angle in [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b: pose b, given in the frame of pose a, expressed in a's parent frame."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1],
                     float(wrap_angle(a[2] + b[2]))])


def inverse(a: np.ndarray) -> np.ndarray:
    c, s = math.cos(a[2]), math.sin(a[2])
    return np.array([-c * a[0] - s * a[1], s * a[0] - c * a[1], float(wrap_angle(-a[2]))])


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a^-1 * b: pose b expressed in the frame of pose a (what odometry measures)."""
    return compose(inverse(a), b)


def to_transform(pose: np.ndarray, z: float = 0.0) -> np.ndarray:
    """The 4x4 transform of a planar pose (rotation about +z)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    X = np.eye(4)
    X[:2, :2] = [[c, -s], [s, c]]
    X[:3, 3] = [pose[0], pose[1], z]
    return X


def from_transform(X: np.ndarray) -> np.ndarray:
    """The planar part of a 4x4 transform: its translation in xy and its heading."""
    X = np.asarray(X)
    return np.array([X[0, 3], X[1, 3], math.atan2(X[1, 0], X[0, 0])])
