"""Our AP@0.5 (perception.affordx.metrics) equals pycocotools' COCOeval on the same predictions."""

from __future__ import annotations

import contextlib
import io

import numpy as np
import pytest
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval

from perception.affordx.metrics import (
    average_precision,
    box_iou_xywh,
    mask_iou,
    match_image,
    mean_defined,
)
from perception.datasets.simaff import bbox_xywh, mask_to_rle

H, W = 36, 48


def _blob(rng: np.random.Generator) -> np.ndarray:
    """A random filled rectangle with a few pixels knocked out (not box-shaped)."""
    x0, y0 = int(rng.integers(0, W - 6)), int(rng.integers(0, H - 6))
    x1, y1 = int(rng.integers(x0 + 3, W + 1)), int(rng.integers(y0 + 3, H + 1))
    mask = np.zeros((H, W), dtype=bool)
    mask[y0:y1, x0:x1] = True
    mask &= rng.random((H, W)) > 0.1
    mask[y0, x0] = True
    return mask


def _shifted(mask: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.roll(mask, (int(rng.integers(-3, 4)), int(rng.integers(-3, 4))), axis=(0, 1))


def _synthetic(seed: int, images: int = 12):
    """Ground truth (positives only, category 1) and predictions with ties and misses."""
    rng = np.random.default_rng(seed)
    gt = {img: [_blob(rng) for _ in range(int(rng.choice([0, 0, 1, 1, 2, 3])))]
          for img in range(1, images + 1)}
    preds = {}
    for img, masks in gt.items():
        dets = []
        for mask in masks:
            if rng.random() < 0.8:
                m = _shifted(mask, rng)
                box = np.array(bbox_xywh(mask)) + rng.normal(0, 1.5, 4)
                dets.append((m, box))
        for _ in range(int(rng.integers(0, 4))):  # false positives (some duplicates of a target)
            m = _shifted(masks[0], rng) if masks and rng.random() < 0.4 else _blob(rng)
            dets.append((m, np.array(bbox_xywh(m)) + rng.normal(0, 1.0, 4)))
        if rng.random() < 0.1:
            dets.append((np.zeros((H, W), bool), np.array([1.0, 1.0, 5.0, 5.0])))
        # Scores on a coarse grid: many ties, whose order COCOeval fixes by input order.
        preds[img] = [(m, np.abs(b), float(rng.integers(1, 6)) / 5) for m, b in dets]
    return gt, preds


def _coco_ap(gt, preds, iou_type: str) -> float:
    images = [{"id": i, "width": W, "height": H} for i in gt]
    annotations = []
    for img, masks in gt.items():
        for mask in masks:
            annotations.append({"id": len(annotations) + 1, "image_id": img, "category_id": 1,
                                "bbox": bbox_xywh(mask), "area": int(mask.sum()), "iscrowd": 0,
                                "segmentation": mask_to_rle(mask)})
    with contextlib.redirect_stdout(io.StringIO()):
        coco = COCO()
        coco.dataset = {"images": images, "annotations": annotations,
                        "categories": [{"id": 1, "name": "preferred"}]}
        coco.createIndex()
        results = [{"image_id": img, "category_id": 1, "bbox": [float(v) for v in box],
                    "score": score, "segmentation": mask_to_rle(mask)}
                   for img, dets in preds.items() for mask, box, score in dets]
        evaluator = COCOeval(coco, coco.loadRes(results), iou_type)
        evaluator.params.iouThrs = np.array([0.5])
        evaluator.evaluate()
        evaluator.accumulate()
    precision = evaluator.eval["precision"][0, :, 0, 0, -1]
    return float(precision.mean()) if (precision > -1).any() else -1.0


def _our_ap(gt, preds, iou_type: str) -> float | None:
    matches = []
    for img in gt:
        targets = gt[img]
        dets = preds.get(img, [])
        scores = [s for _, _, s in dets]
        if iou_type == "bbox":
            ious = box_iou_xywh(np.array([b for _, b, _ in dets]).reshape(-1, 4),
                                np.array([bbox_xywh(m) for m in targets]).reshape(-1, 4))
        else:
            ious = mask_iou(np.array([m for m, _, _ in dets]).reshape(-1, H, W),
                            np.array(targets).reshape(-1, H, W))
        matches.append(match_image(img, scores, ious))
    return average_precision(matches)


@pytest.mark.parametrize("iou_type", ["bbox", "segm"])
@pytest.mark.parametrize("seed", range(12))
def test_ap_equals_pycocotools(seed: int, iou_type: str) -> None:
    gt, preds = _synthetic(seed)
    ours = _our_ap(gt, preds, iou_type)
    assert ours is not None
    assert ours == pytest.approx(_coco_ap(gt, preds, iou_type), abs=1e-12)


def test_images_in_any_order_give_the_same_ap() -> None:
    gt, preds = _synthetic(3)
    reference = _our_ap(gt, preds, "segm")
    shuffled = dict(reversed(list(gt.items())))
    assert _our_ap(shuffled, preds, "segm") == reference


@pytest.mark.parametrize("iou_type", ["bbox", "segm"])
def test_task_without_positives_has_no_ap(iou_type: str) -> None:
    rng = np.random.default_rng(0)
    gt = {1: [], 2: []}
    preds = {1: [(_blob(rng), np.array([2.0, 2.0, 10.0, 10.0]), 0.9)]}
    assert _coco_ap(gt, preds, iou_type) == -1.0
    assert _our_ap(gt, preds, iou_type) is None
    assert mean_defined([None, 50.0, None, 100.0]) == 75.0
    assert mean_defined([None]) is None


def test_no_predictions_give_zero_and_perfect_ones_give_one() -> None:
    gt, _ = _synthetic(5)
    assert _our_ap(gt, {}, "segm") == 0.0
    perfect = {img: [(m, np.array(bbox_xywh(m)), 1.0) for m in masks] for img, masks in gt.items()}
    assert _our_ap(gt, perfect, "bbox") == 1.0
    assert _our_ap(gt, perfect, "segm") == 1.0
    # A duplicate of every target is a false positive after the true one: AP stays 1 only
    # when it ranks below every true positive.
    doubled = {img: dets + [(m, b, 0.5) for m, b, _ in dets] for img, dets in perfect.items()}
    assert _our_ap(gt, doubled, "segm") == 1.0
    flipped = {img: [(m, b, 0.5) for m, b, _ in dets] + [(m, b, 1.0) for m, b, _ in dets]
               for img, dets in perfect.items()}
    assert _our_ap(gt, flipped, "segm") == 1.0  # identical duplicates: the first still matches
    assert _our_ap(gt, flipped, "segm") == pytest.approx(_coco_ap(gt, flipped, "segm"), abs=1e-12)


def test_iou_helpers() -> None:
    a = np.zeros((4, 4), bool)
    a[:2, :2] = True
    b = np.zeros((4, 4), bool)
    b[:2, :] = True
    assert mask_iou(a[None], b[None])[0, 0] == pytest.approx(0.5)
    assert mask_iou(np.zeros((1, 4, 4), bool), b[None])[0, 0] == 0.0
    assert mask_iou(np.zeros((0, 4, 4), bool), b[None]).shape == (0, 1)
    assert box_iou_xywh(np.array([[0, 0, 2, 2]]), np.array([[1, 0, 2, 2], [5, 5, 1, 1]])).tolist() == [[1 / 3, 0.0]]
    with pytest.raises(ValueError, match="pixels"):
        mask_iou(a[None], np.zeros((1, 3, 3), bool))
