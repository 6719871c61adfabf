"""The paper's simulated protocol: one object that affords the task among two that do not.

A three-candidate dataset is an ordinary SimAff dataset generated with only SCSO scenes,
exactly two distractors and every object visible
(``assets/datasets/simaff_three_candidates.yaml``). Besides mAP it is scored by top-1
success: the backend's best-scoring detection must be the affording object, i.e. its mask
overlaps that object's mask with IoU >= 0.5. No detection at all is a failure.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from perception.affordx.metrics import IOU_THRESHOLD, mask_iou, score_order

PROTOCOL = "three_candidates"


def is_three_candidate_config(config: Mapping[str, Any]) -> bool:
    """Whether a dataset's recorded config (dataset.json ``config``) makes three-candidate scenes."""
    ratios = {k: v for k, v in dict(config.get("composition_ratios", {})).items() if v > 0}
    return set(ratios) == {"SCSO"} and list(config.get("distractors", [])) == [2, 2]


def top1_iou(scores: np.ndarray, masks: np.ndarray, targets: np.ndarray) -> float:
    """IoU of the top-scoring detection's mask with the best-overlapping target mask (0 if none)."""
    if len(scores) == 0 or len(targets) == 0:
        return 0.0
    best = int(score_order(scores, 1)[0])
    return float(mask_iou(masks[best:best + 1], targets).max())


def top1_success(scores: np.ndarray, masks: np.ndarray, targets: np.ndarray,
                 iou_threshold: float = IOU_THRESHOLD) -> bool:
    return top1_iou(scores, masks, targets) >= iou_threshold
