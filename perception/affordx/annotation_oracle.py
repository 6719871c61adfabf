"""An affordance backend that reads a dataset's annotations: the upper bound of evaluation.

Given the image's annotated objects (category, box, mask) it answers a task the way a perfect
model would: every object whose category serves the task, with its exact mask, scored from
the knowledge base's preference rank as the scene oracle scores it (perception.oracle.rank_score:
0.99 for the preferred category, 0.87, 0.83, ... for the next, so every serving object passes
the robot's 0.7 threshold and the order of preference is kept).
``afx evaluate --backend oracle`` therefore checks the evaluation pipeline itself: anything
but ~100 mAP means images, tasks, masks or matching are mixed up somewhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from perception.affordance import Detection
from perception.knowledge import KnowledgeBase
from perception.oracle import rank_score


@dataclass(frozen=True)
class AnnotatedObject:
    """One ground-truth object the oracle may see: its category, [x, y, w, h] box and mask."""

    category: str
    bbox: tuple[float, float, float, float]
    mask: np.ndarray


class AnnotationOracle:
    """``predict(rgb, task)`` over the objects last given to :meth:`set_objects`."""

    name = "oracle"

    def __init__(self, knowledge_base: KnowledgeBase) -> None:
        self.knowledge_base = knowledge_base
        self._objects: list[AnnotatedObject] = []

    def set_objects(self, objects: list[AnnotatedObject]) -> None:
        """The annotated objects of the next image to predict on."""
        self._objects = list(objects)

    def predict(self, rgb: np.ndarray, task: str) -> list[Detection]:
        detections = []
        for obj in self._objects:
            if obj.mask.shape != rgb.shape[:2]:
                raise ValueError(f"oracle: object mask {obj.mask.shape} does not match the image "
                                 f"{rgb.shape[:2]}")
            rank = self.knowledge_base.rank(task, obj.category)
            if rank is None:
                continue
            x, y, w, h = obj.bbox
            detections.append(Detection(box=(x, y, x + w, y + h), mask=obj.mask.astype(bool),
                                        score=rank_score(rank), category=obj.category))
        return sorted(detections, key=lambda d: -d.score)
