"""A depth-camera noise model: rendered depth is perfect, real depth is not.

Three effects of structured-light and time-of-flight cameras, applied to a rendered depth
image before mapping: axial noise that grows with the square of the range (Nguyen, Izadi &
Lovell 2012 measured sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 m for the Kinect), no return
where a surface is seen at a grazing angle, no return at depth discontinuities (object
edges, where real sensors mix foreground and background), and a few random dropouts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.pointcloud import CameraIntrinsics


@dataclass(frozen=True)
class DepthNoiseModel:
    """Parameters of :func:`apply_depth_noise`; defaults are the Kinect figures above."""

    sigma_base: float = 0.0012
    sigma_quadratic: float = 0.0019
    sigma_offset: float = 0.4
    grazing_angle_deg: float = 78.0
    edge_jump: float = 0.05
    dropout: float = 0.02

    def sigma(self, z: np.ndarray) -> np.ndarray:
        """Axial standard deviation (metres) at depth ``z``."""
        return self.sigma_base + self.sigma_quadratic * (np.asarray(z) - self.sigma_offset) ** 2


def _grazing(depth: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Cosine between each pixel's ray and its surface normal (from finite differences)."""
    h, w = depth.shape
    z = np.where(np.isfinite(depth), depth, np.nan)
    u = (np.arange(w) - intrinsics.cx) / intrinsics.fx
    v = (np.arange(h) - intrinsics.cy) / intrinsics.fy
    points = np.stack([u[None, :] * z, v[:, None] * z, z], axis=-1)
    du = np.zeros_like(points)
    dv = np.zeros_like(points)
    du[:, 1:-1] = points[:, 2:] - points[:, :-2]
    dv[1:-1, :] = points[2:, :] - points[:-2, :]
    normal = np.cross(du, dv)
    norm = np.linalg.norm(normal, axis=-1) * np.linalg.norm(points, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosine = np.abs(np.sum(normal * points, axis=-1)) / norm
    return np.nan_to_num(cosine, nan=1.0)


def _edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels with a 4-neighbour whose depth differs by more than ``jump`` times their own."""
    z = np.where(np.isfinite(depth), depth, 1e6)
    edge = np.zeros(depth.shape, dtype=bool)
    horizontal = np.abs(np.diff(z, axis=1)) > jump * np.minimum(z[:, 1:], z[:, :-1])
    vertical = np.abs(np.diff(z, axis=0)) > jump * np.minimum(z[1:, :], z[:-1, :])
    edge[:, 1:] |= horizontal
    edge[:, :-1] |= horizontal
    edge[1:, :] |= vertical
    edge[:-1, :] |= vertical
    return edge & np.isfinite(depth)


def apply_depth_noise(depth: np.ndarray, intrinsics: CameraIntrinsics, model: DepthNoiseModel,
                      rng: np.random.Generator) -> np.ndarray:
    """A noisy copy of ``depth`` (metres, inf = no return); dropped pixels become inf."""
    depth = np.asarray(depth, dtype=np.float32)
    valid = np.isfinite(depth) & (depth > 0)
    drop = ~valid
    if model.grazing_angle_deg < 90.0:
        drop |= _grazing(depth, intrinsics) < math.cos(math.radians(model.grazing_angle_deg))
    if model.edge_jump > 0:
        drop |= _edges(depth, model.edge_jump)
    if model.dropout > 0:
        drop |= rng.random(depth.shape) < model.dropout
    noisy = depth + rng.standard_normal(depth.shape).astype(np.float32) * model.sigma(
        np.where(valid, depth, 0.0)).astype(np.float32)
    noisy[drop] = np.inf
    return noisy
