"""Training of the crop refiner (``refiner``) on top of a trained Afford-X network.

The refiner learns from the proposals the network really makes: every training image is run
through the finished network with its own task, its ``proposals`` best dense boxes by
objectness (after NMS) are cropped, and so is one jittered copy of every annotated box (so that
each object has at least one crop on it). The frozen backbone's features of all crops are
computed once and kept in memory as float16 (about 25 KB a crop at side 96), so a training step
costs only the small heads. A crop is *on* the annotated object it overlaps most when that
IoU is at least ``on_object_iou``: then it is an objectness positive, regresses that object's
box and mask, and is asked about tasks: half the time a task the object's category serves
(target 1 / rank in the knowledge base), else any seen task (target 0 unless it serves). Crops
on nothing have objectness 0 and affordance 0 for every task. A refiner with a serves output
(``serves_weight`` > 0) learns on the same pairs whether the category serves at all (1 / 0).
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from PIL import Image
from torch.nn import functional as F
from tqdm import tqdm

from perception.affordx.boxes import elementwise_giou, pairwise_iou
from perception.affordx.losses import dice_loss
from perception.affordx.config import AFFORDANCE_TARGETS, RefineConfig
from perception.affordx.refiner import CropRefiner, crop_features, crop_windows, sample_crops, to_window
from perception.knowledge import KnowledgeBase
from perception.oracle import rank_score


@dataclass
class CropSet:
    """Cached crop features and targets (float16 features; row i of every array is crop i)."""

    features: dict[int, torch.Tensor]
    on_object: torch.Tensor  # [N] bool
    boxes: torch.Tensor  # [N, 4] target box in window coordinates (on-object rows)
    masks: torch.Tensor  # [N, m, m] uint8 target mask in the window (on-object rows)
    categories: list[str | None]

    def __len__(self) -> int:
        return len(self.categories)


def _jittered(boxes: torch.Tensor, amount: float, rng: np.random.Generator) -> torch.Tensor:
    size = boxes[:, 2:] - boxes[:, :2]
    centre = (boxes[:, :2] + boxes[:, 2:]) / 2 + torch.from_numpy(
        rng.uniform(-amount, amount, (len(boxes), 2))).float() * size
    size = size * torch.from_numpy(np.exp(rng.uniform(-amount, amount, (len(boxes), 2)))).float()
    return torch.cat([centre - size / 2, centre + size / 2], 1)


def build_crop_set(records, image_root: Path, proposer: Callable[[np.ndarray, str], torch.Tensor],
                   backbone, config: RefineConfig, seed: int = 0, progress: bool = True) -> CropSet:
    """Crops of ``records`` (SimAff ``ImageRecord``s) around proposals and jittered annotations.

    ``proposer(rgb, task)`` returns a network's [K, 4] xyxy pixel proposals for an image."""
    from perception.datasets.simaff import rle_to_mask

    rng = np.random.default_rng(seed)
    crop, m = config.crop, config.crop.mask_size
    parts: dict[int, list[torch.Tensor]] = {8: [], 16: [], 32: []}
    on_object, target_boxes, target_masks, categories = [], [], [], []
    for record in tqdm(records, desc="refiner crops", disable=not progress):
        rgb = np.asarray(Image.open(image_root / record.file_name).convert("RGB"))
        proposals = proposer(rgb, record.task)
        annotations = record.annotations
        gt = torch.tensor([[a.bbox[0], a.bbox[1], a.bbox[0] + a.bbox[2], a.bbox[1] + a.bbox[3]]
                           for a in annotations], dtype=torch.float32).reshape(-1, 4)
        boxes = torch.cat([proposals, _jittered(gt, config.jitter, rng)]) if len(gt) else proposals
        if not len(boxes):
            continue
        windows = crop_windows(boxes, crop)
        image = torch.from_numpy(rgb.copy()).permute(2, 0, 1)
        features = crop_features(backbone, image, windows, crop.side)
        for stride in parts:
            parts[stride].append(features[stride].half())
        match = torch.full((len(boxes),), -1, dtype=torch.long)
        if len(gt):
            iou, _ = pairwise_iou(boxes, gt)
            best_iou, best = iou.max(1)
            match = torch.where(best_iou >= config.on_object_iou, best, match)
        window_masks = torch.zeros(len(boxes), m, m, dtype=torch.uint8)
        window_boxes = torch.zeros(len(boxes), 4)
        hit = torch.nonzero(match >= 0).flatten()
        if len(hit):
            instance = torch.from_numpy(np.stack([rle_to_mask(a.segmentation) for a in annotations])
                                        .astype(np.float32))
            sampled = torch.stack([sample_crops(instance[int(match[k])][None], windows[k][None], m)[0, 0]
                                   for k in hit.tolist()])
            window_masks[hit] = (sampled >= 0.5).to(torch.uint8)
            window_boxes[hit] = to_window(gt[match[hit]], windows[hit])
        on_object.append(match >= 0)
        target_boxes.append(window_boxes)
        target_masks.append(window_masks)
        categories += [annotations[int(j)].category if j >= 0 else None for j in match.tolist()]
    if not categories:
        raise ValueError("refiner: the training images gave no crops")
    return CropSet({s: torch.cat(v) for s, v in parts.items()}, torch.cat(on_object),
                   torch.cat(target_boxes), torch.cat(target_masks), categories)


