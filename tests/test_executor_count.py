"""Sub-tasks that ask for several objects (``count``), and the decision overlays.

The outcome aggregation is tested as a function. The selection loop runs on the real
drink_water station with the oracle backend and real renders; only the drive-grasp-carry
part is replaced by moving the chosen object onto the goal top (the slow end-to-end test
drives and grasps for real), so the count logic runs in seconds. Placing is still checked
by the executor's own ``_check_place`` on the plant, and skipping what is placed goes
through the executor's own ``placed`` list and goal-region test.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from pydrake.math import RigidTransform
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from planning.decomposition import SubTask
from systems import load_scenario
from systems.episode import run_episode
from systems.executor import Executor, SubTaskFailure
from systems.layout import resolve_layout
from systems.outcomes import ObjectOutcome, SubTaskOutcome, combine
from systems.perception_system import label_categories, make_backend
from systems.run_directory import RunDirectory
from systems.station import build_station

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
DRINK = SCENARIOS / "drink_water.yaml"
TASK = "drink water with something"


# ----------------------------------------------------------------------------- aggregation
def _placed(name: str, score: float = 0.9) -> ObjectOutcome:
    return ObjectOutcome(chosen_object=name, chosen_category="mug", chosen_score=score,
                         reasoning=True, grasp=True, place=True, attempts=1)


def test_one_object_keeps_the_single_object_fields():
    outcome = SubTaskOutcome(TASK)
    combine(outcome, [ObjectOutcome(
        chosen_object="glass_1", chosen_category="glass", chosen_score=0.8, reasoning=True,
        grasp=True, attempts=2, failure="place: the object does not rest on the goal top")], 1)
    assert (outcome.chosen_object, outcome.chosen_category, outcome.chosen_score) == (
        "glass_1", "glass", 0.8)
    assert outcome.reasoning and outcome.grasp and not outcome.place and not outcome.success
    assert outcome.attempts == 2 and outcome.failure.startswith("place:")
    assert (outcome.count, outcome.placed_count) == (1, 0)
    back = SubTaskOutcome.from_json(json.loads(json.dumps(outcome.to_json())))
    assert back == outcome


def test_all_of_the_count_placed_is_success():
    outcome = SubTaskOutcome(TASK)
    combine(outcome, [_placed("mug_1", 0.99), _placed("glass_1", 0.81)], 2)
    assert outcome.success and outcome.failure == ""
    assert outcome.placed_count == 2 and outcome.count == 2 and outcome.attempts == 2
    assert outcome.chosen_object == "mug_1, glass_1" and outcome.chosen_score == 0.81
    assert [o["chosen_object"] for o in outcome.objects] == ["mug_1", "glass_1"]


def test_fewer_serving_objects_than_asked_is_not_enough_objects():
    outcome = SubTaskOutcome(TASK)
    missing = ObjectOutcome(failure="no_detection: nothing above the threshold 0.70")
    combine(outcome, [_placed("mug_1"), missing], 2)
    assert not outcome.success and outcome.placed_count == 1
    assert not (outcome.reasoning or outcome.grasp or outcome.place)  # the second never came
    assert outcome.failure.startswith("not_enough_objects: 1 of 2 placed")
    assert outcome.chosen_object == "mug_1"


def test_a_failed_object_names_which_of_the_count_it_was():
    outcome = SubTaskOutcome(TASK)
    combine(outcome, [_placed("mug_1"), ObjectOutcome(
        chosen_object="glass_1", chosen_category="glass", chosen_score=0.8, reasoning=True,
        attempts=3, failure="grasp: not lifted")], 3)
    assert outcome.failure == "grasp: not lifted (object 2 of 3)"
    assert outcome.placed_count == 1 and outcome.attempts == 4 and not outcome.grasp
    nothing = SubTaskOutcome(TASK)
    combine(nothing, [ObjectOutcome(failure="no_detection: none")], 2)  # none at all
    assert nothing.failure == "no_detection: none (object 1 of 2)"


# ----------------------------------------------------------------------------- selection
class _PlacingExecutor(Executor):
    """Puts the chosen object straight onto the goal top instead of driving and grasping;
    objects named in ``drop`` fail their grasp instead (the next object is then tried), those
    in ``lose_once`` are not seen from the viewpoint the first time (knocked away)."""

    drop: set[str] = set()
    lose_once: set[str] = set()

    def _fetch(self, task, choice, outcome):
        if choice.name in self.drop:
            raise SubTaskFailure("grasp", "the object was not lifted and held")
        if choice.name in self.lose_once:
            self.lose_once.discard(choice.name)
            raise SubTaskFailure("lost", "the target is not seen from the viewpoint")
        outcome.grasp = True
        top = self.goal_top
        x = top.center[0] - 0.25 + 0.2 * len(self.placed)
        body = self.station.object_body(choice.name)
        self.plant.SetFreeBodyPose(self._plant_context(), body, RigidTransform(
            self.object_pose(choice.name).rotation(), [x, top.center[1], top.top + 0.002]))
        self._advance(0.6)
        outcome.place = self._check_place(choice.name)
        if not outcome.place:
            raise SubTaskFailure("place", "the object does not rest on the goal top")
        self.placed.append((choice.name, self.object_pose(choice.name).translation()[:2]))


def _executor(tmp_path: Path, drop: set[str] = frozenset()) -> tuple[Executor, RunDirectory]:
    scenario = load_scenario(DRINK, scenario_text=(
        "{executor: {look_around_views: 0, search_surfaces: 0}, output: {replay: false}}"))
    station = build_station(scenario, resolve_layout(scenario, str(DRINK)), frame_sink=None)
    simulator = Simulator(station.diagram)
    ApplySimulatorConfig(scenario.simulator_config, simulator)
    simulator.Initialize()
    run = RunDirectory(tmp_path / "run")
    backend = make_backend(scenario.perception, label_categories(station.labels),
                           source=str(DRINK))
    executor = _PlacingExecutor(scenario, station, simulator, run, backend)
    executor.drop = set(drop)
    return executor, run


def _events(run: RunDirectory) -> list[dict]:
    run.close()
    return [json.loads(line) for line in (run.root / "events.jsonl").open()]


def test_count_brings_distinct_objects_best_first_then_runs_out(tmp_path):
    """Mug and glass serve and stand on the table; the bottle already stands on the desk (the
    goal). Asked for three: the mug, then the glass, then nothing else serves."""
    executor, run = _executor(tmp_path)
    goal = executor.run([SubTask(TASK, "desk", 3)])
    (outcome,) = goal.subtasks
    assert [o["chosen_object"] for o in outcome.objects[:2]] == ["mug_1", "glass_1"]
    assert outcome.placed_count == 2 and outcome.count == 3 and not outcome.success
    assert outcome.failure.startswith("not_enough_objects: 2 of 3 placed")
    events = _events(run)
    choices = [(e["item"], e["count"], e["object"]) for e in events if e["event"] == "choice"]
    assert choices == [(1, 3, "mug_1"), (2, 3, "glass_1")]
    ends = [e for e in events if e["event"] == "object_end"]
    assert [(e["item"], e["place"]) for e in ends] == [(1, True), (2, True), (3, False)]
    (end,) = [e for e in events if e["event"] == "subtask_end"]
    assert end["placed_count"] == 2 and end["count"] == 3
    # every perception decision saved the backend's own masks and named the picture
    perceptions = [e for e in events if e["event"] == "perception"]
    assert len(perceptions) == 3
    for event in perceptions:
        if event["detections"]:
            picture = run.root / event["overlay"]
            assert picture.is_file() and picture.name.endswith("_overlay.png")
            assert Image.open(picture).size[0] == 640  # the head camera's own width
    assert all("overlay" in e for e in perceptions[:2])  # the mug and glass were detected


def test_an_object_that_failed_is_not_taken_again(tmp_path):
    """The mug's grasp fails: the glass is the first object; the second finds nothing left
    (the mug was taken by this sub-task, the glass and bottle stand on the goal)."""
    executor, run = _executor(tmp_path, drop={"mug_1"})
    (outcome,) = executor.run([SubTask(TASK, "desk", 2)]).subtasks
    assert outcome.objects[0]["chosen_object"] == "glass_1" and outcome.objects[0]["attempts"] == 2
    assert outcome.placed_count == 1 and outcome.failure.startswith("not_enough_objects")
    events = _events(run)
    failed = [(e["object"], e["item"]) for e in events if e["event"] == "attempt_failed"]
    assert failed == [("mug_1", 1)]


def test_an_object_lost_from_view_is_looked_for_again(tmp_path):
    """The mug is not seen from its viewpoint (knocked off the table, say): it is not
    crossed off as tried, the next look finds it again, and it is brought."""
    executor, run = _executor(tmp_path)
    executor.lose_once = {"mug_1"}
    (outcome,) = executor.run([TASK]).subtasks
    assert outcome.success and outcome.chosen_object == "mug_1" and outcome.attempts == 2
    events = _events(run)
    assert [e["object"] for e in events if e["event"] == "choice"] == ["mug_1", "mug_1"]


def test_count_one_and_a_plain_text_are_the_old_behaviour(tmp_path):
    executor, run = _executor(tmp_path)
    (outcome,) = executor.run([TASK]).subtasks
    assert outcome.success and outcome.chosen_object == "mug_1"
    assert (outcome.count, outcome.placed_count, outcome.attempts) == (1, 1, 1)
    # switched off: the decision is recorded without a picture
    executor.config.decision_overlays = False
    before = set((run.root / "images").glob("*_overlay.png"))
    executor._perceive(TASK, set())
    events = _events(run)
    assert "overlay" not in events[-1] and events[-1]["event"] == "perception"
    assert set((run.root / "images").glob("*_overlay.png")) == before


def test_task_count_reaches_a_single_task_goal(tmp_path):
    """A goal that is one task asks for executor.task_count objects (recorded in metrics)."""
    scenario = load_scenario(DRINK, scenario_text=(
        "{task: {goal: 'spread butter with something'}, output: {replay: false},"
        " executor: {look_around_views: 0, search_surfaces: 0, task_count: 2}}"))
    started = time.perf_counter()
    result = run_episode(scenario, tmp_path / "run", source=str(DRINK))
    assert result.status == "ok", result.error
    (subtask,) = result.goal["subtasks"]
    assert subtask["count"] == 2 and subtask["placed_count"] == 0
    assert subtask["failure"].startswith("no_detection") and not subtask["success"]
    events = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    (decomposition,) = [e for e in events if e["event"] == "decomposition"]
    assert decomposition["subtasks"][0]["count"] == 2
    assert time.perf_counter() - started < 120


@pytest.mark.parametrize("value", [0, 11])
def test_bad_task_count_names_the_field(value):
    from systems import ScenarioError

    with pytest.raises(ScenarioError, match=r"executor\.task_count"):
        load_scenario(DRINK, scenario_text=f"{{executor: {{task_count: {value}}}}}")


@pytest.mark.slow
def test_drink_water_brings_two_objects_end_to_end(tmp_path):
    """Drive, grasp (attach mode), carry and place two objects for one sub-task."""
    scenario = load_scenario(DRINK, scenario_text=(
        "{executor: {grasp_mode: attach, task_count: 2}, output: {replay: false}}"))
    result = run_episode(scenario, tmp_path / "run", source=str(DRINK))
    assert result.status == "ok", result.error
    (subtask,) = result.goal["subtasks"]
    assert subtask["placed_count"] == 2 and subtask["success"], subtask
    assert np.all([o["reasoning"] for o in subtask["objects"]])
    assert len({o["chosen_object"] for o in subtask["objects"]}) == 2
    # the report shows the backend's own overlay of every decision it saved
    from evaluation import write_report

    events = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").open()]
    overlays = [e["overlay"] for e in events if e["event"] == "perception" and "overlay" in e]
    assert overlays and all((tmp_path / "run" / name).is_file() for name in overlays)
    page = write_report(tmp_path / "run").read_text()
    assert page.count("<figcaption>event perception") == len(overlays)


# ----------------------------------------------------------------------------- target view
def test_a_learned_mask_on_part_of_the_mug_grows_over_it_but_not_onto_the_table(tmp_path):
    """A learned backend's mask covering the mug's left half and a strip of the table beside
    it (as Afford-X's masks do): the target's pixels become the whole mug, its points none of
    the table's. A label-reading backend's mask is taken as it is."""
    from types import SimpleNamespace

    from perception.affordance import Detection
    from systems.executor import Candidate
    from systems.scene_geometry import surface_under

    executor, run = _executor(tmp_path)
    frame = executor._render("head")
    labels = executor.station.labels
    (mug,) = [k for k, info in labels.items() if info.name == "mug_1"]
    tables = [k for k, info in labels.items() if info.kind == "furniture"]
    truth = frame.label == mug
    rows, cols = np.nonzero(truth)
    half = truth & (np.arange(truth.shape[1])[None, :] <= np.median(cols))
    table = np.isin(frame.label, tables)
    strip = np.zeros_like(truth)
    strip[rows.max() + 1:rows.max() + 4, cols.min():cols.max() + 1] = True
    mask = half | (strip & table)
    assert (strip & table).any() and half.sum() < 0.6 * truth.sum()
    X_WC = executor.station.camera_pose("head", executor._plant_context()).GetAsMatrix4()
    candidate = Candidate(Detection((0, 0, 1, 1), mask, 0.9), np.zeros(3), np.zeros((0, 3)),
                          "mug_1", "mug", frame=frame, X_WC=X_WC)
    robot = executor._robot_mask(frame)
    as_given, _ = executor._object_pixels(frame, candidate, X_WC, robot)
    assert as_given is mask  # the oracle's masks are the renderer's own
    executor.backend = SimpleNamespace(name="learned", predict=lambda rgb, task: [])
    grown, points = executor._object_pixels(frame, candidate, X_WC, robot)
    # the outer wall in full; the inside, seen over the rim across a depth edge, stays as
    # masked (it lies within the mug's hull, which the pick scene keeps clear anyway)
    assert (grown & truth).sum() >= 0.9 * truth.sum()
    assert not (grown & ~truth & ~mask).any()  # grew over nothing but the mug
    table_top = surface_under(executor.known, np.median(points, axis=0), below=0.4).top
    assert len(points) and points[:, 2].min() > table_top + 0.002  # no table points
    run.close()
