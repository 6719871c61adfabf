"""The task executor's pieces: settable commands, attach mode, place and success checks,
typed failures recorded in the run directory, bad input. The end-to-end pick-and-place run
is marked slow."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator

from planning.grasp import Grasp
from planning.obstacles import ObstacleBox
from systems import ScenarioError, load_scenario
from systems.commands import RobotCommandSource, hold, ramp
from systems.episode import run_episode
from systems.executor import (Candidate, _nearest, _spare_first, _tried_before, lifted_and_held,
                              over_surface)
from systems.furniture import Surface
from systems.grasp_modes import attach, deactivate_all, release
from systems.layout import resolve_layout
from systems.manipulation import lever_arm, pad_overlap, rank_for_holding, without_held_object
from systems.robot import RobotHandles
from systems.scene_geometry import inside_region, surface_under, top_box
from systems.station import build_station
from tests.conftest import tool_configuration

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
DRINK = SCENARIOS / "drink_water.yaml"


# ----------------------------------------------------------------------------- commands
def _mobile_source() -> tuple[RobotCommandSource, RobotHandles]:
    scenario = load_scenario(SCENARIOS / "smoke.yaml")
    station = build_station(scenario, resolve_layout(scenario, "smoke"))
    return station.commands, station.robot, station


def test_command_source_follows_a_set_trajectory_then_holds():
    source, handles, station = _mobile_source()
    context = station.diagram.CreateDefaultContext()
    own = source.GetMyMutableContextFromRoot(context)
    source.set(own, base=ramp([0.0, 0.0, 0.0], [1.0, 0.5, 0.3], 1.0, 2.0),
               gripper=hold([0.04]))
    base_port = source.ports[handles.base]
    arm_port = source.ports[handles.arm]
    context.SetTime(2.0)  # midway: moving
    mid = base_port.Eval(own)
    assert 0.2 < mid[0] < 0.8 and mid[4] > 0.0  # x between, x velocity positive
    context.SetTime(5.0)  # after the end: the end value, at rest
    end = base_port.Eval(own)
    np.testing.assert_allclose(end[:3], [1.0, 0.5, 0.3], atol=1e-9)
    np.testing.assert_allclose(end[4:], 0.0, atol=1e-12)
    arm = arm_port.Eval(own)
    np.testing.assert_allclose(arm[7:9], [0.02, 0.02])  # the width split over two fingers
    assert source.commanded(own, "base")[0] == pytest.approx(1.0)


def test_command_source_rejects_unknown_groups_and_wrong_sizes():
    source, _, station = _mobile_source()
    own = source.GetMyMutableContextFromRoot(station.diagram.CreateDefaultContext())
    with pytest.raises(KeyError, match="unknown command group"):
        source.set(own, wheels=hold([0.0]))
    with pytest.raises(ValueError, match="needs 7 rows"):
        source.set(own, arm=hold([0.0, 0.0]))


# ----------------------------------------------------------------------------- attach mode
def test_attach_mode_fixes_the_object_to_the_palm_and_release_lets_go():
    scenario = load_scenario(DRINK, scenario_text="{executor: {grasp_mode: attach}}")
    station = build_station(scenario, resolve_layout(scenario, str(DRINK)))
    assert station.attachment is not None and len(station.attachment.ids) == 6
    simulator = Simulator(station.diagram)
    simulator.Initialize()
    plant = station.plant
    pc = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    deactivate_all(plant, pc, station.attachment)
    body = station.object_body("glass_1")
    palm = station.attachment.palm
    before = body.EvalPoseInWorld(pc).translation().copy()
    attach(plant, pc, station.attachment, body, "glass_1")
    commands = station.commands
    own = commands.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    q0 = commands.commanded(own, "arm")
    commands.set(own, arm=ramp(q0, q0 + [0.0, -0.3, 0.0, 0.3, 0.0, 0.0, 0.0], 0.0, 1.0))
    simulator.AdvanceTo(1.5)  # the arm moves; the glass goes with the palm
    moved = body.EvalPoseInWorld(pc).translation()
    assert np.linalg.norm(moved - before) > 0.02  # dragged along from a metre away
    X_PO_held = palm.EvalPoseInWorld(pc).inverse() @ body.EvalPoseInWorld(pc)
    release(plant, pc, station.attachment)
    assert station.attachment.attached == ""
    simulator.AdvanceTo(2.0)  # settle where it was let go
    resting = body.EvalPoseInWorld(pc).translation().copy()
    commands.set(own, arm=ramp(commands.commanded(own, "arm"), q0, 2.0, 1.0))
    simulator.AdvanceTo(3.5)  # the arm goes back; the glass no longer follows
    assert np.linalg.norm(body.EvalPoseInWorld(pc).translation() - resting) < 0.01
    X_PO_free = palm.EvalPoseInWorld(pc).inverse() @ body.EvalPoseInWorld(pc)
    assert np.linalg.norm(X_PO_free.translation() - X_PO_held.translation()) > 0.02


# ----------------------------------------------------------------------------- checks
def _grasp_from_above(z: float, width: float) -> Grasp:
    R = RotationMatrix.MakeXRotation(math.pi)  # tool z pointing down
    return Grasp(RigidTransform(R, [0.0, 0.0, z]), width, width + 0.02, 1.0,
                 np.zeros((2, 3)), 1.0)


def test_deep_grasps_rank_before_rim_grasps():
    rng = np.random.default_rng(0)
    # a 6 cm wide, 10 cm tall block standing on z = 0
    points = np.column_stack([rng.uniform(-0.03, 0.03, 4000), rng.uniform(-0.03, 0.03, 4000),
                              rng.uniform(0.0, 0.10, 4000)])
    rim = _grasp_from_above(0.115, 0.06)  # pads reach 1.5 cm down the side
    deep = _grasp_from_above(0.06, 0.06)
    assert pad_overlap(rim, points) < 0.03 < pad_overlap(deep, points)
    assert rank_for_holding([rim, deep], points) == [deep, rim]
    assert pad_overlap(_grasp_from_above(0.5, 0.06), points) == 0.0  # nothing between


def test_on_a_flat_object_the_deepest_of_the_shallow_grasps_comes_first():
    """A spoon-like strip 6 mm thick: no grasp reaches 3 cm down it, and the pads' last
    millimetres on its body decide whether friction holds it."""
    rng = np.random.default_rng(1)
    points = np.column_stack([rng.uniform(-0.08, 0.08, 3000), rng.uniform(-0.01, 0.01, 3000),
                              rng.uniform(0.0, 0.006, 3000)])
    # fingertips (2 cm beyond the tool frame) 4.5, 2 and 0.5 mm above the strip's bottom
    high, middle, low = (_grasp_from_above(z, 0.02) for z in (0.0245, 0.022, 0.0205))
    assert pad_overlap(high, points) < pad_overlap(middle, points) < pad_overlap(low, points)
    assert rank_for_holding([high, middle, low], points) == [low, middle, high]


def test_on_a_flat_object_a_central_grasp_beats_a_slightly_deeper_one_near_its_end():
    """A phone-like slab 8 mm thick: pinched across its width near one end, gravity turns
    it about the pads with a 6 cm lever; a central pinch 1 mm shallower holds it."""
    rng = np.random.default_rng(2)
    points = np.column_stack([rng.uniform(-0.075, 0.075, 4000), rng.uniform(-0.035, 0.035, 4000),
                              rng.uniform(0.0, 0.008, 4000)])
    end = _grasp_from_above(0.0215, 0.07)  # pads 6.5 mm down the slab ...
    end.pose = RigidTransform(end.pose.rotation(), [0.06, 0.0, 0.0215])  # ... 6 cm off centre
    central = _grasp_from_above(0.0225, 0.07)  # 5.5 mm down, on the centre
    assert pad_overlap(central, points) < pad_overlap(end, points) < 0.03
    assert lever_arm(end, points) == pytest.approx(0.06, abs=0.003)
    assert lever_arm(central, points) < 0.003
    assert rank_for_holding([end, central], points) == [central, end]
    # along the closing axis the offset is no lever: the pads' line passes the centroid
    across = _grasp_from_above(0.0215, 0.07)
    across.pose = RigidTransform(across.pose.rotation(), [0.0, 0.02, 0.0215])
    assert lever_arm(across, points) < 0.003


def test_a_grasp_that_slipped_is_not_tried_again_but_its_neighbours_are():
    """Planning again from the same view returns the same best grasp: the retry skips it
    (same tool point relative to the object, same approach) and takes the next."""
    target = np.array([1.0, 2.0, 0.8])
    slipped = _grasp_from_above(0.9, 0.006)  # a rim grasp 10 cm above the object's centroid
    slipped.pose.set_translation(target + [0.03, 0.0, 0.1])
    failed = [(slipped.pose.translation() - target, slipped.approach)]
    assert _tried_before(slipped, target, failed)
    moved = target + [0.005, -0.004, 0.0]  # the object nudged by the failed attempt
    again = _grasp_from_above(0.0, 0.006)
    again.pose.set_translation(moved + [0.03, 0.0, 0.1])
    assert _tried_before(again, moved, failed)
    across = _grasp_from_above(0.0, 0.07)  # the body, from above its centre
    across.pose.set_translation(target + [0.0, 0.0, 0.05])
    assert not _tried_before(across, target, failed)
    side = Grasp(RigidTransform(RotationMatrix.MakeYRotation(math.pi / 2), slipped.pose.translation()),
                 0.006, 0.026, 1.0, np.zeros((2, 3)), 1.0)  # same point, from the side
    assert not _tried_before(side, target, failed)
    assert not _tried_before(slipped, target, [])


def test_an_object_lifted_by_its_top_far_from_its_origin_counts_as_held():
    """build_workspace seed 8 lifted a taper candle 12 cm by the top of its wax: its origin
    (the holder's foot) stayed 0.27 m from the tool, and a fixed 0.25 m bound failed it."""
    assert lifted_and_held(0.118, 0.118, closed_at=0.268, after_hold=0.273, lift_check=0.1)
    assert lifted_and_held(0.118, 0.117, closed_at=0.02, after_hold=0.05, lift_check=0.1)
    # flung up and away, or left behind on the way up
    assert not lifted_and_held(0.15, 0.12, closed_at=0.02, after_hold=0.4, lift_check=0.1)
    assert not lifted_and_held(0.118, 0.0, closed_at=0.268, after_hold=0.3, lift_check=0.1)
    assert not lifted_and_held(0.05, 0.05, closed_at=0.02, after_hold=0.02, lift_check=0.1)


@pytest.mark.slow
def test_a_thin_phone_pinched_at_its_edges_rides_a_long_smooth_swing():
    """The compact phone (7.6 mm thick, 0.15 kg) pinched across its width 2.5 mm above the
    table, lifted and swung smoothly for 14 s (about 0.3 m/s2 at the tool, a carry's
    accelerations): with the executor's squeeze for low objects it is still held and has
    turned round the pads by under 10 degrees. With the 30 N squeeze kept for taller
    objects it turned 19 degrees in 11 s and dropped out at 12 s."""
    from systems.executor import grip_squeeze
    from systems.layout import placed_spec

    base = ("{objects: [{name: target, category: phone, variant: 2, seed: 1, surface: table,"
            " xy: [0.1, 0.0]}], room: {furniture: [{name: table, kind: table, xy: [0.0, 0.0]}]},"
            " robot: {model: fixed, mount_on: table, base_xy: [-0.45, 0.0]}}")
    scenario = load_scenario(None, scenario_text=base)
    station = build_station(scenario, resolve_layout(scenario, "phone"))
    phone = next(o for o in station.layout.objects if o.name == "target")
    _, width, height = placed_spec(phone).combined_mesh().extents
    # pointing down, closing along world y (the phone's width at yaw 0), fingertips (2 cm
    # beyond the tool frame) 2.5 mm above the table
    R_WG = RotationMatrix.MakeZRotation(phone.yaw) @ RotationMatrix.MakeXRotation(math.pi) \
        @ RotationMatrix.MakeZRotation(math.pi)
    tool = np.array([phone.xyz[0], phone.xyz[1], phone.xyz[2] + 0.0225])
    q_ready = np.array([0.0, 0.5, 0.0, -1.5, 0.0, 1.2, 0.0])
    tight = (3e-4, 0.005)  # m, rad: 3 mm off, the pads close on the phone's upper bevel only
    q_above = tool_configuration(station, RigidTransform(R_WG, tool + [0, 0, 0.10]), q_ready,
                                 *tight)
    q_grasp = tool_configuration(station, RigidTransform(R_WG, tool), q_above, *tight)
    q_up = tool_configuration(station, RigidTransform(R_WG, tool + [0, 0, 0.15]), q_above, *tight)
    closed = max(0.0, width - 2 * grip_squeeze(height))
    knots = [f"{{time: 1.5, arm: {q_above.tolist()}, gripper_width: {width + 0.02}}}",
             f"{{time: 2.7, arm: {q_grasp.tolist()}}}", f"{{time: 3.2, gripper_width: {closed}}}",
             f"{{time: 3.7, arm: {q_grasp.tolist()}}}", f"{{time: 5.0, arm: {q_up.tolist()}}}"]
    swing = 14.0
    for tau in np.arange(0.1, swing + 1e-6, 0.1):  # shoulder yaw and pitch, sinusoids
        q = q_up.copy()
        q[0] += 0.2 * math.sin(2 * math.pi * tau / 4.0)
        q[1] += 0.06 * math.sin(2 * math.pi * tau / 3.0)
        knots.append(f"{{time: {5.0 + tau:.2f}, arm: {q.tolist()}}}")
    end = 5.0 + swing
    scenario = load_scenario(None, scenario_text=base[:-2] + f", motion: [{', '.join(knots)}]}},"
                                                             f" simulation_duration: {end}}}")
    station = build_station(scenario, resolve_layout(scenario, "phone"))
    simulator = Simulator(station.diagram)
    simulator.AdvanceTo(end)
    plant = station.plant
    context = plant.GetMyContextFromRoot(simulator.get_context())
    X_WO = plant.EvalBodyPoseInWorld(context, station.object_body("target"))
    X_GO = plant.GetFrameByName("gripper_tcp", station.robot.arm).CalcPoseInWorld(context) \
        .inverse() @ X_WO
    assert X_WO.translation()[2] - phone.xyz[2] > 0.1, "the phone dropped"
    # turned round the pads: the phone's up axis against the tool's -z (pointing up)
    tilt = math.degrees(math.acos(np.clip(-X_GO.rotation().matrix()[2, 2], -1.0, 1.0)))
    assert tilt < 10.0, f"the phone turned {tilt:.1f} degrees in the fingers"


def test_the_goal_view_of_a_carried_umbrella_is_not_an_obstacle_but_the_table_is():
    """At the goal the camera sees the carried object from another side than the pick did:
    those points lie a few centimetres outside the carried hull and are the object itself
    (an umbrella's made its start configuration collide); a cup on the goal top stays."""
    rng = np.random.default_rng(0)
    # the pick's view of a horizontal umbrella: its near half-cylinder, 0.8 m x 3 cm radius
    x = rng.uniform(-0.4, 0.4, 2000)
    angle = rng.uniform(0.0, math.pi, 2000)
    held = np.c_[x, 0.03 * np.cos(angle), 1.0 + 0.03 * np.sin(angle)]
    # the goal's view: the far side of its canopy, folded 6 cm out, and a cup 25 cm below
    angle = rng.uniform(math.pi, 2 * math.pi, 500)
    far_side = np.c_[rng.uniform(-0.4, 0.4, 500), 0.06 * np.cos(angle), 1.0 + 0.06 * np.sin(angle)]
    cup = np.c_[rng.uniform(-0.04, 0.04, (200, 2)), rng.uniform(0.72, 0.8, 200)]
    kept = without_held_object(np.vstack([far_side, cup]), held)
    assert len(kept) == len(cup) and np.allclose(np.sort(kept[:, 2]), np.sort(cup[:, 2]))
    # a flat carried object spans no volume: its points' neighbourhood is dropped instead
    flat = np.c_[rng.uniform(-0.1, 0.1, (300, 2)), np.full(300, 1.0)]
    assert len(without_held_object(np.array([[0.0, 0.0, 1.02], [0.0, 0.0, 0.8]]), flat)) == 1
    assert len(without_held_object(np.zeros((0, 3)), held)) == 0


def test_goal_region_and_support_lookup():
    scenario = load_scenario(DRINK)
    layout = resolve_layout(scenario, str(DRINK))
    desk = top_box(layout.piece("desk"))
    assert desk.top == pytest.approx(0.75, abs=1e-6)
    centre = np.array([*desk.center[:2], desk.top])
    assert inside_region(desk, centre, height=0.04)
    assert not inside_region(desk, centre + [0.0, 0.0, 0.3], height=0.04)  # held above
    assert not inside_region(desk, centre + [2.0, 0.0, 0.0], height=0.04)  # beside it
    table = ObstacleBox((0.0, 0.0, 0.735), (1.0, 1.0, 0.03), 0.0, "table_top")
    assert surface_under([table], np.array([0.1, 0.1, 0.8])) is table
    assert surface_under([table], np.array([0.1, 0.1, 1.5])) is None
    floor = ObstacleBox((0.0, 0.0, -0.25), (8.0, 8.0, 0.5), 0.0, "floor")
    fallen = np.array([1.0, 0.0, 0.03])  # beside the table, on the floor
    assert surface_under([floor, table], fallen) is None
    assert surface_under([floor, table], fallen, floor=True) is floor
    assert surface_under([floor, table], np.array([0.1, 0.1, 0.8]), floor=True) is table


def test_the_nearest_candidate_is_the_target_within_the_match_radius():
    mask = np.zeros((4, 4), bool)
    from perception.affordance import Detection

    def candidate(x: float) -> Candidate:
        return Candidate(Detection((0, 0, 1, 1), mask, 0.9), np.array([x, 0.0, 0.8]),
                         np.zeros((0, 3)), f"o{x}", "mug")
    found = _nearest([candidate(0.5), candidate(0.05)], np.array([0.0, 0.0, 0.8]), "")
    assert found.name == "o0.05"
    assert _nearest([candidate(0.5)], np.array([0.0, 0.0, 0.8]), "") is None


def test_objects_a_later_sub_task_needs_come_last_or_not_at_all():
    from perception.affordance import Detection

    def candidate(name: str, *later: str) -> Candidate:
        return Candidate(Detection((0, 0, 1, 1), np.zeros((4, 4), bool), 0.9), np.zeros(3),
                         np.zeros((0, 3)), name, "mug", tuple(later))
    mug = candidate("mug", "drink coffee with something")
    pencil_cup, box = candidate("pencil_cup"), candidate("box")
    assert _spare_first([mug, pencil_cup, box]) == [pencil_cup, box, mug]
    assert _spare_first([mug]) == []  # look around for another before taking it
    assert _spare_first([]) == []


def test_a_hint_seen_again_from_near_needs_only_the_refind_score():
    """Seed 0's pencil cup scored 0.75 for "hold pens" from 2.4 m (a hint, beyond the
    decision range) and 0.65 from the table: it is chosen there. A detection of that score
    anywhere else is not, and without hints the threshold holds."""
    from types import SimpleNamespace

    from perception.affordance import Detection
    from systems.cameras import CameraFrame
    from systems.executor import Executor

    shape = (8, 8)
    where = {0.65: np.array([1.19, -0.73, 0.81]), 0.6: np.array([0.8, -0.2, 0.8])}

    def detection(score: float) -> Detection:
        return Detection((0, 0, 2, 2), np.ones(shape, bool), score)

    def perceive(hints: list, scores: list[float], fallback: float | None = None) -> list:
        events = []
        robot = SimpleNamespace(
            _hints=hints, threshold=0.7, decision_range=1.5, _later=[],
            config=SimpleNamespace(refind_threshold=0.5), fallback_threshold=fallback or 0.0,
            _below=[], _tracking_floor=0.5, _mark_needed_later=lambda frame, candidates: None,
            backend=SimpleNamespace(predict=lambda rgb, task: [detection(s) for s in scores]),
            station=SimpleNamespace(camera_pose=lambda name, context: SimpleNamespace(
                GetAsMatrix4=lambda: np.block([[np.eye(3), np.array([[1.2], [-1.4], [1.1]])],
                                               [np.zeros((1, 3)), np.ones((1, 1))]]))),
            _render=lambda camera: CameraFrame("head", 3, 0.0, np.zeros((*shape, 4), np.uint8),
                                               np.ones(shape), np.zeros(shape, np.int16)),
            _robot_mask=lambda frame: np.zeros(shape, bool), _plant_context=lambda: None,
            _world_points=lambda frame, d, X_WC, learned: np.tile(where.get(d.score, where[0.6]),
                                                                   (40, 1)),
            _identify=lambda label, mask: ("pencil_cup_1", "pencil_cup"),
            _already_placed=lambda xyz: False,
            _save_overlay=lambda frame, task, detections: "",
            _event=lambda kind, **fields: events.append(fields))
        _, candidates = Executor._perceive(robot, "hold pens with something", set())
        return (candidates, events, robot) if fallback is not None else (candidates, events)

    hint = [where[0.65] + np.array([0.03, 0.02, 0.0])]
    found, events = perceive(hint, [0.65, 0.6])
    assert [c.detection.score for c in found] == [0.65] and found[0].confirms_hint
    assert events[0]["candidates"][0]["confirms_hint"] is True
    assert perceive([], [0.65, 0.6])[0] == []
    found, _ = perceive(hint, [0.8, 0.65])
    assert [(c.detection.score, c.confirms_hint) for c in found] == [(0.8, False), (0.65, True)]
    # With a fallback, what fell under the threshold is kept aside (not a candidate), from
    # the fallback's score up, a hint-less 0.65 included, and named in the event.
    found, events, robot = perceive([], [0.65, 0.6, 0.3], fallback=0.45)
    assert found == [] and [c.detection.score for c in robot._below] == [0.65, 0.6]
    assert [d["score"] for d in events[0]["below_threshold"]] == [0.65, 0.6]
    # Off (0), nothing is kept aside, not even a hint-less detection above the re-find score.
    found, events, robot = perceive(hint, [0.8, 0.6], fallback=0.0)
    assert [c.detection.score for c in found] == [0.8] and robot._below == []
    assert "below_threshold" not in events[0]


def test_after_a_fruitless_search_the_best_place_seen_is_taken():
    """Nothing reached the threshold: the best detection seen on the way (one per place, at
    its best score) is chosen, one a later sub-task needs only after a spare one; none seen
    at the fallback's score: nothing."""
    from types import SimpleNamespace

    from perception.affordance import Detection
    from systems.executor import Executor

    def seen(score: float, x: float, name: str) -> Candidate:
        return Candidate(Detection((0, 0, 1, 1), np.zeros((4, 4), bool), score),
                         np.array([x, 0.0, 0.8]), np.zeros((0, 3)), name, name, frame=name)

    def best(below: list[Candidate], needed: set[str] = frozenset()) -> tuple[list, list]:
        events = []

        def mark(frame, candidates):
            for c in candidates:
                c.needed_later = ("drink coffee with something",) if c.name in needed else ()
        robot = SimpleNamespace(_below=below, fallback_threshold=0.45, _mark_needed_later=mark,
                                _event=lambda kind, **fields: events.append((kind, fields)))
        return Executor._best_seen(robot, "hold pens with something"), events

    cup, cup_again, bowl = seen(0.62, 1.0, "cup"), seen(0.55, 1.05, "cup"), seen(0.5, 2.0, "bowl")
    found, events = best([bowl, cup_again, cup])
    assert [(c.name, c.detection.score) for c in found] == [("cup", 0.62), ("bowl", 0.5)]
    assert all(c.best_seen for c in found)
    assert events == [("best_seen", {"task": "hold pens with something", "object": "cup",
                                     "category": "cup", "score": 0.62, "threshold": 0.45,
                                     "objects": 2})]
    found, events = best([seen(0.62, 1.0, "cup"), seen(0.5, 2.0, "bowl")], needed={"cup"})
    assert [c.name for c in found] == ["bowl", "cup"]
    found, events = best([seen(0.62, 1.0, "cup")], needed={"cup"})
    assert [c.name for c in found] == ["cup"] and events[0][1]["needed_later"]
    assert best([]) == ([], [])


def test_a_far_detection_marks_the_surface_it_stands_on() -> None:
    # A table top turned 90 degrees: 1.2 m long along world y, 0.6 m deep along x.
    table = Surface("table", 0, (0.9, -0.6, 0.75), math.pi / 2, (0.6, 0.3), math.inf)
    assert over_surface(table, np.array([0.9, -0.1, 0.8]))  # near one end, on the top
    assert over_surface(table, np.array([1.25, -0.6, 0.78]))  # just past the long edge
    assert not over_surface(table, np.array([1.5, -0.6, 0.8]))  # beside it
    assert not over_surface(table, np.array([0.9, -0.6, 0.2]))  # under it, on the floor
    assert not over_surface(table, np.array([0.9, -0.6, 1.4]))  # far above it


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("text, field", [
    ("{executor: {grasp_mode: glue}}", "executor.grasp_mode"),
    ("{executor: {max_objects: 0}}", "executor.max_objects"),
    ("{executor: {max_standoffs: -1}}", "executor.max_standoffs"),
    ("{executor: {place_retries: 5}}", "executor.place_retries"),
    ("{executor: {refind_threshold: 0}}", "executor.refind_threshold"),
    ("{executor: {fallback_threshold: -0.1}}", "executor.fallback_threshold"),
    ("{perception: !AffordXPerception {decision_range: -1}}", "perception.decision_range"),
    ("{perception: !AffordXPerception {tiles: 0}}", "perception.tiles"),
    ("{perception: !AffordXPerception {tiles: 9}}", "perception.tiles"),
    ("{executor: {refind_threshold: 1.5}}", "executor.refind_threshold"),
    ("{executor: {search_surfaces: 17}}", "executor.search_surfaces"),
    ("{executor: {hold_seconds: -1}}", "executor.hold_seconds"),
    ("{executor: {snapshot_camera: nope}}", "executor.snapshot_camera"),
    ("{robot: {motion: [{time: 1.0, head_tilt_deg: 20}]}}", "robot.motion"),
    ("{planning: {standoff_distance: 9.0}}", "planning.standoff_distance"),
])
def test_bad_executor_settings_name_the_field(text, field):
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        load_scenario(DRINK, scenario_text=text)


# ----------------------------------------------------------------------------- failures
def test_a_task_nothing_serves_is_a_recorded_typed_failure(tmp_path):
    scenario = load_scenario(DRINK, scenario_text=(
        "{task: {goal: 'spread butter with something'}, executor: {look_around_views: 0, search_surfaces: 0}}"))
    result = run_episode(scenario, tmp_path / "run", source=str(DRINK))
    assert result.status == "ok"  # the episode ran; the sub-task failed
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    (subtask,) = metrics["goal"]["subtasks"]
    assert metrics["goal"]["success"] is False and metrics["goal"]["grasp_mode"] == "physics"
    assert subtask["failure"].startswith("no_detection")
    assert not subtask["reasoning"] and not subtask["grasp"] and not subtask["place"]
    events = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    kinds = [e["event"] for e in events]
    assert "perception" in kinds and "subtask_end" in kinds
    assert metrics["frames"] >= 1 and (tmp_path / "run" / "images").is_dir()


@pytest.mark.slow
def test_drink_water_succeeds_end_to_end_with_the_oracle(tmp_path):
    """Perceive, viewpoint, grasp, carry and place one object (attach mode: deterministic)."""
    scenario = load_scenario(DRINK, scenario_text="{executor: {grasp_mode: attach}}")
    result = run_episode(scenario, tmp_path / "run", source=str(DRINK))
    assert result.status == "ok", result.error
    goal = result.goal
    assert goal["success"], goal
    (subtask,) = goal["subtasks"]
    assert subtask["reasoning"] and subtask["grasp"] and subtask["place"]
    assert subtask["chosen_category"] in ("mug", "glass", "bottle", "cup", "paper_cup")


@pytest.mark.slow
def test_a_viewpoint_no_base_path_reaches_is_replaced_by_another(tmp_path):
    """build_workspace's seed-18 layout: the nearest pose that sees the phone is free but
    cut off from the start (A* exhausts its expansions); another heading round the phone
    is driven to instead, and the phone is fetched."""
    scenario = load_scenario(SCENARIOS / "build_workspace.yaml", scenario_text=(
        "{random_seed: 18, task: {goal: 'type with something'}, output: {replay: false}}"))
    result = run_episode(scenario, tmp_path / "run", source="build_workspace.yaml")
    assert result.status == "ok", result.error
    events = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    assert any(e["event"] == "viewpoint_unreachable" for e in events)
    assert any(e["event"] == "drive" and e["why"] == "viewpoint: another pose" for e in events)
    (subtask,) = result.goal["subtasks"]
    assert subtask["chosen_category"] == "phone" and subtask["grasp"], subtask


@pytest.mark.slow
def test_an_object_too_far_to_see_is_found_by_searching_the_surfaces(tmp_path):
    """Grasp trial scene 1, layout 2: the spoon lies at the far end of the counter, 3 m
    from the start (7 pixels there); looking at the map's surfaces in turn finds it."""
    import yaml

    sweep = yaml.safe_load((SCENARIOS / "grasp_trials.yaml").read_text())
    scene_1 = next(v for axis in sweep["axes"] if axis["name"] == "scene"
                   for v in axis["values"] if v["name"] == "scene 1")["scenario_text"]
    scenario = load_scenario(
        SCENARIOS / "grasp_trial_room.yaml", extra_texts=[("scene 1", scene_1)],
        scenario_text=("{random_seed: 2, task: {goal: spread butter with something},"
                       " output: {replay: false}, executor: {max_standoffs: 0}}"))
    result = run_episode(scenario, tmp_path / "run", source="grasp_trial_room.yaml")
    assert result.status == "ok", result.error
    events = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    searched = [e for e in events if e["event"] in ("search_surface", "choice")]
    first = next(k for k, e in enumerate(searched) if e["event"] == "choice")
    assert first > 0 and searched[first]["object"] == "spoon_1"
    assert searched[first - 1]["surface"] == "counter" and searched[first - 1]["found"] >= 1
    (subtask,) = result.goal["subtasks"]
    assert subtask["reasoning"], subtask


def test_carry_planner_holds_the_object_over_a_table_but_not_over_a_counter():
    from planning.navigation import Footprint, ROBOT_FOOTPRINT, BasePlanner
    from systems.scenario import RoomConfig
    from systems.scene_geometry import CarryPlanner, occupancy_from_geometry

    room = RoomConfig(size=[4.0, 4.0])
    table = ObstacleBox((1.0, 0.0, 0.735), (0.6, 1.0, 0.03), 0.0, "table_top")
    counter = ObstacleBox((1.0, 0.0, 0.45), (0.6, 1.0, 0.9), 0.0, "counter")
    base = Footprint(-0.30, 0.30, -0.25, 0.25)
    raised = Footprint(0.2, 0.75, -0.1, 0.1)  # arm and object out in front, 0.85 m up
    pose = (0.05, 0.0, 0.0)  # the raised part reaches 0.25 m over the furniture
    for furniture, free in ((table, True), (counter, False)):
        grid = occupancy_from_geometry([furniture], room)
        high = occupancy_from_geometry([furniture], room, min_height=0.83)
        planner = CarryPlanner(grid, base, high, raised)
        assert planner.pose_free(pose) is free
        assert not BasePlanner(grid, Footprint(-0.30, 0.75, -0.25, 0.25)).pose_free(pose)
    assert ROBOT_FOOTPRINT.y_min < -0.25  # the stowed arm is not part of the carry footprint


def test_a_tall_object_seen_beside_the_pick_blocks_the_raised_footprint_elsewhere():
    """A 28 cm candle 0.3 m beside the lifted phone (build_workspace seed 17): the carry's
    raised part, 0.85 m up, must not swing through it, while the pose it was lifted at stays
    free; the table's own top and the low pen beside it block nothing."""
    from planning.navigation import Footprint
    from systems.scenario import RoomConfig
    from systems.scene_geometry import CarryPlanner, occupancy_from_geometry, seen_above

    room = RoomConfig(size=[4.0, 4.0])
    table = ObstacleBox((1.0, 0.0, 0.735), (0.6, 1.0, 0.03), 0.0, "table_top")
    rng = np.random.default_rng(0)
    top = np.column_stack([rng.uniform(0.75, 1.25, 500), rng.uniform(-0.45, 0.45, 500),
                           np.full(500, 0.75)])
    angle, z = rng.uniform(0, 2 * np.pi, 800), rng.uniform(0.75, 1.03, 800)
    candle = np.column_stack([1.1 + 0.045 * np.cos(angle), 0.3 + 0.045 * np.sin(angle), z])
    pen = np.column_stack([np.linspace(0.9, 1.04, 30), np.full(30, -0.2), np.full(30, 0.76)])
    seen = np.vstack([top, candle, pen])
    base = Footprint(-0.30, 0.30, -0.25, 0.25)
    raised = Footprint(0.2, 0.85, -0.1, 0.1)  # arm and phone out in front, 0.85 m up
    start = (0.2, 0.0, 0.0)
    here = raised.as_box(start, height=10.0, margin=0.1)
    extra = seen_above(seen, 0.83, here)
    assert extra and all(b.center[2] + b.size[2] / 2 > 0.83 for b in extra)
    grid = occupancy_from_geometry([table], room)
    high = occupancy_from_geometry([table] + extra, room, min_height=0.83)
    planner = CarryPlanner(grid, base, high, raised)
    assert planner.pose_free(start)
    assert not planner.pose_free((0.2, 0.3, 0.0))  # the raised part over the candle
    assert planner.pose_free((0.2, -0.2, 0.0))  # over the pen: lower than the phone
    without = CarryPlanner(grid, base, occupancy_from_geometry([table], room, min_height=0.83),
                           raised)
    assert without.pose_free((0.2, 0.3, 0.0))


def test_after_a_place_by_a_wall_the_base_moves_sideways_until_the_stow_clears_it(tmp_path):
    """build_workspace seed 0 places the pencil cup with the base facing along the desk's
    edge and the east wall at its right: stowing collides there and still does after backing
    0.3 m straight off (the stowed arm folds to the right), so the base also moves left."""
    import systems.executor as executor_module
    from planning.robot_model import RobotPlacement
    from pydrake.systems.analysis import ApplySimulatorConfig
    from systems.manipulation import place_scene
    from systems.perception_system import label_categories, make_backend
    from systems.run_directory import RunDirectory

    source = SCENARIOS / "build_workspace.yaml"
    scenario = load_scenario(source, scenario_text="{random_seed: 0, output: {replay: false}}")
    station = build_station(scenario, resolve_layout(scenario, str(source)), frame_sink=None)
    simulator = Simulator(station.diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    simulator.Initialize()
    executor = executor_module.Executor(
        scenario, station, simulator, RunDirectory(tmp_path / "run"),
        make_backend(scenario.perception, label_categories(station.labels), source=str(source)))

    def stow_free(pose) -> bool:
        scene = place_scene(RobotPlacement.mobile(*pose, 0.5), executor.known,
                            np.zeros((0, 3)), np.zeros(3))
        return scene.config_free(scene.full_q(executor_module.STOW, 0.1))

    place_pose = np.array([2.325, -0.025, 7.658])  # where that run placed the pencil cup
    context = executor._plant_context()
    base = station.robot.base
    q = executor.plant.GetPositions(context, base)
    q[:3] = place_pose
    executor.plant.SetPositions(context, base, q)
    forward = executor_module.STOW.copy()
    forward[0] = 0.0  # the stowed arm turned to the front, clear of the wall
    arm = executor.plant.GetPositions(context, station.robot.arm)
    arm[:7] = forward
    executor.plant.SetPositions(context, station.robot.arm, arm)
    executor._command(base=hold(place_pose), arm=hold(forward))
    executor._advance(0.6)  # the base settles within about 0.1 m of the pose it was put at
    pose = executor.base_pose()
    heading = np.array([math.cos(pose[2]), math.sin(pose[2]), 0.0])
    assert not stow_free(pose) and not stow_free(pose - 0.3 * heading)
    back, left = executor._back_off_to_stow()
    assert back >= 0.3 and left != 0.0
    assert stow_free(executor.base_pose())
    moved = executor.base_pose()[:2] - pose[:2]
    assert np.linalg.norm(moved) == pytest.approx(math.hypot(back, left), abs=0.03)


def test_an_object_gone_from_the_fingers_ends_the_attempt_as_dropped():
    """Checked after the carry and again after the move over the place point (where seed 9's
    pencil fell out and the place went on with empty fingers): ``dropped`` sends the
    executor to look for the object where it fell."""
    from types import SimpleNamespace

    from systems.executor import Executor, SubTaskFailure

    def stand_in(held: bool) -> SimpleNamespace:
        return SimpleNamespace(_fingers_hold=lambda: held, _closed_opening=0.0048,
                               _finger_opening=lambda: 0.0 if not held else 0.0048,
                               _commanded_width=lambda: 0.0)

    Executor._check_still_held(stand_in(True), "on the way to the place pose")
    with pytest.raises(SubTaskFailure) as failure:
        Executor._check_still_held(stand_in(False), "on the way to the place pose")
    assert failure.value.kind == "dropped"
    assert failure.value.reason == ("the object slipped out of the fingers on the way to the "
                                    "place pose (the fingers closed from 0.0048 to 0.0000 m, "
                                    "their command 0.0000 m)")


def test_a_place_no_arm_motion_reaches_is_retried_at_another_point_clear_of_it():
    """Seed 8's pencil cup found every IK solution at its place point in collision on the way
    down; it was let go and the mug "drink coffee" needed was taken for "hold pens". The
    robot now carries it to another point, the failed one counted as occupied, and only
    after ``place_retries`` such tries is the attempt a failure."""
    from types import SimpleNamespace

    from planning.failures import PlanningFailure
    from systems.executor import Executor, SubTaskFailure

    def stand_in(retries: int, plans: list) -> SimpleNamespace:
        log = SimpleNamespace(spots=[], events=[], segments=[])
        spots = iter([(np.zeros(3), np.array([2.6, 0.62])), (np.ones(3), np.array([2.3, 0.62])),
                      (np.ones(3), np.array([2.0, 0.62]))])

        def place_spot(planner, radius, occupied):
            log.spots.append(occupied.copy())
            return next(spots)

        robot = SimpleNamespace(
            config=SimpleNamespace(place_retries=retries),
            placed=[("phone_1", np.array([2.4, 1.0]))],
            station=SimpleNamespace(attachment=None),
            base_pose=lambda: np.zeros(3), _carry_planner=lambda *a: "planner",
            _place_spot=place_spot,
            _carry_to=lambda planner, goal: None, _check_still_held=lambda where: None,
            _plan_place=lambda pick, name, width, opening, xy: plans.pop(0),
            _event=lambda kind, **fields: log.events.append(kind),
            _run_segment=lambda segment: log.segments.append(segment),
            _gripper=lambda width, seconds: None, _finger_opening=lambda: 0.05,
            _advance=lambda seconds: None)
        return robot, log

    pick = SimpleNamespace(grasp=SimpleNamespace(width=0.08, opening=0.1))
    stuck = PlanningFailure("unreachable", "every IK solution for the pose is in collision")
    plan = SimpleNamespace(segments=["preplace", "lower", "retreat", "stow"])
    robot, log = stand_in(1, [stuck, plan])
    Executor._carry_and_place(robot, pick, "pencil_cup_1", 0.05, np.zeros((0, 3)))
    assert log.events == ["place_retry"]
    assert log.segments == ["preplace", "lower", "retreat", "stow"]
    assert len(log.spots[0]) == 1  # the phone placed before
    np.testing.assert_allclose(log.spots[1], [[2.4, 1.0], [2.6, 0.62]])  # and the failed point

    robot, log = stand_in(1, [stuck, stuck])
    with pytest.raises(SubTaskFailure) as failure:
        Executor._carry_and_place(robot, pick, "pencil_cup_1", 0.05, np.zeros((0, 3)))
    assert failure.value.kind == "unreachable" and len(log.spots) == 2 and not log.segments
    robot, log = stand_in(0, [stuck])
    with pytest.raises(SubTaskFailure):
        Executor._carry_and_place(robot, pick, "pencil_cup_1", 0.05, np.zeros((0, 3)))
    assert len(log.spots) == 1 and log.events == []


def test_a_detection_on_no_object_ends_the_attempt_before_any_motion():
    """A learned backend's mask on a table top or a wall names no object (build_workspace
    seed 0 with Afford-X picked one and crashed on the pick): ``not_an_object``, nothing moved."""
    from types import SimpleNamespace

    from systems.executor import Executor, SubTaskFailure

    moved = []
    stand_in = SimpleNamespace(_drive_to_viewpoint=lambda xyz: moved.append(xyz))
    choice = SimpleNamespace(name="", category="", centroid=np.zeros(3))
    with pytest.raises(SubTaskFailure) as failure:
        Executor._fetch(stand_in, "type with something", choice, None)
    assert failure.value.kind == "not_an_object" and not moved
    assert str(failure.value) == ("not_an_object: the chosen detection lies on no object "
                                  "(furniture or background)")


def test_a_thin_pen_squeezed_gently_still_counts_as_held():
    """Seed 13: a pen planned 11.1 mm wide, squeezed 3 mm a finger (command 5.1 mm), kept the
    fingers at 8.0 mm, 2.9 mm off their command: held, though within the 3 mm that tells
    empty fingers after a 12 mm squeeze. Empty, they reach their command."""
    from types import SimpleNamespace

    from systems.executor import SQUEEZE, THIN_SQUEEZE, Executor

    def fingers(opening: float, squeeze: float) -> bool:
        return Executor._fingers_hold(SimpleNamespace(
            _finger_opening=lambda: opening, _commanded_width=lambda: 0.0051,
            _squeeze=squeeze))

    assert fingers(0.0080, THIN_SQUEEZE)
    assert not fingers(0.0052, THIN_SQUEEZE)
    assert not fingers(0.0080, SQUEEZE)  # a 12 mm squeeze keeps them 3 mm further apart
    assert fingers(0.0090, SQUEEZE)
