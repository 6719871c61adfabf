"""Training batches: (image, task) pairs from cached features, targets and feature-map crops.

Any image can be asked about any seen task, because every placed object is annotated with its
category and the knowledge base says which categories serve which task: objects that are not
annotated do not exist in the scene. So each draw picks an image and then a task: the task the
image was composed for, a task one of its annotated objects serves, or any seen task (usually
a negative). The positives are the instances of one preferred category (the "preferred
object" protocol the evaluation scores): by default the task's rank-1 category, as
``afx evaluate`` counts them; ``positives: present`` takes the best-ranked serving category
present instead. Every annotated object also feeds the dense objectness loss.

Augmentation is the paper's random resize + random crop, applied to the cached feature maps
(and the coarse masks and boxes with them): a random window covering ``crop_min``..1 of each
side is resampled back to the full grid, i.e. a zoom-in of up to 1 / crop_min.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch.nn import functional as F

from perception.affordx.boxes import xyxy_to_cxcywh
from perception.affordx.features import CachedSplit
from perception.affordx.text import Prompt, PromptEncoder, noun_prompt, pronoun_prompt
from perception.knowledge import KnowledgeBase


@dataclass
class Batch:
    features: dict[int, torch.Tensor]
    student_text: dict[str, torch.Tensor]
    teacher_text: dict[str, torch.Tensor]
    student_targets: list[dict]
    teacher_targets: list[dict]
    tasks: list[str]
    has_positive: torch.Tensor  # [B] bool


class Sampler:
    """Draws deterministic batches: batch ``step`` depends only on (seed, stage, step)."""

    def __init__(self, split: CachedSplit, kb: KnowledgeBase, text: PromptEncoder, max_text_len: int,
                 own_task_fraction: float, serving_task_fraction: float, augment: bool,
                 crop_min: float, min_kept_fraction: float, device: torch.device,
                 levels: tuple[int, ...], positives: str = "rank1", extra_start: int = 0,
                 extra_fraction: float = 0.0):
        self.split = split
        # images from extra_start on are a second dataset's, drawn with probability extra_fraction
        self.extra_start = extra_start if 0 < extra_start < len(split) else 0
        self.extra_fraction = extra_fraction if self.extra_start else 0.0
        self.kb = kb
        self.text = text
        self.max_text_len = max_text_len
        self.fractions = (own_task_fraction, serving_task_fraction)
        self.augment = augment
        self.crop_min = crop_min
        self.min_kept = min_kept_fraction
        self.device = device
        self.levels = tuple(sorted(set(levels) | {8, 16}))
        self.positives = positives
        self.seen = [t.name for t in kb.tasks("seen")]
        seen_set = set(self.seen)
        self.serving: list[list[str]] = []
        for image in split.images:
            tasks = {t.name for c in set(image["categories"]) for t in kb.tasks_served_by(c)}
            self.serving.append(sorted(tasks & seen_set))

    def draw(self, rng: np.random.Generator, batch_size: int) -> list[tuple[int, str]]:
        pairs = []
        for _ in range(batch_size):
            if not self.extra_start:
                index = int(rng.integers(len(self.split)))
            elif rng.random() < self.extra_fraction:
                index = int(rng.integers(self.extra_start, len(self.split)))
            else:
                index = int(rng.integers(self.extra_start))
            u = rng.random()
            own, serving = self.fractions
            task = self.split.images[index]["task"]
            if u >= own and u < own + serving and self.serving[index]:
                task = self.serving[index][int(rng.integers(len(self.serving[index])))]
            elif u >= own + serving or task not in self.kb:
                task = self.seen[int(rng.integers(len(self.seen)))]
            pairs.append((index, task))
        return pairs

    def preferred(self, index: int, task: str) -> tuple[str | None, np.ndarray]:
        """The positive category and its instances: the task's rank-1 category ("rank1") or
        the most preferred serving category among the annotated objects ("present")."""
        categories = self.split.images[index]["categories"]
        if self.positives == "rank1":
            best = self.kb.task(task).categories[0]
            chosen = np.array([c == best for c in categories], bool)
            return (best if chosen.any() else None), chosen
        best, best_rank = None, None
        for category in set(categories):
            rank = self.kb.rank(task, category)
            if rank is not None and (best_rank is None or rank < best_rank):
                best, best_rank = category, rank
        return best, np.array([c == best for c in categories], bool)

    def batch(self, rng: np.random.Generator, batch_size: int) -> Batch:
        return self.make(self.draw(rng, batch_size), rng)

    def make(self, pairs: list[tuple[int, str]], rng: np.random.Generator | None) -> Batch:
        indices = [i for i, _ in pairs]
        features = {s: torch.from_numpy(self.split.features(s, indices).astype(np.float32))
                    for s in self.levels}
        crops = [self._crop(rng) for _ in pairs]
        theta = torch.tensor([[[w, 0, 2 * x + w - 1], [0, h, 2 * y + h - 1]] for x, y, w, h in crops],
                             dtype=torch.float32)
        if self.augment and rng is not None:
            features = {s: _resample(f, theta) for s, f in features.items()}
        students, teachers, tasks, positive = [], [], [], []
        student_prompts, teacher_prompts = [], []
        for (index, task), crop in zip(pairs, crops):
            image = self.split.images[index]
            category, chosen = self.preferred(index, task)
            kb_task = self.kb.task(task)
            student_prompts.append(pronoun_prompt(task))
            teacher_prompts.append(noun_prompt(kb_task, category or kb_task.categories[0]))
            n = len(image["categories"])
            masks = torch.from_numpy(self.split.masks(index).astype(np.float32) / 255.0)
            boxes = torch.tensor(image["boxes"], dtype=torch.float32).reshape(-1, 4)
            if self.augment and rng is not None and n:
                masks = _resample(masks[:, None], theta[[len(tasks)]].expand(n, -1, -1))[:, 0]
                boxes, kept = _crop_boxes(boxes, crop, self.min_kept)
                masks, boxes, chosen = masks[kept], boxes[kept], chosen[kept.numpy()]
            chosen_t = torch.from_numpy(chosen.astype(bool))
            target = {"boxes": xyxy_to_cxcywh(boxes[chosen_t]), "masks": masks[chosen_t],
                      "all_boxes": xyxy_to_cxcywh(boxes), "all_masks": masks,
                      "all_positive": chosen_t}
            students.append(target)
            teachers.append(dict(target))
            tasks.append(task)
            positive.append(bool(chosen_t.any()))
        student_text = self.text.batch(student_prompts)
        teacher_text = self.text.batch(teacher_prompts)
        for targets, text in ((students, student_text), (teachers, teacher_text)):
            for target, span in zip(targets, text["object_tokens"]):
                full = torch.zeros(self.max_text_len, dtype=torch.bool)
                full[: len(span)] = span[: self.max_text_len]
                target["span"] = full
        move = lambda d: {k: v.to(self.device) for k, v in d.items()}  # noqa: E731
        return Batch({s: f.to(self.device) for s, f in features.items()}, move(student_text),
                     move(teacher_text), [move(t) for t in students], [move(t) for t in teachers],
                     tasks, torch.tensor(positive, device=self.device))

    def _crop(self, rng: np.random.Generator | None) -> tuple[float, float, float, float]:
        if not self.augment or rng is None or rng.random() < 0.5:
            return 0.0, 0.0, 1.0, 1.0
        w = float(rng.uniform(self.crop_min, 1.0))
        h = float(np.clip(w * rng.uniform(0.9, 1.1), self.crop_min, 1.0))
        return float(rng.uniform(0, 1 - w)), float(rng.uniform(0, 1 - h)), w, h


def _resample(x: torch.Tensor, theta: torch.Tensor) -> torch.Tensor:
    """Bilinear zoom of each row's window (given as an affine grid) back to the full size."""
    grid = F.affine_grid(theta, list(x.shape), align_corners=False)
    return F.grid_sample(x, grid, mode="bilinear", padding_mode="border", align_corners=False)


def _crop_boxes(boxes: torch.Tensor, crop, min_kept: float) -> tuple[torch.Tensor, torch.Tensor]:
    x, y, w, h = crop
    scale = torch.tensor([w, h, w, h])
    shifted = (boxes - torch.tensor([x, y, x, y])) / scale
    clipped = shifted.clamp(0, 1)
    area = lambda b: (b[:, 2] - b[:, 0]).clamp(min=0) * (b[:, 3] - b[:, 1]).clamp(min=0)  # noqa: E731
    kept = area(clipped) >= min_kept * area(shifted).clamp(min=1e-9)
    return clipped, kept & (area(clipped) > 0)


def prompts_for(kb: KnowledgeBase) -> list[Prompt]:
    """Every pronoun and noun prompt of the seen tasks (to warm the text cache once)."""
    prompts = []
    for task in kb.tasks("seen"):
        prompts.append(pronoun_prompt(task.name))
        prompts += [noun_prompt(task, c) for c in task.categories]
    return prompts
