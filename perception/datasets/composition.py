"""What goes into one dataset image: the paper's per-task scene composition.

Afford-X samples the images of each task as 40 % MCMO (several serving categories, several
objects), 40 % SCMO (one serving category, several objects), 10 % SCSO (one serving object)
and 10 % images with no serving object, among distractors that do not serve the task. A
:class:`ScenePlan` is that choice for one image; rendering it is the systems layer's job.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

COMPOSITIONS: dict[str, float] = {"MCMO": 0.4, "SCMO": 0.4, "SCSO": 0.1, "none": 0.1}


@dataclass(frozen=True)
class TaskTargets:
    """A task and the categories that serve it, most preferred first."""

    name: str
    categories: tuple[str, ...]
    ranks: tuple[int, ...] = ()  # preference rank per category (ties allowed); empty = 1, 2, ...

    def rank(self, category: str) -> int:
        """1 for the most preferred category, 0 if the category does not serve the task."""
        if category not in self.categories:
            return 0
        i = self.categories.index(category)
        return self.ranks[i] if self.ranks else i + 1


@dataclass
class CompositionConfig:
    """Ratios and object counts of dataset scenes."""

    ratios: dict[str, float] = field(default_factory=lambda: dict(COMPOSITIONS))
    max_instances: int = 3  # most objects of one category in an image (the pool's size)
    max_target_categories: int = 3  # MCMO
    distractors: tuple[int, int] = (1, 4)  # inclusive range of distractor objects

    def validate(self, source: str = "composition") -> None:
        unknown = set(self.ratios) - set(COMPOSITIONS)
        if unknown:
            raise ValueError(f"{source}.ratios: unknown composition types {sorted(unknown)} "
                             f"(known: {list(COMPOSITIONS)})")
        if any(v < 0 for v in self.ratios.values()) or sum(self.ratios.values()) <= 0:
            raise ValueError(f"{source}.ratios: must be non-negative with a positive sum")
        # SCMO and MCMO place two objects of one category; SCSO-only sets need one instance.
        needs_two = any(self.ratios.get(k, 0) > 0 for k in ("SCMO", "MCMO"))
        least = 2 if needs_two else 1
        if self.max_instances < least:
            raise ValueError(f"{source}.max_instances: must be at least {least}"
                             + (" for SCMO / MCMO scenes" if needs_two else ""))
        lo, hi = self.distractors
        if not 0 <= lo <= hi:
            raise ValueError(f"{source}.distractors: must be [min, max] with 0 <= min <= max")


@dataclass(frozen=True)
class ScenePlan:
    """The task of one image, its composition type and the categories to place."""

    task: str
    composition: str
    targets: tuple[str, ...]  # one entry per object (repeats = several instances)
    distractors: tuple[str, ...]


def draw_composition(rng: np.random.Generator, config: CompositionConfig | None = None) -> str:
    """A composition type drawn by the configured ratios."""
    config = config or CompositionConfig()
    kinds = list(config.ratios)
    weights = np.array([config.ratios[k] for k in kinds], dtype=float)
    return kinds[int(rng.choice(len(kinds), p=weights / weights.sum()))]


def plan_scene(tasks: list[TaskTargets], categories: list[str], rng: np.random.Generator,
               config: CompositionConfig | None = None, kind: str | None = None) -> ScenePlan:
    """Draw a composition type (unless ``kind`` is given), then a task that allows it.

    Conditioning the task on the composition (MCMO needs two serving categories present in
    ``categories``) keeps the realised ratios equal to the configured ones.
    """
    config = config or CompositionConfig()
    available = set(categories)
    serving = {t.name: [c for c in t.categories if c in available] for t in tasks}
    kind = kind or draw_composition(rng, config)
    need = 2 if kind == "MCMO" else 1
    eligible = [t for t in tasks if len(serving[t.name]) >= need]
    if not eligible:
        raise ValueError(f"no task has {need} serving categories among the available ones "
                         f"(composition {kind})")
    task = eligible[int(rng.integers(len(eligible)))]
    pool = serving[task.name]
    targets: list[str] = []
    if kind == "MCMO":
        k = int(rng.integers(2, min(config.max_target_categories, len(pool)) + 1))
        for category in rng.choice(pool, size=k, replace=False):
            targets += [str(category)] * int(rng.integers(1, 3))
    elif kind == "SCMO":
        category = str(pool[int(rng.integers(len(pool)))])
        targets = [category] * int(rng.integers(2, config.max_instances + 1))
    elif kind == "SCSO":
        targets = [str(pool[int(rng.integers(len(pool)))])]
    others = sorted(available - set(task.categories))
    lo, hi = config.distractors
    count = min(int(rng.integers(lo, hi + 1)), len(others))
    distractors = tuple(str(c) for c in rng.choice(others, size=count, replace=False)) if count else ()
    return ScenePlan(task.name, kind, tuple(targets), distractors)


def realised_composition(plan: ScenePlan, visible_targets: list[str]) -> str:
    """The composition the rendered image really shows, given which targets are visible."""
    if not visible_targets:
        return "none"
    if len(set(visible_targets)) >= 2:
        return "MCMO"
    return "SCMO" if len(visible_targets) >= 2 else "SCSO"
