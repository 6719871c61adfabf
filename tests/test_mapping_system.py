"""The mapper in the simulator: rendered depth deprojects exactly, the Drake system runs in a
diagram, and `afx map` maps a (short, or with -m slow the full) tour."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, ConstantVectorSource
from pydrake.systems.sensors import ImageDepth32F, ImageRgba8U
from typer.testing import CliRunner

from afx.main import app
from perception.pointcloud import depth_to_cloud, transform_points
from systems import load_scenario
from systems.cameras import CameraFrame, camera_intrinsics, reported_intrinsics
from systems.layout import resolve_layout
from systems.mapping import CameraMount, MappingSystem, slam_settings
from systems.station import build_station
from tests.conftest import REPO

TOUR = REPO / "scenarios" / "mapping_tour.yaml"
# The bare room, the robot still, and a second camera on the head looking backwards
# (and, like the head camera, 30 degrees down: 60 degrees in the tilted head frame).
EMPTY_ROOM = """{objects: [], sample_objects: [], room: {furniture: []},
  robot: {base_xy: [0.4, -0.3], base_yaw_deg: 30, motion: []},
  cameras: {rear: {name: rear, width: 160, height: 120, fps: 10.0, focal: !FovDegrees {y: 58.0},
    z_far: 8.0, X_PB: {base_frame: 'afx_base::head_camera_link',
                       rotation: !Rpy {deg: [-150.0, 0.0, 90.0]}}}}}"""


@pytest.fixture(scope="module")
def empty_room():
    """The tour's robot and camera in the bare room, and one captured frame."""
    scenario = load_scenario(TOUR, scenario_text=EMPTY_ROOM)
    frames: list[CameraFrame] = []
    station = build_station(scenario, resolve_layout(scenario, str(TOUR)), frame_sink=frames.append)
    simulator = Simulator(station.diagram)
    simulator.AdvanceTo(0.15)
    context = station.plant.GetMyContextFromRoot(simulator.get_context())
    X_WC = station.camera_pose("head", context).GetAsMatrix4()
    last = {frame.camera: frame for frame in frames}
    return scenario, station, last, X_WC


def test_rendered_intrinsics_deproject_the_room_exactly(empty_room) -> None:
    scenario, _, frames, X_WC = empty_room
    frame = frames["head"]
    errors = {}
    for name, intrinsics in (("rendered", camera_intrinsics(scenario.cameras["head"])),
                             ("reported", reported_intrinsics(scenario.cameras["head"]))):
        points = transform_points(X_WC, depth_to_cloud(frame.depth, intrinsics,
                                                       max_range=8.0).points)
        floor = np.abs(points[:, 2]) < 0.05
        east = np.abs(points[:, 0] - 3.0) < 0.05
        errors[name] = (np.median(np.abs(points[floor, 2])), np.median(np.abs(points[east, 0] - 3)))
    assert max(errors["rendered"]) < 2e-4, errors
    # The principal point Drake reports is half a pixel off what it renders.
    assert max(errors["reported"]) > 2e-3, errors


def _image(kind, array: np.ndarray):
    image = kind(array.shape[1], array.shape[0])
    image.mutable_data[:] = array.reshape(image.mutable_data.shape)
    return image


