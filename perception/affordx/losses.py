"""Afford-X's training losses: soft-token, L1, GIoU, Dice, focal, contrastive alignment, aux.

Each sample's target holds the positive objects (the preferred serving category present) as
normalised cxcywh boxes and coarse masks, the object phrase's token positions (``span``), and
every annotated object (``all_boxes``/``all_masks``) for the encoder's dense proposal loss.
The dense loss gives each target many positives (every stride-16/32 token its mask covers):
one of the tricks that lets a DETR-style model converge in minutes on a CPU.
"""

from __future__ import annotations

import torch
from torch.nn import functional as F

from perception.affordx.boxes import cxcywh_to_xyxy, elementwise_giou
from perception.affordx.config import LossConfig
from perception.affordx.matching import match_queries


def sigmoid_focal(logits: torch.Tensor, targets: torch.Tensor, alpha: float = 0.25,
                  gamma: float = 2.0) -> torch.Tensor:
    """Element-wise focal loss (RetinaNet) on logits."""
    prob = logits.sigmoid()
    ce = F.binary_cross_entropy_with_logits(logits, targets, reduction="none")
    p_t = prob * targets + (1 - prob) * (1 - targets)
    loss = ce * (1 - p_t) ** gamma
    return loss * (alpha * targets + (1 - alpha) * (1 - targets))


