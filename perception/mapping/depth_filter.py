"""Edge-preserving smoothing of depth images before registration.

Depth noise is independent per pixel, so averaging neighbours that lie on the same surface
removes most of it; neighbours across a depth edge (more than ``tolerance`` times the
pixel's depth away) are left out so that edges stay sharp. This is the role of the
bilateral filter in KinectFusion (Newcombe et al. 2011), in its simplest form: ICP
against noisy points wanders, against smoothed ones it does not.
"""

from __future__ import annotations

import numpy as np


def smooth_depth(depth: np.ndarray, radius: int = 2, tolerance: float = 0.03) -> np.ndarray:
    """Mean of the valid pixels within ``radius`` whose depth is within ``tolerance`` (relative)."""
    depth = np.asarray(depth, dtype=np.float32)
    if radius <= 0:
        return depth.copy()
    valid = np.isfinite(depth) & (depth > 0)
    z = np.where(valid, depth, 0.0).astype(np.float32)
    h, w = z.shape
    pad = np.pad(z, radius)
    pad_valid = np.pad(valid, radius)
    total = np.zeros_like(z)
    count = np.zeros_like(z)
    limit = tolerance * z
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            neighbour = pad[radius + dy: radius + dy + h, radius + dx: radius + dx + w]
            ok = (pad_valid[radius + dy: radius + dy + h, radius + dx: radius + dx + w]
                  & (np.abs(neighbour - z) <= limit))
            total += np.where(ok, neighbour, 0.0)
            count += ok
    result = np.full_like(z, np.inf)
    result[valid] = total[valid] / count[valid]
    return result
