"""Checks of a knowledge-base document, each problem located by its field path.

The checks run on the plain data ``yaml.safe_load`` returns (and on what the LLM producer
proposes), collect every problem rather than stopping at the first, and build the
:class:`KnowledgeBase` only when there is none.
"""

from __future__ import annotations

import difflib
import re
from collections import Counter
from dataclasses import dataclass
from typing import Any

from perception.knowledge.categories import EXPECTED_CATEGORIES
from perception.knowledge.model import (
    PLACEHOLDER,
    PRONOUN,
    KnowledgeBase,
    Task,
    default_noun_template,
    normalize_task,
)

FORMAT_VERSION = 1
MAX_CATEGORIES = 6
# How far the stored unseen-task fraction may drift from the configured one (hand edits).
UNSEEN_FRACTION_TOLERANCE = 0.05

# "<verb phrase> with something": lower-case words (apostrophes and hyphens inside words).
_WORD = r"[a-z0-9]+(?:['-][a-z0-9]+)*"
TASK_FORM = re.compile(rf"^{_WORD}(?: {_WORD})* with {PRONOUN}$")
_TEMPLATE_TEXT = re.compile(rf"^(?:{_WORD}|\{{object\}})(?: (?:{_WORD}|\{{object\}}))*$")

_TOP_KEYS = ("format_version", "splits", "tasks")
_SPLIT_KEYS = ("seed", "unseen_task_fraction", "held_out_category_fraction", "always_seen",
               "held_out_categories")
_TASK_KEYS = ("task", "categories", "ranks", "noun_template", "split")


@dataclass(frozen=True)
class Issue:
    """One problem: where (``tasks[12].categories[1]``) and what."""

    field_path: str
    reason: str

    def format(self, source: str) -> str:
        return f"{source}: {self.field_path}: {self.reason}" if self.field_path else f"{source}: {self.reason}"


class KnowledgeBaseError(ValueError):
    """A knowledge-base file that cannot be used, as one line ``file: field.path: reason``."""

    def __init__(self, source: str, issues: list[Issue]) -> None:
        self.source = source
        self.issues = issues
        more = f" (and {len(issues) - 1} more problems)" if len(issues) > 1 else ""
        super().__init__(issues[0].format(source) + more)