def concat_crop_sets(sets: list[CropSet]) -> CropSet:
    """One crop set holding the rows of ``sets`` in order (crops of several datasets)."""
    return CropSet({s: torch.cat([c.features[s] for c in sets]) for s in sets[0].features},
                   torch.cat([c.on_object for c in sets]), torch.cat([c.boxes for c in sets]),
                   torch.cat([c.masks for c in sets]), [k for c in sets for k in c.categories])


def save_crop_set(path: Path, crops: CropSet, key: dict) -> None:
    """Write ``crops`` and the ``key`` they were made under (load_crop_set checks it)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    torch.save({"key": key, "features": crops.features, "on_object": crops.on_object,
                "boxes": crops.boxes, "masks": crops.masks, "categories": crops.categories}, partial)
    partial.replace(path)


def load_crop_set(path: Path, key: dict) -> CropSet | None:
    """The crops cached at ``path`` when they were made under ``key``; None when the file is
    missing or was made otherwise (other source weights, images or crop settings)."""
    if not path.is_file():
        return None
    saved = torch.load(path, weights_only=True)
    if saved.get("key") != key:
        return None
    return CropSet(saved["features"], saved["on_object"], saved["boxes"], saved["masks"],
                   saved["categories"])


def affordance_target(rank: int, kind: str) -> float:
    """The affordance head's target for a serving category of preference ``rank`` (RefineConfig's
    ``affordance_target`` names ``kind``)."""
    if kind == "reciprocal_rank":
        return 1.0 / rank
    if kind == "oracle_score":
        return rank_score(rank)
    raise ValueError(f"refine.affordance_target: expected one of {', '.join(AFFORDANCE_TARGETS)}, got {kind!r}")


class AffordanceTable:
    """The target of every (category, seen task) pair (0 where the category does not serve),
    and the tasks' text embeddings."""

    def __init__(self, kb: KnowledgeBase, sentence_embeddings: Callable[[list[str]], np.ndarray],
                 target: str = "reciprocal_rank"):
        from perception.affordx.text import pronoun_prompt

        affordance_target(1, target)  # an unknown kind fails here, before any work
        self.tasks = list(kb.task_names("seen"))
        self.categories = list(kb.categories)
        self.index = {c: i for i, c in enumerate(self.categories)}
        table = np.zeros((len(self.categories), len(self.tasks)), np.float32)
        for t, name in enumerate(self.tasks):
            for c, category in enumerate(self.categories):
                rank = kb.rank(name, category)
                if rank:
                    table[c, t] = affordance_target(rank, target)
        self.table = torch.from_numpy(table)
        self.embeddings = torch.from_numpy(
            sentence_embeddings([pronoun_prompt(t).text for t in self.tasks]))
        self.serving = [torch.nonzero(self.table[c] > 0).flatten() for c in range(len(self.categories))]

    def category_ids(self, crops: CropSet) -> torch.Tensor:
        """[N] row of each crop's category in the table; -1 for a crop on nothing."""
        return torch.tensor([self.index.get(c, -1) if c is not None else -1 for c in crops.categories])


