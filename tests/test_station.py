"""The station builds from every scenario, renders labelled frames, and the robot is controllable."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator

from systems import load_scenario
from systems.cameras import CameraFrame
from systems.layout import resolve_layout
from systems.run_directory import LABEL_EMPTY
from systems.station import build_station
from tests.conftest import REPO, SCENARIOS, tool_configuration

SMOKE = REPO / "scenarios" / "smoke.yaml"

# Tracking tolerance of the joint PD + gravity compensation after settling.
BASE_TOLERANCE_M = 0.005
ANGLE_TOLERANCE_RAD = 0.01


def _build(path: Path | None, text: str = "{}", sink=None):
    scenario = load_scenario(path, scenario_text=text)
    layout = resolve_layout(scenario, str(path))
    return scenario, build_station(scenario, layout, frame_sink=sink)


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_scenario_builds_and_steps(path: Path) -> None:
    scenario, station = _build(path)
    simulator = Simulator(station.diagram)
    simulator.AdvanceTo(0.02)
    assert station.plant.num_bodies() > 10
    assert len(station.object_instances) == len(station.layout.objects)
    for name in station.object_instances:
        assert station.labels[int(station.object_body(name).index())].name == name


def test_label_images_map_back_to_visible_objects() -> None:
    frames: list[CameraFrame] = []
    scenario, station = _build(SMOKE, "{simulation_duration: 0.1}", frames.append)
    Simulator(station.diagram).AdvanceTo(0.05)
    assert frames, "the head camera captured no frame"
    frame = frames[0]
    assert frame.color.shape == (240, 320, 4) and frame.depth.shape == (240, 320)
    ids = set(np.unique(frame.label).tolist()) - {LABEL_EMPTY}
    seen = {station.labels[i].name for i in ids if station.labels[i].kind == "object"}
    assert seen == {o.name for o in station.layout.objects}
    for label_id in ids:
        info = station.labels[label_id]
        if info.kind == "object":
            placed = next(o for o in station.layout.objects if o.name == info.name)
            assert (info.category, info.variant) == (placed.category, placed.variant)
            # Depth where the object is seen is close to the camera-object distance.
            depth = frame.depth[frame.label == label_id]
            assert np.all(np.isfinite(depth)) and 0.5 < float(np.median(depth)) < 2.5


def _positions(station, simulator, instance) -> np.ndarray:
    context = station.plant.GetMyContextFromRoot(simulator.get_context())
    return station.plant.GetPositions(context, instance)


def test_robot_tracks_commanded_base_and_arm_pose() -> None:
    arm = [0.4, 0.3, -0.2, -1.4, 0.3, 1.2, -0.5]
    text = (
        "{simulation_duration: 3.5, objects: [], cameras: {}, robot: {motion: ["
        f"{{time: 2.0, base: [0.3, -0.2, 25.0], arm: {arm}, head_tilt_deg: 45, gripper_width: 0.04}}"
        "]}}"
    )
    scenario, station = _build(SMOKE, text)
    simulator = Simulator(station.diagram)
    simulator.AdvanceTo(3.5)
    base = _positions(station, simulator, station.robot.base)
    np.testing.assert_allclose(base[:2], [0.3, -0.2], atol=BASE_TOLERANCE_M)
    np.testing.assert_allclose(base[2:], [math.radians(25), math.radians(45)],
                               atol=ANGLE_TOLERANCE_RAD)
    q = _positions(station, simulator, station.robot.arm)
    np.testing.assert_allclose(q[:7], arm, atol=ANGLE_TOLERANCE_RAD)
    np.testing.assert_allclose(q[7:], [0.02, 0.02], atol=0.002)


def test_the_base_turns_on_past_five_full_turns() -> None:
    # The executor's yaw is not wrapped: looking round eight times at 45 degrees adds a full
    # turn each time, and a +-10 pi joint limit once stopped a long episode from turning.
    text = ("{simulation_duration: 3.0, objects: [], cameras: {}, robot: {base_yaw_deg: 1780, "
            "motion: [{time: 2.0, base: [-0.6, -0.4, 1900.0]}]}}")
    scenario, station = _build(SMOKE, text)
    simulator = Simulator(station.diagram)
    simulator.AdvanceTo(3.0)
    base = _positions(station, simulator, station.robot.base)
    np.testing.assert_allclose(base[2], math.radians(1900.0), atol=ANGLE_TOLERANCE_RAD)


def test_gripper_closes_on_a_box_and_holds_it_while_lifting() -> None:
    """Fixed-base arm on a table; a box in front of it is grasped from above and lifted."""
    base = (
        "{objects: [{name: target, category: box, variant: 3, seed: 3, surface: table,"
        " xy: [0.1, 0.0]}], room: {furniture: [{name: table, kind: table,"
        " xy: [0.0, 0.0]}]}, robot: {model: fixed, mount_on: table, base_xy: [-0.45, 0.0]}}"
    )
    scenario, station = _build(None, base)
    box = next(o for o in station.layout.objects if o.name == "target")
    # Variant 3 is a tall, narrow box (0.19 x 0.07 x 0.27 m). Gripper pointing down (tcp
    # z = -world z), closing along world y, the box's short side, 3 cm below its top; the
    # extra half turn keeps joint 7 near zero instead of at its limit.
    R_WG = RotationMatrix.MakeXRotation(math.pi) @ RotationMatrix.MakeZRotation(math.pi)
    center = np.array([box.xyz[0], box.xyz[1], box.xyz[2] + box.height - 0.03])
    seed = np.array([0.0, 0.5, 0.0, -1.5, 0.0, 1.2, 0.0])  # arm reaching forward
    q_pre = tool_configuration(station, RigidTransform(R_WG, center + [0, 0, 0.10]), seed)
    q_grasp = tool_configuration(station, RigidTransform(R_WG, center), q_pre)
    motion = (
        f"{{time: 1.5, arm: {q_pre.tolist()}, gripper_width: 0.11}},"
        f"{{time: 2.5, arm: {q_grasp.tolist()}}},"
        "{time: 3.2, gripper_width: 0.0},"
        f"{{time: 4.5, arm: {q_pre.tolist()}}}"
    )
    text = base[:-2] + f", motion: [{motion}]}}, simulation_duration: 5.5}}"
    scenario, station = _build(None, text)
    simulator = Simulator(station.diagram)
    body = station.object_body("target")
    context = station.plant.GetMyContextFromRoot(simulator.get_context())
    simulator.AdvanceTo(3.2)
    z_before = station.plant.EvalBodyPoseInWorld(context, body).translation()[2]
    simulator.AdvanceTo(5.5)
    z_after = station.plant.EvalBodyPoseInWorld(context, body).translation()[2]
    fingers = _positions(station, simulator, station.robot.arm)[7:]
    assert z_after - z_before > 0.09, f"box rose {z_after - z_before:.3f} m only"
    # Held, not crushed: the fingers stop at the box's width, not at zero.
    assert fingers.sum() > 0.01


def test_finger_pads_meet_objects_with_hydroelastic_patches() -> None:
    """Pads compliant, object hulls rigid, the plant on hydroelastic-with-fallback: a pad
    then presses a patch (torsional friction, several points) into what it holds instead of
    one point per pad, about which a held spoon or mug pivots out."""
    scenario, station = _build(None, "{objects: [{name: target, category: spoon, surface: floor,"
                                     " xy: [1.0, 0.0]}]}")
    assert station.plant.get_contact_model().name == "kHydroelasticWithFallback"
    inspector = station.scene_graph.model_inspector()

    def compliance(body) -> set:
        kinds = set()
        for geometry in station.plant.GetCollisionGeometriesForBody(body):
            props = inspector.GetProximityProperties(geometry)
            if props.HasProperty("hydroelastic", "compliance_type"):
                # (the type's value has no Python binding; a compliant one has a modulus)
                kinds.add("compliant" if props.HasProperty("hydroelastic", "hydroelastic_modulus")
                          else "rigid")
            else:
                kinds.add(None)  # point contact only (the object's support feet)
        return kinds

    for finger in ("finger_left", "finger_right"):
        assert compliance(station.plant.GetBodyByName(finger, station.robot.arm)) == {"compliant"}
    assert compliance(station.object_body("target")) == {"rigid", None}  # hull, feet


def test_tabletop_grasp_scenario_lifts_its_box() -> None:
    """The shipped fixed-arm demo still grasps: its stored joint knots match the robot."""
    path = REPO / "scenarios" / "tabletop_grasp.yaml"
    scenario, station = _build(path, "{cameras: {side: {fps: 0.5}}}")
    simulator = Simulator(station.diagram)
    context = station.plant.GetMyContextFromRoot(simulator.get_context())
    body = station.object_body("target")
    z_start = station.plant.EvalBodyPoseInWorld(context, body).translation()[2]
    simulator.AdvanceTo(scenario.simulation_duration)
    z_end = station.plant.EvalBodyPoseInWorld(context, body).translation()[2]
    assert z_end - z_start > 0.08
