"""Registration on synthetic clouds: ICP and KISS-ICP recover known motions."""

from __future__ import annotations

import math

import numpy as np

from perception.mapping import KissOdometry, KissSettings, RegistrationCloud, align
from perception.mapping.se2 import between, compose, from_transform, to_transform


def room_cloud(rng: np.random.Generator, spacing: float = 0.02) -> np.ndarray:
    """Points on a 4 x 3 m room's floor and 1.2 m walls and on three boxes (world, z up)."""
    def plane(origin, u, v, width, height):
        a, b = np.meshgrid(np.arange(0.0, width, spacing), np.arange(0.0, height, spacing))
        return np.asarray(origin) + a.reshape(-1, 1) * u + b.reshape(-1, 1) * v

    ex, ey, ez = np.eye(3)
    parts = [
        plane((-2, -1.5, 0), ex, ey, 4.0, 3.0),  # floor
        plane((-2, -1.5, 0), ex, ez, 4.0, 1.2), plane((-2, 1.5, 0), ex, ez, 4.0, 1.2),
        plane((-2, -1.5, 0), ey, ez, 3.0, 1.2), plane((2, -1.5, 0), ey, ez, 3.0, 1.2),
    ]
    for cx, cy, sx, sy, h in ((0.8, 0.5, 0.6, 0.4, 0.7), (-1.0, -0.6, 0.4, 0.8, 0.5),
                              (0.2, -0.9, 0.3, 0.3, 1.0)):
        x0, y0 = cx - sx / 2, cy - sy / 2
        parts += [plane((x0, y0, 0), ex, ez, sx, h), plane((x0, y0 + sy, 0), ex, ez, sx, h),
                  plane((x0, y0, 0), ey, ez, sy, h), plane((x0 + sx, y0, 0), ey, ez, sy, h),
                  plane((x0, y0, h), ex, ey, sx, sy)]
    cloud = np.concatenate(parts)
    return cloud + rng.normal(0.0, 0.002, cloud.shape)


def scan_from(world: np.ndarray, pose: np.ndarray, max_range: float = 3.5) -> np.ndarray:
    """The world points within range of a planar pose, in that pose's frame."""
    local = (world - [pose[0], pose[1], 0.0]) @ to_transform(pose)[:3, :3]
    return local[np.linalg.norm(local[:, :2], axis=1) < max_range]


def test_icp_recovers_a_known_transform() -> None:
    rng = np.random.default_rng(0)
    target_points = room_cloud(rng)
    truth = to_transform(np.array([0.06, -0.04, math.radians(4.0)]))
    source_points = (target_points - truth[:3, 3]) @ truth[:3, :3]  # target seen from `truth`
    source = RegistrationCloud.from_points(source_points, 0.05)
    target = RegistrationCloud.from_points(target_points, 0.05)
    result = align(source, target, np.eye(4))
    error = between(from_transform(truth), from_transform(result.transform))
    assert math.hypot(error[0], error[1]) < 0.003
    assert abs(math.degrees(error[2])) < 0.1
    assert result.fitness > 0.9 and result.rmse < 0.02


def test_kiss_icp_follows_a_known_path() -> None:
    rng = np.random.default_rng(1)
    world = room_cloud(rng, spacing=0.04)
    step = np.array([0.05, 0.0, math.radians(2.0)])  # 5 cm and 2 deg per scan
    wrong_prior = to_transform(step * np.array([0.7, 0.0, 0.6]))  # ICP must make up 30-40 %
    scans = 25
    for prior in (None, wrong_prior):  # constant velocity, and a poor odometry prior
        odometry = KissOdometry(KissSettings(voxel_size=0.05))
        pose = np.array([-1.0, 0.0, 0.2])
        for i in range(scans):
            estimate = odometry.register(scan_from(world, pose), None if i == 0 else prior)
            pose = compose(pose, step)
        truth = np.zeros(3)
        for _ in range(scans - 1):
            truth = compose(truth, step)
        error = between(truth, from_transform(estimate))
        assert math.hypot(error[0], error[1]) < 0.01, (prior is None, error)
        assert abs(math.degrees(error[2])) < 0.3, (prior is None, error)