def test_mapping_system_in_a_diagram_holds_a_still_pose(empty_room) -> None:
    scenario, station, frames, _ = empty_room
    # The rear camera adds the view behind the robot.
    settings = dataclasses.replace(slam_settings(scenario, str(TOUR)), cameras=["head", "rear"])
    initial = np.array([0.4, -0.3, math.radians(30)])
    mounts = {name: CameraMount(station, name) for name in settings.cameras}
    system = MappingSystem(settings, scenario.cameras, mounts, initial,
                           occupancy_bounds=(-3.0, -2.5, 3.0, 2.5))
    builder = DiagramBuilder()
    builder.AddSystem(system)
    for name in settings.cameras:
        depth = builder.AddSystem(ConstantValueSource(AbstractValue.Make(
            _image(ImageDepth32F, frames[name].depth[..., None]))))
        color = builder.AddSystem(ConstantValueSource(AbstractValue.Make(
            _image(ImageRgba8U, frames[name].color))))
        builder.Connect(depth.get_output_port(), system.GetInputPort(f"{name}_depth"))
        builder.Connect(color.get_output_port(), system.GetInputPort(f"{name}_color"))
    base = builder.AddSystem(ConstantVectorSource(np.array([*initial, math.radians(30)])))
    builder.Connect(base.get_output_port(), system.GetInputPort("base_positions"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.95)
    context = system.GetMyContextFromRoot(simulator.get_context())
    assert len(system.mapper.frames) == 10
    pose = system.GetOutputPort("pose_estimate").Eval(context)
    assert np.allclose(pose[:2], initial[:2], atol=0.01) and abs(pose[2] - initial[2]) < 0.01
    grid = system.GetOutputPort("occupancy").Eval(context)
    assert grid.shape == (100, 120) and grid.occupied.sum() > 20 and grid.free.sum() > 500
    # The walls either camera sees are obstacles; the floor in front of the robot is free.
    assert grid.is_occupied(np.array([[2.98, 0.5]]))[0]  # east, ahead (head camera)
    assert grid.is_occupied(np.array([[-2.98, -1.8]]))[0]  # west, behind (rear camera)
    assert not grid.is_occupied(np.array([[1.5, 0.4]]))[0]


def test_afx_map_rejects_scenarios_it_cannot_map(tmp_path: Path) -> None:
    runner = CliRunner()
    smoke = runner.invoke(app, ["map", str(REPO / "scenarios" / "smoke.yaml"), "--out", str(tmp_path)])
    assert smoke.exit_code == 2 and "mapping: mapping a room needs" in smoke.output
    bad = runner.invoke(app, ["map", str(TOUR), "--out", str(tmp_path), "--scenario-text",
                              "{mapping: !SlamMapping {cameras: [hand]}}"])
    assert bad.exit_code == 2 and "mapping.cameras[0]: no camera named 'hand'" in bad.output
    bad = runner.invoke(app, ["map", str(TOUR), "--out", str(tmp_path), "--scenario-text",
                              "{mapping: !SlamMapping {obstacle_heights: [1.0, 0.5]}}"])
    assert bad.exit_code == 2 and "mapping.obstacle_heights" in bad.output


def _afx_map(out: Path, *extra: str) -> dict:
    result = subprocess.run(
        [sys.executable, "-m", "afx", "map", str(TOUR), "--out", str(out), "--quiet", *extra],
        capture_output=True, text=True, cwd=REPO, timeout=900,
    )
    assert result.returncode == 0, result.stderr
    return json.loads((out / "metrics.json").read_text())


def test_afx_map_short_tour_writes_the_run_directory(tmp_path: Path) -> None:
    metrics = _afx_map(tmp_path, "--scenario-text", "{simulation_duration: 6.0}")
    assert metrics["status"] == "ok" and metrics["frames"] == 61
    assert set(metrics["ate_rmse_m"]) == {"wheel_odometry", "kiss_icp", "fused", "fused_online"}
    assert set(metrics["rpe"]["fused"]) >= {"translation_rmse_m", "rotation_rmse_deg"}
    assert metrics["ate_rmse_m"]["fused"] < 0.03
    assert metrics["graph"]["keyframes"] > 5 and metrics["collision_frames"] == 0
    assert 0 < metrics["occupancy"]["iou_mean"] <= 1
    for name in ("map.ply", "occupancy.png", "occupancy.npz", "trajectories.npz",
                 "images/trajectories.png", "images/occupancy.png", "images/map_render.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert (tmp_path / "map.ply").read_bytes().startswith(b"ply")


@pytest.mark.slow
def test_afx_map_full_tour_meets_the_targets(tmp_path: Path) -> None:
    metrics = _afx_map(tmp_path)
    assert metrics["path_length_m"] > 20
    failed = {k: v for k, v in metrics["targets"].items() if not v["met"]}
    assert not failed, failed


def test_scenario_sensor_settings_reach_the_models() -> None:
    from perception.mapping import DepthNoiseModel, WheelOdometryModel
    from systems.scenario import DepthNoise, WheelOdometryNoise

    for config, model in ((DepthNoise, DepthNoiseModel), (WheelOdometryNoise, WheelOdometryModel)):
        names = {f.name for f in dataclasses.fields(config)} - {"enabled"}
        assert names == {f.name for f in dataclasses.fields(model)}
        assert {n: getattr(config(), n) for n in names} == dataclasses.asdict(model())
