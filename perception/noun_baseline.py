"""The noun-matching baseline: find the object the sub-task *names*, not the one that serves it.

This is the failure mode the Afford-X paper shows for detectors prompted with the task text:
asked to "open a bottle of beer with something", they find the bottle. Here the detector is
perfect (masks and categories come from the renderer's labels, as for the oracle), and every
visible object is scored by the MiniLM sentence similarity between the task text and the
object's noun phrase ("a bottle"). Only the reasoning differs from the oracle, so a gap between
the two is the price of matching nouns instead of reasoning about affordances.

The cosine similarity is turned into a score in [0, 1] by a logistic curve fitted on the
knowledge base (:func:`fit_calibration`): over all (task, category) pairs, "the task text names
the category" is the positive class, both classes weighted equally, so 0.5 is where a named
and an unnamed object are equally likely and a named object typically scores above 0.9.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from perception.affordance import DEFAULT_SCORE_THRESHOLD, Detection
from perception.knowledge import EXPECTED_CATEGORIES, KnowledgeBase, noun_phrase
from perception.knowledge.categories import display_name
from perception.text_embedding import SentenceEncoder, shared_encoder
from perception.visible_objects import LabelReader

# Logistic calibration score = 1 / (1 + exp(-(SLOPE * cosine + OFFSET))), from
# fit_calibration(load_knowledge_base(), shared_encoder()) on the 419-task knowledge base
# (42 tasks name one of the 47 categories). Its midpoint is cosine 0.387; named categories
# have a median cosine of about 0.62, unnamed ones 0.18.
SLOPE = 38.85
OFFSET = -15.05


def names_category(task: str, category: str) -> bool:
    """Whether the task text mentions the category as a word ("a bottle of beer": bottle)."""
    words = re.escape(display_name(category))
    return re.search(rf"\b{words}(s|es)?\b", task.casefold()) is not None


def calibrated(cosine: np.ndarray | float, slope: float = SLOPE,
               offset: float = OFFSET) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-(slope * np.asarray(cosine, dtype=np.float64) + offset)))


def _fit_logistic(x: np.ndarray, y: np.ndarray, weights: np.ndarray) -> tuple[float, float]:
    """Weighted 1-D logistic regression by Newton's method (a 2 x 2 system per step)."""
    slope, offset = 0.0, 0.0
    design = np.stack([x, np.ones_like(x)], axis=1)
    for _ in range(100):
        p = calibrated(x, slope, offset)
        gradient = design.T @ (weights * (p - y))
        hessian = (design * (weights * p * (1 - p))[:, None]).T @ design
        step = np.linalg.solve(hessian + 1e-9 * np.eye(2), gradient)
        slope, offset = slope - step[0], offset - step[1]
        if np.abs(step).max() < 1e-8:
            break
    return float(slope), float(offset)


def fit_calibration(knowledge_base: KnowledgeBase, encoder: SentenceEncoder,
                    categories: tuple[str, ...] = EXPECTED_CATEGORIES) -> tuple[float, float]:
    """(slope, offset) of the logistic that maps task-noun cosine to "the task names it"."""
    tasks = [t.name for t in knowledge_base.tasks()]
    similarity = encoder.encode(tasks) @ encoder.encode([noun_phrase(c) for c in categories]).T
    named = np.array([[names_category(knowledge_base.task(t).verb_phrase, c) for c in categories]
                      for t in tasks], dtype=np.float64)
    positives = named.mean()
    weights = np.where(named > 0, 0.5 / positives, 0.5 / (1.0 - positives))
    return _fit_logistic(similarity.ravel(), named.ravel(), weights.ravel())


@dataclass
class NounBaseline(LabelReader):
    """Ranks every visible object by how closely its noun phrase matches the task text.

    Works on any task text (no knowledge base look-up): that is the point of the baseline.
    """

    score_threshold: float = DEFAULT_SCORE_THRESHOLD
    encoder: SentenceEncoder | None = field(default=None, repr=False)
    name: str = "noun"

    def category_scores(self, task: str, categories: list[str]) -> dict[str, float]:
        """Calibrated task-noun similarity of each category, in [0, 1]."""
        if not task.strip():
            raise ValueError("the noun baseline needs a task text, got an empty one")
        encoder = self.encoder or shared_encoder()
        unique = sorted(set(categories))
        if not unique:
            return {}
        embeddings = encoder.encode([task] + [noun_phrase(c) for c in unique])
        scores = calibrated(embeddings[1:] @ embeddings[0])
        return {c: float(s) for c, s in zip(unique, scores)}

    def predict(self, rgb: np.ndarray, task: str) -> list[Detection]:
        seen = self._visible(rgb, self.name)
        scores = self.category_scores(task, [s.category for s in seen])
        detections = [Detection(s.box, s.mask, scores[s.category], s.category, s.label_id,
                                extras={"pixels": s.pixels}) for s in seen]
        detections.sort(key=lambda d: (-d.score, -d.area, d.label_id))
        return detections
