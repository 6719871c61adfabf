"""Afford-X losses, matching and distillation parts on hand-made cases, and a tiny overfit."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from perception.affordx.boxes import cxcywh_to_xyxy, elementwise_giou, pairwise_giou, pairwise_iou
from perception.affordx.config import LossConfig, ModelConfig
from perception.affordx.distill import MemoryBank, kmeans, soft_binary_target_loss
from perception.affordx.losses import criterion, dice_loss, sigmoid_focal
from perception.affordx.matching import assign, match_queries
from perception.affordx.model import AffordXNet, scores_from_logits
from tests.affordx_support import one_thread  # noqa: F401 (autouse fixture)

TINY = ModelConfig(d_model=32, heads=2, ffn=64, encoder_layers=1, decoder_layers=2, queries=6,
                   contrastive_dim=16, mask_dim=16, input_width=160, input_height=120, max_text_len=8)


def test_hungarian_assignment_on_a_hand_case() -> None:
    # The greedy choice (query 0 -> target 0, cost 1) forces query 1 onto target 1 (cost 10);
    # the optimum pairs them crosswise (2 + 3 = 5).
    cost = torch.tensor([[1.0, 2.0], [3.0, 10.0], [9.0, 9.0]])
    rows, cols = assign(cost)
    assert sorted(zip(rows.tolist(), cols.tolist())) == [(0, 1), (1, 0)]


def test_matching_prefers_the_query_on_the_box_and_the_phrase() -> None:
    boxes = torch.tensor([[[0.2, 0.2, 0.1, 0.1], [0.7, 0.7, 0.2, 0.2], [0.5, 0.5, 0.9, 0.9]]])
    logits = torch.zeros(1, 3, 5)
    logits[0, 2, 1] = 8.0  # query 2 is sure about the phrase but its box is wrong
    span = torch.tensor([False, True, False, False])
    target = {"boxes": torch.tensor([[0.7, 0.7, 0.2, 0.2]]), "span": span}
    (rows, cols), = match_queries(logits, boxes, [target], 1.0, 5.0, 2.0)
    assert rows.tolist() == [1] and cols.tolist() == [0]


def test_iou_and_giou_values() -> None:
    a = torch.tensor([[0.0, 0.0, 2.0, 2.0]])
    b = torch.tensor([[1.0, 1.0, 3.0, 3.0], [4.0, 0.0, 6.0, 2.0]])
    iou, _ = pairwise_iou(a, b)
    torch.testing.assert_close(iou, torch.tensor([[1 / 7, 0.0]]))
    # disjoint boxes: IoU 0, hull 6 x 2 = 12, union 8 -> GIoU = -4/12
    torch.testing.assert_close(pairwise_giou(a, b)[0, 1], torch.tensor(-1 / 3))
    torch.testing.assert_close(elementwise_giou(a.expand(2, 4), b), pairwise_giou(a, b)[0])
    torch.testing.assert_close(cxcywh_to_xyxy(torch.tensor([0.5, 0.5, 0.2, 0.4])),
                               torch.tensor([0.4, 0.3, 0.6, 0.7]))


def test_focal_and_dice_reward_the_right_mask() -> None:
    target = torch.tensor([[1.0, 1.0, 0.0, 0.0]])
    good, bad = torch.tensor([[6.0, 6.0, -6.0, -6.0]]), -torch.tensor([[6.0, 6.0, -6.0, -6.0]])
    assert dice_loss(good, target) < 0.01 < 0.7 < dice_loss(bad, target)
    assert sigmoid_focal(good, target).sum() < 0.01 < sigmoid_focal(bad, target).sum()


def test_kmeans_finds_separated_clusters() -> None:
    rng = np.random.default_rng(0)
    centres = np.array([[0, 0], [10, 0], [0, 10]], np.float32)
    points = torch.from_numpy(np.concatenate([c + rng.normal(0, 0.3, (20, 2)) for c in centres]).astype(np.float32))
    found = kmeans(points, 3, 50, seed=1).numpy()
    for c in centres:
        assert np.min(np.linalg.norm(found - c, axis=1)) < 0.3
    assert len(kmeans(points[:2], 3, 10, 0)) == 2  # never more centres than points


def test_memory_bank_evicts_the_nearest_neighbour() -> None:
    bank = MemoryBank(size=3, dim=2)
    for point in ([0, 0], [5, 0], [0, 5]):
        bank.insert("Drink water with something", torch.tensor(point, dtype=torch.float32))
    bank.insert("drink water with something", torch.tensor([4.0, 1.0]))  # nearest: [5, 0]
    rows = sorted(bank.features["drink water with something"].tolist())
    assert rows == [[0.0, 0.0], [0.0, 5.0], [4.0, 1.0]]
    bank.update_centres(k=3, iters=5, seed=0)
    chosen, found = bank.select(["drink water with something", "unknown task"],
                                torch.tensor([[0.1, 4.0], [0.0, 0.0]]))
    assert found.tolist() == [True, False]
    torch.testing.assert_close(chosen[0], torch.tensor([0.0, 5.0]))
    names, tensors = bank.to_tensors(3)
    again = MemoryBank.from_tensors(names, tensors, 3, 2)
    torch.testing.assert_close(again.centres[names[0]], bank.centres[names[0]])


def test_soft_binary_target_loss_is_zero_for_identical_and_positive_otherwise() -> None:
    torch.manual_seed(0)  # the result must not depend on which tests ran before
    logits = torch.randn(2, 4, 6)
    boxes = torch.rand(2, 4, 4) * 0.5 + 0.2
    same = soft_binary_target_loss({"logits": logits, "boxes": boxes}, {"logits": logits, "boxes": boxes}, 5, 2)
    assert float(same) == pytest.approx(0.0, abs=1e-6)
    other = soft_binary_target_loss({"logits": logits, "boxes": boxes},
                                    {"logits": -logits, "boxes": boxes.flip(1)}, 5, 2)
    assert float(other) > 0.01


def _synthetic_batch(batch: int):
    torch.manual_seed(1)
    features = {8: torch.randn(batch, 40, 15, 20), 16: torch.randn(batch, 112, 8, 10),
                32: torch.randn(batch, 320, 4, 5)}
    text = torch.randn(batch, 6, 384)
    mask = torch.ones(batch, 6, dtype=torch.bool)
    objects = torch.zeros(batch, 6, dtype=torch.bool)
    objects[:, 4] = True
    targets = []
    for b in range(batch):
        box = torch.tensor([[0.3 + 0.1 * b, 0.5, 0.2, 0.3]])
        m = torch.zeros(1, 15, 20)
        m[0, 5:10, 4:10] = 1.0
        span = torch.zeros(TINY.max_text_len, dtype=torch.bool)
        span[4] = True
        targets.append({"boxes": box, "masks": m, "all_boxes": box, "all_masks": m,
                        "all_positive": torch.tensor([True]), "span": span})
    text_batch = {"text": text, "text_mask": mask, "verb_index": torch.ones(batch, dtype=torch.long),
                  "object_tokens": objects}
    return features, text_batch, targets


def test_every_output_has_its_shape_and_a_tiny_overfit_lowers_every_loss() -> None:
    torch.manual_seed(0)
    net = AffordXNet(TINY)
    features, text, targets = _synthetic_batch(2)
    out = net(features, **text)
    assert out["logits"].shape == (2, 6, TINY.max_text_len + 1)
    assert out["boxes"].shape == (2, 6, 4) and out["masks"].shape == (2, 6, 15, 20)
    assert len(out["aux"]) == TINY.decoder_layers - 1
    assert out["object_feature"].shape == (2, TINY.d_model)
    assert out["dense_logits"].shape == (2, 20, 2)
    optimizer = torch.optim.AdamW(net.parameters(), lr=2e-3)
    first = None
    for _ in range(100):
        total, terms, _ = criterion(net(features, **text), targets, LossConfig())
        first = first or terms
        optimizer.zero_grad()
        total.backward()
        optimizer.step()
    for key in ("token", "l1", "giou", "dice", "dense"):
        assert terms[key] < 0.7 * first[key], (key, first[key], terms[key])
    out = net(features, **text)
    best = scores_from_logits(out["logits"]).argmax(1)
    for b in range(2):
        predicted = cxcywh_to_xyxy(out["boxes"][b, best[b]])[None]
        assert pairwise_iou(predicted, cxcywh_to_xyxy(targets[b]["boxes"]))[0][0, 0] > 0.5
