"""Counts that describe a knowledge base (``afx kb stats``), as plain JSON-ready data."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from typing import Any

from perception.knowledge.categories import EXPECTED_CATEGORIES
from perception.knowledge.model import SPLIT_SELECTORS, KnowledgeBase


def knowledge_base_stats(kb: KnowledgeBase, library: Iterable[str] | None = None) -> dict[str, Any]:
    """Tasks per split, per category (served / at rank 1 / seen / unseen), categories per task.

    ``library`` (the object library's categories) adds which knowledge-base categories it lacks.
    """
    held = set(kb.held_out_categories)
    per_category: dict[str, dict[str, Any]] = {}
    for cat in EXPECTED_CATEGORIES:
        served = kb.tasks_served_by(cat)
        per_category[cat] = {
            "tasks": len(served),
            "rank1": sum(1 for t in served if t.rank(cat) == 1),
            "seen_tasks": sum(1 for t in served if t.split == "seen"),
            "unseen_tasks": sum(1 for t in served if t.split == "unseen"),
            "held_out": cat in held,
        }
    sizes = Counter(len(t.categories) for t in kb.all_tasks)
    stats: dict[str, Any] = {
        "source": kb.source,
        "tasks": len(kb),
        "splits": {s: len(kb.tasks(s)) for s in SPLIT_SELECTORS},
        "seed": kb.seed,
        "held_out_categories": list(kb.held_out_categories),
        "categories_used": len(kb.categories),
        "categories_per_task": {str(k): sizes[k] for k in sorted(sizes)},
        "per_category": per_category,
    }
    if library is not None:
        stats["missing_from_library"] = sorted(set(kb.categories) - set(library))
    return stats
