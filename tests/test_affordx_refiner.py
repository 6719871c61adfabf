"""The crop refiner: window geometry, crops, pasted masks, its losses, checkpoints and decoding."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from perception.affordx import AffordX, CheckpointError
from perception.affordx.checkpoint import load_checkpoint, save_checkpoint
from perception.affordx.config import RefineConfig, RefinerConfig, train_config_from_dict
from perception.affordx.inference import paste_masks, prefer_within_frame
from perception.affordx.refiner import (CropRefiner, crop_windows, from_window, sample_crops,
                                        to_window)
from perception.affordx.refiner_train import (AffordanceTable, CropSet, load_crop_set, ranking_loss,
                                             refiner_losses, save_crop_set, train_refiner)
from perception.affordance import DEFAULT_SCORE_THRESHOLD, Detection
from perception.knowledge import load_knowledge_base
from perception.oracle import rank_score
from tests.affordx_support import one_thread  # noqa: F401 (autouse fixture)
from tests.test_affordx_checkpoint import TASK, tiny_checkpoint  # noqa: F401 (fixture)

SMALL = RefinerConfig(side=64, proposals=5, hidden=32, mask_size=8)


def test_windows_are_square_centred_and_never_tiny() -> None:
    boxes = torch.tensor([[10.0, 20, 30, 60], [0, 0, 2, 2]])
    windows = crop_windows(boxes, RefinerConfig(context=2.0, min_window=24.0))
    sides = windows[:, 2:] - windows[:, :2]
    assert torch.allclose(sides[:, 0], sides[:, 1])
    assert sides[:, 0].tolist() == [80.0, 24.0]  # 2 x the longer side; the floor for a 2 px box
    torch.testing.assert_close((windows[:, :2] + windows[:, 2:]) / 2, (boxes[:, :2] + boxes[:, 2:]) / 2)
    inner = torch.tensor([[0.25, 0.1, 0.5, 0.9]])
    torch.testing.assert_close(to_window(from_window(inner, windows[:1]), windows[:1]), inner)


def test_a_crop_reads_its_window_and_is_zero_outside_the_image() -> None:
    image = torch.zeros(1, 40, 60)
    image[0, 10:20, 30:50] = 200.0  # a bright 20 x 10 block
    crops = sample_crops(image, torch.tensor([[30.0, 10, 50, 20], [0, 0, 20, 10], [50, 30, 70, 50]]), 16)
    assert crops.shape == (3, 1, 16, 16)
    inner = crops[0, 0, 1:-1]  # the edge rows sample half a pixel beyond the block: a blend
    assert torch.allclose(inner, torch.full_like(inner, 200.0))
    assert crops[0, 0, [0, -1]].min() > 100
    assert crops[1].abs().max() == 0
    assert crops[2][0, :8, :8].abs().max() == 0 and crops[2][0, 10:, 10:].abs().max() == 0  # off the image


def test_pasted_masks_land_inside_their_boxes() -> None:
    logits = torch.full((2, 8, 8), -5.0)
    logits[0, :, :4] = 5.0  # the left half of the first window
    windows = torch.tensor([[10.0, 10, 26, 26], [0, 0, 16, 16]])
    boxes = torch.tensor([[12.0, 12, 24, 24], [0, 0, 16, 16]])
    masks = paste_masks(logits, windows, boxes, (30, 40))
    assert masks.shape == (2, 30, 40)
    ys, xs = np.nonzero(masks[0].numpy())
    assert xs.min() == 12 and xs.max() == 17 and ys.min() == 12 and ys.max() == 23
    assert not masks[1].any()


def test_affordance_targets_are_one_over_rank() -> None:
    kb = load_knowledge_base()
    table = AffordanceTable(kb, lambda texts: np.zeros((len(texts), 384), np.float32))
    task = kb.task(TASK)
    t = table.tasks.index(TASK)
    for category, rank in zip(task.categories, task.ranks):
        assert table.table[table.index[category], t] == pytest.approx(1.0 / rank)
    assert table.table[table.index["knife"], t] == 0
    assert t in table.serving[table.index[task.categories[0]]].tolist()


def test_oracle_score_targets_put_every_serving_category_over_the_threshold() -> None:
    kb = load_knowledge_base()
    table = AffordanceTable(kb, lambda texts: np.zeros((len(texts), 384), np.float32), "oracle_score")
    task = kb.task(TASK)
    t = table.tasks.index(TASK)
    targets = [float(table.table[table.index[c], t]) for c in task.categories]
    assert targets == pytest.approx([rank_score(r) for r in task.ranks])
    # the score is sqrt(P(object) x P(affords)): a sure object of any serving rank passes 0.7
    assert min(targets) ** 0.5 > DEFAULT_SCORE_THRESHOLD
    assert targets == sorted(targets, reverse=True)  # the order of preference is kept
    assert table.table[table.index["knife"], t] == 0
    with pytest.raises(ValueError, match="refine.affordance_target: expected one of"):
        AffordanceTable(kb, lambda texts: np.zeros((len(texts), 384), np.float32), "softmax")


def _crop_set(n: int, config: RefinerConfig, categories: list[str | None]) -> CropSet:
    generator = torch.Generator().manual_seed(0)
    side = config.side
    features = {s: torch.randn(n, c, side // s, side // s, generator=generator).half()
                for s, c in ((8, 40), (16, 112), (32, 320))}
    on = torch.tensor([c is not None for c in categories])
    boxes = torch.tensor([[0.3, 0.3, 0.7, 0.7]]).repeat(n, 1)
    masks = torch.zeros(n, config.mask_size, config.mask_size, dtype=torch.uint8)
    masks[:, 2:6, 2:6] = 1
    return CropSet(features, on, boxes, masks, categories)


def test_the_losses_fall_while_fitting_a_small_crop_set() -> None:
    kb = load_knowledge_base()
    rng = np.random.default_rng(0)
    table = AffordanceTable(kb, lambda texts: rng.normal(size=(len(texts), 384)).astype(np.float32))
    categories = (["mug", "knife", None, "pen"] * 8)
    crops = _crop_set(len(categories), SMALL, categories)
    config = RefineConfig(crop=SMALL, batch_size=16)
    refiner = CropRefiner(SMALL)
    rows = torch.arange(len(categories))
    before, terms = refiner_losses(refiner, crops, rows, table, config, np.random.default_rng(1))
    assert set(terms) == {"objectness", "l1", "giou", "mask", "affordance"}
    trained, last = train_refiner(crops, table, config, steps=60, lr=3e-3, progress=False)
    after, _ = refiner_losses(trained, crops, rows, table, config, np.random.default_rng(1))
    assert float(after.detach()) < 0.6 * float(before.detach())
    assert last["total"] < float(before.detach()) and last["seconds"] >= 0


def test_the_ranking_term_prefers_the_serving_crop_of_the_batch() -> None:
    """A refiner that scores a pen crop highest for a writing task gets a lower listwise loss
    than one scoring the mug highest; crops on nothing, or on what does not serve, are targets 0."""
    kb = load_knowledge_base()
    rng = np.random.default_rng(0)
    table = AffordanceTable(kb, lambda texts: rng.normal(size=(len(texts), 384)).astype(np.float32))
    write = table.tasks.index("write notes with something")
    pen, mug = table.index["pen"], table.index["mug"]
    assert table.table[pen, write] > 0 and table.table[mug, write] == 0
    refiner = CropRefiner(SMALL)
    # only the pen crop is an anchor, with the writing task its one serving task
    table.serving[pen] = torch.tensor([write])
    table.serving[table.index["knife"]] = torch.tensor([], dtype=torch.long)
    categories = torch.tensor([pen, -1, table.index["knife"]])
    vectors = torch.randn(3, SMALL.hidden)
    with torch.no_grad():
        refiner.affordance_head[-1].bias.zero_()
    right = ranking_loss(refiner, vectors, categories, table, 8, np.random.default_rng(0))
    assert right is not None and right > 0

    def grid_preferring(row: int):
        def grid(vector, text):
            logits = torch.zeros(len(text), len(vector))
            logits[:, row] = 5.0
            return logits
        return grid

    refiner.affordance_grid = grid_preferring(0)
    on_pen = ranking_loss(refiner, vectors, categories, table, 8, np.random.default_rng(0))
    refiner.affordance_grid = grid_preferring(2)
    on_knife = ranking_loss(refiner, vectors, categories, table, 8, np.random.default_rng(0))
    assert on_pen < 0.05 < 4.0 < on_knife
    assert ranking_loss(refiner, vectors, torch.tensor([-1, -1, -1]), table, 8, rng) is None


def test_the_ranking_term_is_a_loss_term_when_weighted() -> None:
    kb = load_knowledge_base()
    rng = np.random.default_rng(0)
    table = AffordanceTable(kb, lambda texts: rng.normal(size=(len(texts), 384)).astype(np.float32))
    categories = (["mug", "knife", None, "pen"] * 4)
    crops = _crop_set(len(categories), SMALL, categories)
    config = RefineConfig(crop=SMALL, batch_size=16, ranking_weight=0.5, ranking_anchors=4)
    _, terms = refiner_losses(CropRefiner(SMALL), crops, torch.arange(len(categories)), table, config,
                              np.random.default_rng(1))
    assert set(terms) == {"objectness", "l1", "giou", "mask", "affordance", "ranking"}
    assert terms["ranking"] > 0


def test_cached_crops_come_back_only_under_the_same_key(tmp_path: Path) -> None:
    crops = _crop_set(4, SMALL, ["mug", None, "pen", None])
    path = tmp_path / "crops.pt"
    key = {"source_sha256": "abc", "images": [["data", ["a.png"]]], "seed": 0}
    save_crop_set(path, crops, key)
    back = load_crop_set(path, key)
    assert back is not None and back.categories == crops.categories
    assert torch.equal(back.features[16], crops.features[16]) and torch.equal(back.masks, crops.masks)
    assert load_crop_set(path, {**key, "source_sha256": "other"}) is None
    assert load_crop_set(tmp_path / "missing.pt", key) is None


def test_the_serves_output_learns_any_serving_rank_as_one() -> None:
    """With serves_weight, training adds the serves term; its target is 1 for a serving
    category of any rank (a cup under a drinking task: rank 2) and 0 for the rest."""
    kb = load_knowledge_base()
    rng = np.random.default_rng(0)
    table = AffordanceTable(kb, lambda texts: rng.normal(size=(len(texts), 384)).astype(np.float32))
    categories = (["mug", "knife", None, "pen"] * 8)
    crops = _crop_set(len(categories), SMALL, categories)
    config = RefineConfig(crop=SMALL, batch_size=16, serves_weight=1.0)
    trained, last = train_refiner(crops, table, config, steps=300, lr=3e-3, progress=False)
    assert trained.config.serves_head and trained.serves_head is not None and "serves" in last
    rows = torch.arange(len(categories))
    _, terms = refiner_losses(trained, crops, rows, table, config, np.random.default_rng(1))
    assert set(terms) == {"objectness", "l1", "giou", "mask", "affordance", "serves"}
    # a task the mug serves below rank 1: the preference output learns 1 / rank, serves learns 1
    drink = next(t for t in table.tasks if 1 < (kb.rank(t, "mug") or 0))
    mug_rows = torch.tensor([i for i, c in enumerate(categories) if c == "mug"])
    vectors = trained.encode({s: f[mug_rows] for s, f in crops.features.items()})["vector"]
    text = table.embeddings[table.tasks.index(drink)][None].expand(len(mug_rows), -1)
    with torch.no_grad():
        preference, serves = trained.affordance_and_serves(vectors, text)
    serves, preference = float(serves.sigmoid().mean()), float(preference.sigmoid().mean())
    assert serves > preference + 0.25 and preference < 0.6
    # a refiner without the output keeps its old tensors (older checkpoints still load)
    assert not any(k.startswith("serves_head") for k in CropRefiner(SMALL).state_dict())


def _detection(serves: float, preference: float) -> Detection:
    return Detection((0, 0, 1, 1), np.zeros((2, 2), bool), serves, extras={"affordance": preference})


def test_preference_decides_only_between_the_serving_objects_of_a_frame() -> None:
    cup_alone = prefer_within_frame([_detection(0.9, 0.45), _detection(0.3, 0.02)])
    assert cup_alone[0].score == pytest.approx(0.9)  # the best in view keeps its serves score
    # a stranger with a high preference but a low serves score sets nothing: it is not in the pool
    assert prefer_within_frame([_detection(0.9, 0.45), _detection(0.5, 0.95)])[0].score == pytest.approx(0.9)
    cup, mug = prefer_within_frame([_detection(0.92, 0.45), _detection(0.88, 0.9)])[::-1]
    assert mug.score == pytest.approx(0.88) and mug.extras["relative_preference"] == 1.0
    assert cup.score == pytest.approx(0.92 * 0.5 ** 0.5) and cup.score < DEFAULT_SCORE_THRESHOLD
    assert cup.extras["serves_score"] == pytest.approx(0.92)
    nothing = [_detection(0.6, 0.3), _detection(0.4, 0.5)]
    assert prefer_within_frame(nothing) == nothing  # nothing passes: the frame is left alone


def test_a_checkpoint_with_a_serves_output_scores_serves_then_preference(tiny_checkpoint: Path, tmp_path: Path) -> None:  # noqa: F811
    two = dataclasses.replace(SMALL, serves_head=True)
    path = _with_refiner(tiny_checkpoint, tmp_path, two)
    model = AffordX.from_checkpoint(path)
    assert model.refiner.serves_head is not None
    rgb = np.random.default_rng(3).integers(0, 255, (90, 200, 3), dtype=np.uint8)
    detections = model.predict(rgb, TASK)
    assert detections and [d.score for d in detections] == sorted((d.score for d in detections), reverse=True)
    for d in detections:
        serves = np.sqrt(d.extras["objectness"] * d.extras["serves"])
        assert d.extras.get("serves_score", d.score) == pytest.approx(serves, rel=1e-5)
    with pytest.raises(ValueError, match="refine.crop.serves_head: set refine.serves_weight > 0"):
        train_config_from_dict({"refine": {"crop": {"serves_head": True}}}, "c.yaml")


def _with_refiner(source: Path, folder: Path, config: RefinerConfig = SMALL) -> Path:
    checkpoint = load_checkpoint(source)
    torch.manual_seed(0)
    checkpoint.refiner = CropRefiner(config).state_dict()
    checkpoint.meta["refiner"] = {"config": dataclasses.asdict(config), "training": {}}
    path = folder / "refined.safetensors"
    save_checkpoint(path, checkpoint)
    return path


def test_a_checkpoint_with_a_refiner_decodes_refined_by_default(tiny_checkpoint: Path, tmp_path: Path) -> None:  # noqa: F811
    path = _with_refiner(tiny_checkpoint, tmp_path)
    model = AffordX.from_checkpoint(path)
    assert model.decode == "refined" and model.refiner.config == SMALL
    rgb = np.random.default_rng(3).integers(0, 255, (90, 200, 3), dtype=np.uint8)
    detections = model.predict(rgb, TASK)
    assert detections and len(detections) <= SMALL.proposals
    scores = [d.score for d in detections]
    assert scores == sorted(scores, reverse=True)
    for d in detections:
        assert d.mask.shape == (90, 200) and d.mask.dtype == bool
        x0, y0, x1, y1 = d.box
        assert 0 <= x0 <= x1 <= 200 and 0 <= y0 <= y1 <= 90
        assert d.score == pytest.approx(np.sqrt(d.extras["objectness"] * d.extras["affordance"]), rel=1e-5)
    assert AffordX.from_checkpoint(path, decode="dense").predict(rgb, TASK)
    with pytest.raises(ValueError, match=r"^decode: 'refined' needs a checkpoint with a crop refiner"):
        AffordX.from_checkpoint(tiny_checkpoint, decode="refined")


def test_a_refiner_that_does_not_fit_its_config_is_one_line(tiny_checkpoint: Path, tmp_path: Path) -> None:  # noqa: F811
    path = _with_refiner(tiny_checkpoint, tmp_path)
    meta_path = path.with_suffix(".json")
    meta = json.loads(meta_path.read_text())
    meta["refiner"]["config"]["hidden"] = 48
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=r"refined.safetensors: refiner weights do not fit refiner.config"):
        AffordX.from_checkpoint(path)
    meta["refiner"]["config"]["blur"] = 1
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=r"refiner.config has fields this code does not know: \['blur'\]"):
        AffordX.from_checkpoint(path)
    del meta["refiner"]
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match=r"refined.json: refiner tensors without a refiner.config field"):
        AffordX.from_checkpoint(path)