def refiner_losses(refiner: CropRefiner, crops: CropSet, rows: torch.Tensor, table: AffordanceTable,
                   config: RefineConfig, rng: np.random.Generator,
                   category_ids: torch.Tensor | None = None) -> tuple[torch.Tensor, dict]:
    """The loss terms on crops ``rows``; ``category_ids`` (``table.category_ids(crops)``) is
    worked out here when not given, once per training when it is."""
    if category_ids is None:
        category_ids = table.category_ids(crops)
    features = {s: f[rows] for s, f in crops.features.items()}
    out = refiner.encode(features)
    on = crops.on_object[rows]
    terms = {"objectness": F.binary_cross_entropy_with_logits(out["objectness"], on.float())}
    zero = out["objectness"].sum() * 0
    if on.any():
        target = crops.boxes[rows][on]
        terms["l1"] = config.box_weight * F.l1_loss(out["boxes"][on], target)
        terms["giou"] = config.giou_weight * (1 - elementwise_giou(out["boxes"][on], target)).mean()
        logits = out["masks"][on].flatten(1)
        mask_target = crops.masks[rows][on].float().flatten(1)
        terms["mask"] = config.mask_weight * (F.binary_cross_entropy_with_logits(logits, mask_target)
                                              + dice_loss(logits, mask_target).mean())
    else:
        terms |= {"l1": zero, "giou": zero, "mask": zero}
    # each crop asked about tasks_per_crop tasks: half served by its category (when it has one)
    k = config.tasks_per_crop
    task_ids = torch.from_numpy(rng.integers(len(table.tasks), size=(len(rows), k)))
    category_ids = category_ids[rows]
    for i, c in enumerate(category_ids.tolist()):
        if c >= 0 and len(table.serving[c]):
            choices = table.serving[c]
            task_ids[i, : k // 2] = choices[torch.from_numpy(rng.integers(len(choices), size=k // 2))]
    targets = torch.where(category_ids[:, None] >= 0,
                          table.table[category_ids.clamp(min=0)[:, None], task_ids],
                          torch.zeros_like(task_ids, dtype=torch.float32))
    vectors = out["vector"][:, None].expand(-1, k, -1).reshape(len(rows) * k, -1)
    logits, serves = refiner.affordance_and_serves(vectors, table.embeddings[task_ids.flatten()])
    terms["affordance"] = F.binary_cross_entropy_with_logits(logits, targets.flatten())
    if serves is not None:
        terms["serves"] = config.serves_weight * F.binary_cross_entropy_with_logits(
            serves, (targets.flatten() > 0).float())
    if config.ranking_weight > 0:
        ranking = ranking_loss(refiner, out["vector"], category_ids, table, config.ranking_anchors, rng)
        terms["ranking"] = config.ranking_weight * ranking if ranking is not None else zero
    return sum(terms.values()), {name: float(value.detach()) for name, value in terms.items()}


def ranking_loss(refiner: CropRefiner, vectors: torch.Tensor, category_ids: torch.Tensor,
                 table: AffordanceTable, anchors: int, rng: np.random.Generator) -> torch.Tensor | None:
    """Listwise cross-entropy over the batch: up to ``anchors`` crops on an object each give
    one task their category serves; every crop of the batch is scored for it, and the softmax
    over the batch is fitted to the crops' targets (their category's entry in ``table``, 0 on
    nothing or a category that does not serve), normalised to a distribution. None without an
    anchor.

    ``vectors`` [N, hidden] are the batch's crop vectors, ``category_ids`` [N] their table rows."""
    servable = [i for i, c in enumerate(category_ids.tolist()) if c >= 0 and len(table.serving[c])]
    if not servable:
        return None
    chosen = rng.choice(len(servable), size=min(anchors, len(servable)), replace=False)
    tasks = torch.tensor([int(table.serving[c][rng.integers(len(table.serving[c]))])
                          for c in category_ids[[servable[i] for i in chosen]].tolist()])
    targets = torch.where(category_ids[None] >= 0,
                          table.table[category_ids.clamp(min=0)][:, tasks].T,
                          torch.zeros(len(tasks), len(category_ids)))
    targets = targets / targets.sum(1, keepdim=True)
    logits = refiner.affordance_grid(vectors, table.embeddings[tasks])
    return -(targets * F.log_softmax(logits, dim=1)).sum(1).mean()


def train_refiner(crops: CropSet, table: AffordanceTable, config: RefineConfig, steps: int, lr: float,
                  seed: int = 0, weight_decay: float = 1e-4, log_file: Path | None = None,
                  progress: bool = True) -> tuple[CropRefiner, dict]:
    """Fit a fresh refiner on cached crops (one-cycle learning rate peaking at ``lr``); returns
    it and the mean losses of the last 100 steps."""
    torch.manual_seed(seed)
    refiner = CropRefiner(dataclasses.replace(config.crop, serves_head=config.serves_weight > 0))
    optimiser = torch.optim.AdamW(refiner.parameters(), lr=lr, weight_decay=weight_decay)
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, lr, total_steps=steps, pct_start=0.05)
    rng = np.random.default_rng(seed)
    category_ids = table.category_ids(crops)
    history: list[dict] = []
    handle = log_file.open("w", encoding="utf-8") if log_file else None
    started = time.time()
    try:
        for step in tqdm(range(1, steps + 1), desc="refine", disable=not progress):
            rows = torch.from_numpy(rng.integers(len(crops), size=config.batch_size))
            total, terms = refiner_losses(refiner, crops, rows, table, config, rng, category_ids)
            optimiser.zero_grad()
            total.backward()
            optimiser.step()
            schedule.step()
            terms["total"] = float(total.detach())
            history.append(terms)
            if handle:
                handle.write(json.dumps({"step": step, **{k: round(v, 5) for k, v in terms.items()}}) + "\n")
    finally:
        if handle:
            handle.close()
    last = {k: float(np.mean([h[k] for h in history[-100:]])) for k in history[-1]}
    last["seconds"] = time.time() - started
    return refiner.eval(), last


