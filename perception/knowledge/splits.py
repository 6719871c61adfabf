"""Deterministic task-scale and category-scale splits (the paper's generalisation analyses).

Task scale: about a fifth of the tasks are held out as *unseen*, chosen in a seeded hash order,
but a task only goes unseen while each of its categories is still served by some seen task, so
unseen tasks test new task wording over known objects. Category scale: about 15 % of the
categories are held out; the tasks they serve form the ``category_unseen`` selection.

Both are pure functions of the task list and the seed, so the stored result can be recomputed
and compared, and a grown knowledge base gets a reproducible new split.
"""

from __future__ import annotations

import hashlib
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from perception.knowledge.categories import EXPECTED_CATEGORIES
from perception.knowledge.model import normalize_task

# A held-out category must serve at least this many tasks, so the analysis has tasks to score.
MIN_TASKS_PER_HELD_OUT_CATEGORY = 3


@dataclass(frozen=True)
class SplitAssignment:
    """The result of :func:`compute_splits`: a split per task name and the held-out categories."""

    task_splits: dict[str, str]
    held_out_categories: tuple[str, ...]


def _order_key(seed: int, kind: str, name: str) -> str:
    # sha256 rather than hash(): stable across processes and Python versions.
    return hashlib.sha256(f"{seed}/{kind}/{normalize_task(name)}".encode()).hexdigest()


def compute_splits(
    tasks: Sequence[tuple[str, Sequence[str]]],
    *,
    seed: int,
    unseen_task_fraction: float = 0.2,
    held_out_category_fraction: float = 0.15,
    always_seen: Iterable[str] = (),
    categories: Sequence[str] = EXPECTED_CATEGORIES,
) -> SplitAssignment:
    """Split ``(task name, ranked categories)`` pairs; see the module docstring for the rules."""
    pinned = {normalize_task(n) for n in always_seen}
    seen_servers = Counter(c for _, cats in tasks for c in set(cats))
    target = round(unseen_task_fraction * len(tasks))
    splits = {name: "seen" for name, _ in tasks}
    unseen = 0
    for name, cats in sorted(tasks, key=lambda t: _order_key(seed, "task", t[0])):
        if unseen >= target:
            break
        if normalize_task(name) in pinned or any(seen_servers[c] < 2 for c in set(cats)):
            continue
        splits[name] = "unseen"
        unseen += 1
        for c in set(cats):
            seen_servers[c] -= 1

    servers = Counter(c for _, cats in tasks for c in set(cats))
    wanted = round(held_out_category_fraction * len(categories))
    eligible = [c for c in categories if servers[c] >= MIN_TASKS_PER_HELD_OUT_CATEGORY]
    held = sorted(eligible, key=lambda c: _order_key(seed, "category", c))[:wanted]
    return SplitAssignment(splits, tuple(c for c in categories if c in held))
