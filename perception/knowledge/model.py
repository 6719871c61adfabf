"""The in-memory knowledge base: tasks with ranked serving categories, prompts and splits."""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from typing import Literal

from perception.knowledge.categories import noun_phrase

PRONOUN = "something"
PLACEHOLDER = "{object}"
TASK_SUFFIX = f" with {PRONOUN}"

TaskSplit = Literal["seen", "unseen"]
# Selectors accepted by KnowledgeBase.tasks(split=...): the task-scale split ("seen", "unseen")
# and the category-scale one ("category_seen": no serving category is held out,
# "category_unseen": at least one is).
SPLIT_SELECTORS: tuple[str, ...] = ("seen", "unseen", "category_seen", "category_unseen")


def normalize_task(text: str) -> str:
    """The key two task texts are compared by: case-folded, whitespace collapsed."""
    return " ".join(text.split()).casefold()


def default_noun_template(name: str) -> str:
    """``drink water with something`` -> ``drink water with {object}``."""
    return name[: -len(PRONOUN)] + PLACEHOLDER


class UnknownTaskError(KeyError):
    """A task name the knowledge base does not hold; the message suggests close names."""

    def __init__(self, name: str, known: list[str]) -> None:
        close = difflib.get_close_matches(name, known, n=3)
        hint = f" (did you mean: {', '.join(repr(c) for c in close)}?)" if close else ""
        super().__init__(f"unknown task {name!r}{hint}")
        self.name = name

    def __str__(self) -> str:  # KeyError quotes its message otherwise
        return str(self.args[0])


@dataclass(frozen=True)
class Task:
    """One verb-pronoun task and the categories that serve it, most preferred first.

    ``ranks[i]`` is the preference rank of ``categories[i]`` (1 = most preferred). Ranks are
    dense and non-decreasing, so equal neighbours are ties ("1, 2, 2, 3").
    """

    name: str
    categories: tuple[str, ...]
    ranks: tuple[int, ...]
    noun_template: str
    split: TaskSplit

    @property
    def verb_phrase(self) -> str:
        """The task without its pronoun tail: ``drink water``."""
        return self.name[: -len(TASK_SUFFIX)]

    @property
    def verb(self) -> str:
        """The first word, the verb Afford-X's verb attention keys on."""
        return self.name.split()[0]

    def rank(self, category: str) -> int | None:
        """Preference rank of ``category`` for this task, None when it does not serve it."""
        try:
            return self.ranks[self.categories.index(category)]
        except ValueError:
            return None

    def noun_prompt(self, category: str | None = None) -> str:
        """The teacher's text: the pronoun replaced by the category ("drink water with a mug").

        Without a category the rank-1 (first) category is used.
        """
        chosen = self.categories[0] if category is None else category
        if chosen not in self.categories:
            raise ValueError(f"category {chosen!r} does not serve task {self.name!r} "
                             f"(serving: {', '.join(self.categories)})")
        return self.noun_template.replace(PLACEHOLDER, noun_phrase(chosen))

    @property
    def pronoun_prompt(self) -> str:
        """The student's text: the task as written ("drink water with something")."""
        return self.name


@dataclass(frozen=True)
class KnowledgeBase:
    """All tasks, their splits and the held-out categories, with look-ups by task and category."""

    all_tasks: tuple[Task, ...]
    held_out_categories: tuple[str, ...] = ()
    seed: int = 0
    unseen_task_fraction: float = 0.2
    held_out_category_fraction: float = 0.15
    always_seen: tuple[str, ...] = ()
    source: str = "<memory>"
    _index: dict[str, Task] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_index", {normalize_task(t.name): t for t in self.all_tasks})

    def __len__(self) -> int:
        return len(self.all_tasks)

    def task(self, name: str) -> Task:
        try:
            return self._index[normalize_task(name)]
        except KeyError:
            raise UnknownTaskError(name, [t.name for t in self.all_tasks]) from None

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and normalize_task(name) in self._index

    def tasks(self, split: str | None = None) -> tuple[Task, ...]:
        """Tasks in file order, optionally one split (see ``SPLIT_SELECTORS``)."""
        if split is None:
            return self.all_tasks
        if split in ("seen", "unseen"):
            return tuple(t for t in self.all_tasks if t.split == split)
        held = set(self.held_out_categories)
        if split == "category_unseen":
            return tuple(t for t in self.all_tasks if held & set(t.categories))
        if split == "category_seen":
            return tuple(t for t in self.all_tasks if not held & set(t.categories))
        raise ValueError(f"unknown split {split!r} (known: {', '.join(SPLIT_SELECTORS)})")

    def task_names(self, split: str | None = None) -> tuple[str, ...]:
        return tuple(t.name for t in self.tasks(split))

    def categories_serving(self, task: str) -> tuple[str, ...]:
        """Serving categories of ``task``, most preferred first."""
        return self.task(task).categories

    def rank(self, task: str, category: str) -> int | None:
        return self.task(task).rank(category)

    def noun_prompt(self, task: str, category: str | None = None) -> str:
        return self.task(task).noun_prompt(category)

    def pronoun_prompt(self, task: str) -> str:
        return self.task(task).pronoun_prompt

    def tasks_served_by(self, category: str) -> tuple[Task, ...]:
        """Tasks ``category`` serves, those where it ranks best first, then in file order."""
        serving = [t for t in self.all_tasks if category in t.categories]
        return tuple(sorted(serving, key=lambda t: t.rank(category)))

    @property
    def categories(self) -> tuple[str, ...]:
        """Every category some task names, sorted."""
        return tuple(sorted({c for t in self.all_tasks for c in t.categories}))
