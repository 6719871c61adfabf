"""Deprojection agrees with the renderer: a rendered plane lands where the scene has it."""

from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import Simulator

from perception.pointcloud import (
    CameraIntrinsics,
    PointCloud,
    depth_to_cloud,
    local_spreads,
    split_by_mask,
    transform_points,
    voxel_downsample,
)
from systems import load_scenario
from systems.cameras import CameraFrame, camera_intrinsics
from systems.layout import resolve_layout
from systems.station import build_station
from tests.conftest import REPO


def test_deprojection_of_a_synthetic_plane() -> None:
    k = CameraIntrinsics(40, 30, 50.0, 50.0, 19.5, 14.5)
    depth = np.full((30, 40), 2.0, dtype=np.float32)
    depth[0, 0] = np.inf
    cloud = depth_to_cloud(depth, k, max_range=3.0)
    assert len(cloud) == 40 * 30 - 1
    np.testing.assert_allclose(cloud.points[:, 2], 2.0)
    centre = cloud.points[(cloud.pixels[:, 0] == 14) & (cloud.pixels[:, 1] == 19)][0]
    np.testing.assert_allclose(centre, [-0.5 * 2 / 50, -0.5 * 2 / 50, 2.0])
    assert len(depth_to_cloud(depth, k, max_range=1.5)) == 0
    image = cloud.as_image(30, 40)  # the organised form: points back at their pixels
    assert image.shape == (30, 40, 3) and np.isnan(image[0, 0]).all()
    np.testing.assert_allclose(image[14, 19], centre)


def test_rendered_depth_deprojects_onto_the_table_top() -> None:
    """Points of the table's label, moved to the world, lie on the table top plane."""
    frames: list[CameraFrame] = []
    scenario = load_scenario(REPO / "scenarios" / "smoke.yaml")
    station = build_station(scenario, resolve_layout(scenario, "smoke"), frame_sink=frames.append)
    simulator = Simulator(station.diagram)
    simulator.AdvanceTo(0.01)
    frame = frames[0]
    cloud = depth_to_cloud(frame.depth, camera_intrinsics(scenario.cameras["head"]), rgb=frame.color)
    table_label = next(k for k, v in station.labels.items() if v.name == "table")
    table, rest = split_by_mask(cloud, frame.label == table_label)
    assert len(table) > 500 and len(rest) > 500
    context = station.plant.GetMyContextFromRoot(simulator.get_context())
    X_WC = station.camera_pose("head", context)
    points_W = transform_points(X_WC.GetAsMatrix4(), table.points)
    top = station.layout.piece("table").size[2]
    # The visible table is mostly its top face (the legs reach down to the floor).
    assert abs(np.median(points_W[:, 2]) - top) < 0.01
    assert points_W[:, 2].max() < top + 0.005


def test_voxel_downsample_keeps_one_point_per_voxel() -> None:
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 1, size=(20000, 3))
    colors = np.full((20000, 3), 200, dtype=np.uint8)
    down = voxel_downsample(PointCloud(points, colors), 0.1)
    assert 900 <= len(down) <= 1331
    assert np.all(down.colors == 200)


def test_local_spreads_tell_a_sheets_normal_and_a_rods_direction() -> None:
    rng = np.random.default_rng(0)
    tilt = np.radians(30.0)  # a sheet turned 30 degrees about x
    u, v = rng.uniform(-0.05, 0.05, (2, 2000))
    w = rng.uniform(-0.001, 0.001, 2000)
    normal = np.array([0.0, -np.sin(tilt), np.cos(tilt)])
    sheet = np.outer(u, [1.0, 0.0, 0.0]) + np.outer(v, [0.0, np.cos(tilt), np.sin(tilt)]) \
        + np.outer(w, normal)
    spreads, axes = local_spreads(sheet, 0.015)
    middle = np.linalg.norm(sheet[:, :2], axis=1) < 0.03
    assert np.all(spreads[middle, 1] > 5 * spreads[middle, 0])
    assert np.all(np.abs(axes[middle, :, 0] @ normal) > 0.99)
    t = rng.uniform(-0.1, 0.1, 1000)
    rod = np.outer(t, [0.0, 1.0, 0.0]) + rng.normal(0.0, 0.002, (1000, 3))
    spreads, axes = local_spreads(rod, 0.015)
    assert np.all(np.abs(axes[np.abs(t) < 0.08, :, 2] @ [0.0, 1.0, 0.0]) > 0.95)
