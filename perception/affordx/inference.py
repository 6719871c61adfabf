"""``AffordX``: the trained model behind the affordance-backend interface.

``AffordX.from_checkpoint(path).predict(rgb, task)`` runs the frozen EfficientNet-Lite0 and
MiniLM-L6 encoders (from their packages), the trained network and the frozen memory bank,
and returns ranked :class:`Detection` objects in the input image's pixels.

Which memory-bank centres a task uses: its own bank when the task was seen in distillation;
for any other task the bank of the seen task whose sentence embedding is most similar, if
that cosine similarity is at least ``unseen_similarity`` (0.5 by default); otherwise the raw
pronoun feature is kept. The crop refiner reads the task as a sentence embedding; for an unseen
task that is the weighted mean of its nearest seen tasks' (``seen_neighbourhood``).

Which head the detections come from (``decode``): ``"refined"`` (the default, ``"auto"``, for a
checkpoint with a crop refiner: ``refiner.py``) re-sees the best dense proposals by objectness
through zoomed crops and scores them sqrt(P(object) x P(affords the task)) from the refiner's
heads, with the refiner's boxes and masks (with a serves output, see ``prefer_within_frame``);
``"dense"`` (the default without a refiner) reads
the encoder's dense proposal head, one box per image token scored sqrt(P(object) * P(affords
the task)), kept after non-maximum suppression, with the mask of the decoder query whose box
overlaps it best (IoU >= 0.5), else its filled box; ``"queries"`` reads the decoder's queries
(the paper's output, score 1 - P(no-object)). At the budget the slim model trains with on CPU
the dense head beats the queries (SimAff test 23.1 against 17.4 box mAP@0.5) and the refiner
beats both (docs/affordx_evaluation.md).

``AffordX.tiles`` above 1 adds sliced inference (``tiling.py``): the frame and N x N overlapping
tiles of it go through the model in one batch, for the small objects of a room-sized frame.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from PIL import Image
from torch.nn import functional as F

from perception.affordance import DEFAULT_SCORE_THRESHOLD, Detection
from perception.affordx.backbone import EfficientNetLite0, load_pretrained_lite0
from perception.affordx.boxes import cxcywh_to_xyxy, nms, pairwise_iou
from perception.affordx.checkpoint import CheckpointError, load_checkpoint, load_refiner, load_weights
from perception.affordx.distill import MemoryBank
from perception.affordx.model import AffordXNet, scores_from_logits
from perception.affordx.refiner import CropRefiner, crop_features, crop_windows, from_window
from perception.affordx.text import Prompt, pronoun_prompt, shared_prompt_encoder
from perception.affordx.tiling import cut_by_inner_edge, merge, tile_windows, to_frame
from perception.knowledge.model import normalize_task

SCORE_FLOOR = 0.05
# The refiner's text input for an unseen task: the softmax(cosine / temperature)-weighted mean
# of its nearest seen tasks' embeddings (AffordX.seen_neighbourhood). Set before the one
# measurement on SimAff's test split, the only data with unseen tasks (docs/affordx.md).
UNSEEN_NEIGHBOURS = 5
UNSEEN_TEMPERATURE = 0.1
DECODES = ("auto", "refined", "dense", "queries")  # auto: refined when the checkpoint has a refiner, else dense
DENSE_NMS_IOU = 0.5
MASK_QUERY_IOU = 0.5  # a dense detection borrows a query's mask when their boxes overlap this much
DEFAULT_CHECKPOINT = Path(__file__).resolve().parents[2] / "assets" / "affordx" / "slim.safetensors"


def prefer_within_frame(detections: list[Detection],
                        pool_score: float = DEFAULT_SCORE_THRESHOLD) -> list[Detection]:
    """One frame's detections from a refiner with a serves output, re-scored by preference
    relative to the most preferred object in view.

    The serves output says whether an object serves the task at all, so a rank-2 cup alone in
    view can pass the paper's 0.7 threshold, which the preference output (trained to 1 / rank)
    caps at sqrt(1 x 1/2). But the paper's score means "the object to use here": its training
    positives are the preferred objects *of each image*. So each detection's serves score is
    multiplied by sqrt(p / p_best), where p is its preference output and p_best the highest
    among the detections whose serves score reaches ``pool_score``: the cup keeps its score
    alone, and falls below a mug beside it. Frames with nothing in the pool are left as they are.
    """
    pool = [d.extras["affordance"] for d in detections if d.score >= pool_score]
    best = max(pool, default=0.0)
    if best <= 0.0:
        return detections
    rescored = []
    for detection in detections:
        relative = min(1.0, detection.extras["affordance"] / best)
        rescored.append(replace(detection, score=detection.score * relative ** 0.5,
                                extras={**detection.extras, "serves_score": detection.score,
                                        "relative_preference": relative}))
    return sorted(rescored, key=lambda d: -d.score)


def neighbourhood_mean(similarity: np.ndarray, embeddings: np.ndarray, count: int,
                       temperature: float) -> np.ndarray:
    """The unit softmax(similarity / temperature)-weighted mean of the ``count`` rows of
    ``embeddings`` most similar (by ``similarity``, one value per row)."""
    nearest = np.argsort(-similarity)[:count]
    weights = np.exp((similarity[nearest] - similarity[nearest[0]]) / temperature)
    mean = (weights / weights.sum()) @ embeddings[nearest]
    return mean / np.linalg.norm(mean)


def resolve_device(device: str) -> torch.device:
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


def image_features(backbone: EfficientNetLite0, rgb: np.ndarray | torch.Tensor,
                   device: torch.device) -> dict[int, torch.Tensor]:
    """[B, H, W, 3] uint8 (already at the model's input size) -> multi-scale features."""
    x = torch.as_tensor(rgb, device=device).permute(0, 3, 1, 2)
    with torch.inference_mode():
        return backbone.features(EfficientNetLite0.normalize(x))


def mask_logit_threshold(meta: dict) -> float:
    """The mask logit a half-covered pixel is trained to: log(alpha / (1 - alpha)) for the
    focal loss's foreground weight alpha recorded with the checkpoint (0.25 unless set)."""
    loss = meta.get("training", {}).get("config", {}).get("loss", {})
    alpha = float(loss.get("mask_focal_alpha", 0.25))
    if not 0.0 < alpha < 1.0:
        return 0.0
    return float(np.log(alpha / (1.0 - alpha)))


def pixel_boxes(boxes: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
    """Normalised cxcywh boxes -> xyxy in the input image's pixels, clamped to it."""
    height, width = size
    return cxcywh_to_xyxy(boxes.float().cpu()).clamp(0, 1) * torch.tensor([width, height, width, height])


def dense_proposals(out: dict, i: int, size: tuple[int, int], limit: int,
                    score: str = "objectness") -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Image ``i``'s dense boxes (pixels) after NMS, best ``limit`` first: (boxes, scores, tokens).

    ``score`` ranks them: ``objectness`` (P(object), what the refiner re-looks at) or ``task``
    (sqrt(P(object) x P(affords the task)), the dense decode's score)."""
    logits = out["dense_logits"][i].float().cpu()
    scores = logits[:, 0].sigmoid()
    if score == "task":
        scores = (scores * logits[:, 1].sigmoid()).sqrt()
    boxes = pixel_boxes(out["dense_boxes"][i], size)
    keep = nms(boxes, scores, DENSE_NMS_IOU, limit)
    return boxes[keep], scores[keep], keep


def paste_masks(logits: torch.Tensor, windows: torch.Tensor, boxes: torch.Tensor,
                size: tuple[int, int]) -> torch.Tensor:
    """[N, m, m] mask logits in their windows -> [N, H, W] bool image masks, cut to ``boxes``."""
    height, width = size
    masks = torch.zeros(len(logits), height, width, dtype=torch.bool)
    for k in range(len(logits)):
        x0, y0 = (int(max(0.0, float(v))) for v in boxes[k, :2])
        x1, y1 = int(min(width, np.ceil(float(boxes[k, 2])))), int(min(height, np.ceil(float(boxes[k, 3]))))
        if x1 <= x0 or y1 <= y0:
            continue
        wx0, wy0, wx1, wy1 = (float(v) for v in windows[k])
        xs = (torch.arange(x0, x1, dtype=torch.float32) + 0.5 - wx0) / (wx1 - wx0) * 2 - 1
        ys = (torch.arange(y0, y1, dtype=torch.float32) + 0.5 - wy0) / (wy1 - wy0) * 2 - 1
        grid = torch.stack(torch.meshgrid(xs, ys, indexing="xy"), -1)[None]
        sampled = F.grid_sample(logits[k][None, None].float(), grid, mode="bilinear",
                                padding_mode="border", align_corners=False)[0, 0]
        masks[k, y0:y1, x0:x1] = sampled > 0
    return masks


def inside_boxes(boxes: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """[N, H, W] bool: which pixel centres lie inside each xyxy pixel box. A mask is cut to its
    own box (as Mask R-CNN does), since the stride-8 mask logits bleed into neighbours."""
    ys = torch.arange(height, dtype=torch.float32)[None, :, None] + 0.5
    xs = torch.arange(width, dtype=torch.float32)[None, None, :] + 0.5
    x0, y0, x1, y1 = (boxes[:, k, None, None] for k in range(4))
    return (xs >= x0) & (xs <= x1) & (ys >= y0) & (ys <= y1)


class AffordX:
    """The learned affordance backend (see the module docstring)."""

    name = "affordx"

    def __init__(self, net: AffordXNet, bank: MemoryBank, bank_tasks: list[str],
                 task_embeddings: np.ndarray | None, prompt: str, unseen_similarity: float,
                 device: torch.device, meta: dict | None = None, decode: str = "auto",
                 refiner: CropRefiner | None = None, tiles: int = 1,
                 unseen_neighbours: int = UNSEEN_NEIGHBOURS):
        if tiles < 1:
            raise ValueError(f"tiles: must be at least 1, got {tiles}")
        if unseen_neighbours < 0:
            raise ValueError(f"unseen_neighbours: must be 0 or more, got {unseen_neighbours}")
        if decode not in DECODES:
            raise ValueError(f"decode: unknown head {decode!r} (known: {', '.join(DECODES)})")
        if decode == "refined" and refiner is None:
            raise ValueError("decode: 'refined' needs a checkpoint with a crop refiner "
                             "(afx train's refine stage); use 'dense' or 'queries'")
        if decode == "auto":
            decode = "refined" if refiner is not None else "dense"
        self.refiner = refiner.eval().to(device) if refiner is not None else None
        self.decode = decode
        self.net = net.eval().to(device)
        self.config = net.config
        self.bank = bank
        self.bank_tasks = bank_tasks
        self.task_embeddings = task_embeddings
        self.prompt = prompt
        self.unseen_similarity = unseen_similarity
        self.device = device
        self.meta = meta or {}
        self.backbone = load_pretrained_lite0().to(device)
        self.text = shared_prompt_encoder(self.config.max_text_len, str(device))
        self._bank_for: dict[str, str | None] = {}
        self.mask_threshold = mask_logit_threshold(self.meta)
        self._task_embeddings: dict[tuple[str, int, float], torch.Tensor] = {}
        # the refiner's text input for an unseen task (seen_neighbourhood)
        self.unseen_neighbours = unseen_neighbours
        self.unseen_temperature = UNSEEN_TEMPERATURE
        # the tasks the refiner's affordance head learnt (older checkpoints: the bank's)
        self.refiner_tasks = {normalize_task(t) for t in
                              self.meta.get("refiner", {}).get("tasks", [])}
        # sliced inference (tiling.py): 1 sees the frame alone; n adds n x n overlapping tiles
        self.tiles = tiles
        self.tile_overlap = 0.25

    @staticmethod
    def from_checkpoint(path: str | Path, device: str = "cpu", decode: str = "auto",
                        tiles: int = 1, unseen_neighbours: int = UNSEEN_NEIGHBOURS) -> "AffordX":
        checkpoint = load_checkpoint(path)
        net = AffordXNet(checkpoint.model)
        load_weights(net, checkpoint, path)
        refiner = load_refiner(checkpoint, path)
        bank = MemoryBank(1, checkpoint.model.d_model)
        embeddings = None
        if checkpoint.bank:
            try:
                size = int(checkpoint.bank["bank.features"].shape[1])
                bank = MemoryBank.from_tensors(checkpoint.bank_tasks, checkpoint.bank, size,
                                               checkpoint.model.d_model)
            except (KeyError, IndexError, RuntimeError) as error:
                raise CheckpointError(f"{path}: memory bank tensors are incomplete ({error})") from None
            if "bank.task_embeddings" in checkpoint.bank:
                embeddings = checkpoint.bank["bank.task_embeddings"].float().numpy()
        similarity = float(checkpoint.meta.get("distill", {}).get("unseen_similarity", 0.5))
        return AffordX(net, bank, checkpoint.bank_tasks, embeddings, checkpoint.prompt,
                       similarity, resolve_device(device), checkpoint.meta, decode, refiner, tiles,
                       unseen_neighbours)

    def bank_task(self, task: str) -> str | None:
        """The bank whose centres ``task`` uses (None: keep the raw pronoun feature)."""
        key = normalize_task(task)
        if key in self._bank_for:
            return self._bank_for[key]
        chosen = None
        if key in self.bank.centres:
            chosen = key
        elif self.bank.centres and self.task_embeddings is not None:
            query = self.text.sentence_embeddings([" ".join(task.split())])[0]
            similarity = self.task_embeddings @ query
            best = int(np.argmax(similarity))
            if similarity[best] >= self.unseen_similarity and self.bank_tasks[best] in self.bank.centres:
                chosen = self.bank_tasks[best]
        self._bank_for[key] = chosen
        return chosen

    def _prepare(self, rgb: np.ndarray) -> np.ndarray:
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"predict needs an H x W x 3 uint8 image, got {rgb.dtype} {rgb.shape}")
        size = (self.config.input_width, self.config.input_height)
        if (rgb.shape[1], rgb.shape[0]) != size:
            rgb = np.asarray(Image.fromarray(rgb).resize(size, Image.BILINEAR))
        return rgb

    def predict(self, rgb: np.ndarray, task: str) -> list[Detection]:
        return self.predict_batch([rgb], [task])[0]

    def predict_batch(self, images: list[np.ndarray], tasks: list[str],
                      prompts: list[Prompt] | None = None) -> list[list[Detection]]:
        """Detections for each (image, task) pair, ranked, above a small score floor.

        ``prompts`` replaces the tasks' pronoun prompts (a teacher's noun prompts, to see how
        well the network grounds a named category); the memory bank is then not used. The
        refiner always reads the task itself (it was trained on tasks, not on nouns).
        """
        if len(images) != len(tasks) or (prompts is not None and len(prompts) != len(tasks)):
            raise ValueError(f"predict_batch got {len(images)} images, {len(tasks)} tasks"
                             + ("" if prompts is None else f" and {len(prompts)} prompts"))
        if not images:
            return []
        found = (self._tiled if self.tiles > 1 else self._untiled)(images, tasks, prompts)
        if self.decode == "refined" and self.refiner.serves_head is not None:
            found = [prefer_within_frame(detections) for detections in found]
        return found

    def _untiled(self, images: list[np.ndarray], tasks: list[str],
                 prompts: list[Prompt] | None) -> list[list[Detection]]:
        out = self.network_outputs(images, tasks, prompts)
        if self.decode == "refined":
            return [self._refined_detections(out, i, images[i], tasks[i]) for i in range(len(images))]
        return [self._detections(out, i, img.shape[:2]) for i, img in enumerate(images)]

    def _tiled(self, images: list[np.ndarray], tasks: list[str],
               prompts: list[Prompt] | None) -> list[list[Detection]]:
        """Each image whole and as ``tiles`` x ``tiles`` overlapping tiles, in one batch;
        tile detections cut by an inner edge dropped, the rest merged (tiling.py)."""
        views, owners, windows = [], [], []
        for i, rgb in enumerate(images):
            height, width = rgb.shape[:2]
            views.append(rgb)
            owners.append(i)
            windows.append(None)
            for tile in tile_windows(height, width, self.tiles, self.tile_overlap):
                views.append(np.ascontiguousarray(rgb[tile.y0:tile.y1, tile.x0:tile.x1]))
                owners.append(i)
                windows.append(tile)
        seen = self._untiled(views, [tasks[i] for i in owners],
                             None if prompts is None else [prompts[i] for i in owners])
        gathered: list[list[Detection]] = [[] for _ in images]
        for detections, owner, tile in zip(seen, owners, windows):
            height, width = images[owner].shape[:2]
            for detection in detections:
                if tile is None:
                    gathered[owner].append(detection)
                elif not cut_by_inner_edge(detection, tile):
                    gathered[owner].append(to_frame(detection, tile, height, width))
        return [merge(found) for found in gathered]

    def network_outputs(self, images: list[np.ndarray], tasks: list[str],
                        prompts: list[Prompt] | None = None) -> dict:
        """The network's raw outputs for a batch (the encoders, the bank's selector, the net)."""
        batch = np.stack([self._prepare(img) for img in images])
        features = image_features(self.backbone, batch, self.device)
        text = self.text.batch(prompts if prompts is not None else
                               [pronoun_prompt(t) for t in tasks], self.device)
        banks = [None] * len(tasks) if prompts is not None else [self.bank_task(t) for t in tasks]

        def select(feature: torch.Tensor):
            return self.bank.select([b or "" for b in banks], feature)

        with torch.inference_mode():
            return self.net(features, **text, select=select if any(banks) else None)

    def proposals(self, rgb: np.ndarray, task: str, limit: int) -> torch.Tensor:
        """[K, 4] xyxy pixel boxes: the ``limit`` best dense proposals by objectness, after
        NMS (what the refiner re-sees, and what its training crops)."""
        boxes, _, _ = dense_proposals(self.network_outputs([rgb], [task]), 0, rgb.shape[:2], limit)
        return boxes

    def task_embedding(self, task: str) -> torch.Tensor:
        """The refiner's text input: the MiniLM sentence embedding of the pronoun prompt, or
        for an unseen task that of its seen neighbourhood (``seen_neighbourhood``)."""
        text = " ".join(task.split())
        key = (text, self.unseen_neighbours, self.unseen_temperature)  # both may be changed
        if key not in self._task_embeddings:
            own = self.text.sentence_embeddings([pronoun_prompt(text).text])[0]
            self._task_embeddings[key] = torch.from_numpy(self.seen_neighbourhood(text, own))
        return self._task_embeddings[key]

    def seen_neighbourhood(self, task: str, own: np.ndarray) -> np.ndarray:
        """A unit embedding for ``task`` on the seen tasks' side of MiniLM's space.

        The refiner's text gate learnt the seen tasks' embeddings only; an unseen task's own
        embedding falls between them and its affordance scores sag (a mug under "drink coffee
        with something" scored 0.33-0.45 where "drink water" gave it 0.75-0.84). So an unseen task
        is given the mean of the embeddings of its ``unseen_neighbours`` most similar bank
        tasks, weighted by softmax(cosine / ``unseen_temperature``). The tasks the refiner was
        trained on (``refiner.tasks`` in the checkpoint's record; the bank's tasks where a
        checkpoint has none), and every task when ``unseen_neighbours`` is 0, keep their own.
        """
        key = normalize_task(task)
        seen = key in self.refiner_tasks if self.refiner_tasks else key in self.bank.centres
        if self.unseen_neighbours < 1 or self.task_embeddings is None or seen:
            return own
        return neighbourhood_mean(self.task_embeddings @ own, self.task_embeddings,
                                  self.unseen_neighbours, self.unseen_temperature).astype(own.dtype)

    def _refined_detections(self, out: dict, i: int, rgb: np.ndarray, task: str) -> list[Detection]:
        size = rgb.shape[:2]
        proposals, _, tokens = dense_proposals(out, i, size, self.refiner.config.proposals)
        if not len(proposals):
            return []
        windows = crop_windows(proposals, self.refiner.config)
        image = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1).to(self.device)
        features = crop_features(self.backbone, image, windows.to(self.device), self.refiner.config.side)
        with torch.inference_mode():
            seen = self.refiner.encode(features)
            text = self.task_embedding(task).to(self.device)[None].expand(len(windows), -1)
            affordance, serves = self.refiner.affordance_and_serves(seen["vector"], text)
        affordance = affordance.float().cpu().sigmoid()
        objectness = seen["objectness"].float().cpu().sigmoid()
        # with a serves output the score says "serves at all"; prefer_within_frame adds the
        # preference between the frame's objects once the frame (and its tiles) is complete
        serves = serves.float().cpu().sigmoid() if serves is not None else None
        scores = (objectness * (affordance if serves is None else serves)).sqrt()
        height, width = size
        boxes = from_window(seen["boxes"].float().cpu(), windows)
        boxes = boxes.clamp(min=0).minimum(torch.tensor([width, height, width, height], dtype=torch.float32))
        keep = nms(boxes, scores, DENSE_NMS_IOU, self.config.queries)
        keep = keep[scores[keep] >= SCORE_FLOOR]
        if len(keep) == 0:
            return []
        masks = paste_masks(seen["masks"][keep].cpu(), windows[keep], boxes[keep], size)
        return [Detection(tuple(boxes[j].tolist()), masks[n].numpy(), float(scores[j]),
                          extras={"token": int(tokens[j]), "objectness": float(objectness[j]),
                                  "affordance": float(affordance[j]),
                                  **({} if serves is None else {"serves": float(serves[j])})})
                for n, j in enumerate(keep.tolist())]

    def _detections(self, out: dict, i: int, size: tuple[int, int]) -> list[Detection]:
        if self.decode == "dense":
            return self._dense_detections(out, i, size)
        return self._query_detections(out, i, size)

    _pixel_boxes = staticmethod(pixel_boxes)

    def _query_masks(self, out: dict, i: int, queries: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
        masks = F.interpolate(out["masks"][i, queries][None].float(), size=size,
                              mode="bilinear", align_corners=False)[0] > self.mask_threshold
        return masks.cpu()

    def _dense_detections(self, out: dict, i: int, size: tuple[int, int]) -> list[Detection]:
        height, width = size
        boxes, scores, keep = dense_proposals(out, i, size, self.config.queries, "task")
        above = scores >= SCORE_FLOOR
        boxes, scores, keep = boxes[above], scores[above], keep[above]
        if len(keep) == 0:
            return []
        masks = inside_boxes(boxes, height, width)
        overlap, _ = pairwise_iou(boxes, self._pixel_boxes(out["boxes"][i], size))
        best_iou, best_query = overlap.max(1)
        borrow = best_iou >= MASK_QUERY_IOU
        if borrow.any():
            masks[borrow] &= self._query_masks(out, i, best_query[borrow], size)
        return [Detection(tuple(boxes[j].tolist()), masks[j].numpy(), float(scores[j]),
                          extras={"token": int(keep[j]),
                                  "query": int(best_query[j]) if borrow[j] else None})
                for j in range(len(keep))]

    def _query_detections(self, out: dict, i: int, size: tuple[int, int]) -> list[Detection]:
        height, width = size
        scores = scores_from_logits(out["logits"][i]).cpu()
        keep = torch.nonzero(scores >= SCORE_FLOOR).flatten()
        keep = keep[scores[keep].argsort(descending=True)]
        if len(keep) == 0:
            return []
        boxes = self._pixel_boxes(out["boxes"][i, keep], size)
        masks = (self._query_masks(out, i, keep, size) & inside_boxes(boxes, height, width)).numpy()
        return [Detection(tuple(boxes[j].tolist()), masks[j], float(scores[keep[j]]),
                          extras={"query": int(keep[j])}) for j in range(len(keep))]
