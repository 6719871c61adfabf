"""Noun-pronoun distillation: memory bank, K-means, cluster selector and the two losses.

The teacher reads noun prompts ("drink water with a mug"), the student pronoun prompts
("drink water with something"). Per task a memory bank keeps teacher object features (the
encoder's output at the noun phrase, so it depends on the image): a new feature evicts its
nearest neighbour once the bank is full, which keeps the bank spread over the categories that
serve the task. K-means over a bank gives K centres; the student's pronoun feature is swapped
for its nearest centre (cluster selector) and pulled towards it (cluster loss, L2). The soft
binary target loss matches teacher and student queries by their boxes and compares their
[p_object, p_no_object] with a KL divergence.
"""

from __future__ import annotations

import numpy as np
import torch
from torch.nn import functional as F

from perception.affordx.matching import assign, box_cost
from perception.knowledge.model import normalize_task


def kmeans(points: torch.Tensor, k: int, iters: int, seed: int) -> torch.Tensor:
    """K-means with k-means++ seeding from a fixed seed; returns [min(k, n), d] centres."""
    n = len(points)
    k = min(k, n)
    generator = np.random.default_rng(seed)
    centres = [points[int(generator.integers(n))]]
    for _ in range(1, k):
        distance = torch.cdist(points, torch.stack(centres)).min(1).values ** 2
        total = float(distance.sum())
        if total <= 0:
            centres.append(points[int(generator.integers(n))])
            continue
        centres.append(points[int(generator.choice(n, p=(distance / total).cpu().numpy()))])
    centres = torch.stack(centres).clone()
    for _ in range(iters):
        assignment = torch.cdist(points, centres).argmin(1)
        updated = centres.clone()
        for j in range(k):
            members = points[assignment == j]
            if len(members):
                updated[j] = members.mean(0)
        if torch.allclose(updated, centres):
            break
        centres = updated
    return centres


class MemoryBank:
    """Per-task banks of teacher object features with nearest-neighbour eviction."""

    def __init__(self, size: int, dim: int):
        self.size = size
        self.dim = dim
        self.features: dict[str, torch.Tensor] = {}
        self.centres: dict[str, torch.Tensor] = {}

    def insert(self, task: str, feature: torch.Tensor) -> None:
        key = normalize_task(task)
        feature = feature.detach().float().cpu().reshape(1, self.dim)
        bank = self.features.get(key)
        if bank is None:
            self.features[key] = feature
        elif len(bank) < self.size:
            self.features[key] = torch.cat([bank, feature])
        else:
            nearest = int(torch.cdist(feature, bank).argmin())
            bank[nearest] = feature[0]

    def update_centres(self, k: int, iters: int, seed: int) -> None:
        for i, (key, bank) in enumerate(sorted(self.features.items())):
            self.centres[key] = kmeans(bank, k, iters, seed + i)

    def select(self, tasks: list[str], pronoun: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Cluster selector: nearest centre per row and whether the row's task has centres."""
        chosen = torch.zeros_like(pronoun)
        found = torch.zeros(len(tasks), dtype=torch.bool, device=pronoun.device)
        for i, task in enumerate(tasks):
            centres = self.centres.get(normalize_task(task))
            if centres is None:
                continue
            centres = centres.to(pronoun.device, pronoun.dtype)
            chosen[i] = centres[torch.cdist(pronoun[i:i + 1].detach(), centres).argmin()]
            found[i] = True
        return chosen, found

    # -- (de)serialisation as plain tensors for the checkpoint --

    def to_tensors(self, k: int, half: bool = False) -> tuple[list[str], dict[str, torch.Tensor]]:
        """Plain tensors; ``half`` stores the bank's features in float16 (inference reads only
        the centres, resuming needs them exact)."""
        names = sorted(self.features)
        bank = torch.zeros(len(names), self.size, self.dim)
        counts = torch.zeros(len(names), dtype=torch.int64)
        centres = torch.zeros(len(names), k, self.dim)
        centre_counts = torch.zeros(len(names), dtype=torch.int64)
        for i, name in enumerate(names):
            features = self.features[name]
            bank[i, : len(features)] = features
            counts[i] = len(features)
            if name in self.centres:
                c = self.centres[name][:k]
                centres[i, : len(c)] = c
                centre_counts[i] = len(c)
        return names, {"bank.features": bank.half() if half else bank, "bank.counts": counts,
                       "bank.centres": centres, "bank.centre_counts": centre_counts}

    @staticmethod
    def from_tensors(names: list[str], tensors: dict[str, torch.Tensor], size: int,
                     dim: int) -> "MemoryBank":
        bank = MemoryBank(size, dim)
        for i, name in enumerate(names):
            n = int(tensors["bank.counts"][i])
            if n:
                bank.features[name] = tensors["bank.features"][i, :n].float().clone()
            c = int(tensors["bank.centre_counts"][i])
            if c:
                bank.centres[name] = tensors["bank.centres"][i, :c].float().clone()
        return bank


def cluster_loss(pronoun: torch.Tensor, target: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
    """L2 between the student's pronoun feature and its (detached) centre or noun feature."""
    if not valid.any():
        return pronoun.sum() * 0.0
    return F.mse_loss(pronoun[valid], target[valid].detach())


def soft_binary_target_loss(student: dict, teacher: dict, w_l1: float, w_giou: float) -> torch.Tensor:
    """KL([p_t, 1 - p_t] || [p_s, 1 - p_s]) over teacher-student query pairs matched by box."""
    s_prob = (1 - student["logits"].softmax(-1)[..., -1]).clamp(1e-6, 1 - 1e-6)
    t_prob = (1 - teacher["logits"].softmax(-1)[..., -1]).clamp(1e-6, 1 - 1e-6).detach()
    losses = []
    for b in range(len(s_prob)):
        rows, cols = assign(box_cost(student["boxes"][b].detach(), teacher["boxes"][b].detach(),
                                     w_l1, w_giou))
        ps, pt = s_prob[b, rows], t_prob[b, cols]
        kl = pt * (pt.log() - ps.log()) + (1 - pt) * ((1 - pt).log() - (1 - ps).log())
        losses.append(kl.mean())
    return torch.stack(losses).mean()
