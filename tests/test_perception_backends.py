"""Affordance backends (oracle, noun-matching baseline), their Drake system and the factory."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import ImageRgba8U

from perception.affordance import DEFAULT_SCORE_THRESHOLD, Detection, above_threshold, off_the_robot
from perception.knowledge import EXPECTED_CATEGORIES, UnknownTaskError, load_knowledge_base
from perception.noun_baseline import (
    OFFSET,
    SLOPE,
    NounBaseline,
    fit_calibration,
    names_category,
)
from perception.oracle import FLOOR_SCORE, Oracle, rank_score
from perception.text_embedding import shared_encoder
from perception.visible_objects import LABEL_NOTHING, MissingLabelsError
from systems import ScenarioError, load_scenario
from systems.layout import resolve_layout
from systems.perception_system import (
    AffordancePerceptionSystem,
    add_perception,
    label_categories,
    make_backend,
)
from systems.scenario import AffordXPerception, NounPerception, OraclePerception
from systems.station import build_station
from tests.conftest import REPO

NOTES = "write notes with something"  # pen 1, notebook 2, laptop 3, phone 4
BEER = "open a bottle of beer with something"  # spoon, knife, screwdriver: the bottle is named
RGB = np.zeros((60, 80, 3), np.uint8)


def _label_image(regions: dict[int, tuple[slice, slice]]) -> np.ndarray:
    image = np.full(RGB.shape[:2], LABEL_NOTHING, np.int16)
    for label_id, (rows, cols) in regions.items():
        image[rows, cols] = label_id
    return image


# Label 1 pen, 2 laptop, 3 mug (serves no note taking), 4 notebook, 5 a laptop barely in view.
DESK = _label_image({1: (slice(5, 15), slice(5, 10)), 2: (slice(20, 50), slice(10, 60)),
                     3: (slice(5, 20), slice(60, 75)), 4: (slice(52, 58), slice(10, 30)),
                     5: (slice(0, 2), slice(70, 75))})
DESK_CATEGORIES = {1: "pen", 2: "laptop", 3: "mug", 4: "notebook", 5: "laptop", 9: "table"}


@pytest.fixture(scope="module")
def kb():
    return load_knowledge_base()


@pytest.fixture(scope="module")
def encoder():
    return shared_encoder()


# ----------------------------------------------------------------------------- oracle
def test_oracle_ranks_serving_objects_by_preference(kb) -> None:
    oracle = Oracle(knowledge_base=kb)
    oracle.set_labels(DESK, DESK_CATEGORIES)
    detections = oracle.predict(RGB, NOTES)
    assert [d.category for d in detections] == ["pen", "notebook", "laptop"]
    assert [d.label_id for d in detections] == [1, 4, 2]
    scores = [d.score for d in detections]
    assert scores[0] > DEFAULT_SCORE_THRESHOLD and all(0.0 <= s <= 1.0 for s in scores)
    assert scores == sorted(scores, reverse=True) and len(set(scores)) == 3
    assert [d.extras["rank"] for d in detections] == [1, 2, 3]
    pen = detections[0]
    assert np.array_equal(pen.mask, DESK == 1) and pen.box == (5.0, 5.0, 10.0, 15.0)
    # The mug serves no note taking; the 10-pixel laptop is below min_pixels (30).
    assert 3 not in [d.label_id for d in detections] and 5 not in [d.label_id for d in detections]


def test_oracle_min_pixels_is_configurable_and_ties_order_by_area(kb) -> None:
    oracle = Oracle(knowledge_base=kb, min_pixels=5)
    oracle.set_labels(DESK, DESK_CATEGORIES)
    detections = oracle.predict(RGB, NOTES)
    assert [d.label_id for d in detections] == [1, 4, 2, 5]
    assert detections[2].score == detections[3].score  # two laptops: same rank
    # Categories are kept from the first call when only the image is given.
    oracle.set_labels(_label_image({2: (slice(0, 10), slice(0, 10))}))
    assert [d.label_id for d in oracle.predict(RGB, NOTES)] == [2]


def test_the_self_filter_drops_detections_mostly_on_the_robot_and_keeps_the_rank() -> None:
    robot = np.zeros((20, 30), dtype=bool)
    robot[10:, 15:] = True  # the arm in the lower right corner

    def detection(rows: slice, cols: slice, score: float) -> Detection:
        mask = np.zeros_like(robot)
        mask[rows, cols] = True
        return Detection((cols.start, rows.start, cols.stop, rows.stop), mask, score)

    arm = detection(slice(12, 18), slice(18, 28), 0.9)  # all on the robot
    cup = detection(slice(2, 8), slice(2, 8), 0.8)  # nowhere near it
    held = detection(slice(6, 14), slice(10, 20), 0.75)  # a quarter on it: an object in the hand
    assert off_the_robot([arm, cup, held], robot) == [cup, held]
    assert off_the_robot([], robot) == []
    with pytest.raises(ValueError, match="does not match"):
        off_the_robot([cup], robot[:10])


def test_oracle_scores_are_distinct_and_pass_the_threshold_for_every_rank() -> None:
    scores = [rank_score(r) for r in range(1, 12)]
    assert all(a > b for a, b in zip(scores, scores[1:]))
    assert scores[0] <= 1.0 and scores[-1] > FLOOR_SCORE > DEFAULT_SCORE_THRESHOLD
    with pytest.raises(ValueError):
        rank_score(0)


def test_oracle_errors(kb) -> None:
    oracle = Oracle(knowledge_base=kb)
    with pytest.raises(MissingLabelsError, match="set_labels"):
        oracle.predict(RGB, NOTES)
    oracle.set_labels(DESK, DESK_CATEGORIES)
    with pytest.raises(UnknownTaskError) as error:
        oracle.predict(RGB, "write notez with something")
    assert "\n" not in str(error.value) and NOTES in str(error.value)
    with pytest.raises(ValueError, match="differ in size"):
        oracle.predict(np.zeros((10, 10, 3), np.uint8), NOTES)


# ----------------------------------------------------------------------------- noun baseline
def test_noun_baseline_picks_the_named_object_where_the_oracle_picks_a_tool(kb, encoder) -> None:
    assert BEER in kb and "bottle" not in kb.task(BEER).categories
    assert "spoon" in kb.task(BEER).categories
    scene = _label_image({1: (slice(5, 30), slice(5, 20)), 2: (slice(5, 30), slice(30, 40)),
                          3: (slice(35, 45), slice(5, 60))})
    categories = {1: "bottle", 2: "spoon", 3: "laptop"}
    noun = NounBaseline(encoder=encoder)
    noun.set_labels(scene, categories)
    detections = noun.predict(RGB, BEER)
    assert [d.category for d in detections][0] == "bottle"
    assert detections[0].score > DEFAULT_SCORE_THRESHOLD
    assert [d.category for d in above_threshold(detections, DEFAULT_SCORE_THRESHOLD)] == ["bottle"]
    assert np.array_equal(detections[0].mask, scene == 1) and detections[0].label_id == 1
    oracle = Oracle(knowledge_base=kb)
    oracle.set_labels(scene, categories)
    assert [d.category for d in oracle.predict(RGB, BEER)] == ["spoon"]


def test_noun_baseline_top_category_is_the_named_one_across_the_knowledge_base(kb, encoder):
    """Over every KB task that names one category, that category scores highest of all 47."""
    naming = [(t.name, c) for t in kb.tasks() for c in EXPECTED_CATEGORIES
              if names_category(t.verb_phrase, c)]
    single = [(task, c) for task, c in naming if sum(t == task for t, _ in naming) == 1]
    assert len(single) >= 30
    encoder.encode([task for task, _ in single])  # one batch; the loop then reads the cache
    noun = NounBaseline(encoder=encoder)
    hits = 0
    for task, category in single:
        scores = noun.category_scores(task, list(EXPECTED_CATEGORIES))
        best = max(scores, key=scores.get)
        hits += best == category and scores[best] > DEFAULT_SCORE_THRESHOLD
    assert hits >= 0.85 * len(single), f"{hits} of {len(single)}"


def test_names_category_matches_words_not_substrings() -> None:
    assert names_category("open a bottle of beer", "bottle")
    assert names_category("clean the bottles", "bottle")
    assert names_category("make a cup of tea", "cup")
    assert not names_category("make a cup of tea", "paper_cup")
    assert names_category("fill the paper cup", "paper_cup")
    assert not names_category("hold pens upright", "pencil_cup")
    assert not names_category("cupboard", "cup")


def test_noun_baseline_rejects_an_empty_task(encoder) -> None:
    noun = NounBaseline(encoder=encoder)
    noun.set_labels(DESK, DESK_CATEGORIES)
    with pytest.raises(ValueError, match="empty"):
        noun.predict(RGB, "  ")


@pytest.mark.slow
def test_noun_calibration_constants_match_a_refit(kb, encoder) -> None:
    slope, offset = fit_calibration(kb, encoder)
    assert slope == pytest.approx(SLOPE, abs=0.05) and offset == pytest.approx(OFFSET, abs=0.05)


# ----------------------------------------------------------------------------- factory
def test_make_backend_maps_scenario_sections() -> None:
    categories = {7: "mug"}
    oracle = make_backend(OraclePerception(score_threshold=0.8, min_visible_pixels=12), categories)
    assert isinstance(oracle, Oracle) and oracle.score_threshold == 0.8
    assert oracle.min_pixels == 12 and oracle.label_categories == categories
    noun = make_backend(NounPerception(score_threshold=0.6), categories)
    assert isinstance(noun, NounBaseline) and noun.score_threshold == 0.6
    assert noun.label_categories == categories


def test_make_backend_missing_checkpoint_names_the_field(tmp_path) -> None:
    missing = tmp_path / "nope.safetensors"
    with pytest.raises(ScenarioError) as error:
        make_backend(AffordXPerception(checkpoint=str(missing)), source="run.yaml")
    message = str(error.value)
    assert message.startswith("run.yaml: perception.checkpoint: ") and str(missing) in message
    assert "\n" not in message


def test_make_backend_bad_checkpoint_names_the_field(tmp_path) -> None:
    affordx = pytest.importorskip("perception.affordx")
    if not hasattr(affordx, "CheckpointError"):
        pytest.skip("the Afford-X inference API has not landed")
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ScenarioError, match=r"^run.yaml: perception.checkpoint: "):
        make_backend(AffordXPerception(checkpoint=str(bad)), source="run.yaml")


def _untrained_tiny_checkpoint(folder: Path) -> Path:
    """A tiny Afford-X network with random weights, saved as training saves checkpoints."""
    torch = pytest.importorskip("torch")
    from perception.affordx.checkpoint import Checkpoint, save_checkpoint
    from perception.affordx.config import ModelConfig
    from perception.affordx.model import AffordXNet

    config = ModelConfig(d_model=32, heads=2, ffn=64, encoder_layers=1, decoder_layers=1,
                         queries=4, contrastive_dim=16, mask_dim=16, input_width=160,
                         input_height=120)
    torch.manual_seed(0)
    path = folder / "tiny.safetensors"
    save_checkpoint(path, Checkpoint(config, AffordXNet(config).state_dict(), {}, []))
    return path


@pytest.mark.slow
def test_affordx_backend_runs_in_the_system(tmp_path) -> None:
    """An (untrained) tiny checkpoint through make_backend and the LeafSystem: RGBA in,
    ranked detections at the camera's resolution out, the scenario's threshold kept."""
    path = _untrained_tiny_checkpoint(tmp_path)
    backend = make_backend(AffordXPerception(checkpoint=str(path), score_threshold=0.8))
    assert backend.name == "affordx" and backend.score_threshold == 0.8
    builder = DiagramBuilder()
    system = builder.AddSystem(AffordancePerceptionSystem(backend, "drink water with something"))
    builder.ExportInput(system.GetInputPort("rgb_image"), "rgb")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    image = ImageRgba8U(320, 240)
    image.mutable_data[:] = np.random.default_rng(0).integers(0, 255, (240, 320, 4), np.uint8)
    diagram.GetInputPort("rgb").FixValue(context, image)
    detections = system.GetOutputPort("detections").Eval(system.GetMyContextFromRoot(context))
    assert detections and all(d.mask.shape == (240, 320) for d in detections)
    assert [d.score for d in detections] == sorted((d.score for d in detections), reverse=True)


def test_scenario_selects_the_noun_baseline_and_checks_the_threshold() -> None:
    scenario = load_scenario(REPO / "scenarios" / "smoke.yaml",
                             scenario_text="{perception: !NounPerception {score_threshold: 0.6}}")
    assert isinstance(scenario.perception, NounPerception)
    with pytest.raises(ScenarioError, match="perception.score_threshold"):
        load_scenario(REPO / "scenarios" / "smoke.yaml",
                      scenario_text="{perception: !OraclePerception {score_threshold: 1.5}}")


def test_scenario_picks_the_affordx_head_and_names_an_unknown_one(tmp_path) -> None:
    pytest.importorskip("torch")
    from perception.affordx.inference import DECODES
    from systems.scenario import AFFORDX_DECODES

    assert AFFORDX_DECODES == DECODES  # the schema's copy, kept free of torch
    scenario = load_scenario(REPO / "scenarios" / "smoke.yaml",
                             scenario_text="{perception: !AffordXPerception {decode: queries}}")
    assert scenario.perception.decode == "queries"
    assert AffordXPerception().decode == "auto"
    with pytest.raises(ScenarioError, match=r"perception.decode: unknown head 'boxes' \(known: auto, refined, dense, queries\)"):
        load_scenario(REPO / "scenarios" / "smoke.yaml",
                      scenario_text="{perception: !AffordXPerception {decode: boxes}}")
    path = _untrained_tiny_checkpoint(tmp_path)
    backend = make_backend(AffordXPerception(checkpoint=str(path), decode="queries"))
    assert backend.model.decode == "queries"
    assert make_backend(AffordXPerception(checkpoint=str(path))).model.decode == "dense"  # no refiner
    assert make_backend(AffordXPerception(checkpoint=str(path))).model.tiles == 2  # sliced by default
    assert make_backend(AffordXPerception(checkpoint=str(path), tiles=1)).model.tiles == 1
    with pytest.raises(ScenarioError, match=r"perception.decode: 'refined' needs a checkpoint with a crop refiner"):
        make_backend(AffordXPerception(checkpoint=str(path), decode="refined"))


# ----------------------------------------------------------------------------- Drake system
DESK_SCENE = ("{objects: [{category: laptop, surface: table, xy: [0.0, 0.2]},"
              " {category: mug, surface: table, xy: [0.1, -0.15]},"
              " {category: bottle, surface: table, xy: [-0.15, -0.1]}]}")


@pytest.fixture(scope="module")
def desk_diagram(encoder):
    """The smoke room with a laptop, a mug and a bottle, seen by the head camera, feeding an
    oracle (task from its parameter) and a noun baseline (task from an input port)."""
    scenario = load_scenario(REPO / "scenarios" / "smoke.yaml", scenario_text=DESK_SCENE)
    station = build_station(scenario, resolve_layout(scenario, "smoke.yaml"))
    builder = DiagramBuilder()
    builder.AddNamedSystem("station", station.diagram)
    categories = label_categories(station.labels)
    oracle = add_perception(builder, station.diagram,
                            make_backend(OraclePerception(), categories), name="oracle")
    noun_backend = make_backend(NounPerception(), categories)
    noun_backend.encoder = encoder
    noun = add_perception(builder, station.diagram, noun_backend, name="noun")
    task = builder.AddNamedSystem("task", ConstantValueSource(AbstractValue.Make(
        "carry a laptop with something")))
    builder.Connect(task.get_output_port(), noun.GetInputPort("task"))
    diagram = builder.Build()
    return diagram, diagram.CreateDefaultContext(), oracle, noun


def test_perception_system_oracle_finds_the_laptop(desk_diagram) -> None:
    diagram, context, oracle, _ = desk_diagram
    oracle_context = oracle.GetMyContextFromRoot(context)
    port = oracle.GetOutputPort("detections")
    assert port.Eval(oracle_context) == []  # no sub-task yet
    for task in (NOTES, "stream video with something"):
        oracle.set_task(oracle_context, task)
        detections = port.Eval(oracle_context)
        assert [d.category for d in detections] == ["laptop"], task
        assert detections[0].score > DEFAULT_SCORE_THRESHOLD and detections[0].area > 500
        x0, y0, x1, y1 = detections[0].box
        assert 0 <= x0 < x1 <= 320 and 0 <= y0 < y1 <= 240
    oracle.set_task(oracle_context, "drink water with something")
    assert [d.category for d in port.Eval(oracle_context)] == ["mug", "bottle"]


def test_perception_system_noun_baseline_reads_the_task_port(desk_diagram) -> None:
    diagram, context, oracle, noun = desk_diagram
    detections = noun.GetOutputPort("detections").Eval(noun.GetMyContextFromRoot(context))
    assert detections[0].category == "laptop" and detections[0].score > DEFAULT_SCORE_THRESHOLD
    assert {d.category for d in detections} == {"laptop", "mug", "bottle"}
    # The task it was given is served by bags, none of which is in the room.
    oracle_context = oracle.GetMyContextFromRoot(context)
    oracle.set_task(oracle_context, "carry a laptop with something")
    assert oracle.GetOutputPort("detections").Eval(oracle_context) == []


def test_perception_system_runs_the_backend_once_per_frame_and_task(desk_diagram) -> None:
    diagram, context, oracle, _ = desk_diagram
    oracle_context = oracle.GetMyContextFromRoot(context)
    port = oracle.GetOutputPort("detections")
    oracle.set_task(oracle_context, NOTES)
    port.Eval(oracle_context)
    calls = oracle.predictions
    port.Eval(oracle_context)
    # A new time with the same state renders the same pixels: no new inference.
    context.SetTime(context.get_time() + 0.1)
    port.Eval(oracle_context)
    assert oracle.predictions == calls
    oracle.set_task(oracle_context, "stream video with something")
    port.Eval(oracle_context)
    assert oracle.predictions == calls + 1


def test_perception_system_needs_the_label_image_for_the_oracle(kb) -> None:
    builder = DiagramBuilder()
    system = builder.AddSystem(AffordancePerceptionSystem(Oracle(knowledge_base=kb), NOTES))
    builder.ExportInput(system.GetInputPort("rgb_image"), "rgb")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("rgb").FixValue(context, ImageRgba8U(8, 6))
    with pytest.raises(RuntimeError, match="label_image"):
        system.GetOutputPort("detections").Eval(system.GetMyContextFromRoot(context))


def test_perception_system_reads_frames_while_simulating(desk_diagram) -> None:
    diagram, context, oracle, _ = desk_diagram
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(context.get_time() + 0.05)
    oracle_context = oracle.GetMyContextFromRoot(simulator.get_context())
    oracle.set_task(oracle_context, "stream video with something")
    assert [d.category for d in oracle.GetOutputPort("detections").Eval(oracle_context)] == [
        "laptop"]
