"""Afford-X inference API and checkpoints: round trip, predict outputs, one-line errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from perception.affordance import AffordanceBackend, Detection
from perception.affordx import AffordX, CheckpointError
from perception.affordx.checkpoint import Checkpoint, load_checkpoint, save_checkpoint
from perception.affordx.config import ModelConfig
from perception.affordx.distill import MemoryBank
from perception.affordx.model import AffordXNet

TINY = ModelConfig(d_model=32, heads=2, ffn=64, encoder_layers=1, decoder_layers=2, queries=6,
                   contrastive_dim=16, mask_dim=16, input_width=160, input_height=120)
TASK = "drink water with something"


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory) -> Path:
    torch.manual_seed(0)
    net = AffordXNet(TINY)
    bank = MemoryBank(4, TINY.d_model)
    for i in range(5):
        bank.insert(TASK, torch.randn(TINY.d_model) + i)
    bank.update_centres(2, 10, 0)
    names, tensors = bank.to_tensors(2)
    tensors["bank.task_embeddings"] = torch.nn.functional.normalize(torch.randn(len(names), 384), dim=1)
    path = tmp_path_factory.mktemp("ckpt") / "tiny.safetensors"
    save_checkpoint(path, Checkpoint(TINY, net.state_dict(), tensors, names,
                                     meta={"stage": "distill"}))
    return path


def test_round_trip_keeps_every_tensor(tiny_checkpoint: Path) -> None:
    loaded = load_checkpoint(tiny_checkpoint)
    torch.manual_seed(0)
    reference = AffordXNet(TINY).state_dict()
    assert loaded.model == TINY
    assert set(loaded.weights) == set(reference)
    for key, value in reference.items():
        torch.testing.assert_close(loaded.weights[key], value)
    assert loaded.bank_tasks == [TASK]
    assert loaded.bank["bank.counts"].tolist() == [4]  # a bank of 4 after 5 inserts
    assert loaded.meta["stage"] == "distill"


def test_predict_returns_ranked_detections_at_input_resolution(tiny_checkpoint: Path) -> None:
    model = AffordX.from_checkpoint(tiny_checkpoint)
    assert isinstance(model, AffordanceBackend) and model.name == "affordx"
    rgb = np.random.default_rng(0).integers(0, 255, (90, 200, 3), dtype=np.uint8)
    detections = model.predict(rgb, TASK)
    assert detections, "an untrained model still scores its queries above the floor"
    scores = [d.score for d in detections]
    assert scores == sorted(scores, reverse=True) and min(scores) >= 0.05
    for d in detections:
        assert isinstance(d, Detection) and d.mask.shape == (90, 200)
        x0, y0, x1, y1 = d.box
        assert 0 <= x0 <= x1 <= 200 and 0 <= y0 <= y1 <= 90
    assert model.bank_task(TASK) == TASK
    batch = model.predict_batch([rgb, rgb], [TASK, TASK])
    assert [d.score for d in batch[0]] == pytest.approx(scores, abs=1e-5)


def test_masks_stay_inside_their_boxes_at_the_losses_calibrated_threshold(tiny_checkpoint: Path) -> None:
    from perception.affordx.inference import inside_boxes, mask_logit_threshold

    # focal alpha 0.25: a half-covered pixel is trained towards p = 0.25, i.e. logit log(1/3)
    assert mask_logit_threshold({}) == pytest.approx(np.log(1 / 3))
    assert mask_logit_threshold({"training": {"config": {"loss": {"mask_focal_alpha": 0.5}}}}) == 0.0
    inside = inside_boxes(torch.tensor([[1.0, 2.0, 3.0, 3.0]]), 4, 5)[0]
    assert inside.tolist() == [[False] * 5, [False] * 5, [False, True, True, False, False],
                               [False] * 5]
    model = AffordX.from_checkpoint(tiny_checkpoint)
    model.net.mask_out[0].bias.data.fill_(5.0)  # every mask logit high: masks fill their boxes
    rgb = np.random.default_rng(1).integers(0, 255, (90, 200, 3), dtype=np.uint8)
    detections = model.predict(rgb, TASK)
    assert any(d.mask.any() for d in detections)
    for d in detections:
        x0, y0, x1, y1 = d.box
        ys, xs = np.nonzero(d.mask)
        if len(xs):
            assert xs.min() + 0.5 >= x0 and xs.max() + 0.5 <= x1
            assert ys.min() + 0.5 >= y0 and ys.max() + 0.5 <= y1


def test_non_maximum_suppression_keeps_the_best_of_each_overlapping_group() -> None:
    from perception.affordx.boxes import nms

    boxes = torch.tensor([[0.0, 0, 10, 10], [1, 1, 10, 10], [20, 20, 30, 30], [0, 0, 9, 10],
                          [21, 20, 30, 30]])
    scores = torch.tensor([0.5, 0.9, 0.2, 0.1, 0.3])
    assert nms(boxes, scores, 0.5, 10).tolist() == [1, 4]
    assert nms(boxes, scores, 0.5, 1).tolist() == [1]
    assert nms(boxes, scores, 0.95, 10).tolist() == [1, 0, 4, 2, 3]


def test_dense_decoding_scores_tokens_suppresses_overlaps_and_borrows_query_masks(tiny_checkpoint: Path) -> None:
    model = AffordX.from_checkpoint(tiny_checkpoint)
    assert model.decode == "dense"
    logit = lambda p: float(np.log(p / (1 - p)))  # noqa: E731
    # tokens: two overlapping boxes on the left (the second scores higher), one on the right,
    # one scoring under the floor; cxcywh in [0, 1] of a 100 x 50 image
    dense_boxes = torch.tensor([[[0.2, 0.5, 0.2, 0.4], [0.21, 0.5, 0.2, 0.4],
                                 [0.8, 0.5, 0.2, 0.4], [0.5, 0.5, 0.1, 0.1]]])
    dense_logits = torch.tensor([[[logit(0.9), logit(0.4)], [logit(0.8), logit(0.8)],
                                  [logit(0.6), logit(0.6)], [logit(0.04), logit(0.04)]]])
    query_boxes = torch.tensor([[[0.205, 0.5, 0.2, 0.4], [0.5, 0.1, 0.05, 0.05]]])
    query_masks = torch.full((1, 2, 10, 20), -10.0)
    query_masks[0, 0, :, :3] = 10.0  # the left query's mask: the image's leftmost 15 pixels
    out = {"dense_logits": dense_logits, "dense_boxes": dense_boxes, "boxes": query_boxes,
           "masks": query_masks}
    detections = model._dense_detections(out, 0, (50, 100))
    assert [d.extras["token"] for d in detections] == [1, 2]
    assert [d.score for d in detections] == pytest.approx([0.8, 0.6])
    left, right = detections
    assert left.box == pytest.approx((11.0, 15.0, 31.0, 35.0), abs=1e-4)
    assert left.extras["query"] == 0  # IoU with the left query >= 0.5: its mask, cut to the box
    ys, xs = np.nonzero(left.mask)
    assert xs.min() == 11 and xs.max() == 14 and ys.min() == 15 and ys.max() == 34
    assert right.extras["query"] is None  # no query overlaps it: the filled box
    assert right.mask.sum() == 20 * 20


def test_both_heads_decode_and_an_unknown_one_is_one_line(tiny_checkpoint: Path) -> None:
    rgb = np.random.default_rng(2).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    for decode in ("dense", "queries"):
        detections = AffordX.from_checkpoint(tiny_checkpoint, decode=decode).predict(rgb, TASK)
        assert detections and len(detections) <= TINY.queries
    with pytest.raises(ValueError, match=r"^decode: unknown head 'boxes' \(known: auto, refined, dense, queries\)$"):
        AffordX.from_checkpoint(tiny_checkpoint, decode="boxes")


def test_missing_checkpoint_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="not found") as info:
        AffordX.from_checkpoint(tmp_path / "nothing.safetensors")
    assert "\n" not in str(info.value) and "nothing" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_corrupt_tensors_are_one_line(tiny_checkpoint: Path, tmp_path: Path) -> None:
    (tmp_path / "bad.json").write_text(Path(str(tiny_checkpoint).replace(".safetensors", ".json")).read_text())
    (tmp_path / "bad.safetensors").write_bytes(b"not a tensor file at all")
    with pytest.raises(CheckpointError, match="bad.safetensors: unreadable") as info:
        AffordX.from_checkpoint(tmp_path / "bad.safetensors")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("edit, message", [
    (lambda m: m.update(format_version=99), "format_version 99"),
    (lambda m: m.update(format="other"), "not an Afford-X checkpoint"),
    (lambda m: m["model_config"].update(d_model=48), "shape"),
    (lambda m: m["model_config"].update(colour=1), "does not know"),
])
def test_incompatible_metadata_is_one_line(tiny_checkpoint: Path, tmp_path: Path, edit, message) -> None:
    meta = json.loads(tiny_checkpoint.with_suffix(".json").read_text())
    edit(meta)
    (tmp_path / "x.json").write_text(json.dumps(meta))
    (tmp_path / "x.safetensors").write_bytes(tiny_checkpoint.read_bytes())
    with pytest.raises(CheckpointError, match=message) as info:
        AffordX.from_checkpoint(tmp_path / "x.json")
    assert "\n" not in str(info.value) and "x." in str(info.value)


def test_the_left_out_neighbourhood_never_reads_the_task_itself(tiny_checkpoint: Path) -> None:
    """benchmarks/unseen_neighbourhood.py: a seen task stands in for an unseen one only if
    its own bank row is not among its neighbours."""
    from types import SimpleNamespace

    from benchmarks.unseen_neighbourhood import left_out_neighbourhood

    model = AffordX.from_checkpoint(tiny_checkpoint, unseen_neighbours=1)
    model.task_embeddings = np.eye(3, 384, dtype=np.float32)
    model.bank_tasks = ["a with something", "b with something", "c with something"]
    own = np.zeros(384, np.float32)
    own[:3] = [0.9, 0.4, 0.1]
    model.text = SimpleNamespace(sentence_embeddings=lambda texts: np.stack([own] * len(texts)))
    words = np.eye(3, 384, dtype=np.float32)[::-1].copy()  # first words: c nearest to a's
    np.testing.assert_allclose(left_out_neighbourhood(model, "a with something", "own", words), own)
    np.testing.assert_allclose(left_out_neighbourhood(model, "a with something", "sentence", words),
                               np.eye(3, 384)[1], atol=1e-6)  # b: a itself is left out
    np.testing.assert_allclose(left_out_neighbourhood(model, "a with something", "verb_mix", words),
                               np.eye(3, 384)[2], atol=1e-6)  # c: 0.5 x 0.1 + 0.5 x 0.9


def test_an_unseen_task_reads_as_the_weighted_mean_of_its_nearest_seen_tasks(tiny_checkpoint: Path) -> None:
    model = AffordX.from_checkpoint(tiny_checkpoint, unseen_neighbours=2)
    seen = np.eye(3, 384, dtype=np.float32)  # three seen tasks, orthogonal embeddings
    model.task_embeddings = seen
    model.bank_tasks = ["a with something", "b with something", "c with something"]
    model.bank.centres = {t: torch.zeros(2, TINY.d_model) for t in model.bank_tasks}
    own = np.zeros(384, np.float32)
    own[:3] = [0.9, 0.4, 0.1]
    own /= np.linalg.norm(own)
    mixed = model.seen_neighbourhood("d with something", own)
    similarity = own[:3]
    weights = np.exp((similarity[:2] - similarity[0]) / model.unseen_temperature)
    expected = np.zeros(384)
    expected[:2] = weights / np.linalg.norm(weights)  # the third is not among the two nearest
    np.testing.assert_allclose(mixed, expected, atol=1e-6)
    assert model.seen_neighbourhood("a with something", own) is own  # a seen task keeps its own
    # a checkpoint that records its refiner's tasks: those are the seen ones, bank or not
    model.refiner_tasks = {"d with something"}
    assert model.seen_neighbourhood("d with something", own) is own
    np.testing.assert_allclose(model.seen_neighbourhood("e with something", own), expected, atol=1e-6)
    model.unseen_neighbours = 0
    assert model.seen_neighbourhood("d with something", own) is own
    with pytest.raises(ValueError, match="unseen_neighbours: must be 0 or more"):
        AffordX.from_checkpoint(tiny_checkpoint, unseen_neighbours=-1)
