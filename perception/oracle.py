"""The oracle: ground-truth affordances from renderer labels and the knowledge base.

It sees exactly which objects are in view (the label image) and knows exactly which
categories serve a task and in what order of preference (the knowledge base), so it is the
upper bound a learned model is compared against: every failure left with the oracle belongs
to grasping, planning or execution, not to perception.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.affordance import DEFAULT_SCORE_THRESHOLD, Detection
from perception.knowledge import KnowledgeBase, load_knowledge_base
from perception.visible_objects import LabelReader

# Scores from preference ranks: rank r scores floor + (top - floor) / r, so rank 1 is 0.99,
# rank 2 0.87, rank 3 0.83 ... always above the floor. Every serving object therefore passes
# the paper's 0.7 threshold (they all do serve the task), and the order of preference is kept.
TOP_SCORE = 0.99
FLOOR_SCORE = 0.75


def rank_score(rank: int, top: float = TOP_SCORE, floor: float = FLOOR_SCORE) -> float:
    """The oracle's score for a serving category of preference ``rank`` (1 = most preferred)."""
    if rank < 1:
        raise ValueError(f"preference ranks start at 1, got {rank}")
    return floor + (top - floor) / rank


@dataclass
class Oracle(LabelReader):
    """Detects every visible object whose category serves the task, scored by preference.

    Unknown tasks raise the knowledge base's ``UnknownTaskError``. Objects of equal rank (two
    mugs, or tied categories) score the same and are ordered by visible area, larger first.
    """

    knowledge_base: KnowledgeBase = field(default_factory=load_knowledge_base, repr=False)
    score_threshold: float = DEFAULT_SCORE_THRESHOLD
    name: str = "oracle"

    def predict(self, rgb: np.ndarray, task: str) -> list[Detection]:
        serving = self.knowledge_base.task(task)
        detections = []
        for seen in self._visible(rgb, self.name):
            rank = serving.rank(seen.category)
            if rank is None:
                continue
            detections.append(Detection(seen.box, seen.mask, rank_score(rank), seen.category,
                                        seen.label_id,
                                        extras={"rank": rank, "pixels": seen.pixels}))
        detections.sort(key=lambda d: (-d.score, -d.area, d.label_id))
        return detections
