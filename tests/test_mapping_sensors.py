"""Sensor models and trajectory metrics: depth noise, depth smoothing, wheel odometry, ATE/RPE."""

from __future__ import annotations

import math

import numpy as np

from perception.mapping import (
    DepthNoiseModel,
    WheelOdometry,
    WheelOdometryModel,
    apply_depth_noise,
    ate_rmse,
    rpe,
    trajectory_metrics,
)
from perception.mapping.depth_filter import smooth_depth
from perception.mapping.se2 import between, compose, from_transform, inverse, to_transform
from perception.pointcloud import CameraIntrinsics

K = CameraIntrinsics(320, 240, 216.5, 216.5, 159.0, 119.0)


def wall(depth_m: float) -> np.ndarray:
    return np.full((K.height, K.width), depth_m, np.float32)


def test_depth_noise_grows_with_range_like_the_model() -> None:
    model = DepthNoiseModel(grazing_angle_deg=90.0, edge_jump=0.0, dropout=0.0)
    rng = np.random.default_rng(0)
    for z in (1.0, 4.0):
        noisy = apply_depth_noise(wall(z), K, model, rng)
        assert abs(float(np.mean(noisy)) - z) < 3e-4  # unbiased
        assert math.isclose(float(np.std(noisy)), float(model.sigma(z)), rel_tol=0.03)
    assert model.sigma(4.0) > 10 * model.sigma(1.0)


def test_depth_noise_drops_grazing_edges_and_random_pixels() -> None:
    model = DepthNoiseModel(sigma_base=0.0, sigma_quadratic=0.0, dropout=0.0)
    rng = np.random.default_rng(1)
    # A floor seen from 1 m up: rays near the horizon meet it at grazing angles.
    rows = np.arange(K.height) - K.cy
    with np.errstate(divide="ignore"):
        floor = np.where(rows > 0, 1.0 * K.fy / rows, np.inf)
    depth = np.repeat(floor[:, None], K.width, axis=1).astype(np.float32)
    noisy = apply_depth_noise(depth, K, model, rng)
    # Rows 21-99 lie 5-25 degrees below the horizon (no depth jumps above 5 % there).
    band = (rows > 20) & (rows < 100)
    incidence = np.degrees(np.arctan(K.fy / rows[band]))  # angle from the floor's normal
    lost = ~np.isfinite(noisy[band, K.width // 2])
    clear = np.abs(incidence - model.grazing_angle_deg) > 0.5
    assert lost.any() and not lost.all()
    assert np.array_equal(lost[clear], (incidence > model.grazing_angle_deg)[clear])
    # A box in front of a wall: pixels on both sides of its outline return nothing.
    scene = wall(3.0)
    scene[100:140, 150:200] = 1.5
    noisy = apply_depth_noise(scene, K, model, rng)
    assert not np.isfinite(noisy[120, 149]) and not np.isfinite(noisy[120, 150])
    assert np.isfinite(noisy[120, 170]) and np.isfinite(noisy[120, 100])
    dropped = apply_depth_noise(wall(2.0), K, DepthNoiseModel(dropout=0.1), rng)
    assert 0.08 < float(np.mean(~np.isfinite(dropped))) < 0.12


def test_smoothing_removes_noise_but_keeps_edges() -> None:
    rng = np.random.default_rng(2)
    scene = wall(3.0)
    scene[:, 160:] = 2.0
    noisy = scene + rng.normal(0.0, 0.02, scene.shape).astype(np.float32)
    smooth = smooth_depth(noisy, radius=2, tolerance=0.05)
    assert np.std(smooth[:, 10:150] - 3.0) < 0.3 * np.std(noisy[:, 10:150] - 3.0)
    assert np.allclose(smooth[:, 158], 3.0, atol=0.03) and np.allclose(smooth[:, 161], 2.0, atol=0.03)
    holes = scene.copy()
    holes[50, 50] = np.inf
    assert not np.isfinite(smooth_depth(holes)[50, 50])


def straight_then_turn(n: int = 200) -> np.ndarray:
    poses = [np.zeros(3)]
    for i in range(n):
        step = [0.01, 0.0, 0.0] if i < n // 2 else [0.005, 0.0, math.radians(0.9)]
        poses.append(compose(poses[-1], step))
    return np.array(poses)


def test_wheel_odometry_is_exact_without_noise_and_drifts_with_it() -> None:
    truth = straight_then_turn()
    perfect = WheelOdometry(WheelOdometryModel(0.0, 0.0, 0.0, 0.0, 0.0), truth[0],
                            np.random.default_rng(0))
    estimate = np.array([perfect.update(p) for p in truth[1:]])
    assert np.allclose(estimate, truth[1:], atol=1e-9)
    assert math.isclose(perfect.distance, 1.5, rel_tol=1e-6)
    # Pure heading drift: 2 deg per metre over the first (straight) metre.
    drifting = WheelOdometry(WheelOdometryModel(0.0, 0.0, 0.0, 0.0, 2.0), truth[0],
                             np.random.default_rng(0))
    for p in truth[1:101]:
        pose = drifting.update(p)
    assert math.isclose(math.degrees(pose[2]), 2.0, rel_tol=1e-3)
    noisy = WheelOdometry(WheelOdometryModel(), truth[0], np.random.default_rng(0))
    estimate = np.array([noisy.update(p) for p in truth[1:]])
    assert 0.002 < ate_rmse(estimate, truth[1:]) < 0.1


def test_trajectory_metrics_on_known_errors() -> None:
    truth = straight_then_turn()
    shifted = truth + [0.01, 0.0, 0.0]  # 1 cm off everywhere: ATE 1 cm, no relative error
    m = trajectory_metrics(shifted, truth)
    assert math.isclose(m["ate_rmse_m"], 0.01) and math.isclose(m["final_error_m"], 0.01)
    assert m["rpe"]["translation_rmse_m"] < 1e-9 and m["rpe"]["pairs"] > 0
    assert math.isclose(m["drift_percent"], 100 * 0.01 / 1.5, rel_tol=1e-6)
    # 1 % too long steps: the relative error over 0.5 m of travel is 5 mm.
    scaled = [truth[0]]
    for a, b in zip(truth[:-1], truth[1:]):
        step = between(a, b)
        scaled.append(compose(scaled[-1], step * [1.01, 1.01, 1.0]))
    r = rpe(np.array(scaled), truth, delta=0.5)
    assert math.isclose(r["translation_rmse_m"], 0.005, rel_tol=0.02)


def test_se2_round_trips() -> None:
    a, b = np.array([0.3, -0.2, 2.5]), np.array([-1.0, 0.4, -2.9])
    assert np.allclose(compose(a, between(a, b)), b)
    assert np.allclose(compose(a, inverse(a)), 0.0, atol=1e-12)
    assert np.allclose(from_transform(to_transform(a)), a)