def _unknown_category(name: object) -> str:
    close = difflib.get_close_matches(str(name), EXPECTED_CATEGORIES, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown category {name!r}{hint}"


def _unknown_keys(value: dict, known: tuple[str, ...], where: str) -> list[Issue]:
    prefix = f"{where}." if where else ""
    return [Issue(f"{prefix}{key}", f"unknown field (known fields: {', '.join(known)})")
            for key in value if key not in known]


def check_task_text(name: object) -> str | None:
    """Why ``name`` is not a verb-pronoun task, or None when it is one."""
    if not isinstance(name, str):
        return f"must be a string, got {type(name).__name__}"
    if not TASK_FORM.match(name):
        return (f"{name!r} is not of the form '<verb phrase> with {PRONOUN}' "
                "(lower-case words, single spaces)")
    if PRONOUN in name[: -len(PRONOUN)].split():
        return f"{name!r} names the pronoun '{PRONOUN}' more than once"
    return None


def check_categories(cats: object, where: str) -> list[Issue]:
    """A task's ranked category list: 1..MAX_CATEGORIES known, distinct names."""
    if not isinstance(cats, list):
        return [Issue(where, "must be a list of category names")]
    if not cats:
        return [Issue(where, "a task needs at least one serving category")]
    issues = []
    if len(cats) > MAX_CATEGORIES:
        issues.append(Issue(where, f"at most {MAX_CATEGORIES} categories, got {len(cats)}"))
    first: dict[str, int] = {}
    for k, cat in enumerate(cats):
        if not isinstance(cat, str) or cat not in EXPECTED_CATEGORIES:
            issues.append(Issue(f"{where}[{k}]", _unknown_category(cat)))
        elif cat in first:
            issues.append(Issue(f"{where}[{k}]", f"duplicate of {where}[{first[cat]}] ({cat!r})"))
        else:
            first[cat] = k
    return issues


def check_ranks(ranks: object, n: int, where: str) -> list[Issue]:
    """Dense ranks: start at 1, each next equal (a tie) or one more."""
    if not isinstance(ranks, list) or not all(type(r) is int for r in ranks):
        return [Issue(where, "must be a list of integers")]
    if len(ranks) != n:
        return [Issue(where, f"needs one rank per category: {n} categories, {len(ranks)} ranks")]
    for k, r in enumerate(ranks):
        expected = (1,) if k == 0 else (ranks[k - 1], ranks[k - 1] + 1)
        if r not in expected:
            return [Issue(f"{where}[{k}]", f"rank {r} breaks the order: ranks start at 1 and "
                          f"rise by 0 (a tie) or 1, got {ranks}")]
    return []


def check_noun_template(template: object, where: str) -> list[Issue]:
    if not isinstance(template, str):
        return [Issue(where, "must be a string")]
    if template.count(PLACEHOLDER) != 1:
        return [Issue(where, f"must contain {PLACEHOLDER} exactly once, got {template!r}")]
    if not _TEMPLATE_TEXT.match(template) or PRONOUN in template.split():
        return [Issue(where, f"{template!r} does not render: use lower-case words and "
                      f"{PLACEHOLDER} where the object goes, without '{PRONOUN}'")]
    return []


def _check_splits(raw: object, indexed: list[tuple[int, Task]], named: set[str],
                  issues: list[Issue]) -> dict[str, Any]:
    """Check the ``splits`` section against the valid (file index, task) pairs; ``named`` holds
    every task name in the file, so a task already reported invalid is not reported again."""
    tasks = [t for _, t in indexed]
    out: dict[str, Any] = {"seed": 0, "unseen_task_fraction": 0.2,
                           "held_out_category_fraction": 0.15, "always_seen": (),
                           "held_out_categories": ()}
    if not isinstance(raw, dict):
        issues.append(Issue("splits", "must be a mapping with the fields " + ", ".join(_SPLIT_KEYS)))
        return out
    issues.extend(_unknown_keys(raw, _SPLIT_KEYS, "splits"))
    for key in _SPLIT_KEYS:
        if key not in raw:
            issues.append(Issue(f"splits.{key}", "missing"))
    if "seed" in raw:
        if type(raw["seed"]) is not int:
            issues.append(Issue("splits.seed", f"must be an integer, got {raw['seed']!r}"))
        else:
            out["seed"] = raw["seed"]
    for key in ("unseen_task_fraction", "held_out_category_fraction"):
        if key in raw:
            value = raw[key]
            if type(value) not in (int, float) or not 0.0 <= value < 1.0:
                issues.append(Issue(f"splits.{key}", f"must be a number in [0, 1), got {value!r}"))
            else:
                out[key] = float(value)

    by_name = {normalize_task(t.name): (i, t) for i, t in indexed}
    pinned = raw.get("always_seen", [])
    if not isinstance(pinned, list):
        issues.append(Issue("splits.always_seen", "must be a list of task names"))
        pinned = []
    for k, name in enumerate(pinned):
        key = normalize_task(name) if isinstance(name, str) else None
        hit = by_name.get(key)
        if hit is None and key not in named:
            issues.append(Issue(f"splits.always_seen[{k}]", f"unknown task {name!r}"))
        elif hit is not None and hit[1].split != "seen":
            issues.append(Issue(f"tasks[{hit[0]}].split",
                                f"{hit[1].name!r} is pinned seen by splits.always_seen[{k}]"))
    out["always_seen"] = tuple(n for n in pinned if isinstance(n, str))

    held = raw.get("held_out_categories", [])
    served = Counter(c for t in tasks for c in set(t.categories))
    if not isinstance(held, list):
        issues.append(Issue("splits.held_out_categories", "must be a list of category names"))
        held = []
    first: dict[str, int] = {}
    for k, cat in enumerate(held):
        where = f"splits.held_out_categories[{k}]"
        if not isinstance(cat, str) or cat not in EXPECTED_CATEGORIES:
            issues.append(Issue(where, _unknown_category(cat)))
        elif cat in first:
            issues.append(Issue(where, f"duplicate of splits.held_out_categories[{first[cat]}]"))
        elif tasks and not served[cat]:
            issues.append(Issue(where, f"{cat!r} serves no task, so holding it out tests nothing"))
        else:
            first[cat] = k
    wanted = round(out["held_out_category_fraction"] * len(EXPECTED_CATEGORIES))
    if isinstance(raw.get("held_out_categories"), list) and len(held) != wanted:
        issues.append(Issue("splits.held_out_categories",
                            f"holds {len(held)} categories, held_out_category_fraction "
                            f"{out['held_out_category_fraction']:g} of {len(EXPECTED_CATEGORIES)} "
                            f"asks for {wanted}"))
    out["held_out_categories"] = tuple(first)

    if tasks:
        unseen = [t for t in tasks if t.split == "unseen"]
        fraction = len(unseen) / len(tasks)
        if abs(fraction - out["unseen_task_fraction"]) > UNSEEN_FRACTION_TOLERANCE:
            issues.append(Issue("tasks", f"{len(unseen)} of {len(tasks)} tasks are unseen "
                                f"({fraction:.2f}); splits.unseen_task_fraction is "
                                f"{out['unseen_task_fraction']:g}"))
        seen_cats = {c for t in tasks if t.split == "seen" for c in t.categories}
        for i, t in indexed:
            if t.split != "unseen":
                continue
            for k, cat in enumerate(t.categories):
                if cat not in seen_cats:
                    issues.append(Issue(f"tasks[{i}].categories[{k}]",
                                        f"unseen task's category {cat!r} is served by no seen task"))
    return out


def _check_task(i: int, raw: object, issues: list[Issue]) -> Task | None:
    where = f"tasks[{i}]"
    if not isinstance(raw, dict):
        issues.append(Issue(where, "must be a mapping with the fields task, categories, split"))
        return None
    before = len(issues)
    issues.extend(_unknown_keys(raw, _TASK_KEYS, where))
    for key in ("task", "categories", "split"):
        if key not in raw:
            issues.append(Issue(f"{where}.{key}", "missing"))
    name = raw.get("task")
    if "task" in raw and (problem := check_task_text(name)):
        issues.append(Issue(f"{where}.task", problem))
    cats = raw.get("categories")
    if "categories" in raw:
        issues.extend(check_categories(cats, f"{where}.categories"))
    n = len(cats) if isinstance(cats, list) else 0
    ranks = raw.get("ranks", list(range(1, n + 1)))
    if "ranks" in raw:
        issues.extend(check_ranks(ranks, n, f"{where}.ranks"))
    template = raw.get("noun_template")
    if template is not None:
        issues.extend(check_noun_template(template, f"{where}.noun_template"))
    split = raw.get("split")
    if "split" in raw and split not in ("seen", "unseen"):
        issues.append(Issue(f"{where}.split", f"must be 'seen' or 'unseen', got {split!r}"))
    if len(issues) > before:
        return None
    return Task(name=name, categories=tuple(cats), ranks=tuple(ranks),
                noun_template=template or default_noun_template(name), split=split)


def check_knowledge_base(data: object, source: str) -> tuple[KnowledgeBase | None, list[Issue]]:
    """All problems of a parsed document, and the knowledge base when there are none."""
    if not isinstance(data, dict):
        return None, [Issue("", "must be a mapping with the fields " + ", ".join(_TOP_KEYS))]
    issues = _unknown_keys(data, _TOP_KEYS, "")
    if data.get("format_version") != FORMAT_VERSION:
        issues.append(Issue("format_version", f"must be {FORMAT_VERSION}, got {data.get('format_version')!r}"))
    raw_tasks = data.get("tasks")
    if not isinstance(raw_tasks, list) or not raw_tasks:
        issues.append(Issue("tasks", "must be a non-empty list of tasks"))
        raw_tasks = []
    indexed: list[tuple[int, Task]] = []
    first: dict[str, int] = {}
    for i, raw in enumerate(raw_tasks):
        name = raw.get("task") if isinstance(raw, dict) else None
        if isinstance(name, str):
            key = normalize_task(name)
            if key in first:
                issues.append(Issue(f"tasks[{i}].task",
                                    f"duplicate of tasks[{first[key]}] ({raw_tasks[first[key]]['task']!r})"))
            first.setdefault(key, i)
        task = _check_task(i, raw, issues)
        if task is not None and first.get(normalize_task(task.name)) == i:
            indexed.append((i, task))
    splits = _check_splits(data.get("splits"), indexed, set(first), issues)
    if issues:
        return None, issues
    return KnowledgeBase(all_tasks=tuple(t for _, t in indexed), source=source, **splits), []
