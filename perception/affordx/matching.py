"""Hungarian matching of predictions to targets (DETR's set assignment) with scipy."""

from __future__ import annotations

import numpy as np
import torch
from scipy.optimize import linear_sum_assignment

from perception.affordx.boxes import cxcywh_to_xyxy, pairwise_giou


def assign(cost: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-cost one-to-one assignment of a [Q, N] cost matrix: (query rows, target cols)."""
    if cost.numel() == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    rows, cols = linear_sum_assignment(cost.detach().cpu().numpy())
    return rows.astype(np.int64), cols.astype(np.int64)


def box_cost(pred: torch.Tensor, target: torch.Tensor, w_l1: float, w_giou: float) -> torch.Tensor:
    """[Q, N] cost of boxes in cxcywh: weighted L1 minus weighted GIoU."""
    l1 = torch.cdist(pred, target, p=1)
    giou = pairwise_giou(cxcywh_to_xyxy(pred), cxcywh_to_xyxy(target))
    return w_l1 * l1 - w_giou * giou


@torch.no_grad()
def match_queries(logits: torch.Tensor, boxes: torch.Tensor, targets: list[dict],
                  w_token: float, w_l1: float, w_giou: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per sample: queries assigned to its positive targets.

    ``logits`` [B, Q, L+1] over text positions (+ no-object), ``boxes`` [B, Q, 4] cxcywh; each
    target dict holds ``boxes`` [N, 4] and ``span`` [L] (the object phrase's positions). The
    token cost is minus the probability mass a query puts on the span (MDETR's choice).
    """
    probs = logits.softmax(-1)
    result = []
    for b, target in enumerate(targets):
        if len(target["boxes"]) == 0:
            result.append((np.zeros(0, np.int64), np.zeros(0, np.int64)))
            continue
        span = target["span"].to(probs.dtype)
        on_span = (probs[b, :, :-1] * span[None, :]).sum(-1, keepdim=True)
        cost = box_cost(boxes[b], target["boxes"], w_l1, w_giou) - w_token * on_span
        result.append(assign(cost))
    return result
