"""AP@0.5 of task-oriented detection, computed the way TOIST and Afford-X report it.

Per task there is one class, the task's preferred object: detections of a task's images are
matched against that task's positive ground truth only, at IoU >= 0.5, and AP is COCO's
101-point interpolated precision. The task AP is averaged over tasks (mAP). This is our own
numpy implementation of what ``pycocotools.cocoeval.COCOeval`` does with ``iouThrs=[0.5]``
on a crowd-free single-class set; ``tests/test_affordx_metrics.py`` checks the two agree,
including the order of ties, so figures from here and from pycocotools are interchangeable.

Work is split in two steps as COCOeval does: :func:`match_image` turns one image's IoUs and
scores into matched / unmatched detections (small, so a whole test split fits in memory),
and :func:`average_precision` accumulates the images of one task.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

IOU_THRESHOLD = 0.5
MAX_DETECTIONS = 100  # per image, COCO's default for AP
RECALL_THRESHOLDS = np.linspace(0.0, 1.0, 101)


def box_iou_xywh(detections: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """IoU of (D, 4) and (G, 4) [x, y, w, h] boxes as a (D, G) array.

    Written with pycocotools' arithmetic (no +1 pixel convention, doubles) so thresholds fall
    on the same side for boxes that touch 0.5 exactly.
    """
    d = np.asarray(detections, dtype=np.float64).reshape(-1, 4)[:, None, :]
    g = np.asarray(targets, dtype=np.float64).reshape(-1, 4)[None, :, :]
    w = np.minimum(d[..., 0] + d[..., 2], g[..., 0] + g[..., 2]) - np.maximum(d[..., 0], g[..., 0])
    h = np.minimum(d[..., 1] + d[..., 3], g[..., 1] + g[..., 3]) - np.maximum(d[..., 1], g[..., 1])
    overlap = (w > 0) & (h > 0)
    inter = np.where(overlap, w * h, 0.0)
    union = d[..., 2] * d[..., 3] + g[..., 2] * g[..., 3] - inter
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(overlap, inter / np.where(overlap, union, 1.0), 0.0)


def mask_iou(detections: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """IoU of (D, H, W) and (G, H, W) bool masks as a (D, G) array (0 where nothing overlaps)."""
    if len(detections) == 0 or len(targets) == 0:
        return np.zeros((len(detections), len(targets)))
    d = np.asarray(detections, dtype=bool).reshape(len(detections), -1)
    g = np.asarray(targets, dtype=bool).reshape(len(targets), -1)
    if d.shape[1] != g.shape[1]:
        raise ValueError(f"mask_iou: detection masks have {d.shape[1]} pixels, targets {g.shape[1]}")
    # Pixel counts are integers far below 2**53, so float64 products are exact.
    inter = d.astype(np.float64) @ g.astype(np.float64).T
    union = d.sum(1)[:, None] + g.sum(1)[None, :] - inter
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(inter > 0, inter / np.where(union > 0, union, 1.0), 0.0)


def score_order(scores: Sequence[float], max_dets: int = MAX_DETECTIONS) -> np.ndarray:
    """Indices of the ``max_dets`` best detections, highest score first, ties in input order."""
    return np.argsort(-np.asarray(scores, dtype=np.float64), kind="mergesort")[:max_dets]


@dataclass(frozen=True)
class ImageMatches:
    """One image of one task after matching: what accumulation needs, nothing more."""

    image_id: int
    scores: np.ndarray  # (D,) kept detections, highest first
    matched: np.ndarray  # (D,) bool: the detection took an unmatched positive at the threshold
    positives: int  # positive ground-truth objects in the image

    @property
    def empty(self) -> bool:
        """No positives and no detections: COCOeval leaves such an image out."""
        return self.positives == 0 and len(self.scores) == 0


def match_image(image_id: int, scores: Sequence[float], ious: np.ndarray,
                iou_threshold: float = IOU_THRESHOLD, max_dets: int = MAX_DETECTIONS) -> ImageMatches:
    """Greedy matching in score order; ``ious`` is (D, G) in the detections' input order.

    Each detection takes the still-unmatched positive it overlaps most (at least
    ``iou_threshold``; among equal IoUs the later positive, as COCOeval's loop does).
    """
    scores = np.asarray(scores, dtype=np.float64)
    ious = np.asarray(ious, dtype=np.float64)
    if ious.ndim != 2 or ious.shape[0] != len(scores):
        raise ValueError(f"match_image: ious must be (detections, targets), got {ious.shape} "
                         f"for {len(scores)} scores")
    order = score_order(scores, max_dets)
    ious = ious[order]
    taken = np.zeros(ious.shape[1], dtype=bool)
    matched = np.zeros(len(order), dtype=bool)
    limit = min(iou_threshold, 1 - 1e-10)
    for d in range(len(order)):
        best, best_iou = -1, limit
        for g in range(ious.shape[1]):
            if taken[g] or ious[d, g] < best_iou:
                continue
            best, best_iou = g, ious[d, g]
        if best >= 0:
            taken[best] = True
            matched[d] = True
    return ImageMatches(int(image_id), scores[order], matched, int(ious.shape[1]))


def average_precision(images: Iterable[ImageMatches]) -> float | None:
    """COCO's 101-point interpolated AP over a task's images; None when it has no positives.

    Images are pooled in image-id order and their detections sorted by score with a stable
    sort, which fixes the order of tied scores exactly as COCOeval does.
    """
    kept = sorted((m for m in images if not m.empty), key=lambda m: m.image_id)
    positives = sum(m.positives for m in kept)
    if positives == 0:
        return None
    scores = np.concatenate([m.scores for m in kept])
    matched = np.concatenate([m.matched for m in kept])
    order = np.argsort(-scores, kind="mergesort")
    matched = matched[order]
    tp = np.cumsum(matched).astype(np.float64)
    fp = np.cumsum(~matched).astype(np.float64)
    if len(tp) == 0:
        return 0.0  # positives but no detections
    recall = tp / positives
    precision = tp / (tp + fp + np.spacing(1))
    # Make precision non-increasing from the right (the interpolated envelope).
    precision = np.maximum.accumulate(precision[::-1])[::-1]
    at = np.searchsorted(recall, RECALL_THRESHOLDS, side="left")
    sampled = np.where(at < len(precision), precision[np.minimum(at, len(precision) - 1)], 0.0)
    return float(sampled.mean())


def mean_defined(values: Iterable[float | None]) -> float | None:
    """Mean of the values that are defined (tasks without positives have no AP)."""
    kept = [v for v in values if v is not None]
    return float(np.mean(kept)) if kept else None