def dice_loss(logits: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
    """1 - Dice per mask, [N, H*W] -> [N]."""
    prob = logits.sigmoid()
    numerator = 2 * (prob * targets).sum(-1)
    return 1 - (numerator + 1) / (prob.sum(-1) + targets.sum(-1) + 1)


def soft_token_loss(logits: torch.Tensor, targets: list[dict], matches, no_object_weight: float):
    """Cross-entropy against a uniform distribution over the object phrase (matched queries)
    or the no-object slot (the rest), down-weighting the many no-object queries."""
    batch, queries, slots = logits.shape
    target = torch.zeros_like(logits)
    target[..., -1] = 1.0
    weight = torch.full((batch, queries), no_object_weight, device=logits.device)
    for b, (rows, _) in enumerate(matches):
        if len(rows):
            span = targets[b]["span"].to(logits.dtype)
            target[b, rows] = 0.0
            target[b, rows, :-1] = span / span.sum().clamp(min=1.0)
            weight[b, rows] = 1.0
    loss = -(target * logits.log_softmax(-1)).sum(-1)
    return (loss * weight).sum() / weight.sum().clamp(min=1.0)


def box_losses(boxes: torch.Tensor, targets: list[dict], matches) -> tuple[torch.Tensor, torch.Tensor]:
    pred = [boxes[b, rows] for b, (rows, _) in enumerate(matches)]
    gold = [targets[b]["boxes"][cols] for b, (_, cols) in enumerate(matches)]
    pred, gold = torch.cat(pred), torch.cat(gold)
    n = max(len(gold), 1)
    if len(gold) == 0:
        zero = boxes.sum() * 0.0
        return zero, zero
    l1 = F.l1_loss(pred, gold, reduction="sum") / n
    giou = (1 - elementwise_giou(cxcywh_to_xyxy(pred), cxcywh_to_xyxy(gold))).sum() / n
    return l1, giou


def mask_losses(masks: torch.Tensor, targets: list[dict], matches,
                alpha: float = 0.25) -> tuple[torch.Tensor, torch.Tensor]:
    pred = [masks[b, rows] for b, (rows, _) in enumerate(matches)]
    gold = [targets[b]["masks"][cols] for b, (_, cols) in enumerate(matches)]
    pred, gold = torch.cat(pred), torch.cat(gold)
    if len(gold) == 0:
        zero = masks.sum() * 0.0
        return zero, zero
    if gold.shape[-2:] != pred.shape[-2:]:
        gold = F.interpolate(gold[:, None], size=pred.shape[-2:], mode="bilinear",
                             align_corners=False)[:, 0]
    pred, gold = pred.flatten(1), gold.flatten(1)
    focal = sigmoid_focal(pred, gold, alpha).mean(1).sum() / len(gold)
    return focal, dice_loss(pred, gold).sum() / len(gold)


def contrastive_loss(out: dict, targets: list[dict], matches, temperature: float) -> torch.Tensor:
    """MDETR's contrastive alignment: a matched query with its phrase tokens, and each phrase
    token with the queries matched to it, against all other tokens / queries of the sample."""
    queries, tokens, text_mask = out["proj_queries"], out["proj_tokens"], out["text_mask"]
    total, count = queries.sum() * 0.0, 0
    for b, (rows, _) in enumerate(matches):
        if not len(rows):
            continue
        span = targets[b]["span"][: tokens.shape[1]] & text_mask[b]
        sim = queries[b] @ tokens[b].T / temperature  # [Q, T]
        sim = sim.masked_fill(~text_mask[b][None], -1e4)
        positive = torch.zeros_like(sim, dtype=torch.bool)
        positive[torch.as_tensor(rows, device=sim.device)] = span[None]
        log_q = sim.log_softmax(1)
        q_loss = -(log_q.masked_fill(~positive, 0).sum(1) / positive.sum(1).clamp(min=1))[rows]
        log_t = sim.log_softmax(0)
        t_loss = -(log_t.masked_fill(~positive, 0).sum(0) / positive.sum(0).clamp(min=1))[span]
        total = total + q_loss.mean() + t_loss.mean()
        count += 1
    return total / max(count, 1) / 2


def dense_targets(out: dict, targets: list[dict]) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Per image token: objectness, affordance and the box of the object it lies on.

    A token is on an object when the object's coarse mask covers its cell's centre (sampled
    from the mask map); the smallest such object wins.
    """
    anchors = out["anchors"][:, :2]
    batch, n = out["dense_logits"].shape[:2]
    device = anchors.device
    objectness = torch.zeros(batch, n, device=device)
    affordance = torch.zeros(batch, n, device=device)
    boxes = torch.zeros(batch, n, 4, device=device)
    for b, target in enumerate(targets):
        masks = target["all_masks"]
        if len(masks) == 0:
            continue
        h, w = masks.shape[-2:]
        cols = (anchors[:, 0] * w).long().clamp(0, w - 1)
        rows = (anchors[:, 1] * h).long().clamp(0, h - 1)
        covered = masks[:, rows, cols] > 0.5  # [objects, tokens]
        # also the cell holding each box centre, so small objects get at least one positive
        centre = target["all_boxes"][:, :2]
        for level_start, (lh, lw) in _level_offsets(out["level_shapes"]):
            cx = (centre[:, 0] * lw).long().clamp(0, lw - 1)
            cy = (centre[:, 1] * lh).long().clamp(0, lh - 1)
            covered[torch.arange(len(masks), device=device), level_start + cy * lw + cx] = True
        area = target["all_boxes"][:, 2] * target["all_boxes"][:, 3]
        cost = torch.where(covered, area[:, None], torch.full_like(covered, 9.0, dtype=area.dtype))
        best = cost.argmin(0)
        on = covered.any(0)
        objectness[b] = on.float()
        boxes[b] = target["all_boxes"][best]
        affordance[b] = (on & target["all_positive"][best]).float()
    return objectness, affordance, boxes


def _level_offsets(shapes):
    start = 0
    for h, w in shapes:
        yield start, (h, w)
        start += h * w


def dense_loss(out: dict, targets: list[dict], config: LossConfig) -> torch.Tensor:
    objectness, affordance, boxes = dense_targets(out, targets)
    logits = out["dense_logits"]
    normaliser = objectness.sum().clamp(min=1.0)
    focal = (sigmoid_focal(logits[..., 0], objectness).sum()
             + sigmoid_focal(logits[..., 1], affordance).sum()) / normaliser
    on = objectness > 0
    if not on.any():
        return focal
    pred, gold = out["dense_boxes"][on], boxes[on]
    l1 = F.l1_loss(pred, gold, reduction="sum") / len(gold)
    giou = (1 - elementwise_giou(cxcywh_to_xyxy(pred), cxcywh_to_xyxy(gold))).sum() / len(gold)
    return focal + (config.l1 * l1 + config.giou * giou) / 4


def layer_losses(layer: dict, targets: list[dict], config: LossConfig) -> tuple[dict, list]:
    matches = match_queries(layer["logits"], layer["boxes"], targets, config.cost_token,
                            config.cost_l1, config.cost_giou)
    l1, giou = box_losses(layer["boxes"], targets, matches)
    return {"token": soft_token_loss(layer["logits"], targets, matches, config.no_object_weight),
            "l1": l1, "giou": giou}, matches


def criterion(out: dict, targets: list[dict], config: LossConfig) -> tuple[torch.Tensor, dict, list]:
    """Weighted total, the separate terms (aux layers summed into theirs), last-layer matches."""
    terms, matches = layer_losses(out, targets, config)
    terms["mask_focal"], terms["dice"] = mask_losses(out["masks"], targets, matches,
                                                     config.mask_focal_alpha)
    terms["contrastive"] = contrastive_loss(out, targets, matches, config.temperature)
    for aux in out["aux"]:
        aux_terms, aux_matches = layer_losses(aux, targets, config)
        for key, value in aux_terms.items():
            terms[key] = terms[key] + value
        terms["contrastive"] = terms["contrastive"] + contrastive_loss(
            {**aux, "proj_tokens": out["proj_tokens"], "text_mask": out["text_mask"]},
            targets, aux_matches, config.temperature)
    terms["dense"] = dense_loss(out, targets, config)
    weights = {"token": config.token, "l1": config.l1, "giou": config.giou, "dice": config.dice,
               "mask_focal": config.mask_focal, "contrastive": config.contrastive,
               "dense": config.dense}
    total = sum(weights[k] * v for k, v in terms.items())
    return total, {k: float(v.detach()) for k, v in terms.items()}, matches
