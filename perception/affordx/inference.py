"""``AffordX``: the trained model behind the affordance-backend interface.

``AffordX.from_checkpoint(path).predict(rgb, task)`` runs the frozen EfficientNet-Lite0 and
MiniLM-L6 encoders (from their packages), the trained network and the frozen memory bank,
and returns ranked :class:`Detection` objects in the input image's pixels.

Which memory-bank centres a task uses: its own bank when the task was seen in distillation;
for any other task the bank of the seen task whose sentence embedding is most similar, if
that cosine similarity is at least ``unseen_similarity`` (0.5 by default); otherwise the raw
pronoun feature is kept.

Which head the detections come from (``decode``): ``"dense"`` (the default) reads the encoder's
dense proposal head, one box per image token scored sqrt(P(object) * P(affords the task)),
kept after non-maximum suppression; ``"queries"`` reads the decoder's queries (the paper's
output, score 1 - P(no-object)). At the budget the slim model trains with on CPU the dense head
is the better detector: on the SimAff test split the shipped checkpoint scores 23.1 box /
15.4 mask mAP@0.5 decoded densely against 17.4 / 9.9 from its queries, and three-candidate
top-1 23 % against 12 % (docs/affordx_evaluation.md). Dense detections take the mask of the
decoder query whose box overlaps theirs best (IoU >= 0.5), else their filled box.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from PIL import Image
from torch.nn import functional as F

from perception.affordance import Detection
from perception.affordx.backbone import EfficientNetLite0, load_pretrained_lite0
from perception.affordx.boxes import cxcywh_to_xyxy, nms, pairwise_iou
from perception.affordx.checkpoint import CheckpointError, load_checkpoint, load_weights
from perception.affordx.distill import MemoryBank
from perception.affordx.model import AffordXNet, scores_from_logits
from perception.affordx.text import Prompt, pronoun_prompt, shared_prompt_encoder
from perception.knowledge.model import normalize_task

SCORE_FLOOR = 0.05
DECODES = ("dense", "queries")
DENSE_NMS_IOU = 0.5
MASK_QUERY_IOU = 0.5  # a dense detection borrows a query's mask when their boxes overlap this much
DEFAULT_CHECKPOINT = Path(__file__).resolve().parents[2] / "assets" / "affordx" / "slim.safetensors"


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
                 device: torch.device, meta: dict | None = None, decode: str = "dense"):
        if decode not in DECODES:
            raise ValueError(f"decode: unknown head {decode!r} (known: {', '.join(DECODES)})")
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

    @staticmethod
    def from_checkpoint(path: str | Path, device: str = "cpu", decode: str = "dense") -> "AffordX":
        checkpoint = load_checkpoint(path)
        net = AffordXNet(checkpoint.model)
        load_weights(net, checkpoint, path)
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
                       similarity, resolve_device(device), checkpoint.meta, decode)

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
        well the network grounds a named category); the memory bank is then not used.
        """
        if len(images) != len(tasks) or (prompts is not None and len(prompts) != len(tasks)):
            raise ValueError(f"predict_batch got {len(images)} images, {len(tasks)} tasks"
                             + ("" if prompts is None else f" and {len(prompts)} prompts"))
        if not images:
            return []
        sizes = [img.shape[:2] for img in images]
        batch = np.stack([self._prepare(img) for img in images])
        features = image_features(self.backbone, batch, self.device)
        text = self.text.batch(prompts if prompts is not None else
                               [pronoun_prompt(t) for t in tasks], self.device)
        banks = [None] * len(tasks) if prompts is not None else [self.bank_task(t) for t in tasks]

        def select(feature: torch.Tensor):
            return self.bank.select([b or "" for b in banks], feature)

        with torch.inference_mode():
            out = self.net(features, **text, select=select if any(banks) else None)
        return [self._detections(out, i, sizes[i]) for i in range(len(images))]

    def _detections(self, out: dict, i: int, size: tuple[int, int]) -> list[Detection]:
        if self.decode == "dense":
            return self._dense_detections(out, i, size)
        return self._query_detections(out, i, size)

    @staticmethod
    def _pixel_boxes(boxes: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
        """Normalised cxcywh boxes -> xyxy in the input image's pixels, clamped to it."""
        height, width = size
        return cxcywh_to_xyxy(boxes.float().cpu()).clamp(0, 1) * torch.tensor([width, height, width, height])

    def _query_masks(self, out: dict, i: int, queries: torch.Tensor, size: tuple[int, int]) -> torch.Tensor:
        masks = F.interpolate(out["masks"][i, queries][None].float(), size=size,
                              mode="bilinear", align_corners=False)[0] > self.mask_threshold
        return masks.cpu()

    def _dense_detections(self, out: dict, i: int, size: tuple[int, int]) -> list[Detection]:
        height, width = size
        logits = out["dense_logits"][i].float().cpu()
        scores = (logits[:, 0].sigmoid() * logits[:, 1].sigmoid()).sqrt()
        boxes = self._pixel_boxes(out["dense_boxes"][i], size)
        keep = nms(boxes, scores, DENSE_NMS_IOU, self.config.queries)
        keep = keep[scores[keep] >= SCORE_FLOOR]
        if len(keep) == 0:
            return []
        boxes = boxes[keep]
        masks = inside_boxes(boxes, height, width)
        overlap, _ = pairwise_iou(boxes, self._pixel_boxes(out["boxes"][i], size))
        best_iou, best_query = overlap.max(1)
        borrow = best_iou >= MASK_QUERY_IOU
        if borrow.any():
            masks[borrow] &= self._query_masks(out, i, best_query[borrow], size)
        return [Detection(tuple(boxes[j].tolist()), masks[j].numpy(), float(scores[keep[j]]),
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
